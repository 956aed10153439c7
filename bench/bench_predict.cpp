// Speed of a whole default `agglo predict` (target: under one second, and --max-size 10^6 within 2x
// of 1024), measured both in process (model assembly + integration) and as the command a user
// runs (process start to files on disk).
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <filesystem>
#include <string>

#include "model/population_balance.hpp"
#include "model/prediction.hpp"

namespace {

namespace m = agglo::model;

void BM_DefaultPredictionInProcess(benchmark::State& state) {
  m::PredictionInputs in;  // St = 5.8, Ad = 6.4 at r_p = 0.01, the paper's flow
  in.particles.density = m::density_for_stokes(5.8, in.particles.radius, in.flow);
  in.particles.surface_energy = m::surface_energy_for_adhesion(6.4, in.particles.radius, in.particles.density, in.flow);
  in.max_size = static_cast<std::size_t>(state.range(0));
  const double n0 = 40000.0 / (8.0 * M_PI * M_PI * M_PI);
  in.primary_number_density = n0;
  std::size_t steps = 0;
  for (auto _ : state) {
    const auto setup = m::build_prediction(in);
    m::PopulationBalanceSolver solver(setup.problem, m::FftPlanning::estimate);
    m::PopulationState s{0.0, {0.0, n0}, 0.0};  // sizes above 1 empty: the solver lengthens it
    const auto stats = solver.integrate(s, 40.0);
    steps = stats.accepted_steps;
    benchmark::DoNotOptimize(s.n.data());
  }
  state.counters["steps"] = static_cast<double>(steps);
}
BENCHMARK(BM_DefaultPredictionInProcess)->Arg(1024)->Arg(1 << 14)->Arg(1000000)->Unit(benchmark::kMillisecond);

// The command a user runs, default case at --max-size 1024 (the default) and 10^6: the distribution
// occupies ~60 sizes, so the two should cost the same (issue 16: within 2x).
void BM_DefaultPredictCommand(benchmark::State& state) {
  const auto dir = std::filesystem::temp_directory_path() / "agglo_bench_predict";
  const std::string command = std::string("'") + AGGLO_BINARY + "' predict --quiet --max-size " + std::to_string(state.range(0)) +
                              " --out '" + dir.string() + "' > /dev/null";
  for (auto _ : state) {
    if (std::system(command.c_str()) != 0) state.SkipWithError("agglo predict failed");
  }
  std::filesystem::remove_all(dir);
}
BENCHMARK(BM_DefaultPredictCommand)->Arg(1024)->Arg(1000000)->Unit(benchmark::kMillisecond)->Iterations(10);

}  // namespace

BENCHMARK_MAIN();
