#pragma once
// Weighted least-squares fits with 1-sigma uncertainties, used by `agglo calibrate` to turn DNS-DEM
// statistics into the reduced-order model's constants (paper Sec. 3; docs/design.md §1).
//
// All fits minimise chi^2 = sum_i w_i (y_i - model_i)^2 with w_i = 1/sigma_i^2 (GSL: gsl_fit_wlinear,
// gsl_fit_wmul, gsl_multifit_wlinear). GSL's covariance is the "absolute" one, (X^T W X)^-1, i.e. it
// takes the sigma_i as known. ErrorScaling says what to do when the data scatter more than their
// sigma_i claim (chi^2/dof > 1, e.g. a model that is only approximately right):
//   absolute          keep (X^T W X)^-1                         (sigma_i known and the model exact)
//   inflate           multiply by max(1, chi^2/dof)             (default: never claim better than
//                                                                the scatter shows)
//   relative          multiply by chi^2/dof                     (weights only relative, e.g. counts)
// With dof = 0 the scaling is 1.
//
// Derived laws (each a linear fit after a change of variables, errors propagated to first order
// with the full covariance):
//   * line root         x0 = -c0/c1 of y = c0 + c1 x
//   * logarithmic law   y = -a ln(x / x0)                  (eq_slopad_fitting: slope vs Ad)
//   * proportional law  y = b x^p, p fixed                  (v_C1 = b Ad^2)
//   * exponential law   y = C exp(-k x), fitted as ln y     (eq_fbr_vs_adn)
//   * power law         y = a x^b, fitted as ln y vs ln x   (zeta = a Ad_n^b, eq_fbr_vs_A)
//   * logistic law      logit p = alpha + beta ln x         (p_S(Ad_n) from event fractions)
// and the binomial fraction k/n with its error, the building block of psi(v_n) (eq_pdfbrk).
#include <cstddef>
#include <span>
#include <vector>

namespace agglo::model {

enum class ErrorScaling { absolute, inflate, relative };

struct Estimate {
  double value = 0.0;
  double sigma = 0.0;  // 1-sigma
};

// y = c0 + c1 x.
struct LinearFit {
  double intercept = 0.0, slope = 0.0;
  double var_intercept = 0.0, var_slope = 0.0, covariance = 0.0;  // after ErrorScaling
  double chi2 = 0.0;                                               // with the given weights
  std::size_t points = 0;
  std::size_t dof = 0;
  double scale = 1.0;  // factor applied to the absolute covariance
  Estimate intercept_estimate() const;
  Estimate slope_estimate() const;
  double reduced_chi2() const { return dof > 0 ? chi2 / static_cast<double>(dof) : 0.0; }
  double operator()(double x) const { return intercept + slope * x; }
  double sigma_at(double x) const;  // 1-sigma of the fitted line at x
};

// Weighted straight line (gsl_fit_wlinear). Needs >= 2 points with w > 0 and two distinct x;
// throws std::invalid_argument otherwise (naming `what`, the quantity being fitted).
LinearFit fit_line(std::span<const double> x, std::span<const double> y, std::span<const double> weights,
                   ErrorScaling scaling = ErrorScaling::inflate, const char* what = "line");

// y = c x through the origin (gsl_fit_wmul); returns c with its 1-sigma. Needs >= 1 point with x != 0.
struct ProportionalFit {
  Estimate coefficient;
  double chi2 = 0.0;
  std::size_t points = 0, dof = 0;
  double scale = 1.0;
};
ProportionalFit fit_proportional(std::span<const double> x, std::span<const double> y, std::span<const double> weights,
                                 ErrorScaling scaling = ErrorScaling::inflate, const char* what = "proportional law");

// General weighted linear model y = X c (gsl_multifit_wlinear); X row-major, rows = points.
struct MultilinearFit {
  std::vector<double> coefficients;
  std::vector<double> covariance;  // row-major, after ErrorScaling
  double chi2 = 0.0;
  std::size_t points = 0, dof = 0;
  double scale = 1.0;
  Estimate estimate(std::size_t i) const;
};
MultilinearFit fit_multilinear(std::span<const double> design, std::size_t parameters, std::span<const double> y,
                               std::span<const double> weights, ErrorScaling scaling = ErrorScaling::inflate,
                               const char* what = "linear model");

// x0 = -c0/c1 where the fitted line crosses zero.
Estimate line_root(const LinearFit& fit);

// y = -a ln(x / x0): a straight line in ln x (slope -a, intercept a ln x0). x > 0.
struct LogarithmicLaw {
  Estimate coefficient;  // a
  Estimate reference;    // x0
  LinearFit line;        // y versus ln x
};
LogarithmicLaw fit_logarithmic_law(std::span<const double> x, std::span<const double> y, std::span<const double> sigma,
                                   ErrorScaling scaling = ErrorScaling::inflate);

// y = b x^p with p fixed (fit of y against x^p through the origin).
ProportionalFit fit_fixed_power_law(std::span<const double> x, std::span<const double> y, std::span<const double> sigma,
                                    double exponent, ErrorScaling scaling = ErrorScaling::inflate);

// y = C exp(-k x), fitted as ln y = ln C - k x with weights w (of ln y, e.g. event counts: var(ln y)
// = 1/N for a Poisson count N). y > 0.
struct ExponentialLaw {
  Estimate prefactor;  // C
  Estimate rate;       // k
  LinearFit line;      // ln y versus x
};
ExponentialLaw fit_exponential_law(std::span<const double> x, std::span<const double> y,
                                   std::span<const double> log_weights, ErrorScaling scaling = ErrorScaling::inflate);

// y = a x^b, fitted as ln y = ln a + b ln x; sigma are the 1-sigma of y (var(ln y) = (sigma/y)^2).
struct PowerLaw {
  Estimate prefactor;  // a
  Estimate exponent;   // b
  LinearFit line;      // ln y versus ln x
};
PowerLaw fit_power_law(std::span<const double> x, std::span<const double> y, std::span<const double> sigma,
                       ErrorScaling scaling = ErrorScaling::inflate);

// Fraction of k successes in n trials: value k/n; sigma from the Beta(k+1, n-k+1) posterior
// (Laplace), sqrt((k+1)(n-k+1)/((n+2)^2 (n+3))), which stays > 0 at k = 0 and k = n so that such
// points keep a finite weight. n > 0, 0 <= k <= n.
Estimate binomial_fraction(double successes, double trials);

// logit p = alpha + beta ln x from k_i successes in n_i trials, by weighted least squares on the
// empirical logit ln((k+1/2)/(n-k+1/2)) with var = 1/(k+1/2) + 1/(n-k+1/2) (Cox & Snell 1989,
// Analysis of Binary Data, §2.1.6).
struct LogisticLaw {
  LinearFit line;  // logit p versus ln x
  double probability(double x) const;
  // x at which p(x) = p, with its 1-sigma from the covariance of (alpha, beta).
  Estimate inverse(double p) const;
};
LogisticLaw fit_logistic_law(std::span<const double> x, std::span<const double> successes,
                             std::span<const double> trials, ErrorScaling scaling = ErrorScaling::inflate);
double empirical_logit(double successes, double trials);

// Weighted mean with its standard error (sqrt(1/sum w), inflated by the scatter as for fits).
Estimate weighted_mean(std::span<const double> values, std::span<const double> sigma,
                       ErrorScaling scaling = ErrorScaling::inflate);

}  // namespace agglo::model
