// dem::DistributedSystem (dem/distributed_system.hpp) on 1, 2 and 3 ranks (mpirun, label mpi)
// against the serial dem::System, which every rank runs in-process from the same start: an
// adhesive gas of 3200 spheres in a steady Taylor–Green flow, dense enough that clusters form and
// break across the slab boundaries within the test. The independent reference is the serial run:
// every particle's state, every contact history and every event (collision, sticking, rebound,
// breakage, with sizes, times and impact velocities) must agree.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <random>
#include <stdexcept>
#include <tuple>
#include <vector>

#include "dem/distributed_system.hpp"
#include "dem/particle_domain.hpp"
#include "dem/system.hpp"
#include "flow/slab_decomposition.hpp"

namespace agglo::dem {
namespace {

constexpr double kRadius = 0.01;
constexpr double kDensity = 50.0;
constexpr double kLength = 0.6;
constexpr int kPlanes = 6;  // slabs of 0.3, 0.2 on 2, 3 ranks

SystemParameters gas_parameters() {
  SystemParameters p;
  p.box_length = kLength;
  p.contact.surface_energy = 0.3;
  return p;
}

std::shared_ptr<const FluidField> cells() {
  return std::make_shared<TaylorGreenFlow>(0.3, 2.0 * 2 * 3.141592653589793 / kLength);
}

// The start: 3200 spheres (φ ≈ 6 % in the box of kLength) with random velocities, as a serial
// system state.
SystemState start(const SystemParameters& p = gas_parameters()) {
  System dem(p);
  Particles seeds = seed_monodisperse(3200, kRadius, kDensity, dem.box(), 2024, 0.0005);
  std::mt19937_64 rng(5);
  std::normal_distribution<double> g(0.0, 0.3);
  for (std::size_t i = 0; i < seeds.size(); ++i) seeds.velocity[i] = Vec3(g(rng), g(rng), g(rng));
  dem.add_particles(seeds);
  return dem.state();
}

using EventKey = std::tuple<double, std::uint32_t, std::uint32_t>;

std::vector<CollisionEvent> sorted_collisions(std::vector<CollisionEvent> c) {
  std::sort(c.begin(), c.end(), [](const auto& a, const auto& b) {
    return EventKey{a.time, a.particle_i, a.particle_j} < EventKey{b.time, b.particle_i, b.particle_j};
  });
  return c;
}

std::vector<BreakageEvent> sorted_breakages(std::vector<BreakageEvent> c) {
  std::sort(c.begin(), c.end(), [](const auto& a, const auto& b) {
    return EventKey{a.time, a.particle_i, a.particle_j} < EventKey{b.time, b.particle_i, b.particle_j};
  });
  return c;
}

class DistributedGas : public ::testing::Test {
 protected:
  DistributedGas() : layout_(kPlanes, flow::Ranks::world), domain_(layout_, kLength), initial_(start()) {}
  flow::SlabDecomposition layout_;
  ParticleDomain domain_;
  SystemState initial_;
};

TEST_F(DistributedGas, EveryParticleContactAndEventIsTheSerialRunsOverTheFirstSteps) {
  System serial(gas_parameters());
  serial.restore(initial_);
  serial.set_fluid_field(cells());
  DistributedSystem ranks(gas_parameters(), domain_, 0.1, initial_);
  ranks.set_fluid_field(cells());
  const int steps = 160;
  for (int k = 0; k < steps; ++k) {
    serial.advance();
    ranks.advance();
  }
  const SystemState want = serial.state();
  const SystemState got = ranks.gathered_state();
  ASSERT_GT(want.events.counters.collisions, 20u);
  ASSERT_GT(want.contacts.size(), 10u);
  const auto sizes = serial.agglomerates().size_distribution();
  ASSERT_GT(sizes.rbegin()->first, 2u);  // agglomerates beyond doublets, some across slab boundaries
  EXPECT_EQ(ranks.size_distribution(), sizes);
  EXPECT_EQ(ranks.contact_count(), serial.contact_count());
  EXPECT_EQ(got.time, want.time);
  EXPECT_EQ(got.step, want.step);
  ASSERT_EQ(got.particles.size(), want.particles.size());
  // Each rank's System runs the serial arithmetic on its particles in the serial order: the states
  // are the serial ones bit for bit, not only to round-off.
  EXPECT_TRUE(got.particles == want.particles) << "on " << layout_.ranks() << " ranks";
  EXPECT_TRUE(got.fluid_impulse == want.fluid_impulse);
  EXPECT_TRUE(got.contact_force == want.contact_force);
  EXPECT_TRUE(got.last_hit_time == want.last_hit_time);
  ASSERT_EQ(got.contacts.size(), want.contacts.size());
  for (std::size_t c = 0; c < want.contacts.size(); ++c) {
    EXPECT_EQ(got.contacts[c].i, want.contacts[c].i);
    EXPECT_EQ(got.contacts[c].j, want.contacts[c].j);
    EXPECT_TRUE(same_history(got.contacts[c].history, want.contacts[c].history)) << got.contacts[c].i;
  }
  if (layout_.root()) {
    // The root's recorder holds every rank's events; the log's order within one sub-step is by pair
    // rather than the serial run's cluster order, so the logs are compared sorted.
    EXPECT_EQ(got.events.counters, want.events.counters);
    EXPECT_EQ(sorted_collisions(got.events.collisions), sorted_collisions(want.events.collisions));
    EXPECT_EQ(sorted_breakages(got.events.breakages), sorted_breakages(want.events.breakages));
    EXPECT_GT(want.events.counters.sticking, 0u);
    EXPECT_GT(want.events.counters.rebounds, 0u);
    EXPECT_GT(want.events.counters.breakages, 0u);
  }
}

// The Taylor–Green cells with a linearisation (the velocity to first order, the vorticity held at
// its value at the origin), as a DNS field provides one.
class LinearisedCells : public FluidField {
 public:
  FluidSample sample(const Vec3& x) const override { return cells_.sample(x); }
  bool provides_gradient() const override { return true; }
  bool provides_linearisation() const override { return true; }
  FluidLinearisation linearise(const Vec3& x) const override {
    FluidLinearisation l;
    l.origin = x;
    l.at_origin = cells_.sample(x);
    l.velocity_derivative = l.at_origin.velocity_gradient;
    return l;
  }

