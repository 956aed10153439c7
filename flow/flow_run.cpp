#include "flow/flow_run.hpp"

#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "flow/atomic_file.hpp"

namespace agglo::flow {

// ---- start ---------------------------------------------------------------------------------

std::unique_ptr<NavierStokesSolver> new_flow(const GridOptions& grid, const SolverParameters& parameters,
                                             const ForcingParameters& forcing, const InitialField& initial) {
  auto solver = std::make_unique<NavierStokesSolver>(grid, parameters, forcing);
  switch (initial.kind) {
    case InitialField::Kind::random:
      set_random_field(*solver, initial.random);
      break;
    case InitialField::Kind::taylor_green:
      set_taylor_green(*solver, initial.tg_velocity);
      break;
    case InitialField::Kind::state:
      solver->set_velocity_hat(resample_spectral(initial.state->velocity_hat, initial.state->n, solver->grid()));
      solver->seed = initial.state->seed;
      solver->initial_condition = initial.name;
      break;
  }
  return solver;
}

SpinUpEnd spin_up(NavierStokesSolver& solver, std::int64_t steps,
                  const std::function<void(const NavierStokesSolver&)>& progress, const std::function<bool()>& stop) {
  for (std::int64_t s = 0; s < steps; ++s) {
    if (stop && stop()) return SpinUpEnd::stopped;
    solver.step();
    if (!std::isfinite(solver.energy())) return SpinUpEnd::blew_up;
    if (progress && (s + 1) % std::max<std::int64_t>(1, steps / 10) == 0) progress(solver);
  }
  return SpinUpEnd::done;
}

// ---- statistics ----------------------------------------------------------------------------

AverageRow AverageRow::of(const FlowStatistics& s, double eps_budget) {
  return {s.time, s.energy, s.dissipation, eps_budget, s.u_rms, s.re_lambda, s.kolmogorov_length,
          s.kolmogorov_time, s.eddy_turnover_time, s.kmax_eta, s.taylor_microscale, s.integral_length,
          s.derivative_skewness, s.q_rms};
}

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

namespace {
// JSON keeps finite numbers exactly (shortest round trip); NaN travels as null.
nlohmann::json number(double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr); }
double number(const nlohmann::json& j) { return j.is_null() ? std::nan("") : j.get<double>(); }

// Rows of a CSV file whose first column is <= t_max.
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

void write_csv(const std::filesystem::path& path, const char* header, const std::vector<std::string>& rows) {
  AtomicFile file(path);
  file.stream() << header << "\n";
  for (const auto& r : rows) file.stream() << r << "\n";
  file.commit();
}
}  // namespace

nlohmann::json FlowRunState::to_json() const {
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

FlowRunState FlowRunState::from_json(const nlohmann::json& j) {
  FlowRunState s;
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

void FlowTables::continue_files(const std::filesystem::path& folder, double t_max) {
  stats = rows_up_to(folder / "flow_stats.csv", t_max);
  extended = rows_up_to(folder / "flow_stats_extended.csv", t_max);
  spectrum = rows_up_to(folder / "spectrum.csv", t_max);
}

void FlowTables::write(const std::filesystem::path& folder, bool with_spectrum) const {
  write_csv(folder / "flow_stats.csv", "t,E,epsilon,u_rms,Re_lambda,eta,tau_k,T_e,kmax_eta", stats);
  write_csv(folder / "flow_stats_extended.csv",
            "t,E,epsilon,epsilon_budget,u_rms,lambda,Re_lambda,eta,tau_k,L,T_e,L_over_u,kmax_eta,"
            "derivative_skewness,Q_mean,Q_rms,forcing_power,body_force_power,cfl,divergence",
            extended);
  if (with_spectrum) write_csv(folder / "spectrum.csv", "t,k,E_k", spectrum);
}

FlowStatistics record_statistics(NavierStokesSolver& s, FlowRunState& run, FlowTables& tables, bool gradients) {
  const FlowStatistics st = compute_statistics(s, gradients);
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
  tables.stats.push_back(row.str());
  std::ostringstream ext;
  ext.precision(10);
  ext << st.time << ',' << st.energy << ',' << st.dissipation << ',' << eps_budget << ',' << st.u_rms << ','
      << st.taylor_microscale << ',' << st.re_lambda << ',' << st.kolmogorov_length << ',' << st.kolmogorov_time
      << ',' << st.integral_length << ',' << st.eddy_turnover_time << ',' << st.integral_time << ',' << st.kmax_eta
      << ',' << (gradients ? st.derivative_skewness : std::nan("")) << ','
      << (gradients ? st.q_mean : std::nan("")) << ',' << (gradients ? st.q_rms : std::nan("")) << ','
      << s.last_forcing_power() << ',' << s.last_body_force_power() << ',' << cfl_number(s) << ','
      << s.max_divergence();
  tables.extended.push_back(ext.str());
  for (std::size_t k = 1; k < st.spectrum.size(); ++k) {
    if (st.spectrum[k] <= 0.0) continue;
    std::ostringstream sp;
    sp.precision(10);
    sp << st.time << ',' << k << ',' << st.spectrum[k];
    tables.spectrum.push_back(sp.str());
  }
  run.rows.push_back(AverageRow::of(st, std::isnan(eps_budget) ? st.dissipation : eps_budget));
  return st;
}

// ---- stepping ------------------------------------------------------------------------------

bool step_flow(NavierStokesSolver& s, std::int64_t last_step, const FlowCadence& cadence, const FlowLoopHooks& hooks) {
  while (s.step_count() < last_step) {
    if (hooks.stop && hooks.stop()) return false;
    s.step();
    const std::int64_t step = s.step_count();  // absolute, so a restarted run keeps the same cadence
    if ((cadence.stats > 0 && step % cadence.stats == 0) || step == last_step)
      if (hooks.on_statistics) hooks.on_statistics();
    if (cadence.checkpoint > 0 && step % cadence.checkpoint == 0 && step != last_step)
      if (hooks.on_checkpoint) hooks.on_checkpoint();
    if (cadence.snapshot > 0 && step % cadence.snapshot == 0)
      if (hooks.on_snapshot) hooks.on_snapshot();
    if (hooks.after_step) hooks.after_step();
  }
  return true;
}

}  // namespace agglo::flow
