// Cell-list neighbour search against the O(N^2) reference, for polydisperse particles and for
// boxes with 1, 2 or an odd number of cells per side.
#include <gtest/gtest.h>

#include <random>

#include "dem/neighbor.hpp"

namespace agglo::dem {
namespace {

struct Cloud {
  std::vector<Vec3> x;
  std::vector<double> r;
};

Cloud random_cloud(std::size_t n, double length, double r_min, double r_max, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, length);
  std::uniform_real_distribution<double> lr(std::log(r_min), std::log(r_max));
  Cloud c;
  for (std::size_t i = 0; i < n; ++i) {
    c.x.emplace_back(u(rng), u(rng), u(rng));
    c.r.push_back(std::exp(lr(rng)));
  }
  return c;
}

TEST(CellList, PolydisperseClosePairsMatchBruteForce) {
  // radius ratio 20: the cells must be sized for the largest pair.
  const PeriodicBox box(1.0);
  const Cloud c = random_cloud(3000, 1.0, 0.002, 0.04, 7);
  const auto reference = find_close_pairs_brute_force(c.x, c.r, box, 0.003);
  ASSERT_GT(reference.size(), 100u);
  EXPECT_EQ(find_close_pairs(c.x, c.r, box, 0.003), reference);
  ThreadPool pool(2);
  EXPECT_EQ(find_close_pairs(c.x, c.r, box, 0.003, &pool), reference);
}

TEST(CellList, TinyAndOddBoxesMatchBruteForce) {
  for (const double length : {0.35, 0.61, 0.9, 1.37}) {
    for (const double cutoff : {0.1, 0.17, 0.3}) {
      if (cutoff > 0.5 * length) continue;
      const PeriodicBox box(length);
      const Cloud c = random_cloud(400, length, 0.01, 0.02, 11);
      CellList cells;
      cells.build(c.x, box, cutoff);
      const auto reference = find_pairs_within_brute_force(c.x, box, cutoff);
      EXPECT_EQ(cells.pairs(), reference) << "L = " << length << ", cutoff = " << cutoff << ", cells/side "
                                          << cells.cells_per_side();
    }
  }
}

TEST(CellList, OneAndTwoCellsPerSide) {
  const PeriodicBox box(1.0);
  const Cloud c = random_cloud(300, 1.0, 0.01, 0.02, 3);
  for (const double cutoff : {0.5, 0.45, 0.34}) {  // 2, 2 and 2..3 cells per side
    CellList cells;
    cells.build(c.x, box, cutoff);
    EXPECT_LE(cells.cells_per_side(), 2);
    EXPECT_EQ(cells.pairs(), find_pairs_within_brute_force(c.x, box, cutoff));
  }
  // Particles near the faces see each other through the boundary.
  const std::vector<Vec3> x = {Vec3(0.01, 0.5, 0.5), Vec3(0.99, 0.5, 0.5), Vec3(0.5, 0.5, 0.5)};
  EXPECT_EQ(find_pairs_within(x, box, 0.05), (std::vector<NeighborPair>{{0, 1}}));
}

TEST(CellList, RejectsAmbiguousCutoffs) {
  const PeriodicBox box(1.0);
  CellList cells;
  const std::vector<Vec3> x = {Vec3::Zero()};
  EXPECT_THROW(cells.build(x, box, 0.6), std::invalid_argument);
  EXPECT_THROW(cells.build(x, box, 0.0), std::invalid_argument);
}

}  // namespace
}  // namespace agglo::dem
