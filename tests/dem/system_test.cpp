// dem::System: scripted collision scenarios through the real contact law and the multi-time-step
// integrator, conservation, thread independence and the exact checkpoint round trip.
#include <gtest/gtest.h>

#include <random>
#include <string>

#include "dem/system.hpp"

namespace agglo::dem {
namespace {

constexpr double kRadius = 0.01;
constexpr double kDensity = 50.0;

SystemParameters no_fluid(double surface_energy) {
  SystemParameters p;
  p.box_length = 1.0;
  p.fluid_forces = {};
  p.contact.surface_energy = surface_energy;
  return p;
}

// Two spheres approaching head-on at relative speed v, 0.004 apart.
System head_on(double surface_energy, double v) {
  System dem(no_fluid(surface_energy));
  dem.add_particle(Vec3(0.5 - kRadius - 0.002, 0.5, 0.5), Vec3(v / 2, 0, 0), Vec3::Zero(), kRadius, kDensity);
  dem.add_particle(Vec3(0.5 + kRadius + 0.002, 0.5, 0.5), Vec3(-v / 2, 0, 0), Vec3::Zero(), kRadius, kDensity);
  return dem;
}

// A bonded doublet along x at rest (bond formed long ago), optionally with a third sphere.
System doublet(const SystemParameters& p) {
  System dem(p);
  const double d = equilibrium_centre_distance(dem.pair_interaction(), kRadius, kRadius);
  dem.add_particle(Vec3(0.5, 0.5, 0.5), Vec3::Zero(), Vec3::Zero(), kRadius, kDensity);
  dem.add_particle(Vec3(0.5 + d, 0.5, 0.5), Vec3::Zero(), Vec3::Zero(), kRadius, kDensity);
  dem.add_bond(0, 1, -1.0);
  return dem;
}

TEST(SystemEvents, FastAdhesiveCollisionRebounds) {
  System dem = head_on(0.1, 1.0);
  dem.advance_to(0.03);
  const auto& c = dem.events().counters();
  EXPECT_EQ(c.collisions, 1u);
  EXPECT_EQ(c.rebounds, 1u);
  EXPECT_EQ(c.sticking, 0u);
  EXPECT_EQ(dem.contact_count(), 0u);
  const CollisionEvent& e = dem.events().collisions().at(0);
  EXPECT_EQ(e.size_i, 1u);
  EXPECT_EQ(e.size_j, 1u);
  EXPECT_LT(e.contact_duration, dem.parameters().events.critical_contact_time);
  // Lubrication slowed the approach a little before contact.
  EXPECT_LT(e.impact_normal_velocity, 1.0);
  EXPECT_GT(e.impact_normal_velocity, 0.9);
  EXPECT_GT(dem.particles().velocity[1].x(), 0.0);  // moving apart
  EXPECT_EQ(dem.events().check_consistency(), "");
}

TEST(SystemEvents, SlowAdhesiveCollisionSticksAndFormsADoublet) {
  System dem = head_on(0.1, 0.2);
  dem.advance_to(0.05);
  const auto& c = dem.events().counters();
  EXPECT_EQ(c.collisions, 1u);
  EXPECT_EQ(c.sticking, 1u);
  EXPECT_EQ(c.rebounds, 0u);
  EXPECT_EQ(dem.contact_count(), 1u);
  EXPECT_EQ(dem.agglomerates().count(), 1u);
  EXPECT_EQ(dem.agglomerates().size[0], 2u);
  EXPECT_EQ(dem.events().collisions()[0].outcome, ContactOutcome::sticking);
  EXPECT_EQ(dem.events().check_consistency(), "");
}

TEST(SystemEvents, ThirdParticleBreaksADoubletByCollision) {
  System dem = doublet(no_fluid(0.1));
  const double x1 = dem.particles().position[1].x();
  dem.add_particle(Vec3(x1 + 2 * kRadius + 0.003, 0.5, 0.5), Vec3(-2.0, 0, 0), Vec3::Zero(), kRadius, kDensity);
  dem.advance_to(0.05);
  const auto& c = dem.events().counters();
  EXPECT_EQ(c.collisions, 1u);
  EXPECT_EQ(c.breakages, 1u);
  EXPECT_EQ(c.collision_breakages, 1u);
  EXPECT_EQ(c.shear_breakages, 0u);
  const CollisionEvent& hit = dem.events().collisions().at(0);
  EXPECT_EQ(hit.size_i, 2u);  // the doublet
  EXPECT_EQ(hit.size_j, 1u);  // the singlet
  const BreakageEvent& b = dem.events().breakages().at(0);
  EXPECT_EQ(b.particle_i, 0u);
  EXPECT_EQ(b.particle_j, 1u);
  EXPECT_EQ(b.size_before, 2u);
  EXPECT_EQ(b.fragment_i, 1u);
  EXPECT_EQ(b.fragment_j, 1u);
  EXPECT_GE(b.last_hit_time, hit.time);
  EXPECT_EQ(dem.agglomerates().count(), 3u);
  EXPECT_EQ(dem.events().check_consistency(), "");
}

// A singlet hits the end of a doublet head-on and stays stuck to it while the far particle is
// knocked off (momentum passes through the chain, as in Newton's cradle): the body holding the
// broken bond is 3 particles at the break, but the agglomerate that broke is the doublet that was
// hit, and the hitter is the singlet (events.hpp, the agglomerate that broke).
// (e0 = 0.6 and 0.125: a slow, fairly elastic hit, found by scanning speeds and restitutions.)
TEST(SystemEvents, HitterStillAttachedIsNotPartOfTheBrokenAgglomerate) {
  SystemParameters p = no_fluid(0.1);
  p.contact.restitution = 0.6;
  System dem = doublet(p);
  const double x1 = dem.particles().position[1].x();
  dem.add_particle(Vec3(x1 + 2 * kRadius + 0.003, 0.5, 0.5), Vec3(-0.125, 0, 0), Vec3::Zero(), kRadius, kDensity);
  dem.advance_to(0.05);
  const auto& c = dem.events().counters();
  ASSERT_EQ(c.collisions, 1u);
  ASSERT_EQ(c.breakages, 1u);
  EXPECT_EQ(c.collision_breakages, 1u);
  const BreakageEvent& b = dem.events().breakages().at(0);
  EXPECT_EQ(b.particle_i, 0u);
  EXPECT_EQ(b.particle_j, 1u);
  EXPECT_EQ(b.size_before, 3u);    // the hitter is still attached at the break
  EXPECT_EQ(b.hit_particle, 1u);   // the doublet's particle that was hit, not the hitter
  const BreakageAttribution a = attribute_breakage(b, dem.events().collisions());
  EXPECT_EQ(a.trigger, 0);
  EXPECT_EQ(a.target_size, 2u);
  EXPECT_EQ(a.hitter_size, 1);
  // and the hitter is indeed still stuck: particles 1 and 2 form a doublet, 0 flew off alone
  const Agglomerates& g = dem.agglomerates();
  EXPECT_EQ(g.label[1], g.label[2]);
  EXPECT_NE(g.label[0], g.label[1]);
  EXPECT_EQ(dem.events().check_consistency(), "");
}

TEST(SystemEvents, DoubletTornApartWithoutAHitIsShearInduced) {
  System dem = doublet(no_fluid(0.1));
  SystemState s = dem.state();
  s.particles.velocity[0] = Vec3(-0.5, 0, 0);
  s.particles.velocity[1] = Vec3(0.5, 0, 0);
  dem.restore(s);
  dem.advance_to(0.01);
  const auto& c = dem.events().counters();
  EXPECT_EQ(c.collisions, 0u);
  EXPECT_EQ(c.breakages, 1u);
  EXPECT_EQ(c.shear_breakages, 1u);
  EXPECT_EQ(dem.events().check_consistency(), "");
}

// Stokes drag and drag torque only; bonded_factor > 1 sets dt_B = bonded_factor dt_C.
SystemParameters shear_parameters(double surface_energy, int bonded_factor = 1) {
  SystemParameters p;
  p.box_length = 1.0;
  p.fluid_forces = {"stokes-drag", "drag-torque"};
  p.contact.surface_energy = surface_energy;
  p.time_steps.bonded = bonded_factor > 1 ? bonded_factor * p.time_steps.collision : 0.0;
  return p;
}

// A doublet at rest along the extensional axis of the simple shear u = G (y - 1/2) e_x.
System doublet_in_shear_with(const SystemParameters& p, double shear_rate) {
  System dem(p);
  const double d = equilibrium_centre_distance(dem.pair_interaction(), kRadius, kRadius);
  const Vec3 centre(0.5, 0.5, 0.5), axis = Vec3(1, 1, 0).normalized();
  dem.add_particle(centre - 0.5 * d * axis, Vec3::Zero(), Vec3::Zero(), kRadius, kDensity);
  dem.add_particle(centre + 0.5 * d * axis, Vec3::Zero(), Vec3::Zero(), kRadius, kDensity);
  dem.add_bond(0, 1, -1.0);
  dem.set_fluid_field(std::make_shared<SimpleShearFlow>(shear_rate, 0, 1, 0.5));
  return dem;
}

System doublet_in_shear(double surface_energy, double shear_rate) {
  return doublet_in_shear_with(shear_parameters(surface_energy), shear_rate);
}

TEST(SystemEvents, StrongShearBreaksADoubletShearInduced) {
  // The drag pulling the spheres apart, ~ 3 pi mu d G d/2, exceeds the pull-off force 3 pi gamma R
  // for G = 50 but not for G = 5 (gamma = 1e-3).
  System weak = doublet_in_shear(1e-3, 5.0);
  weak.advance_to(0.1);
  EXPECT_EQ(weak.contact_count(), 1u);
  EXPECT_EQ(weak.events().counters().breakages, 0u);
  System strong = doublet_in_shear(1e-3, 50.0);
  strong.advance_to(0.1);
  const auto& c = strong.events().counters();
  EXPECT_EQ(strong.contact_count(), 0u);
  EXPECT_EQ(c.collisions, 0u);
  EXPECT_EQ(c.breakages, 1u);
  EXPECT_EQ(c.shear_breakages, 1u);
  ASSERT_EQ(strong.events().breakages().size(), 1u);
  EXPECT_NEAR(strong.events().breakages()[0].q, 0.0, 1e-12);  // Q of simple shear, filled from the field
  EXPECT_EQ(strong.events().check_consistency(), "");
}

TEST(SystemEvents, DoubletAtRestInStillFluidStaysBonded) {
  SystemParameters p;  // the paper's fluid forces, fluid at rest
  p.box_length = 1.0;
  System dem = doublet(p);
  const Vec3 x0 = dem.particles().position[0];
  dem.advance_to(0.5);  // 100 tau_C
  EXPECT_EQ(dem.contact_count(), 1u);
  EXPECT_EQ(dem.agglomerates().count(), 1u);
  EXPECT_EQ(dem.events().counters().bond_ruptures, 0u);
  EXPECT_EQ(dem.events().counters().collisions, 0u);
  EXPECT_LT((dem.particles().position[0] - x0).norm(), 1e-9);
  EXPECT_LT(dem.particles().velocity[0].norm(), 1e-9);
  // At the JKR equilibrium: the overlap stays at (2/3) 6^(1/3) delta_C.
  const PairScales s = dem.pair_interaction().scales(kRadius, kRadius);
  EXPECT_NEAR(dem.history(0, 1)->overlap, 2.0 / 3.0 * std::cbrt(6.0) * s.critical_overlap, 1e-6 * s.critical_overlap);
}

System random_gas(int threads, double surface_energy, bool with_fluid, std::size_t n = 400, double length = 0.3,
                  double skin_factor = 2.0, double bonded_factor = 0.0, double bond_settle_time = 0.01,
                  double rigid_load_fraction = 0.0) {
  SystemParameters p;
  p.rigid_load_fraction = rigid_load_fraction;
  p.neighbor_skin_factor = skin_factor;
  p.time_steps.bonded = bonded_factor * p.time_steps.collision;
  p.bond_settle_time = bond_settle_time;
  p.box_length = length;
  p.threads = threads;
  p.contact.surface_energy = surface_energy;
  if (!with_fluid) p.fluid_forces = {};
  System dem(p);
  Particles seeds = seed_monodisperse(n, kRadius, kDensity, dem.box(), 2024, 0.0005);
  std::mt19937_64 rng(5);
  std::normal_distribution<double> g(0.0, 0.3);
  for (std::size_t i = 0; i < seeds.size(); ++i) seeds.velocity[i] = Vec3(g(rng), g(rng), g(rng));
  dem.add_particles(seeds);
  if (with_fluid) dem.set_fluid_field(std::make_shared<TaylorGreenFlow>(0.3, 1.0 * 2 * 3.141592653589793 / length));
  return dem;
}

TEST(SystemConservation, MomentumOfContactingParticlesWithoutFluid) {
  System dem = random_gas(1, 0.3, false, 400, 0.25);
  const Vec3 p0 = dem.particles().linear_momentum();
  double scale = 0.0;
  for (std::size_t i = 0; i < dem.size(); ++i) scale += dem.particles().mass[i] * dem.particles().velocity[i].norm();
  std::size_t max_contacts = 0;
  for (int k = 0; k < 120; ++k) {
    dem.advance();
    max_contacts = std::max(max_contacts, dem.contact_count());
  }
  EXPECT_GT(dem.events().counters().collisions, 10u);
  EXPECT_GT(max_contacts, 2u);
  EXPECT_NEAR((dem.particles().linear_momentum() - p0).norm(), 0.0, 1e-13 * scale);
  EXPECT_EQ(dem.events().check_consistency(), "");
}

TEST(SystemReproducibility, ResultsDoNotDependOnTheThreadCount) {
  System one = random_gas(1, 0.3, true);
  System two = random_gas(2, 0.3, true);
  for (int k = 0; k < 60; ++k) {
    one.advance();
    two.advance();
  }
  EXPECT_GT(one.events().counters().collisions, 0u);
  EXPECT_TRUE(one.state() == two.state());
}

TEST(SystemReproducibility, TheNeighbourSkinIsOnlyACache) {
  System thin = random_gas(1, 0.3, true, 400, 0.3, 0.3);
  System thick = random_gas(1, 0.3, true, 400, 0.3, 5.0);
  std::size_t rebuilds_thin = 0, rebuilds_thick = 0;
  for (int k = 0; k < 60; ++k) {
    thin.advance();
    thick.advance();
    rebuilds_thin += thin.last_step().neighbor_rebuilds;
    rebuilds_thick += thick.last_step().neighbor_rebuilds;
  }
  EXPECT_GT(rebuilds_thin, rebuilds_thick);
  EXPECT_TRUE(thin.state() == thick.state());
}

TEST(SystemCheckpoint, StateRoundTripContinuesBitIdentically) {
  System original = random_gas(1, 0.3, true);
  for (int k = 0; k < 40; ++k) original.advance();
  const SystemState saved = original.state();
  ASSERT_GT(saved.contacts.size(), 0u);

  System restored(original.parameters());
  restored.restore(saved);
  EXPECT_TRUE(restored.state() == saved);
  restored.set_fluid_field(std::make_shared<TaylorGreenFlow>(0.3, 2 * 3.141592653589793 / 0.3), FluidUpdate::unchanged);
  for (int k = 0; k < 40; ++k) {
    original.advance();
    restored.advance();
  }
  EXPECT_TRUE(original.state() == restored.state());
  EXPECT_EQ(original.events().counters(), restored.events().counters());

  SystemState bad = saved;
  bad.fluid_force.pop_back();
  EXPECT_THROW(restored.restore(bad), std::invalid_argument);
}

TEST(SystemCoupling, MeanFluidForceIsTheImpulseActuallyApplied) {
  // With fluid forces only (no contacts), m (v_end - v_start) = integral of F^F dt exactly.
  SystemParameters p;
  p.box_length = 1.0;
  System dem(p);
  dem.add_particle(Vec3(0.2, 0.3, 0.4), Vec3(0.1, 0, 0), Vec3(0, 0, 3), kRadius, kDensity);
  dem.add_particle(Vec3(0.7, 0.6, 0.5), Vec3(0, -0.2, 0), Vec3::Zero(), kRadius, kDensity);
  dem.set_fluid_field(std::make_shared<TaylorGreenFlow>(0.5, 2 * 3.141592653589793));
  const std::vector<Vec3> v0 = dem.particles().velocity;
  for (int k = 0; k < 20; ++k) dem.advance();  // one fluid step of 20 dt_P
  const auto mean = dem.mean_fluid_force();
  for (std::size_t i = 0; i < 2; ++i) {
    const Vec3 dp = dem.particles().mass[i] * (dem.particles().velocity[i] - v0[i]);
    EXPECT_NEAR((mean[i] * dem.impulse_duration() - dp).norm(), 0.0, 1e-12 * dp.norm());
  }
  dem.reset_fluid_impulse();
  EXPECT_EQ(dem.impulse_duration(), 0.0);
}

// ---- settled clusters (TimeSteps::bonded) ----

// The largest divisor of dt_P / dt_C whose multiple of dt_C is allowed as dt_B for these particles.
double largest_bonded_step(const System& dem) {
  const auto& t = dem.parameters().time_steps;
  const double r = dem.particles().radius[0], m = dem.particles().mass[0], inertia = dem.particles().inertia[0];
  const double largest = dem.pair_interaction().recommended_bonded_time_step(r, r, m, m, inertia, inertia);
  int best = 1;
  for (int d = 1; d <= t.substeps(); ++d) {
    if (t.substeps() % d == 0 && d * t.collision <= largest) best = d;
  }
  return best * t.collision;
}

TEST(SettledClusters, BondedTimeStepResolvesTheMeasuredSlidingVibration) {
  // Undamped (e0 = 1) bonded doublet at rest, set vibrating tangentially: measure the period of the
  // sliding spring with dt = dt_C and compare with 2 pi sqrt(m_t / k_T), 1/m_t = 2/m + 2 r^2/I = 7/m
  // for equal spheres, the fastest bonded mode (recommended step = period / 30).
  SystemParameters p = no_fluid(0.1);
  p.contact.restitution = 1.0;
  p.time_steps.particle = p.time_steps.collision;  // one contact step per advance()
  System dem = doublet(p);
  const double w = 1e-4;  // well inside the sliding limit
  SystemState s = dem.state();
  s.particles.velocity[0] = Vec3(0, w, 0);
  s.particles.velocity[1] = Vec3(0, -w, 0);
  dem.restore(s);
  std::vector<double> crossings;
  double previous = 0.0;
  for (int k = 0; k < 4000 && crossings.size() < 9; ++k) {
    dem.advance();
    const double spring = dem.history(0, 1)->sliding_spring.y();
    if (k > 0 && (spring > 0.0) != (previous > 0.0)) crossings.push_back(dem.time());
    previous = spring;
    ASSERT_FALSE(dem.history(0, 1)->sliding);
  }
  ASSERT_GE(crossings.size(), 9u);
  const double measured = (crossings[8] - crossings[0]) / 4.0;
  const double m = dem.particles().mass[0];
  const PairScales ps = dem.pair_interaction().scales(kRadius, kRadius);
  const double k_t = 8.0 * dem.pair_interaction().effective_shear_modulus() * ps.equilibrium_radius;
  const double expected = 2.0 * 3.141592653589793 * std::sqrt(m / 7.0 / k_t);
  EXPECT_NEAR(measured, expected, 0.01 * expected);
  const double inertia = dem.particles().inertia[0];
  EXPECT_NEAR(dem.pair_interaction().recommended_bonded_time_step(kRadius, kRadius, m, m, inertia, inertia),
              expected / 30.0, 1e-12 * expected);
}

TEST(SettledClusters, RotatingDoubletInShearFollowsTheCollisionStepScheme) {
  // A bonded doublet tumbling in simple shear (G = 5: the bond holds): every step of it is settled
  // with dt_B; positions, rotation and the bond's overlap and springs agree with dt_C everywhere.
  System fine = doublet_in_shear_with(shear_parameters(1e-3, 1), 5.0);
  const int factor = static_cast<int>(std::lround(largest_bonded_step(fine) / fine.parameters().time_steps.collision));
  ASSERT_GE(factor, 4);
  System coarse = doublet_in_shear_with(shear_parameters(1e-3, factor), 5.0);
  coarse.check_bonded_time_step();
  const std::vector<Vec3> start = fine.particles().position;
  fine.advance_to(0.2);
  coarse.advance_to(0.2);
  EXPECT_EQ(coarse.advance_timing().settled_particle_steps, coarse.advance_timing().cluster_particle_steps);
  EXPECT_EQ(coarse.advance_timing().cluster_particle_steps, 2u * coarse.step());
  EXPECT_EQ(coarse.advance_timing().settled_redone, 0u);
  EXPECT_EQ(coarse.events().counters(), fine.events().counters());
  EXPECT_EQ(coarse.contact_count(), 1u);
  // Measured: positions differ by 1.9e-9 = 2e-7 r_p (dt_C against dt_C / 2: 1.1e-10), the overlap by
  // 2e-10 = 3e-4 delta_C (1.3e-11), with dt_B = 10 dt_C.
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_GT((fine.particles().position[i] - start[i]).norm(), 5e-4);  // it moved
    EXPECT_LT((coarse.particles().position[i] - fine.particles().position[i]).norm(), 1e-6 * kRadius) << i;
    EXPECT_LT((coarse.particles().angular_velocity[i] - fine.particles().angular_velocity[i]).norm(),
              1e-4 * fine.particles().angular_velocity[i].norm())
        << i;
  }
  const PairScales ps = fine.pair_interaction().scales(kRadius, kRadius);
  EXPECT_NEAR(coarse.history(0, 1)->overlap, fine.history(0, 1)->overlap, 1e-3 * ps.critical_overlap);
  EXPECT_NEAR((coarse.history(0, 1)->rolling_spring - fine.history(0, 1)->rolling_spring).norm(), 0.0,
              1e-3 * fine.history(0, 1)->rolling_spring.norm() + 1e-15);
}

TEST(SettledClusters, ShearBreakageIsRedoneWithTheCollisionStep) {
  // G = 50 tears the bond apart (SystemEvents.StrongShearBreaksADoubletShearInduced): the step in
  // which it breaks is discarded and redone with dt_C, so the break is timed as in the paper's scheme.
  // Bonds stretched beyond their formation overlap (delta < 0) are integrated with dt_C as well.
  // The break time then moves by about as much as halving dt_C moves it (measured: +3 dt_C with
  // dt_B = 10 dt_C; dt_C / 2 gives -2.5 dt_C).
  System fine = doublet_in_shear_with(shear_parameters(1e-3, 1), 50.0);
  SystemParameters finer_parameters = shear_parameters(1e-3, 1);
  finer_parameters.time_steps.collision /= 2;
  System finer = doublet_in_shear_with(finer_parameters, 50.0);
  const int factor = static_cast<int>(std::lround(largest_bonded_step(fine) / fine.parameters().time_steps.collision));
  System coarse = doublet_in_shear_with(shear_parameters(1e-3, factor), 50.0);
  fine.advance_to(0.1);
  finer.advance_to(0.1);
  coarse.advance_to(0.1);
  ASSERT_EQ(fine.events().counters().breakages, 1u);
  ASSERT_EQ(finer.events().counters().breakages, 1u);
  EXPECT_EQ(coarse.events().counters(), fine.events().counters());
  EXPECT_GT(coarse.advance_timing().settled_particle_steps, 0u);
  EXPECT_GE(coarse.advance_timing().settled_redone, 1u);
  const double own_error = std::abs(fine.events().breakages()[0].time - finer.events().breakages()[0].time);
  EXPECT_LE(std::abs(coarse.events().breakages()[0].time - fine.events().breakages()[0].time), 2.0 * own_error);
}

// A singlet flying at 2 onto the end of a bonded doublet at rest (no fluid), to t = 0.05.
System singlet_hits_doublet(const SystemParameters& p) {
  System dem = doublet(p);
  const double x1 = dem.particles().position[1].x();
  dem.add_particle(Vec3(x1 + 2 * kRadius + 0.02, 0.5, 0.5), Vec3(-2.0, 0, 0), Vec3::Zero(), kRadius, kDensity);
  dem.advance_to(0.05);
  return dem;
}

// The impact and the breakage it causes as in the dt_C scheme: counts, collision time and v_n, break time.
void expect_the_same_impact(const System& fine, const System& other) {
  ASSERT_EQ(fine.events().counters().collisions, 1u);
  ASSERT_EQ(fine.events().counters().collision_breakages, 1u);
  EXPECT_EQ(other.events().counters(), fine.events().counters());
  EXPECT_EQ(other.events().collisions()[0].time, fine.events().collisions()[0].time);
  EXPECT_NEAR(other.events().collisions()[0].impact_normal_velocity, fine.events().collisions()[0].impact_normal_velocity,
              1e-9);
  EXPECT_NEAR(other.events().breakages()[0].time, fine.events().breakages()[0].time, 1e-12);
}

TEST(SettledClusters, AnApproachingParticleIsResolvedWithTheCollisionStep) {
  // A singlet hits a settled doublet: from the step in which it comes near, the cluster is not
  // settled; the impact and the breakage it causes match the dt_C scheme.
  SystemParameters coarse_parameters = no_fluid(0.1);
  coarse_parameters.time_steps.bonded = 5 * coarse_parameters.time_steps.collision;
  const System fine = singlet_hits_doublet(no_fluid(0.1));
  const System coarse = singlet_hits_doublet(coarse_parameters);
  EXPECT_GT(coarse.advance_timing().settled_particle_steps, 0u);  // before the singlet arrives
  expect_the_same_impact(fine, coarse);
}

// A System of random_gas(..., with_fluid = true) restored from its state() continues bit-identically
// for 60 steps.
void expect_restore_continues_identically(System& one) {
  const SystemState saved = one.state();
  System restored(one.parameters());
  restored.restore(saved);
  restored.set_fluid_field(std::make_shared<TaylorGreenFlow>(0.3, 2 * 3.141592653589793 / 0.3), FluidUpdate::unchanged);
  for (int k = 0; k < 60; ++k) {
    one.advance();
    restored.advance();
  }
  EXPECT_TRUE(one.state() == restored.state());
}

TEST(SettledClusters, RestartAndThreadCountStayBitIdentical) {
  // dt_B = 5 dt_C, settle time 0.002 so that clusters settle within the 60 steps.
  auto make = [](int threads) { return random_gas(threads, 3.0, true, 400, 0.3, 2.0, 5.0, 0.002); };
  System one = make(1), two = make(2);
  for (int k = 0; k < 60; ++k) {
    one.advance();
    two.advance();
  }
  EXPECT_GT(one.advance_timing().settled_particle_steps, 0u);
  EXPECT_TRUE(one.state() == two.state());
  expect_restore_continues_identically(one);
}

TEST(SettledClusters, RejectsABondedStepThatIsNotAMultipleOrDoesNotResolveTheBond) {
  SystemParameters p = no_fluid(0.1);
  p.time_steps.bonded = 1.5 * p.time_steps.collision;
  try {
    System dem(p);
    FAIL() << "accepted dt_B = 1.5 dt_C";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("bonded time step"), std::string::npos) << e.what();
  }
  p.time_steps.bonded = 3 * p.time_steps.collision;  // 40 / 3 is not an integer
  EXPECT_THROW(System{p}, std::invalid_argument);
  p.time_steps.bonded = p.time_steps.particle;  // one step per dt_P: far too coarse for the bond
  System dem = doublet(p);
  EXPECT_THROW(dem.check_bonded_time_step(), std::invalid_argument);
}

