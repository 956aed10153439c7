#include "validation/checks/synthetic_run.hpp"

#include <gsl/gsl_randist.h>
#include <gsl/gsl_rng.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <nlohmann/json.hpp>
#include <vector>

#include "agglo_version.hpp"
#include "flow/atomic_file.hpp"
#include "model/paper_constants.hpp"
#include "model/run_folder_format.hpp"
#include "model/transfer_function.hpp"
#include "model/turbulent_collision.hpp"
#include "model/units.hpp"

namespace agglo::validation {

namespace {

namespace format = model::run_folder_format;
namespace fs = std::filesystem;

struct Event {
  double t, v;
  long si, sj;
  bool stick;
};
struct Breakage {
  double t, v;
  long size, hitter;
};

// The truth's laws at the spec's St and Ad.
struct Truth {
  model::FlowConditions flow;
  double tau_k = 0.0, shear = 0.0, rho = 0.0, gamma = 0.0, vbar = 0.0, adn_nominal = 0.0, p_stick = 0.0;
  double sigma = 0.0;  // of the Rayleigh P_C: vbar / sqrt(2)
  model::TransferFunction psi{0.0, 1.0};
};

// What was drawn, and the numbers derived from it.
struct Drawn {
  std::vector<Event> events;        // time order
  std::vector<Breakage> breakages;  // time order
  std::vector<double> v_sd, v_ss, v_break_sd, v_break_all;  // v_n in the pdf window, per class
  std::vector<double> size_mean, size_breaks;               // Nbar(A), N_br(A) for A = 2..max_size
  double vbar_measured = 0.0, adn = 0.0, fbr2 = 0.0, doublets = 0.0, singlets = 0.0, volume = 0.0;
};

using Rng = std::unique_ptr<gsl_rng, decltype(&gsl_rng_free)>;

std::vector<double> histogram(const std::vector<double>& v, double width, std::size_t bins) {
  std::vector<double> h(bins, 0.0);
  for (double x : v) {
    const auto i = static_cast<std::size_t>(x / width);
    if (i < bins) h[i] += 1.0;
  }
  return h;
}

bool in_window(double t, const std::array<double, 2>& w) { return t >= w[0] && t <= w[1]; }

Truth truth_at(const SyntheticRunSpec& spec) {
  Truth l;
  l.flow.viscosity = spec.viscosity;
  l.flow.dissipation = spec.dissipation;
  l.flow.u_rms = spec.u_rms;
  l.tau_k = model::kolmogorov_time(l.flow);
  l.shear = 1.0 / l.tau_k;
  l.rho = model::density_for_stokes(spec.stokes, spec.radius, l.flow);
  l.gamma = model::surface_energy_for_adhesion(spec.adhesion, spec.radius, l.rho, l.flow);
  l.vbar = spec.truth.mean_impact_velocity(spec.stokes) * spec.u_rms;
  l.adn_nominal = l.gamma / (l.rho * l.vbar * l.vbar * spec.radius);
  l.psi = model::TransferFunction::from_laws(spec.adhesion, spec.truth.slope, spec.truth.onset);
  l.p_stick = spec.truth.sticking(l.adn_nominal);
  l.sigma = l.vbar / std::sqrt(2.0);
  return l;
}

// Singlet-doublet collisions in the pdf window (each may break the doublet), as many
// singlet-singlet ones in it and again as many outside it; sorted by time.
void draw_collisions(const SyntheticRunSpec& spec, const Truth& truth, gsl_rng* rng, Drawn& d) {
  const double t0 = spec.pdf_window[0], t1 = spec.pdf_window[1], dt_pdf = t1 - t0;
  auto collide = [&](double t, long si, long sj) {
    const double v = gsl_ran_rayleigh(rng, truth.sigma);
    const bool stick = gsl_rng_uniform(rng) < truth.p_stick;
    d.events.push_back({t, v, si, sj, stick});
    return v;
  };
  const std::size_t n_sd = spec.singlet_doublet_collisions;
  for (std::size_t i = 0; i < n_sd; ++i) {
    const double t = t0 + dt_pdf * gsl_rng_uniform(rng);
    const double v = collide(t, 1, 2);
    if (gsl_rng_uniform(rng) < truth.psi(v)) d.breakages.push_back({t, v, 2, 1});
  }
  for (std::size_t i = 0; i < n_sd; ++i) collide(t0 + dt_pdf * gsl_rng_uniform(rng), 1, 1);
  for (std::size_t i = 0; i < n_sd; ++i) {
    const double outside = t0 + (spec.t_end - t1);  // [0, t0) and (t1, t_end]
    const double u = outside * gsl_rng_uniform(rng);
    collide(u < t0 ? u : t1 + (u - t0) + 1e-9, 1, 1);
  }
  std::sort(d.events.begin(), d.events.end(), [](const Event& a, const Event& b) { return a.t < b.t; });
  double sum_v2 = 0.0;
  for (const auto& e : d.events) {
    sum_v2 += e.v * e.v;
    if (in_window(e.t, spec.pdf_window)) (e.si == 1 && e.sj == 2 ? d.v_sd : d.v_ss).push_back(e.v);
  }
  d.vbar_measured = std::sqrt(sum_v2 / static_cast<double>(d.events.size()));
  d.adn = truth.gamma / (truth.rho * d.vbar_measured * d.vbar_measured * spec.radius);
}

// E[psi(v)] under the Rayleigh P_C (midpoint rule on [0, 8 sigma]) times the collisions.
double expected_doublet_breakages(const Truth& truth, std::size_t collisions) {
  const double sigma = truth.sigma;
  double s = 0.0;
  const int steps = 20000;
  for (int i = 0; i < steps; ++i) {
    const double v = (i + 0.5) * 8.0 * sigma / steps;
    s += truth.psi(v) * v / (sigma * sigma) * std::exp(-0.5 * v * v / (sigma * sigma)) * 8.0 * sigma / steps;
  }
  return s * static_cast<double>(collisions);
}

// Doublets in the pdf window: the number that makes the expected breakages give f_br(2); the
// singlets (as many singlet-singlet as singlet-doublet collisions are drawn: N_C(1,2)/(N(1) N(2)) =
// S_12 N_C(1,1)/(N(1)(N(1) - 1)/2) gives N(1) = 2 S_12 N(2) + 1) and the box volume follow.
void set_populations(const SyntheticRunSpec& spec, const Truth& truth, Drawn& d) {
  const double dt_pdf = spec.pdf_window[1] - spec.pdf_window[0];
  const double expected = expected_doublet_breakages(truth, spec.singlet_doublet_collisions);
  d.fbr2 = spec.truth.doublet_breakage.rate(truth.adn_nominal, spec.radius, spec.singlet_density, truth.tau_k);
  d.doublets = expected / (d.fbr2 * dt_pdf);
  const auto& radius = spec.truth.collision_radius;
  d.singlets = 2.0 * model::singlet_doublet_ratio(radius.fractal_dimension, radius.fractal_prefactor) * d.doublets + 1.0;
  d.volume = d.singlets / spec.singlet_density;
}

// Size window: Poisson breakages per size with the truth's f_br(A) = G (zeta A + chi); then the
// breakages in time order and their v_n in the pdf window.
void draw_size_window(const SyntheticRunSpec& spec, const Truth& truth, gsl_rng* rng, Drawn& d) {
  const double s0 = spec.size_window[0], dt_size = spec.size_window[1] - s0;
  for (long a = 2; a <= spec.max_size; ++a) {
    const double nbar = std::round(spec.size_window_doublets * std::pow(spec.size_ratio, static_cast<double>(a - 2)));
    const double rate = spec.truth.size_breakage.rate(static_cast<std::size_t>(a), truth.adn_nominal, truth.shear);
    const double nb = static_cast<double>(gsl_ran_poisson(rng, rate * nbar * dt_size));
    d.size_mean.push_back(nbar);
    d.size_breaks.push_back(nb);
    for (long k = 0; k < static_cast<long>(nb); ++k)
      d.breakages.push_back({s0 + dt_size * gsl_rng_uniform(rng), gsl_ran_rayleigh(rng, truth.sigma), a, 1});
  }
  std::sort(d.breakages.begin(), d.breakages.end(), [](const Breakage& a, const Breakage& b) { return a.t < b.t; });
  for (const auto& b : d.breakages) {
    if (in_window(b.t, spec.pdf_window)) {
      d.v_break_all.push_back(b.v);
      if (b.size == 2 && b.hitter == 1) d.v_break_sd.push_back(b.v);
    }
  }
}

// ---- the files ------------------------------------------------------------------------------
// Each written through flow::AtomicFile (complete or absent; its stream prints 17 significant
// digits unless a table sets its own precision).

void write_pdf(const fs::path& file, const SyntheticRunSpec& spec,
               const std::vector<std::pair<std::string, const std::vector<double>*>>& classes) {
  const std::size_t bins = static_cast<std::size_t>(std::llround(spec.v_max / spec.bin_width));
  flow::AtomicFile atomic(file);
  std::ostream& out = atomic.stream();
  out.precision(12);
  out << format::csv_header<format::VelocityPdfCsv>();
  for (const auto& [name, values] : classes) {
    const auto h = histogram(*values, spec.bin_width, bins);
    const double total = static_cast<double>(values->size());
    for (std::size_t i = 0; i < bins; ++i)
      out << name << "," << i * spec.bin_width << "," << (i + 1) * spec.bin_width << "," << h[i] << ","
          << (total > 0 ? h[i] / (total * spec.bin_width) : 0.0) << "\n";
  }
  atomic.commit();
}

// Every class of the pdf files is over the pdf window.
void write_pdf_files(const fs::path& dir, const SyntheticRunSpec& spec, const Drawn& d) {
  std::vector<double> window_all;
  for (const auto& e : d.events)
    if (in_window(e.t, spec.pdf_window)) window_all.push_back(e.v);
  write_pdf(dir / format::PdfCollisionCsv::file, spec,
            {{"all", &window_all}, {"singlet-singlet", &d.v_ss}, {"singlet-doublet", &d.v_sd}});
  write_pdf(dir / format::PdfBreakageCsv::file, spec, {{"singlet-doublet", &d.v_break_sd}, {"all", &d.v_break_all}});
}

void write_events(const fs::path& dir, const Drawn& d) {
  using C = format::EventsCsv;
  flow::AtomicFile atomic(dir / C::file);
  std::ostream& out = atomic.stream();
  out.precision(10);
  out << format::csv_header<C>();
  long id = 0;
  for (const auto& e : d.events) {
    out << e.t << "," << id << "," << id + 1 << "," << e.si << "," << e.sj << "," << e.v << ","
        << (e.stick ? C::stick : C::rebound) << "," << (e.stick ? 0.05 : 0.001) << "," << -0.1 << "\n";
    id += 2;
  }
  atomic.commit();
}

void write_breakages(const fs::path& dir, const Drawn& d) {
  using C = format::BreakagesCsv;
  flow::AtomicFile atomic(dir / C::file);
  std::ostream& out = atomic.stream();
  out.precision(10);
  out << format::csv_header<C>();
  long id = 0;
  for (const auto& b : d.breakages) {
    out << b.t << "," << id << "," << id + 1 << "," << b.size << "," << b.size << ",1," << b.size - 1 << "," << C::collision
        << "," << b.v << "," << b.hitter << ",0.5,-0.2\n";
    id += 2;
  }
  atomic.commit();
}

// Cumulative counts at t = 0, 1, ..., t_end. Returns the totals {N_C, N_S, N_R, N_B}.
std::array<double, 4> write_counts(const fs::path& dir, const SyntheticRunSpec& spec, const Drawn& d) {
  double nc = 0, ns = 0, nr = 0, nb = 0;
  flow::AtomicFile atomic(dir / format::CountsCsv::file);
  std::ostream& out = atomic.stream();
  out << format::csv_header<format::CountsCsv>();
  std::size_t ie = 0, ib = 0;
  for (int t = 0; t <= static_cast<int>(spec.t_end); ++t) {
    while (ie < d.events.size() && d.events[ie].t <= t) {
      nc += 1;
      (d.events[ie].stick ? ns : nr) += 1;
      ++ie;
    }
    while (ib < d.breakages.size() && d.breakages[ib].t <= t) {
      nb += 1;
      ++ib;
    }
    out << t << "," << nc << "," << ns << "," << nr << "," << nb << "," << nb << ",0\n";
  }
  atomic.commit();
  return {nc, ns, nr, nb};
}

void write_agglomerates(const fs::path& dir, const SyntheticRunSpec& spec, const Drawn& d) {
  flow::AtomicFile atomic(dir / format::AgglomeratesCsv::file);
  std::ostream& out = atomic.stream();
  out << format::csv_header<format::AgglomeratesCsv>();
  for (int t = 0; t <= static_cast<int>(spec.t_end); ++t) {
    out << t << ",1," << std::round(d.singlets) << "\n";
    if (t >= spec.size_window[0] && t <= spec.size_window[1]) {
      for (std::size_t k = 0; k < d.size_mean.size(); ++k)
        if (d.size_mean[k] > 0) out << t << "," << k + 2 << "," << d.size_mean[k] << "\n";
    } else {
      out << t << ",2," << d.doublets << "\n";
    }
  }
  atomic.commit();
}

void write_breakage_by_size(const fs::path& dir, const SyntheticRunSpec& spec, const Drawn& d) {
  const double dt_size = spec.size_window[1] - spec.size_window[0];
  flow::AtomicFile atomic(dir / format::BreakageBySizeCsv::file);
  std::ostream& out = atomic.stream();
  out.precision(12);
  out << format::csv_header<format::BreakageBySizeCsv>();
  for (std::size_t k = 0; k < d.size_mean.size(); ++k)
    if (d.size_mean[k] > 0)
      out << k + 2 << "," << d.size_mean[k] << "," << d.size_breaks[k] << "," << d.size_breaks[k] << ","
          << d.size_breaks[k] / (d.size_mean[k] * dt_size) << "\n";
  atomic.commit();
}

void write_flow_stats(const fs::path& dir, const SyntheticRunSpec& spec, const Truth& truth) {
  const double eta = model::kolmogorov_length(truth.flow), re_lambda = model::taylor_reynolds_number(truth.flow);
  flow::AtomicFile atomic(dir / format::FlowStatsCsv::file);
  std::ostream& out = atomic.stream();
  out.precision(10);
  out << format::csv_header<format::FlowStatsCsv>();
  for (int t = 0; t <= static_cast<int>(spec.t_end); t += 5)
    out << t << "," << 1.5 * spec.u_rms * spec.u_rms << "," << spec.dissipation << "," << spec.u_rms << "," << re_lambda << ","
        << eta << "," << truth.tau_k << "," << model::paper::eddy_turnover_time << ",1.5\n";
  atomic.commit();
}

void write_run_json(const fs::path& dir, const SyntheticRunSpec& spec, const Truth& truth, const Drawn& d,
                    const std::array<double, 4>& totals) {
  const auto [nc, ns, nr, nb] = totals;
  const double eta = model::kolmogorov_length(truth.flow), re_lambda = model::taylor_reynolds_number(truth.flow);
  const double gamma0 = model::zero_inertia_kernel(spec.radius, truth.flow);
  const double ratio = spec.truth.kernel_ratio(spec.stokes) * spec.truth.kernel_radius.factor(spec.radius, spec.u_rms * truth.tau_k);
  const double t0 = spec.pdf_window[0], t1 = spec.pdf_window[1], s0 = spec.size_window[0], s1 = spec.size_window[1];
  nlohmann::json run = {
      {"program", "agglo"}, {"version", kVersion}, {"git", kGitDescribe}, {"seed", spec.seed},
      {"started_utc", "synthetic"},
      {"configuration", {{"synthetic", true}, {"generator", "agglo::validation::write_synthetic_run"}}},
      {"particles", {{"count", spec.particle_count > 0.0 ? spec.particle_count : std::round(d.singlets + 2.0 * d.doublets)}, {"radius", spec.radius}, {"density", truth.rho},
                     {"surface_energy", truth.gamma}, {"young_modulus", nullptr}, {"poisson_ratio", nullptr},
                     {"restitution", nullptr}, {"friction_coefficient", 0.3}, {"critical_rolling_angle", 0.01},
                     {"lubrication", spec.lubrication}}},
      {"flow", {{"grid", 128}, {"viscosity", spec.viscosity}, {"box_length", std::cbrt(d.volume)}}},
      {"time_steps", {{"fluid", 0.005}, {"particle", 2.5e-4}, {"collision", 6.25e-6}, {"tau_C", 0.005}}},
      {"windows", {{"pdf", {t0, t1}}, {"size", {s0, s1}}}},
      {"derived", {{"stokes", spec.stokes}, {"adhesion", spec.adhesion}, {"impact_adhesion", d.adn},
                   {"mean_impact_velocity", d.vbar_measured}, {"kolmogorov_time", truth.tau_k}, {"shear_rate", truth.shear},
                   {"u_rms", spec.u_rms}, {"dissipation", spec.dissipation}, {"gamma0_11", gamma0},
                   {"gamma11_measured", ratio * gamma0}, {"gamma11_over_gamma0", ratio},
                   {"singlet_density_mean_pdf_window", spec.singlet_density}, {"volume", d.volume}}},
      {"flow_statistics", {{"Re_lambda", re_lambda}, {"u_rms", spec.u_rms}, {"epsilon", spec.dissipation}, {"eta", eta},
                           {"tau_k", truth.tau_k}, {"T_e", model::paper::eddy_turnover_time}, {"kmax_eta", 1.5}}},
      {"totals", {{"N_C", nc}, {"N_S", ns}, {"N_R", nr}, {"N_B", nb}, {"N_B_collision", nb}, {"N_B_shear", 0}}},
      {"truth", {{"psi_vc1", truth.psi.vc1()}, {"psi_slope", truth.psi.slope()}, {"sticking_probability", truth.p_stick},
                 {"impact_adhesion_nominal", truth.adn_nominal}, {"doublet_rate", d.fbr2}}},
      {"completed", true}, {"t_end", spec.t_end}};
  flow::write_text_atomically(dir / format::run_json, run.dump(2) + "\n");
}

}  // namespace

void write_synthetic_run(const fs::path& dir, const SyntheticRunSpec& spec) {
  fs::create_directories(dir);
  const Truth truth = truth_at(spec);
  Rng rng(gsl_rng_alloc(gsl_rng_mt19937), &gsl_rng_free);
  gsl_rng_set(rng.get(), static_cast<unsigned long>(spec.seed));
  Drawn d;
  draw_collisions(spec, truth, rng.get(), d);
  set_populations(spec, truth, d);
  draw_size_window(spec, truth, rng.get(), d);

  write_pdf_files(dir, spec, d);
  write_events(dir, d);
  write_breakages(dir, d);
  const auto totals = write_counts(dir, spec, d);
  write_agglomerates(dir, spec, d);
  write_breakage_by_size(dir, spec, d);
  write_flow_stats(dir, spec, truth);
  write_run_json(dir, spec, truth, d, totals);
}

}  // namespace agglo::validation
