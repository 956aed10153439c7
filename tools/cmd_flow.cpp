// `agglo flow`: the DNS alone (DESIGN.md §5) — spin-up of forced isotropic turbulence to a
// stationary state, Taylor-Green vortex runs, statistics to CSV, field files for `agglo dnsdem`.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "flow/field_io.hpp"
#include "flow/forcing.hpp"
#include "flow/initial_conditions.hpp"
#include "flow/sealed_hdf5.hpp"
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
       "continue the run of this checkpoint (OUT/checkpoint/flow.h5) bit-identically, to the run's own --t-end "
       "unless given; options of the physics come from it and cannot change");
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
  add_overwrite_option(output);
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

// One statistics row as the time averages of summary.json take it.
struct AverageRow {
  double time, energy, dissipation, dissipation_budget, u_rms, re_lambda, eta, tau_k, t_e, kmax_eta, lambda, length,
      skewness, q_rms;
  static AverageRow of(const fl::FlowStatistics& s, double eps_budget) {
    return {s.time, s.energy, s.dissipation, eps_budget, s.u_rms, s.re_lambda, s.kolmogorov_length,
            s.kolmogorov_time, s.eddy_turnover_time, s.kmax_eta, s.taylor_microscale, s.integral_length,
            s.derivative_skewness, s.q_rms};
  }
  double* begin() { return &time; }
  const double* begin() const { return &time; }
  static constexpr std::size_t size = 14;
};
static_assert(sizeof(AverageRow) == AverageRow::size * sizeof(double));

// Time averages over the rows with t >= from (summed in time order, as the rows came).
nlohmann::json time_averages(const std::vector<AverageRow>& rows, double from, double to, double dt, double nu,
                             double kmax) {
  AverageRow sum{};
  double count = 0;
  for (const auto& r : rows) {
    if (r.time < from - 0.5 * dt) continue;
    count += 1;
    for (std::size_t k = 1; k < AverageRow::size; ++k) sum.begin()[k] += r.begin()[k];
  }
  if (count == 0) return nullptr;
  const double eps = sum.dissipation / count;
  const double u = sum.u_rms / count;
  // The flow scales of the mean state (from <E> and <eps>), beside the means of the per-row values.
  const double lam = std::sqrt(15.0 * nu * u * u / eps);
  const double eta_m = std::pow(nu * nu * nu / eps, 0.25);
  return {{"t_from", from},
          {"t_to", to},
          {"rows", count},
          {"E", sum.energy / count},
          {"epsilon", eps},
          {"epsilon_budget", sum.dissipation_budget / count},
          {"u_rms", u},
          {"Re_lambda", sum.re_lambda / count},
          {"eta", sum.eta / count},
          {"tau_k", sum.tau_k / count},
          {"T_e", sum.t_e / count},
          {"kmax_eta", sum.kmax_eta / count},
          {"lambda", sum.lambda / count},
          {"L", sum.length / count},
          {"derivative_skewness", sum.skewness / count},
          {"Q_rms", sum.q_rms / count},
          {"of_mean_state",
           {{"Re_lambda", u * lam / nu},
            {"eta", eta_m},
            {"tau_k", std::sqrt(nu / eps)},
            {"T_e", u * u / eps},
            {"kmax_eta", kmax * eta_m}}}};
}

// JSON keeps finite numbers exactly (shortest round trip); NaN travels as null.
nlohmann::json number(double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr); }
double number(const nlohmann::json& j) { return j.is_null() ? std::nan("") : j.get<double>(); }

// What a flow checkpoint carries about its run beside the flow state (the /flow_run record of
// flow/field_io.hpp), so that a restart continues the run as if it had never stopped.
struct RunState {
  nlohmann::json record;   // the run record of run.json (with its restarts)
  nlohmann::json options;  // the effective options of the invocation that wrote the checkpoint
  double t_start = 0.0;    // the run's start time (time averages begin from it)
  std::int64_t step_start = 0;
  std::vector<AverageRow> rows;
  bool have_budget = false;  // the last row's E, work and t (epsilon_budget of the next row)
  double budget_energy = 0.0, budget_work = 0.0, budget_time = 0.0;

