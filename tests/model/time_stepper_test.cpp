// The time steppers of the population balance (model/population_balance_stepper.hpp) behind their
// interface: the error estimate of attempt(h) falls as h^q with the q = error_order() the
// controller uses, and an accepted step follows the closed-form solution.
#include <gtest/gtest.h>

#include <cmath>

#include "model/kernel.hpp"
#include "model/population_balance_stepper.hpp"

namespace agglo::model {
namespace {

struct Trial {
  double error, n1;
};

// One attempt of size h with the constant kernel K = 1 (Smoluchowski), accepted.
Trial attempt(TimeScheme scheme, double h) {
  constexpr std::size_t max_size = 32;
  PopulationBalanceProblem problem;
  problem.kernel = make_constant_kernel(1.0, max_size);
  PopulationBalanceRhs rhs(problem, FftPlanning::estimate);
  PopulationState state;
  // Smoluchowski's solution at t = 1 for n0 = 1: n_k = (1/2)^(k-1) / (3/2)^(k+1), every size occupied.
  state.n.assign(max_size + 1, 0.0);
  for (std::size_t k = 1; k <= max_size; ++k) state.n[k] = std::pow(0.5, k - 1.0) / std::pow(1.5, k + 1.0);
  rhs.bound = max_size;
  IntegrationStatistics stats;
  IntegratorOptions options;
  options.scheme = scheme;
  options.aggregation = AggregationMethod::direct;
  options.extrapolation_order = 4;
  const auto stepper = make_imex_stepper(rhs, state, stats, options, ErrorScale{1e-12, 1e-6});
  (void)stepper->start_derivative();
  const StepTrial trial = stepper->attempt(h);
  stepper->accept(state);
  return {trial.error, state.n[1]};
}

double order_of_the_estimate(TimeScheme scheme) {
  return std::log2(attempt(scheme, 0.025).error / attempt(scheme, 0.0125).error);
}

TEST(TimeStepper, ErrorEstimateFallsWithTheOrderTheControllerAssumes) {
  PopulationBalanceProblem problem;
  problem.kernel = make_constant_kernel(1.0, 32);
  PopulationBalanceRhs rhs(problem, FftPlanning::estimate);
  PopulationState state;
  state.n = monodisperse_distribution(32, 1.0);
  IntegrationStatistics stats;
  for (TimeScheme scheme : {TimeScheme::imex_ark436, TimeScheme::imex_euler_extrapolation}) {
    IntegratorOptions options;
    options.scheme = scheme;
    options.extrapolation_order = 4;
    const double q = make_imex_stepper(rhs, state, stats, options, ErrorScale{1e-12, 1e-6})->error_order();
    EXPECT_NEAR(order_of_the_estimate(scheme), q, 0.15) << static_cast<int>(scheme);
  }
}

TEST(TimeStepper, AcceptedStepFollowsSmoluchowski) {
  // n_1(t) = n0 / (1 + n0 t/2)^2 for K = 1, here from t = 1 to 1.02 (one step, local error ~h^5).
  for (TimeScheme scheme : {TimeScheme::imex_ark436, TimeScheme::imex_euler_extrapolation}) {
    const Trial t = attempt(scheme, 0.02);
    const double exact = 1.0 / std::pow(1.0 + 1.02 / 2.0, 2);
    EXPECT_NEAR(t.n1, exact, 1e-10) << static_cast<int>(scheme);
  }
}

}  // namespace
}  // namespace agglo::model
