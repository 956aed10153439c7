// Union-find agglomerates, sizes and periodic-aware gyration radii.
#include <gtest/gtest.h>

#include <cmath>

#include "dem/agglomerate.hpp"

namespace agglo::dem {
namespace {

TEST(UnionFind, SizesOfScriptedComponents) {
  UnionFind uf(8);
  EXPECT_TRUE(uf.unite(0, 1));
  EXPECT_TRUE(uf.unite(2, 3));
  EXPECT_TRUE(uf.unite(1, 3));
  EXPECT_FALSE(uf.unite(0, 2));  // already joined
  EXPECT_TRUE(uf.unite(5, 6));
  EXPECT_EQ(uf.size_of(3), 4u);
  EXPECT_EQ(uf.size_of(6), 2u);
  EXPECT_EQ(uf.size_of(4), 1u);
  EXPECT_EQ(uf.find(0), uf.find(2));
  EXPECT_NE(uf.find(0), uf.find(5));
}

TEST(Agglomerates, LabelsSizesAndDistribution) {
  const PeriodicBox box(1.0);
  Particles p;
  for (int i = 0; i < 7; ++i) p.add(Vec3(0.1 * i, 0.5, 0.5), Vec3::Zero(), Vec3::Zero(), 0.01, 50);
  const std::vector<NeighborPair> bonds = {{0, 1}, {1, 2}, {4, 5}};
  const Agglomerates a = find_agglomerates(p, box, bonds);
  ASSERT_EQ(a.count(), 4u);  // {0,1,2}, {3}, {4,5}, {6}
  EXPECT_EQ(a.label[0], 0u);
  EXPECT_EQ(a.label[2], 0u);
  EXPECT_EQ(a.label[3], 1u);
  EXPECT_EQ(a.label[5], 2u);
  EXPECT_EQ(a.size[0], 3u);
  EXPECT_EQ(a.size[2], 2u);
  const auto n = a.size_distribution();
  EXPECT_EQ(n.at(1), 2u);
  EXPECT_EQ(n.at(2), 1u);
  EXPECT_EQ(n.at(3), 1u);
  EXPECT_THROW(find_agglomerates(p, box, {{0, 9}}), std::invalid_argument);
}

TEST(Agglomerates, GyrationRadiusAcrossThePeriodicBoundary) {
  const PeriodicBox box(1.0);
  const double r = 0.01;
  Particles p;
  // A straight triplet straddling x = 0: centres at -2r, 0, +2r (wrapped).
  p.add(box.wrap(Vec3(-2 * r, 0.5, 0.5)), Vec3::Zero(), Vec3::Zero(), r, 50);
  p.add(Vec3(0.0, 0.5, 0.5), Vec3::Zero(), Vec3::Zero(), r, 50);
  p.add(Vec3(2 * r, 0.5, 0.5), Vec3::Zero(), Vec3::Zero(), r, 50);
  p.add(Vec3(0.5, 0.5, 0.5), Vec3::Zero(), Vec3::Zero(), r, 50);
  const Agglomerates a = find_agglomerates(p, box, {{0, 1}, {1, 2}});
  ASSERT_EQ(a.count(), 2u);
  EXPECT_NEAR(a.gyration_radius[0], std::sqrt(8.0 / 3.0) * r, 1e-14);  // sqrt((4 + 0 + 4) r^2 / 3)
  EXPECT_NEAR(a.solid_gyration_radius[0], std::sqrt(8.0 / 3.0 + 0.6) * r, 1e-14);
  EXPECT_NEAR(box.separation(a.centre_of_mass[0], Vec3(0, 0.5, 0.5)).norm(), 0.0, 1e-12);
  EXPECT_NEAR(a.gyration_radius[1], 0.0, 1e-15);
  EXPECT_NEAR(a.solid_gyration_radius[1], std::sqrt(0.6) * r, 1e-15);
}

}  // namespace
}  // namespace agglo::dem