  nlohmann::json to_json() const {
    nlohmann::json r = nlohmann::json::array();
    for (const auto& row : rows) {
      nlohmann::json v = nlohmann::json::array();
      for (std::size_t k = 0; k < AverageRow::size; ++k) v.push_back(number(row.begin()[k]));
      r.push_back(v);
    }
    nlohmann::json j{{"record", record}, {"options", options}, {"t_start", t_start}, {"step_start", step_start},
                     {"rows", r}};
    if (have_budget) j["budget"] = {number(budget_energy), number(budget_work), number(budget_time)};
    return j;
  }
  static RunState from_json(const nlohmann::json& j) {
    RunState s;
    s.record = j.at("record");
    s.options = j.at("options");
    s.t_start = j.at("t_start").get<double>();
    s.step_start = j.at("step_start").get<std::int64_t>();
    for (const auto& v : j.at("rows")) {
      if (v.size() != AverageRow::size) throw std::runtime_error("a statistics row of the wrong length");
      AverageRow row{};
      for (std::size_t k = 0; k < AverageRow::size; ++k) row.begin()[k] = number(v.at(k));
      s.rows.push_back(row);
    }
    if (j.contains("budget")) {
      s.have_budget = true;
      s.budget_energy = number(j["budget"].at(0));
      s.budget_work = number(j["budget"].at(1));
      s.budget_time = number(j["budget"].at(2));
    }
    return s;
  }
};

// The options a restart may change (output, cadence, speed); every other option is the identity of
// the run, fingerprinted into its checkpoints and run.json.
const std::set<std::string>& restart_may_change() {
  static const std::set<std::string> options{"restart",        "out",          "t-end",         "threads",
                                             "fftw-planner",   "fftw-wisdom",  "stats-interval", "gradient-stats",
                                             "average-from",   "checkpoint-interval", "snapshot-interval",
                                             "progress-interval"};
  return options;
}

std::string fingerprint_of(const nlohmann::json& options) {
  nlohmann::json identity = nlohmann::json::object();
  for (const auto& [name, entry] : options.items())
    if (!restart_may_change().count(name) && name != "config" && name != "overwrite") identity[name] = entry.at("value");
  return fl::configuration_fingerprint(identity);
}

// The files of a flow run folder.
const std::vector<std::string>& run_entries() {
  static const std::vector<std::string> entries{"run.json",     "summary.json", "log.txt",  "flow_stats.csv",
                                                "flow_stats_extended.csv", "spectrum.csv", "field.h5",
                                                "checkpoint",   "snapshots"};
  return entries;
}

// "; F is intact: restart from it with --restart F" for the newest intact flow state of the run in
// `out` (its checkpoint or its field file) other than `bad`, or "; no other intact checkpoint ...".
std::string intact_alternative(const std::filesystem::path& bad, const std::filesystem::path& out,
                               const std::string& fingerprint) {
  std::optional<std::pair<std::int64_t, std::filesystem::path>> best;
  for (const auto& candidate : {out / "checkpoint" / "flow.h5", out / "field.h5"}) {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(candidate) || std::filesystem::equivalent(candidate, bad, ec)) continue;
    try {
      fl::FlowFileRun info;
      const auto state = fl::read_flow_state(candidate, &info);
      if (!fingerprint.empty() && info.fingerprint != fingerprint) continue;
      if (!best || state.step > best->first) best = std::make_pair(state.step, candidate);
    } catch (const std::exception&) {
    }
  }
  if (!best) return "; no other intact checkpoint of this run is in " + out.string();
  return "; " + best->second.string() + " is intact: restart from it with --restart " + best->second.string();
}

// A restart: the checkpoint (verified), the run it continues, and the command line completed with
// the run's own settings.
struct Restart {
  std::filesystem::path path;
  fl::FlowState state;
  std::optional<RunState> run;  // empty: a checkpoint written before checkpoints recorded their run
};

