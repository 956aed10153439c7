// `agglo flow`: the DNS alone (DESIGN.md §5) — spin-up of forced isotropic turbulence to a
// stationary state, Taylor-Green vortex runs, statistics to CSV, field files for `agglo dnsdem`.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "flow/field_io.hpp"
#include "flow/forcing.hpp"
#include "flow/initial_conditions.hpp"
#include "flow/navier_stokes.hpp"
#include "flow/statistics.hpp"
#include "tools/cli.hpp"
#include "tools/command_registry.hpp"
#include "tools/interrupt.hpp"
#include "tools/output.hpp"

namespace agglo::tools {
namespace {

namespace fl = agglo::flow;

po::options_description flow_options() {
  po::options_description grid("Grid and time stepping (dimensionless units: L0 = 1 mm, U0 = 10 m/s, T0 = 1e-4 s)");
  grid.add_options()
      ("grid", po::value<int>()->default_value(128), "points per direction N of the [0, 2pi)^3 box (even, 8..4096)")
      ("viscosity", po::value<double>()->default_value(0.001), "kinematic viscosity nu [L0 U0]")
      ("dt", po::value<double>()->default_value(0.005), "time step [T0]")
      ("t-end", po::value<double>()->default_value(10.0), "simulated time to stop at [T0]")
      ("dealias", po::value<std::string>()->default_value("cubic"),
       "2/3-rule truncation: cubic (|k_i| < N/3) or spherical (|k| < N/3)")
      ("threads", po::value<int>()->default_value(1), "FFTW threads")
      ("fftw-planner", po::value<std::string>()->default_value("measure"),
       "FFTW planning effort: estimate|measure|patient (the plans are stored in checkpoints)")
      ("fftw-wisdom", po::value<std::string>()->default_value(""),
       "FFTW wisdom cache file, read before and updated after planning (empty: none)");
  po::options_description initial("Initial condition");
  initial.add_options()
      ("initial", po::value<std::string>()->default_value("random"),
       "random | taylor-green | FILE (a field or checkpoint file of agglo flow; resampled to --grid)")
      ("seed", po::value<long long>()->default_value(1), "seed of the random initial field (>= 0)")
      ("initial-energy", po::value<double>()->default_value(0.1176),
       "kinetic energy E0 = 3/2 u'^2 of the random field [U0^2] (0.1176: u' = 0.28)")
      ("initial-peak", po::value<double>()->default_value(2.0),
       "peak wavenumber k_p of the random field's spectrum E ~ k^4 exp(-2 k^2/k_p^2) [1/L0]")
      ("tg-velocity", po::value<double>()->default_value(1.0), "Taylor-Green amplitude V0 [U0]")
      ("restart", po::value<std::string>()->default_value(""),
       "continue bit-identically from this checkpoint (grid, nu, dt, forcing come from it)");
  po::options_description forcing("Forcing (Lamorgese et al. 2005 band forcing; see flow/forcing.hpp)");
  forcing.add_options()
      ("forcing", po::value<std::string>()->default_value("auto"),
       "on | off | auto (auto: on unless --initial taylor-green)")
      ("forcing-scheme", po::value<std::string>()->default_value("constant-energy"),
       "constant-energy (hold E at --forcing-energy) | constant-power (inject --forcing-power)")
      ("forcing-wavenumber", po::value<double>()->default_value(2.5), "k_f: modes 0 < |k| <= k_f are forced [1/L0]")
      ("forcing-energy", po::value<double>()->default_value(0.1176), "E* of constant-energy [U0^2] (0.1176: u' = 0.28)")
      ("forcing-power", po::value<double>()->default_value(0.0105), "P of constant-power [U0^3/L0]")
      ("forcing-relaxation-time", po::value<double>()->default_value(1.0),
       "tau_r of constant-energy: deviations of E relax on this time [T0]");
  po::options_description output("Output");
  output.add_options()
      ("out", po::value<std::string>(), "output folder (required)")
      ("stats-interval", po::value<double>()->default_value(0.1),
       "simulated time between statistics rows [T0] (rounded to whole steps)")
      ("gradient-stats", po::value<std::string>()->default_value("on"),
       "derivative skewness and Q statistics (9 extra transforms per row): on|off")
      ("average-from", po::value<double>()->default_value(-1.0),
       "time averages in summary.json over t >= this [T0] (negative: the second half of the run)")
      ("checkpoint-interval", po::value<double>()->default_value(10.0),
       "simulated time between checkpoints in OUT/checkpoint/flow.h5 [T0] (0: only at the end or on a signal)")
      ("snapshot-interval", po::value<double>()->default_value(0.0),
       "simulated time between ParaView snapshots (HDF5 + XDMF) in OUT/snapshots [T0] (0: none)")
      ("progress-interval", po::value<double>()->default_value(10.0), "wall-clock seconds between progress lines");
  po::options_description all;
  all.add(grid).add(initial).add(forcing).add(output);
  return all;
}

// Rows of a CSV file whose first column is <= t_max (to continue a restarted run's files).
std::vector<std::string> rows_up_to(const std::filesystem::path& file, double t_max) {
  std::vector<std::string> rows;
  std::ifstream in(file);
  std::string line;
  bool header = true;
  while (std::getline(in, line)) {
    if (header) {
      header = false;
      continue;
    }
    if (line.empty()) continue;
    try {
      if (std::stod(line.substr(0, line.find(','))) <= t_max + 1e-9) rows.push_back(line);
    } catch (const std::exception&) {
    }
  }
  return rows;
}

std::string format_duration(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "--:--:--";
  const long s = std::lround(seconds);
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%02ld:%02ld:%02ld", s / 3600, (s / 60) % 60, s % 60);
  return buffer;
}

struct Averages {
  double count = 0, energy = 0, dissipation = 0, dissipation_budget = 0, u_rms = 0, re_lambda = 0, eta = 0,
         tau_k = 0, t_e = 0, kmax_eta = 0, lambda = 0, length = 0, skewness = 0, q_rms = 0;
  void add(const fl::FlowStatistics& s, double eps_budget) {
    count += 1;
    energy += s.energy;
    dissipation += s.dissipation;
    dissipation_budget += eps_budget;
    u_rms += s.u_rms;
    re_lambda += s.re_lambda;
    eta += s.kolmogorov_length;
    tau_k += s.kolmogorov_time;
    t_e += s.eddy_turnover_time;
    kmax_eta += s.kmax_eta;
    lambda += s.taylor_microscale;
    length += s.integral_length;
    skewness += s.derivative_skewness;
    q_rms += s.q_rms;
  }
  nlohmann::json json(double from, double to, double nu, double kmax) const {
    if (count == 0) return nullptr;
    const double eps = dissipation / count;
    const double u = u_rms / count;
    // The flow scales of the mean state (from <E> and <eps>), beside the means of the per-row values.
    const double lam = std::sqrt(15.0 * nu * u * u / eps);
    const double eta_m = std::pow(nu * nu * nu / eps, 0.25);
    return {{"t_from", from},
            {"t_to", to},
            {"rows", count},
            {"E", energy / count},
            {"epsilon", eps},
            {"epsilon_budget", dissipation_budget / count},
            {"u_rms", u},
            {"Re_lambda", re_lambda / count},
            {"eta", eta / count},
            {"tau_k", tau_k / count},
            {"T_e", t_e / count},
            {"kmax_eta", kmax_eta / count},
            {"lambda", lambda / count},
            {"L", length / count},
            {"derivative_skewness", skewness / count},
            {"Q_rms", q_rms / count},
            {"of_mean_state",
             {{"Re_lambda", u * lam / nu},
              {"eta", eta_m},
              {"tau_k", std::sqrt(nu / eps)},
              {"T_e", u * u / eps},
              {"kmax_eta", kmax * eta_m}}}};
  }
};

int run_flow(const std::vector<std::string>& args) {
  const auto options = flow_options();
  const auto parsed = parse_command_line("flow", "--out DIR [options]", args, options);
  if (!parsed) return 0;
  const CommandLine& cl = *parsed;
  if (!has(cl, "out")) throw UsageError("--out is required: the folder to write the results into");

  // ---- validate every option before any work ----
  const int grid_n = get<int>(cl, "grid");
  if (grid_n < 8 || grid_n > 4096 || grid_n % 2 != 0) reject("grid", grid_n, "an even number of points, 8 to 4096");
  const double viscosity = require_non_negative(cl, "viscosity");
  const double dt = require_positive(cl, "dt");
  const double t_end = require_positive(cl, "t-end");
  const int threads = get<int>(cl, "threads");
  if (threads < 1 || threads > 256) reject("threads", threads, "1 to 256");
  const std::string dealias = require_one_of(cl, "dealias", {"cubic", "spherical"});
  const std::string planner = require_one_of(cl, "fftw-planner", {"estimate", "measure", "patient"});
  const std::string initial = get<std::string>(cl, "initial");
  const long long seed = get<long long>(cl, "seed");
  if (seed < 0) reject("seed", seed, "an integer >= 0");
  const double initial_energy = require_positive(cl, "initial-energy");
  const double initial_peak = require_positive(cl, "initial-peak");
  const double tg_velocity = get<double>(cl, "tg-velocity");
  if (!std::isfinite(tg_velocity) || tg_velocity == 0.0) reject("tg-velocity", tg_velocity, "a finite number != 0");
  const std::string restart = get<std::string>(cl, "restart");
  std::string forcing_mode = require_one_of(cl, "forcing", {"on", "off", "auto"});
  const std::string scheme = require_one_of(cl, "forcing-scheme", {"constant-energy", "constant-power"});
  const double kf = require_positive(cl, "forcing-wavenumber");
  if (kf < 1.0) reject("forcing-wavenumber", kf, "at least 1 (the band 0 < |k| <= k_f must hold modes)");
  if (kf >= grid_n / 3.0) reject("forcing-wavenumber", kf, "below N/3, the dealiasing cut-off");
  const double forcing_energy = require_positive(cl, "forcing-energy");
  const double forcing_power = require_positive(cl, "forcing-power");
  const double relaxation = require_positive(cl, "forcing-relaxation-time");
  const double stats_interval = require_positive(cl, "stats-interval");
  if (stats_interval < dt * (1.0 - 1e-9)) reject("stats-interval", stats_interval, "at least one time step --dt");
  const std::string gradient_stats = require_one_of(cl, "gradient-stats", {"on", "off"});
  const double average_from = get<double>(cl, "average-from");
  if (!std::isfinite(average_from)) reject("average-from", average_from, "a finite time");
  const double checkpoint_interval = require_non_negative(cl, "checkpoint-interval");
  const double snapshot_interval = require_non_negative(cl, "snapshot-interval");
  const double progress_interval = require_positive(cl, "progress-interval");
  const bool is_file = initial != "random" && initial != "taylor-green";
  if (is_file && !fl::is_flow_state_file(initial))
    reject("initial", initial, "random, taylor-green or an existing agglo flow field file (HDF5)");
  if (!restart.empty() && !fl::is_flow_state_file(restart))
    reject("restart", restart, "an existing agglo flow checkpoint file (HDF5)");
  if (forcing_mode == "auto") forcing_mode = initial == "taylor-green" ? "off" : "on";
  const std::string wisdom_file = get<std::string>(cl, "fftw-wisdom");
  // Times and intervals as step counts; steps_in refuses those that would overflow.
  struct Cadence {
    std::int64_t stats = 0, checkpoint = 0, snapshot = 0;
  };
  const auto cadence_for = [&](double step, const std::string& dt_name) {
    const auto every = [&](const char* option, double interval) -> std::int64_t {
      return interval > 0 ? std::max<std::int64_t>(1, steps_in(option, interval, dt_name, step)) : 0;
    };
    steps_in("t-end", t_end, dt_name, step);
    return Cadence{every("stats-interval", stats_interval), every("checkpoint-interval", checkpoint_interval),
                   every("snapshot-interval", snapshot_interval)};
  };
  if (restart.empty()) cadence_for(dt, "dt");  // before any work; a restart checks with the checkpoint's dt

  const auto out = prepare_output_folder(get<std::string>(cl, "out"));

  fl::GridOptions grid;
  grid.n = grid_n;
  grid.threads = threads;
  grid.dealiasing = fl::parse_dealiasing(dealias);
  grid.planner = fl::parse_fftw_planner(planner);
  grid.wisdom_file = wisdom_file;
  fl::ForcingParameters forcing;
  forcing.scheme = forcing_mode == "off" ? fl::ForcingScheme::none : fl::parse_forcing_scheme(scheme);
  forcing.band_wavenumber = kf;
  forcing.power = forcing_power;
  forcing.target_energy = forcing_energy;
  forcing.relaxation_time = relaxation;

  const auto planning_start = std::chrono::steady_clock::now();
  std::unique_ptr<fl::NavierStokesSolver> solver;
  if (!restart.empty()) {
    const fl::FlowState state = fl::read_flow_state(restart);
    solver = fl::NavierStokesSolver::from_state(state, grid);
    std::cerr << "agglo flow: restarting from " << restart << " at t = " << solver->time() << " (step "
              << solver->step_count() << ", " << solver->n() << "^3)\n";
  } else {
    solver = std::make_unique<fl::NavierStokesSolver>(grid, fl::SolverParameters{viscosity, dt}, forcing);
    if (initial == "random") {
      fl::set_random_field(*solver, {initial_energy, initial_peak, static_cast<std::uint64_t>(seed)});
    } else if (initial == "taylor-green") {
      fl::set_taylor_green(*solver, tg_velocity);
    } else {
      const fl::FlowState from = fl::read_flow_state(initial);
      solver->set_velocity_hat(fl::resample_spectral(from.velocity_hat, from.n, solver->grid()));
      solver->seed = from.seed;
      solver->initial_condition = initial;
    }
  }
  const double planning_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - planning_start).count();
  fl::NavierStokesSolver& s = *solver;
  const double run_dt = s.dt();
  if (t_end <= s.time() + 0.5 * run_dt) reject("t-end", t_end, "later than the start time " + std::to_string(s.time()));
  const Cadence cadence = cadence_for(run_dt, restart.empty() ? "dt" : "dt (of the checkpoint)");
  const std::int64_t stats_every = cadence.stats, checkpoint_every = cadence.checkpoint,
                     snapshot_every = cadence.snapshot;

