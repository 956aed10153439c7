// dem::ParticleDomain on one rank (dem/particle_domain.hpp): the owner of every point is rank 0,
// nothing is a ghost, the exchanges only sort by id, and bad widths and box lengths are refused.
// The exchanges between ranks are tested under mpirun (tests/dem/mpi/particle_domain_test.cpp).
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <vector>

#include "dem/particle_domain.hpp"

namespace agglo::dem {
namespace {

struct Record {
  std::uint64_t id = 0;
  std::array<double, 3> position{};
};

TEST(ParticleDomain, OneRankOwnsEverythingAndHasNoGhosts) {
  const flow::SlabDecomposition layout(8, flow::Ranks::one);
  const ParticleDomain domain(layout, 2.0);
  std::vector<Record> records{{5, {1.9, 0, 0}}, {2, {-0.5, 3, 1}}, {9, {0, 0, 0}}, {1, {4.2, 1, 1}}};
  for (const auto& r : records) EXPECT_EQ(domain.owner_of(r.position[0]), 0);
  const auto owned = domain.migrate(records);
  ASSERT_EQ(owned.size(), 4u);
  EXPECT_EQ(owned[0].id, 1u);
  EXPECT_EQ(owned[3].id, 9u);
  EXPECT_EQ(owned[1].position, (std::array<double, 3>{-0.5, 3, 1}));  // records travel as they are, unwrapped
  EXPECT_TRUE(domain.ghosts(owned, 0.7).empty());
  EXPECT_TRUE(domain.ghosts(owned, 100.0).empty());
}

TEST(ParticleDomain, DistanceToTheSlabIsPeriodic) {
  const flow::SlabDecomposition layout(8, flow::Ranks::one);
  const ParticleDomain domain(layout, 2.0);
  EXPECT_EQ(domain.distance_to_slab(1.3, 0), 0.0);
  EXPECT_EQ(domain.distance_to_slab(-0.7, 0), 0.0);
}

TEST(ParticleDomain, RefusesBadWidthsAndBoxes) {
  const flow::SlabDecomposition layout(8, flow::Ranks::one);
  const ParticleDomain domain(layout, 2.0);
  std::vector<int> to;
  EXPECT_THROW(domain.ghost_ranks(Vec3::Zero(), -0.1, to), std::invalid_argument);
  EXPECT_THROW(domain.ghosts(std::vector<Record>{}, std::nan("")), std::invalid_argument);
  EXPECT_THROW(domain.ghosts(std::vector<Record>{}, INFINITY), std::invalid_argument);
  EXPECT_THROW(ParticleDomain(layout, 0.0), std::invalid_argument);
  EXPECT_THROW(ParticleDomain(layout, -1.0), std::invalid_argument);
}

}  // namespace
}  // namespace agglo::dem