Restart open_restart(CommandLine& cl, const std::filesystem::path& out) {
  Restart r;
  r.path = get<std::string>(cl, "restart");
  if (!std::filesystem::is_regular_file(r.path))
    reject("restart", r.path.string(), "an existing agglo flow checkpoint file (HDF5)");
  const std::string expected = run_kind(out) == "flow" ? recorded_fingerprint(out) : std::string();
  fl::FlowFileRun info;
  try {
    r.state = fl::read_flow_state(r.path, &info);
  } catch (const fl::DamagedFile& e) {
    throw UsageError(std::string("--restart: ") + e.what() + intact_alternative(r.path, out, expected));
  } catch (const std::exception& e) {
    reject("restart", r.path.string(), std::string("an agglo flow checkpoint file (HDF5): ") + e.what());
  }
  if (!expected.empty() && !info.fingerprint.empty() && info.fingerprint != expected)
    throw UsageError("--restart = " + r.path.string() + " belongs to another configuration than the run in --out = " +
                     out.string() + " (fingerprint " + info.fingerprint + ", its run.json has " + expected + ")" +
                     intact_alternative(r.path, out, expected));
  if (info.record.empty()) {
    // An older checkpoint: the physics it holds is checked; the run's end must be given.
    if (!has(cl, "t-end") || cl.values["t-end"].defaulted())
      throw UsageError("--restart = " + r.path.string() +
                       " was written before checkpoints recorded their run: give --t-end to continue it");
    const nlohmann::json held{{"grid", {{"value", r.state.n}}},
                              {"viscosity", {{"value", r.state.parameters.viscosity}}},
                              {"dt", {{"value", r.state.parameters.dt}}}};
    std::set<std::string> not_held;
    for (const auto& [name, value] : cl.values)
      if (!held.contains(name)) not_held.insert(name);
    check_restart_options(cl, held, not_held);
    return r;
  }
  try {
    r.run = RunState::from_json(nlohmann::json::parse(info.record));
  } catch (const std::exception& e) {
    reject("restart", r.path.string(), std::string("a flow checkpoint with a readable run record (") + e.what() + ")");
  }
  check_restart_options(cl, r.run->options, restart_may_change());
  take_stored_options(cl, r.run->options);
  return r;
}

// Times and intervals as step counts of `step`; steps_in refuses those that would overflow.
struct Cadence {
  std::int64_t stats = 0, checkpoint = 0, snapshot = 0;
};
Cadence cadence_of(const CommandLine& cl, double step, const std::string& dt_name) {
  const auto every = [&](const char* option) -> std::int64_t {
    const double interval = get<double>(cl, option);
    return interval > 0 ? std::max<std::int64_t>(1, steps_in(option, interval, dt_name, step)) : 0;
  };
  steps_in("t-end", get<double>(cl, "t-end"), dt_name, step);
  return Cadence{every("stats-interval"), every("checkpoint-interval"), every("snapshot-interval")};
}

