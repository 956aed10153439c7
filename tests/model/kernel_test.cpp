// Separable kernels: the expansion reproduces the closed-form kernel at every pair, the O(N)
// collision frequency equals the O(N^2) sum, and bad parameters are rejected by name.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>
#include <string>

#include "model/kernel.hpp"

namespace agglo::model {
namespace {

std::vector<double> random_radii(std::size_t max_size, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.5, 3.0);
  std::vector<double> r(max_size + 1, 0.0);
  for (std::size_t k = 1; k <= max_size; ++k) r[k] = u(rng) * std::pow(static_cast<double>(k), 1.0 / 1.8);
  return r;
}

TEST(TurbulentKernel, SeparableExpansionEqualsTwoPiRSquaredFormulaAtEveryPair) {
  const std::size_t n = 60;
  const auto radii = random_radii(n, 3);
  const double prefactor = 2.0 * M_PI * 0.37 * 1.9;  // 2 pi <|w_r|> g
  const SeparableKernel kernel = make_turbulent_kernel(prefactor, radii);
  EXPECT_EQ(kernel.max_size(), n);
  EXPECT_EQ(kernel.basis_count(), 3u);
  for (std::size_t i = 1; i <= n; ++i) {
    for (std::size_t j = 1; j <= n; ++j) {
      const double r = radii[i] + radii[j];
      const double expected = prefactor * r * r;
      EXPECT_NEAR(kernel(i, j), expected, 1e-14 * expected) << i << "," << j;
      EXPECT_DOUBLE_EQ(turbulent_kernel_value(prefactor, radii[i], radii[j]), expected);
    }
  }
}

TEST(TurbulentKernel, FunctionConstructorMatchesFractalRadii) {
  // R_g(1) = r_p, R_g(i) = r_p (i/k_f)^(1/D_f): the lead's law, here only as an input.
  const double rp = 0.01, kf = 1.3, df = 1.8;
  auto radius = [&](std::size_t i) { return i == 1 ? rp : rp * std::pow(static_cast<double>(i) / kf, 1.0 / df); };
  const SeparableKernel kernel = make_turbulent_kernel(5.0, 40, radius);
  EXPECT_NEAR(kernel(1, 1), 5.0 * 4.0 * rp * rp, 1e-18);
  const double r2 = radius(2), r7 = radius(7);
  EXPECT_NEAR(kernel(2, 7), 5.0 * (r2 + r7) * (r2 + r7), 1e-15);
}

TEST(VerificationKernels, ConstantAdditiveProductValues) {
  const std::size_t n = 30;
  const SeparableKernel c = make_constant_kernel(2.5, n);
  const SeparableKernel a = make_additive_kernel(0.5, n);
  const SeparableKernel p = make_product_kernel(0.25, n);
  for (std::size_t i = 1; i <= n; ++i) {
    for (std::size_t j = 1; j <= n; ++j) {
      EXPECT_DOUBLE_EQ(c(i, j), 2.5);
      EXPECT_DOUBLE_EQ(a(i, j), 0.5 * static_cast<double>(i + j));
      EXPECT_DOUBLE_EQ(p(i, j), 0.25 * static_cast<double>(i * j));
    }
  }
}

TEST(SeparableKernel, CollisionFrequencyEqualsDirectSum) {
  const std::size_t n = 200;
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<double> dens(n + 1, 0.0);
  for (std::size_t k = 1; k <= n; ++k) dens[k] = u(rng) * std::exp(-0.02 * static_cast<double>(k));
  for (const std::string& name : kernel_keywords()) {
    const SeparableKernel kernel = make_kernel(name, {n, 1.7, random_radii(n, 5)});
    std::vector<double> lambda(n + 1);
    kernel.collision_frequency(dens, lambda);
    EXPECT_EQ(lambda[0], 0.0);
    for (std::size_t k = 1; k <= n; ++k) {
      double direct = 0.0;
      for (std::size_t j = 1; j <= n; ++j) direct += kernel(k, j) * dens[j];
      EXPECT_NEAR(lambda[k], direct, 1e-13 * direct) << name << " k=" << k;
    }
  }
}

TEST(SeparableKernel, ScaledMultipliesEveryEntry) {
  const SeparableKernel k = make_additive_kernel(1.0, 10).scaled(0.3);
  EXPECT_DOUBLE_EQ(k(3, 4), 0.3 * 7.0);
}

TEST(KernelRegistry, KnowsTheFourKeywordsAndRejectsOthersByName) {
  const auto names = kernel_keywords();
  ASSERT_EQ(names.size(), 4u);
  for (const char* expected : {"turbulent", "constant", "additive", "product"}) {
    EXPECT_NE(std::find(names.begin(), names.end(), expected), names.end()) << expected;
  }
  try {
    (void)make_kernel("brownian", {10, 1.0, {}});
    FAIL() << "unknown kernel accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("brownian"), std::string::npos);
  }
  EXPECT_THROW((void)make_kernel("turbulent", {10, 1.0, std::vector<double>(5, 1.0)}), std::invalid_argument);
}

TEST(KernelValidation, BadParametersNameThemselves) {
  try {
    (void)make_constant_kernel(-1.0, 10);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("kernel scale K"), std::string::npos);
  }
  std::vector<double> radii(11, 1.0);
  radii[4] = -0.1;
  try {
    (void)make_turbulent_kernel(1.0, radii);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("R_g(4)"), std::string::npos);
  }
  EXPECT_THROW((void)make_turbulent_kernel(0.0, std::vector<double>(11, 1.0)), std::invalid_argument);
  EXPECT_THROW((void)make_product_kernel(1.0, 0), std::invalid_argument);
  // Asymmetric coefficient matrix.
  std::vector<double> one(6, 1.0), two(6, 2.0);
  EXPECT_THROW(SeparableKernel("bad", {one, two}, {0.0, 1.0, 2.0, 0.0}), std::invalid_argument);
  EXPECT_THROW(SeparableKernel("bad", {one, std::vector<double>(5, 1.0)}, {0.0, 1.0, 1.0, 0.0}), std::invalid_argument);
}

}  // namespace
}  // namespace agglo::model