// ---- rigid settled agglomerates (SystemParameters::rigid_load_fraction) ----

SystemParameters rigid_parameters(SystemParameters p, double fraction = 0.25) {
  p.rigid_load_fraction = fraction;
  return p;
}

TEST(RigidClusters, TumblingDoubletInShearFollowsTheCollisionStepScheme) {
  // The bonded doublet of SettledClusters.RotatingDoubletInShearFollowsTheCollisionStepScheme
  // (G = 5, the bond holds) moves as a rigid body at every step, its bond following the load
  // quasi-statically. Path, spin and the bond's state agree with dt_C everywhere (measured after
  // 800 steps: positions 1.3e-6 r_p apart, spin 2e-5 relative, overlap 1.6e-4 delta_C, sliding
  // spring 3e-4 relative; with the bond frozen instead the overlap was 0.12 delta_C off).
  System fine = doublet_in_shear_with(shear_parameters(1e-3, 1), 5.0);
  System rigid = doublet_in_shear_with(rigid_parameters(shear_parameters(1e-3, 1)), 5.0);
  const std::vector<Vec3> start = fine.particles().position;
  fine.advance_to(0.2);
  rigid.advance_to(0.2);
  EXPECT_EQ(rigid.advance_timing().rigid_particle_steps, 2u * rigid.step());
  EXPECT_EQ(rigid.events().counters(), fine.events().counters());
  EXPECT_EQ(rigid.contact_count(), 1u);
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_GT((fine.particles().position[i] - start[i]).norm(), 5e-4);  // it moved and turned
    EXPECT_LT((rigid.particles().position[i] - fine.particles().position[i]).norm(), 3e-6 * kRadius) << i;
    EXPECT_LT((rigid.particles().angular_velocity[i] - fine.particles().angular_velocity[i]).norm(),
              1e-4 * fine.particles().angular_velocity[i].norm())
        << i;
  }
  const PairScales ps = fine.pair_interaction().scales(kRadius, kRadius);
  const ContactHistory& f = *fine.history(0, 1);
  const ContactHistory& r = *rigid.history(0, 1);
  EXPECT_NEAR(r.overlap, f.overlap, 1e-3 * ps.critical_overlap);
  ASSERT_GT(f.sliding_spring.norm(), 0.0);
  EXPECT_LT((r.sliding_spring - f.sliding_spring).norm(), 2e-3 * f.sliding_spring.norm());
  EXPECT_NEAR(r.radius_ratio, f.radius_ratio, 1e-4);
}

