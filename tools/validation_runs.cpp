#include "tools/validation_runs.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <set>
#include <sstream>

#include "model/breakage_fraction.hpp"
#include "model/calibration.hpp"
#include "model/impact_velocity.hpp"
#include "model/prediction.hpp"
#include "model/turbulent_collision.hpp"

namespace agglo::tools {

namespace m = agglo::model;

namespace {

const char* kModel = "model vs DNS-DEM";
const char* kConstants = "constants vs paper";

std::string fmt(double v) {
  std::ostringstream s;
  s.precision(3);
  s << v;
  return s.str();
}
double tol(double sigma, double r, double reference) { return std::max(3.0 * sigma, r * std::abs(reference)); }
std::string tol_text(double r) { return "tolerance max(3 sigma, " + fmt(r) + " |reference|)"; }

std::string label(const m::RunMeasurement& r) {
  return r.name + " (St " + fmt(r.stokes) + ", Ad " + fmt(r.adhesion) + ", Ad_n " + fmt(r.impact_adhesion) + ")";
}

std::optional<m::TabulatedImpactVelocity> singlet_doublet_pdf(const std::vector<double>& v_lo, const std::vector<double>& v_hi,
                                                              const std::vector<double>& counts) {
  if (std::accumulate(counts.begin(), counts.end(), 0.0) <= 0.0) return std::nullopt;
  std::vector<double> edges{v_lo.front()}, density;
  for (std::size_t i = 0; i < v_lo.size(); ++i) {
    edges.push_back(v_hi[i]);
    density.push_back(counts[i] / (v_hi[i] - v_lo[i]));
  }
  return m::TabulatedImpactVelocity(edges, density);
}

// Psi of a run's own singlet-doublet histograms.
std::optional<m::Estimate> run_breakage_fraction(const m::RunFolder& run) {
  const auto* pc = run.collision_histogram("singlet-doublet");
  if (!pc) return std::nullopt;
  const double nc = pc->normalisation_count();
  const auto* pb = run.breakage_histogram("singlet-doublet");
  const double nb = pb ? pb->normalisation_count() : 0.0;
  if (!(nc > 0.0) || nb > nc) return std::nullopt;
  return m::binomial_fraction(nb, nc);
}

void scaling_check(CheckTable& table, const std::vector<const m::RunMeasurement*>& group, bool radius,
                   const std::string& name, double expected) {
  std::vector<double> x, y, w;
  for (const auto* r : group) {
    x.push_back(std::log(radius ? r->radius : *r->singlet_density));
    y.push_back(std::log(r->doublet_rate->value));
    w.push_back(*r->doublet_breakages);
  }
  const auto fit = m::fit_line(x, y, w, m::ErrorScaling::inflate, name.c_str());
  const auto s = fit.slope_estimate();
  table.add(kModel, name + " at St " + fmt(group.front()->stokes) + ", Ad " + fmt(group.front()->adhesion) + " (" +
                        std::to_string(group.size()) + " runs)",
            s.value, expected, std::max(3.0 * s.sigma, 0.3),
            "paper fig_rpnpscaling; weighted log-log fit by doublet breakages; tolerance max(3 sigma, 0.3)");
}

}  // namespace

RunChecksOutput check_runs(CheckTable& table, const std::vector<m::RunFolder>& runs, const m::CalibrationOptions& options) {
  RunChecksOutput out;
  auto& fig = out.figure_data;
  fig = nlohmann::json::object();
  m::CalibrationOptions o = options;
  o.skip_sparse = true;  // validation reports sparse runs as notes, it does not stop
  const auto rep = m::calibrate_runs(runs, o, "validate");
  out.calibration = rep.calibration;
  out.notes = rep.notes;
  const auto cal = m::Calibration::from_json(rep.calibration, "fitted from the runs");
  const auto paper = m::Calibration::paper();

  // ---- per-run figure data -------------------------------------------------------------------
  fig["runs"] = nlohmann::json::array();
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const auto& run = runs[i];
    const auto& r = rep.runs[i];
    nlohmann::json j = {{"name", r.name}, {"stokes", r.stokes}, {"adhesion", r.adhesion}, {"impact_adhesion", r.impact_adhesion},
                        {"radius", r.radius}, {"N_C", r.collisions}, {"N_S", r.sticks}, {"N_R", r.rebounds}, {"N_B", r.breakages}};
    nlohmann::json counts = {{"t", {}}, {"N_C", {}}, {"N_S", {}}, {"N_R", {}}, {"N_B", {}}};
    for (const auto& c : run.counts) {
      counts["t"].push_back(c.t);
      counts["N_C"].push_back(c.collisions);
      counts["N_S"].push_back(c.sticks);
      counts["N_R"].push_back(c.rebounds);
      counts["N_B"].push_back(c.breakages);
    }
    j["counts"] = counts;
    auto hist = [](const m::VelocityHistogram* h) {
      nlohmann::json a = {{"v", nlohmann::json::array()}, {"pdf", nlohmann::json::array()}, {"count", nlohmann::json::array()}};
      if (!h) return a;
      for (std::size_t k = 0; k < h->v_lo.size(); ++k) {
        a["v"].push_back(0.5 * (h->v_lo[k] + h->v_hi[k]));
        a["pdf"].push_back(h->pdf[k]);
        a["count"].push_back(h->count[k]);
      }
      return a;
    };
    j["pdf_collision"] = hist(run.collision_histogram("singlet-doublet"));
    j["pdf_breakage"] = hist(run.breakage_histogram("singlet-doublet"));
    if (r.doublet_rate_normalised)
      j["doublet"] = {{"normalised", r.doublet_rate_normalised->value}, {"sigma", r.doublet_rate_normalised->sigma},
                      {"rate", r.doublet_rate->value}, {"singlet_density", *r.singlet_density}};
    if (run.breakage_by_size) {
      nlohmann::json s = {{"A", {}}, {"N_mean", {}}, {"N_breakages", {}}, {"f_over_G", {}}};
      for (const auto& row : *run.breakage_by_size) {
        s["A"].push_back(row.size);
        s["N_mean"].push_back(row.mean_number);
        s["N_breakages"].push_back(row.breakages);
        s["f_over_G"].push_back(row.rate / r.shear_rate);
      }
      s["min_breakages"] = options.min_size_breakages;
      if (r.size_fit) s["fit"] = {{"zeta", r.size_fit->slope}, {"chi", r.size_fit->intercept},
                                  {"zeta_sigma", std::sqrt(r.size_fit->var_slope)}};
      j["size"] = s;
    }
    // Q at singlet-doublet collisions and at the breakages of doublets hit by singlets (fig_vortex b, c).
    auto mean_q = [](const std::vector<double>& q) -> nlohmann::json {
      if (q.size() < 2) return nullptr;
      const double mean = std::accumulate(q.begin(), q.end(), 0.0) / static_cast<double>(q.size());
      double var = 0.0;
      for (double x : q) var += (x - mean) * (x - mean);
      var /= static_cast<double>(q.size() - 1);
      return {{"mean", mean}, {"sigma", std::sqrt(var / static_cast<double>(q.size()))}, {"count", q.size()}};
    };
    if (run.events) {
      std::vector<double> q;
      for (const auto& e : *run.events)
        if (std::min(e.size_i, e.size_j) == 1 && std::max(e.size_i, e.size_j) == 2) q.push_back(e.q);
      j["Q_collision"] = mean_q(q);
    }
    if (run.breakages) {
      std::vector<double> q;
      for (const auto& b : *run.breakages)
        if (b.mechanism == m::BreakageMechanism::collision && b.size_target == 2 && b.size_hitter == 1)
          q.push_back(b.q);
      j["Q_breakage"] = mean_q(q);
    }
    fig["runs"].push_back(j);
  }

