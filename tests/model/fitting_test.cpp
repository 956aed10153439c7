// Weighted least-squares fits (model/fitting.hpp, model/fitting_transfer_function.hpp) on synthetic
// data with known parameters and known noise: the fits recover the parameters within their reported
// 1-sigma (the pulls (fit - truth)/sigma over many realisations have mean 0 and spread 1), the
// uncertainty falls as 1/sqrt(N), and derived quantities carry the right propagated errors.
#include "model/fitting.hpp"

#include <gsl/gsl_randist.h>
#include <gsl/gsl_rng.h>
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <memory>
#include <numeric>
#include <stdexcept>
#include <vector>

#include "model/fitting_transfer_function.hpp"
#include "model/transfer_function.hpp"

namespace agglo::model {
namespace {

struct Rng {
  std::unique_ptr<gsl_rng, decltype(&gsl_rng_free)> r{gsl_rng_alloc(gsl_rng_mt19937), &gsl_rng_free};
  explicit Rng(unsigned long seed) { gsl_rng_set(r.get(), seed); }
  double normal(double sigma) { return gsl_ran_gaussian(r.get(), sigma); }
  unsigned poisson(double mean) { return gsl_ran_poisson(r.get(), mean); }
  unsigned binomial(double p, unsigned n) { return gsl_ran_binomial(r.get(), p, n); }
  double rayleigh(double s) { return gsl_ran_rayleigh(r.get(), s); }
};

struct PullStats {
  double mean = 0.0, spread = 0.0;
};
PullStats stats(const std::vector<double>& pulls) {
  const double n = static_cast<double>(pulls.size());
  const double mean = std::accumulate(pulls.begin(), pulls.end(), 0.0) / n;
  double v = 0.0;
  for (double p : pulls) v += (p - mean) * (p - mean);
  return {mean, std::sqrt(v / (n - 1.0))};
}

// With 400 realisations the sample spread of unit-variance pulls is 1 +- 0.035 and the mean 0 +- 0.05.
void expect_unit_pulls(const std::vector<double>& pulls, const char* what) {
  const auto s = stats(pulls);
  EXPECT_NEAR(s.mean, 0.0, 0.2) << what;
  EXPECT_NEAR(s.spread, 1.0, 0.15) << what;
}

TEST(FitLine, RecoversParametersWithinTheirUncertainty) {
  Rng rng(1);
  std::vector<double> pull_a, pull_b;
  for (int rep = 0; rep < 400; ++rep) {
    std::vector<double> x, y, w;
    for (int i = 0; i < 20; ++i) {
      const double xi = 0.1 * i, sigma = 0.05 * (1.0 + xi);  // heteroscedastic, known
      x.push_back(xi);
      y.push_back(0.7 - 1.3 * xi + rng.normal(sigma));
      w.push_back(1.0 / (sigma * sigma));
    }
    const auto f = fit_line(x, y, w, ErrorScaling::absolute);
    EXPECT_EQ(f.dof, 18u);
    pull_a.push_back((f.intercept - 0.7) / std::sqrt(f.var_intercept));
    pull_b.push_back((f.slope + 1.3) / std::sqrt(f.var_slope));
  }
  expect_unit_pulls(pull_a, "intercept");
  expect_unit_pulls(pull_b, "slope");
}

TEST(FitLine, UncertaintyFallsAsOneOverSqrtN) {
  // Same interval, same noise, 4x the points: sigma of the slope halves (to O(1/N) from the design).
  auto sigma_slope = [](int n) {
    std::vector<double> x, y, w;
    for (int i = 0; i < n; ++i) {
      x.push_back(static_cast<double>(i) / (n - 1));
      y.push_back(0.0);
      w.push_back(1.0 / 0.01);
    }
    return fit_line(x, y, w, ErrorScaling::absolute).slope_estimate().sigma;
  };
  for (int n : {25, 100, 400}) EXPECT_NEAR(sigma_slope(4 * n) / sigma_slope(n), 0.5, 0.5 * 3.0 / n) << n;
  // and the realised scatter follows: fits to 4x the data scatter half as much.
  Rng rng(2);
  auto scatter = [&](int n) {
    std::vector<double> slopes;
    for (int rep = 0; rep < 1000; ++rep) {
      std::vector<double> x, y, w;
      for (int i = 0; i < n; ++i) {
        x.push_back(static_cast<double>(i) / (n - 1));
        y.push_back(2.0 * x.back() + rng.normal(0.1));
        w.push_back(100.0);
      }
      slopes.push_back(fit_line(x, y, w).slope);
    }
    return stats(slopes).spread;
  };
  EXPECT_NEAR(scatter(200) / scatter(50), 0.5, 0.1);  // sampling error of the ratio: 0.03
}

TEST(FitLine, InflateScalesByReducedChiSquareWhenTheScatterIsLarger) {
  Rng rng(3);
  std::vector<double> x, y, w;
  for (int i = 0; i < 200; ++i) {
    x.push_back(i * 0.01);
    y.push_back(1.0 + x.back() + rng.normal(0.3));  // true noise 0.3, claimed 0.1
    w.push_back(100.0);
  }
  const auto a = fit_line(x, y, w, ErrorScaling::absolute), b = fit_line(x, y, w, ErrorScaling::inflate);
  EXPECT_NEAR(b.scale, a.reduced_chi2(), 1e-12);
  EXPECT_NEAR(b.reduced_chi2(), 9.0, 2.0);
  EXPECT_NEAR(std::sqrt(b.var_slope / a.var_slope), 3.0, 0.4);
  // inflate never shrinks errors
  std::vector<double> y2(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) y2[i] = 1.0 + x[i] + rng.normal(0.03);
  EXPECT_EQ(fit_line(x, y2, w, ErrorScaling::inflate).scale, 1.0);
}

TEST(FitLine, RejectsTooFewPointsAndBadWeights) {
  const std::vector<double> one{1.0}, w1{1.0};
  EXPECT_THROW(fit_line(one, one, w1), std::invalid_argument);
  const std::vector<double> same_x{1.0, 1.0}, y{0.0, 1.0}, w{1.0, 1.0};
  EXPECT_THROW(fit_line(same_x, y, w), std::invalid_argument);
  const std::vector<double> x{0.0, 1.0}, neg{1.0, -1.0};
  EXPECT_THROW(fit_line(x, y, neg), std::invalid_argument);
  const std::vector<double> nan{0.0, NAN};
  EXPECT_THROW(fit_line(x, nan, w), std::invalid_argument);
  try {
    fit_line(one, one, w1, ErrorScaling::inflate, "psi linear part");
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("psi linear part"), std::string::npos);
  }
}

TEST(FitMultilinear, QuadraticAndAgreementWithFitLine) {
  Rng rng(4);
  std::vector<double> design, y, w, x;
  std::vector<std::vector<double>> pulls(3);
  const double truth[] = {0.3, 0.5, -2.0};
  for (int rep = 0; rep < 400; ++rep) {
    design.clear();
    y.clear();
    w.clear();
    x.clear();
    for (int i = 0; i < 50; ++i) {
      const double xi = -1.0 + 0.04 * i;
      x.push_back(xi);
      design.insert(design.end(), {1.0, xi, xi * xi});
      y.push_back(0.3 + 0.5 * xi - 2.0 * xi * xi + rng.normal(0.01));
      w.push_back(1e4);
    }
    const auto f = fit_multilinear(design, 3, y, w, ErrorScaling::absolute);
    for (int c = 0; c < 3; ++c) pulls[c].push_back((f.coefficients[c] - truth[c]) / f.estimate(c).sigma);
  }
  for (int c = 0; c < 3; ++c) expect_unit_pulls(pulls[c], "quadratic coefficient");
  // A two-column design is the straight line of gsl_fit_wlinear.
  std::vector<double> d2;
  for (double xi : x) d2.insert(d2.end(), {1.0, xi});
  const auto g = fit_multilinear(d2, 2, y, w, ErrorScaling::absolute);
  const auto h = fit_line(x, y, w, ErrorScaling::absolute);
  EXPECT_NEAR(g.coefficients[0], h.intercept, 1e-10);
  EXPECT_NEAR(g.coefficients[1], h.slope, 1e-10);
  EXPECT_NEAR(g.covariance[1], h.covariance, 1e-12);
}

TEST(FitProportional, ThroughTheOriginAndFixedPowerLaw) {
  Rng rng(5);
  std::vector<double> pulls;
  for (int rep = 0; rep < 400; ++rep) {
    std::vector<double> ad, v, s;
    for (double a : {0.64, 1.3, 2.6, 6.4, 9.6, 12.0}) {
      const double sigma = 0.002 + 0.05 * 7.4e-4 * a * a;
      ad.push_back(a);
      v.push_back(7.4e-4 * a * a + rng.normal(sigma));
      s.push_back(sigma);
    }
    const auto f = fit_fixed_power_law(ad, v, s, 2.0, ErrorScaling::absolute);
    pulls.push_back((f.coefficient.value - 7.4e-4) / f.coefficient.sigma);
  }
  expect_unit_pulls(pulls, "v_C1 = b Ad^2");
}

TEST(LineRoot, PropagatedErrorMatchesMonteCarlo) {
  Rng rng(6);
  std::vector<double> roots, sigmas;
  for (int rep = 0; rep < 400; ++rep) {
    std::vector<double> x, y, w;
    for (int i = 0; i < 15; ++i) {  // psi = 2 (v - 0.1) on [0.15, 0.5]
      x.push_back(0.15 + 0.025 * i);
      y.push_back(2.0 * (x.back() - 0.1) + rng.normal(0.02));
      w.push_back(2500.0);
    }
    const auto r = line_root(fit_line(x, y, w, ErrorScaling::absolute));
    roots.push_back(r.value);
    sigmas.push_back(r.sigma);
  }
  const auto s = stats(roots);
  EXPECT_NEAR(s.mean, 0.1, 3.0 * s.spread / std::sqrt(400.0));
  EXPECT_NEAR(stats(sigmas).mean / s.spread, 1.0, 0.12);
}

TEST(LogarithmicLaw, RecoversThePaperSlopeLaw) {
  // (v_C2 - v_C1)^-1 = -2.1 ln(Ad/13) with 5 % errors at the paper's Ad values.
  Rng rng(7);
  std::vector<double> pa, pr;
  for (int rep = 0; rep < 400; ++rep) {
    std::vector<double> ad, s, sig;
    for (double a : {0.64, 1.3, 2.6, 6.4, 9.6}) {
      const double truth = -2.1 * std::log(a / 13.0);
      ad.push_back(a);
      sig.push_back(0.05 * truth);
      s.push_back(truth + rng.normal(sig.back()));
    }
    const auto law = fit_logarithmic_law(ad, s, sig, ErrorScaling::absolute);
    pa.push_back((law.coefficient.value - 2.1) / law.coefficient.sigma);
    pr.push_back((law.reference.value - 13.0) / law.reference.sigma);
  }
  expect_unit_pulls(pa, "a");
  // Ad_0 = exp(ln) is non-linear: its first-order error is good to ~10 % at this noise.
  EXPECT_NEAR(stats(pr).spread, 1.0, 0.2);
}

TEST(ExponentialLaw, RecoversDoubletBreakageLawFromPoissonCounts) {
  // counts N_i ~ Poisson(mu_i) with mu_i = T 86 exp(-0.12 Ad_n): y = N/T, log-space weights N.
  Rng rng(8);
  std::vector<double> pc, pk;
  for (int rep = 0; rep < 400; ++rep) {
    std::vector<double> x, y, w;
    for (double adn : {0.7, 1.5, 3.0, 7.3, 12.0, 20.0}) {
      const double mu = 20.0 * 86.0 * std::exp(-0.12 * adn);
      const double n = rng.poisson(mu);
      x.push_back(adn);
      y.push_back(n / 20.0);
      w.push_back(n);
    }
    const auto law = fit_exponential_law(x, y, w, ErrorScaling::absolute);
    pc.push_back((law.prefactor.value - 86.0) / law.prefactor.sigma);
    pk.push_back((law.rate.value - 0.12) / law.rate.sigma);
  }
  expect_unit_pulls(pc, "C");
  expect_unit_pulls(pk, "k");
  const std::vector<double> x{1.0, 2.0}, y{1.0, 0.0}, w{1.0, 1.0};
  EXPECT_THROW(fit_exponential_law(x, y, w), std::invalid_argument);  // y = 0 has no logarithm
}

TEST(PowerLaw, RecoversZetaLaw) {
  Rng rng(9);
  std::vector<double> pa, pb;
  for (int rep = 0; rep < 400; ++rep) {
    std::vector<double> x, y, s;
    for (double adn : {0.8, 1.5, 3.0, 7.3, 15.0}) {
      const double truth = 0.012 * std::pow(adn, -0.81);
      x.push_back(adn);
      s.push_back(0.03 * truth);
      y.push_back(truth * std::exp(rng.normal(0.03)));
    }
    const auto law = fit_power_law(x, y, s, ErrorScaling::absolute);
    pa.push_back((law.prefactor.value - 0.012) / law.prefactor.sigma);
    pb.push_back((law.exponent.value + 0.81) / law.exponent.sigma);
  }
  expect_unit_pulls(pa, "a");
  expect_unit_pulls(pb, "b");
}

TEST(BinomialFraction, LaplacePosteriorError) {
  const auto e = binomial_fraction(0.0, 10.0);
  EXPECT_EQ(e.value, 0.0);
  EXPECT_NEAR(e.sigma, std::sqrt(1.0 * 11.0 / (144.0 * 13.0)), 1e-15);
  const auto m = binomial_fraction(500.0, 1000.0);
  EXPECT_NEAR(m.sigma, std::sqrt(0.25 / 1000.0), 5e-5);  // -> sqrt(p(1-p)/n) for large n
  EXPECT_THROW(binomial_fraction(3.0, 2.0), std::invalid_argument);
  EXPECT_THROW(binomial_fraction(0.0, 0.0), std::invalid_argument);
}

TEST(LogisticLaw, RecoversAnchorsAndInverse) {
  // logit p = -3 + 1.7 ln x, 5000 trials per point
  Rng rng(10);
  std::vector<double> x, k, n;
  for (double xi : {0.7, 1.5, 3.0, 7.3, 15.0, 40.0, 70.0}) {
    const double p = 1.0 / (1.0 + std::exp(3.0 - 1.7 * std::log(xi)));
    x.push_back(xi);
    n.push_back(5000.0);
    k.push_back(rng.binomial(p, 5000));
  }
  const auto law = fit_logistic_law(x, k, n);
  EXPECT_NEAR(law.line.intercept, -3.0, 3.0 * std::sqrt(law.line.var_intercept));
  EXPECT_NEAR(law.line.slope, 1.7, 3.0 * std::sqrt(law.line.var_slope));
  const auto half = law.inverse(0.5);
  EXPECT_NEAR(half.value, std::exp(3.0 / 1.7), 3.0 * half.sigma);
  EXPECT_NEAR(law.probability(half.value), 0.5, 1e-12);
}

TEST(WeightedMean, StandardErrorAndInflation) {
  const std::vector<double> v{1.0, 1.0, 1.0, 1.0}, s{0.2, 0.2, 0.2, 0.2};
  const auto m = weighted_mean(v, s);
  EXPECT_DOUBLE_EQ(m.value, 1.0);
  EXPECT_NEAR(m.sigma, 0.1, 1e-15);
  const std::vector<double> spread{0.0, 2.0}, s2{0.1, 0.1};
  EXPECT_NEAR(weighted_mean(spread, s2).sigma, 1.0, 1e-12);  // scatter, not the claimed 0.07
}

// psi(v_n) from binned counts: Rayleigh P_C, psi of the paper at Ad = 6.4.
std::vector<TransferFunctionBin> synthetic_bins(Rng& rng, double adhesion, unsigned collisions) {
  const auto psi = TransferFunction::from_laws(adhesion, SlopeLaw{}, OnsetVelocityLaw{});
  const double width = 0.01, sigma = 0.262 / std::sqrt(2.0);
  std::vector<double> lo, hi, nc, nb;
  for (int i = 0; i < 100; ++i) {
    lo.push_back(i * width);
    hi.push_back((i + 1) * width);
    nc.push_back(0);
    nb.push_back(0);
  }
  for (unsigned c = 0; c < collisions; ++c) {
    const double v = rng.rayleigh(sigma);
    const auto i = static_cast<std::size_t>(v / width);
    if (i >= lo.size()) continue;
    nc[i] += 1;
    if (gsl_rng_uniform(rng.r.get()) < psi(v)) nb[i] += 1;
  }
  return measure_transfer_function(lo, hi, nc, nb, "synthetic");
}

TEST(TransferFunctionFit, RecoversBreakpointsWithinUncertainty) {
  Rng rng(11);
  const double ad = 6.4;
  const double vc1 = OnsetVelocityLaw{}(ad), slope = SlopeLaw{}(ad);
  std::vector<double> pv, ps;
  int converged = 0;
  for (int rep = 0; rep < 60; ++rep) {
    const auto bins = synthetic_bins(rng, ad, 20000);
    const auto fit = fit_transfer_function(bins, "synthetic");
    pv.push_back((fit.vc1.value - vc1) / fit.vc1.sigma);
    ps.push_back((fit.slope.value - slope) / fit.slope.sigma);
    if (!fit.converged) continue;
    ++converged;
    for (std::size_t i : fit.linear_bins) {  // the linear part never reaches outside the fitted ramp
      EXPECT_GE(bins[i].v_lo, fit.vc1.value - 1e-12);
      EXPECT_LE(bins[i].v_hi, fit.vc2.value + 1e-12);
    }
  }
  EXPECT_GE(converged, 50);  // an edge bin may flip in and out of the ramp; then the common bins are used
  const auto sv = stats(pv), ss = stats(ps);
  std::cout << "psi fit pulls at Ad = 6.4: v_C1 " << sv.mean << " +- " << sv.spread << ", slope " << ss.mean << " +- " << ss.spread
            << "\n";
  EXPECT_NEAR(sv.mean, 0.0, 0.45);
  EXPECT_NEAR(ss.mean, 0.0, 0.45);
  EXPECT_LT(sv.spread, 1.35);
  EXPECT_LT(ss.spread, 1.35);
}

TEST(TransferFunctionFit, SteepRampAtSmallAdhesion) {
  Rng rng(12);
  const auto bins = synthetic_bins(rng, 0.64, 30000);
  const auto fit = fit_transfer_function(bins, "synthetic");
  EXPECT_NEAR(fit.slope.value, SlopeLaw{}(0.64), 3.0 * fit.slope.sigma);
  EXPECT_NEAR(fit.vc1.value, OnsetVelocityLaw{}(0.64), 3.0 * fit.vc1.sigma);
  EXPECT_GE(fit.linear_bins.size(), 8u);
}

TEST(TransferFunctionFit, ErrorsNameTheData) {
  const std::vector<double> lo{0.0, 0.1}, hi{0.1, 0.2}, nc{10, 10}, nb{0, 10};
  const auto bins = measure_transfer_function(lo, hi, nc, nb, "run X");
  try {
    fit_transfer_function(bins, "run X");
    FAIL() << "expected an error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("run X"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("0 < psi < 1"), std::string::npos) << e.what();
  }
  const std::vector<double> too_many{10, 11};
  EXPECT_THROW(measure_transfer_function(lo, hi, nc, too_many, "run X"), std::invalid_argument);
}

}  // namespace
}  // namespace agglo::model
