#include "validation/checks/solver_checks.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "model/exact_solutions.hpp"
#include "model/fragment.hpp"
#include "model/paper_constants.hpp"
#include "model/population_balance.hpp"
#include "model/turbulent_collision.hpp"

namespace agglo::validation {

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

// The sizes and tolerances of one verification pass (quick or full).
struct Pass {
  bool full = false;
  std::size_t N = 1024;
  double rtol = 1e-8;
  double tol = 1e-4;   // relative error allowed for the solution at rtol
  std::string where;   // " (N = ..., rtol = ...)" for the check names
  std::shared_ptr<const m::FragmentDistribution> fragments = m::make_fragment_distribution("uniform");
};

Pass make_pass(bool full) {
  Pass p;
  p.full = full;
  p.N = full ? 4096 : 1024;
  p.rtol = full ? 1e-10 : 1e-8;
  p.tol = full ? 1e-6 : 1e-4;
  p.where = " (N = " + std::to_string(p.N) + ", rtol = " + (full ? std::string("1e-10") : std::string("1e-8")) + ")";
  return p;
}

void check_constant_kernel(CheckTable& table, const Pass& pass) {  // Smoluchowski 1916
  m::PopulationBalanceProblem p;
  p.kernel = m::make_constant_kernel(1.0, pass.N);
  const double t = 10.0, tol = pass.tol;
  const auto r = integrate(p, m::monodisperse_distribution(pass.N, 1.0), {t}, pass.rtol);
  const double e = max_relative_error(r.n.back(), [&](std::size_t k) { return m::constant_kernel_solution(k, t, 1.0, 1.0); },
                                      100, 1e-6);
  table.add_upper_bound(kSolver, "constant kernel: max relative error of n_k(t=10), k <= 100, n_k > 1e-6 max n" + pass.where, e,
                        tol, "Smoluchowski 1916 (model/exact_solutions.hpp)");
  const auto mo = m::compute_moments(r.n.back());
  table.add(kSolver, "constant kernel: M2(t=10)", mo.m2, m::constant_kernel_second_moment(t, 1.0, 1.0),
            tol * m::constant_kernel_second_moment(t, 1.0, 1.0), "Smoluchowski 1916: M2 = n0 (1 + K n0 t)");
}

void check_additive_kernel(CheckTable& table, const Pass& pass) {  // Golovin 1963
  m::PopulationBalanceProblem p;
  p.kernel = m::make_additive_kernel(1.0, pass.N);
  const double t = 1.0, tol = pass.tol;
  const auto r = integrate(p, m::monodisperse_distribution(pass.N, 1.0), {t}, pass.rtol);
  const double e = max_relative_error(r.n.back(), [&](std::size_t k) { return m::additive_kernel_solution(k, t, 1.0, 1.0); },
                                      100, 1e-6);
  table.add_upper_bound(kSolver, "additive kernel: max relative error of n_k(t=1), k <= 100, n_k > 1e-6 max n" + pass.where, e,
                        tol, "Golovin 1963 (model/exact_solutions.hpp)");
  const double m0 = m::compute_moments(r.n.back()).m0, x = m::additive_kernel_number_density(t, 1.0, 1.0);
  table.add(kSolver, "additive kernel: M0(t=1)", m0, x, tol * x, "Golovin 1963: M0 = n0 exp(-K n0 t)");
}

void check_product_kernel(CheckTable& table, const Pass& pass) {  // before gelation, McLeod 1962
  m::PopulationBalanceProblem p;
  p.kernel = m::make_product_kernel(1.0, pass.N);
  const double t = 0.5, tol = pass.tol;
  const auto r = integrate(p, m::monodisperse_distribution(pass.N, 1.0), {t}, pass.rtol);
  const double e = max_relative_error(r.n.back(), [&](std::size_t k) { return m::product_kernel_solution(k, t, 1.0, 1.0); },
                                      100, 1e-6);
  table.add_upper_bound(kSolver, "product kernel: max relative error of n_k(t=0.5), k <= 100, n_k > 1e-6 max n" + pass.where, e,
                        tol, "McLeod 1962 (model/exact_solutions.hpp)");
  const double m2 = m::compute_moments(r.n.back()).m2, x = m::product_kernel_second_moment(t, 1.0, 1.0);
  table.add(kSolver, "product kernel: M2(t=0.5)", m2, x, tol * x, "McLeod 1962: M2 = n0/(1 - K n0 t)");
}

// f_br = s (k-1), uniform binary fragments, no aggregation.
void check_random_scission(CheckTable& table, const Pass& pass) {
  const std::size_t L = 64;
  m::PopulationBalanceProblem p;
  p.kernel = m::make_constant_kernel(1.0, L);
  p.sticking_probability = 0.0;
  p.fixed_breakage_rate.assign(L + 1, 0.0);
  for (std::size_t k = 2; k <= L; ++k) p.fixed_breakage_rate[k] = static_cast<double>(k - 1);
  p.fragments = pass.fragments;
  std::vector<double> n0(L + 1, 0.0);
  n0[L] = 1.0;
  const double t = 0.05;
  const auto r = integrate(p, n0, {t}, pass.rtol);
  const double e =
      max_relative_error(r.n.back(), [&](std::size_t k) { return m::random_scission_solution(k, t, 1.0, L, 1.0); }, L, 1e-6);
  table.add_upper_bound(kSolver, "random scission: max relative error of n_k(t=0.05), L = 64", e, pass.tol,
                        "Montroll & Simha 1940; Ziff & McGrady 1985 (model/exact_solutions.hpp)");
}

// Constant aggregation + linear breakage, uniform binary fragments.
void check_blatz_tobolsky(CheckTable& table, const Pass& pass) {
  m::PopulationBalanceProblem p;
  const std::size_t n_bt = pass.full ? 1024 : 512;
  p.kernel = m::make_constant_kernel(1.0, n_bt);
  p.fixed_breakage_rate.assign(n_bt + 1, 0.0);
  const double s = 0.5;
  for (std::size_t k = 2; k <= n_bt; ++k) p.fixed_breakage_rate[k] = s * static_cast<double>(k - 1);
  p.fragments = pass.fragments;
  const auto r = integrate(p, m::monodisperse_distribution(n_bt, 1.0), {1.0, 60.0}, pass.rtol);
  const double m0 = m::compute_moments(r.n[0]).m0, x = m::constant_linear_number_density(1.0, 1.0, s, 1.0, 1.0);
  table.add(kSolver, "Blatz-Tobolsky: M0(t=1)", m0, x, pass.tol * x, "Blatz & Tobolsky 1945, closed Riccati equation for M0");
  const double e =
      max_relative_error(r.n[1], [&](std::size_t k) { return m::reversible_polymerization_equilibrium(k, 1.0, s, 1.0); }, 30, 1e-6);
  table.add_upper_bound(kSolver, "Blatz-Tobolsky: max relative error of the equilibrium n_k(t=60), k <= 30", e, 10.0 * pass.tol,
                        "Blatz & Tobolsky 1945, detailed balance n_k = (2s/K) x^k");
}

// R_g(i) with the fractal constants of the model's default (model/paper_constants.hpp).
double gyration_radius(std::size_t i, double radius) {
  return m::gyration_radius(i, radius, m::paper::fractal_dimension, m::paper::fractal_prefactor);
}

// FFT against the direct sum, turbulent kernel with gyration radii, a random distribution.
void check_fft_against_direct_sum(CheckTable& table, const Pass& pass) {
  const std::size_t n_fft = pass.full ? 2048 : 512;
  const double rp = 0.01;
  m::PopulationBalanceProblem p;
  p.kernel = m::make_turbulent_kernel(1.0, n_fft, [&](std::size_t i) { return gyration_radius(i, rp); });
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
                        "docs/design.md §4: the direct O(N^2) sum is the reference implementation");
}

