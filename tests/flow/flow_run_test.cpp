// The DNS driver (flow/flow_run.hpp): the start of a new flow, the stepping loop's cadence, the
// statistics rows with their energy budget, and the run record a checkpoint carries.
#include "flow/flow_run.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "flow_test_util.hpp"

namespace {

using namespace agglo::flow;

std::unique_ptr<NavierStokesSolver> small_random_flow(std::uint64_t seed = 3) {
  InitialField initial;
  initial.random = RandomFieldParameters{0.2, 2.0, seed};
  ForcingParameters forcing;
  forcing.scheme = ForcingScheme::none;
  return new_flow(test::small_grid(16), SolverParameters{0.02, 0.01}, forcing, initial);
}

}  // namespace

TEST(FlowRun, ANewRandomFlowHoldsTheFieldOfItsSeed) {
  const auto a = small_random_flow(3);
  // The same field as set_random_field gives on a solver made by hand.
  NavierStokesSolver b(test::small_grid(16), SolverParameters{0.02, 0.01}, ForcingParameters{});
  set_random_field(b, RandomFieldParameters{0.2, 2.0, 3});
  EXPECT_EQ(a->seed, 3u);
  EXPECT_EQ(a->initial_condition, "random");
  EXPECT_NEAR(a->energy(), 0.2, 1e-12);
  EXPECT_EQ(a->energy(), b.energy());
  EXPECT_NE(small_random_flow(4)->velocity_hat()[0][5], a->velocity_hat()[0][5]);
}

TEST(FlowRun, StepsOnTheAbsoluteCadenceAndStopsWhenAsked) {
  auto s = small_random_flow();
  std::vector<std::int64_t> stats, checkpoints, snapshots;
  FlowLoopHooks hooks;
  hooks.on_statistics = [&] { stats.push_back(s->step_count()); };
  hooks.on_checkpoint = [&] { checkpoints.push_back(s->step_count()); };
  hooks.on_snapshot = [&] { snapshots.push_back(s->step_count()); };
  EXPECT_TRUE(step_flow(*s, 7, FlowCadence{3, 2, 0}, hooks));
  EXPECT_EQ(stats, (std::vector<std::int64_t>{3, 6, 7}));  // and at the last step
  EXPECT_EQ(checkpoints, (std::vector<std::int64_t>{2, 4, 6}));
  EXPECT_TRUE(snapshots.empty());
  // Continued (as after a restart at step 7): the cadence counts from step 0, not from 7.
  stats.clear();
  EXPECT_TRUE(step_flow(*s, 10, FlowCadence{3, 0, 5}, hooks));
  EXPECT_EQ(stats, (std::vector<std::int64_t>{9, 10}));
  EXPECT_EQ(snapshots, (std::vector<std::int64_t>{10}));
  // A stop request ends the loop before the next step.
  int calls = 0;
  hooks.stop = [&] { return ++calls > 2; };
  EXPECT_FALSE(step_flow(*s, 20, FlowCadence{1, 0, 0}, hooks));
  EXPECT_EQ(s->step_count(), 12);
}

TEST(FlowRun, StatisticsRowsCarryTheEnergyBudgetAndSurviveACheckpoint) {
  auto s = small_random_flow();
  FlowRunState run;
  FlowTables tables;
  const FlowStatistics first = record_statistics(*s, run, tables, false);
  EXPECT_EQ(first.energy, s->energy());
  ASSERT_EQ(run.rows.size(), 1u);
  // No earlier row: the budget column of the first row is the spectral dissipation.
  EXPECT_EQ(run.rows[0].dissipation_budget, first.dissipation);
  EXPECT_NE(tables.extended[0].find(",nan,"), std::string::npos);
  for (int k = 0; k < 5; ++k) s->step();
  const FlowStatistics second = record_statistics(*s, run, tables, false);
  // Unforced: -dE/dt over the interval, a positive dissipation near the spectral one.
  const double budget = (first.energy - second.energy) / (second.time - first.time);
  EXPECT_NEAR(run.rows[1].dissipation_budget, budget, 1e-12 * std::abs(budget));
  EXPECT_GT(budget, 0.0);
  EXPECT_EQ(tables.stats.size(), 2u);
  EXPECT_FALSE(tables.spectrum.empty());

  const FlowRunState back = FlowRunState::from_json(nlohmann::json::parse(run.to_json().dump()));
  ASSERT_EQ(back.rows.size(), 2u);
  for (std::size_t k = 0; k < AverageRow::size; ++k) {
    const double a = run.rows[1].begin()[k], b = back.rows[1].begin()[k];
    EXPECT_TRUE(a == b || (std::isnan(a) && std::isnan(b))) << k;
  }
  EXPECT_TRUE(back.have_budget);
  EXPECT_EQ(back.budget_energy, run.budget_energy);
  // The averages over both rows, and none over a range without rows.
  const auto avg = time_averages(run.rows, 0.0, s->time(), s->dt(), s->viscosity(), 5.0);
  EXPECT_EQ(avg["rows"].get<double>(), 2.0);
  EXPECT_DOUBLE_EQ(avg["E"].get<double>(), 0.5 * (first.energy + second.energy));
  EXPECT_TRUE(time_averages(run.rows, 10.0, 11.0, s->dt(), s->viscosity(), 5.0).is_null());
}
