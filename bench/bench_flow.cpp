// One DNS time step beside the 9 FFTs it needs (6 inverse for u and ω, 3 forward for u×ω),
// measured in the same run on the same plans (issue 3: target step ≤ 1.25 × 9 FFTs at 128³,
// single thread). Usage: bench_flow [--benchmark_filter=...]; the counter `step_over_9fft` of
// BM_Step is the ratio. Plans use FFTW_MEASURE (the `agglo flow` default); a wisdom file in the
// temporary folder spares replanning between runs.
#include <benchmark/benchmark.h>

#include <time.h>

#include <chrono>
#include <filesystem>
#include <map>
#include <utility>

#include "flow/initial_conditions.hpp"
#include "flow/navier_stokes.hpp"

namespace {

namespace fl = agglo::flow;

fl::GridOptions options(int n, int threads) {
  fl::GridOptions g;
  g.n = n;
  g.threads = threads;
  g.planner = fl::FftwPlanner::measure;
  g.wisdom_file = (std::filesystem::temp_directory_path() / "agglo_bench_flow.wisdom").string();
  return g;
}

std::map<std::pair<int, int>, double>& nine_fft_seconds() {
  static std::map<std::pair<int, int>, double> m;
  return m;
}

void BM_NineTransforms(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const int threads = static_cast<int>(state.range(1));
  fl::NavierStokesSolver solver(options(n, threads), {0.001, 0.005});
  fl::set_random_field(solver, {0.1176, 2.0, 1});
  const fl::SpectralGrid& g = solver.grid();
  std::array<fl::SpectralArray, 6> spectral;
  for (int c = 0; c < 6; ++c) spectral[c] = solver.velocity_hat()[c % 3];
  std::array<fl::RealArray, 6> real;
  for (auto& r : real) r = g.make_real();
  std::array<fl::SpectralArray, 3> out{g.make_spectral(), g.make_spectral(), g.make_spectral()};
  double seconds = 0.0;
  for (auto _ : state) {
    state.PauseTiming();  // c2r destroys its input: give it a fresh field, as the solver does
    for (int c = 0; c < 6; ++c) spectral[c] = solver.velocity_hat()[c % 3];
    state.ResumeTiming();
    const auto t0 = std::chrono::steady_clock::now();
    for (int c = 0; c < 6; ++c) g.inverse(spectral[c], real[c]);
    for (int c = 0; c < 3; ++c) g.forward(real[c], out[c]);
    seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    benchmark::DoNotOptimize(out[0].data());
  }
  nine_fft_seconds()[{n, threads}] = seconds / static_cast<double>(state.iterations());
  state.counters["ms_per_9fft"] = 1e3 * seconds / static_cast<double>(state.iterations());
}

void BM_Step(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const int threads = static_cast<int>(state.range(1));
  fl::ForcingParameters forcing;
  forcing.scheme = fl::ForcingScheme::constant_energy;
  fl::NavierStokesSolver solver(options(n, threads), {0.001, 0.005}, forcing);
  fl::set_random_field(solver, {0.1176, 2.0, 1});
  solver.step();  // the IF-RK2 start; time the AB2 steps
  double seconds = 0.0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    solver.step();
    seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  const double per_step = seconds / static_cast<double>(state.iterations());
  state.counters["ms_per_step"] = 1e3 * per_step;
  const auto found = nine_fft_seconds().find({n, threads});
  if (found != nine_fft_seconds().end()) state.counters["step_over_9fft"] = per_step / found->second;
}

// Single thread, interleaved: each iteration times the 9 transforms and one step back to back with
// the thread's CPU clock, so the ratio survives a loaded machine (the wall-clock figures above do
// not when other jobs share the cores).
double thread_cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

void BM_StepOver9FftInterleaved(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  fl::ForcingParameters forcing;
  forcing.scheme = fl::ForcingScheme::constant_energy;
  fl::NavierStokesSolver solver(options(n, 1), {0.001, 0.005}, forcing);
  fl::set_random_field(solver, {0.1176, 2.0, 1});
  solver.step();
  const fl::SpectralGrid& g = solver.grid();
  std::array<fl::SpectralArray, 6> spectral;
  std::array<fl::RealArray, 6> real;
  for (auto& r : real) r = g.make_real();
  std::array<fl::SpectralArray, 3> out{g.make_spectral(), g.make_spectral(), g.make_spectral()};
  double fft = 0.0, step = 0.0;
  for (auto _ : state) {
    for (int c = 0; c < 6; ++c) spectral[c] = solver.velocity_hat()[c % 3];
    const double t0 = thread_cpu_seconds();
    for (int c = 0; c < 6; ++c) g.inverse(spectral[c], real[c]);
    for (int c = 0; c < 3; ++c) g.forward(real[c], out[c]);
    const double t1 = thread_cpu_seconds();
    solver.step();
    const double t2 = thread_cpu_seconds();
    fft += t1 - t0;
    step += t2 - t1;
    benchmark::DoNotOptimize(out[0].data());
  }
  const double iterations = static_cast<double>(state.iterations());
  state.counters["cpu_ms_per_9fft"] = 1e3 * fft / iterations;
  state.counters["cpu_ms_per_step"] = 1e3 * step / iterations;
  state.counters["step_over_9fft"] = step / fft;
}

void BM_SampleParticles(benchmark::State& state) {
  // u, ω and ∇u at 40 000 points (the paper's particle count), 4-point Lagrange.
  const int n = static_cast<int>(state.range(0));
  fl::NavierStokesSolver solver(options(n, 1), {0.001, 0.005});
  fl::set_random_field(solver, {0.1176, 2.0, 1});
  std::vector<Eigen::Vector3d> points(40000);
  for (std::size_t p = 0; p < points.size(); ++p)
    points[p] = Eigen::Vector3d(0.37 * p, 0.11 * p + 1.0, 0.053 * p + 2.0);
  std::vector<fl::FlowSample> out;
  solver.sample(points, out, true);
  for (auto _ : state) {
    solver.sample(points, out, true);
    benchmark::DoNotOptimize(out.data());
  }
  state.counters["us_per_particle"] =
      benchmark::Counter(static_cast<double>(points.size()), benchmark::Counter::kIsIterationInvariantRate |
                                                                 benchmark::Counter::kInvert);
}

// Order matters: each BM_Step reads the 9-FFT time its BM_NineTransforms stored.
BENCHMARK(BM_NineTransforms)->Args({64, 1})->Args({128, 1})->Args({64, 2})->Args({128, 2})->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_Step)->Args({64, 1})->Args({128, 1})->Args({64, 2})->Args({128, 2})->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_StepOver9FftInterleaved)->Arg(64)->Arg(128)->Unit(benchmark::kMillisecond)->Iterations(20);
BENCHMARK(BM_SampleParticles)->Arg(128)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