  s.update_physical_fields();
  const double cfl0 = fl::cfl_number(s);
  if (cfl0 > 1.0) {
    std::ostringstream m;
    m << "gives a CFL number max|u| dt/dx = " << cfl0 << " for the initial field; at most 1 is allowed";
    reject("dt", run_dt, m.str());
  }

  nlohmann::json record = run_record("flow", cl, s.seed);
  record["derived"] = {{"dx", s.dx()},
                       {"kmax", s.grid().max_resolved_wavenumber()},
                       {"initial_cfl", cfl0},
                       {"start_time", s.time()},
                       {"forcing_scheme", fl::to_string(s.forcing().scheme)},
                       {"initial_condition", s.initial_condition},
                       {"fftw_planning_seconds", planning_seconds}};
  write_json_atomically(out / "run.json", record);

  const auto stats_file = out / "flow_stats.csv";
  const auto extended_file = out / "flow_stats_extended.csv";
  const auto spectrum_file = out / "spectrum.csv";
  std::vector<std::string> stats_rows, extended_rows, spectrum_rows;
  if (!restart.empty()) {  // continue the files of the run that wrote the checkpoint
    stats_rows = rows_up_to(stats_file, s.time() + 0.5 * run_dt);
    extended_rows = rows_up_to(extended_file, s.time() + 0.5 * run_dt);
    spectrum_rows = rows_up_to(spectrum_file, s.time() + 0.5 * run_dt);
  }
  auto write_csv = [](const std::filesystem::path& path, const char* header, const std::vector<std::string>& rows) {
    write_file_atomically(path, [&](std::ostream& o) {
      o << header << "\n";
      for (const auto& r : rows) o << r << "\n";
    });
  };
  auto write_tables = [&](bool with_spectrum) {
    write_csv(stats_file, "t,E,epsilon,u_rms,Re_lambda,eta,tau_k,T_e,kmax_eta", stats_rows);
    write_csv(extended_file,
              "t,E,epsilon,epsilon_budget,u_rms,lambda,Re_lambda,eta,tau_k,L,T_e,L_over_u,kmax_eta,"
              "derivative_skewness,Q_mean,Q_rms,forcing_power,body_force_power,cfl,divergence",
              extended_rows);
    if (with_spectrum) write_csv(spectrum_file, "t,k,E_k", spectrum_rows);
  };

