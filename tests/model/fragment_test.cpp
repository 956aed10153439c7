// Fragment distributions: primary particles conserved exactly by every b(k|i), the O(N) suffix-sum
// gain equals the O(N^2) sum, and the fragment patterns are the documented ones.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

#include "model/fragment.hpp"

namespace agglo::model {
namespace {

TEST(FragmentDistributions, ConservePrimaryParticlesForEveryParentSize) {
  for (const auto& name : fragment_keywords()) {
    const auto b = make_fragment_distribution(name);
    EXPECT_EQ(b->name(), name);
    for (std::size_t i = 2; i <= 400; ++i) {
      double mass = 0.0, count = 0.0;
      for (std::size_t k = 1; k < i + 3; ++k) {
        const double f = b->fragments(k, i);
        EXPECT_GE(f, 0.0);
        if (k >= i) {
          EXPECT_EQ(f, 0.0) << name << ": fragment not smaller than its parent";
        }
        mass += static_cast<double>(k) * f;
        count += f;
      }
      EXPECT_NEAR(mass, static_cast<double>(i), 1e-13 * static_cast<double>(i)) << name << " i=" << i;
      EXPECT_NEAR(count, b->fragment_count(i), 1e-13 * count) << name << " i=" << i;
    }
    EXPECT_EQ(b->fragments(1, 1), 0.0) << "monomers cannot break";
  }
}

TEST(FragmentDistributions, DocumentedPatterns) {
  const auto uniform = make_fragment_distribution("uniform");
  const auto halves = make_fragment_distribution("halves");
  const auto erosion = make_fragment_distribution("erosion");
  const auto monomers = make_fragment_distribution("monomers");
  EXPECT_DOUBLE_EQ(uniform->fragments(3, 11), 0.2);  // 2/(i-1)
  EXPECT_DOUBLE_EQ(halves->fragments(3, 7), 1.0);
  EXPECT_DOUBLE_EQ(halves->fragments(4, 7), 1.0);
  EXPECT_DOUBLE_EQ(halves->fragments(4, 8), 2.0);
  EXPECT_DOUBLE_EQ(halves->fragments(2, 7), 0.0);
  EXPECT_DOUBLE_EQ(erosion->fragments(1, 2), 2.0);
  EXPECT_DOUBLE_EQ(erosion->fragments(9, 10), 1.0);
  EXPECT_DOUBLE_EQ(erosion->fragments(1, 10), 1.0);
  EXPECT_DOUBLE_EQ(erosion->fragments(5, 10), 0.0);
  EXPECT_DOUBLE_EQ(monomers->fragments(1, 10), 10.0);
  EXPECT_DOUBLE_EQ(monomers->fragment_count(10), 10.0);
}

TEST(FragmentDistributions, SuffixSumGainEqualsDirectSumAndConservesMass) {
  const std::size_t n = 777;  // odd, so the halves boundary cases appear
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<double> r(n + 1, 0.0);
  for (std::size_t i = 2; i <= n; ++i) r[i] = u(rng);
  for (const auto& name : fragment_keywords()) {
    const auto b = make_fragment_distribution(name);
    std::vector<double> gain(n + 1, -1.0);
    b->breakage_gain(r, gain);
    EXPECT_EQ(gain[0], 0.0);
    double mass_gain = 0.0, mass_lost = 0.0, scale = 0.0;
    for (std::size_t k = 1; k <= n; ++k) {
      double direct = 0.0;
      for (std::size_t i = k + 1; i <= n; ++i) direct += b->fragments(k, i) * r[i];
      scale = std::max(scale, std::abs(direct));
      EXPECT_NEAR(gain[k], direct, 1e-12 * std::max(1.0, direct)) << name << " k=" << k;
      mass_gain += static_cast<double>(k) * gain[k];
      mass_lost += static_cast<double>(k) * r[k];
    }
    EXPECT_NEAR(mass_gain, mass_lost, 1e-14 * mass_lost) << name;
  }
}

TEST(FragmentRegistry, RejectsUnknownKeywordByName) {
  EXPECT_EQ(fragment_keywords().size(), 4u);
  try {
    (void)make_fragment_distribution("thirds");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("thirds"), std::string::npos);
  }
}

}  // namespace
}  // namespace agglo::model
