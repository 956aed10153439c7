#include "tools/validation_synthetic.hpp"

#include <gsl/gsl_randist.h>
#include <gsl/gsl_rng.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <vector>

#include "agglo_version.hpp"
#include "model/transfer_function.hpp"
#include "model/turbulent_collision.hpp"
#include "model/units.hpp"
#include "tools/output.hpp"

namespace agglo::tools {

namespace {

struct Event {
  double t, v;
  long si, sj;
  bool stick;
};
struct Breakage {
  double t, v;
  long size, hitter;
};

std::vector<double> histogram(const std::vector<double>& v, double width, std::size_t bins) {
  std::vector<double> h(bins, 0.0);
  for (double x : v) {
    const auto i = static_cast<std::size_t>(x / width);
    if (i < bins) h[i] += 1.0;
  }
  return h;
}

}  // namespace

void write_synthetic_run(const std::filesystem::path& dir, const SyntheticRunSpec& spec) {
  std::filesystem::create_directories(dir);
  model::FlowConditions flow;
  flow.viscosity = spec.viscosity;
  flow.dissipation = spec.dissipation;
  flow.u_rms = spec.u_rms;
  const double tau_k = model::kolmogorov_time(flow), shear = 1.0 / tau_k;
  const double rho = model::density_for_stokes(spec.stokes, spec.radius, flow);
  const double gamma = model::surface_energy_for_adhesion(spec.adhesion, spec.radius, rho, flow);
  const double vbar = spec.truth.mean_impact_velocity(spec.stokes) * spec.u_rms;
  const double adn_nominal = gamma / (rho * vbar * vbar * spec.radius);
  const auto psi = model::TransferFunction::from_laws(spec.adhesion, spec.truth.slope, spec.truth.onset);
  const double p_stick = spec.truth.sticking(adn_nominal);

  std::unique_ptr<gsl_rng, decltype(&gsl_rng_free)> rng(gsl_rng_alloc(gsl_rng_mt19937), &gsl_rng_free);
  gsl_rng_set(rng.get(), static_cast<unsigned long>(spec.seed));
  const double sigma = vbar / std::sqrt(2.0);
  const double t0 = spec.pdf_window[0], t1 = spec.pdf_window[1], dt_pdf = t1 - t0;
  const double s0 = spec.size_window[0], s1 = spec.size_window[1], dt_size = s1 - s0;

  std::vector<Event> events;
  std::vector<Breakage> breakages;
  std::vector<double> v_sd, v_ss, v_break_sd, v_break_all;
  auto collide = [&](double t, long si, long sj) {
    const double v = gsl_ran_rayleigh(rng.get(), sigma);
    const bool stick = gsl_rng_uniform(rng.get()) < p_stick;
    events.push_back({t, v, si, sj, stick});
    return v;
  };
  const std::size_t n_sd = spec.singlet_doublet_collisions;
  for (std::size_t i = 0; i < n_sd; ++i) {
    const double t = t0 + dt_pdf * gsl_rng_uniform(rng.get());
    const double v = collide(t, 1, 2);
    if (gsl_rng_uniform(rng.get()) < psi(v)) breakages.push_back({t, v, 2, 1});
  }
  for (std::size_t i = 0; i < n_sd; ++i) collide(t0 + dt_pdf * gsl_rng_uniform(rng.get()), 1, 1);
  for (std::size_t i = 0; i < n_sd; ++i) {
    const double outside = t0 + (spec.t_end - t1);  // [0, t0) and (t1, t_end]
    const double u = outside * gsl_rng_uniform(rng.get());
    collide(u < t0 ? u : t1 + (u - t0) + 1e-9, 1, 1);
  }
  std::sort(events.begin(), events.end(), [](const Event& a, const Event& b) { return a.t < b.t; });
  double sum_v2 = 0.0;
  for (const auto& e : events) {
    sum_v2 += e.v * e.v;
    if (e.t >= t0 && e.t <= t1) (e.si == 1 && e.sj == 2 ? v_sd : v_ss).push_back(e.v);
  }
  const double vbar_measured = std::sqrt(sum_v2 / static_cast<double>(events.size()));
  const double adn = gamma / (rho * vbar_measured * vbar_measured * spec.radius);

  // Doublets in the pdf window: the number that makes the expected breakages give f_br(2).
  const double expected_breakages = [&] {
    double s = 0.0;
    const int steps = 20000;
    for (int i = 0; i < steps; ++i) {  // E[psi(v)] under the Rayleigh P_C (midpoint rule on [0, 8 sigma])
      const double v = (i + 0.5) * 8.0 * sigma / steps;
      s += psi(v) * v / (sigma * sigma) * std::exp(-0.5 * v * v / (sigma * sigma)) * 8.0 * sigma / steps;
    }
    return s * static_cast<double>(n_sd);
  }();
  const double fbr2 = spec.truth.doublet_breakage.rate(adn_nominal, spec.radius, spec.singlet_density, tau_k);
  const double doublets = expected_breakages / (fbr2 * dt_pdf);
  const double singlets = 20.0 * doublets;
  const double volume = singlets / spec.singlet_density;

  // Size window: Poisson breakages per size with the truth's f_br(A) = G (zeta A + chi).
  std::vector<double> size_mean, size_breaks;
  for (long a = 2; a <= spec.max_size; ++a) {
    const double nbar = std::round(spec.size_window_doublets * std::pow(spec.size_ratio, static_cast<double>(a - 2)));
    const double rate = spec.truth.size_breakage.rate(static_cast<std::size_t>(a), adn_nominal, shear);
    const double nb = static_cast<double>(gsl_ran_poisson(rng.get(), rate * nbar * dt_size));
    size_mean.push_back(nbar);
    size_breaks.push_back(nb);
    for (long k = 0; k < static_cast<long>(nb); ++k)
      breakages.push_back({s0 + dt_size * gsl_rng_uniform(rng.get()), gsl_ran_rayleigh(rng.get(), sigma), a, 1});
  }
  std::sort(breakages.begin(), breakages.end(), [](const Breakage& a, const Breakage& b) { return a.t < b.t; });
  for (const auto& b : breakages) {
    if (b.t >= t0 && b.t <= t1) {
      v_break_all.push_back(b.v);
      if (b.size == 2 && b.hitter == 1) v_break_sd.push_back(b.v);
    }
  }

  const std::size_t bins = static_cast<std::size_t>(std::llround(spec.v_max / spec.bin_width));
  auto write_pdf = [&](const std::filesystem::path& path, const std::vector<std::pair<std::string, const std::vector<double>*>>& classes) {
    write_file_atomically(path, [&](std::ostream& out) {
      out.precision(12);
      out << "class,v_lo,v_hi,count,pdf\n";
      for (const auto& [name, values] : classes) {
        const auto h = histogram(*values, spec.bin_width, bins);
        const double total = static_cast<double>(values->size());
        for (std::size_t i = 0; i < bins; ++i)
          out << name << "," << i * spec.bin_width << "," << (i + 1) * spec.bin_width << "," << h[i] << ","
              << (total > 0 ? h[i] / (total * spec.bin_width) : 0.0) << "\n";
      }
    });
  };
  {  // every class of the pdf files is over the pdf window
    std::vector<double> window_all;
    for (const auto& e : events)
      if (e.t >= t0 && e.t <= t1) window_all.push_back(e.v);
    write_pdf(dir / "pdf_collision.csv", {{"all", &window_all}, {"singlet-singlet", &v_ss}, {"singlet-doublet", &v_sd}});
  }
  write_pdf(dir / "pdf_breakage.csv", {{"singlet-doublet", &v_break_sd}, {"all", &v_break_all}});

  write_file_atomically(dir / "events.csv", [&](std::ostream& out) {
    out.precision(10);
    out << "t,id_i,id_j,size_i,size_j,v_n,outcome,contact_duration,Q\n";
    long id = 0;
    for (const auto& e : events) {
      out << e.t << "," << id << "," << id + 1 << "," << e.si << "," << e.sj << "," << e.v << ","
          << (e.stick ? "stick" : "rebound") << "," << (e.stick ? 0.05 : 0.001) << "," << -0.1 << "\n";
      id += 2;
    }
  });
  write_file_atomically(dir / "breakages.csv", [&](std::ostream& out) {
    out.precision(10);
    out << "t,id_i,id_j,size_target,size_before,size_fragment_1,size_fragment_2,mechanism,v_n_trigger,size_hitter,bond_age,Q\n";
    long id = 0;
    for (const auto& b : breakages) {
      out << b.t << "," << id << "," << id + 1 << "," << b.size << "," << b.size << ",1," << b.size - 1 << ",collision," << b.v << ","
          << b.hitter << ",0.5,-0.2\n";
      id += 2;
    }
  });
  double nc = 0, ns = 0, nr = 0, nb = 0;
  write_file_atomically(dir / "counts.csv", [&](std::ostream& out) {
    out << "t,N_C,N_S,N_R,N_B,N_B_collision,N_B_shear\n";
    std::size_t ie = 0, ib = 0;
    for (int t = 0; t <= static_cast<int>(spec.t_end); ++t) {
      while (ie < events.size() && events[ie].t <= t) {
        nc += 1;
        (events[ie].stick ? ns : nr) += 1;
        ++ie;
      }
      while (ib < breakages.size() && breakages[ib].t <= t) {
        nb += 1;
        ++ib;
      }
      out << t << "," << nc << "," << ns << "," << nr << "," << nb << "," << nb << ",0\n";
    }
  });
  write_file_atomically(dir / "agglomerates.csv", [&](std::ostream& out) {
    out << "t,A,N\n";
    for (int t = 0; t <= static_cast<int>(spec.t_end); ++t) {
      out << t << ",1," << std::round(singlets) << "\n";
      if (t >= s0 && t <= s1) {
        for (std::size_t k = 0; k < size_mean.size(); ++k)
          if (size_mean[k] > 0) out << t << "," << k + 2 << "," << size_mean[k] << "\n";
      } else {
        out << t << ",2," << doublets << "\n";
      }
    }
  });
  write_file_atomically(dir / "breakage_by_size.csv", [&](std::ostream& out) {
    out.precision(12);
    out << "A,N_mean,N_breakages,N_breakages_collision,f_br\n";
    for (std::size_t k = 0; k < size_mean.size(); ++k)
      if (size_mean[k] > 0)
        out << k + 2 << "," << size_mean[k] << "," << size_breaks[k] << "," << size_breaks[k] << ","
            << size_breaks[k] / (size_mean[k] * dt_size) << "\n";
  });
  const double eta = model::kolmogorov_length(flow), re_lambda = model::taylor_reynolds_number(flow);
  write_file_atomically(dir / "flow_stats.csv", [&](std::ostream& out) {
    out.precision(10);
    out << "t,E,epsilon,u_rms,Re_lambda,eta,tau_k,T_e,kmax_eta\n";
    for (int t = 0; t <= static_cast<int>(spec.t_end); t += 5)
      out << t << "," << 1.5 * spec.u_rms * spec.u_rms << "," << spec.dissipation << "," << spec.u_rms << "," << re_lambda
          << "," << eta << "," << tau_k << ",7.4,1.5\n";
  });
  const double gamma0 = model::zero_inertia_kernel(spec.radius, flow);
  const double ratio = spec.truth.kernel_ratio(spec.stokes);
  nlohmann::json run = {
      {"program", "agglo"}, {"version", kVersion}, {"git", kGitDescribe}, {"seed", spec.seed},
      {"started_utc", "synthetic"},
      {"configuration", {{"synthetic", true}, {"generator", "agglo::tools::write_synthetic_run"}}},
      {"particles", {{"count", std::round(singlets + 2.0 * doublets)}, {"radius", spec.radius}, {"density", rho},
                     {"surface_energy", gamma}, {"young_modulus", nullptr}, {"poisson_ratio", nullptr},
                     {"restitution", nullptr}, {"friction_coefficient", 0.3}, {"critical_rolling_angle", 0.01},
                     {"lubrication", true}}},
      {"flow", {{"grid", 128}, {"viscosity", spec.viscosity}, {"box_length", std::cbrt(volume)}}},
      {"time_steps", {{"fluid", 0.005}, {"particle", 2.5e-4}, {"collision", 6.25e-6}, {"tau_C", 0.005}}},
      {"windows", {{"pdf", {t0, t1}}, {"size", {s0, s1}}}},
      {"derived", {{"stokes", spec.stokes}, {"adhesion", spec.adhesion}, {"impact_adhesion", adn},
                   {"mean_impact_velocity", vbar_measured}, {"kolmogorov_time", tau_k}, {"shear_rate", shear},
                   {"u_rms", spec.u_rms}, {"dissipation", spec.dissipation}, {"gamma0_11", gamma0},
                   {"gamma11_measured", ratio * gamma0}, {"gamma11_over_gamma0", ratio},
                   {"singlet_density_mean_pdf_window", spec.singlet_density}, {"volume", volume}}},
      {"flow_statistics", {{"Re_lambda", re_lambda}, {"u_rms", spec.u_rms}, {"epsilon", spec.dissipation}, {"eta", eta},
                           {"tau_k", tau_k}, {"T_e", 7.4}, {"kmax_eta", 1.5}}},
      {"totals", {{"N_C", nc}, {"N_S", ns}, {"N_R", nr}, {"N_B", nb}, {"N_B_collision", nb}, {"N_B_shear", 0}}},
      {"truth", {{"psi_vc1", psi.vc1()}, {"psi_slope", psi.slope()}, {"sticking_probability", p_stick},
                 {"impact_adhesion_nominal", adn_nominal}, {"doublet_rate", fbr2}}},
      {"completed", true}, {"t_end", spec.t_end}};
  write_json_atomically(dir / "run.json", run);
}

}  // namespace agglo::tools
