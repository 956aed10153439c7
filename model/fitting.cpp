#include "model/fitting.hpp"

#include <gsl/gsl_errno.h>
#include <gsl/gsl_fit.h>
#include <gsl/gsl_multifit.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>

namespace agglo::model {

namespace {

[[noreturn]] void fail(const char* what, const std::string& problem) {
  throw std::invalid_argument(std::string(what) + " fit: " + problem);
}

void check_sizes(const char* what, std::size_t nx, std::size_t ny, std::size_t nw) {
  if (nx != ny || ny != nw) {
    std::ostringstream m;
    m << "x, y and weights must have the same length (got " << nx << ", " << ny << ", " << nw << ")";
    fail(what, m.str());
  }
}

void check_finite(const char* what, std::span<const double> v, const char* name) {
  for (std::size_t i = 0; i < v.size(); ++i)
    if (!std::isfinite(v[i])) {
      std::ostringstream m;
      m << name << "[" << i << "] = " << v[i] << " is not a finite number";
      fail(what, m.str());
    }
}

void check_weights(const char* what, std::span<const double> w) {
  for (std::size_t i = 0; i < w.size(); ++i)
    if (!(w[i] >= 0.0) || !std::isfinite(w[i])) {
      std::ostringstream m;
      m << "weight[" << i << "] = " << w[i] << " is not allowed: weights must be finite and >= 0";
      fail(what, m.str());
    }
}

double covariance_scale(ErrorScaling scaling, double chi2, std::size_t dof) {
  if (dof == 0) return 1.0;
  const double r = chi2 / static_cast<double>(dof);
  switch (scaling) {
    case ErrorScaling::absolute: return 1.0;
    case ErrorScaling::inflate: return std::max(1.0, r);
    case ErrorScaling::relative: return r;
  }
  return 1.0;
}

std::vector<double> inverse_variance(std::span<const double> sigma, const char* what) {
  std::vector<double> w(sigma.size());
  for (std::size_t i = 0; i < sigma.size(); ++i) {
    if (!(sigma[i] > 0.0) || !std::isfinite(sigma[i])) {
      std::ostringstream m;
      m << "sigma[" << i << "] = " << sigma[i] << " is not allowed: uncertainties must be finite and > 0";
      fail(what, m.str());
    }
    w[i] = 1.0 / (sigma[i] * sigma[i]);
  }
  return w;
}

struct GslErrorsOff {
  gsl_error_handler_t* old = gsl_set_error_handler_off();
  ~GslErrorsOff() { gsl_set_error_handler(old); }
};

}  // namespace

Estimate LinearFit::intercept_estimate() const { return {intercept, std::sqrt(var_intercept)}; }
Estimate LinearFit::slope_estimate() const { return {slope, std::sqrt(var_slope)}; }
double LinearFit::sigma_at(double x) const {
  return std::sqrt(std::max(0.0, var_intercept + 2.0 * x * covariance + x * x * var_slope));
}

LinearFit fit_line(std::span<const double> x, std::span<const double> y, std::span<const double> weights,
                   ErrorScaling scaling, const char* what) {
  check_sizes(what, x.size(), y.size(), weights.size());
  check_finite(what, x, "x");
  check_finite(what, y, "y");
  check_weights(what, weights);
  std::size_t used = 0;
  double xmin = INFINITY, xmax = -INFINITY;
  for (std::size_t i = 0; i < x.size(); ++i)
    if (weights[i] > 0.0) {
      ++used;
      xmin = std::min(xmin, x[i]);
      xmax = std::max(xmax, x[i]);
    }
  if (used < 2 || !(xmax > xmin)) {
    std::ostringstream m;
    m << "needs at least 2 points with weight > 0 at two different x (got " << used << ")";
    fail(what, m.str());
  }
  LinearFit f;
  GslErrorsOff guard;
  const int status = gsl_fit_wlinear(x.data(), 1, weights.data(), 1, y.data(), 1, x.size(), &f.intercept, &f.slope,
                                     &f.var_intercept, &f.covariance, &f.var_slope, &f.chi2);
  if (status != GSL_SUCCESS) fail(what, std::string("GSL gsl_fit_wlinear failed: ") + gsl_strerror(status));
  f.points = used;
  f.dof = used - 2;
  f.scale = covariance_scale(scaling, f.chi2, f.dof);
  f.var_intercept *= f.scale;
  f.var_slope *= f.scale;
  f.covariance *= f.scale;
  return f;
}

ProportionalFit fit_proportional(std::span<const double> x, std::span<const double> y, std::span<const double> weights,
                                 ErrorScaling scaling, const char* what) {
  check_sizes(what, x.size(), y.size(), weights.size());
  check_finite(what, x, "x");
  check_finite(what, y, "y");
  check_weights(what, weights);
  std::size_t used = 0;
  for (std::size_t i = 0; i < x.size(); ++i)
    if (weights[i] > 0.0 && x[i] != 0.0) ++used;
  if (used < 1) fail(what, "needs at least 1 point with weight > 0 and x != 0");
  ProportionalFit f;
  double c = 0.0, var = 0.0;
  GslErrorsOff guard;
  const int status = gsl_fit_wmul(x.data(), 1, weights.data(), 1, y.data(), 1, x.size(), &c, &var, &f.chi2);
  if (status != GSL_SUCCESS) fail(what, std::string("GSL gsl_fit_wmul failed: ") + gsl_strerror(status));
  f.points = used;
  f.dof = used - 1;
  f.scale = covariance_scale(scaling, f.chi2, f.dof);
  f.coefficient = {c, std::sqrt(var * f.scale)};
  return f;
}

Estimate MultilinearFit::estimate(std::size_t i) const {
  const std::size_t p = coefficients.size();
  return {coefficients.at(i), std::sqrt(covariance.at(i * p + i))};
}

MultilinearFit fit_multilinear(std::span<const double> design, std::size_t parameters, std::span<const double> y,
                               std::span<const double> weights, ErrorScaling scaling, const char* what) {
  const std::size_t n = y.size();
  if (parameters == 0 || design.size() != n * parameters) fail(what, "design matrix must have points x parameters entries");
  check_sizes(what, n, y.size(), weights.size());
  check_finite(what, design, "design");
  check_finite(what, y, "y");
  check_weights(what, weights);
  std::size_t used = 0;
  for (double w : weights) used += w > 0.0 ? 1 : 0;
  if (used < parameters) {
    std::ostringstream m;
    m << "needs at least " << parameters << " points with weight > 0 (got " << used << ")";
    fail(what, m.str());
  }
  using MatrixPtr = std::unique_ptr<gsl_matrix, decltype(&gsl_matrix_free)>;
  using VectorPtr = std::unique_ptr<gsl_vector, decltype(&gsl_vector_free)>;
  MatrixPtr X(gsl_matrix_alloc(n, parameters), &gsl_matrix_free), cov(gsl_matrix_alloc(parameters, parameters), &gsl_matrix_free);
  VectorPtr Y(gsl_vector_alloc(n), &gsl_vector_free), W(gsl_vector_alloc(n), &gsl_vector_free),
      c(gsl_vector_alloc(parameters), &gsl_vector_free);
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = 0; j < parameters; ++j) gsl_matrix_set(X.get(), i, j, design[i * parameters + j]);
    gsl_vector_set(Y.get(), i, y[i]);
    gsl_vector_set(W.get(), i, weights[i]);
  }
  std::unique_ptr<gsl_multifit_linear_workspace, decltype(&gsl_multifit_linear_free)> work(
      gsl_multifit_linear_alloc(n, parameters), &gsl_multifit_linear_free);
  MultilinearFit f;
  GslErrorsOff guard;
  const int status = gsl_multifit_wlinear(X.get(), W.get(), Y.get(), c.get(), cov.get(), &f.chi2, work.get());
  if (status != GSL_SUCCESS) fail(what, std::string("GSL gsl_multifit_wlinear failed: ") + gsl_strerror(status));
  f.points = used;
  f.dof = used - parameters;
  f.scale = covariance_scale(scaling, f.chi2, f.dof);
  f.coefficients.resize(parameters);
  f.covariance.resize(parameters * parameters);
  for (std::size_t i = 0; i < parameters; ++i) {
    f.coefficients[i] = gsl_vector_get(c.get(), i);
    for (std::size_t j = 0; j < parameters; ++j) f.covariance[i * parameters + j] = gsl_matrix_get(cov.get(), i, j) * f.scale;
  }
  return f;
}