// Primary particles with truncation: M1 + lost_mass conserved.
void check_mass_conservation(CheckTable& table, const Pass& pass) {
  m::PopulationBalanceProblem p;
  const std::size_t n_mass = 256;
  p.kernel = m::make_turbulent_kernel(50.0, n_mass, [](std::size_t i) { return gyration_radius(i, 0.01); });
  p.collision_breakage_fraction = 0.2;
  p.fragments = pass.fragments;
  const auto r = integrate(p, m::monodisperse_distribution(n_mass, 80.0), {20.0}, pass.rtol);
  table.add_upper_bound(kSolver, "turbulent kernel with breakage: |M1 + lost - M1(0)|/M1(0) (N = 256, some mass leaves)",
                        r.stats.max_mass_error, 1e-12, "exact conservation of primary particles (model/population_balance.hpp)");
}

}  // namespace

void check_population_balance(CheckTable& table, bool full) {
  const Pass pass = make_pass(full);
  check_constant_kernel(table, pass);
  check_additive_kernel(table, pass);
  check_product_kernel(table, pass);
  check_random_scission(table, pass);
  check_blatz_tobolsky(table, pass);
  check_fft_against_direct_sum(table, pass);
  check_mass_conservation(table, pass);
}

}  // namespace agglo::validation
