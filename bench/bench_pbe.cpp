// Population-balance right-hand side, FFT vs direct aggregation sum, N = 2^10 ... 2^16, for the
// three-term turbulent kernel Gamma = A (R_i + R_j)^2 with fractal radii, sticking p_S = 0.5 and
// collision-induced breakage (Psi = 0.1, uniform binary fragments): the case `agglo predict` runs.
// Target (issue 2): FFT >= 100x faster than direct at N = 2^16. Also whole integrations, the
// ordered (differential-sedimentation) kernel, and a run that fills the whole size range.
//   build/bench/bench_pbe [--benchmark_filter=Rhs]
#include <benchmark/benchmark.h>

#include <chrono>
#include <cmath>
#include <random>

#include "model/population_balance.hpp"

namespace {

using agglo::model::AggregationMethod;

agglo::model::PopulationBalanceProblem turbulent_problem(std::size_t max_size) {
  agglo::model::PopulationBalanceProblem p;
  const double rp = 0.01, kf = 1.3, df = 1.8;
  p.kernel = agglo::model::make_turbulent_kernel(1.0, max_size, [&](std::size_t k) {
    return k == 1 ? rp : rp * std::pow(static_cast<double>(k) / kf, 1.0 / df);
  });
  p.sticking_probability = 0.5;
  p.collision_breakage_fraction = 0.1;
  p.fragments = agglo::model::make_fragment_distribution("uniform");
  return p;
}

std::vector<double> broad_population(std::size_t max_size) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(0.5, 1.0);
  std::vector<double> n(max_size + 1, 0.0);
  for (std::size_t k = 1; k <= max_size; ++k) n[k] = u(rng) * std::exp(-static_cast<double>(k) / (0.1 * max_size));
  return n;
}

void rhs_benchmark(benchmark::State& state, AggregationMethod method) {
  const auto max_size = static_cast<std::size_t>(state.range(0));
  agglo::model::PopulationBalanceSolver solver(turbulent_problem(max_size), agglo::model::FftPlanning::measure);
  const auto n = broad_population(max_size);
  std::vector<double> dndt(max_size + 1);
  solver.rhs(n, dndt, method);  // plans made here, outside the timing
  for (auto _ : state) {
    benchmark::DoNotOptimize(solver.rhs(n, dndt, method));
    benchmark::ClobberMemory();
  }
  state.counters["N"] = static_cast<double>(max_size);
}

void BM_RhsFft(benchmark::State& state) { rhs_benchmark(state, AggregationMethod::fft); }
void BM_RhsDirect(benchmark::State& state) { rhs_benchmark(state, AggregationMethod::direct); }

BENCHMARK(BM_RhsFft)->RangeMultiplier(2)->Range(1 << 10, 1 << 16)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_RhsDirect)->RangeMultiplier(2)->Range(1 << 10, 1 << 16)->Unit(benchmark::kMillisecond)->MinTime(0.5);

// A whole prediction: monodisperse n0 = 1e4, ~10 singlet collision times, rtol 1e-6 (FFTW_ESTIMATE
// plans, the solver's default: FFTW_MEASURE planning costs 2 s at N = 8192 and 18 s at N = 1e5).
void BM_IntegrateTurbulent(benchmark::State& state) {
  const auto max_size = static_cast<std::size_t>(state.range(0));
  agglo::model::PopulationBalanceSolver solver(turbulent_problem(max_size), agglo::model::FftPlanning::estimate);
  {
    std::vector<double> n = agglo::model::monodisperse_distribution(max_size, 1e4), dndt(max_size + 1);
    solver.rhs(n, dndt);  // FFT plans outside the timing
  }
  agglo::model::IntegrationStatistics stats;
  for (auto _ : state) {
    agglo::model::PopulationState s{0.0, agglo::model::monodisperse_distribution(max_size, 1e4), 0.0};
    agglo::model::IntegratorOptions options;
    stats = solver.integrate(s, 2.5, options);
    benchmark::DoNotOptimize(s.n.data());
  }
  state.counters["steps"] = static_cast<double>(stats.accepted_steps);
  state.counters["rejected"] = static_cast<double>(stats.rejected_steps);
  state.counters["rhs_calls"] = static_cast<double>(stats.rhs_evaluations);
  state.counters["mass_error"] = stats.max_mass_error;
}
BENCHMARK(BM_IntegrateTurbulent)->Arg(1 << 10)->Arg(1 << 13)->Arg(100000)->Unit(benchmark::kMillisecond)->Iterations(1);

