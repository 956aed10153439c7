// Lubrication (dem/lubrication.hpp, eq:lubrication): the 1/h law and its range, the analytic velocity
// loss Δv = (6πμR²/m*) ln(h_max/h_min) across the film, and its effect on the restitution coefficient.
#include "dem/lubrication.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "dem/collision_experiment.hpp"
#include "dem/contact.hpp"

namespace agglo::dem {
namespace {

double sphere_mass(double r, double rho) { return 4.0 / 3.0 * std::numbers::pi * r * r * r * rho; }

TEST(LubricationLaw, PapersFormForEqualSpheresAndOneOverGap) {
  const double mu = 1e-3, r = 0.01, rate = -0.1;
  for (double h : {2e-6, 1e-5, 1e-4}) {
    // eq:lubrication: F = −(3πμ r_p²/(2h)) dh/dt for equal spheres (R = r_p/2).
    EXPECT_NEAR(lubrication_force(mu, 0.5 * r, h, rate), -3.0 * std::numbers::pi * mu * r * r / (2.0 * h) * rate, 1e-15);
    EXPECT_GT(lubrication_force(mu, 0.5 * r, h, rate), 0.0);  // repulsive while approaching
    EXPECT_LT(lubrication_force(mu, 0.5 * r, h, -rate), 0.0);  // attractive while separating
  }
  // Diverges like 1/h: F·h is constant.
  EXPECT_NEAR(lubrication_force(mu, 0.005, 1e-6, rate) * 1e-6, lubrication_force(mu, 0.005, 1e-4, rate) * 1e-4, 1e-18);
  EXPECT_THROW(lubrication_force(mu, 0.005, 0.0, rate), std::invalid_argument);
}

TEST(LubricationLaw, ActsOnlyBetweenHminAndHmaxOutOfContact) {
  ContactParameters p;
  p.surface_energy = 0.0;
  const PairInteraction pair(p);
  const double r = 0.01, m = sphere_mass(r, 100.0);
  const PairScales s = pair.scales(r, r);
  auto force_at = [&](double gap) {
    ContactHistory h;
    PairForces f;
    const BodyKinematics a{Vec3::Zero(), Vec3(0.1, 0, 0), Vec3::Zero(), r, m};
    const BodyKinematics b{Vec3(2 * r + gap, 0, 0), Vec3::Zero(), Vec3::Zero(), r, m};
    pair.evaluate(a, b, b.position, h, 0.0, 1e-6, f);
    return -f.force_on_i.x();  // repulsive component
  };
  EXPECT_EQ(force_at(1.01 * s.max_gap), 0.0);
  EXPECT_NEAR(force_at(0.5 * s.max_gap), lubrication_force(p.fluid_viscosity, 0.5 * r, 0.5 * s.max_gap, -0.1), 1e-15);
  EXPECT_NEAR(force_at(1.01 * s.min_gap), lubrication_force(p.fluid_viscosity, 0.5 * r, 1.01 * s.min_gap, -0.1), 1e-12);
  // Unequal spheres: the reduced radius and r_p → 2R in the gap limits.
  const PairScales u = pair.scales(0.01, 0.005);
  EXPECT_NEAR(u.max_gap, 0.01 * 2.0 * (0.01 * 0.005 / 0.015), 1e-18);
  p.lubrication = false;
  const PairInteraction dry(p);
  ContactHistory h;
  PairForces f;
  const BodyKinematics a{Vec3::Zero(), Vec3(0.1, 0, 0), Vec3::Zero(), r, m};
  const BodyKinematics b{Vec3(2 * r + 0.5 * s.max_gap, 0, 0), Vec3::Zero(), Vec3::Zero(), r, m};
  dry.evaluate(a, b, b.position, h, 0.0, 1e-6, f);
  EXPECT_EQ(f.force_on_i.norm(), 0.0);
}

// Approach from beyond h_max to h_min under lubrication alone: the normal speed at h_min (recorded
// with the collision event) is v0 − Δv; below v0 = Δv the film stops the approach before contact.
TEST(LubricationFilm, AnalyticVelocityLossAcrossTheFilm) {
  CollisionSetup setup;
  setup.contact.surface_energy = 0.0;
  setup.contact.restitution = 0.5;
  setup.time_step = 2.5e-7;  // resolve ∫dh/h near h_min, where h changes fastest relative to itself
  const double r = setup.radius, m = sphere_mass(r, setup.density);
  const PairInteraction pair(setup.contact);
  const PairScales s = pair.scales(r, r);
  const double dv = lubrication_velocity_loss(setup.contact.fluid_viscosity, 0.5 * r, 0.5 * m, s.max_gap, s.min_gap);
  for (double v0 : {1.5 * dv, 3.0 * dv, 10.0 * dv}) {
    setup.normal_impact_speed = v0;
    const CollisionResult res = run_collision(setup);
    ASSERT_TRUE(res.contact_formed) << v0;
    EXPECT_NEAR(res.impact_normal_velocity, v0 - dv, 0.01 * (v0 - dv)) << "v0/dv = " << v0 / dv;
  }
  setup.normal_impact_speed = 0.9 * dv;
  EXPECT_EQ(run_collision(setup).outcome, CollisionOutcome::no_contact);
}

// Hertz contact (restitution independent of speed) inside the film: v_out = e0 (v0 − Δv) − Δv, so
// e = e0 − (1 + e0) Δv / v0: lubrication reduces the restitution, the more the slower the impact.
TEST(LubricationFilm, ReducesTheRestitutionAsPredicted) {
  CollisionSetup setup;
  setup.contact.surface_energy = 0.0;
  setup.contact.restitution = 0.8;
  setup.time_step = 1e-6;
  const double r = setup.radius, m = sphere_mass(r, setup.density);
  const PairInteraction pair(setup.contact);
  const PairScales s = pair.scales(r, r);
  const double dv = lubrication_velocity_loss(setup.contact.fluid_viscosity, 0.5 * r, 0.5 * m, s.max_gap, s.min_gap);
  setup.contact.lubrication = false;
  setup.normal_impact_speed = 0.05;
  const double e_dry = run_collision(setup).restitution;
  setup.contact.lubrication = true;
  double previous = 1.0;
  for (double v0 : {20.0 * dv, 8.0 * dv, 4.0 * dv}) {
    setup.normal_impact_speed = v0;
    const CollisionResult res = run_collision(setup);
    ASSERT_EQ(res.outcome, CollisionOutcome::rebound);
    const double predicted = e_dry - (1.0 + e_dry) * dv / v0;
    EXPECT_NEAR(res.restitution, predicted, 0.01 * predicted) << "v0/dv = " << v0 / dv;
    EXPECT_LT(res.restitution, previous);
    previous = res.restitution;
  }
}

}  // namespace
}  // namespace agglo::dem
