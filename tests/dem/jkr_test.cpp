// JKR law (dem/jkr.hpp): the known points of docs/design.md §3, the closed-form inverse of eq:delta_a
// against Newton iteration, the Hertz limit γ → 0 and the damping polynomial α(e0).
#include "dem/jkr.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace agglo::dem {
namespace {

TEST(JkrKnownPoints, DeltaMinusOneIsTheSeparationPoint) {
  const double a = jkr_contact_radius_ratio(-1.0);
  EXPECT_NEAR(a, std::pow(6.0, -2.0 / 3.0), 1e-12);
  EXPECT_NEAR(jkr_force_ratio(a), -5.0 / 9.0, 1e-12);
  EXPECT_NEAR(jkr_contact_radius_ratio_closed_form(-1.0), std::pow(6.0, -2.0 / 3.0), 1e-7);
}

TEST(JkrKnownPoints, ForceMinimumIsMinusPullOffForce) {
  const double a = std::pow(2.0, -2.0 / 3.0);
  EXPECT_NEAR(jkr_force_ratio(a), -1.0, 1e-14);
  // It is the minimum: the force is larger on both sides.
  EXPECT_GT(jkr_force_ratio(a * 1.01), -1.0);
  EXPECT_GT(jkr_force_ratio(a * 0.99), -1.0);
  // ... and it lies at negative overlap, inside the hysteresis branch −1 < Δ < 0.
  EXPECT_LT(jkr_overlap_ratio(a), 0.0);
  EXPECT_GT(jkr_overlap_ratio(a), -1.0);
}

TEST(JkrKnownPoints, ZeroOverlapAndEquilibrium) {
  const double a0 = jkr_contact_radius_ratio(0.0);
  EXPECT_NEAR(a0, std::pow(2.0 / 3.0, 2.0 / 3.0), 1e-14);
  EXPECT_NEAR(jkr_force_ratio(a0), -8.0 / 9.0, 1e-13);
  EXPECT_NEAR(jkr_force_ratio(1.0), 0.0, 1e-15);
  EXPECT_NEAR(jkr_overlap_ratio(1.0), 2.0 / 3.0 * kCubeRootSix, 1e-14);
  EXPECT_NEAR(jkr_contact_radius_ratio(2.0 / 3.0 * kCubeRootSix), 1.0, 1e-14);
}

TEST(JkrInverse, ClosedFormAgreesWithNewtonIteration) {
  for (double delta = -1.0; delta <= 30.0; delta += 0.0173) {
    const double closed = jkr_contact_radius_ratio_closed_form(delta);
    const double newton = jkr_contact_radius_ratio_newton(delta);
    // Near Δ = −1 the root is double (dΔ/dâ = 0), so a perturbation ε of Δ moves â by √ε.
    const double tolerance = delta < -0.99 ? 1e-6 : 1e-11;
    EXPECT_NEAR(closed, newton, tolerance * newton) << "delta = " << delta;
    EXPECT_NEAR(jkr_overlap_ratio(newton), delta, 1e-12 * std::max(1.0, std::abs(delta)));
  }
  for (double delta : {100.0, 1e3, 1e4, 1e6}) {
    const double polished = jkr_contact_radius_ratio(delta);
    EXPECT_NEAR(polished, jkr_contact_radius_ratio_newton(delta), 1e-13 * polished) << delta;
    EXPECT_NEAR(jkr_contact_radius_ratio_closed_form(delta), polished, 1e-6 * polished) << delta;
  }
}

TEST(JkrInverse, WarmStartedNewtonAgreesWithTheReferenceInverse) {
  // Starts as a contact meets them: the previous collision step's value (a small change of Δ),
  // and far-off ones (the first call after a restart from an older checkpoint, an impact).
  for (double delta = -0.98; delta <= 60.0; delta += 0.0311) {
    const double reference = jkr_contact_radius_ratio(delta);
    for (const double start : {reference * (1.0 + 1e-9), reference * 0.97, reference * 1.05, 0.31, 1.0, 6.0}) {
      const double warm = jkr_contact_radius_ratio_from(delta, start);
      EXPECT_NEAR(warm, reference, 2e-15 * reference) << "delta = " << delta << ", start " << start;
    }
    EXPECT_EQ(jkr_contact_radius_ratio_from(delta, 0.0), reference);  // no start: the reference itself
  }
  // At the separation point the root is double; the result is still the branch end.
  EXPECT_NEAR(jkr_contact_radius_ratio_from(-1.0, 0.5), std::pow(6.0, -2.0 / 3.0), 1e-7);
  EXPECT_THROW(jkr_contact_radius_ratio_from(-1.001, 0.5), std::invalid_argument);
}

TEST(JkrInverse, WarmStartedElasticStateMatchesTheClosedFormState) {
  const JkrScales s = jkr_scales(0.005, 5.5e6, 0.4);
  for (double overlap = -0.99 * s.critical_overlap; overlap < 40.0 * s.critical_overlap;
       overlap += 0.37 * s.critical_overlap) {
    const NormalElasticState reference = jkr_elastic_state(s, overlap);
    const NormalElasticState warm = jkr_elastic_state(s, overlap, reference.radius_ratio * 1.02);
    EXPECT_NEAR(warm.radius_ratio, reference.radius_ratio, 1e-14 * reference.radius_ratio);
    EXPECT_NEAR(warm.radius_ratio_root * warm.radius_ratio_root, warm.radius_ratio, 1e-15 * warm.radius_ratio);
    EXPECT_NEAR(warm.force, reference.force, 1e-13 * std::max(s.pull_off_force, std::abs(reference.force)))
        << overlap / s.critical_overlap;
    EXPECT_NEAR(warm.stiffness, reference.stiffness, 1e-14 * reference.stiffness);
    EXPECT_NEAR(warm.contact_radius, reference.contact_radius, 1e-14 * reference.contact_radius);
  }
}

TEST(JkrInverse, RejectsOverlapBelowTheBranch) {
  EXPECT_THROW(jkr_contact_radius_ratio(-1.0001), std::invalid_argument);
}

TEST(JkrScales, FormulasOfDesignSection3) {
  const double R = 0.005, E = 5.0e5, gamma = 2.0;
  const JkrScales s = jkr_scales(R, E, gamma);
  EXPECT_NEAR(s.pull_off_force, 3.0 * std::numbers::pi * gamma * R, 1e-15);
  EXPECT_NEAR(std::pow(s.equilibrium_radius, 3), 9.0 * std::numbers::pi * gamma * R * R / E, 1e-22);
  EXPECT_NEAR(s.critical_overlap, s.equilibrium_radius * s.equilibrium_radius / (2.0 * kCubeRootSix * R), 1e-18);
  // At the pull-off point Δ = −1 the force is −5/9 F_C.
  EXPECT_NEAR(jkr_elastic_state(s, -s.critical_overlap).force, -5.0 / 9.0 * s.pull_off_force, 1e-12);
  // The JKR stiffness at equilibrium from a finite difference of the force.
  const double d_eq = jkr_equilibrium_overlap(s);
  const double h = 1e-4 * s.critical_overlap;
  const double slope = (jkr_elastic_state(s, d_eq + h).force - jkr_elastic_state(s, d_eq - h).force) / (2 * h);
  EXPECT_NEAR(jkr_equilibrium_stiffness(s), slope, 1e-6 * slope);
  EXPECT_NEAR(jkr_elastic_state(s, d_eq).force, 0.0, 1e-12 * s.pull_off_force);
}

TEST(JkrScales, HertzLimitForVanishingSurfaceEnergy) {
  const double R = 0.005, E = 5.0e5, overlap = 2e-5;
  const JkrScales hertz = jkr_scales(R, E, 0.0);
  const NormalElasticState h = jkr_elastic_state(hertz, overlap);
  EXPECT_NEAR(h.force, 4.0 / 3.0 * E * std::sqrt(R) * std::pow(overlap, 1.5), 1e-15);
  EXPECT_EQ(jkr_elastic_state(hertz, -1e-9).force, 0.0);
  // JKR with γ → 0 tends to Hertz (δ ≫ δ_C): relative difference shrinks like (δ_C/δ)^{3/4}.
  double previous = 1.0;
  for (double gamma : {1e-2, 1e-4, 1e-6, 1e-8}) {
    const NormalElasticState j = jkr_elastic_state(jkr_scales(R, E, gamma), overlap);
    const double difference = std::abs(j.force - h.force) / h.force;
    EXPECT_LT(difference, previous);
    previous = difference;
  }
  EXPECT_LT(previous, 1e-3);
}

TEST(DampingPolynomial, ValuesAndRange) {
  EXPECT_NEAR(restitution_damping_alpha(1.0), 0.0, 5e-4);  // elastic limit: (almost) no damping
  EXPECT_NEAR(restitution_damping_alpha(0.5), 0.34066, 1e-4);
  double previous = 10.0;
  for (double e = 0.05; e <= 1.0; e += 0.05) {  // α falls monotonically with e0
    EXPECT_LT(restitution_damping_alpha(e), previous);
    previous = restitution_damping_alpha(e);
  }
  EXPECT_THROW(restitution_damping_alpha(0.0), std::invalid_argument);
  EXPECT_THROW(restitution_damping_alpha(1.1), std::invalid_argument);
}

TEST(HertzDuration, JohnsonFormula) {
  // t = 2.868 (m*²/(R E² v))^{1/5} (Johnson 1985, eq. 11.24).
  const double m = 2e-4, R = 0.005, E = 5e5, v = 0.1;
  EXPECT_NEAR(hertz_contact_duration(m, R, E, v), 2.868 * std::pow(m * m / (R * E * E * v), 0.2), 1e-3 * 2.2e-3);
}

}  // namespace
}  // namespace agglo::dem
