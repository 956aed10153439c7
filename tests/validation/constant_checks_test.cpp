// The fitted constants against the paper's (validation/checks/constant_checks.hpp) on hand-made
// calibration reports: a fit within its sigma-based tolerance passes, one twice the tolerance or a
// factor 2 off fails, a law the runs could not fit and a regime boundary the runs do not bracket are
// "not run", and Gamma(1,1)/Gamma_0 is compared at the paper's Stokes numbers only, found by the
// configured St where run.json has one.
#include "validation/checks/constant_checks.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <utility>
#include <vector>

namespace agglo::validation {
namespace {

namespace m = agglo::model;

const ValidationCheck* find_check(const CheckTable& t, const std::string& prefix) {
  for (const auto& c : t.checks())
    if (c.name.rfind(prefix, 0) == 0) return &c;
  return nullptr;
}
const NotRunCheck* find_not_run(const CheckTable& t, const std::string& prefix) {
  for (const auto& c : t.skipped())
    if (c.name.rfind(prefix, 0) == 0) return &c;
  return nullptr;
}

// Tolerance of a fitted constant against the paper's: 3 sqrt(2) sigma (the paper's sigma taken
// equal to the fit's) + half a unit of the paper's last printed digit.
double constant_tolerance(double sigma, double half_digit) { return 3.0 * std::sqrt(2.0) * sigma + half_digit; }

TEST(ConstantChecks, FitsPassWithinTheirSigmaToleranceAndFailOutside) {
  const double ta = constant_tolerance(0.1, 0.05), tc = constant_tolerance(4.0, 0.5);
  m::CalibrationReport rep;
  rep.slope_law = m::LogarithmicLaw{{2.1 + 0.5 * ta, 0.1}, {13.0 - 2.0 * constant_tolerance(0.5, 0.5), 0.5}, {}};
  rep.doublet_law = m::ExponentialLaw{{86.0 * 2.0, 4.0}, {0.12 + 0.9 * constant_tolerance(0.01, 0.005), 0.01}, {}};
  CheckTable table;
  check_fitted_constants(table, rep);
  const auto* a = find_check(table, "slope coefficient a");
  ASSERT_NE(a, nullptr);
  EXPECT_EQ(a->reference, 2.1);
  EXPECT_NEAR(a->tolerance, ta, 1e-12);
  EXPECT_TRUE(a->pass);  // half its tolerance off
  EXPECT_NE(a->source.find("half a unit of the paper's last printed digit"), std::string::npos);
  const auto* ad0 = find_check(table, "slope reference Ad_0");
  ASSERT_NE(ad0, nullptr);
  EXPECT_EQ(ad0->reference, 13.0);
  EXPECT_FALSE(ad0->pass);  // twice its tolerance off
  const auto* c = find_check(table, "f_br(2) prefactor C");
  ASSERT_NE(c, nullptr);
  EXPECT_EQ(c->reference, 86.0);
  EXPECT_NEAR(c->tolerance, tc, 1e-12);
  EXPECT_FALSE(c->pass);  // a factor 2 in the rate
  const auto* k = find_check(table, "f_br(2) exponent k");
  ASSERT_NE(k, nullptr);
  EXPECT_TRUE(k->pass);
  // Not fitted: onset and zeta are not run, with the reason, and not counted.
  const auto* onset = find_not_run(table, "onset prefactor b");
  ASSERT_NE(onset, nullptr);
  EXPECT_NE(onset->reason.find("transfer_function not fitted"), std::string::npos);
  EXPECT_NE(find_not_run(table, "zeta prefactor"), nullptr);
  EXPECT_NE(find_not_run(table, "zeta exponent"), nullptr);
  EXPECT_EQ(find_check(table, "onset prefactor b"), nullptr);
  EXPECT_EQ(table.checks().size(), 4u);
  EXPECT_EQ(table.failures(), 2u);
}

// The zeta law of a run set a factor 2 off in its prefactor fails; one within its sigma passes.
TEST(ConstantChecks, ZetaPrefactorAFactorTwoOffFails) {
  m::CalibrationReport rep;
  rep.zeta_law = m::PowerLaw{{0.024, 0.002}, {-0.81 + 0.02, 0.03}, {}};
  CheckTable table;
  check_fitted_constants(table, rep);
  const auto* z = find_check(table, "zeta prefactor");
  ASSERT_NE(z, nullptr);
  EXPECT_NEAR(z->tolerance, constant_tolerance(0.002, 0.0005), 1e-15);
  EXPECT_FALSE(z->pass);
  const auto* e = find_check(table, "zeta exponent");
  ASSERT_NE(e, nullptr);
  EXPECT_TRUE(e->pass);
}

// logit p = alpha + beta ln Ad_n with p(boundary) at the given Ad_n.
m::LogisticLaw logistic_through(double adn_at_005, double beta) {
  m::LogisticLaw law;
  law.line.slope = beta;
  law.line.intercept = std::log(0.05 / 0.95) - beta * std::log(adn_at_005);
  return law;
}

m::CalibrationReport runs_spanning(double lo, double hi) {
  m::CalibrationReport rep;
  rep.runs.resize(2);
  rep.runs[0].impact_adhesion = lo;
  rep.runs[1].impact_adhesion = hi;
  return rep;
}

// Compared in ln Ad_n with tolerance 3 sigma_ln + ln sqrt(2) (the paper's reading of its runs).
TEST(ConstantChecks, RegimeBoundariesNeedRunsThatBracketThem) {
  {  // the law crosses p_S = 0.05 at Ad_n = 1.5 and (beta = 2) p_S = 0.95 at 1.5 * 19 = 28.5
    auto rep = runs_spanning(0.5, 60.0);
    rep.sticking_law = logistic_through(1.5, 2.0);
    CheckTable table;
    check_regime_boundaries(table, rep);
    ASSERT_EQ(table.checks().size(), 2u);
    EXPECT_NEAR(table.checks()[0].measured, std::log(1.5), 1e-9);
    EXPECT_NEAR(table.checks()[0].reference, std::log(1.5), 1e-12);
    EXPECT_NEAR(table.checks()[0].tolerance, std::log(std::sqrt(2.0)), 1e-12);  // an exact law: no sigma
    EXPECT_TRUE(table.checks()[0].pass);
    EXPECT_NEAR(table.checks()[1].measured, std::log(28.5), 1e-9);  // ln(35/28.5) = 0.21 <= 0.35
    EXPECT_TRUE(table.checks()[1].pass);
  }
  {  // the law crosses p_S = 0.05 at Ad_n = 3: a factor 2 off the paper's 1.5
    auto rep = runs_spanning(0.5, 60.0);
    rep.sticking_law = logistic_through(3.0, 2.0);
    CheckTable table;
    check_regime_boundaries(table, rep);
    EXPECT_FALSE(table.checks()[0].pass);
  }
  {  // the same law from a broad fit: the tolerance widens by 3 sigma_ln, and ln 2 = 0.69 <= 0.80
    auto rep = runs_spanning(0.5, 60.0);
    rep.sticking_law = logistic_through(3.0, 2.0);
    rep.sticking_law->line.var_intercept = 0.09;  // sigma(ln Ad_n) = sigma(alpha)/beta = 0.15
    CheckTable table;
    check_regime_boundaries(table, rep);
    EXPECT_NEAR(table.checks()[0].tolerance, 0.45 + std::log(std::sqrt(2.0)), 1e-9);
    EXPECT_TRUE(table.checks()[0].pass);
  }
  {  // runs in [2, 20]: neither boundary is bracketed
    auto rep = runs_spanning(2.0, 20.0);
    rep.sticking_law = logistic_through(1.5, 2.0);
    CheckTable table;
    check_regime_boundaries(table, rep);
    EXPECT_TRUE(table.checks().empty());
    ASSERT_EQ(table.skipped().size(), 2u);
    EXPECT_NE(table.skipped()[0].reason.find("does not bracket 1.5"), std::string::npos);
    EXPECT_NE(table.skipped()[1].reason.find("does not bracket 35"), std::string::npos);
  }
  {  // no sticking law
    auto rep = runs_spanning(0.5, 60.0);
    CheckTable table;
    check_regime_boundaries(table, rep);
    EXPECT_TRUE(table.checks().empty());
    EXPECT_EQ(table.skipped().size(), 2u);
  }
}

// Tolerance 3 sqrt(2) sigma + 0.05 + the paper's ratio's change between the run's measured St and
// the paper's St.
TEST(ConstantChecks, KernelRatioAtThePapersStokesNumbers) {
  m::CalibrationReport rep;
  rep.runs.resize(2);
  for (auto& r : rep.runs) r.radius = 0.01;
  rep.runs[0].stokes = 5.9;  // within 5 % of 5.8
  rep.runs[0].kernel_ratio = m::Estimate{11.0, 0.1};
  rep.runs[1].stokes = 3.5;  // no paper value there
  rep.runs[1].kernel_ratio = m::Estimate{30.0, 0.1};
  CheckTable table;
  check_kernel_ratios(table, rep);
  ASSERT_EQ(table.checks().size(), 1u);
  EXPECT_EQ(table.checks()[0].name, "Gamma(1,1)/Gamma_0 at St = 5.8 (1 run)");
  EXPECT_EQ(table.checks()[0].reference, 11.1);
  // The paper's table at 5.9: 11.1 - 0.1 ln(5.9/5.8)/ln(12/5.8).
  const double shift = 0.1 * std::log(5.9 / 5.8) / std::log(12.0 / 5.8);
  const double t = 3.0 * std::sqrt(2.0) * 0.1 + 0.05 + shift;
  EXPECT_NEAR(table.checks()[0].tolerance, t, 1e-9);
  EXPECT_TRUE(table.checks()[0].pass);
  EXPECT_EQ(table.skipped().size(), 3u);  // St = 1.4, 2.9, 12

  for (auto [value, pass] : {std::pair{11.1 + 0.5 * t, true}, std::pair{11.1 + 2.0 * t, false}, std::pair{20.0, false}}) {
    rep.runs[0].kernel_ratio = m::Estimate{value, 0.1};
    CheckTable again;
    check_kernel_ratios(again, rep);
    EXPECT_EQ(again.checks()[0].pass, pass) << value;
  }
}

// A run configured at St = 5.8 whose flow measured St = 5.32 (8 % off, outside the 5 % match) is
// found by its configured St; without the configured St (NaN: not in run.json) it is not.
TEST(ConstantChecks, KernelRatioFindsARunByItsConfiguredStokesNumber) {
  m::CalibrationReport rep;
  rep.runs.resize(1);
  rep.runs[0].path = "runs/St5.8-N40000";
  rep.runs[0].radius = 0.01;
  rep.runs[0].stokes = 5.32;
  rep.runs[0].configured_stokes = 5.8;
  rep.runs[0].kernel_ratio = m::Estimate{11.0, 0.2};
  CheckTable table;
  check_kernel_ratios(table, rep);
  ASSERT_EQ(table.checks().size(), 1u);
  EXPECT_EQ(table.checks()[0].name, "Gamma(1,1)/Gamma_0 at St = 5.8 (1 run)");
  // The allowance for the measured St: 11.1 - table(5.32) = 0.9 ln(5.8/5.32)/ln 2.
  const double shift = 0.9 * std::log(5.8 / 5.32) / std::log(2.0);
  EXPECT_NEAR(table.checks()[0].tolerance, 3.0 * std::sqrt(2.0) * 0.2 + 0.05 + shift, 1e-9);
  EXPECT_TRUE(table.checks()[0].pass);

  rep.runs[0].configured_stokes = NAN;
  CheckTable measured_only;
  check_kernel_ratios(measured_only, rep);
  EXPECT_TRUE(measured_only.checks().empty());
  EXPECT_EQ(measured_only.skipped().size(), 4u);
}

// The paper's ratios are at r_p = 0.01: a run at St 2.9 with r_p = 0.0125 (a fig_rpnpscaling run,
// whose ratio differs) is not pooled with the run at the paper's r_p, and alone is not compared.
TEST(ConstantChecks, KernelRatioTakesOnlyRunsAtThePapersRadius) {
  m::CalibrationReport rep;
  rep.runs.resize(2);
  for (auto& r : rep.runs) {
    r.stokes = 2.8;
    r.configured_stokes = 2.9;
  }
  rep.runs[0].radius = 0.01;
  rep.runs[0].kernel_ratio = m::Estimate{10.0, 0.3};
  rep.runs[1].radius = 0.0125;
  rep.runs[1].kernel_ratio = m::Estimate{14.0, 0.3};  // pooled with the first: 12.0, outside the tolerance
  CheckTable table;
  check_kernel_ratios(table, rep);
  ASSERT_EQ(table.checks().size(), 1u);
  EXPECT_EQ(table.checks()[0].name, "Gamma(1,1)/Gamma_0 at St = 2.9 (1 run)");
  EXPECT_EQ(table.checks()[0].measured, 10.0);
  EXPECT_TRUE(table.checks()[0].pass);

  rep.runs.erase(rep.runs.begin());
  CheckTable other_radius_only;
  check_kernel_ratios(other_radius_only, rep);
  EXPECT_TRUE(other_radius_only.checks().empty());
  bool said = false;
  for (const auto& s : other_radius_only.skipped())
    if (s.reason.find("1 at other r_p") != std::string::npos) said = true;
  EXPECT_TRUE(said);
}

TEST(ConstantChecks, PaperLawsForTheReportScripts) {
  const auto j = paper_laws_json();
  EXPECT_EQ(j["slope_coefficient"], 2.1);
  EXPECT_EQ(j["onset_prefactor"], 7.4e-4);
  EXPECT_EQ(j["zeta_exponent"], -0.81);
  EXPECT_EQ(j["sticking_regime_adhesion"], 35.0);
  EXPECT_EQ(j["kernel_ratio"]["stokes"].size(), 4u);
  EXPECT_EQ(j["kernel_ratio"]["gamma11_over_gamma0"][2], 11.1);
  EXPECT_TRUE(fitted_laws_json(m::CalibrationReport{}).empty());
}

}  // namespace
}  // namespace agglo::validation