// Differential sedimentation (the kernel with an ordered part, divide-and-conquer FFT) against its
// direct sum, broad population over all N sizes: the cost of the non-separable kernel.
agglo::model::PopulationBalanceProblem sedimentation_problem(std::size_t max_size) {
  agglo::model::PopulationBalanceProblem p;
  std::vector<double> radii(max_size + 1, 0.0), v(max_size + 1, 0.0);
  for (std::size_t k = 1; k <= max_size; ++k) {
    radii[k] = 0.01 * std::pow(static_cast<double>(k), 1.0 / 1.8);
    v[k] = static_cast<double>(k) / radii[k];
  }
  p.kernel = agglo::model::make_sedimentation_kernel(radii, v);
  p.sticking_probability = 0.5;
  return p;
}
void sedimentation_rhs(benchmark::State& state, AggregationMethod method) {
  const auto max_size = static_cast<std::size_t>(state.range(0));
  agglo::model::PopulationBalanceSolver solver(sedimentation_problem(max_size), agglo::model::FftPlanning::estimate);
  const auto n = broad_population(max_size);
  std::vector<double> dndt(max_size + 1);
  solver.rhs(n, dndt, method);
  for (auto _ : state) {
    benchmark::DoNotOptimize(solver.rhs(n, dndt, method));
    benchmark::ClobberMemory();
  }
  state.counters["N"] = static_cast<double>(max_size);
}
void BM_RhsSedimentationFft(benchmark::State& state) { sedimentation_rhs(state, AggregationMethod::fft); }
void BM_RhsSedimentationDirect(benchmark::State& state) { sedimentation_rhs(state, AggregationMethod::direct); }
BENCHMARK(BM_RhsSedimentationFft)->RangeMultiplier(4)->Range(1 << 10, 1 << 16)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_RhsSedimentationDirect)->RangeMultiplier(4)->Range(1 << 10, 1 << 14)->Unit(benchmark::kMillisecond)->MinTime(0.5);

// A run whose distribution fills the whole range: constant kernel K = 1, n0 = 1, to
// tau = K n0 t/2 = N/35, where n_k ~ exp(-k/tau) reaches the FFT floor (1e-15 of the peak) at
// k ~ N. The cost per right-hand side then grows like N log N (counter ns_per_rhs_NlogN).
void BM_IntegrateFillingTheRange(benchmark::State& state) {
  const auto max_size = static_cast<std::size_t>(state.range(0));
  agglo::model::PopulationBalanceProblem p;
  p.kernel = agglo::model::make_constant_kernel(1.0, max_size);
  agglo::model::PopulationBalanceSolver solver(p, agglo::model::FftPlanning::estimate);
  agglo::model::IntegrationStatistics stats;
  std::size_t occupied = 0;
  double seconds = 0.0;
  for (auto _ : state) {
    agglo::model::PopulationState s{0.0, {0.0, 1.0}, 0.0};
    const auto start = std::chrono::steady_clock::now();
    stats = solver.integrate(s, 2.0 * static_cast<double>(max_size) / 35.0);
    seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    occupied = agglo::model::occupied_size(s.n);
    benchmark::DoNotOptimize(s.n.data());
  }
  const double n = static_cast<double>(max_size);
  state.counters["occupied"] = static_cast<double>(occupied);
  state.counters["rhs_calls"] = static_cast<double>(stats.rhs_evaluations);
  // wall time per right-hand side over N log2 N: constant (or falling) for O(N log N) cost
  state.counters["ns_per_rhs_NlogN"] = seconds * 1e9 / (static_cast<double>(stats.rhs_evaluations) * n * std::log2(n));
}
BENCHMARK(BM_IntegrateFillingTheRange)->RangeMultiplier(4)->Range(1 << 12, 1 << 18)->Unit(benchmark::kMillisecond)->Iterations(1);

}  // namespace

BENCHMARK_MAIN();
