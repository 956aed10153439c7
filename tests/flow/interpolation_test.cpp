// Periodic Lagrange interpolation: exact at nodes and for low-degree polynomials, convergence at
// its stated order (4 points: Δx⁴, 6 points: Δx⁶) for a smooth periodic field, and the solver's
// sampling of u, ω and ∇u against the analytic Taylor-Green field.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "flow/initial_conditions.hpp"
#include "flow/interpolation.hpp"
#include "flow/navier_stokes.hpp"
#include "flow_test_util.hpp"

namespace agglo::flow {
namespace {

constexpr double kTwoPi = 6.283185307179586;

double smooth(double x, double y, double z) { return std::sin(x + 2 * y - z) + 0.5 * std::cos(3 * x) * std::sin(z); }

std::vector<Eigen::Vector3d> random_points(int count, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-kTwoPi, 2 * kTwoPi);  // includes periodic images
  std::vector<Eigen::Vector3d> p(count);
  for (auto& x : p) x = Eigen::Vector3d(u(rng), u(rng), u(rng));
  return p;
}

double max_error(int n, int points) {
  const double dx = kTwoPi / n;
  std::vector<double> f(static_cast<std::size_t>(n) * n * n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k) f[(static_cast<std::size_t>(i) * n + j) * n + k] = smooth(i * dx, j * dx, k * dx);
  PeriodicInterpolator interp(n, kTwoPi, points);
  double worst = 0.0;
  for (const auto& x : random_points(300, 5)) {
    const double v = interp.apply(interp.stencil(x), f.data());
    worst = std::max(worst, std::abs(v - smooth(x[0], x[1], x[2])));
  }
  return worst;
}

TEST(PeriodicInterpolator, WeightsReproduceCubicPolynomialsAndSumToOne) {
  double w[4];
  for (double t : {1.0, 1.3, 1.77, 2.0}) {
    lagrange_weights(t, 4, w);
    double s0 = 0, s3 = 0;
    for (int m = 0; m < 4; ++m) {
      s0 += w[m];
      s3 += w[m] * m * m * m;
    }
    EXPECT_NEAR(s0, 1.0, 1e-15);
    EXPECT_NEAR(s3, t * t * t, 1e-13);
  }
}

TEST(PeriodicInterpolator, IsExactAtGridNodes) {
  const int n = 16;
  std::vector<double> f(n * n * n);
  for (std::size_t i = 0; i < f.size(); ++i) f[i] = std::sin(0.37 * i);
  PeriodicInterpolator interp(n, kTwoPi, 4);
  const double dx = kTwoPi / n;
  for (int i : {0, 5, 15})
    for (int j : {0, 7})
      for (int k : {3, 15})
        EXPECT_NEAR(interp.apply(interp.stencil(Eigen::Vector3d(i * dx, j * dx, k * dx)), f.data()),
                    f[(i * n + j) * n + k], 1e-13);
}

TEST(PeriodicInterpolator, FourPointLagrangeConvergesAtFourthOrder) {
  const double e16 = max_error(16, 4), e32 = max_error(32, 4), e64 = max_error(64, 4);
  EXPECT_GT(std::log2(e16 / e32), 3.6) << e16 << " " << e32;
  EXPECT_GT(std::log2(e32 / e64), 3.8) << e32 << " " << e64;
  EXPECT_LT(e64, 2e-4);  // |∂⁴f| reaches 3⁴/2 for the cos 3x term
}

TEST(PeriodicInterpolator, SixPointLagrangeConvergesAtSixthOrder) {
  const double e16 = max_error(16, 6), e32 = max_error(32, 6), e64 = max_error(64, 6);
  EXPECT_GT(std::log2(e16 / e32), 5.5) << e16 << " " << e32;
  EXPECT_GT(std::log2(e32 / e64), 5.7) << e32 << " " << e64;
}

TEST(PeriodicInterpolator, SpreadIsTheTransposeOfApplyAndConservesTheValue) {
  // Σ_nodes f·spread(v) = v·apply(f) for every point, and Σ_nodes spread(v) = v (the Lagrange weights
  // sum to one), for both stencils and points anywhere (periodic images folded in).
  for (int points : {4, 6}) {
    const int n = 10;
    const PeriodicInterpolator interpolator(n, kTwoPi, points);
    std::mt19937_64 rng(points);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    std::vector<double> f(static_cast<std::size_t>(n) * n * n);
    for (double& v : f) v = u(rng);
    for (const auto& x : random_points(50, 3)) {
      const auto st = interpolator.stencil(x);
      std::vector<double> spread(f.size(), 0.0);
      double* out = spread.data();
      const double value = u(rng);
      interpolator.spread(st, &value, 1, &out);
      double grid = 0.0, total = 0.0;
      for (std::size_t m = 0; m < f.size(); ++m) {
        grid += f[m] * spread[m];
        total += spread[m];
      }
      EXPECT_NEAR(grid, value * interpolator.apply(st, f.data()), 1e-13) << points << " points";
      EXPECT_NEAR(total, value, 1e-13) << points << " points";
    }
  }
}

TEST(GridCoordinate, FoldsEveryImageIntoTheBoxAndFloorsTheCell) {
  const int n = 8;
  const double dx = kTwoPi / n;
  EXPECT_EQ(grid_coordinate(0.0, n, kTwoPi).cell, 0);
  EXPECT_EQ(grid_coordinate(3 * dx, n, kTwoPi).cell, 3);                       // a node is its own cell's
  EXPECT_EQ(grid_coordinate(std::nextafter(3 * dx, 0.0), n, kTwoPi).cell, 2);  // just below it, the cell below
  EXPECT_EQ(grid_coordinate(kTwoPi, n, kTwoPi).cell, 0);                       // the wrap
  EXPECT_EQ(grid_coordinate(std::nextafter(kTwoPi, 0.0), n, kTwoPi).cell, n - 1);
  EXPECT_EQ(grid_coordinate(-1e-300, n, kTwoPi).cell, 0);  // folds to N exactly: taken as 0
  EXPECT_EQ(grid_coordinate(-0.5 * dx, n, kTwoPi).cell, n - 1);
  for (double x : {-2.0 * kTwoPi + 0.3, 0.3, kTwoPi + 0.3, 5.0 * kTwoPi + 0.3}) {
    const GridCoordinate g = grid_coordinate(x, n, kTwoPi);
    EXPECT_NEAR(g.s, 0.3 / dx, 1e-12) << x;
    EXPECT_GE(g.s, 0.0);
    EXPECT_LT(g.s, n);
  }
}

TEST(PeriodicInterpolator, RejectsUnsupportedStencils) {
  EXPECT_THROW(PeriodicInterpolator(16, kTwoPi, 5), std::invalid_argument);
  EXPECT_THROW(PeriodicInterpolator(4, kTwoPi, 6), std::invalid_argument);
}

TEST(FlowSampling, TaylorGreenVelocityVorticityAndGradientAtParticles) {
  NavierStokesSolver solver(test::small_grid(32), {0.01, 0.01});
  set_taylor_green(solver, 1.0);
  const auto points = random_points(200, 9);
  std::vector<FlowSample> samples;
  solver.sample(points, samples, true, 6);
  double worst = 0.0;
  for (std::size_t p = 0; p < points.size(); ++p) {
    const double x = points[p][0], y = points[p][1], z = points[p][2];
    const double sx = std::sin(x), cx = std::cos(x), sy = std::sin(y), cy = std::cos(y), sz = std::sin(z),
                 cz = std::cos(z);
    const Eigen::Vector3d u(sx * cy * cz, -cx * sy * cz, 0.0);
    Eigen::Matrix3d a;
    a << cx * cy * cz, -sx * sy * cz, -sx * cy * sz,  //
        sx * sy * cz, -cx * cy * cz, cx * sy * sz,    //
        0.0, 0.0, 0.0;
    const Eigen::Vector3d w(a(2, 1) - a(1, 2), a(0, 2) - a(2, 0), a(1, 0) - a(0, 1));
    worst = std::max({worst, (samples[p].velocity - u).norm(), (samples[p].vorticity - w).norm(),
                      (samples[p].velocity_gradient - a).norm()});
    EXPECT_TRUE(samples[p].has_gradient);
  }
  // Six-point Lagrange at Δx = 2π/32: error ≈ (Δx)⁶ × O(1) derivatives.
  EXPECT_LT(worst, 1e-5);
}

}  // namespace
}  // namespace agglo::flow