Estimate line_root(const LinearFit& f) {
  if (f.slope == 0.0) throw std::invalid_argument("line root: the fitted slope is zero, the line never crosses zero");
  const double c0 = f.intercept, c1 = f.slope;
  const double x0 = -c0 / c1;
  // d x0/d c0 = -1/c1, d x0/d c1 = c0/c1^2
  const double g0 = -1.0 / c1, g1 = c0 / (c1 * c1);
  const double var = g0 * g0 * f.var_intercept + g1 * g1 * f.var_slope + 2.0 * g0 * g1 * f.covariance;
  return {x0, std::sqrt(std::max(0.0, var))};
}

LogarithmicLaw fit_logarithmic_law(std::span<const double> x, std::span<const double> y, std::span<const double> sigma,
                                   ErrorScaling scaling) {
  const char* what = "logarithmic law y = -a ln(x/x0)";
  check_sizes(what, x.size(), y.size(), sigma.size());
  std::vector<double> lx(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (!(x[i] > 0.0)) fail(what, "x must be > 0");
    lx[i] = std::log(x[i]);
  }
  const auto w = inverse_variance(sigma, what);
  LogarithmicLaw law;
  law.line = fit_line(lx, y, w, scaling, what);
  const double a = -law.line.slope;
  if (a == 0.0) fail(what, "the fitted coefficient a is zero, x0 is undefined");
  law.coefficient = {a, std::sqrt(law.line.var_slope)};
  // ln x0 = c0/a = -c0/c1: the root of the line in ln x.
  const Estimate ln_x0 = line_root(law.line);
  const double x0 = std::exp(ln_x0.value);
  law.reference = {x0, x0 * ln_x0.sigma};
  return law;
}