TEST(RigidClusters, ShearThatGrowsPastTheLoadLimitHandsTheBondBackToTheCollisionStep) {
  // A rigid doublet in G = 5; at t = 0.05 the shear jumps to G = 50, which tears the bond apart.
  // Its load then exceeds the rigid fraction at once, the doublet is integrated with dt_C again
  // from the stretched state its bond had reached, and the break is timed as in the paper's scheme
  // (measured: the same dt_C sub-step, t = 0.06216; halving dt_C moves it by 2.5 dt_C. With the
  // bond frozen at its unloaded state during the rigid steps it broke 184 dt_C early).
  auto run = [](SystemParameters p) {
    System dem = doublet_in_shear_with(p, 5.0);
    dem.advance_to(0.05);
    dem.set_fluid_field(std::make_shared<SimpleShearFlow>(50.0, 0, 1, 0.5));
    dem.advance_to(0.15);
    return dem;
  };
  SystemParameters finer_parameters = shear_parameters(1e-3, 1);
  finer_parameters.time_steps.collision /= 2;
  const System fine = run(shear_parameters(1e-3, 1));
  const System finer = run(finer_parameters);
  const System rigid = run(rigid_parameters(shear_parameters(1e-3, 1)));
  ASSERT_EQ(fine.events().counters().breakages, 1u);
  ASSERT_EQ(finer.events().counters().breakages, 1u);
  EXPECT_EQ(rigid.events().counters(), fine.events().counters());
  EXPECT_GE(rigid.advance_timing().rigid_particle_steps, 2u * 190u);  // rigid for (nearly) all of t < 0.05
  const double own_error = std::abs(finer.events().breakages()[0].time - fine.events().breakages()[0].time);
  EXPECT_LE(std::abs(rigid.events().breakages()[0].time - fine.events().breakages()[0].time), 2.0 * own_error + 1e-12);
}

