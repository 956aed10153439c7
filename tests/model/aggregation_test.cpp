// Aggregation gain (model/aggregation.hpp): the FFT transforms follow the occupied sizes, not the
// largest tracked size; the ordered (divide-and-conquer) convolution equals the direct sum for
// every block layout; entries above the gain's reach are left alone.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "model/aggregation.hpp"

namespace agglo::model {
namespace {

std::vector<double> occupied_up_to(std::size_t max_size, std::size_t support, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.1, 1.0);
  std::vector<double> n(max_size + 1, 0.0);
  for (std::size_t k = 1; k <= support; ++k) n[k] = u(rng) * std::exp(-0.01 * static_cast<double>(k));
  return n;
}

SeparableKernel fractal_turbulent(std::size_t max_size) {  // radii computed on first use
  KernelParameters p;
  p.max_size = max_size;
  p.turbulent_prefactor = 2.0;
  p.radius = [](std::size_t k) { return 0.01 * std::pow(static_cast<double>(k), 1.0 / 1.8); };
  return make_kernel("turbulent", p);
}

TEST(AggregationGainCost, TransformLengthFollowsTheOccupiedSizesNotTheLargestTrackedSize) {
  // 100 occupied sizes of a million tracked: the transform has >= 201 points and at most 2x
  // padding, and the gain is the one of a kernel for 1000 sizes.
  const std::size_t support = 100;
  const SeparableKernel huge = fractal_turbulent(1'000'000), small = fractal_turbulent(1000);
  AggregationGain a(huge, 0.7, FftPlanning::estimate), b(small, 0.7, FftPlanning::estimate);
  const auto n = occupied_up_to(1'000'000, support, 3);
  const std::vector<double> m(n.begin(), n.begin() + 1001);
  std::vector<double> ga(1'000'001, -1.0), gb(1001, -1.0);
  EXPECT_EQ(a.compute(n, support, ga, AggregationMethod::fft), 2 * support);
  EXPECT_EQ(b.compute(m, support, gb, AggregationMethod::fft), 2 * support);
  EXPECT_GE(a.last_transform_length(), 2 * support + 1);
  EXPECT_LT(a.last_transform_length(), 2 * (2 * support + 1));
  EXPECT_LT(huge.basis_table(1)->computed(), 5000u);  // the kernel's tables too
  for (std::size_t k = 0; k <= 2 * support; ++k) EXPECT_NEAR(ga[k], gb[k], 1e-14 * gb[150]) << k;
  EXPECT_EQ(ga[2 * support + 1], -1.0);  // above the reach: untouched
  // At full support the length is the smallest 2,3,5,7-smooth L >= 2N+1, as before.
  const auto full = occupied_up_to(1000, 1000, 4);
  std::vector<double> g(1001);
  b.compute(full, 1000, g, AggregationMethod::fft);
  EXPECT_EQ(b.last_transform_length(), 2016u);  // 2016 = 2^5 3^2 7 >= 2001
  EXPECT_EQ(AggregationGain::transform_length(2001, 1000), 2016u);
}

TEST(AggregationGainOrdered, DivideAndConquerEqualsDirectSumForEverySupport) {
  // Differential sedimentation (the kernel with an ordered part), supports around the block
  // sizes and odd splits; the gain stays non-negative (no cancellation noise above the floor).
  const std::size_t max_size = 700;
  std::vector<double> radii(max_size + 1), v(max_size + 1, 0.0);
  for (std::size_t k = 1; k <= max_size; ++k) {
    radii[k] = std::pow(static_cast<double>(k), 1.0 / 2.2);
    v[k] = static_cast<double>(k) / radii[k];
  }
  const SeparableKernel kernel = make_sedimentation_kernel(radii, v);
  for (std::size_t support : {1u, 2u, 63u, 64u, 65u, 129u, 257u, 350u, 351u, 700u}) {
    AggregationGain gain(kernel, 0.9, FftPlanning::estimate);
    const auto n = occupied_up_to(max_size, support, static_cast<unsigned>(support));
    std::vector<double> fft(max_size + 1), direct(max_size + 1);
    const std::size_t top = gain.compute(n, support, fft, AggregationMethod::fft);
    EXPECT_EQ(gain.compute(n, support, direct, AggregationMethod::direct), top);
    double scale = 0.0;
    for (std::size_t k = 0; k <= top; ++k) scale = std::max(scale, direct[k]);
    for (std::size_t k = 0; k <= top; ++k) {
      // brute force over pairs for a few sizes
      EXPECT_NEAR(fft[k], direct[k], 1e-12 * scale + 1e-300) << "support " << support << " k " << k;
      EXPECT_GE(fft[k], 0.0) << k;
    }
    for (std::size_t k : {std::size_t{2}, top / 2 + 1, top}) {
      if (k < 2) continue;
      double brute = 0.0;
      for (std::size_t i = 1; i < k; ++i) brute += 0.5 * 0.9 * kernel(i, k - i) * n[i] * n[k - i];
      EXPECT_NEAR(direct[k], brute, 1e-12 * scale + 1e-300) << "support " << support << " k " << k;
    }
  }
}

}  // namespace
}  // namespace agglo::model
