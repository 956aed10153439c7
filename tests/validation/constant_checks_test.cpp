// The fitted constants against the paper's (validation/checks/constant_checks.hpp) on hand-made
// calibration reports: a fit within max(3 sigma, 0.3 |paper|) passes, one outside fails, a law the
// runs could not fit and a regime boundary the runs do not bracket are "not run", and
// Gamma(1,1)/Gamma_0 is compared at the paper's Stokes numbers only.
#include "validation/checks/constant_checks.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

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

TEST(ConstantChecks, FitsPassWithinTheToleranceAndFailOutside) {
  m::CalibrationReport rep;
  rep.slope_law = m::LogarithmicLaw{{2.5, 0.01}, {13.5, 0.1}, {}};  // |2.5 - 2.1| = 0.4 <= 0.3 * 2.1 = 0.63
  rep.doublet_law = m::ExponentialLaw{{150.0, 1.0}, {0.12, 0.001}, {}};  // |150 - 86| = 64 > 25.8
  CheckTable table;
  check_fitted_constants(table, rep);
  const auto* a = find_check(table, "slope coefficient a");
  ASSERT_NE(a, nullptr);
  EXPECT_EQ(a->reference, 2.1);
  EXPECT_NEAR(a->tolerance, 0.63, 1e-12);
  EXPECT_TRUE(a->pass);
  const auto* ad0 = find_check(table, "slope reference Ad_0");
  ASSERT_NE(ad0, nullptr);
  EXPECT_EQ(ad0->reference, 13.0);
  EXPECT_TRUE(ad0->pass);
  const auto* c = find_check(table, "f_br(2) prefactor C");
  ASSERT_NE(c, nullptr);
  EXPECT_EQ(c->reference, 86.0);
  EXPECT_FALSE(c->pass);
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
  EXPECT_EQ(table.failures(), 1u);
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

TEST(ConstantChecks, RegimeBoundariesNeedRunsThatBracketThem) {
  {  // the law crosses p_S = 0.05 at Ad_n = 1.5 and (beta = 2) p_S = 0.95 at 1.5 * 19 = 28.5
    auto rep = runs_spanning(0.5, 60.0);
    rep.sticking_law = logistic_through(1.5, 2.0);
    CheckTable table;
    check_regime_boundaries(table, rep);
    ASSERT_EQ(table.checks().size(), 2u);
    EXPECT_NEAR(table.checks()[0].measured, 1.5, 1e-9);
    EXPECT_TRUE(table.checks()[0].pass);
    EXPECT_NEAR(table.checks()[1].measured, 28.5, 1e-9);  // |28.5 - 35| = 6.5 <= 10.5
    EXPECT_TRUE(table.checks()[1].pass);
  }
  {  // the law crosses p_S = 0.05 at Ad_n = 3: outside 0.3 * 1.5
    auto rep = runs_spanning(0.5, 60.0);
    rep.sticking_law = logistic_through(3.0, 2.0);
    CheckTable table;
    check_regime_boundaries(table, rep);
    EXPECT_FALSE(table.checks()[0].pass);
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

TEST(ConstantChecks, KernelRatioAtThePapersStokesNumbers) {
  m::CalibrationReport rep;
  rep.runs.resize(2);
  rep.runs[0].stokes = 5.9;  // within 5 % of 5.8
  rep.runs[0].kernel_ratio = m::Estimate{11.0, 0.1};
  rep.runs[1].stokes = 3.5;  // no paper value there
  rep.runs[1].kernel_ratio = m::Estimate{30.0, 0.1};
  CheckTable table;
  check_kernel_ratios(table, {}, rep);
  ASSERT_EQ(table.checks().size(), 1u);
  EXPECT_EQ(table.checks()[0].name, "Gamma(1,1)/Gamma_0 at St = 5.8 (1 run)");
  EXPECT_EQ(table.checks()[0].reference, 11.1);
  EXPECT_TRUE(table.checks()[0].pass);
  EXPECT_EQ(table.skipped().size(), 3u);  // St = 1.4, 2.9, 12

  rep.runs[0].kernel_ratio = m::Estimate{20.0, 0.1};
  CheckTable failing;
  check_kernel_ratios(failing, {}, rep);
  EXPECT_FALSE(failing.checks()[0].pass);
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