ProportionalFit fit_fixed_power_law(std::span<const double> x, std::span<const double> y, std::span<const double> sigma,
                                    double exponent, ErrorScaling scaling) {
  const char* what = "power law y = b x^p (p fixed)";
  check_sizes(what, x.size(), y.size(), sigma.size());
  std::vector<double> xp(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (!(x[i] > 0.0)) fail(what, "x must be > 0");
    xp[i] = std::pow(x[i], exponent);
  }
  return fit_proportional(xp, y, inverse_variance(sigma, what), scaling, what);
}

ExponentialLaw fit_exponential_law(std::span<const double> x, std::span<const double> y,
                                   std::span<const double> log_weights, ErrorScaling scaling) {
  const char* what = "exponential law y = C exp(-k x)";
  check_sizes(what, x.size(), y.size(), log_weights.size());
  std::vector<double> ly(y.size());
  for (std::size_t i = 0; i < y.size(); ++i) {
    if (!(y[i] > 0.0)) {
      std::ostringstream m;
      m << "y[" << i << "] = " << y[i] << ": the law is fitted in log space and needs y > 0";
      fail(what, m.str());
    }
    ly[i] = std::log(y[i]);
  }
  ExponentialLaw law;
  law.line = fit_line(x, ly, log_weights, scaling, what);
  const double c = std::exp(law.line.intercept);
  law.prefactor = {c, c * std::sqrt(law.line.var_intercept)};
  law.rate = {-law.line.slope, std::sqrt(law.line.var_slope)};
  return law;
}

