// Collision-kernel inputs (model/turbulent_collision.hpp) against numbers they were not built from:
// Saffman & Turner's published kernel constant, the limits St -> 0 (Saffman-Turner) and St -> infinity
// (Abrahamson), the paper's statements about Gamma(1,1)/Gamma_0 beyond its table (Sec. 3.2), and the
// exact gyration radius of two touching spheres.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "model/turbulent_collision.hpp"

using namespace agglo::model;

// Independent number: Saffman & Turner (1956, JFM 1, 16-30) give the zero-inertia collision rate
// as N = 1.294 (r_1 + r_2)^3 n_1 n_2 (epsilon/nu)^(1/2), printed with four digits; with r_1 = r_2 = r_p
// the kernel is 1.294 (2 r_p)^3 (epsilon/nu)^(1/2). Checked for two flows and two radii (the
// printed constant allows 5e-4 relative), and the kernel must not depend on u'.
TEST(TurbulentCollision, SaffmanTurnerPublishedConstant) {
  FlowConditions flow;
  for (double r : {0.01, 0.0075}) {
    for (double eps : {0.0105, 0.2}) {
      flow.dissipation = eps;
      const double published = 1.294 * std::pow(2.0 * r, 3) * std::sqrt(eps / flow.viscosity);
      EXPECT_NEAR(zero_inertia_kernel(r, flow) / published, 1.0, 5e-4) << r << " " << eps;
    }
  }
  FlowConditions faster = flow;
  faster.u_rms = 3.0 * flow.u_rms;
  EXPECT_EQ(zero_inertia_kernel(0.01, faster), zero_inertia_kernel(0.01, flow));
}

// St -> 0: particles follow the fluid and collide at the Saffman-Turner rate, Gamma/Gamma_0 -> 1
// continuously. The paper (Sec. 3.2): the ratio "increases from 1 to ~10 as St increases from 0 to
// ~1 and does not obviously change when St further increases"; checked on a scan, not at the table's
// entries: never below 1, increasing up to St = 5.8, within 10 % of 10.5 from St = 2.9 on.
TEST(TurbulentCollision, KernelRatioFromTheZeroInertiaLimitToThePlateau) {
  const auto table = paper_kernel_ratio_table();
  EXPECT_NEAR(table(0.0), 1.0, 1e-15);
  EXPECT_NEAR(table(1e-9), 1.0, 1e-8);
  double last = 0.0;
  for (double st = 1e-3; st <= 1e3; st *= 1.05) {
    const double v = table(st);
    EXPECT_GE(v, 1.0) << st;
    if (st <= 5.8) {
      EXPECT_GT(v, last) << st;
    }
    if (st >= 2.9) {
      EXPECT_NEAR(v, 10.5, 1.05) << st;
    }
    last = v;
  }
}

// St -> infinity: Abrahamson (1975, Chem. Eng. Sci. 30, 1371) gives the kernel of particles with
// uncorrelated Gaussian velocities, Gamma_A = 2^(3/2) pi^(1/2) (2 r_p)^2 (v_1'^2 + v_2'^2)^(1/2), with
// v' the one-component rms of the particle velocity and no clustering (g = 1). Particles are no faster
// than the fluid (v' <= u'), so Gamma_A(v' = u') bounds the collision rate of ballistic particles;
// the plateau the model holds above St = 12 must lie below it in the paper's flow (there
// Gamma_A/Gamma_0 = 4 sqrt(pi) u' / (1.294 (2 r_p) (epsilon/nu)^(1/2)) = 23.7 at r_p = 0.01).
TEST(TurbulentCollision, PlateauBelowTheAbrahamsonLimit) {
  const auto table = paper_kernel_ratio_table();
  const FlowConditions flow;
  const double r = 0.01, d = 2.0 * r;
  const double abrahamson = std::pow(2.0, 1.5) * std::sqrt(M_PI) * d * d * std::sqrt(2.0) * flow.u_rms;
  const double gamma0 = 1.294 * d * d * d * std::sqrt(flow.dissipation / flow.viscosity);
  EXPECT_NEAR(abrahamson / gamma0, 23.7, 0.1);
  for (double st : {12.0, 40.0, 1e3}) EXPECT_LT(table(st) * zero_inertia_kernel(r, flow), abrahamson) << st;
}