// Steps the flow from where `run` stands to --t-end, writing statistics, checkpoints, snapshots
// and the summary.
int continue_flow(const CommandLine& cl, fl::NavierStokesSolver& s, const std::filesystem::path& out, RunLog& log,
                  RunState& run, const std::string& fingerprint, bool restarted) {
  const double t_end = get<double>(cl, "t-end");
  const double average_from = get<double>(cl, "average-from");
  const bool gradients = get<std::string>(cl, "gradient-stats") == "on";
  const double progress_interval = get<double>(cl, "progress-interval");
  const double run_dt = s.dt();
  const auto stats_file = out / "flow_stats.csv";
  const auto extended_file = out / "flow_stats_extended.csv";
  const auto spectrum_file = out / "spectrum.csv";
  std::vector<std::string> stats_rows, extended_rows, spectrum_rows;
  if (restarted) {  // continue the files of the run that wrote the checkpoint
    stats_rows = rows_up_to(stats_file, s.time() + 0.5 * run_dt);
    extended_rows = rows_up_to(extended_file, s.time() + 0.5 * run_dt);
    spectrum_rows = rows_up_to(spectrum_file, s.time() + 0.5 * run_dt);
  }
  // Rows of the run after the checkpoint (a restart from an older checkpoint) are dropped.
  std::erase_if(run.rows, [&](const AverageRow& r) { return r.time > s.time() + 0.5 * run_dt; });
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

  const std::string dt_name = restarted ? "dt (of the checkpoint)" : "dt";
  const Cadence cadence = cadence_of(cl, run_dt, dt_name);
  const std::int64_t stats_every = cadence.stats, checkpoint_every = cadence.checkpoint,
                     snapshot_every = cadence.snapshot;
  const std::int64_t first_step = s.step_count();
  const std::int64_t last_step = first_step + steps_in("t-end", t_end - s.time(), dt_name, run_dt);
  const double average_start = average_from >= 0 ? average_from : run.t_start + 0.5 * (t_end - run.t_start);
  fl::FlowStatistics last;

  auto record_statistics = [&]() {
    const fl::FlowStatistics st = fl::compute_statistics(s, gradients);
    s.update_physical_fields();
    const double work = s.forcing_work() + s.body_force_work();
    double eps_budget = std::nan("");
    if (run.have_budget && s.time() > run.budget_time)
      eps_budget = ((work - run.budget_work) - (st.energy - run.budget_energy)) / (s.time() - run.budget_time);
    run.budget_energy = st.energy;
    run.budget_work = work;
    run.budget_time = s.time();
    run.have_budget = true;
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
    run.rows.push_back(AverageRow::of(st, std::isnan(eps_budget) ? st.dissipation : eps_budget));
    if (!std::isfinite(st.energy))
      throw std::runtime_error("the flow blew up (energy is not finite) at t = " + std::to_string(st.time) +
                               "; reduce --dt, or check the inputs " +
                               given_values(cl, {"viscosity", "dt", "initial", "initial-energy", "initial-peak",
                                                 "tg-velocity", "forcing", "forcing-scheme", "forcing-wavenumber",
                                                 "forcing-energy", "forcing-power", "forcing-relaxation-time"}));
    last = st;
  };

  const auto checkpoint_dir = out / "checkpoint";
  auto state_file = [&]() { return fl::FlowFileRun{run.to_json().dump(), fingerprint, true}; };
  auto write_checkpoint = [&]() {
    std::filesystem::create_directories(checkpoint_dir);
    fl::write_flow_state(checkpoint_dir / "flow.h5", s.state(), state_file());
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
  {
    std::ostringstream m;
    m << "agglo flow: " << s.n() << "^3, nu = " << s.viscosity() << ", dt = " << run_dt << ", t = " << s.time()
      << " -> " << t_end << ", forcing " << fl::to_string(s.forcing().scheme) << ", " << get<int>(cl, "threads")
      << " thread(s); output in " << out.string();
    log.line(m.str());
  }
  if (!restarted) record_statistics();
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
      log.line(line.str());
    }
  }

  write_checkpoint();
  if (!interrupted) fl::write_flow_state(out / "field.h5", s.state(), state_file());
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  const std::int64_t steps = s.step_count() - first_step;
  nlohmann::json summary;
  summary["interrupted"] = interrupted;
  summary["t_start"] = run.t_start;
  summary["t_end"] = s.time();
  summary["steps"] = s.step_count() - run.step_start;
  summary["restarts"] = run.record.value("restarts", nlohmann::json::array()).size();
  summary["wall_seconds"] = wall;
  summary["seconds_per_step"] = steps > 0 ? wall / double(steps) : 0.0;
  summary["grid"] = s.n();
  summary["viscosity"] = s.viscosity();
  summary["dt"] = run_dt;
  summary["forcing"] = {{"scheme", fl::to_string(s.forcing().scheme)},
                        {"band_wavenumber", s.forcing().band_wavenumber},
                        {"target_energy", s.forcing().target_energy},
                        {"power", s.forcing().power},
                        {"relaxation_time", s.forcing().relaxation_time}};
  summary["time_average"] =
      time_averages(run.rows, average_start, s.time(), run_dt, s.viscosity(), s.grid().max_resolved_wavenumber());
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
        << steps << " steps (" << format_duration(wall) << ")\n";
  const auto& a = summary["time_average"];
  if (!a.is_null()) {
    table << "  time average over t in [" << average_start << ", " << s.time() << "], " << a["rows"].get<double>()
          << " rows:\n"
          << "    Re_lambda = " << a["Re_lambda"].get<double>() << "   u' = " << a["u_rms"].get<double>()
          << "   epsilon = " << a["epsilon"].get<double>() << "   eta = " << a["eta"].get<double>()
          << "   tau_k = " << a["tau_k"].get<double>() << "   T_e = " << a["T_e"].get<double>()
          << "   kmax eta = " << a["kmax_eta"].get<double>() << "\n";
  }
  if (interrupted)
    table << "  checkpoint: " << (checkpoint_dir / "flow.h5").string() << " (continue with --restart "
          << (checkpoint_dir / "flow.h5").string() << " --out " << out.string() << ")\n";
  else
    table << "  field for agglo dnsdem: " << (out / "field.h5").string() << "\n";
  std::cout << table.str();
  log.line(table.str().substr(0, table.str().find('\n')), false);
  return 0;
}

