// Uses the installed agglo::model: a constant-kernel population balance against Smoluchowski's
// M0(t) = n0/(1 + K n0 t/2). Exit status 0 if it agrees.
#include <cmath>
#include <cstdio>

#include "model/population_balance.hpp"

int main() {
  using namespace agglo::model;
  PopulationBalanceProblem p;
  p.kernel = make_constant_kernel(1.0, 512);
  PopulationBalanceSolver solver(p);
  PopulationState state{0.0, {0.0, 1.0}, 0.0};
  IntegratorOptions options;
  options.rtol = 1e-9;
  solver.integrate(state, 4.0, options);
  const double m0 = compute_moments(state.n).m0, exact = 1.0 / (1.0 + 4.0 / 2.0);
  std::printf("M0(4) = %.12f, Smoluchowski %.12f\n", m0, exact);
  return std::abs(m0 - exact) < 1e-8 ? 0 : 1;
}