  const std::int64_t first_step = s.step_count();
  const std::int64_t last_step = first_step + std::llround((t_end - s.time()) / run_dt);
  const double average_start = average_from >= 0 ? average_from : s.time() + 0.5 * (t_end - s.time());
  Averages averages;
  fl::FlowStatistics last;

  double last_energy = 0.0, last_work = 0.0, last_time = 0.0;
  bool have_last = false;
  auto record_statistics = [&]() {
    const bool gradients = gradient_stats == "on";
    const fl::FlowStatistics st = fl::compute_statistics(s, gradients);
    s.update_physical_fields();
    const double work = s.forcing_work() + s.body_force_work();
    double eps_budget = std::nan("");
    if (have_last && s.time() > last_time)
      eps_budget = ((work - last_work) - (st.energy - last_energy)) / (s.time() - last_time);
    last_energy = st.energy;
    last_work = work;
    last_time = s.time();
    have_last = true;
    std::ostringstream row;
    row.precision(10);
    row << st.time << ',' << st.energy << ',' << st.dissipation << ',' << st.u_rms << ',' << st.re_lambda << ','
        << st.kolmogorov_length << ',' << st.kolmogorov_time << ',' << st.eddy_turnover_time << ',' << st.kmax_eta;
    stats_rows.push_back(row.str());
    std::ostringstream ext;
    ext.precision(10);
    ext << st.time << ',' << st.energy << ',' << st.dissipation << ',' << eps_budget << ',' << st.u_rms << ','
        << st.taylor_microscale << ',' << st.re_lambda << ',' << st.kolmogorov_length << ',' << st.kolmogorov_time
        << ',' << st.integral_length << ',' << st.eddy_turnover_time << ',' << st.integral_time << ','
        << st.kmax_eta << ',' << (gradients ? st.derivative_skewness : std::nan("")) << ','
        << (gradients ? st.q_mean : std::nan("")) << ',' << (gradients ? st.q_rms : std::nan("")) << ','
        << s.last_forcing_power() << ',' << s.last_body_force_power() << ',' << fl::cfl_number(s) << ','
        << s.max_divergence();
    extended_rows.push_back(ext.str());
    for (std::size_t k = 1; k < st.spectrum.size(); ++k) {
      if (st.spectrum[k] <= 0.0) continue;
      std::ostringstream sp;
      sp.precision(10);
      sp << st.time << ',' << k << ',' << st.spectrum[k];
      spectrum_rows.push_back(sp.str());
    }
    if (st.time >= average_start - 0.5 * run_dt) averages.add(st, std::isnan(eps_budget) ? st.dissipation : eps_budget);
    if (!std::isfinite(st.energy))
      throw std::runtime_error("the flow blew up (energy is not finite) at t = " + std::to_string(st.time) +
                               "; reduce --dt, or check the inputs " +
                               given_values(cl, {"viscosity", "dt", "initial", "initial-energy", "initial-peak",
                                                 "tg-velocity", "forcing", "forcing-scheme", "forcing-wavenumber",
                                                 "forcing-energy", "forcing-power", "forcing-relaxation-time"}));
    last = st;
  };

