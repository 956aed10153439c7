// Collision-kernel inputs: Gamma_0, the paper's Gamma(1,1)/Gamma_0 table, gyration radii.
#include <gtest/gtest.h>

#include <cmath>

#include "model/turbulent_collision.hpp"

using namespace agglo::model;

TEST(TurbulentCollision, SaffmanTurnerKernel) {
  const FlowConditions flow;
  // (8 pi eps / 15 nu)^(1/2) (2 r)^3 = sqrt(17.593) * 8e-6 at r = 0.01.
  EXPECT_NEAR(zero_inertia_kernel(0.01, flow), std::sqrt(8.0 * M_PI * 0.0105 / 0.015) * 8e-6, 1e-18);
  // Gamma_0 scales as r^3 (Saffman & Turner 1956).
  EXPECT_NEAR(zero_inertia_kernel(0.02, flow) / zero_inertia_kernel(0.01, flow), 8.0, 1e-12);
}

// The table's law, not its entries: the zero-inertia limit (Gamma -> Gamma_0 as St -> 0, Saffman &
// Turner), linear in ln St between entries (at a geometric midpoint the mean of its neighbours),
// held constant beyond the last one.
TEST(TurbulentCollision, KernelRatioLaw) {
  const auto table = paper_kernel_ratio_table();
  EXPECT_DOUBLE_EQ(table(0.0), 1.0);
  const double lo = table(2.9), hi = table(5.8);
  EXPECT_NEAR(table(std::sqrt(2.9 * 5.8)), 0.5 * (lo + hi), 1e-12);
  EXPECT_NEAR(table(2.9 * std::pow(2.0, 0.25)), 0.75 * lo + 0.25 * hi, 1e-12);
  EXPECT_DOUBLE_EQ(table(40.0), table(12.0));
  EXPECT_DOUBLE_EQ(table(1e3), table(12.0));
  EXPECT_TRUE(table.covers(5.8));
  EXPECT_FALSE(table.covers(0.5));
}

TEST(TurbulentCollision, MeanImpactVelocitySlowerAtLowInertia) {
  const auto v = paper_mean_impact_velocity_table();
  EXPECT_LT(v(1.4), v(5.8));  // lubrication slows low-St collisions (Sec. 3.2)
  EXPECT_LT(v(0.5), v(1.4));
}

TEST(TurbulentCollision, GyrationRadius) {
  EXPECT_DOUBLE_EQ(gyration_radius(1, 0.01, 1.8, 1.3), 0.01);
  // Default fractal law gives the exact doublet value sqrt(8/5) r_p within 1 %.
  EXPECT_NEAR(gyration_radius(2, 0.01, 1.8, 1.3) / 0.01, std::sqrt(1.6), 0.01 * std::sqrt(1.6));
  // R_g ~ i^(1/D_f)
  EXPECT_NEAR(gyration_radius(1000, 1.0, 2.0, 1.0), std::sqrt(1000.0), 1e-12);
  EXPECT_THROW(gyration_radius(0, 0.01, 1.8, 1.3), std::invalid_argument);
  EXPECT_THROW(gyration_radius(3, 0.01, -1.0, 1.3), std::invalid_argument);
}
