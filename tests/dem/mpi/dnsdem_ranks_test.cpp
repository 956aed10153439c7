// The coupled DNS-DEM run on 1, 2 and 3 MPI ranks (DnsDemRun with flow::Ranks::world; docs/mpi.md,
// "agglo dnsdem on ranks"), against the serial run of the same case, which every rank makes
// in-process from the same settings. The two runs do the same physics in a different order of
// additions (the distributed transforms and sums, the back-reaction added slab by slab), so they
// agree to round-off at first and separate later, as any two chaotic runs do; the tests compare
// them over a time (0.2, 40 fluid steps) inside which every event still agrees — the same pairs at
// the same particle steps, the same outcomes — and measured states within the round-off of the
// transforms grown over those steps.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <memory>
#include <random>
#include <stdexcept>
#include <string>

#include "../momentum_check.hpp"
#include "dem/dnsdem.hpp"
#include "flow/mpi_runtime.hpp"
#include "flow/slab_decomposition.hpp"

namespace agglo::dem {
namespace {

namespace fs = std::filesystem;

// 24^3 (1, 2 and 3 ranks divide it) with big heavy spheres; one thread per rank.
DnsDemConfig small_case() {
  DnsDemConfig c;
  c.grid = 24;
  c.viscosity = 0.01;
  c.spin_up = 2.0;
  c.particles = 6000;
  c.radius = 0.04;
  c.stokes = 4.0;
  c.adhesion = 8.0;
  c.young = 1e8;
  c.max_impact_speed = 0.5;
  c.t_end = 0.2;
  c.output_interval = 0.05;
  c.checkpoint_interval = 0.05;
  c.pdf_window = {0.0, 10.0};
  c.size_window = {0.0, 10.0};
  c.threads = 1;
  c.ghost_width = 0.5;  // ~10 diameters: the agglomerates of this short case are far smaller
  return c;
}

int ranks() { return flow::mpi::world_size(); }

// A folder every rank names alike (rank 0's process id).
fs::path shared_scratch(const std::string& name) {
  std::string path = (fs::temp_directory_path() / ("agglo_dnsdem_ranks_" + name + "_" + std::to_string(::getpid()))).string();
  flow::mpi::broadcast(path);
  return path;
}

// The start of the comparisons: the serial run of small_case() with every particle given a random
// velocity of rms 0.15 per component on top of the fluid's (a granular gas in turbulence, so that
// many pairs collide, stick, rebound and break within 40 fluid steps), written by rank 0 as a
// checkpoint that every run below starts from.
fs::path gas_start(const std::string& name) {
  const fs::path dir = shared_scratch(name);
  std::string file;
  flow::mpi::on_root([&] {
    auto run = DnsDemRun::start(small_case());
    SystemState state = run->dem().state();
    std::mt19937_64 rng(7);
    std::normal_distribution<double> normal(0.0, 0.15);
    for (Vec3& v : state.particles.velocity) v += Vec3(normal(rng), normal(rng), normal(rng));
    run->dem().restore(state);
    file = run->write_checkpoint(dir, "{}").string();
  });
  flow::mpi::broadcast(file);
  return file;
}

void run_to(DnsDemRun& run, double t) {
  while (run.time() < t - 0.5 * run.config().dt_fluid) run.step();
}

// Rank 0's event log against the serial one: the same events in the same order (pair, particle step,
// outcome), impact velocities and contact points within `tolerance` of their scale.
void expect_same_events(const EventRecorder& ranks_events, const EventRecorder& serial, double tolerance) {
  if (!flow::mpi::is_root()) return;
  const auto& a = ranks_events.collisions();
  const auto& b = serial.collisions();
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t k = 0; k < a.size(); ++k) {
    ASSERT_EQ(a[k].time, b[k].time) << "collision " << k;
    ASSERT_EQ(a[k].particle_i, b[k].particle_i) << "collision " << k;
    ASSERT_EQ(a[k].particle_j, b[k].particle_j) << "collision " << k;
    EXPECT_EQ(a[k].outcome, b[k].outcome) << "collision " << k;
    EXPECT_EQ(a[k].size_i, b[k].size_i) << "collision " << k;
    EXPECT_EQ(a[k].size_j, b[k].size_j) << "collision " << k;
    EXPECT_NEAR(a[k].impact_normal_velocity, b[k].impact_normal_velocity,
                tolerance * std::abs(b[k].impact_normal_velocity))
        << "collision " << k;
    EXPECT_LE((a[k].contact_point - b[k].contact_point).norm(), tolerance) << "collision " << k;
    EXPECT_NEAR(a[k].q, b[k].q, 1e-6 * (1.0 + std::abs(b[k].q))) << "collision " << k;
  }
  const auto& c = ranks_events.breakages();
  const auto& d = serial.breakages();
  ASSERT_EQ(c.size(), d.size());
  for (std::size_t k = 0; k < c.size(); ++k) {
    EXPECT_EQ(c[k].time, d[k].time) << "breakage " << k;
    EXPECT_EQ(c[k].particle_i, d[k].particle_i) << "breakage " << k;
    EXPECT_EQ(c[k].particle_j, d[k].particle_j) << "breakage " << k;
    EXPECT_EQ(c[k].size_before, d[k].size_before) << "breakage " << k;
    EXPECT_EQ(c[k].fragment_i, d[k].fragment_i) << "breakage " << k;
    EXPECT_EQ(c[k].mechanism, d[k].mechanism) << "breakage " << k;
  }
  const EventCounters& m = ranks_events.counters();
  const EventCounters& n = serial.counters();
  EXPECT_EQ(m.collisions, n.collisions);
  EXPECT_EQ(m.sticking, n.sticking);
  EXPECT_EQ(m.rebounds, n.rebounds);
  EXPECT_EQ(m.breakages, n.breakages);
}

TEST(DnsDemOnRanks, StartsAsTheSerialRun) {
  // A new run on ranks: the same flow (to the round-off of the distributed spin-up), particles and
  // fluid velocities at the seeds.
  DnsDemConfig c = small_case();
  auto serial = DnsDemRun::start(c);
  auto on_ranks = DnsDemRun::start(c, {}, {}, flow::Ranks::world);
  EXPECT_EQ(on_ranks->distributed(), ranks() > 1);
  EXPECT_EQ(on_ranks->particle_count(), serial->particle_count());
  const Vec3 p = serial->particle_momentum();
  EXPECT_LT((on_ranks->particle_momentum() - p).norm(), 1e-9 * p.norm());
  EXPECT_NEAR(on_ranks->flow().energy(), serial->flow().energy(), 1e-10 * serial->flow().energy());
  for (int s = 0; s < 4; ++s) {
    serial->step();
    on_ranks->step();
  }
  expect_same_events(on_ranks->events(), serial->events(), 1e-8);
}

TEST(DnsDemOnRanks, GivesTheEventsOfTheSerialRunAndRestartsOnAnyRankCount) {
  const DnsDemConfig c = small_case();
  const fs::path start = gas_start("events");
  // A serial checkpoint continued on these ranks, against the serial run from it on every rank;
  // on the way, a checkpoint of these ranks at t = 0.1.
  auto serial = DnsDemRun::restore(start, DnsDemRun::ConfigChange{});
  auto on_ranks = DnsDemRun::restore(start, DnsDemRun::ConfigChange{}, {}, flow::Ranks::world);
  EXPECT_EQ(on_ranks->distributed(), ranks() > 1);
  EXPECT_EQ(on_ranks->particle_count(), serial->particle_count());
  run_to(*on_ranks, 0.1);
  const fs::path checkpoint = on_ranks->write_checkpoint(start.parent_path() / "ranks", "{}");
  run_to(*on_ranks, c.t_end);
  run_to(*serial, c.t_end);
  if (flow::mpi::is_root()) {
    // The case is not trivial: it collides, sticks, rebounds and breaks within the time compared.
    const EventCounters& n = serial->events().counters();
    EXPECT_GT(n.collisions, 50u);
    EXPECT_GT(n.sticking, 20u);
    EXPECT_GT(n.rebounds, 20u);
    EXPECT_GT(n.breakages, 0u);
  }
  expect_same_events(on_ranks->events(), serial->events(), 1e-8);
  // The statistics rows rank 0 writes: counts and agglomerate sizes exactly, the flow's to round-off.
  if (flow::mpi::is_root()) {
    EXPECT_EQ(on_ranks->statistics().counts, serial->statistics().counts);
    EXPECT_EQ(on_ranks->statistics().agglomerates, serial->statistics().agglomerates);
    EXPECT_EQ(on_ranks->statistics().size_sum, serial->statistics().size_sum);
    ASSERT_EQ(on_ranks->statistics().flow.size(), serial->statistics().flow.size());
    for (std::size_t r = 0; r < serial->statistics().flow.size(); ++r)
      for (int q = 0; q < 9; ++q)
        EXPECT_NEAR(on_ranks->statistics().flow[r][q], serial->statistics().flow[r][q],
                    1e-9 * std::abs(serial->statistics().flow[r][q]))
            << "flow row " << r << " column " << q;
  }
  EXPECT_EQ(on_ranks->contact_count(), serial->contact_count());
  const Vec3 p = serial->particle_momentum();
  EXPECT_LT((on_ranks->particle_momentum() - p).norm(), 1e-9 * (p.norm() + 1e-12));
  EXPECT_NEAR(on_ranks->flow().energy(), serial->flow().energy(), 1e-10 * serial->flow().energy());

  // The checkpoint of these ranks (every rank its slab of the flow, rank 0 the particles: a serial
  // run's file), continued on these ranks, is the uninterrupted run bit for bit...
  auto again = DnsDemRun::restore(checkpoint, DnsDemRun::ConfigChange{}, {}, flow::Ranks::world);
  run_to(*again, c.t_end);
  expect_same_events(again->events(), on_ranks->events(), 0.0);
  if (flow::mpi::is_root()) {
    EXPECT_EQ(again->statistics(), on_ranks->statistics());
  }
  EXPECT_EQ(again->particle_momentum(), on_ranks->particle_momentum());
  // ... and continued by one process (each rank reads it alone), the same run to round-off.
  auto alone = DnsDemRun::restore(checkpoint, DnsDemRun::ConfigChange{});
  EXPECT_FALSE(alone->distributed());
  run_to(*alone, c.t_end);
  expect_same_events(alone->events(), serial->events(), 1e-8);
  flow::mpi::on_root([&] { fs::remove_all(start.parent_path()); });
}

TEST(DnsDemOnRanks, MomentumOfFluidPlusParticles) {
  // As DnsDemRun.MomentumOfFluidPlusParticles (tests/dem/dnsdem_test.cpp) for the run on ranks:
  // the fluid's k = 0 mode stays zero and the particles' momentum changes by the impulse of the
  // mean pressure gradient, summed over every rank's slab.
  DnsDemConfig c = small_case();
  c.particles = 600;
  c.forcing = "none";
  c.initial_velocity = "rest";
  c.t_end = 0.1;
  test::expect_momentum_bookkeeping(*DnsDemRun::start(c, {}, {}, flow::Ranks::world));
}

TEST(DnsDemOnRanks, AnAgglomerateWiderThanTheGhostLayerStopsEveryRankNamingTheOption) {
  if (ranks() == 1) GTEST_SKIP() << "one rank has no ghost layer";
  const fs::path start = gas_start("ghosts");
  // A ghost layer just deeper than one particle's interaction range: the first agglomerate across a
  // slab boundary reaches beyond it.
  const double depth = required_ghost_depth(DnsDemRun::restore(start, DnsDemRun::ConfigChange{})->parameters(),
                                            small_case().radius);
  auto run = DnsDemRun::restore(
      start, [&](DnsDemConfig& c) { c.ghost_width = 1.001 * depth; }, {}, flow::Ranks::world);
  std::string message;
  try {
    run_to(*run, small_case().t_end);
  } catch (const DnsDemFailure& e) {
    message = e.what();
  }
  EXPECT_NE(message.find("ghost width"), std::string::npos) << message;
  EXPECT_NE(message.find("--ghost-width"), std::string::npos) << message;
  flow::mpi::on_root([&] { fs::remove_all(start.parent_path()); });
}

TEST(DnsDemOnRanks, ARankCountTheGridDoesNotAllowIsRefused) {
  DnsDemConfig c = small_case();
  c.grid = 16;
  if (16 % ranks() == 0) GTEST_SKIP() << ranks() << " ranks divide 16";
  try {
    DnsDemRun::start(c, {}, {}, flow::Ranks::world);
    ADD_FAILURE() << "not refused";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("MPI ranks are not allowed for the grid N = 16"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace agglo::dem
