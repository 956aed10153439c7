// The population-balance prediction (model/prediction.hpp) against the time series of a DNS-DEM
// run: calibrated from the runs, the run's St, Ad, n0, measured vbar_n and Gamma(1,1)/Gamma_0,
// monodisperse start; N(1), N(2) and N_B at the last sample. Tolerance 3 sqrt(sigma^2 + sigma_ref^2)
// (run_check_support.hpp): sigma of the prediction propagated from its measured inputs (p_S, Psi,
// Gamma(1,1)/Gamma_0, each moved by its 1-sigma: binomial in N_S of N_C and N_B of N_C(1,2), Poisson in
// N_C(1,1)), sigma_ref = sqrt(N) of the run's count (Poisson; one run has no replica scatter).
#include <algorithm>
#include <array>
#include <cmath>
#include <set>
#include <stdexcept>
#include <vector>

#include "model/prediction.hpp"
#include "model/run_folder_format.hpp"
#include "validation/checks/run_check_support.hpp"

namespace agglo::validation {

namespace m = agglo::model;

namespace {

const char* kModel = "model vs DNS-DEM";

// The prediction's inputs from the run; `described` receives which collision statistics are the
// run's own.
m::PredictionInputs prediction_inputs(const m::RunFolder& run, const m::RunMeasurement& r, const m::CalibrationReport& rep,
                                      const m::Calibration& cal, std::string& described) {
  const auto& info = run.info;
  m::PredictionInputs in;
  in.flow.viscosity = info.viscosity;
  in.flow.u_rms = info.u_rms;
  in.flow.dissipation = std::isfinite(info.dissipation) && info.dissipation > 0.0
                            ? info.dissipation
                            : info.viscosity / (info.kolmogorov_time * info.kolmogorov_time);
  in.particles.radius = info.radius;
  in.particles.density = info.density;
  in.particles.surface_energy = info.surface_energy;
  in.max_size = 512;
  in.mean_impact_velocity = info.mean_impact_velocity;
  if (info.gamma11_over_gamma0 > 0.0) in.kernel_ratio = info.gamma11_over_gamma0;
  in.calibration = cal;
  // The run's own collision statistics where the runs could not calibrate them: its measured
  // sticking fraction (p_S needs runs at two Ad_n) and its singlet-doublet P_C(v_n).
  described = "calibrated p_S(Ad_n)";
  if (std::find(rep.fitted.begin(), rep.fitted.end(), "sticking_probability") == rep.fitted.end() && r.collisions > 0.0) {
    in.sticking_probability = r.sticks / r.collisions;
    described = "the run's N_S/N_C = " + fmt(*in.sticking_probability) + " as p_S";
  }
  if (run.collision_histogram("singlet-doublet") && run.collision_histogram("singlet-doublet")->total_count() > 0.0) {
    in.impact_velocity_file = run.path + "/" + std::string(m::run_folder_format::PdfCollisionCsv::file);
    described += ", the run's singlet-doublet P_C(v_n)";
  }
  in.primary_number_density = info.particle_count / info.volume;
  return in;
}

// The sample times of agglomerates.csv after t = 0.
std::vector<double> sample_times(const m::RunFolder& run) {
  std::set<double> times_set;
  for (const auto& s : *run.agglomerates)
    if (s.t > 0.0) times_set.insert(s.t);
  if (times_set.empty()) throw std::invalid_argument("agglomerates.csv has no sample after t = 0");
  return {times_set.begin(), times_set.end()};
}

double total_breakage_rate(m::PopulationBalanceSolver& solver, const std::vector<double>& n) {
  const auto rates = solver.rates(n);
  double rate = 0.0;
  for (std::size_t k = 2; k < rates.breakage_loss.size(); ++k) rate += rates.breakage_loss[k];
  return rate;
}

// Integrates the prediction to the run's sample times (`times` receives them): N(1), N(2) and
// N_B(t) = V int sum_k f_br(k) n_k dt (trapezoid between the output times) of the model, and the run's.
nlohmann::json prediction_series(const m::RunFolder& run, const m::PredictionInputs& in, std::vector<double>& times) {
  const double volume = run.info.volume;
  const auto setup = m::build_prediction(in);
  m::PopulationBalanceSolver solver(setup.problem, m::FftPlanning::estimate);
  times = sample_times(run);
  m::PopulationState state{0.0, m::monodisperse_distribution(in.max_size, in.primary_number_density), 0.0};
  nlohmann::json series = {{"t", {}}, {"N1_model", {}}, {"N2_model", {}}, {"NB_model", {}}, {"N1_dns", {}}, {"N2_dns", {}}};
  double nb_model = 0.0, last_t = 0.0, last_rate = total_breakage_rate(solver, state.n);
  m::IntegratorOptions io;
  io.rtol = 1e-6;
  solver.integrate(state, times.back(), io, times, [&](const m::PopulationState& s) {
    const double rate = total_breakage_rate(solver, s.n);
    nb_model += 0.5 * (rate + last_rate) * (s.time - last_t) * volume;
    last_rate = rate;
    last_t = s.time;
    series["t"].push_back(s.time);
    series["N1_model"].push_back(s.n[1] * volume);
    series["N2_model"].push_back(s.n[2] * volume);
    series["NB_model"].push_back(nb_model);
  });
  nlohmann::json nb_dns = nlohmann::json::array();
  for (double t : times) {
    series["N1_dns"].push_back(m::mean_number_in_window(*run.agglomerates, 1, t, t));
    series["N2_dns"].push_back(m::mean_number_in_window(*run.agglomerates, 2, t, t));
    double v = 0.0;
    for (const auto& c : run.counts)
      if (c.t <= t) v = c.breakages;
    nb_dns.push_back(v);
  }
  series["NB_dns"] = nb_dns;
  return series;
}

// 1-sigma of the predicted N(1), N(2), N_B at the last sample from the inputs' 1-sigma: each input
// moved by its sigma in turn, the changes added in quadrature (the inputs are independent counts).
std::array<double, 3> prediction_sigma(const m::RunFolder& run, const m::RunMeasurement& r, const m::PredictionInputs& in,
                                       const std::array<double, 3>& central) {
  const auto setup = m::build_prediction(in);
  const auto* sd = run.collision_histogram("singlet-doublet");
  const double n_sd = sd ? sd->normalisation_count() : 0.0;
  const double psi = setup.breakage_fraction;
  std::vector<m::PredictionInputs> moved;
  if (r.collisions > 0.0) {
    auto p = in;
    p.sticking_probability = std::min(1.0, setup.sticking_probability + r.sticking_fraction.sigma);
    moved.push_back(p);
  }
  if (n_sd > 0.0 && psi > 0.0) {
    auto p = in;
    p.breakage_fraction = std::min(1.0, psi + std::sqrt(psi * (1.0 - psi) / n_sd));
    moved.push_back(p);
  }
  if (r.kernel_ratio && in.kernel_ratio) {
    auto p = in;
    p.kernel_ratio = *in.kernel_ratio + r.kernel_ratio->sigma;
    moved.push_back(p);
  }
  std::array<double, 3> var{0.0, 0.0, 0.0};
  for (const auto& p : moved) {
    std::vector<double> times;
    const auto s = prediction_series(run, p, times);
    const double v[3] = {s["N1_model"].back().get<double>(), s["N2_model"].back().get<double>(), s["NB_model"].back().get<double>()};
    for (int k = 0; k < 3; ++k) var[k] += (v[k] - central[k]) * (v[k] - central[k]);
  }
  return {std::sqrt(var[0]), std::sqrt(var[1]), std::sqrt(var[2])};
}

}  // namespace

std::optional<nlohmann::json> check_prediction(CheckTable& table, const m::RunFolder& run, const m::RunMeasurement& r,
                                               const m::CalibrationReport& rep, const m::Calibration& cal) {
  const auto& info = run.info;
  const std::string name = "population balance vs DNS-DEM, " + run_label(r);
  if (!run.agglomerates || run.agglomerates->empty() || !(info.volume > 0.0)) {
    table.not_run(kModel, name, "the run has no agglomerates.csv or no volume", "model/prediction.hpp");
    return std::nullopt;
  }
  try {
    std::string inputs;
    const auto in = prediction_inputs(run, r, rep, cal, inputs);
    std::vector<double> times;
    auto series = prediction_series(run, in, times);
    series["name"] = r.name;
    const double t_last = times.back();
    const double n1_last = series["N1_model"].back().get<double>(), n2_last = series["N2_model"].back().get<double>();
    const double nb_model = series["NB_model"].back().get<double>();
    const double n1 = m::mean_number_in_window(*run.agglomerates, 1, t_last, t_last);
    const double n2 = m::mean_number_in_window(*run.agglomerates, 2, t_last, t_last);
    const double nb = series["NB_dns"].back().get<double>();
    const auto sigma = prediction_sigma(run, r, in, {n1_last, n2_last, nb_model});
    const std::string src = "model/prediction.hpp (calibration from the runs, " + inputs +
                            ", the run's vbar_n and Gamma(1,1)/Gamma_0, monodisperse start)";
    const std::string basis = "sigma of the prediction from its inputs p_S, Psi, Gamma(1,1)/Gamma_0 moved by their 1-sigma "
                              "(binomial, Poisson); sigma_ref = sqrt(N) of the run's count; no systematic";
    add_with(table, kModel, "N(1) at t = " + fmt(t_last) + ", " + name, n1_last, n1, Tolerance{sigma[0], std::sqrt(n1), 0.0, basis}, src);
    add_with(table, kModel, "N(2) at t = " + fmt(t_last) + ", " + name, n2_last, n2, Tolerance{sigma[1], std::sqrt(n2), 0.0, basis}, src);
    add_with(table, kModel, "N_B at t = " + fmt(t_last) + ", " + name, nb_model, nb, Tolerance{sigma[2], std::sqrt(nb), 0.0, basis}, src);
    return series;
  } catch (const std::exception& e) {
    table.not_run(kModel, name, e.what(), "model/prediction.hpp");
    return std::nullopt;
  }
}

}  // namespace agglo::validation