TEST(RigidClusters, AnApproachingParticleIsResolvedWithTheCollisionStep) {
  // A singlet hits a rigid doublet: from the step in which it comes near, the doublet is not rigid;
  // the impact and the breakage it causes are those of the dt_C scheme.
  const System fine = singlet_hits_doublet(no_fluid(0.1));
  const System rigid = singlet_hits_doublet(rigid_parameters(no_fluid(0.1)));
  EXPECT_GT(rigid.advance_timing().rigid_particle_steps, 0u);  // before the singlet arrives
  expect_the_same_impact(fine, rigid);
}

TEST(RigidClusters, FluidImpulseIsTheMomentumGainedAndResultsAreReproducible) {
  // Adhesive gas in a Taylor-Green flow, agglomerates settling within the run (settle time 0.002):
  // with rigid clusters the fluid impulse still equals the momentum gained (contacts are internal),
  // and thread count and restart leave the state bit-identical.
  auto make = [](int threads) { return random_gas(threads, 3.0, true, 400, 0.3, 2.0, 0.0, 0.002, 0.25); };
  System one = make(1), two = make(2);
  const Vec3 p0 = one.particles().linear_momentum();
  for (int k = 0; k < 60; ++k) {
    one.advance();
    two.advance();
  }
  ASSERT_GT(one.advance_timing().rigid_particle_steps, 0u);
  Vec3 impulse = Vec3::Zero();
  for (const Vec3& j : one.fluid_impulse()) impulse += j;
  const Vec3 gained = one.particles().linear_momentum() - p0;
  EXPECT_NEAR((impulse - gained).norm(), 0.0, 1e-12 * (impulse.norm() + p0.norm()));
  EXPECT_TRUE(one.state() == two.state());
  expect_restore_continues_identically(one);
  EXPECT_EQ(one.events().check_consistency(), "");
}

