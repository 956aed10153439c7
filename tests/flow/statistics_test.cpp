// Statistics against fields with known analytic values.
#include <gtest/gtest.h>

#include <cmath>

#include "flow/initial_conditions.hpp"
#include "flow/statistics.hpp"
#include "flow_test_util.hpp"

namespace agglo::flow {
namespace {

using test::grid_field;
using test::small_grid;
constexpr double kPi = 3.141592653589793;

// 2-D cellular flow u = (sin x cos y, −cos x sin y, 0): E = 1/4, ε = ν⟨A:A⟩ = ν, all energy in
// the |k| = √2 modes (shell 1), Q = sin²x sin²y − cos²x cos²y with ⟨Q⟩ = 0, ⟨Q²⟩ = 1/4 (τ_k = 1
// here since ε = ν).
TEST(FlowStatistics, CellularFlowHasItsAnalyticStatistics) {
  const double nu = 0.02;
  NavierStokesSolver solver(small_grid(16), {nu, 0.01});
  solver.set_velocity(grid_field(solver.grid(), [](double x, double y, double, double* u) {
    u[0] = std::sin(x) * std::cos(y);
    u[1] = -std::cos(x) * std::sin(y);
    u[2] = 0.0;
  }));
  const auto s = compute_statistics(solver, true);
  EXPECT_NEAR(s.energy, 0.25, 1e-14);
  EXPECT_NEAR(s.dissipation, nu, 1e-15);
  ASSERT_GE(s.spectrum.size(), 3u);
  EXPECT_NEAR(s.spectrum[1], 0.25, 1e-14);
  EXPECT_NEAR(s.spectrum[2], 0.0, 1e-14);
  const double u_rms = std::sqrt(0.5 / 3.0);
  EXPECT_NEAR(s.u_rms, u_rms, 1e-14);
  EXPECT_NEAR(s.kolmogorov_time, 1.0, 1e-13);
  EXPECT_NEAR(s.kolmogorov_length, std::pow(nu * nu * nu / nu, 0.25), 1e-13);
  EXPECT_NEAR(s.taylor_microscale, std::sqrt(15.0 * nu * u_rms * u_rms / nu), 1e-13);
  EXPECT_NEAR(s.re_lambda, u_rms * s.taylor_microscale / nu, 1e-10);
  EXPECT_NEAR(s.integral_length, kPi / (2 * u_rms * u_rms) * 0.25, 1e-13);
  EXPECT_NEAR(s.eddy_turnover_time, u_rms * u_rms / nu, 1e-12);
  EXPECT_NEAR(s.kmax_eta, 5.0 * s.kolmogorov_length, 1e-14);  // N = 16: k_max = 5
  ASSERT_TRUE(s.has_gradient_statistics);
  EXPECT_NEAR(s.q_mean, 0.0, 1e-14);
  EXPECT_NEAR(s.q_rms, 0.5, 1e-13);
  EXPECT_NEAR(s.derivative_skewness, 0.0, 1e-13);
}

// Taylor-Green vortex: E = 1/8, ε = 2ν·3·E = 3ν/4 (all modes have k² = 3).
TEST(FlowStatistics, TaylorGreenEnergyAndDissipation) {
  const double nu = 1.0 / 1600.0;
  NavierStokesSolver solver(small_grid(16), {nu, 0.01});
  set_taylor_green(solver, 1.0);
  const auto s = compute_statistics(solver, false);
  EXPECT_NEAR(s.energy, 0.125, 1e-15);
  EXPECT_NEAR(s.dissipation, 0.75 * nu, 1e-17);
  EXPECT_NEAR(s.spectrum[2], 0.125, 1e-15);  // |k| = √3 → shell 2
  EXPECT_FALSE(s.has_gradient_statistics);
}

// A 3-D field with skewed longitudinal derivatives: S_der and the Q field against direct
// evaluation of the analytic gradient at the grid nodes.
TEST(FlowStatistics, SkewnessAndQAgreeWithTheAnalyticGradient) {
  const double a = 0.6, b = 0.4;
  auto field = [&](double x, double y, double z, double* u) {
    u[0] = std::sin(x) * std::cos(y) + a * std::sin(2 * x) * std::cos(2 * y) + std::cos(z);
    u[1] = -std::cos(x) * std::sin(y) - a * std::cos(2 * x) * std::sin(2 * y) + b * std::sin(2 * y) * std::cos(z);
    u[2] = -2 * b * std::cos(2 * y) * std::sin(z);
  };
  auto gradient = [&](double x, double y, double z, double g[3][3]) {
    g[0][0] = std::cos(x) * std::cos(y) + 2 * a * std::cos(2 * x) * std::cos(2 * y);
    g[0][1] = -std::sin(x) * std::sin(y) - 2 * a * std::sin(2 * x) * std::sin(2 * y);
    g[0][2] = -std::sin(z);
    g[1][0] = std::sin(x) * std::sin(y) + 2 * a * std::sin(2 * x) * std::sin(2 * y);
    g[1][1] = -std::cos(x) * std::cos(y) - 2 * a * std::cos(2 * x) * std::cos(2 * y) +
              2 * b * std::cos(2 * y) * std::cos(z);
    g[1][2] = -b * std::sin(2 * y) * std::sin(z);
    g[2][0] = 0.0;
    g[2][1] = 4 * b * std::sin(2 * y) * std::sin(z);
    g[2][2] = -2 * b * std::cos(2 * y) * std::cos(z);
  };
  const double nu = 0.01;
  NavierStokesSolver solver(small_grid(24), {nu, 0.01});
  solver.set_velocity(test::grid_field(solver.grid(), field));
  const auto s = compute_statistics(solver, true);
  const SpectralGrid& g = solver.grid();
  const int n = g.n();
  double m2[3] = {0, 0, 0}, m3[3] = {0, 0, 0}, q1 = 0, q2 = 0, aa = 0;
  const double tau2 = s.kolmogorov_time * s.kolmogorov_time;
  const RealArray qf = q_criterion_field(solver, s.kolmogorov_time);
  double q_worst = 0.0;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k) {
        double gr[3][3];
        gradient(i * g.dx(), j * g.dx(), k * g.dx(), gr);
        double tr = 0.0;
        for (int p = 0; p < 3; ++p) {
          m2[p] += gr[p][p] * gr[p][p];
          m3[p] += gr[p][p] * gr[p][p] * gr[p][p];
          for (int r = 0; r < 3; ++r) {
            tr += gr[p][r] * gr[r][p];
            aa += gr[p][r] * gr[p][r];
          }
        }
        const double q = -0.5 * tau2 * tr;
        q1 += q;
        q2 += q * q;
        q_worst = std::max(q_worst, std::abs(q - qf[g.real_index(i, j, k)]));
      }
  const double size = static_cast<double>(g.real_size());
  double skew = 0.0;
  for (int p = 0; p < 3; ++p) skew += (m3[p] / size) / std::pow(m2[p] / size, 1.5);
  skew /= 3.0;
  EXPECT_GT(std::abs(skew), 0.03);  // the field is chosen to have skewed derivatives
  EXPECT_NEAR(s.derivative_skewness, skew, 1e-12);
  EXPECT_NEAR(s.q_mean, q1 / size, 1e-12);
  EXPECT_NEAR(s.q_rms, std::sqrt(q2 / size), 1e-12);
  EXPECT_LT(q_worst, 1e-12);
  EXPECT_NEAR(s.dissipation, nu * aa / size, 1e-12 * s.dissipation);  // ε = ν⟨A:A⟩
}

TEST(FlowStatistics, RandomFieldHasThePrescribedSpectrum) {
  NavierStokesSolver solver(small_grid(32), {0.001, 0.005});
  const RandomFieldParameters p{0.1176, 2.0, 42};
  set_random_field(solver, p);
  const auto s = compute_statistics(solver, false);
  EXPECT_NEAR(s.energy, 0.1176, 1e-13);
  EXPECT_NEAR(s.u_rms, 0.28, 1e-12);
  const auto model = model_spectrum(1.0, 2.0, static_cast<int>(s.spectrum.size()) - 1);
  double sum = 0.0;
  for (std::size_t k = 1; k < s.spectrum.size(); ++k)
    if (s.spectrum[k] > 0) sum += model[k];
  for (int k = 1; k <= 8; ++k) EXPECT_NEAR(s.spectrum[k], 0.1176 * model[k] / sum, 1e-12 * 0.1176) << "k = " << k;
  EXPECT_LT(solver.max_divergence(), 1e-14);
}

TEST(FlowStatistics, RandomFieldDependsOnlyOnTheSeed) {
  NavierStokesSolver a(small_grid(16), {0.01, 0.01});
  NavierStokesSolver b(small_grid(16), {0.01, 0.01});
  NavierStokesSolver c(small_grid(16), {0.01, 0.01});
  NavierStokesSolver big(small_grid(32), {0.01, 0.01});
  set_random_field(a, {0.2, 2.0, 1});
  set_random_field(b, {0.2, 2.0, 1});
  set_random_field(c, {0.2, 2.0, 2});
  set_random_field(big, {0.2, 2.0, 1});
  for (int k = 0; k < 3; ++k) EXPECT_EQ(a.velocity_hat()[k], b.velocity_hat()[k]);
  EXPECT_NE(a.velocity_hat()[0], c.velocity_hat()[0]);
  // The same seed gives the same large scales on a larger grid (up to the normalisation of the
  // few-per-mille of energy the smaller grid cannot hold).
  const auto& g = a.grid();
  const auto& G = big.grid();
  double worst = 0.0, scale = 0.0;
  for (int kx = -3; kx <= 3; ++kx)
    for (int ky = -3; ky <= 3; ++ky)
      for (int kz = 0; kz <= 3; ++kz) {
        const auto i = g.spectral_index((kx + 16) % 16, (ky + 16) % 16, kz);
        const auto I = G.spectral_index((kx + 32) % 32, (ky + 32) % 32, kz);
        worst = std::max(worst, std::abs(a.velocity_hat()[0][i] - big.velocity_hat()[0][I]));
        scale = std::max(scale, std::abs(a.velocity_hat()[0][i]));
      }
  EXPECT_LT(worst, 1e-3 * scale);
}

TEST(FlowStatistics, ResampledFieldKeepsTheSharedModes) {
  NavierStokesSolver small(small_grid(16), {0.01, 0.01});
  set_taylor_green(small, 1.0);
  NavierStokesSolver big(small_grid(32), {0.01, 0.01});
  big.set_velocity_hat(resample_spectral(small.velocity_hat(), 16, big.grid()));
  EXPECT_NEAR(big.energy(), 0.125, 1e-15);
  NavierStokesSolver back(small_grid(16), {0.01, 0.01});
  back.set_velocity_hat(resample_spectral(big.velocity_hat(), 32, back.grid()));
  EXPECT_NEAR(back.energy(), 0.125, 1e-15);
}

}  // namespace
}  // namespace agglo::flow