  const auto checkpoint_dir = out / "checkpoint";
  auto write_checkpoint = [&]() {
    std::filesystem::create_directories(checkpoint_dir);
    fl::write_flow_state(checkpoint_dir / "flow.h5", s.state());
    write_tables(true);
  };
  auto write_snapshot = [&]() {
    std::filesystem::create_directories(out / "snapshots");
    char name[64];
    std::snprintf(name, sizeof name, "field_%08lld", static_cast<long long>(s.step_count()));
    const auto st = fl::compute_statistics(s, true);
    const auto q = fl::q_criterion_field(s, st.kolmogorov_time > 0 ? st.kolmogorov_time : 1.0);
    fl::write_snapshot(out / "snapshots" / name, s, &q);
  };

  install_interrupt_handlers();
  const auto wall_start = std::chrono::steady_clock::now();
  auto last_progress = wall_start;
  std::cerr << "agglo flow: " << s.n() << "^3, nu = " << s.viscosity() << ", dt = " << run_dt << ", t = " << s.time()
            << " -> " << t_end << ", forcing " << fl::to_string(s.forcing().scheme) << ", " << threads
            << " thread(s); output in " << out.string() << "\n";
  if (restart.empty()) record_statistics();
  bool interrupted = false;
  while (s.step_count() < last_step) {
    if (stop_requested()) {
      interrupted = true;
      break;
    }
    s.step();
    const std::int64_t done = s.step_count() - first_step;
    const std::int64_t step = s.step_count();  // absolute, so a restarted run keeps the same cadence
    if (step % stats_every == 0 || step == last_step) {
      record_statistics();
      write_tables(false);
    }
    if (checkpoint_every > 0 && step % checkpoint_every == 0 && step != last_step) write_checkpoint();
    if (snapshot_every > 0 && step % snapshot_every == 0) write_snapshot();
    const auto now = std::chrono::steady_clock::now();
    if (std::chrono::duration<double>(now - last_progress).count() >= progress_interval) {
      last_progress = now;
      const double elapsed = std::chrono::duration<double>(now - wall_start).count();
      const double per_step = elapsed / static_cast<double>(done);
      std::ostringstream line;
      line << std::fixed << std::setprecision(3) << "agglo flow: t = " << s.time() << " / " << t_end << " ("
           << std::setprecision(1) << 100.0 * done / static_cast<double>(last_step - first_step) << " %), step "
           << s.step_count() << ", E = " << std::setprecision(5) << last.energy << ", eps = " << last.dissipation
           << ", Re_lambda = " << std::setprecision(1) << last.re_lambda << ", " << std::setprecision(3)
           << per_step << " s/step, ETA " << format_duration(per_step * static_cast<double>(last_step - s.step_count()));
      std::cerr << line.str() << "\n";
    }
  }