TEST(RigidClusters, RejectsALoadFractionOutsideZeroToOne) {
  for (const double bad : {-0.1, 1.0, 2.0}) {
    SystemParameters p;
    p.rigid_load_fraction = bad;
    try {
      System dem(p);
      FAIL() << "accepted rigid_load_fraction = " << bad;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("rigid load fraction"), std::string::npos) << e.what();
    }
  }
}

TEST(SystemSetUp, EmptyAndSingleParticleSystemsAdvance) {
  System empty(no_fluid(0.1));
  empty.advance();
  EXPECT_DOUBLE_EQ(empty.time(), empty.parameters().time_steps.particle);
  System one(no_fluid(0.1));
  one.add_particle(Vec3(0.999, 0.5, 0.5), Vec3(1.0, 0, 0), Vec3::Zero(), kRadius, kDensity);
  one.advance_to(0.01);
  EXPECT_NEAR(one.particles().position[0].x(), 0.009, 1e-12);  // crossed the periodic boundary
  EXPECT_EQ(one.agglomerates().count(), 1u);
}

TEST(SystemSetUp, RejectsBadInput) {
  System dem(no_fluid(0.1));
  dem.add_particle(Vec3(0.1, 0.1, 0.1), Vec3::Zero(), Vec3::Zero(), kRadius, kDensity);
  dem.add_particle(Vec3(0.5, 0.1, 0.1), Vec3::Zero(), Vec3::Zero(), kRadius, kDensity);
  EXPECT_THROW(dem.add_bond(0, 1, 0.0), std::invalid_argument);  // far apart
  EXPECT_THROW(dem.add_bond(0, 0, 0.0), std::invalid_argument);
  EXPECT_THROW(dem.add_particle(Vec3::Zero(), Vec3::Zero(), Vec3::Zero(), -1.0, kDensity), std::invalid_argument);
  SystemParameters p = no_fluid(0.1);
  p.time_steps.collision = 7e-6;  // does not divide 2.5e-4
  EXPECT_THROW(System{p}, std::invalid_argument);
  p = no_fluid(0.1);
  p.fluid_forces = {"unknown-law"};
  EXPECT_THROW(System{p}, std::invalid_argument);
  p = no_fluid(0.1);
  p.threads = 0;
  EXPECT_THROW(System{p}, std::invalid_argument);
}

}  // namespace
}  // namespace agglo::dem
