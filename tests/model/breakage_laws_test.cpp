// Empirical and shear breakage laws (eq_fbr_vs_adn, eq_fbr_vs_A, eq_fbr_sh, eq_fbr_ratio).
#include <gtest/gtest.h>

#include <cmath>

#include "model/breakage_laws.hpp"

using namespace agglo::model;

TEST(BreakageLaws, DoubletExponentialLaw) {
  const DoubletBreakageLaw law;
  EXPECT_NEAR(law.normalised(0.0), 86.0, 1e-12);
  EXPECT_NEAR(law.normalised(7.3), 86.0 * std::exp(-0.876), 1e-12);
  // f = 86 e^{-0.12 Ad_n} r^3 n1 / tau_k, linear in n(1) and in r_p^3 (fig_rpnpscaling b).
  const double f = law.rate(7.3, 0.01, 160.0, 0.31);
  EXPECT_NEAR(f, law.normalised(7.3) * 1e-6 * 160.0 / 0.31, 1e-15);
  EXPECT_NEAR(law.rate(7.3, 0.01, 80.0, 0.31), 0.5 * f, 1e-15);
}

TEST(BreakageLaws, SizeLawIsLinearInSize) {
  const SizeBreakageLaw law;
  EXPECT_NEAR(law.zeta(1.0), 0.012, 1e-15);
  EXPECT_NEAR(law.zeta(10.0), 0.012 * std::pow(10.0, -0.81), 1e-15);
  const double g = 1.0 / 0.31;
  EXPECT_EQ(law.rate(1, 5.0, g), 0.0);
  const double f2 = law.rate(2, 5.0, g), f3 = law.rate(3, 5.0, g), f10 = law.rate(10, 5.0, g);
  EXPECT_NEAR(f3 - f2, (f10 - f2) / 8.0, 1e-15);
  EXPECT_NEAR(f10 / g, law.zeta(5.0) * 10.0, 1e-15);
  EXPECT_THROW(law.zeta(0.0), std::domain_error);
}

TEST(BreakageLaws, ShearLaw) {
  const ShearBreakageLaw law;
  EXPECT_EQ(law.alpha(0.2), 4.8);
  EXPECT_EQ(law.alpha(3.0), 1.8);
  EXPECT_NEAR(law.alpha(1.0) * 1.0, 2.55, 1e-12);  // exponent halfway between 2.4 and 2.7
  // alpha N continuous and increasing through the transition.
  double last = 0.0;
  for (double n = 0.01; n < 3.0; n += 0.01) {
    EXPECT_GT(law.alpha(n) * n, last);
    last = law.alpha(n) * n;
  }
  EXPECT_NEAR(law.rate(0.0, 0.31), 1.0 / 0.31, 1e-12);
  // N = F_C/(6 pi mu r^2 G) with F_C = 3 pi gamma r/2, i.e. gamma/(4 mu r G) = Ad_sh/4.
  EXPECT_NEAR(shear_bond_number(0.4, 0.01, 0.001, 3.2), 0.4 / (4 * 0.001 * 0.01 * 3.2), 1e-9);
}

TEST(BreakageLaws, MechanismRatio) {
  // eq_fbr_ratio with Ad_sh = 4 N: exp(-alpha N)/exp(-0.12 Ad_n)/phi.
  const double r = shear_to_collision_breakage_ratio(1e-3, 1.8, 8.0, 10.0);
  EXPECT_NEAR(r, std::exp(-0.25 * 1.8 * 8.0 + 1.2) / 1e-3, 1e-9 * r);
  EXPECT_THROW(shear_to_collision_breakage_ratio(0.0, 1.8, 8.0, 10.0), std::invalid_argument);
  EXPECT_NEAR(log10_shear_to_collision_breakage_ratio(1e-3, 1.8, 8.0, 10.0), std::log10(r), 1e-12);
  // The paper's particles: Ad_sh ~ 1e4, the ratio underflows but its logarithm does not.
  EXPECT_NEAR(log10_shear_to_collision_breakage_ratio(1e-3, 1.8, 12000.0, 7.3),
              (-0.25 * 1.8 * 12000.0 + 0.12 * 7.3 + std::log(1e3)) / std::log(10.0), 1e-9);
}

TEST(BreakageLaws, LinearVerificationLaw) {
  EXPECT_EQ(linear_breakage_rate(1, 2.0), 0.0);
  EXPECT_EQ(linear_breakage_rate(5, 2.0), 8.0);
}
