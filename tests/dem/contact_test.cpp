// PairInteraction (dem/contact.hpp): parameter checks, non-adhesive restitution e0, the sliding,
// twisting and rolling limits eqcrit, conservation of momentum and angular momentum in oblique
// contacts with all resistances active, objectivity of the springs, the time-step checks and the
// normal-law keyword.
#include "dem/contact.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

#include "dem/collision_experiment.hpp"
#include "dem/contact_tangential.hpp"
#include "dem/jkr.hpp"

namespace agglo::dem {
namespace {

double sphere_mass(double r, double rho) { return 4.0 / 3.0 * std::numbers::pi * r * r * r * rho; }

std::string message_of(const ContactParameters& p) {
  try {
    p.validate();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(ContactParameters, ValidationNamesTheBadField) {
  ContactParameters p;
  EXPECT_EQ(message_of(p), "");
  p.young_modulus = -1.0;
  EXPECT_NE(message_of(p).find("young_modulus"), std::string::npos);
  p = {};
  p.poisson_ratio = 0.5;
  EXPECT_NE(message_of(p).find("poisson_ratio"), std::string::npos);
  p = {};
  p.restitution = 0.0;
  EXPECT_NE(message_of(p).find("restitution"), std::string::npos);
  p = {};
  p.surface_energy = -0.1;
  EXPECT_NE(message_of(p).find("surface_energy"), std::string::npos);
  p = {};
  p.lubrication_max_gap_factor = 1e-4;
  EXPECT_NE(message_of(p).find("lubrication_max_gap_factor"), std::string::npos);
  EXPECT_THROW(PairInteraction{p}, std::invalid_argument);
}

TEST(ContactParameters, EffectiveModuliFollowEqDeltaEij) {
  ContactParameters p;
  p.young_modulus = 2e6;
  p.poisson_ratio = 0.25;
  const PairInteraction pair(p);
  EXPECT_NEAR(1.0 / pair.effective_young_modulus(), 2.0 * (1 - 0.0625) / 2e6, 1e-18);
  const double g = 2e6 / (2.0 * 1.25);
  EXPECT_NEAR(1.0 / pair.effective_shear_modulus(), 2.0 * (2.0 - 0.25) / g, 1e-18);
}

// Non-adhesive (γ = 0: Hertz), dry, head-on collisions reproduce the prescribed e0 within 1 %
// with the damping mass convention m = 2m* (dem/jkr.hpp).
TEST(NormalRestitution, NonAdhesiveHeadOnReproducesE0) {
  CollisionSetup setup;
  setup.contact.surface_energy = 0.0;
  setup.contact.lubrication = false;
  setup.normal_impact_speed = 0.1;
  for (double e0 : {0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 0.95}) {
    setup.contact.restitution = e0;
    const CollisionResult r = run_collision(setup);
    ASSERT_EQ(r.outcome, CollisionOutcome::rebound) << e0;
    EXPECT_NEAR(r.restitution, e0, 0.01 * e0) << "e0 = " << e0;
  }
  // Hertz: e does not depend on the impact speed.
  setup.contact.restitution = 0.5;
  for (double v : {0.02, 0.5}) {
    setup.normal_impact_speed = v;
    EXPECT_NEAR(run_collision(setup).restitution, 0.5, 0.005) << v;
  }
}

TEST(NormalRestitution, NaiveEffectiveMassWouldNotReproduceE0) {
  // The Hertz impact with η = α√(m k_N) is self-similar with damping parameter α√(m/m*):
  // integrate m* ẍ = −k x^{3/2} − α√(m* k) x^{1/4} ẋ (m = m*) directly to show why 2m* is needed.
  const double alpha = restitution_damping_alpha(0.5);
  double x = 0.0, v = 1.0;
  const double h = 1e-4;
  auto accel = [&](double xx, double vv) { return -std::pow(std::max(xx, 0.0), 1.5) - alpha * std::pow(std::max(xx, 0.0), 0.25) * vv; };
  do {  // velocity Verlet in the scaled variables
    const double a0 = accel(x, v);
    x += h * v + 0.5 * h * h * a0;
    const double vp = v + h * a0;
    v += 0.5 * h * (a0 + accel(x, vp));
  } while (x > 0.0);
  EXPECT_GT(-v, 0.6);  // e ≈ 0.616 instead of 0.5
}

TEST(HertzContact, DurationMatchesJohnsonFormula) {
  CollisionSetup setup;
  setup.contact.surface_energy = 0.0;
  setup.contact.lubrication = false;
  setup.contact.restitution = 1.0;
  setup.normal_impact_speed = 0.1;
  setup.time_step = 6.25e-7;
  const CollisionResult r = run_collision(setup);
  const PairInteraction pair(setup.contact);
  const double m = sphere_mass(setup.radius, setup.density);
  EXPECT_NEAR(r.contact_duration,
              hertz_contact_duration(0.5 * m, 0.5 * setup.radius, pair.effective_young_modulus(), 0.1),
              0.002 * r.contact_duration);
  EXPECT_NEAR(r.restitution, 1.0, 2e-3);
}

// Two equal spheres held at the zero-force JKR overlap (â = 1, F_NE = 0) with a prescribed constant
// relative motion; the resistance must follow the spring–dashpot law until it reaches its eqcrit
// limit and then stay exactly at the limit.
struct LimitFixture : ::testing::Test {
  ContactParameters p;
  double r = 0.01, rho = 100.0;
  PairInteraction* pair = nullptr;
  BodyKinematics bi, bj;
  Vec3 i_to_j;
  JkrScales jkr;
  ContactHistory history;
  void SetUp() override {
    p.surface_energy = 1.0;
    p.restitution = 0.5;
    pair = new PairInteraction(p);
    const double m = sphere_mass(r, rho);
    jkr = jkr_scales(0.5 * r, pair->effective_young_modulus(), p.surface_energy);
    const double h_min = p.lubrication_min_gap_factor * r;
    i_to_j = Vec3(2 * r + h_min - jkr_equilibrium_overlap(jkr), 0, 0);
    bi = {Vec3::Zero(), Vec3::Zero(), Vec3::Zero(), r, m};
    bj = {i_to_j, Vec3::Zero(), Vec3::Zero(), r, m};
    history.in_contact = true;
  }
  void TearDown() override { delete pair; }
};

TEST_F(LimitFixture, SlidingFrictionEngagesAtEqcritA) {
  const double limit = p.friction_coefficient * 2.0 * jkr.pull_off_force;  // F_NE = 0 at â = 1
  const double a = jkr.equilibrium_radius;
  const double k_t = 8.0 * pair->effective_shear_modulus() * a;
  const double m_star = 0.5 * bi.mass;
  const double eta = restitution_damping_alpha(0.5) * std::sqrt(2 * m_star * 4.0 / 3.0 * pair->effective_young_modulus() * a);
  const double u = 1e-2;  // sliding speed of i relative to j along y
  bi.velocity = Vec3(0, u, 0);
  const double dt = 1e-6;
  bool slipped = false;
  for (int k = 1; k < 20000 && !slipped; ++k) {
    PairForces f;
    pair->evaluate(bi, bj, i_to_j, history, k * dt, dt, f);
    const double expected = k_t * u * k * dt + eta * u;
    if (expected < limit * (1 - 1e-9)) {
      EXPECT_FALSE(history.sliding);
      EXPECT_NEAR(f.force_on_i.y(), -expected, 1e-9 * limit) << k;
    } else if (expected > limit * (1 + 1e-9)) {
      EXPECT_TRUE(history.sliding);
      EXPECT_NEAR(f.force_on_i.y(), -limit, 1e-12 * limit);
      slipped = true;
    }
    EXPECT_NEAR(f.force_on_i.x(), 0.0, 1e-9 * limit);  // the normal force vanishes at â = 1
  }
  ASSERT_TRUE(slipped);
  // Continued sliding stays at the limit; reversing the motion unloads the truncated spring at once.
  PairForces f;
  pair->evaluate(bi, bj, i_to_j, history, 1.0, dt, f);
  EXPECT_NEAR(f.force_on_i.norm(), limit, 1e-12 * limit);
  bi.velocity = Vec3(0, -u, 0);
  pair->evaluate(bi, bj, i_to_j, history, 1.0, dt, f);
  EXPECT_FALSE(history.sliding);
  EXPECT_LT(std::abs(f.force_on_i.y()), limit);
}

TEST_F(LimitFixture, TwistingEngagesAtEqcritB) {
  const double a = jkr.equilibrium_radius;
  const double limit = 3.0 * std::numbers::pi * a * (p.friction_coefficient * 2.0 * jkr.pull_off_force) / 16.0;
  const double k_twist = 0.5 * 8.0 * pair->effective_shear_modulus() * a * a * a;
  const double spin = 0.5;
  bi.angular_velocity = Vec3(spin, 0, 0);
  const double dt = 1e-6;
  bool slipped = false;
  for (int k = 1; k < 200000 && !slipped; ++k) {
    PairForces f;
    pair->evaluate(bi, bj, i_to_j, history, k * dt, dt, f);
    EXPECT_NEAR(f.torque_on_i.x(), -f.torque_on_j.x(), 1e-15);
    const double spring_part = k_twist * spin * k * dt;
    if (history.twisting) {
      EXPECT_NEAR(f.torque_on_i.x(), -limit, 1e-12 * limit);
      EXPECT_GT(spring_part, 0.9 * limit);
      slipped = true;
    } else {
      EXPECT_LE(std::abs(f.torque_on_i.x()), limit);
    }
  }
  EXPECT_TRUE(slipped);
}

TEST_F(LimitFixture, RollingEngagesAtEqcritC) {
  // â = 1: M_R,crit = 4 F_C θ_crit R; the rolling displacement at the limit is θ_crit R.
  const double R = 0.5 * r;
  const double limit = 4.0 * jkr.pull_off_force * p.critical_rolling_angle * R;
  const double spin = 0.2;  // i rolls about z; pure rolling velocity v_L = −R Ω × n
  bi.angular_velocity = Vec3(0, 0, spin);
  bj.angular_velocity = Vec3(0, 0, -spin);  // counter-rotating: the contact points do not slide
  const double dt = 1e-6;
  bool slipped = false;
  double rolled_angle_at_slip = 0.0;
  for (int k = 1; k < 200000 && !slipped; ++k) {
    PairForces f;
    pair->evaluate(bi, bj, i_to_j, history, k * dt, dt, f);
    EXPECT_FALSE(history.sliding);
    EXPECT_NEAR(f.force_on_i.norm(), 0.0, 1e-12);  // no sliding velocity: no tangential force
    EXPECT_LE(f.torque_on_i.z(), 0.0);              // resists the rotation of i
    EXPECT_NEAR(f.torque_on_i.z(), -f.torque_on_j.z(), 1e-15);
    EXPECT_LE(std::abs(f.torque_on_i.z()), limit * (1 + 1e-12));
    if (history.rolling) {
      EXPECT_NEAR(std::abs(f.torque_on_i.z()), limit, 1e-12 * limit);
      rolled_angle_at_slip = 2.0 * spin * k * dt;  // relative rotation of the pair
      slipped = true;
    }
  }
  ASSERT_TRUE(slipped);
  // The spring part k_R ζ_R reaches the limit when the relative rolling displacement R·Δθ reaches
  // θ_crit R, less the share of the dashpot.
  EXPECT_LT(rolled_angle_at_slip, p.critical_rolling_angle * 1.0001);
  EXPECT_GT(rolled_angle_at_slip, 0.5 * p.critical_rolling_angle);
}

TEST_F(LimitFixture, SpringsFollowARigidRotationOfThePair) {
  // Load the sliding spring, then rotate the whole configuration rigidly: the spring must turn with
  // the contact frame and keep its length (objectivity).
  bi.velocity = Vec3(0, 1e-4, 0);
  PairForces f;
  for (int k = 0; k < 10; ++k) pair->evaluate(bi, bj, i_to_j, history, 0, 1e-6, f);
  const double loaded = history.sliding_spring.norm();
  ASSERT_GT(loaded, 0.0);
  bi.velocity.setZero();
  const Eigen::AngleAxisd rotation(0.3, Vec3(0, 0, 1));
  pair->evaluate(bi, bj, rotation * i_to_j, history, 0, 0.0, f);
  EXPECT_NEAR(history.sliding_spring.norm(), loaded, 1e-12 * loaded);
  EXPECT_NEAR(history.sliding_spring.dot(rotation * i_to_j), 0.0, 1e-12 * loaded * i_to_j.norm());
}

// Oblique adhesive contacts with spin: sliding, rolling and twisting all act; linear and angular
// momentum (orbital + spin, about the origin) are conserved to round-off.
TEST(ContactConservation, MomentumAndAngularMomentumInObliqueContacts) {
  ContactParameters p;
  p.surface_energy = 1.0;
  p.restitution = 0.5;
  const PairInteraction pair(p);
  const double r1 = 0.01, r2 = 0.007, rho = 100.0;
  auto body = [&](double r, const Vec3& x, const Vec3& v, const Vec3& w) {
    SphereBody b;
    b.radius = r;
    b.mass = sphere_mass(r, rho);
    b.inertia = 0.4 * b.mass * r * r;
    b.position = x;
    b.velocity = v;
    b.angular_velocity = w;
    return b;
  };
  ContactSystem system(pair, {body(r1, Vec3(-0.0171, 0.006, 0.001), Vec3(0.3, 0.02, -0.01), Vec3(20, -5, 30)),
                              body(r2, Vec3(0, 0, 0), Vec3(-0.2, 0, 0.01), Vec3(-10, 40, 5))});
  const Vec3 p0 = system.linear_momentum();
  const Vec3 l0 = system.angular_momentum();
  bool slid = false, rolled = false, twisted = false, touched = false;
  for (int k = 0; k < 4000; ++k) {
    system.step(2e-6);
    const ContactHistory& h = system.history(0, 1);
    touched = touched || h.in_contact;
    slid = slid || h.sliding;
    rolled = rolled || h.rolling;
    twisted = twisted || h.twisting;
  }
  ASSERT_TRUE(touched);
  EXPECT_TRUE(slid);
  EXPECT_TRUE(rolled);
  EXPECT_TRUE(twisted);
  const double p_scale = system.bodies()[0].mass * 0.3;
  EXPECT_LT((system.linear_momentum() - p0).norm(), 1e-13 * p_scale);
  const double l_scale = p_scale * r1 + system.bodies()[0].inertia * 30;
  EXPECT_LT((system.angular_momentum() - l0).norm(), 1e-11 * l_scale);
  EXPECT_LT(system.kinetic_energy(), 0.5 * system.bodies()[0].mass * 0.2);  // dissipation happened
}

TEST(InteractionRange, CoversLubricationAndStretchedContacts) {
  ContactParameters p;
  const PairInteraction pair(p);
  const PairScales s = pair.scales(0.01, 0.01);
  EXPECT_NEAR(s.max_gap, 0.01 * 0.01, 1e-18);  // h_max = 0.01 r_p for equal spheres
  EXPECT_NEAR(s.min_gap, 2e-4 * 0.01, 1e-18);
  EXPECT_GE(pair.interaction_gap(0.01, 0.01), s.max_gap);
  p.surface_energy = 50.0;  // δ_C exceeds h_max: a stretched bond reaches further than lubrication
  const PairInteraction sticky(p);
  const PairScales t = sticky.scales(0.01, 0.01);
  EXPECT_GT(t.critical_overlap, t.max_gap);
  EXPECT_NEAR(sticky.interaction_gap(0.01, 0.01), t.min_gap + t.critical_overlap, 1e-15);
  // Out of range: nothing.
  ContactHistory h;
  PairForces f;
  const BodyKinematics a{Vec3::Zero(), Vec3(1, 0, 0), Vec3::Zero(), 0.01, 1e-4};
  const BodyKinematics b{Vec3(0.021, 0, 0), Vec3::Zero(), Vec3::Zero(), 0.01, 1e-4};
  EXPECT_EQ(sticky.evaluate(a, b, Vec3(0.021, 0, 0), h, 0, 1e-6, f), PairEvent::none);
  EXPECT_EQ(f.force_on_i.norm(), 0.0);
}

TEST(InteractionEvents, HysteresisFormsAtHminAndBreaksAtMinusDeltaC) {
  ContactParameters p;
  p.lubrication = false;
  const PairInteraction pair(p);
  const PairScales s = pair.scales(0.01, 0.01);
  ContactHistory h;
  PairForces f;
  const BodyKinematics a{Vec3::Zero(), Vec3(0.1, 0, 0), Vec3::Zero(), 0.01, 1e-4};
  auto at_gap = [&](double gap, double vx) {
    BodyKinematics b{Vec3(0.02 + gap, 0, 0), Vec3(vx, 0, 0), Vec3::Zero(), 0.01, 1e-4};
    return pair.evaluate(a, b, b.position, h, 0.0, 1e-6, f);
  };
  EXPECT_EQ(at_gap(s.min_gap * 1.01, 0), PairEvent::none);
  EXPECT_FALSE(h.in_contact);
  EXPECT_EQ(at_gap(s.min_gap * 0.99, 0), PairEvent::collision);
  EXPECT_NEAR(h.impact_normal_velocity, 0.1, 1e-15);
  // At rest at δ → 0+ the force on i is attractive (towards j, +x): −F_NE = 8/9 F_C.
  const BodyKinematics a_at_rest{Vec3::Zero(), Vec3::Zero(), Vec3::Zero(), 0.01, 1e-4};
  const BodyKinematics b_at_rest{Vec3(0.02 + s.min_gap * (1 - 1e-9), 0, 0), Vec3::Zero(), Vec3::Zero(), 0.01, 1e-4};
  EXPECT_EQ(pair.evaluate(a_at_rest, b_at_rest, b_at_rest.position, h, 0.0, 1e-6, f), PairEvent::none);
  EXPECT_NEAR(f.force_on_i.x(), 8.0 / 9.0 * s.pull_off_force, 1e-6 * s.pull_off_force);
  // Pulled apart inside the hysteresis branch: still in contact, attractive.
  EXPECT_EQ(at_gap(s.min_gap + 0.9 * s.critical_overlap, 0.1), PairEvent::none);
  EXPECT_TRUE(h.in_contact);
  EXPECT_GT(f.force_on_i.x(), 0.0);
  EXPECT_EQ(at_gap(s.min_gap + 1.01 * s.critical_overlap, 0.1), PairEvent::contact_broken);
  EXPECT_FALSE(h.in_contact);
  // Approaching again through the same gaps does not re-form the contact before h < h_min.
  EXPECT_EQ(at_gap(s.min_gap + 0.5 * s.critical_overlap, 0), PairEvent::none);
  EXPECT_FALSE(h.in_contact);
}

TEST(CollisionTimeStep, DefaultModulusResolvesThePapersRange) {
  ContactParameters p;
  const double dt_c = 6.25e-6, u_rms = 0.28;
  // The paper's particles: r_p = 0.005–0.0125, ρ_p = 10–320, adhesion Ad = γ/(ρ_p u'² r_p) ≤ 13
  // (the range of its fits), impact speeds up to 0.5 for the lightest particles (ρ_p ≤ 20,
  // r_p = 0.005) and up to 1 otherwise (v_n ≤ 0.5 ≈ 2u' in all its runs).
  for (double r : {0.005, 0.01, 0.0125}) {
    for (double rho : {10.0, 20.0, 170.0, 320.0}) {
      for (double ad : {0.05, 1.0, 13.0}) {
        ContactParameters q = p;
        q.surface_energy = ad * rho * u_rms * u_rms * r;
        const PairInteraction pq(q);
        const double m = sphere_mass(r, rho);
        const double v_max = (r < 0.01 && rho <= 20.0) ? 0.5 : 1.0;
        EXPECT_NO_THROW(pq.check_collision_time_step(dt_c, r, r, m, m, v_max)) << r << " " << rho << " " << ad;
      }
    }
  }
  // A ten times stiffer material is not resolved at the largest speeds.
  p.young_modulus = 1e7;
  const PairInteraction stiff(p);
  const double m_small = sphere_mass(0.005, 10.0);
  EXPECT_THROW(stiff.check_collision_time_step(dt_c, 0.005, 0.005, m_small, m_small, 0.5), std::invalid_argument);
  try {
    stiff.check_collision_time_step(dt_c, 0.005, 0.005, m_small, m_small, 0.5);
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("collision time step"), std::string::npos);
  }
}

TEST(NormalLaw, AnUnknownKeywordIsRejectedNamingTheOptionAndTheLaws) {
  ContactParameters p;
  p.normal_law = "hertz-mindlin";
  const std::string message = message_of(p);
  EXPECT_NE(message.find("normal_law = hertz-mindlin"), std::string::npos) << message;
  EXPECT_NE(message.find("jkr"), std::string::npos) << message;
  EXPECT_THROW(PairInteraction{p}, std::invalid_argument);
  p.normal_law = "jkr";
  EXPECT_EQ(message_of(p), "");
}

TEST(BondedTimeStep, TheCheckAcceptsTheRecommendedStepAndRejectsALargerOne) {
  // One owner for System::check_bonded_time_step and the dnsdem start-up check. The recommended
  // step is 1/30 of the fastest bonded period, the sliding mode for equal spheres:
  // 2π sqrt(m_t / k_T), 1/m_t = 2/m + 2r²/I = 7/m, k_T = 8 G a0.
  const PairInteraction pair{ContactParameters{}};
  const double r = 0.01, m = sphere_mass(r, 100.0), inertia = 0.4 * m * r * r;
  const double k_t = 8.0 * pair.effective_shear_modulus() * pair.scales(r, r).equilibrium_radius;
  const double period = 2.0 * std::numbers::pi * std::sqrt(m / 7.0 / k_t);
  const double largest = pair.recommended_bonded_time_step(r, r, m, m, inertia, inertia);
  EXPECT_NEAR(largest, period / 30.0, 1e-12 * period);
  EXPECT_NO_THROW(pair.check_bonded_time_step(largest, r, r, m, m, inertia, inertia));
  try {
    pair.check_bonded_time_step(1.01 * largest, r, r, m, m, inertia, inertia);
    FAIL() << "accepted a bonded step above the limit";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("bonded time step"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace agglo::dem
