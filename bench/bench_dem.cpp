// DEM speed (issue 4): particle updates per second
//  * FreeParticles: 40 000 particles (r_p = 0.01, rho_p = 50, the paper's N) in an analytic
//    periodic flow with the paper's fluid forces; the field is "updated" every 20 particle steps
//    as the flow would (dt_F = 20 dt_P), which refreshes the Di Felice volume fraction;
//  * DensePacking: a simple-cubic lattice of 16^3 touching, bonded particles in which every
//    particle advances with dt_C (40 collision sub-steps per particle step);
// each with 1 and 2 threads. "items" are particle updates per particle step dt_P; DensePacking
// also reports sub-step updates (particles × 40) as "substep_updates".
#include <benchmark/benchmark.h>

#include <numbers>
#include <random>

#include "dem/system.hpp"

namespace {

using namespace agglo::dem;

void FreeParticles(benchmark::State& state) {
  SystemParameters p;
  p.threads = static_cast<int>(state.range(0));
  System dem(p);
  Particles seeds = seed_monodisperse(40000, 0.01, 50.0, dem.box(), 1, 0.0);
  std::mt19937_64 rng(2);
  std::normal_distribution<double> g(0.0, 0.28);
  for (auto& v : seeds.velocity) v = Vec3(g(rng), g(rng), g(rng));
  dem.add_particles(seeds);
  auto field = std::make_shared<TaylorGreenFlow>(0.4, 2.0);
  dem.set_fluid_field(field);
  std::size_t steps = 0, cluster_updates = 0;
  for (auto _ : state) {
    if (steps % 20 == 0) dem.set_fluid_field(field, FluidUpdate::changed);
    dem.advance();
    cluster_updates += dem.last_step().cluster_particles;
    ++steps;
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(steps * dem.size()));
  state.counters["cluster_fraction"] = static_cast<double>(cluster_updates) / static_cast<double>(steps * dem.size());
}
BENCHMARK(FreeParticles)->Arg(1)->Arg(2)->ArgName("threads")->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(3.0);

void DensePacking(benchmark::State& state) {
  SystemParameters p;
  p.threads = static_cast<int>(state.range(0));
  p.contact.surface_energy = 1.0;
  const int side = 16;
  const double r = 0.01;
  PairInteraction pair(p.contact);
  const double spacing = equilibrium_centre_distance(pair, r, r);
  p.box_length = side * spacing;
  System dem(p);
  std::mt19937_64 rng(3);
  std::normal_distribution<double> g(0.0, 0.01);
  for (int a = 0; a < side; ++a)
    for (int b = 0; b < side; ++b)
      for (int c = 0; c < side; ++c) {
        dem.add_particle(Vec3(a + 0.5, b + 0.5, c + 0.5) * spacing, Vec3(g(rng), g(rng), g(rng)), Vec3::Zero(), r, 50.0);
      }
  auto index = [&](int a, int b, int c) {
    return static_cast<std::size_t>(((a % side) * side + (b % side)) * side + (c % side));
  };
  for (int a = 0; a < side; ++a)
    for (int b = 0; b < side; ++b)
      for (int c = 0; c < side; ++c) {
        dem.add_bond(index(a, b, c), index(a + 1, b, c), -1.0);
        dem.add_bond(index(a, b, c), index(a, b + 1, c), -1.0);
        dem.add_bond(index(a, b, c), index(a, b, c + 1), -1.0);
      }
  std::size_t steps = 0;
  for (auto _ : state) {
    dem.advance();
    ++steps;
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(steps * dem.size()));
  state.counters["substep_updates"] = benchmark::Counter(
      static_cast<double>(steps * dem.size() * static_cast<std::size_t>(p.time_steps.substeps())),
      benchmark::Counter::kIsRate);
  state.counters["contacts"] = static_cast<double>(dem.contact_count());
}
BENCHMARK(DensePacking)->Arg(1)->Arg(2)->ArgName("threads")->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(3.0);

}  // namespace

BENCHMARK_MAIN();
