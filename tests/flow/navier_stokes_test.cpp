// Navier-Stokes solver against exact properties of the truncated equations: viscous decay of a
// single Fourier mode (its nonlinear term is a pure gradient, removed by the projection), the
// divergence-free constraint, energy conservation of the inviscid truncated system, and the forcing
// laws' energetics.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "flow/initial_conditions.hpp"
#include "flow/navier_stokes.hpp"
#include "flow_test_util.hpp"

namespace agglo::flow {
namespace {

using test::grid_field;
using test::small_grid;

// u = a cos(k·x + φ) with a ⊥ k: u×ω ∥ k, so G = 0 and the mode decays as exp(−νk²t) exactly.
TEST(NavierStokes, SingleFourierModeDecaysAtTheExactViscousRate) {
  const double nu = 0.02;
  const double dt = 0.01;
  const int kx = 2, ky = -1, kz = 3;  // k² = 14
  const double a[3] = {1.0, 2.0, 0.0};  // a·k = 2 − 2 = 0
  NavierStokesSolver solver(small_grid(16), {nu, dt});
  solver.set_velocity(grid_field(solver.grid(), [&](double x, double y, double z, double* u) {
    const double phase = std::cos(kx * x + ky * y + kz * z + 0.3);
    for (int c = 0; c < 3; ++c) u[c] = a[c] * phase;
  }));
  const double e0 = solver.energy();
  EXPECT_NEAR(e0, 0.25 * 5.0, 1e-14);
  const auto initial = solver.velocity_hat();
  const int steps = 200;
  solver.advance(steps);
  const double t = steps * dt;
  EXPECT_DOUBLE_EQ(solver.time(), t);
  const double k2 = kx * kx + ky * ky + kz * kz;
  const double factor = std::exp(-nu * k2 * t);
  EXPECT_NEAR(solver.energy() / e0, factor * factor, 1e-13);
  // Every coefficient, not only the energy.
  double worst = 0.0;
  for (int c = 0; c < 3; ++c)
    for (std::size_t i = 0; i < initial[c].size(); ++i)
      worst = std::max(worst, std::abs(solver.velocity_hat()[c][i] - factor * initial[c][i]));
  EXPECT_LT(worst, 1e-14);
}

TEST(NavierStokes, SingleModeDecayHoldsForEveryDirectionAndTheSphericalTruncation) {
  const double nu = 0.01;
  GridOptions g = small_grid(24);
  g.dealiasing = Dealiasing::spherical;
  NavierStokesSolver solver(g, {nu, 0.02});
  // k = (0, 0, 5): kept by the spherical truncation (5 < 24/3 = 8).
  solver.set_velocity(grid_field(solver.grid(), [](double, double, double z, double* u) {
    u[0] = std::sin(5 * z);
    u[1] = 0.5 * std::cos(5 * z);
    u[2] = 0.0;
  }));
  const double e0 = solver.energy();
  solver.advance(100);
  EXPECT_NEAR(solver.energy() / e0, std::exp(-2.0 * nu * 25.0 * solver.time()), 1e-13);
}

TEST(NavierStokes, StaysDivergenceFreeWithForcingAndABodyForce) {
  ForcingParameters forcing;
  forcing.scheme = ForcingScheme::constant_energy;
  forcing.band_wavenumber = 2.5;
  forcing.target_energy = 0.5;
  NavierStokesSolver solver(small_grid(24), {0.01, 0.01}, forcing);
  set_random_field(solver, {0.5, 3.0, 7});
  EXPECT_LT(solver.max_divergence(), 1e-14);
  // A body force that is far from solenoidal: f = (sin x, cos y sin z, x-dependent bump).
  const auto f = grid_field(solver.grid(), [](double x, double y, double z, double* v) {
    v[0] = 0.3 * std::sin(x) + 0.1 * std::cos(3 * x + y);
    v[1] = 0.2 * std::cos(y) * std::sin(z);
    v[2] = 0.5 * std::exp(-std::pow(x - 3.0, 2)) * std::cos(z);
  });
  for (int c = 0; c < 3; ++c) solver.body_force(c) = f[c];
  solver.advance(20);
  EXPECT_LT(solver.max_divergence(), 1e-14);
  // The physical divergence Σ ∂u_a/∂x_a on the grid, relative to |∇u|.
  solver.update_velocity_gradient();
  double div = 0.0, grad = 0.0;
  for (std::size_t p = 0; p < solver.grid().real_size(); ++p) {
    double d = 0.0;
    for (int a = 0; a < 3; ++a) {
      d += solver.velocity_gradient(a, a)[p];
      for (int b = 0; b < 3; ++b) grad = std::max(grad, std::abs(solver.velocity_gradient(a, b)[p]));
    }
    div = std::max(div, std::abs(d));
  }
  EXPECT_LT(div / grad, 1e-12);
}

// The truncated Euler equations conserve energy exactly; AB2 loses it at O(Δt²) per unit time.
TEST(NavierStokes, InviscidTruncatedSystemConservesEnergyUpToTheTimeSteppingError) {
  const double t_end = 0.8;
  std::vector<double> errors;
  for (double dt : {0.02, 0.01, 0.005}) {
    NavierStokesSolver solver(small_grid(32), {0.0, dt});
    set_random_field(solver, {0.5, 3.0, 11});
    const double e0 = solver.energy();
    solver.advance(static_cast<int>(std::lround(t_end / dt)));
    errors.push_back(std::abs(solver.energy() - e0) / e0);
  }
  const double order1 = std::log2(errors[0] / errors[1]);
  const double order2 = std::log2(errors[1] / errors[2]);
  EXPECT_GT(order1, 1.8) << errors[0] << " " << errors[1];
  EXPECT_GT(order2, 1.8) << errors[1] << " " << errors[2];
  EXPECT_LT(errors[2], 1e-4);
}

TEST(NavierStokes, ConstantEnergyForcingHoldsTheEnergyAtItsTarget) {
  ForcingParameters forcing;
  forcing.scheme = ForcingScheme::constant_energy;
  forcing.band_wavenumber = 2.0;
  forcing.target_energy = 0.3;
  forcing.relaxation_time = 0.5;
  NavierStokesSolver solver(small_grid(32), {0.02, 0.01}, forcing);
  set_random_field(solver, {0.2, 2.0, 3});  // starts 1/3 below the target
  solver.advance(500);                      // t = 5 = 10 τ_r
  EXPECT_NEAR(solver.energy(), 0.3, 0.3 * 2e-3);
  // In the held state the injected power balances the dissipation.
  EXPECT_NEAR(solver.last_forcing_power(), solver.dissipation(), 0.05 * solver.dissipation());
}

TEST(NavierStokes, ConstantPowerForcingInjectsExactlyItsPower) {
  ForcingParameters forcing;
  forcing.scheme = ForcingScheme::constant_power;
  forcing.band_wavenumber = 2.5;
  forcing.power = 0.05;
  NavierStokesSolver solver(small_grid(16), {0.02, 0.01}, forcing);
  set_random_field(solver, {0.3, 2.0, 5});
  solver.advance(10);
  EXPECT_DOUBLE_EQ(solver.last_forcing_power(), 0.05);
  EXPECT_NEAR(solver.forcing_work(), 0.05 * solver.time(), 1e-15);
}

TEST(NavierStokes, EnergyBudgetOfABodyForceMatchesItsWork) {
  // Without viscosity and forcing, dE/dt = ⟨u·f⟩ exactly for the truncated system.
  NavierStokesSolver solver(small_grid(24), {0.0, 0.002});
  set_random_field(solver, {0.2, 2.0, 9});
  const auto f = grid_field(solver.grid(), [](double x, double y, double z, double* v) {
    v[0] = 0.2 * std::sin(y);
    v[1] = 0.1 * std::cos(z + x);
    v[2] = 0.15 * std::sin(2 * x);
  });
  for (int c = 0; c < 3; ++c) solver.body_force(c) = f[c];
  const double e0 = solver.energy();
  solver.advance(100);
  const double gained = solver.energy() - e0;
  EXPECT_GT(std::abs(solver.body_force_work()), 1e-4);
  EXPECT_NEAR(gained, solver.body_force_work(), 1e-3 * std::abs(solver.body_force_work()));
}

TEST(NavierStokes, RejectsBadParametersNamingThem) {
  EXPECT_THROW(NavierStokesSolver(small_grid(15), {0.01, 0.01}), std::invalid_argument);
  EXPECT_THROW(NavierStokesSolver(small_grid(16), {-0.01, 0.01}), std::invalid_argument);
  EXPECT_THROW(NavierStokesSolver(small_grid(16), {0.01, 0.0}), std::invalid_argument);
  ForcingParameters f;
  f.scheme = ForcingScheme::constant_power;
  f.power = -1.0;
  try {
    NavierStokesSolver s(small_grid(16), {0.01, 0.01}, f);
    FAIL() << "negative power accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("forcing power"), std::string::npos);
  }
  f.power = 0.1;
  f.band_wavenumber = 0.5;
  EXPECT_THROW(NavierStokesSolver(small_grid(16), {0.01, 0.01}, f), std::invalid_argument);
}

TEST(NavierStokes, ResultsDoNotDependOnTheThreadCountBeyondRoundOff) {
  ForcingParameters forcing;
  forcing.scheme = ForcingScheme::constant_energy;
  forcing.target_energy = 0.2;
  NavierStokesSolver one(small_grid(32, 1), {0.01, 0.01}, forcing);
  NavierStokesSolver two(small_grid(32, 2), {0.01, 0.01}, forcing);
  set_random_field(one, {0.2, 3.0, 21});
  set_random_field(two, {0.2, 3.0, 21});
  // The initial field is bit-identical (no transform is involved in making it).
  for (int c = 0; c < 3; ++c) ASSERT_EQ(one.velocity_hat()[c], two.velocity_hat()[c]);
  one.advance(20);
  two.advance(20);
  EXPECT_NEAR(one.energy(), two.energy(), 1e-12 * one.energy());
}

}  // namespace
}  // namespace agglo::flow
