// The coupled DNS-DEM run (dem/dnsdem.hpp): start-up checks, momentum of fluid plus particles,
// event bookkeeping on a small colliding case, and bit-identical restart.
#include <gtest/gtest.h>

#include <regex>
#include <unistd.h>

#include <filesystem>
#include <iostream>
#include <memory>
#include <random>
#include <regex>
#include <set>
#include <tuple>

#include "dem/dnsdem.hpp"
#include "momentum_check.hpp"

using namespace agglo;
using agglo::dem::DnsDemConfig;
using agglo::dem::DnsDemRun;
using agglo::dem::Vec3;

namespace {
// A 16^3 box, spun up briefly, with large heavy particles that collide often.
DnsDemConfig tiny(std::uint64_t particles) {
  DnsDemConfig c;
  c.grid = 16;
  c.viscosity = 0.01;
  c.spin_up = 2.0;
  c.particles = particles;
  c.radius = 0.03;
  c.stokes = 2.0;
  c.adhesion = 2.0;
  c.young = 1e8;  // rebounds of these larger spheres last << tau_C
  c.t_end = 0.1;
  c.output_interval = 0.05;
  c.checkpoint_interval = 0.05;
  c.pdf_window = {0.0, 10.0};
  c.size_window = {0.0, 10.0};
  c.max_impact_speed = 0.5;
  return c;
}

std::string message_of(const DnsDemConfig& c) {
  try {
    DnsDemRun::start(c);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

// A new run of c, stepped to t_end.
std::unique_ptr<DnsDemRun> run_until(DnsDemConfig c, double t_end) {
  c.t_end = t_end;
  auto run = DnsDemRun::start(c);
  while (!run->finished()) run->step();
  return run;
}

std::filesystem::path scratch(const std::string& name) {
  const auto d = std::filesystem::temp_directory_path() / ("agglo_dnsdem_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(d);
  return d;
}
}  // namespace

TEST(DnsDemConfig, RejectsSettingsThatCannotWorkNamingTheOption) {
  DnsDemConfig c = tiny(10);
  c.dt_fluid = 0.0051;
  EXPECT_NE(message_of(c).find("--dt-fluid"), std::string::npos);
  c = tiny(10);
  c.dt_collision = 7e-6;  // dt_P / dt_C not an integer
  EXPECT_NE(message_of(c).find("--dt-collision"), std::string::npos);
  c = tiny(10);
  c.dt_collision = 2.5e-4;  // integer ratio, but does not resolve the contact
  EXPECT_NE(message_of(c).find("--dt-collision"), std::string::npos) << message_of(c);
  c = tiny(10);
  c.radius = 0.2;  // 2 r_p > dx = 0.39 on 16^3
  EXPECT_NE(message_of(c).find("--radius"), std::string::npos);
  c = tiny(1000000);  // volume fraction ~ 0.45: random sequential addition cannot place them
  c.radius = 0.06;
  EXPECT_NE(message_of(c).find("--particles"), std::string::npos);
  c = tiny(10);
  c.output_interval = 0.0123;
  EXPECT_NE(message_of(c).find("--output-interval"), std::string::npos);
  c = tiny(10);
  c.flow_field = "/nonexistent/field.h5";
  EXPECT_NE(message_of(c).find("--flow-field"), std::string::npos);
  c = tiny(10);
  c.pdf_window = {5.0, 1.0};
  EXPECT_NE(message_of(c).find("--pdf-window"), std::string::npos);
  c = tiny(10);
  c.dt_bonded = 1.5 * c.dt_collision;  // not a multiple of dt_C
  EXPECT_NE(message_of(c).find("--dt-bonded"), std::string::npos) << message_of(c);
  c = tiny(10);
  c.dt_bonded = c.dt_particle;  // divides dt_P, but one step per dt_P cannot resolve a bond
  EXPECT_NE(message_of(c).find("--dt-bonded"), std::string::npos) << message_of(c);
  c = tiny(10);
  c.bond_settle_time = -1.0;
  EXPECT_NE(message_of(c).find("--bond-settle-time"), std::string::npos) << message_of(c);
  c = tiny(10);
  c.rigid_load_fraction = 1.0;  // a bond at its limit is not rigid
  EXPECT_NE(message_of(c).find("--rigid-load-fraction"), std::string::npos) << message_of(c);
  // The configuration survives its JSON form unchanged (it is the checkpoint's record).
  c = tiny(10);
  c.rigid_load_fraction = 0.25;
  c.resolve();
  const auto again = DnsDemConfig::from_json(c.to_json());
  EXPECT_EQ(again.to_json(), c.to_json());
}

TEST(DnsDemRun, MomentumOfFluidPlusParticles) {
  // Forcing off, two-way coupling on (momentum_check.hpp says what holds).
  DnsDemConfig c = tiny(600);
  c.forcing = "none";
  c.initial_velocity = "rest";  // particles start out of equilibrium: large exchange of momentum
  c.t_end = 0.1;
  auto run = DnsDemRun::start(c);
  agglo::dem::test::expect_momentum_bookkeeping(*run);
  EXPECT_EQ(run->dem().size(), 600u);
}

// Turns particles 2k, 2k+1 (k < pairs) into bonded doublets at the equilibrium distance, formed at
// t = -1 (older than tau_C), skipping partners that would overlap a third particle, and gives every
// body a random velocity of rms `speed` per component (a granular-gas start: many impacts at once).
std::size_t make_doublets(DnsDemRun& run, std::size_t pairs, double speed) {
  dem::System& dem = run.dem();
  dem::SystemState state = dem.state();
  auto& p = state.particles;
  const double d = dem::equilibrium_centre_distance(dem.pair_interaction(), p.radius[0], p.radius[0]);
  const double reach = 2.0 * p.radius[0] + dem.pair_interaction().interaction_gap(p.radius[0], p.radius[0]);
  std::vector<std::pair<std::size_t, std::size_t>> bonded;
  for (std::size_t k = 0; k < pairs; ++k) {
    const std::size_t a = 2 * k, b = 2 * k + 1;
    const Vec3 x = dem.box().wrap(Vec3(p.position[a] + Vec3(d, 0.0, 0.0)));
    bool free = true;
    for (std::size_t q = 0; q < p.size() && free; ++q) {
      if (q != a && q != b && dem.box().separation(x, p.position[q]).norm() < reach) free = false;
    }
    if (!free) continue;
    p.position[b] = x;
    p.velocity[b] = p.velocity[a];
    p.angular_velocity[b] = Vec3::Zero();
    p.angular_velocity[a] = Vec3::Zero();
    bonded.emplace_back(a, b);
  }
  std::mt19937_64 rng(99);
  std::normal_distribution<double> normal(0.0, speed);
  for (std::size_t q = 0; q < p.size(); ++q) p.velocity[q] += Vec3(normal(rng), normal(rng), normal(rng));
  for (const auto& [a, b] : bonded) p.velocity[b] = p.velocity[a];
  dem.restore(state);
  for (const auto& [a, b] : bonded) dem.add_bond(a, b, -1.0);
  return bonded.size();
}

TEST(DnsDemRun, SmallCaseEventsAreConsistent) {
  DnsDemConfig c = tiny(4000);
  c.stokes = 4.0;
  c.adhesion = 6.0;
  c.t_end = 0.3;
  auto run = DnsDemRun::start(c);
  EXPECT_GT(make_doublets(*run, 300, 0.3), 270u);
  // Every bond ever seen at a fluid-step boundary: (i, j, formed_at).
  std::set<std::tuple<std::uint32_t, std::uint32_t, double>> bonds;
  while (!run->finished()) {
    run->step();
    for (const auto& b : run->dem().bonds()) bonds.emplace(b.i, b.j, run->dem().history(b.i, b.j)->formed_at);
  }
  const auto& ev = run->dem().events();
  const auto& n = ev.counters();
  EXPECT_EQ(ev.check_consistency(), "");
  EXPECT_EQ(n.collisions, n.sticking + n.rebounds + ev.undecided());  // N_C = N_S + N_R for decided collisions
  EXPECT_EQ(n.breakages, n.collision_breakages + n.shear_breakages);
  EXPECT_GT(n.collisions, 20u);
  EXPECT_GT(n.sticking, 0u);
  EXPECT_GT(n.rebounds, 0u);
  EXPECT_GT(n.breakages, 0u);
  EXPECT_EQ(run->dem().size(), 4000u);  // particle count conserved
  std::cout << "small case: N_C " << n.collisions << ", N_S " << n.sticking << ", N_R " << n.rebounds << ", N_B "
            << n.breakages << " (collision " << n.collision_breakages << ", shear " << n.shear_breakages << ")\n";
  const auto& stats = run->statistics();
  ASSERT_EQ(stats.breakage_trigger.size(), ev.breakages().size());
  for (std::size_t k = 0; k < ev.breakages().size(); ++k) {
    const auto& b = ev.breakages()[k];
    // The broken bond existed (seen at a step boundary with the same formation time) and was
    // older than tau_C.
    EXPECT_TRUE(bonds.count({b.particle_i, b.particle_j, b.bond_formed_at})) << "breakage " << k;
    EXPECT_GE(b.time - b.bond_formed_at, c.tau_c * (1 - 1e-9));
    if (b.mechanism == dem::BreakageMechanism::collision) {
      ASSERT_GE(stats.breakage_trigger[k], 0) << "collision-induced breakage without its collision";
      const auto& hit = ev.collisions()[static_cast<std::size_t>(stats.breakage_trigger[k])];
      EXPECT_EQ(hit.time, b.last_hit_time);
      EXPECT_LE(hit.time, b.time);
      EXPECT_GE(stats.breakage_hitter_size[k], 1);
    }
    EXPECT_TRUE(std::isfinite(b.q));
  }
  for (const auto& e : ev.collisions()) EXPECT_TRUE(std::isfinite(e.q));
  const auto s = run->summary();
  EXPECT_TRUE(s["completed"].get<bool>());
  EXPECT_GT(s["derived"]["impact_adhesion"].get<double>(), 0.0);
  EXPECT_GT(s["derived"]["gamma11_over_gamma0"].get<double>(), 0.0);
}

TEST(DnsDemRun, RestartIsBitIdentical) {
  const DnsDemConfig c = tiny(3000);
  auto straight = run_until(c, 0.15);
  auto head = run_until(c, 0.075);
  const auto dir = scratch("restart");
  const auto file = head->write_checkpoint(dir, "{\"record\": 1}");
  EXPECT_EQ(DnsDemRun::latest_checkpoint(dir), file);
  EXPECT_EQ(DnsDemRun::stored_record(file), "{\"record\": 1}");
  auto tail = DnsDemRun::restore(file, 0.15, std::nullopt);
  EXPECT_EQ(tail->dem().state(), head->dem().state());
  while (!tail->finished()) tail->step();

  EXPECT_GT(straight->dem().events().counters().collisions, 0u);
  EXPECT_GT(straight->dem().contact_count() + straight->dem().events().counters().rebounds, 0u);
  EXPECT_EQ(tail->dem().state(), straight->dem().state());  // particles, contacts, events: bitwise
  EXPECT_EQ(tail->dem().events().counters(), straight->dem().events().counters());
  EXPECT_EQ(tail->statistics(), straight->statistics());
  for (int k = 0; k < 3; ++k)
    EXPECT_TRUE(tail->flow().velocity_hat()[k] == straight->flow().velocity_hat()[k]) << "component " << k;
  EXPECT_EQ(tail->mean_pressure_impulse(), straight->mean_pressure_impulse());
  std::filesystem::remove_all(dir);
}

TEST(DnsDemRun, RestartWithSettledClustersIsBitIdentical) {
  // dt_B = 5 dt_C and rigid clusters with a short settle time, so that both occur within the run;
  // and a restart that switches them on from a checkpoint of a run without them.
  DnsDemConfig c = tiny(3000);
  c.dt_bonded = 5 * c.dt_collision;
  c.bond_settle_time = 0.002;
  c.rigid_load_fraction = 0.25;
  auto straight = run_until(c, 0.15);
  EXPECT_GT(straight->dem().advance_timing().settled_particle_steps, 0u);
  EXPECT_GT(straight->dem().advance_timing().rigid_particle_steps, 0u);
  auto head = run_until(c, 0.075);
  const auto dir = scratch("restart_settled");
  const auto file = head->write_checkpoint(dir, "{}");
  auto tail = DnsDemRun::restore(file, DnsDemRun::RestartChanges{0.15, std::nullopt, std::nullopt, std::nullopt, std::nullopt, std::nullopt});
  EXPECT_EQ(tail->config().dt_bonded, c.dt_bonded);  // stored in the checkpoint's configuration
  EXPECT_EQ(tail->config().rigid_load_fraction, c.rigid_load_fraction);
  while (!tail->finished()) tail->step();
  EXPECT_EQ(tail->dem().state(), straight->dem().state());
  EXPECT_EQ(tail->statistics(), straight->statistics());

  DnsDemConfig off = c;
  off.dt_bonded = 0.0;
  off.rigid_load_fraction = 0.0;
  auto plain = run_until(off, 0.075);
  const auto file_off = plain->write_checkpoint(dir, "{}");
  auto switched = DnsDemRun::restore(file_off, DnsDemRun::RestartChanges{0.15, std::nullopt, c.dt_bonded, 0.002, 0.25, std::nullopt});
  EXPECT_EQ(switched->config().dt_bonded, c.dt_bonded);
  EXPECT_EQ(switched->config().rigid_load_fraction, 0.25);
  while (!switched->finished()) switched->step();
  EXPECT_GT(switched->dem().advance_timing().settled_particle_steps, 0u);
  EXPECT_GT(switched->dem().advance_timing().rigid_particle_steps, 0u);
  EXPECT_EQ(switched->dem().events().check_consistency(), "");
  EXPECT_THROW(DnsDemRun::restore(file_off, DnsDemRun::RestartChanges{std::nullopt, std::nullopt, 1e-5, std::nullopt, std::nullopt, std::nullopt}),
               std::invalid_argument);
  EXPECT_THROW(DnsDemRun::restore(file_off, DnsDemRun::RestartChanges{std::nullopt, std::nullopt, std::nullopt, std::nullopt, 1.0, std::nullopt}),
               std::invalid_argument);
  std::filesystem::remove_all(dir);
}

TEST(DnsDemRun, BlownUpContactStopsWithADiagnosticNamingParticlesAndTime) {
  DnsDemConfig c = tiny(400);
  c.max_overlap = 1e-9;  // any real contact exceeds this "sane bound"
  auto run = DnsDemRun::start(c);
  ASSERT_GT(make_doublets(*run, 5, 0.0), 0u);
  try {
    run->step();
    FAIL() << "the run went on";
  } catch (const dem::DnsDemFailure& e) {
    const std::string m = e.what();
    // The deepest contact of the step is named: one of the five doublets (0, 1) ... (8, 9).
    std::smatch pair;
    ASSERT_TRUE(std::regex_search(m, pair, std::regex("particles ([0-9]+) and ([0-9]+)"))) << m;
    const int i = std::stoi(pair[1]), j = std::stoi(pair[2]);
    EXPECT_TRUE(i % 2 == 0 && j == i + 1 && j < 10) << m;
    ASSERT_NE(run->dem().history(i, j), nullptr);
    EXPECT_TRUE(run->dem().history(i, j)->in_contact) << m;
    EXPECT_NE(m.find("t = "), std::string::npos) << m;
    EXPECT_NE(m.find("--max-overlap"), std::string::npos) << m;
  }
}