// Between the paper's St the ratio lies between its neighbours (7.0, 10.2, 11.1, 11.0 at St = 1.4, 2.9,
// 5.8, 12, Sec. 3.2, typed here from the paper's text) and follows its law, linear in ln St: at a
// fraction w of the way in ln St, (1 - w) y_i + w y_i+1.
TEST(TurbulentCollision, KernelRatioBetweenThePapersStokesNumbers) {
  const auto table = paper_kernel_ratio_table();
  const double st[] = {1.4, 2.9, 5.8, 12.0}, ratio[] = {7.0, 10.2, 11.1, 11.0};
  for (int i = 0; i < 3; ++i) {
    for (double w : {0.2, 0.5, 0.8}) {
      const double s = std::exp((1 - w) * std::log(st[i]) + w * std::log(st[i + 1]));
      EXPECT_NEAR(table(s), (1 - w) * ratio[i] + w * ratio[i + 1], 1e-12) << s;
      EXPECT_GE(table(s), std::min(ratio[i], ratio[i + 1]));
      EXPECT_LE(table(s), std::max(ratio[i], ratio[i + 1]));
    }
  }
  EXPECT_TRUE(table.covers(5.8));
  EXPECT_FALSE(table.covers(0.5));
}

// Lubrication slows low-St collisions (Sec. 3.2): vbar_n increases with St up to the table's top.
TEST(TurbulentCollision, MeanImpactVelocitySlowerAtLowInertia) {
  const auto v = paper_mean_impact_velocity_table();
  double last = 0.0;
  for (double st = 0.1; st <= 5.8; st *= 1.1) {
    EXPECT_GT(v(st), last) << st;
    last = v(st);
  }
}

// Independent number: two touching spheres of radius r have R_g^2 = (3/5) r^2 + r^2 = (8/5) r^2 (each
// sphere's own 3/5 r^2 plus its centre's distance r from the pair's centre). The fractal law with the
// default D_f = 1.8, k_f = 1.3 must give it within 1 %. For large i, R_g ~ i^(1/D_f).
TEST(TurbulentCollision, GyrationRadius) {
  EXPECT_DOUBLE_EQ(gyration_radius(1, 0.01, 1.8, 1.3), 0.01);
  EXPECT_NEAR(gyration_radius(2, 0.01, 1.8, 1.3) / 0.01, std::sqrt(1.6), 0.01 * std::sqrt(1.6));
  EXPECT_NEAR(gyration_radius(8000, 1.0, 1.8, 1.3) / gyration_radius(1000, 1.0, 1.8, 1.3), std::pow(8.0, 1.0 / 1.8), 1e-12);
  EXPECT_THROW(gyration_radius(0, 0.01, 1.8, 1.3), std::invalid_argument);
  EXPECT_THROW(gyration_radius(3, 0.01, -1.0, 1.3), std::invalid_argument);
}

// S_12 = ((R(1) + R(2))/(2 r_p))^2 of the kernel Gamma ∝ R_ij^2. Independent numbers: the paper's
// collision spheres with D_f = 1.8, k_f = 1.3 (R(2) = (2/1.3)^(1/1.8) r_p = 1.2706 r_p) give 1.2886;
// compact spheres of the same volume (D_f = 3, k_f = 1: R(2) = 2^(1/3) r_p) 1.2768; the touching
// pair's own extent, R(2) = 2 r_p (D_f = 1, k_f = 1), gives 9/4.
TEST(TurbulentCollision, SingletDoubletRatioOfTheCollisionRadius) {
  EXPECT_NEAR(singlet_doublet_ratio(1.8, 1.3), 0.25 * std::pow(1.0 + std::pow(2.0 / 1.3, 1.0 / 1.8), 2.0), 1e-14);
  EXPECT_NEAR(singlet_doublet_ratio(1.8, 1.3), 1.2886, 1e-4);
  EXPECT_NEAR(singlet_doublet_ratio(3.0, 1.0), 0.25 * std::pow(1.0 + std::cbrt(2.0), 2.0), 1e-14);
  EXPECT_DOUBLE_EQ(singlet_doublet_ratio(1.0, 1.0), 2.25);
  // The inverse gives back the prefactor, and its S_12 is the one asked for.
  for (double s12 : {1.1, 1.29, 1.74, 2.25, 3.0}) {
    const double kf = prefactor_for_singlet_doublet_ratio(s12, 1.8);
    EXPECT_NEAR(singlet_doublet_ratio(1.8, kf), s12, 1e-12 * s12) << s12;
  }
  EXPECT_NEAR(prefactor_for_singlet_doublet_ratio(2.25, 1.0), 1.0, 1e-14);
  EXPECT_THROW(prefactor_for_singlet_doublet_ratio(1.0, 1.8), std::invalid_argument);
  EXPECT_THROW(prefactor_for_singlet_doublet_ratio(0.8, 1.8), std::invalid_argument);
  EXPECT_THROW(prefactor_for_singlet_doublet_ratio(1.5, 0.0), std::invalid_argument);
  EXPECT_THROW((CollisionRadiusLaw{3.5, 1.3}.validate()), std::invalid_argument);
  EXPECT_THROW((CollisionRadiusLaw{1.8, 0.0}.validate()), std::invalid_argument);
  EXPECT_NO_THROW(CollisionRadiusLaw{}.validate());
}
