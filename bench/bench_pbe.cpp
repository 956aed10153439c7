// Population-balance right-hand side, FFT vs direct aggregation sum, N = 2^10 ... 2^16, for the
// three-term turbulent kernel Gamma = A (R_i + R_j)^2 with fractal radii, sticking p_S = 0.5 and
// collision-induced breakage (Psi = 0.1, uniform binary fragments): the case `agglo predict` runs.
// Target (issue 2): FFT >= 100x faster than direct at N = 2^16. Also one whole integration.
//   build/bench/bench_pbe [--benchmark_filter=Rhs]
#include <benchmark/benchmark.h>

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

}  // namespace

BENCHMARK_MAIN();
