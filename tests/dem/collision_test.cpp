// Adhesive collision experiments (dem/collision_experiment.hpp): the sticking threshold against the
// analytic JKR energy balance, its scaling v_c ∝ γ^{5/6} r^{−5/6} E^{−1/3} ρ^{−1/2}, a bonded doublet
// at rest, doublet breakage, and the time-step convergence of the restitution coefficient in dt_C.
#include "dem/collision_experiment.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <numbers>
#include <vector>

#include "dem/jkr.hpp"

namespace agglo::dem {
namespace {

double sphere_mass(double r, double rho) { return 4.0 / 3.0 * std::numbers::pi * r * r * r * rho; }

// Work of the attractive JKR branch from δ = 0 to the pull-off at δ = −δ_C:
// W = F_C δ_C ∫ 4(â^{3/2} − â³) dΔ/dâ dâ over â ∈ [6^{−2/3}, (2/3)^{2/3}], with the antiderivative
// 6^{1/3}·4·[(4/3)â^{7/2} − â²/3 − (4/5)â⁵] (integrated by hand from eq:delta_a and eq:dem_a).
double pull_off_work(const JkrScales& s) {
  auto antiderivative = [](double a) { return 4.0 / 3.0 * std::pow(a, 3.5) - a * a / 3.0 - 0.8 * std::pow(a, 5.0); };
  const double lo = std::pow(6.0, -2.0 / 3.0), hi = std::pow(2.0 / 3.0, 2.0 / 3.0);
  return s.pull_off_force * s.critical_overlap * kCubeRootSix * 4.0 * (antiderivative(hi) - antiderivative(lo));
}

CollisionSetup dry_adhesive() {
  CollisionSetup setup;
  setup.contact.lubrication = false;
  setup.contact.surface_energy = 1.0;
  setup.contact.restitution = 0.5;
  return setup;
}

double critical_velocity(const CollisionSetup& setup, double lo, double hi) {
  const SweepResult sweep = sweep_impact_speeds(setup, lo, hi, 8, 2e-4);
  EXPECT_TRUE(sweep.critical_sticking_velocity.has_value()) << "no sticking threshold in [" << lo << ", " << hi << "]";
  return sweep.critical_sticking_velocity.value_or(0.0);
}

// Without damping (e0 = 1) a contact formed at δ = 0 with kinetic energy ½m*v² separates iff that
// energy exceeds the pull-off work W: v_c = √(2W/m*).
TEST(StickingThreshold, ElasticLimitMatchesJkrEnergyBalance) {
  CollisionSetup setup = dry_adhesive();
  setup.contact.restitution = 1.0;  // α(1) = 3e-4: almost no damping
  const double m = sphere_mass(setup.radius, setup.density);
  const PairInteraction pair(setup.contact);
  const JkrScales s = jkr_scales(0.5 * setup.radius, pair.effective_young_modulus(), setup.contact.surface_energy);
  const double analytic = std::sqrt(2.0 * pull_off_work(s) / (0.5 * m));
  const double measured = critical_velocity(setup, 0.5 * analytic, 2.0 * analytic);
  std::cout << "elastic v_c = " << measured << ", analytic " << analytic << "\n";
  EXPECT_NEAR(measured, analytic, 0.01 * analytic);
}

TEST(StickingThreshold, SticksBelowAndReboundsAbove) {
  CollisionSetup setup = dry_adhesive();
  const double vc = critical_velocity(setup, 0.1, 2.0);
  for (double f : {0.3, 0.7, 0.95}) {
    setup.normal_impact_speed = f * vc;
    const CollisionResult r = run_collision(setup);
    EXPECT_EQ(r.outcome, CollisionOutcome::stick) << f;
    EXPECT_GE(r.contact_duration, setup.sticking_time);
    EXPECT_EQ(r.restitution, 0.0);
  }
  double previous = 0.0;
  for (double f : {1.05, 1.5, 3.0}) {
    setup.normal_impact_speed = f * vc;
    const CollisionResult r = run_collision(setup);
    EXPECT_EQ(r.outcome, CollisionOutcome::rebound) << f;
    EXPECT_LT(r.contact_duration, setup.sticking_time);
    EXPECT_GT(r.restitution, previous);  // adhesion matters less the faster the impact
    EXPECT_LT(r.restitution, setup.contact.restitution);
    previous = r.restitution;
  }
}

// Dimensional analysis of the damped JKR impact (the damping ratio is universal with η_N ∝ √(m k_N)):
// v_c ∝ √(F_C δ_C / m*) ∝ γ^{5/6} r^{−5/6} E^{−1/3} ρ^{−1/2}. Fit each exponent over a factor 16.
TEST(StickingThreshold, ScalesWithSurfaceEnergyRadiusModulusAndDensity) {
  const CollisionSetup base = dry_adhesive();
  struct Parameter {
    const char* name;
    double expected;
    double CollisionSetup::*field;  // nullptr: a contact parameter
    double ContactParameters::*contact_field;
  };
  const std::vector<Parameter> parameters = {
      {"surface energy", 5.0 / 6.0, nullptr, &ContactParameters::surface_energy},
      {"radius", -5.0 / 6.0, &CollisionSetup::radius, nullptr},
      {"Young's modulus", -1.0 / 3.0, nullptr, &ContactParameters::young_modulus},
      {"density", -0.5, &CollisionSetup::density, nullptr},
  };
  for (const auto& parameter : parameters) {
    std::vector<double> log_x, log_v;
    for (double factor : {0.25, 1.0, 4.0}) {
      CollisionSetup setup = base;
      double& value = parameter.field ? setup.*(parameter.field) : setup.contact.*(parameter.contact_field);
      value *= factor;
      setup.time_step = 2e-6;  // resolves every variant (the stiffest, lightest one included)
      // Classify by separation itself: long enough for the slowest rebound of the heaviest variant.
      setup.sticking_time = 0.05;
      const double guess = 0.73 * std::pow(factor, parameter.expected);
      log_x.push_back(std::log(factor));
      log_v.push_back(std::log(critical_velocity(setup, 0.4 * guess, 2.5 * guess)));
    }
    // Least-squares slope through the three points.
    const double mx = (log_x[0] + log_x[1] + log_x[2]) / 3, mv = (log_v[0] + log_v[1] + log_v[2]) / 3;
    double sxy = 0, sxx = 0;
    for (int k = 0; k < 3; ++k) {
      sxy += (log_x[k] - mx) * (log_v[k] - mv);
      sxx += (log_x[k] - mx) * (log_x[k] - mx);
    }
    const double slope = sxy / sxx;
    std::cout << "v_c exponent of " << parameter.name << ": " << slope << " (expected " << parameter.expected << ")\n";
    EXPECT_NEAR(slope, parameter.expected, 0.03 * std::abs(parameter.expected)) << parameter.name;
  }
}

// A doublet at rest in a still fluid (lubrication on) stays bonded at the zero-force overlap.
TEST(Doublet, AtRestStaysBondedAtEquilibrium) {
  ContactParameters p;
  p.surface_energy = 1.0;
  const PairInteraction pair(p);
  const double r = 0.01, m = sphere_mass(r, 100.0);
  const PairScales s = pair.scales(r, r);
  const JkrScales jkr = jkr_scales(s.reduced_radius, pair.effective_young_modulus(), p.surface_energy);
  const double bond = 2 * r + s.min_gap - jkr_equilibrium_overlap(jkr);
  SphereBody a, b;
  a.radius = b.radius = r;
  a.mass = b.mass = m;
  a.inertia = b.inertia = 0.4 * m * r * r;
  a.position = Vec3(0.1, 0.2, 0.3);
  b.position = a.position + bond * Vec3(1, 2, 2) / 3.0;
  ContactSystem system(pair, {a, b});
  ContactHistory h;
  h.in_contact = true;
  system.set_history(0, 1, h);
  for (int k = 0; k < 20000; ++k) system.step(6.25e-6);  // 0.125 = 25 τ_C
  const auto& bodies = system.bodies();
  EXPECT_TRUE(system.history(0, 1).in_contact);
  EXPECT_NEAR((bodies[1].position - bodies[0].position).norm(), bond, 1e-12 * r);
  EXPECT_NEAR(system.history(0, 1).overlap, jkr_equilibrium_overlap(jkr), 1e-9 * jkr.critical_overlap);
  EXPECT_LT(bodies[0].velocity.norm() + bodies[1].velocity.norm(), 1e-12);
  EXPECT_NEAR((bodies[0].position - Vec3(0.1, 0.2, 0.3)).norm(), 0.0, 1e-14);
}

TEST(Doublet, SticksWhenSlowAndBreaksWhenFast) {
  CollisionSetup setup = dry_adhesive();
  setup.target = CollisionTarget::doublet;
  setup.normal_impact_speed = 0.2;
  CollisionResult slow = run_collision(setup);
  EXPECT_EQ(slow.outcome, CollisionOutcome::stick);
  EXPECT_FALSE(slow.doublet_broken);
  setup.normal_impact_speed = 4.0;
  setup.time_step = 2e-6;
  CollisionResult fast = run_collision(setup);
  EXPECT_EQ(fast.outcome, CollisionOutcome::breakage);
  EXPECT_TRUE(fast.doublet_broken);
  // Momentum is conserved through the three-body impact.
  const double scale = sphere_mass(setup.radius, setup.density) * setup.normal_impact_speed;
  EXPECT_LT((fast.momentum_after - fast.momentum_before).norm(), 1e-12 * scale);
  // An oblique hit on a doublet lying across the approach spins it and conserves angular momentum.
  setup.doublet_axis = DoubletAxis::across;
  setup.impact_parameter = 0.5;
  setup.normal_impact_speed = 0.2;
  const CollisionResult oblique = run_collision(setup);
  EXPECT_TRUE(oblique.contact_formed);
  EXPECT_LT((oblique.angular_momentum_after - oblique.angular_momentum_before).norm(),
            1e-10 * scale * setup.radius);
}

// Restitution of an adhesive and of a Hertz rebound for dt = 2dt_C … dt_C/16 against a reference at
// dt_C/128. Velocity Verlet is second order between events, but the JKR force jumps when a contact
// forms (0 → −8/9 F_C) and at pull-off (−5/9 F_C → 0) at step boundaries, which makes the scheme
// first order with a phase-dependent (non-monotonic) error; the order is fitted by least squares.
TEST(TimeStepConvergence, RestitutionConvergesInTheCollisionStep) {
  for (bool adhesive : {true, false}) {
    CollisionSetup setup = dry_adhesive();
    if (!adhesive) setup.contact.surface_energy = 0.0;
    setup.normal_impact_speed = 1.5;  // about twice the sticking threshold of the adhesive case
    setup.check_time_step = false;
    auto restitution = [&](double dt) {
      setup.time_step = dt;
      return run_collision(setup).restitution;
    };
    const double dt_c = 6.25e-6;
    const double reference = restitution(dt_c / 128);
    std::vector<double> log_dt, log_error;
    std::cout << (adhesive ? "JKR" : "Hertz") << " restitution " << reference << "; |error| at dt/dt_C =";
    double error_at_dt_c = 0.0, largest_error_ratio = 0.0;
    for (double f : {2.0, 1.0, 0.5, 0.25, 0.125, 0.0625}) {
      const double error = std::abs(restitution(f * dt_c) - reference);
      std::cout << " " << f << ": " << error;
      if (f == 1.0) error_at_dt_c = error;
      log_dt.push_back(std::log(f));
      log_error.push_back(std::log(error));
    }
    for (std::size_t k = 0; k < log_dt.size(); ++k)
      largest_error_ratio = std::max(largest_error_ratio, std::exp(log_error[k] - log_dt[k]) / (error_at_dt_c + 1e-300));
    const double n = static_cast<double>(log_dt.size());
    double mx = 0, my = 0;
    for (std::size_t k = 0; k < log_dt.size(); ++k) mx += log_dt[k] / n, my += log_error[k] / n;
    double sxy = 0, sxx = 0;
    for (std::size_t k = 0; k < log_dt.size(); ++k) {
      sxy += (log_dt[k] - mx) * (log_error[k] - my);
      sxx += (log_dt[k] - mx) * (log_dt[k] - mx);
    }
    const double order = sxy / sxx;
    std::cout << "; fitted order " << order << "\n";
    EXPECT_LT(error_at_dt_c, 0.01 * reference);  // dt_C itself is accurate to 1 %
    EXPECT_GT(order, 0.9);
    // The error is bounded by C·dt over the whole range (first order at least).
    EXPECT_LT(largest_error_ratio, 3.0);
  }
}

}  // namespace
}  // namespace agglo::dem