  // ---- psi per run: Psi from P_C and psi --------------------------------------------------------
  fig["psi"] = nlohmann::json::array();
  for (const auto& g : rep.transfer_functions) {
    nlohmann::json j = {{"stokes", g.stokes}, {"adhesion", g.adhesion}, {"runs", g.runs}, {"Psi", g.breakage_fraction.value},
                        {"Psi_sigma", g.breakage_fraction.sigma}};
    nlohmann::json v = nlohmann::json::array(), p = nlohmann::json::array(), s = nlohmann::json::array(), used = nlohmann::json::array();
    for (std::size_t k = 0; k < g.bins.size(); ++k) {
      const auto& b = g.bins[k];
      if (b.collisions <= 0.0) continue;
      v.push_back(b.v);
      p.push_back(b.psi);
      s.push_back(b.sigma);
      used.push_back(g.fit && std::find(g.fit->linear_bins.begin(), g.fit->linear_bins.end(), k) != g.fit->linear_bins.end());
    }
    j["v"] = v;
    j["psi"] = p;
    j["sigma"] = s;
    j["linear"] = used;
    const std::string who = (g.runs.size() == 1 ? g.runs.front() : g.runs.front() + " +" + std::to_string(g.runs.size() - 1)) +
                            " (St " + fmt(g.stokes) + ", Ad " + fmt(g.adhesion) + ")";
    if (!g.fit) {
      table.not_run(kModel, "Psi from P_C and the fitted psi, " + who, g.not_fitted, "eq_Psi");
      fig["psi"].push_back(j);
      continue;
    }
    j["vc1"] = g.fit->vc1.value;
    j["slope"] = g.fit->slope.value;
    j["vc1_sigma"] = g.fit->vc1.sigma;
    j["slope_sigma"] = g.fit->slope.sigma;
    j["Psi_fit"] = g.fitted_breakage_fraction;
    const double psi_meas = g.breakage_fraction.value, sig = g.breakage_fraction.sigma;
    table.add(kModel, "Psi = int P_C psi (run's own psi fit) vs measured N_B/N_C, " + who, g.fitted_breakage_fraction, psi_meas,
              tol(sig, 0.15, psi_meas), "eq_Psi, eq_psi_fitting; " + tol_text(0.15));
    std::vector<double> lo, hi;
    for (const auto& b : g.bins) {
      lo.push_back(b.v_lo);
      hi.push_back(b.v_hi);
    }
    const auto pc = singlet_doublet_pdf(lo, hi, g.collision_counts);
    auto psi_from = [&](const m::Calibration& c) -> std::optional<double> {
      if (!pc || !(g.adhesion < c.slope.reference_adhesion)) return std::nullopt;
      return m::breakage_fraction(*pc, m::TransferFunction::from_laws(g.adhesion, c.slope, c.onset));
    };
    if (rep.slope_law) {
      if (auto v2 = psi_from(cal)) {
        j["Psi_calibrated"] = *v2;
        table.add(kModel, "Psi = int P_C psi (calibrated Ad laws) vs measured, " + who, *v2, psi_meas, tol(sig, 0.25, psi_meas),
                  "eq_Psi with eq_slopad_fitting and v_C1 = b Ad^2 fitted across the runs; " + tol_text(0.25) + " (fig_psi b)");
      } else {
        table.not_run(kModel, "Psi from the calibrated Ad laws, " + who, "Ad >= fitted Ad_0 (the slope law ends there)", "eq_slopad_fitting");
      }
    }
    if (auto v3 = psi_from(paper)) {
      j["Psi_paper"] = *v3;
      table.add(kModel, "Psi = int P_C psi (the paper's Ad laws) vs measured, " + who, *v3, psi_meas, tol(sig, 0.25, psi_meas),
                "eq_Psi with psi of eq_psi_fitting, eq_slopad_fitting (2.1, 13) and v_C1 = 7.4e-4 Ad^2; " + tol_text(0.25));
    }
    fig["psi"].push_back(j);
  }