int run_flow(const std::vector<std::string>& args) {
  const auto options = flow_options();
  auto parsed = parse_command_line("flow", "--out DIR [options]", args, options);
  if (!parsed) return 0;
  CommandLine& cl = *parsed;
  if (!has(cl, "out")) throw UsageError("--out is required: the folder to write the results into");
  std::optional<Restart> restart;
  if (!get<std::string>(cl, "restart").empty()) restart = open_restart(cl, get<std::string>(cl, "out"));

  // ---- validate every option before any work ----
  const int grid_n = get<int>(cl, "grid");
  if (grid_n < 8 || grid_n > 4096 || grid_n % 2 != 0) reject("grid", grid_n, "an even number of points, 8 to 4096");
  const double viscosity = require_non_negative(cl, "viscosity");
  const double dt = require_positive(cl, "dt");
  const double t_end = require_positive(cl, "t-end");
  const int threads = get<int>(cl, "threads");
  if (threads < 1 || threads > fl::kMaxThreads) reject("threads", threads, "1 to " + std::to_string(fl::kMaxThreads));
  const std::string dealias = require_one_of(cl, "dealias", {"cubic", "spherical"});
  const std::string planner = require_one_of(cl, "fftw-planner", {"estimate", "measure", "patient"});
  const std::string initial = get<std::string>(cl, "initial");
  const long long seed = get<long long>(cl, "seed");
  if (seed < 0) reject("seed", seed, "an integer >= 0");
  const double initial_energy = require_positive(cl, "initial-energy");
  const double initial_peak = require_positive(cl, "initial-peak");
  const double tg_velocity = get<double>(cl, "tg-velocity");
  if (!std::isfinite(tg_velocity) || tg_velocity == 0.0) reject("tg-velocity", tg_velocity, "a finite number != 0");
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
  require_non_negative(cl, "checkpoint-interval");
  require_non_negative(cl, "snapshot-interval");
  require_positive(cl, "progress-interval");
  const bool is_file = initial != "random" && initial != "taylor-green";
  if (!restart && is_file && !fl::is_flow_state_file(initial))
    reject("initial", initial, "random, taylor-green or an existing agglo flow field file (HDF5)");
  std::optional<fl::FlowState> initial_state;
  if (!restart && is_file) {
    try {
      initial_state = fl::read_flow_state(initial);
    } catch (const std::exception& e) {
      reject("initial", initial, std::string("a readable agglo flow field file: ") + e.what());
    }
  }
  if (!restart) cadence_of(cl, dt, "dt");  // before any work; a restart checks with the checkpoint's dt
  if (forcing_mode == "auto") forcing_mode = initial == "taylor-green" ? "off" : "on";
  const std::string wisdom_file = get<std::string>(cl, "fftw-wisdom");

  const OutputClaim claim{.command = "flow",
                          .entries = run_entries(),
                          .overwrite = overwrite_given(cl),
                          .continuing = restart.has_value(),
                          .hint = "continue it with --restart " + get<std::string>(cl, "out") + "/checkpoint/flow.h5"};
  const OutputFolder folder(get<std::string>(cl, "out"), claim);
  const auto& out = folder.path();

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
  if (restart) {
    solver = fl::NavierStokesSolver::from_state(restart->state, grid);
  } else {
    solver = std::make_unique<fl::NavierStokesSolver>(grid, fl::SolverParameters{viscosity, dt}, forcing);
    if (initial == "random") {
      fl::set_random_field(*solver, {initial_energy, initial_peak, static_cast<std::uint64_t>(seed)});
    } else if (initial == "taylor-green") {
      fl::set_taylor_green(*solver, tg_velocity);
    } else {
      const fl::FlowState& from = *initial_state;
      solver->set_velocity_hat(fl::resample_spectral(from.velocity_hat, from.n, solver->grid()));
      solver->seed = from.seed;
      solver->initial_condition = initial;
    }
  }
  const double planning_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - planning_start).count();
  fl::NavierStokesSolver& s = *solver;
  const double run_dt = s.dt();
  if (t_end <= s.time() + 0.5 * run_dt)
    reject("t-end", t_end,
           restart ? "later than the checkpoint's time " + std::to_string(s.time()) +
                         " (the run reached its --t-end; give a later one to continue it)"
                   : "later than the start time " + std::to_string(s.time()));

  s.update_physical_fields();
  const double cfl0 = fl::cfl_number(s);
  if (cfl0 > 1.0) {
    std::ostringstream m;
    m << "gives a CFL number max|u| dt/dx = " << cfl0 << " for the initial field; at most 1 is allowed";
    reject("dt", run_dt, m.str());
  }

  RunLog log(out / "log.txt", &std::cerr);
  if (restart) {
    std::ostringstream m;
    m << "agglo flow: restarting from " << restart->path.string() << " at t = " << s.time() << " (step "
      << s.step_count() << ", " << s.n() << "^3)";
    log.line(m.str());
  }

  // The run this invocation continues (or starts): its record, start, statistics rows and budget.
  RunState run;
  if (restart && restart->run) {
    run = *restart->run;
    run.record["restarts"].push_back({{"started_utc", utc_now()},
                                      {"arguments", cl.arguments},
                                      {"checkpoint", restart->path.string()},
                                      {"t", s.time()}});
  } else {
    run.t_start = s.time();
    run.step_start = s.step_count();
    run.record = run_record("flow", cl, s.seed);
    run.record["derived"] = {{"dx", s.dx()},
                             {"kmax", s.grid().max_resolved_wavenumber()},
                             {"initial_cfl", cfl0},
                             {"start_time", s.time()},
                             {"forcing_scheme", fl::to_string(s.forcing().scheme)},
                             {"initial_condition", s.initial_condition},
                             {"fftw_planning_seconds", planning_seconds}};
    run.record["fingerprint"] = fingerprint_of(run.record["configuration"]["options"]);
  }
  run.options = resolved_configuration("flow", cl)["options"];
  const std::string fingerprint = run.record.value("fingerprint", std::string());
  write_json_atomically(out / "run.json", run.record);

  try {
    return continue_flow(cl, s, out, log, run, fingerprint, restart.has_value());
  } catch (const std::exception& e) {
    log.line(std::string("agglo flow: FAILED: ") + e.what(), false);
    throw;
  }
}
}  // namespace

AGGLO_COMMAND(flow, "DNS of forced isotropic turbulence or the Taylor-Green vortex; statistics and field files",
              run_flow);

}  // namespace agglo::tools
