#include "tools/validation_solver.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <numbers>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "dem/collision_experiment.hpp"
#include "dem/jkr.hpp"
#include "flow/initial_conditions.hpp"
#include "flow/navier_stokes.hpp"
#include "model/exact_solutions.hpp"
#include "model/fitting_calibration.hpp"
#include "model/population_balance.hpp"
#include "model/turbulent_collision.hpp"
#include "tools/validation_synthetic.hpp"

namespace agglo::tools {

namespace m = agglo::model;

namespace {

const char* kSolver = "solver";

struct Run {
  std::vector<std::vector<double>> n;  // at the output times
  m::IntegrationStatistics stats;
};

Run integrate(m::PopulationBalanceProblem problem, std::vector<double> n0, const std::vector<double>& times, double rtol,
              m::AggregationMethod method = m::AggregationMethod::fft) {
  m::PopulationBalanceSolver solver(std::move(problem), m::FftPlanning::estimate);
  m::PopulationState state;
  state.n = std::move(n0);
  m::IntegratorOptions o;
  o.rtol = rtol;
  o.aggregation = method;
  Run r;
  r.stats = solver.integrate(state, times.back(), o, times, [&](const m::PopulationState& s) { r.n.push_back(s.n); });
  return r;
}

// max over k <= k_max of |n - n_exact| / n_exact, over the sizes with n_exact(k) > floor * max_k n_exact
// (below that the integrator's absolute tolerance, not the scheme, sets the error).
double max_relative_error(const std::vector<double>& n, const std::function<double(std::size_t)>& exact, std::size_t k_max,
                          double floor) {
  double e = 0.0, largest = 0.0;
  for (std::size_t k = 1; k <= k_max && k < n.size(); ++k) largest = std::max(largest, exact(k));
  for (std::size_t k = 1; k <= k_max && k < n.size(); ++k) {
    const double x = exact(k);
    if (x > floor * largest) e = std::max(e, std::abs(n[k] - x) / x);
  }
  return e;
}

}  // namespace

void check_population_balance(CheckTable& table, bool full) {
  const std::size_t N = full ? 4096 : 1024;
  const double rtol = full ? 1e-10 : 1e-8;
  const double tol = full ? 1e-6 : 1e-4;  // relative error allowed for the solution at rtol
  const std::string where = " (N = " + std::to_string(N) + ", rtol = " + (full ? std::string("1e-10") : std::string("1e-8")) + ")";
  auto fragments = m::make_fragment_distribution("uniform");

  {  // constant kernel, Smoluchowski 1916
    m::PopulationBalanceProblem p;
    p.kernel = m::make_constant_kernel(1.0, N);
    const double t = 10.0;
    const auto r = integrate(p, m::monodisperse_distribution(N, 1.0), {t}, rtol);
    const double e = max_relative_error(r.n.back(), [&](std::size_t k) { return m::constant_kernel_solution(k, t, 1.0, 1.0); },
                                        100, 1e-6);
    table.add_upper_bound(kSolver, "constant kernel: max relative error of n_k(t=10), k <= 100, n_k > 1e-6 max n" + where, e, tol,
                          "Smoluchowski 1916 (model/exact_solutions.hpp)");
    const auto mo = m::compute_moments(r.n.back());
    table.add(kSolver, "constant kernel: M2(t=10)", mo.m2, m::constant_kernel_second_moment(t, 1.0, 1.0),
              tol * m::constant_kernel_second_moment(t, 1.0, 1.0), "Smoluchowski 1916: M2 = n0 (1 + K n0 t)");
  }
  {  // additive kernel, Golovin 1963
    m::PopulationBalanceProblem p;
    p.kernel = m::make_additive_kernel(1.0, N);
    const double t = 1.0;
    const auto r = integrate(p, m::monodisperse_distribution(N, 1.0), {t}, rtol);
    const double e = max_relative_error(r.n.back(), [&](std::size_t k) { return m::additive_kernel_solution(k, t, 1.0, 1.0); },
                                        100, 1e-6);
    table.add_upper_bound(kSolver, "additive kernel: max relative error of n_k(t=1), k <= 100, n_k > 1e-6 max n" + where, e, tol,
                          "Golovin 1963 (model/exact_solutions.hpp)");
    const double m0 = m::compute_moments(r.n.back()).m0, x = m::additive_kernel_number_density(t, 1.0, 1.0);
    table.add(kSolver, "additive kernel: M0(t=1)", m0, x, tol * x, "Golovin 1963: M0 = n0 exp(-K n0 t)");
  }
  {  // product kernel before gelation, McLeod 1962
    m::PopulationBalanceProblem p;
    p.kernel = m::make_product_kernel(1.0, N);
    const double t = 0.5;
    const auto r = integrate(p, m::monodisperse_distribution(N, 1.0), {t}, rtol);
    const double e = max_relative_error(r.n.back(), [&](std::size_t k) { return m::product_kernel_solution(k, t, 1.0, 1.0); },
                                        100, 1e-6);
    table.add_upper_bound(kSolver, "product kernel: max relative error of n_k(t=0.5), k <= 100, n_k > 1e-6 max n" + where, e, tol,
                          "McLeod 1962 (model/exact_solutions.hpp)");
    const double m2 = m::compute_moments(r.n.back()).m2, x = m::product_kernel_second_moment(t, 1.0, 1.0);
    table.add(kSolver, "product kernel: M2(t=0.5)", m2, x, tol * x, "McLeod 1962: M2 = n0/(1 - K n0 t)");
  }
  {  // random scission: f_br = s (k-1), uniform binary fragments, no aggregation
    const std::size_t L = 64;
    m::PopulationBalanceProblem p;
    p.kernel = m::make_constant_kernel(1.0, L);
    p.sticking_probability = 0.0;
    p.fixed_breakage_rate.assign(L + 1, 0.0);
    for (std::size_t k = 2; k <= L; ++k) p.fixed_breakage_rate[k] = static_cast<double>(k - 1);
    p.fragments = fragments;
    std::vector<double> n0(L + 1, 0.0);
    n0[L] = 1.0;
    const double t = 0.05;
    const auto r = integrate(p, n0, {t}, rtol);
    const double e = max_relative_error(
        r.n.back(), [&](std::size_t k) { return m::random_scission_solution(k, t, 1.0, L, 1.0); }, L, 1e-6);
    table.add_upper_bound(kSolver, "random scission: max relative error of n_k(t=0.05), L = 64", e, tol,
                          "Montroll & Simha 1940; Ziff & McGrady 1985 (model/exact_solutions.hpp)");
  }
  {  // Blatz-Tobolsky: constant aggregation + linear breakage, uniform binary fragments
    m::PopulationBalanceProblem p;
    const std::size_t n_bt = full ? 1024 : 512;
    p.kernel = m::make_constant_kernel(1.0, n_bt);
    p.fixed_breakage_rate.assign(n_bt + 1, 0.0);
    const double s = 0.5;
    for (std::size_t k = 2; k <= n_bt; ++k) p.fixed_breakage_rate[k] = s * static_cast<double>(k - 1);
    p.fragments = fragments;
    const auto r = integrate(p, m::monodisperse_distribution(n_bt, 1.0), {1.0, 60.0}, rtol);
    const double m0 = m::compute_moments(r.n[0]).m0, x = m::constant_linear_number_density(1.0, 1.0, s, 1.0, 1.0);
    table.add(kSolver, "Blatz-Tobolsky: M0(t=1)", m0, x, tol * x, "Blatz & Tobolsky 1945, closed Riccati equation for M0");
    const double e = max_relative_error(
        r.n[1], [&](std::size_t k) { return m::reversible_polymerization_equilibrium(k, 1.0, s, 1.0); }, 30, 1e-6);
    table.add_upper_bound(kSolver, "Blatz-Tobolsky: max relative error of the equilibrium n_k(t=60), k <= 30", e, 10.0 * tol,
                          "Blatz & Tobolsky 1945, detailed balance n_k = (2s/K) x^k");
  }
  {  // FFT against the direct sum, turbulent kernel with gyration radii, a random distribution
    const std::size_t n_fft = full ? 2048 : 512;
    const double rp = 0.01;
    m::PopulationBalanceProblem p;
    p.kernel = m::make_turbulent_kernel(1.0, n_fft, [&](std::size_t i) { return m::gyration_radius(i, rp, 1.8, 1.3); });
    p.sticking_probability = 0.4;
    m::PopulationBalanceSolver solver(p, m::FftPlanning::estimate);
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    std::vector<double> n(n_fft + 1, 0.0), a(n_fft + 1), b(n_fft + 1);
    for (std::size_t k = 1; k <= n_fft; ++k) n[k] = u(rng) * std::exp(-0.01 * static_cast<double>(k));
    solver.aggregation_gain(n, a, m::AggregationMethod::fft);
    solver.aggregation_gain(n, b, m::AggregationMethod::direct);
    double e = 0.0, scale = 0.0;
    for (std::size_t k = 1; k <= n_fft; ++k) scale = std::max(scale, std::abs(b[k]));
    for (std::size_t k = 1; k <= n_fft; ++k) e = std::max(e, std::abs(a[k] - b[k]) / scale);
    table.add_upper_bound(kSolver, "FFT vs direct aggregation gain, turbulent kernel, N = " + std::to_string(n_fft), e, 1e-12,
                          "DESIGN.md §4: the direct O(N^2) sum is the reference implementation");
  }
  {  // primary particles with truncation: M1 + lost_mass conserved
    m::PopulationBalanceProblem p;
    const std::size_t n_mass = 256;
    p.kernel = m::make_turbulent_kernel(50.0, n_mass, [](std::size_t i) { return m::gyration_radius(i, 0.01, 1.8, 1.3); });
    p.collision_breakage_fraction = 0.2;
    p.fragments = fragments;
    const auto r = integrate(p, m::monodisperse_distribution(n_mass, 80.0), {20.0}, rtol);
    table.add_upper_bound(kSolver, "turbulent kernel with breakage: |M1 + lost - M1(0)|/M1(0) (N = 256, some mass leaves)",
                          r.stats.max_mass_error, 1e-12, "exact conservation of primary particles (model/population_balance.hpp)");
  }
}

void check_calibration_pipeline(CheckTable& table, const std::filesystem::path& work_dir, bool full) {
  const char* group = "pipeline";
  std::vector<m::RunFolder> runs;
  const double ad[] = {0.64, 1.3, 2.6, 6.4, 9.6};
  const double st[] = {2.9, 5.8, 12.0, 5.8, 2.9};
  for (int i = 0; i < 5; ++i) {
    SyntheticRunSpec spec;
    spec.adhesion = ad[i];
    spec.stokes = st[i];
    spec.singlet_doublet_collisions = full ? 100000 : 20000;
    spec.seed = 1000 + static_cast<unsigned>(i);
    const auto dir = work_dir / ("synthetic_" + std::to_string(i));
    write_synthetic_run(dir, spec);
    runs.push_back(m::read_run_folder(dir.string()));
  }
  const auto rep = m::calibrate_runs(runs, {}, "validate");
  const std::string src = "synthetic run folders drawn from the paper's laws (tools/validation_synthetic.hpp); "
                          "tolerance = 3 sigma of the fit";
  auto check = [&](const std::string& name, const m::Estimate& e, double truth) {
    table.add(group, "calibration recovers " + name, e.value, truth, 3.0 * e.sigma, src);
  };
  if (rep.slope_law) {
    check("slope coefficient a (eq_slopad_fitting)", rep.slope_law->coefficient, 2.1);
    check("slope reference Ad_0 (eq_slopad_fitting)", rep.slope_law->reference, 13.0);
  }
  if (rep.onset_law) check("onset prefactor b (v_C1 = b Ad^2)", rep.onset_law->coefficient, 7.4e-4);
  if (rep.doublet_law) {
    check("f_br(2) prefactor C (eq_fbr_vs_adn)", rep.doublet_law->prefactor, 86.0);
    check("f_br(2) exponent k (eq_fbr_vs_adn)", rep.doublet_law->rate, 0.12);
  }
  if (rep.zeta_law) {
    check("zeta prefactor (eq_fbr_vs_A)", rep.zeta_law->prefactor, 0.012);
    check("zeta exponent (eq_fbr_vs_A)", rep.zeta_law->exponent, -0.81);
  }
  for (const auto& b : rep.defaulted) table.not_run(group, "calibration block " + b.substr(0, b.find(':')), b, src);
}

void check_taylor_green(CheckTable& table, const std::filesystem::path& reference_file, bool full) {
  const char* group = "dns";
  const std::string source = "Taylor-Green Re = 1600, 512^3 spectral reference (" + reference_file.filename().string() + ")";
  std::ifstream in(reference_file);
  if (!in) {
    table.not_run(group, "Taylor-Green vortex E(t), epsilon(t)", "reference file " + reference_file.string() + " not found", source);
    return;
  }
  std::vector<double> rt, re, rd;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ss(line);
    double t, e, d;
    if (ss >> t >> e >> d) {
      rt.push_back(t);
      re.push_back(e);
      rd.push_back(d);
    }
  }
  auto interp = [&](const std::vector<double>& y, double t) {
    const auto it = std::lower_bound(rt.begin(), rt.end(), t);
    if (it == rt.begin()) return y.front();
    if (it == rt.end()) return y.back();
    const std::size_t i = static_cast<std::size_t>(it - rt.begin());
    const double w = (t - rt[i - 1]) / (rt[i] - rt[i - 1]);
    return y[i - 1] + w * (y[i] - y[i - 1]);
  };
  // The resolved phase only: quick 32^3 to t = 2, full 128^3 to t = 5. Later the 128^3 grid
  // under-resolves the cascade (k_max eta ~ 0.5 near the peak at t = 9: E -4 %, epsilon +8 %,
  // validation/cases/flow-taylor-green-re1600.ini), which is resolution, not an error of the solver.
  const int n = full ? 128 : 32;
  const double t_end = full ? 5.0 : 2.0;
  flow::GridOptions grid;
  grid.n = n;
  flow::SolverParameters sp;
  sp.viscosity = 1.0 / 1600.0;
  sp.dt = 0.01;
  flow::ForcingParameters forcing;
  forcing.scheme = flow::ForcingScheme::none;
  flow::NavierStokesSolver solver(grid, sp, forcing);
  flow::set_taylor_green(solver, 1.0);
  double max_e = 0.0, max_d = 0.0;
  const int steps = static_cast<int>(std::lround(t_end / sp.dt));
  for (int s = 0; s <= steps; ++s) {
    if (s % 10 == 0) {
      const double t = solver.time();
      max_e = std::max(max_e, std::abs(solver.energy() - interp(re, t)) / interp(re, t));
      max_d = std::max(max_d, std::abs(solver.dissipation() - interp(rd, t)) / interp(rd, t));
    }
    if (s < steps) solver.step();
  }
  const std::string at = std::to_string(n) + "^3, t <= " + (full ? std::string("5") : std::string("2"));
  table.add_upper_bound(group, "Taylor-Green max relative error of E(t), " + at, max_e, full ? 1e-3 : 2e-3, source);
  table.add_upper_bound(group, "Taylor-Green max relative error of epsilon(t), " + at, max_d, 0.02,
                        source + "; epsilon = 2 nu sum k^2 E(k) against -dE/dt");
}