  // ---- eq_col_bdl2 per run ------------------------------------------------------------------
  const double s12 = std::pow((m::gyration_radius(1, 1.0, 1.8, 1.3) + m::gyration_radius(2, 1.0, 1.8, 1.3)) / 2.0, 2.0);
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const auto& r = rep.runs[i];
    const auto& info = runs[i].info;
    const auto psi = run_breakage_fraction(runs[i]);
    const std::string name = "f_br(2) = n(1) S_12 Psi Gamma(1,1) (eq_col_bdl2) vs measured, " + label(r);
    if (!r.doublet_rate) {
      table.not_run(kModel, name, r.doublet_not_measured, "eq_col_bdl2");
      continue;
    }
    if (!psi || !(info.gamma11_measured > 0.0)) {
      table.not_run(kModel, name, "run.json has no measured Gamma(1,1) or no singlet-doublet histograms", "eq_col_bdl2");
      continue;
    }
    const double model = *r.singlet_density * s12 * psi->value * info.gamma11_measured;
    const double sigma = std::hypot(r.doublet_rate->sigma, model * psi->sigma / std::max(psi->value, 1e-300));
    table.add(kModel, name, model, r.doublet_rate->value, tol(sigma, 0.25, r.doublet_rate->value),
              "eq_col_bdl2 with S_12 = " + fmt(s12) + " (R_g(2) = r_p (2/1.3)^(1/1.8)); " + tol_text(0.25) + " (fig_fbrcompare a)");
  }

  // ---- population-balance prediction vs the DNS-DEM time series -----------------------------
  fig["prediction"] = nlohmann::json::array();
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const auto& run = runs[i];
    const auto& info = run.info;
    const auto& r = rep.runs[i];
    const std::string name = "population balance vs DNS-DEM, " + label(r);
    if (!run.agglomerates || run.agglomerates->empty() || !(info.volume > 0.0)) {
      table.not_run(kModel, name, "the run has no agglomerates.csv or no volume", "model/prediction.hpp");
      continue;
    }
    try {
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
      std::string inputs = "calibrated p_S(Ad_n)";
      if (std::find(rep.fitted.begin(), rep.fitted.end(), "sticking_probability") == rep.fitted.end() && r.collisions > 0.0) {
        in.sticking_probability = r.sticks / r.collisions;
        inputs = "the run's N_S/N_C = " + fmt(*in.sticking_probability) + " as p_S";
      }
      if (run.collision_histogram("singlet-doublet") && run.collision_histogram("singlet-doublet")->total_count() > 0.0) {
        in.impact_velocity_file = run.path + "/pdf_collision.csv";
        inputs += ", the run's singlet-doublet P_C(v_n)";
      }
      const double n0 = info.particle_count / info.volume;
      in.primary_number_density = n0;
      const auto setup = m::build_prediction(in);
      m::PopulationBalanceSolver solver(setup.problem, m::FftPlanning::estimate);
      std::set<double> times_set;
      for (const auto& s : *run.agglomerates)
        if (s.t > 0.0) times_set.insert(s.t);
      if (times_set.empty()) throw std::invalid_argument("agglomerates.csv has no sample after t = 0");
      const std::vector<double> times(times_set.begin(), times_set.end());
      m::PopulationState state{0.0, m::monodisperse_distribution(in.max_size, n0), 0.0};
      nlohmann::json series = {{"t", {}}, {"N1_model", {}}, {"N2_model", {}}, {"NB_model", {}}, {"N1_dns", {}}, {"N2_dns", {}}};
      double nb_model = 0.0, last_t = 0.0, last_rate = 0.0;
      {
        auto rates0 = solver.rates(state.n);
        for (std::size_t k = 2; k < rates0.breakage_loss.size(); ++k) last_rate += rates0.breakage_loss[k];
      }
      m::IntegratorOptions io;
      io.rtol = 1e-6;
      double n1_last = 0, n2_last = 0;
      solver.integrate(state, times.back(), io, times, [&](const m::PopulationState& s) {
        // N_B(t) = V int sum_k f_br(k) n_k dt (trapezoid between the output times)
        auto rates = solver.rates(s.n);
        double rate = 0.0;
        for (std::size_t k = 2; k < rates.breakage_loss.size(); ++k) rate += rates.breakage_loss[k];
        nb_model += 0.5 * (rate + last_rate) * (s.time - last_t) * info.volume;
        last_rate = rate;
        last_t = s.time;
        series["t"].push_back(s.time);
        series["N1_model"].push_back(s.n[1] * info.volume);
        series["N2_model"].push_back(s.n[2] * info.volume);
        series["NB_model"].push_back(nb_model);
        n1_last = s.n[1] * info.volume;
        n2_last = s.n[2] * info.volume;
      });
      for (double t : times) {
        series["N1_dns"].push_back(m::mean_number_in_window(*run.agglomerates, 1, t, t));
        series["N2_dns"].push_back(m::mean_number_in_window(*run.agglomerates, 2, t, t));
      }
      nlohmann::json nb_dns = nlohmann::json::array();
      for (double t : times) {
        double v = 0.0;
        for (const auto& c : run.counts)
          if (c.t <= t) v = c.breakages;
        nb_dns.push_back(v);
      }
      series["NB_dns"] = nb_dns;
      series["name"] = r.name;
      fig["prediction"].push_back(series);
      const double t_last = times.back();
      const double n1 = m::mean_number_in_window(*run.agglomerates, 1, t_last, t_last);
      const double n2 = m::mean_number_in_window(*run.agglomerates, 2, t_last, t_last);
      const double nb = nb_dns.back().get<double>();
      const std::string src = "model/prediction.hpp (calibration from the runs, " + inputs +
                              ", the run's vbar_n and Gamma(1,1)/Gamma_0, monodisperse start); " + tol_text(0.3) +
                              ", sigma = sqrt(N)";
      table.add(kModel, "N(1) at t = " + fmt(t_last) + ", " + name, n1_last, n1, tol(std::sqrt(n1), 0.3, n1), src);
      table.add(kModel, "N(2) at t = " + fmt(t_last) + ", " + name, n2_last, n2, tol(std::sqrt(n2), 0.3, n2), src);
      table.add(kModel, "N_B at t = " + fmt(t_last) + ", " + name, nb_model, nb, tol(std::sqrt(nb), 0.3, nb), src);
    } catch (const std::exception& e) {
      table.not_run(kModel, name, e.what(), "model/prediction.hpp");
    }
  }

  // ---- scalings with r_p and n(1) -------------------------------------------------------------
  {
    std::map<std::pair<long, long>, std::vector<const m::RunMeasurement*>> groups;
    for (const auto& r : rep.runs)
      if (r.doublet_rate)
        groups[{std::lround(std::log(r.stokes) * 50.0), std::lround(std::log(r.adhesion) * 50.0)}].push_back(&r);
    bool radius_done = false, density_done = false;
    for (const auto& [key, g] : groups) {
      std::map<long, std::vector<const m::RunMeasurement*>> by_density, by_radius;
      for (const auto* r : g) {
        by_radius[std::lround(std::log(*r->singlet_density) * 50.0)].push_back(r);
        by_density[std::lround(std::log(r->radius) * 50.0)].push_back(r);
      }
      for (const auto& [k, same_n] : by_radius) {
        std::set<long> radii;
        for (const auto* r : same_n) radii.insert(std::lround(std::log(r->radius) * 50.0));
        if (radii.size() >= 2) {
          scaling_check(table, same_n, true, "exponent of f_br(2) vs r_p", 2.0);
          radius_done = true;
        }
      }
      for (const auto& [k, same_r] : by_density) {
        std::set<long> densities;
        for (const auto* r : same_r) densities.insert(std::lround(std::log(*r->singlet_density) * 50.0));
        if (densities.size() >= 2) {
          scaling_check(table, same_r, false, "exponent of f_br(2) vs n(1)", 1.0);
          density_done = true;
        }
      }
    }
    if (!radius_done)
      table.not_run(kModel, "f_br(2) ∝ r_p^2", "no two runs at the same St, Ad and n(1) with different r_p", "fig_rpnpscaling a");
    if (!density_done)
      table.not_run(kModel, "f_br(2) ∝ n(1)", "no two runs at the same St, Ad and r_p with different n(1)", "fig_rpnpscaling b");
  }

  // ---- fitted constants next to the paper's -----------------------------------------------
  auto constant = [&](const std::string& name, const std::optional<m::Estimate>& e, double ref, double r, const std::string& src,
                      const std::string& missing) {
    if (e) table.add(kConstants, name, e->value, ref, tol(e->sigma, r, ref), src + "; " + tol_text(r));
    else table.not_run(kConstants, name, missing, src);
  };
  auto opt = [](bool have, const m::Estimate& e) { return have ? std::optional<m::Estimate>(e) : std::nullopt; };
  const std::string no_tf = "transfer_function not fitted (needs psi at 2 Ad)";
  constant("slope coefficient a of (v_C2-v_C1)^-1 = -a ln(Ad/Ad_0)", opt(rep.slope_law.has_value(), rep.slope_law ? rep.slope_law->coefficient : m::Estimate{}),
           2.1, 0.3, "eq_slopad_fitting", no_tf);
  constant("slope reference Ad_0", opt(rep.slope_law.has_value(), rep.slope_law ? rep.slope_law->reference : m::Estimate{}), 13.0, 0.3,
           "eq_slopad_fitting", no_tf);
  constant("onset prefactor b of v_C1 = b Ad^2", opt(rep.onset_law.has_value(), rep.onset_law ? rep.onset_law->coefficient : m::Estimate{}),
           7.4e-4, 0.3, "paper Sec. 3.2, fig_transformation c", no_tf);
  const std::string no_db = "doublet_breakage not fitted (needs f_br(2) at 2 Ad_n)";
  constant("f_br(2) prefactor C", opt(rep.doublet_law.has_value(), rep.doublet_law ? rep.doublet_law->prefactor : m::Estimate{}), 86.0, 0.3,
           "eq_fbr_vs_adn", no_db);
  constant("f_br(2) exponent k", opt(rep.doublet_law.has_value(), rep.doublet_law ? rep.doublet_law->rate : m::Estimate{}), 0.12, 0.3,
           "eq_fbr_vs_adn", no_db);
  const std::string no_z = "size_breakage not fitted (needs zeta at 2 Ad_n)";
  constant("zeta prefactor", opt(rep.zeta_law.has_value(), rep.zeta_law ? rep.zeta_law->prefactor : m::Estimate{}), 0.012, 0.3,
           "eq_fbr_vs_A, fig_sizeeffect d", no_z);
  constant("zeta exponent", opt(rep.zeta_law.has_value(), rep.zeta_law ? rep.zeta_law->exponent : m::Estimate{}), -0.81, 0.3,
           "eq_fbr_vs_A, fig_sizeeffect d", no_z);
  {
    double lo = INFINITY, hi = 0.0;
    for (const auto& r : rep.runs) {
      lo = std::min(lo, r.impact_adhesion);
      hi = std::max(hi, r.impact_adhesion);
    }
    const bool law = rep.sticking_law && rep.sticking_law->line.slope > 0.0;
    for (auto [p, ref, name] : {std::tuple{0.05, 1.5, "rebound-regime boundary Ad_n (p_S = 0.05)"},
                                std::tuple{0.95, 35.0, "sticking-regime boundary Ad_n (p_S = 0.95)"}}) {
      const bool bracketed = lo < ref && hi > ref;
      if (law && bracketed) {
        const auto e = rep.sticking_law->inverse(p);
        table.add(kConstants, name, e.value, ref, tol(e.sigma, 0.3, ref),
                  "paper Sec. 3.1, fig_nevent2 (logistic fit of N_S/N_C in ln Ad_n); " + tol_text(0.3));
      } else {
        table.not_run(kConstants, name,
                      law ? "the runs' Ad_n range [" + fmt(lo) + ", " + fmt(hi) + "] does not bracket " + fmt(ref)
                          : "no increasing sticking fraction over at least 2 Ad_n",
                      "fig_nevent2");
      }
    }
  }
  // Gamma(1,1)/Gamma_0 by the St a run was configured with (the measured flow's St differs by a few
  // per cent: 5.32 for a configured 5.8), else by the measured St; runs at one St pooled (weighted).
  const double paper_st[] = {1.4, 2.9, 5.8, 12.0}, paper_ratio[] = {7.0, 10.2, 11.1, 11.0};
  for (int k = 0; k < 4; ++k) {
    double sum = 0.0, weights = 0.0;
    std::size_t count = 0;
    for (const auto& r : rep.runs) {
      double configured = NAN;
      for (const auto& f : runs)
        if (f.path == r.path) configured = f.info.configured_stokes;
      const double st = std::isfinite(configured) ? configured : r.stokes;
      if (!r.kernel_ratio || !(std::abs(st / paper_st[k] - 1.0) < 0.05) || !(r.kernel_ratio->sigma > 0.0)) continue;
      const double w = 1.0 / (r.kernel_ratio->sigma * r.kernel_ratio->sigma);
      sum += w * r.kernel_ratio->value;
      weights += w;
      ++count;
    }
    const std::string name = "Gamma(1,1)/Gamma_0 at St = " + fmt(paper_st[k]);
    if (count > 0) {
      const double value = sum / weights, sigma = 1.0 / std::sqrt(weights);
      table.add(kConstants, name + " (" + std::to_string(count) + " run" + (count > 1 ? "s" : "") + ")", value,
                paper_ratio[k], tol(sigma, 0.15, paper_ratio[k]), "paper Sec. 3.2; " + tol_text(0.15));
    } else {
      table.not_run(kConstants, name, "no run at this Stokes number (configured or measured)", "paper Sec. 3.2");
    }
  }

  // constants for the figures
  fig["laws"] = {{"paper", {{"slope_coefficient", 2.1}, {"slope_reference", 13.0}, {"onset_prefactor", 7.4e-4},
                            {"doublet_prefactor", 86.0}, {"doublet_exponent", 0.12}, {"zeta_prefactor", 0.012},
                            {"zeta_exponent", -0.81}}}};
  nlohmann::json fitted = nlohmann::json::object();
  if (rep.slope_law) {
    fitted["slope_coefficient"] = rep.slope_law->coefficient.value;
    fitted["slope_reference"] = rep.slope_law->reference.value;
  }
  if (rep.onset_law) fitted["onset_prefactor"] = rep.onset_law->coefficient.value;
  if (rep.doublet_law) {
    fitted["doublet_prefactor"] = rep.doublet_law->prefactor.value;
    fitted["doublet_exponent"] = rep.doublet_law->rate.value;
  }
  if (rep.zeta_law) {
    fitted["zeta_prefactor"] = rep.zeta_law->prefactor.value;
    fitted["zeta_exponent"] = rep.zeta_law->exponent.value;
  }
  fig["laws"]["fitted"] = fitted;
  return out;
}

}  // namespace agglo::tools