 private:
  TaylorGreenFlow cells_{0.3, 2.0 * 2 * 3.141592653589793 / kLength};
};

// The same field, linearised only at this rank's particles: as the grid on slabs, it cannot be
// linearised where the rank holds no grid.
class LinearisedOnThisRankOnly final : public LinearisedCells {
 public:
  explicit LinearisedOnThisRankOnly(const ParticleDomain& domain) : domain_(domain) {}
  FluidLinearisation linearise(const Vec3& x) const override {
    if (!domain_.owns(x)) throw std::logic_error("the field was linearised at another rank's particle");
    return LinearisedCells::linearise(x);
  }

 private:
  const ParticleDomain& domain_;
};

// `steps` particle steps of both, with a fluid update every `fluid_every` of them (as in agglo
// dnsdem, every 20).
void advance_both(System& serial, const std::shared_ptr<const FluidField>& serial_field, DistributedSystem& ranks,
                  const std::shared_ptr<const FluidField>& ranks_field, int steps, int fluid_every) {
  for (int k = 0; k < steps; ++k) {
    if (k % fluid_every == 0) {
      serial.set_fluid_field(serial_field);
      ranks.set_fluid_field(ranks_field);
    }
    serial.advance();
    ranks.advance();
  }
}

TEST_F(DistributedGas, GhostsSeeTheLinearisationsTheirOwnersMade) {
  SystemParameters p = gas_parameters();
  p.fluid_sampling = FluidSampling::linearised;
  System serial(p);
  serial.restore(initial_);
  DistributedSystem ranks(p, domain_, 0.1, initial_);
  advance_both(serial, std::make_shared<LinearisedCells>(), ranks, std::make_shared<LinearisedOnThisRankOnly>(domain_),
               160, 20);
  const SystemState want = serial.state();
  const SystemState got = ranks.gathered_state();
  ASSERT_GT(want.events.counters.collisions, 20u);
  EXPECT_TRUE(got.particles == want.particles) << "on " << layout_.ranks() << " ranks";
  EXPECT_TRUE(got.fluid_impulse == want.fluid_impulse);
  ASSERT_EQ(got.contacts.size(), want.contacts.size());
  if (layout_.root()) {
    EXPECT_EQ(got.events.counters, want.events.counters);
    EXPECT_EQ(sorted_collisions(got.events.collisions), sorted_collisions(want.events.collisions));
  }
}

// A dilute gas (φ ≈ 1 %, as a DNS-DEM's suspension is dilute): most steps, no cluster or
// candidate pair joins what a rank cannot see to its own particles, so each rank keeps its System
// from one view update to the next (dem/distributed_system.hpp), and the run is still the serial
// one bit for bit.
TEST(DiluteDistributedGas, KeepsItsViewBetweenFluidUpdatesAndIsTheSerialRun) {
  constexpr double length = 1.2;
  constexpr int planes = 12;  // slabs of 0.6, 0.4 on 2, 3 ranks
  SystemParameters p = gas_parameters();
  p.box_length = length;
  p.fluid_sampling = FluidSampling::linearised;
  const SystemState initial = start(p);
  const flow::SlabDecomposition layout(planes, flow::Ranks::world);
  const ParticleDomain domain(layout, length);
  System serial(p);
  serial.restore(initial);
  DistributedSystem ranks(p, domain, 0.2, initial);
  const auto field = std::make_shared<LinearisedCells>();
  const int steps = 240, fluid_every = 20;
  advance_both(serial, field, ranks, field, steps, fluid_every);
  const SystemState want = serial.state();
  const SystemState got = ranks.gathered_state();
  ASSERT_GT(want.events.counters.collisions, 20u);
  ASSERT_GT(want.events.counters.sticking, 0u);
  EXPECT_TRUE(got.particles == want.particles) << "on " << layout.ranks() << " ranks";
  EXPECT_TRUE(got.fluid_impulse == want.fluid_impulse);
  EXPECT_TRUE(got.contact_force == want.contact_force);
  ASSERT_EQ(got.contacts.size(), want.contacts.size());
  for (std::size_t c = 0; c < want.contacts.size(); ++c)
    EXPECT_TRUE(same_history(got.contacts[c].history, want.contacts[c].history)) << got.contacts[c].i;
  if (layout.root()) {
    EXPECT_EQ(got.events.counters, want.events.counters);
    EXPECT_EQ(sorted_collisions(got.events.collisions), sorted_collisions(want.events.collisions));
    EXPECT_EQ(sorted_breakages(got.events.breakages), sorted_breakages(want.events.breakages));
  }
  // N(A) of the distributed union-find is the serial one.
  EXPECT_EQ(ranks.size_distribution(), serial.agglomerates().size_distribution());
  EXPECT_EQ(ranks.contact_count(), serial.contact_count());
  // One update per fluid update, and few more: not one per step.
  const std::uint64_t fluid_updates = steps / fluid_every;
  EXPECT_GE(ranks.view_updates(), fluid_updates);
  if (layout.distributed()) {
    EXPECT_LE(ranks.view_updates(), 2 * fluid_updates) << "of " << steps << " steps";
  }
  std::printf("[ view ] %d ranks: %llu view updates in %d steps (%llu fluid updates); %zu particles in rank %d's "
              "System, view width %.3g\n",
              layout.ranks(), static_cast<unsigned long long>(ranks.view_updates()), steps,
              static_cast<unsigned long long>(fluid_updates), ranks.local_count(), layout.rank(), ranks.view_width());
}

// Settled agglomerates (dt_B) and rigid ones (rigid_load_fraction), as the paper cases run: clusters
// that span ranks are settled or rigid on each rank from the same inputs, so the run is still the
// serial one bit for bit.
TEST_F(DistributedGas, SettledAndRigidAgglomeratesAcrossRanksAreTheSerialRun) {
  SystemParameters p = gas_parameters();
  p.time_steps.bonded = 2.5e-5;  // 4 dt_C
  p.bond_settle_time = 0.002;
  p.rigid_load_fraction = 0.25;
  System serial(p);
  serial.restore(initial_);
  serial.check_bonded_time_step();
  DistributedSystem ranks(p, domain_, 0.16, initial_);  // agglomerates of several particles span the slabs
  advance_both(serial, cells(), ranks, cells(), 240, 240);
  ASSERT_GT(serial.advance_timing().settled_particle_steps, 0u);
  ASSERT_GT(serial.advance_timing().rigid_particle_steps, 0u);
  const SystemState want = serial.state();
  const SystemState got = ranks.gathered_state();
  EXPECT_TRUE(got.particles == want.particles) << "on " << layout_.ranks() << " ranks";
  EXPECT_TRUE(got.contact_force == want.contact_force);
  ASSERT_EQ(got.contacts.size(), want.contacts.size());
  for (std::size_t c = 0; c < want.contacts.size(); ++c)
    EXPECT_TRUE(same_history(got.contacts[c].history, want.contacts[c].history)) << got.contacts[c].i;
  EXPECT_EQ(ranks.size_distribution(), serial.agglomerates().size_distribution());
  if (layout_.root()) {
    EXPECT_EQ(got.events.counters, want.events.counters);
    EXPECT_EQ(sorted_breakages(got.events.breakages), sorted_breakages(want.events.breakages));
  }
}

// The reference form (a view update at every step) is the same run.
TEST_F(DistributedGas, UpdatingTheViewAtEveryStepIsTheSameRun) {
  DistributedSystem kept(gas_parameters(), domain_, 0.1, initial_);
  DistributedSystem every(gas_parameters(), domain_, 0.1, initial_, true);
  kept.set_fluid_field(cells());
  every.set_fluid_field(cells());
  for (int k = 0; k < 40; ++k) {
    kept.advance();
    every.advance();
  }
  EXPECT_EQ(every.view_updates(), 40u);
  const SystemState a = kept.gathered_state(), b = every.gathered_state();
  EXPECT_TRUE(a.particles == b.particles);
  ASSERT_EQ(a.contacts.size(), b.contacts.size());
  if (layout_.root()) {
    EXPECT_EQ(a.events.counters, b.events.counters);
  }
}

TEST_F(DistributedGas, GhostWidthBelowTheClusterReachIsRefused) {
  const double depth = required_ghost_depth(gas_parameters(), kRadius);
  EXPECT_THROW(DistributedSystem(gas_parameters(), domain_, depth, initial_), std::invalid_argument);
  EXPECT_THROW(DistributedSystem(gas_parameters(), domain_, -1.0, initial_), std::invalid_argument);
}

}  // namespace
}  // namespace agglo::dem