  write_checkpoint();
  if (!interrupted) fl::write_flow_state(out / "field.h5", s.state());
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  nlohmann::json summary;
  summary["interrupted"] = interrupted;
  summary["t_start"] = first_step == s.step_count() ? s.time() : s.time() - (s.step_count() - first_step) * run_dt;
  summary["t_end"] = s.time();
  summary["steps"] = s.step_count() - first_step;
  summary["wall_seconds"] = wall;
  summary["seconds_per_step"] = s.step_count() > first_step ? wall / double(s.step_count() - first_step) : 0.0;
  summary["grid"] = s.n();
  summary["viscosity"] = s.viscosity();
  summary["dt"] = run_dt;
  summary["forcing"] = {{"scheme", fl::to_string(s.forcing().scheme)},
                        {"band_wavenumber", s.forcing().band_wavenumber},
                        {"target_energy", s.forcing().target_energy},
                        {"power", s.forcing().power},
                        {"relaxation_time", s.forcing().relaxation_time}};
  summary["time_average"] = averages.json(average_start, s.time(), s.viscosity(), s.grid().max_resolved_wavenumber());
  summary["final"] = {{"t", last.time},
                      {"E", last.energy},
                      {"epsilon", last.dissipation},
                      {"u_rms", last.u_rms},
                      {"Re_lambda", last.re_lambda},
                      {"eta", last.kolmogorov_length},
                      {"tau_k", last.kolmogorov_time},
                      {"T_e", last.eddy_turnover_time},
                      {"kmax_eta", last.kmax_eta},
                      {"L", last.integral_length}};
  summary["files"] = {{"statistics", "flow_stats.csv"},
                      {"extended_statistics", "flow_stats_extended.csv"},
                      {"spectrum", "spectrum.csv"},
                      {"field", interrupted ? nlohmann::json(nullptr) : nlohmann::json("field.h5")},
                      {"checkpoint", "checkpoint/flow.h5"}};
  write_json_atomically(out / "summary.json", summary);

