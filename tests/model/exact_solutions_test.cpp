// The closed-form solutions themselves are checked against their equations, independently of the
// solver: the time derivative (4th-order central difference) equals the right-hand side summed by
// brute force, and the moments equal their own closed forms. Sources are in
// model/exact_solutions.hpp: Smoluchowski 1916 (constant), Golovin 1963 (additive), McLeod 1962 /
// Ziff, Ernst & Hendriks 1983 (product), Montroll & Simha 1940 / Ziff & McGrady 1985 (random
// scission), Blatz & Tobolsky 1945 (reversible polymerisation).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <stdexcept>

#include "model/exact_solutions.hpp"

namespace agglo::model {
namespace {

double time_derivative(const std::function<double(double)>& f, double t, double dt) {
  return (-f(t + 2 * dt) + 8 * f(t + dt) - 8 * f(t - dt) + f(t - 2 * dt)) / (12 * dt);
}

// Checks dn_k/dt = 1/2 sum K(i,k-i) n_i n_{k-i} - n_k sum_j K(k,j) n_j with the infinite sum given
// through `loss_frequency(k, t)`.
void expect_satisfies_aggregation(const std::function<double(std::size_t, double)>& n,
                                  const std::function<double(std::size_t, std::size_t)>& kernel,
                                  const std::function<double(std::size_t, double)>& loss_frequency, double t,
                                  std::size_t kmax, const char* name) {
  for (std::size_t k = 1; k <= kmax; ++k) {
    double gain = 0.0;
    for (std::size_t i = 1; i < k; ++i) gain += 0.5 * kernel(i, k - i) * n(i, t) * n(k - i, t);
    const double loss = n(k, t) * loss_frequency(k, t);
    const double rhs = gain - loss;
    const double dndt = time_derivative([&](double s) { return n(k, s); }, t, 1e-3);
    const double scale = std::max({std::abs(gain), std::abs(loss), 1e-300});
    EXPECT_NEAR(dndt, rhs, 1e-8 * scale) << name << " k=" << k;
  }
}

TEST(ExactSolutions, ConstantKernelSatisfiesSmoluchowski) {
  const double kscale = 1.3, n0 = 2.0, t = 0.9;
  auto n = [&](std::size_t k, double s) { return constant_kernel_solution(k, s, kscale, n0); };
  auto loss = [&](std::size_t, double s) { return kscale * constant_kernel_number_density(s, kscale, n0); };
  expect_satisfies_aggregation(n, [&](std::size_t, std::size_t) { return kscale; }, loss, t, 40, "constant");
  double m0 = 0, m1 = 0, m2 = 0;
  for (std::size_t k = 1; k <= 3000; ++k) {
    const double v = n(k, t), kk = static_cast<double>(k);
    m0 += v, m1 += kk * v, m2 += kk * kk * v;
  }
  EXPECT_NEAR(m0, constant_kernel_number_density(t, kscale, n0), 1e-13);
  EXPECT_NEAR(m1, n0, 1e-13);
  EXPECT_NEAR(m2, constant_kernel_second_moment(t, kscale, n0), 1e-11);
  EXPECT_DOUBLE_EQ(n(1, 0.0), n0);
  EXPECT_DOUBLE_EQ(n(2, 0.0), 0.0);
}

TEST(ExactSolutions, AdditiveKernelSatisfiesGolovin) {
  const double kscale = 0.7, n0 = 1.5, t = 0.6;
  auto n = [&](std::size_t k, double s) { return additive_kernel_solution(k, s, kscale, n0); };
  auto loss = [&](std::size_t k, double s) {
    return kscale * (static_cast<double>(k) * additive_kernel_number_density(s, kscale, n0) + n0);
  };
  expect_satisfies_aggregation(
      n, [&](std::size_t i, std::size_t j) { return kscale * static_cast<double>(i + j); }, loss, t, 40, "additive");
  double m0 = 0, m1 = 0, m2 = 0;
  for (std::size_t k = 1; k <= 5000; ++k) {
    const double v = n(k, t), kk = static_cast<double>(k);
    m0 += v, m1 += kk * v, m2 += kk * kk * v;
  }
  EXPECT_NEAR(m0, additive_kernel_number_density(t, kscale, n0), 1e-13);
  EXPECT_NEAR(m1, n0, 1e-12);
  EXPECT_NEAR(m2, additive_kernel_second_moment(t, kscale, n0), 1e-10);
}

TEST(ExactSolutions, ProductKernelSatisfiesMcLeodBeforeGelation) {
  const double kscale = 2.0, n0 = 0.25, t = 1.0;  // K n0 t = 0.5
  auto n = [&](std::size_t k, double s) { return product_kernel_solution(k, s, kscale, n0); };
  auto loss = [&](std::size_t k, double) { return kscale * static_cast<double>(k) * n0; };
  expect_satisfies_aggregation(
      n, [&](std::size_t i, std::size_t j) { return kscale * static_cast<double>(i * j); }, loss, t, 40, "product");
  double m1 = 0, m2 = 0;
  for (std::size_t k = 1; k <= 20000; ++k) {
    const double v = n(k, t), kk = static_cast<double>(k);
    m1 += kk * v, m2 += kk * kk * v;
  }
  EXPECT_NEAR(m1, n0, 1e-12);
  EXPECT_NEAR(m2, product_kernel_second_moment(t, kscale, n0), 1e-10);
  EXPECT_THROW((void)product_kernel_solution(3, 2.0, kscale, n0), std::invalid_argument);
}

TEST(ExactSolutions, RandomScissionSatisfiesLinearUniformBreakage) {
  const double s = 0.8, n0 = 3.0, t = 0.7;
  const std::size_t length = 50;
  auto n = [&](std::size_t k, double time) { return random_scission_solution(k, time, s, length, n0); };
  double m0 = 0.0, m1 = 0.0;
  for (std::size_t k = 1; k <= length; ++k) {
    double gain = 0.0;
    for (std::size_t i = k + 1; i <= length; ++i) gain += 2.0 * s * n(i, t);  // b f = 2/(i-1) s (i-1)
    const double loss = s * static_cast<double>(k - 1) * n(k, t);
    // step small against the decay rate s (k-1) so the difference formula's error stays ~1e-10
    const double dndt = time_derivative([&](double time) { return n(k, time); }, t, 2e-4);
    EXPECT_NEAR(dndt, gain - loss, 1e-8 * std::max(gain, loss)) << "k=" << k;
    m0 += n(k, t);
    m1 += static_cast<double>(k) * n(k, t);
  }
  EXPECT_NEAR(m1, n0 * static_cast<double>(length), 1e-12 * m1);
  EXPECT_NEAR(m0, binary_linear_breakage_number_density(t, s, n0, n0 * static_cast<double>(length)), 1e-12 * m0);
  EXPECT_DOUBLE_EQ(n(length, 0.0), n0);
  EXPECT_DOUBLE_EQ(n(3, 0.0), 0.0);
}

TEST(ExactSolutions, BlatzTobolskyEquilibriumIsASteadyStateWithDetailedBalance) {
  const double kscale = 1.4, s = 0.3, m1 = 2.0;
  const double x = reversible_polymerization_ratio(kscale, s, m1);
  ASSERT_GT(x, 0.0);
  ASSERT_LT(x, 1.0);
  EXPECT_NEAR(x / ((1 - x) * (1 - x)), kscale * m1 / (2 * s), 1e-13);
  const double amplitude = 2 * s / kscale;
  const double m0 = amplitude * x / (1 - x);
  double mass = 0.0;
  for (std::size_t k = 1; k <= 2000; ++k) mass += static_cast<double>(k) * reversible_polymerization_equilibrium(k, kscale, s, m1);
  EXPECT_NEAR(mass, m1, 1e-12);
  for (std::size_t k = 1; k <= 60; ++k) {
    auto n = [&](std::size_t i) { return reversible_polymerization_equilibrium(i, kscale, s, m1); };
    double gain = 0.0;
    for (std::size_t i = 1; i < k; ++i) gain += 0.5 * kscale * n(i) * n(k - i);
    const double tail = amplitude * std::pow(x, static_cast<double>(k + 1)) / (1 - x);  // sum_{i>k} n_i
    const double rhs = gain - kscale * n(k) * m0 - s * static_cast<double>(k - 1) * n(k) + 2 * s * tail;
    EXPECT_NEAR(rhs, 0.0, 1e-13 * std::max(gain + kscale * n(k) * m0, 1e-300)) << "k=" << k;
  }
  // The Riccati number density relaxes to the equilibrium M0 and solves its equation.
  auto m0_of_t = [&](double t) { return constant_linear_number_density(t, kscale, s, m1, m1); };
  EXPECT_NEAR(m0_of_t(0.0), m1, 1e-14);
  EXPECT_NEAR(m0_of_t(200.0), m0, 1e-12);
  for (double t : {0.1, 1.0, 4.0}) {
    const double m = m0_of_t(t);
    EXPECT_NEAR(time_derivative(m0_of_t, t, 1e-3), -0.5 * kscale * m * m + s * (m1 - m), 1e-10);
  }
}

TEST(ExactSolutions, TabulateStartsAtSizeOne) {
  const auto v = tabulate_distribution(5, [](std::size_t k) { return static_cast<double>(k); });
  ASSERT_EQ(v.size(), 6u);
  EXPECT_EQ(v[0], 0.0);
  EXPECT_EQ(v[5], 5.0);
}

}  // namespace
}  // namespace agglo::model
