// Benchmark of the coupled DNS-DEM run (issue 5): wall time per unit simulated time, broken down
// into flow, particle transport, contacts, statistics and output, for the paper-scale case
// (128^3, 40 000 particles, St = 5.8, Ad = 6.4, the paper cases' contact E = 1e7, e0 = 0.55) over
// a short interval. Target: t = 0 to 40 in under one hour on 2 cores.
//   bench_dnsdem [--grid N] [--particles N] [--steps FLUID_STEPS] [--threads T] [--flow-field FILE]
//                [--spin-up T] [--fluid-sampling linearised|every-step]
//   bench_dnsdem --restart RUN_DIR|CHECKPOINT [--steps FLUID_STEPS] [--threads T]
// --restart steps a later state of a real run (with its bonds and agglomerates, where contacts
// cost most) without writing into its folder.
// Breakdown (DnsDemTiming): "flow" = NS steps and physical fields; "particle transport" = fluid
// sampling (incl. the per-fluid-step linearisation) and the fluid force laws of free particles;
// "contacts" = the rest of System::advance (neighbour lists, near-pair detection, collision
// sub-steps dt_C of clusters, events); "coupling" = packing the grid fields and spreading the
// back-reaction; "statistics" = Q, triggers, agglomerates, flow statistics; "output" = one
// checkpoint plus all run-folder files, per checkpoint interval (1).
#include <sys/resource.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <optional>
#include <string>

#include "dem/dnsdem.hpp"
#include "tools/huge_pages.hpp"

using namespace agglo;

namespace {
double cpu_seconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) + 1e-6 * (u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}
double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}
}  // namespace