  std::ostringstream table;
  table << std::setprecision(4);
  table << (interrupted ? "agglo flow: interrupted" : "agglo flow: done") << " at t = " << s.time() << " after "
        << (s.step_count() - first_step) << " steps (" << format_duration(wall) << ")\n";
  if (averages.count > 0) {
    const auto a = summary["time_average"];
    table << "  time average over t in [" << average_start << ", " << s.time() << "], " << averages.count << " rows:\n"
          << "    Re_lambda = " << a["Re_lambda"].get<double>() << "   u' = " << a["u_rms"].get<double>()
          << "   epsilon = " << a["epsilon"].get<double>() << "   eta = " << a["eta"].get<double>()
          << "   tau_k = " << a["tau_k"].get<double>() << "   T_e = " << a["T_e"].get<double>()
          << "   kmax eta = " << a["kmax_eta"].get<double>() << "\n";
  }
  if (interrupted)
    table << "  checkpoint: " << (checkpoint_dir / "flow.h5").string() << " (continue with --restart "
          << (checkpoint_dir / "flow.h5").string() << ")\n";
  else
    table << "  field for agglo dnsdem: " << (out / "field.h5").string() << "\n";
  std::cout << table.str();
  return 0;
}

}  // namespace

AGGLO_COMMAND(flow, "DNS of forced isotropic turbulence or the Taylor-Green vortex; statistics and field files",
              run_flow);

}  // namespace agglo::tools
