// Cost of one pair evaluation of the contact model (dem/contact.hpp) in its three regimes: out of
// range (the common neighbour-list case), in the lubrication film, and in JKR contact with all
// resistances (closed-form JKR inverse + Newton polish, three spring–dashpot–sliders). Also the
// cost of one head-on collision experiment at dt_C.
#include <benchmark/benchmark.h>

#include <numbers>

#include "dem/collision_experiment.hpp"
#include "dem/contact.hpp"
#include "dem/jkr.hpp"

namespace {
using namespace agglo::dem;

struct Pair {
  PairInteraction interaction{ContactParameters{}};
  BodyKinematics i, j;
  ContactHistory history;
  explicit Pair(double gap) {
    const double r = 0.01, m = 4.0 / 3.0 * std::numbers::pi * r * r * r * 100.0;
    i = {Vec3::Zero(), Vec3(0.01, 0.002, 0), Vec3(1, 2, 3), r, m};
    j = {Vec3(2 * r + gap, 0.0, 0.0), Vec3::Zero(), Vec3(-1, 0, 2), r, m};
  }
};

void evaluate(benchmark::State& state, double gap, bool in_contact) {
  Pair p(gap);
  p.history.in_contact = in_contact;
  PairForces f;
  for (auto _ : state) {
    p.interaction.evaluate(p.i, p.j, p.j.position - p.i.position, p.history, 0.0, 1e-9, f);
    benchmark::DoNotOptimize(f);
  }
  state.SetItemsProcessed(state.iterations());
}

void BM_PairOutOfRange(benchmark::State& state) { evaluate(state, 1e-3, false); }
void BM_PairLubrication(benchmark::State& state) { evaluate(state, 5e-5, false); }
void BM_PairJkrContact(benchmark::State& state) { evaluate(state, -5e-5, true); }

void BM_HeadOnCollisionExperiment(benchmark::State& state) {
  CollisionSetup setup;
  setup.normal_impact_speed = 2.0;
  setup.contact.restitution = 0.5;
  std::size_t steps = 0;
  for (auto _ : state) {
    const CollisionResult r = run_collision(setup);
    steps += r.steps;
    benchmark::DoNotOptimize(r);
  }
  state.counters["steps_per_second"] = benchmark::Counter(static_cast<double>(steps), benchmark::Counter::kIsRate);
}

BENCHMARK(BM_PairOutOfRange);
BENCHMARK(BM_PairLubrication);
BENCHMARK(BM_PairJkrContact);
BENCHMARK(BM_HeadOnCollisionExperiment);
}  // namespace

BENCHMARK_MAIN();