namespace agglo::dem {
namespace {

// The step bound is the loop's own time limits: a collision never takes more steps than
// collision_budget says, and a setup whose budget exceeds max_steps is refused before it runs.
TEST(CollisionBudget, BoundsTheStepsAndRefusesSetupsBeyondTheCap) {
  for (double speed : {0.02, 0.3, 3.0}) {
    CollisionSetup setup = dry_adhesive();
    setup.contact.lubrication = true;
    setup.normal_impact_speed = speed;
    const CollisionResult r = run_collision(setup);
    EXPECT_LE(static_cast<double>(r.steps), collision_budget(setup).steps) << speed;
  }
  CollisionSetup slow = dry_adhesive();
  slow.normal_impact_speed = 1e-9;
  EXPECT_GT(collision_budget(slow).steps, slow.max_steps);
  EXPECT_THROW(run_collision(slow), std::invalid_argument);
}

TEST(CollisionBudget, StopEndsTheCollisionAndTheSweep) {
  CollisionSetup setup = dry_adhesive();
  int polls = 0;
  setup.stop = [&] { return ++polls > 10; };
  const CollisionResult r = run_collision(setup);
  EXPECT_TRUE(r.interrupted);
  EXPECT_EQ(r.steps, 10u);
  polls = 0;
  setup.stop = [&] { return ++polls > 2000; };
  const SweepResult sweep = sweep_impact_speeds(setup, 0.05, 0.5, 50);
  EXPECT_TRUE(sweep.interrupted);
  EXPECT_LT(sweep.points.size(), 50u);
  for (const auto& p : sweep.points) EXPECT_FALSE(p.result.interrupted);
}

// Resolution of the contact itself: at 1000 U0 (r_p = 0.01, E = 1e6) the contact lasts a handful of
// steps with an overlap beyond r_p; at 0.5 U0 it is resolved.
TEST(CollisionBudget, ContactResolutionLooksAtTheContact) {
  CollisionSetup setup;
  setup.normal_impact_speed = 0.5;
  EXPECT_EQ(contact_resolution(setup, run_collision(setup)), "");
  setup.normal_impact_speed = 1000.0;
  const CollisionResult fast = run_collision(setup);
  EXPECT_GT(fast.max_overlap, setup.radius);
  const std::string why = contact_resolution(setup, fast);
  EXPECT_NE(why.find("fewer than the 50 required"), std::string::npos) << why;
  EXPECT_NE(why.find("beyond the 0.1 r_p"), std::string::npos) << why;
}

}  // namespace
}  // namespace agglo::dem