PowerLaw fit_power_law(std::span<const double> x, std::span<const double> y, std::span<const double> sigma,
                       ErrorScaling scaling) {
  const char* what = "power law y = a x^b";
  check_sizes(what, x.size(), y.size(), sigma.size());
  std::vector<double> lx(x.size()), ly(y.size()), w(y.size());
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (!(x[i] > 0.0) || !(y[i] > 0.0)) {
      std::ostringstream m;
      m << "point " << i << " (x = " << x[i] << ", y = " << y[i] << "): the law is fitted in log space and needs x, y > 0";
      fail(what, m.str());
    }
    if (!(sigma[i] > 0.0)) fail(what, "sigma must be > 0");
    lx[i] = std::log(x[i]);
    ly[i] = std::log(y[i]);
    const double rel = sigma[i] / y[i];
    w[i] = 1.0 / (rel * rel);
  }
  PowerLaw law;
  law.line = fit_line(lx, ly, w, scaling, what);
  const double a = std::exp(law.line.intercept);
  law.prefactor = {a, a * std::sqrt(law.line.var_intercept)};
  law.exponent = law.line.slope_estimate();
  return law;
}

Estimate binomial_fraction(double k, double n) {
  if (!(n > 0.0) || !(k >= 0.0) || !(k <= n)) {
    std::ostringstream m;
    m << "binomial fraction " << k << "/" << n << " is not allowed: need n > 0 and 0 <= k <= n";
    throw std::invalid_argument(m.str());
  }
  const double var = (k + 1.0) * (n - k + 1.0) / ((n + 2.0) * (n + 2.0) * (n + 3.0));
  return {k / n, std::sqrt(var)};
}

double empirical_logit(double k, double n) { return std::log((k + 0.5) / (n - k + 0.5)); }

double LogisticLaw::probability(double x) const {
  const double z = line(std::log(x));
  return 1.0 / (1.0 + std::exp(-z));
}

Estimate LogisticLaw::inverse(double p) const {
  if (!(p > 0.0 && p < 1.0)) throw std::invalid_argument("logistic law: inverse needs 0 < p < 1");
  LinearFit shifted = line;
  shifted.intercept -= std::log(p / (1.0 - p));
  const Estimate ln_x = line_root(shifted);
  const double x = std::exp(ln_x.value);
  return {x, x * ln_x.sigma};
}

LogisticLaw fit_logistic_law(std::span<const double> x, std::span<const double> k, std::span<const double> n,
                             ErrorScaling scaling) {
  const char* what = "logistic law logit p = alpha + beta ln x";
  check_sizes(what, x.size(), k.size(), n.size());
  std::vector<double> lx(x.size()), z(x.size()), w(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (!(x[i] > 0.0) || !(n[i] > 0.0) || !(k[i] >= 0.0 && k[i] <= n[i])) {
      std::ostringstream m;
      m << "point " << i << " (x = " << x[i] << ", " << k[i] << " of " << n[i] << "): need x > 0, n > 0, 0 <= k <= n";
      fail(what, m.str());
    }
    lx[i] = std::log(x[i]);
    z[i] = empirical_logit(k[i], n[i]);
    w[i] = 1.0 / (1.0 / (k[i] + 0.5) + 1.0 / (n[i] - k[i] + 0.5));
  }
  return {fit_line(lx, z, w, scaling, what)};
}

Estimate weighted_mean(std::span<const double> values, std::span<const double> sigma, ErrorScaling scaling) {
  const char* what = "weighted mean";
  check_sizes(what, values.size(), sigma.size(), sigma.size());
  if (values.empty()) fail(what, "needs at least one value");
  const auto w = inverse_variance(sigma, what);
  double sw = 0.0, swx = 0.0;
  for (std::size_t i = 0; i < values.size(); ++i) {
    sw += w[i];
    swx += w[i] * values[i];
  }
  const double mean = swx / sw;
  double chi2 = 0.0;
  for (std::size_t i = 0; i < values.size(); ++i) chi2 += w[i] * (values[i] - mean) * (values[i] - mean);
  const double scale = covariance_scale(scaling, chi2, values.size() - 1);
  return {mean, std::sqrt(scale / sw)};
}

}  // namespace agglo::model