int main(int argc, char** argv) {
  tools::restart_with_huge_pages(argv);  // as `agglo dnsdem` does
  dem::DnsDemConfig c;
  c.grid = 128;
  c.particles = 40000;
  c.stokes = 5.8;
  c.adhesion = 6.4;
  c.young = 1e7;  // the paper cases' calibrated contact (validation/cases/paper-*.ini)
  c.restitution = 0.55;
  c.spin_up = 0.0;
  c.threads = 2;
  int steps = 10;
  std::string restart;
  std::optional<double> dt_bonded, rigid_load_fraction;
  for (int a = 1; a + 1 < argc; a += 2) {
    const std::string k = argv[a], v = argv[a + 1];
    if (k == "--grid") c.grid = std::stoi(v);
    else if (k == "--particles") c.particles = std::stoull(v);
    else if (k == "--steps") steps = std::stoi(v);
    else if (k == "--threads") c.threads = std::stoi(v);
    else if (k == "--flow-field") c.flow_field = v;
    else if (k == "--spin-up") c.spin_up = std::stod(v);
    else if (k == "--fluid-sampling") c.fluid_sampling = v;
    else if (k == "--restart") restart = v;
    else if (k == "--dt-bonded") dt_bonded = std::stod(v);
    else if (k == "--rigid-load-fraction") rigid_load_fraction = std::stod(v);
    else {
      std::cerr << "unknown option " << k << "\n";
      return 2;
    }
  }
  if (c.flow_field.empty() && std::filesystem::exists("/work/fields/hit128.h5") && c.grid == 128)
    c.flow_field = "/work/fields/hit128.h5";
  const auto t_start = std::chrono::steady_clock::now();
  std::unique_ptr<dem::DnsDemRun> run;
  if (restart.empty()) {
    c.t_end = steps * c.dt_fluid;
    if (dt_bonded) c.dt_bonded = *dt_bonded;
    if (rigid_load_fraction) c.rigid_load_fraction = *rigid_load_fraction;
    run = dem::DnsDemRun::start(c, [](const std::string& s) { std::cerr << s << "\n"; });
  } else {
    // A later state of a real run (its bonds and agglomerates), stepped without touching its folder.
    std::filesystem::path checkpoint = restart;
    if (std::filesystem::is_directory(checkpoint)) {
      checkpoint = dem::DnsDemRun::latest_checkpoint(std::filesystem::exists(checkpoint / "checkpoint")
                                                         ? checkpoint / "checkpoint"
                                                         : checkpoint);
    }
    run = dem::DnsDemRun::restore(checkpoint, dem::DnsDemRun::RestartChanges{std::nullopt, c.threads, dt_bonded, std::nullopt, rigid_load_fraction, std::nullopt},
                                  [](const std::string& s) { std::cerr << s << "\n"; });
    run->mutable_config().t_end = run->time() + steps * run->config().dt_fluid;
    c = run->config();
  }
  std::cout << "start-up " << seconds_since(t_start) << " s; grid " << c.grid << "^3, " << run->dem().size()
            << " particles, " << c.threads << " threads, fluid sampling " << c.fluid_sampling << ", dt_bonded "
            << c.dt_bonded << ", rigid load fraction " << c.rigid_load_fraction << ", " << steps
            << " fluid steps from "
            << (restart.empty() ? (c.flow_field.empty() ? std::string("a random field") : c.flow_field)
                                : "t = " + std::to_string(run->time()) + " of " + restart)
            << " (bonds " << run->dem().contact_count() << "); GLIBC_TUNABLES "
            << (std::getenv("GLIBC_TUNABLES") ? std::getenv("GLIBC_TUNABLES") : "unset") << "\n";
  const dem::DnsDemTiming before = run->timing();
  const auto work_before = run->dem().advance_timing();
  const double t_before = run->time();
  const double cpu0 = cpu_seconds();
  const auto w0 = std::chrono::steady_clock::now();
  while (!run->finished()) run->step();
  const double cpu_stepping = cpu_seconds() - cpu0;
  const auto work = run->dem().advance_timing();
  const double wall_stepping = seconds_since(w0);
  dem::DnsDemTiming t = run->timing();
  t.flow -= before.flow;
  t.particles -= before.particles;
  t.transport -= before.transport;
  t.coupling -= before.coupling;
  t.statistics -= before.statistics;
  const double simulated = run->time() - t_before;
  const double transport = t.transport;

  const auto dir = std::filesystem::temp_directory_path() / "agglo_bench_dnsdem";
  std::filesystem::remove_all(dir);
  const auto o0 = std::chrono::steady_clock::now();
  run->write_checkpoint(dir / "checkpoint", "{}");
  for (const char* name : {"events", "breakages", "counts", "pdf_collision", "pdf_breakage", "agglomerates",
                           "breakage_by_size", "flow_stats"}) {
    std::ofstream out(dir / (std::string(name) + ".csv"));
    const std::string n = name;
    if (n == "events") run->write_events_csv(out);
    if (n == "breakages") run->write_breakages_csv(out);
    if (n == "counts") run->write_counts_csv(out);
    if (n == "pdf_collision") run->write_pdf_collision_csv(out);
    if (n == "pdf_breakage") run->write_pdf_breakage_csv(out);
    if (n == "agglomerates") run->write_agglomerates_csv(out);
    if (n == "breakage_by_size") run->write_breakage_by_size_csv(out);
    if (n == "flow_stats") run->write_flow_stats_csv(out);
  }
  const double output_once = seconds_since(o0);
  std::filesystem::remove_all(dir);

  const double per_unit = 1.0 / simulated;
  const double contacts = std::max(0.0, t.particles - transport);
  const double output = output_once / c.checkpoint_interval * simulated;  // one checkpoint per interval
  const double total = t.flow + t.particles + t.coupling + t.statistics + output;
  std::cout << std::fixed << std::setprecision(2);
  std::cout << "wall seconds per unit simulated time (" << simulated << " T0 simulated):\n";
  std::cout << "  flow                " << t.flow * per_unit << "\n";
  std::cout << "  particle transport  " << transport * per_unit << "  (fluid sampling + fluid force laws of free particles)\n";
  std::cout << "  contacts            " << contacts * per_unit << "  (rest of System::advance)\n";
  std::cout << "  coupling            " << t.coupling * per_unit << "  (packing fields, spreading f_P)\n";
  std::cout << "  statistics          " << t.statistics * per_unit << "\n";
  std::cout << "  output              " << output * per_unit << "  (one checkpoint + files per T0 = 1)\n";
  std::cout << "  total               " << total * per_unit << "\n";
  std::cout << "  CPU seconds of all threads per unit time " << cpu_stepping * per_unit << " (wall " << wall_stepping * per_unit
            << "; CPU/wall = " << cpu_stepping / wall_stepping << ": below the thread count on a shared machine)\n";
  const double particle_steps = simulated / c.dt_particle;
  const double cluster_members = static_cast<double>(work.cluster_particle_steps - work_before.cluster_particle_steps);
  const double settled_members = static_cast<double>(work.settled_particle_steps - work_before.settled_particle_steps);
  const double rigid_members = static_cast<double>(work.rigid_particle_steps - work_before.rigid_particle_steps);
  std::cout << "  cluster members per particle step " << cluster_members / particle_steps << ", of them settled (dt_B or rigid) "
            << settled_members / particle_steps << ", rigid " << rigid_members / particle_steps << "; settled clusters redone with dt_C "
            << (work.settled_redone - work_before.settled_redone) / particle_steps << " per step; contacts "
            << (cluster_members > 0.0 ? 1e9 * contacts / cluster_members : 0.0) << " ns wall per member and dt_P\n";
  std::cout << "projected t = 0..40: " << total * per_unit * 40.0 / 60.0 << " min (target < 60 min); events so far: N_C "
            << run->dem().events().counters().collisions << ", bonds " << run->dem().contact_count() << "\n";
  return 0;
}