void check_contact_model(CheckTable& table, bool full) {
  const char* group = "contact";
  const std::string src = "dem/collision_experiment.hpp";
  for (double e0 : {0.3, 0.9}) {  // non-adhesive head-on impact recovers e0
    dem::CollisionSetup setup;
    setup.contact.surface_energy = 0.0;
    setup.contact.lubrication = false;
    setup.contact.restitution = e0;
    setup.normal_impact_speed = 0.1;
    const auto r = dem::run_collision(setup);
    table.add(group, "restitution of a non-adhesive head-on impact, e0 = " + std::to_string(e0).substr(0, 3), r.restitution,
              e0, 0.01 * e0, src + "; DESIGN.md §3 (alpha(e0) damping; 1 % tolerance)");
  }
  // Elastic adhesive limit: v_c = sqrt(2 W / m*) with W the JKR pull-off work (from delta = 0).
  dem::CollisionSetup setup;
  setup.contact.lubrication = false;
  setup.contact.surface_energy = 1.0;
  setup.contact.restitution = 1.0;
  const double m = 4.0 / 3.0 * std::numbers::pi * std::pow(setup.radius, 3) * setup.density;
  const dem::PairInteraction pair(setup.contact);
  const auto s = dem::jkr_scales(0.5 * setup.radius, pair.effective_young_modulus(), setup.contact.surface_energy);
  auto antiderivative = [](double a) { return 4.0 / 3.0 * std::pow(a, 3.5) - a * a / 3.0 - 0.8 * std::pow(a, 5.0); };
  const double lo = std::pow(6.0, -2.0 / 3.0), hi = std::pow(2.0 / 3.0, 2.0 / 3.0);
  const double work = s.pull_off_force * s.critical_overlap * dem::kCubeRootSix * 4.0 * (antiderivative(hi) - antiderivative(lo));
  const double analytic = std::sqrt(2.0 * work / (0.5 * m));
  const auto sweep = dem::sweep_impact_speeds(setup, 0.5 * analytic, 2.0 * analytic, full ? 12 : 6, 2e-4);
  if (sweep.critical_sticking_velocity) {
    table.add(group, "critical sticking velocity, elastic JKR limit (e0 = 1)", *sweep.critical_sticking_velocity, analytic,
              0.01 * analytic, "JKR energy balance v_c = sqrt(2 W_pull-off / m*) (Johnson, Kendall & Roberts 1971); 1 %");
  } else {
    table.add(group, "critical sticking velocity, elastic JKR limit (e0 = 1)", NAN, analytic, 0.01 * analytic,
              "no sticking threshold found in [0.5, 2] x analytic");
  }
  // v_c ∝ gamma^(5/6) at fixed e0 (dimensional analysis of the damped JKR impact).
  setup.contact.restitution = 0.5;
  std::vector<double> lg, lv;
  for (double gamma : {0.5, 2.0, 8.0}) {
    setup.contact.surface_energy = gamma;
    const auto sc = dem::jkr_scales(0.5 * setup.radius, pair.effective_young_modulus(), gamma);
    const double guess = std::sqrt(2.0 * sc.pull_off_force * sc.critical_overlap / (0.5 * m));
    const auto sw = dem::sweep_impact_speeds(setup, 0.2 * guess, 5.0 * guess, full ? 12 : 8, 2e-4);
    if (!sw.critical_sticking_velocity) continue;
    lg.push_back(std::log(gamma));
    lv.push_back(std::log(*sw.critical_sticking_velocity));
  }
  if (lg.size() == 3) {
    const double slope = (lv[2] - lv[0]) / (lg[2] - lg[0]);
    table.add(group, "critical sticking velocity exponent d ln v_c / d ln gamma (e0 = 0.5)", slope, 5.0 / 6.0, 0.02,
              "v_c ∝ gamma^(5/6) r^(-5/6) E^(-1/3) rho^(-1/2) (Thornton & Ning 1998; Marshall 2009)");
  } else {
    table.not_run(group, "critical sticking velocity exponent", "no sticking threshold found for every gamma", src);
  }
}

}  // namespace agglo::tools
