// Benchmark of the coupled DNS-DEM run (issue 5): wall time per unit simulated time, broken down
// into flow, particle transport, contacts, statistics and output, for the paper-scale case
// (128^3, 40 000 particles, St = 5.8, Ad = 6.4) over a short interval. Target: t = 0 to 40 in
// under one hour on 2 cores.
//   bench_dnsdem [--grid N] [--particles N] [--steps FLUID_STEPS] [--threads T] [--flow-field FILE]
//                [--spin-up T]
// Breakdown: "flow" = NS steps and physical fields; "particles" = System::advance; of that,
// "transport" is measured apart (interpolating u, omega at every particle and evaluating the fluid
// force laws, once per particle step, as the free-particle path does) and "contacts" is the rest
// (neighbour lists, near-pair detection, collision sub-steps dt_C); "coupling" = packing the grid
// fields and spreading the back-reaction; "statistics" = Q, triggers, agglomerates, flow
// statistics; "output" = one checkpoint plus all run-folder files, per checkpoint interval (1).
#include <sys/resource.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <string>

#include "dem/dnsdem.hpp"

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
  dem::DnsDemConfig c;
  c.grid = 128;
  c.particles = 40000;
  c.stokes = 5.8;
  c.adhesion = 6.4;
  c.spin_up = 0.0;
  c.threads = 2;
  int steps = 10;
  for (int a = 1; a + 1 < argc; a += 2) {
    const std::string k = argv[a], v = argv[a + 1];
    if (k == "--grid") c.grid = std::stoi(v);
    else if (k == "--particles") c.particles = std::stoull(v);
    else if (k == "--steps") steps = std::stoi(v);
    else if (k == "--threads") c.threads = std::stoi(v);
    else if (k == "--flow-field") c.flow_field = v;
    else if (k == "--spin-up") c.spin_up = std::stod(v);
    else {
      std::cerr << "unknown option " << k << "\n";
      return 2;
    }
  }
  if (c.flow_field.empty() && std::filesystem::exists("/work/fields/hit128.h5") && c.grid == 128)
    c.flow_field = "/work/fields/hit128.h5";
  c.t_end = steps * c.dt_fluid;
  const auto t_start = std::chrono::steady_clock::now();
  auto run = dem::DnsDemRun::start(c, [](const std::string& s) { std::cerr << s << "\n"; });
  std::cout << "start-up (flow field + seeding) " << seconds_since(t_start) << " s; grid " << c.grid << "^3, "
            << c.particles << " particles, " << c.threads << " threads, " << steps << " fluid steps from "
            << (c.flow_field.empty() ? "a random field" : c.flow_field) << "\n";
  const double cpu0 = cpu_seconds();
  const auto w0 = std::chrono::steady_clock::now();
  while (!run->finished()) run->step();
  const double cpu_stepping = cpu_seconds() - cpu0;
  const double wall_stepping = seconds_since(w0);
  const dem::DnsDemTiming t = run->timing();
  const double simulated = run->time();

  // Transport alone: sampling + fluid force laws for every particle, once per particle step.
  auto field = std::make_shared<dem::DnsFluidField>(c.grid, flow::SpectralGrid::length(), c.interpolation);
  field->update(run->flow());
  const dem::FluidForceModel model(c.fluid_forces, dem::FluidProperties{c.viscosity, 1.0});
  const auto& p = run->dem().particles();
  const auto& phi = run->dem().volume_fraction();
  const int repeats = 5;
  const auto t0 = std::chrono::steady_clock::now();
  double sink = 0.0;
  std::vector<dem::FluidSample> samples;
  for (int r = 0; r < repeats; ++r) {
    field->sample(p.position, samples);
    for (std::size_t i = 0; i < p.size(); ++i) {
      const auto terms = model.evaluate(dem::FluidForceInput{p.velocity[i], p.angular_velocity[i], p.radius[i], phi[i], samples[i]});
      sink += terms.drag_coefficient;
    }
  }
  // The DEM's own force loops run on c.threads threads; this loop is serial.
  const double transport_per_step = seconds_since(t0) / repeats / c.threads;
  const double transport = transport_per_step * static_cast<double>(run->dem().step());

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
  std::cout << "  particle transport  " << transport * per_unit << "  (sampling + fluid forces, measured apart)\n";
  std::cout << "  contacts            " << contacts * per_unit << "  (rest of System::advance)\n";
  std::cout << "  coupling            " << t.coupling * per_unit << "  (packing fields, spreading f_P)\n";
  std::cout << "  statistics          " << t.statistics * per_unit << "\n";
  std::cout << "  output              " << output * per_unit << "  (one checkpoint + files per T0 = 1)\n";
  std::cout << "  total               " << total * per_unit << "\n";
  std::cout << "  CPU seconds of all threads per unit time " << cpu_stepping * per_unit << " (wall " << wall_stepping * per_unit
            << "; CPU/wall = " << cpu_stepping / wall_stepping << ": below the thread count on a shared machine)\n";
  std::cout << "projected t = 0..40: " << total * per_unit * 40.0 / 60.0 << " min (target < 60 min); events so far: N_C "
            << run->dem().events().counters().collisions << ", bonds " << run->dem().contact_count() << "\n";
  if (sink == 12345.678) std::cout << "";  // keep the transport loop
  return 0;
}
