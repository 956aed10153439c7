// The DEM's domain decomposition (dem/particle_domain.hpp), run by ctest under
// `mpirun --oversubscribe -np P`, P = 1, 2, 3 (label mpi). Every rank draws the same global particle
// set and starts from an arbitrary share of it (by id, not by position), so migrate() has to move
// almost every record. Independent checks: the owned sets partition the particles and agree with the
// flow halo's ownership of the interpolation stencil (flow/halo.hpp); every record arrives intact;
// the ghosts are exactly the particles a brute-force periodic distance over the three images of each
// slab puts within the width; a ghost exchange returns to every rank what the others' copies say.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include "dem/particle_domain.hpp"
#include "flow/halo.hpp"
#include "flow/interpolation.hpp"
#include "flow/mpi_runtime.hpp"
#include "flow/slab_decomposition.hpp"

namespace agglo::dem {
namespace {

constexpr double kLength = 6.283185307179586;

struct TestRecord {
  std::uint64_t id = 0;
  std::array<double, 3> position{};
  std::array<double, 3> velocity{};
  double payload[5] = {};
};

// Random points anywhere (periodic images included), then points exactly on every slab boundary
// plane, and at the periodic wrap; ids are a random permutation so that id order is not x order.
std::vector<TestRecord> everyone(int n, std::size_t random_count, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-kLength, 2.0 * kLength), inside(0.0, kLength);
  std::vector<Vec3> x;
  for (std::size_t p = 0; p < random_count; ++p) x.emplace_back(u(rng), u(rng), u(rng));
  const double dx = kLength / n;
  for (int b = 0; b <= n; ++b) x.emplace_back(b * dx, inside(rng), inside(rng));
  for (double edge : {0.0, -0.0, kLength, std::nextafter(kLength, 0.0), std::nextafter(0.0, -1.0)})
    x.emplace_back(edge, inside(rng), inside(rng));
  std::vector<std::uint64_t> ids(x.size());
  for (std::size_t p = 0; p < ids.size(); ++p) ids[p] = 1000 + 7 * p;
  std::shuffle(ids.begin(), ids.end(), rng);
  std::vector<TestRecord> all(x.size());
  for (std::size_t p = 0; p < x.size(); ++p) {
    all[p].id = ids[p];
    all[p].position = {x[p][0], x[p][1], x[p][2]};
    all[p].velocity = {u(rng), u(rng), u(rng)};
    for (double& v : all[p].payload) v = u(rng);
  }
  return all;
}

// This rank's arbitrary starting share: every P-th record from an offset of the rank.
std::vector<TestRecord> starting_share(const std::vector<TestRecord>& all, const flow::SlabDecomposition& d) {
  std::vector<TestRecord> mine;
  for (std::size_t p = static_cast<std::size_t>(d.rank()); p < all.size(); p += static_cast<std::size_t>(d.ranks()))
    mine.push_back(all[p]);
  return mine;
}

bool same_bits(const TestRecord& a, const TestRecord& b) { return std::memcmp(&a, &b, sizeof(TestRecord)) == 0; }

// Periodic distance from x to [lower, upper): the least over the images x − L, x, x + L.
double brute_distance(double x, double lower, double upper) {
  double best = std::numeric_limits<double>::infinity();
  for (int image = -3; image <= 3; ++image) {
    const double xi = x + image * kLength;
    const double d = xi < lower ? lower - xi : (xi >= upper ? xi - upper : 0.0);
    best = std::min(best, d);
  }
  return best;
}

std::vector<std::uint64_t> ids_of(const std::vector<TestRecord>& records) {
  std::vector<std::uint64_t> ids;
  for (const auto& r : records) ids.push_back(r.id);
  return ids;
}

// Every rank's ids, in rank order.
std::vector<std::uint64_t> gathered_ids(const flow::SlabDecomposition& d, const std::vector<TestRecord>& records) {
  const std::vector<std::uint64_t> mine = ids_of(records);
  std::vector<std::byte> bytes(mine.size() * sizeof(std::uint64_t));
  if (!bytes.empty()) std::memcpy(bytes.data(), mine.data(), bytes.size());
  const std::vector<std::byte> all = d.all_gather_bytes(bytes);
  std::vector<std::uint64_t> ids(all.size() / sizeof(std::uint64_t));
  if (!ids.empty()) std::memcpy(ids.data(), all.data(), all.size());
  return ids;
}

TEST(ParticleDomainOnRanks, MigrationPartitionsTheParticlesByTheHalosOwnership) {
  for (int n : {12, 6}) {
    const flow::SlabDecomposition d(n, flow::Ranks::world);
    const ParticleDomain domain(d, kLength);
    const flow::SlabHalo halo(d, 4);
    const flow::PeriodicInterpolator interpolator(n, kLength, 4);
    const auto all = everyone(n, 400, 11);
    const auto owned = domain.migrate(starting_share(all, d));

    // This rank's records are exactly those whose stencil the halo calls this rank's, intact.
    std::vector<TestRecord> expected;
    for (const auto& r : all)
      if (halo.owns(interpolator.stencil(Vec3(r.position[0], r.position[1], r.position[2])))) expected.push_back(r);
    std::sort(expected.begin(), expected.end(), [](const auto& a, const auto& b) { return a.id < b.id; });
    ASSERT_EQ(owned.size(), expected.size()) << "rank " << d.rank() << " of " << d.ranks() << ", N = " << n;
    for (std::size_t p = 0; p < owned.size(); ++p) EXPECT_TRUE(same_bits(owned[p], expected[p])) << owned[p].id;
    for (const auto& r : owned) EXPECT_TRUE(domain.owns(r.position[0]));

    // Together the ranks hold every particle once.
    std::vector<std::uint64_t> ids = gathered_ids(d, owned);
    std::sort(ids.begin(), ids.end());
    std::vector<std::uint64_t> want = ids_of(all);
    std::sort(want.begin(), want.end());
    EXPECT_EQ(ids, want);

    // Migrating again moves nothing.
    const auto again = domain.migrate(owned);
    ASSERT_EQ(again.size(), owned.size());
    for (std::size_t p = 0; p < owned.size(); ++p) EXPECT_TRUE(same_bits(again[p], owned[p]));
  }
}

TEST(ParticleDomainOnRanks, GhostsAreTheOtherRanksParticlesWithinTheWidth) {
  // N = 6 on 3 ranks: slabs of 2π/3; widths below, near and above a slab (further ranks), half the
  // box and more (everyone everywhere).
  for (int n : {12, 6}) {
    const flow::SlabDecomposition d(n, flow::Ranks::world);
    const ParticleDomain domain(d, kLength);
    const auto all = everyone(n, 300, 23);
    const auto owned = domain.migrate(starting_share(all, d));
    const double lower = d.x_start() * kLength / n, upper = (d.x_start() + d.x_count()) * kLength / n;
    for (double width : {0.0, 0.05, 0.3, 1.9, 2.5, 3.2, 7.0}) {
      const auto ghosts = domain.ghosts(owned, width);
      std::vector<std::uint64_t> expected;
      for (const auto& r : all)
        if (!domain.owns(r.position[0]) && brute_distance(r.position[0], lower, upper) <= width) expected.push_back(r.id);
      std::sort(expected.begin(), expected.end());
      EXPECT_EQ(ids_of(ghosts), expected) << "rank " << d.rank() << " of " << d.ranks() << ", N = " << n
                                          << ", width " << width;
      if (d.ranks() == 1) {
        EXPECT_TRUE(ghosts.empty());
      }
      // A ghost is the owner's record, bit for bit.
      for (const auto& g : ghosts) {
        const auto it = std::find_if(all.begin(), all.end(), [&](const TestRecord& r) { return r.id == g.id; });
        ASSERT_NE(it, all.end());
        EXPECT_TRUE(same_bits(g, *it));
      }
    }
  }
}

TEST(ParticleDomainOnRanks, GhostRanksAreTheRanksWithinTheWidthOnce) {
  const int n = 6;
  const flow::SlabDecomposition d(n, flow::Ranks::world);
  const ParticleDomain domain(d, kLength);
  const double slab = kLength / d.ranks();
  std::vector<int> to;
  for (const auto& r : everyone(n, 200, 5)) {
    for (double width : {0.1, 1.0, 2.2, 3.0}) {
      domain.ghost_ranks(r.position[0], width, to);
      std::vector<int> expected;
      for (int q = 0; q < d.ranks(); ++q) {
        if (q == domain.owner_of(r.position[0])) continue;
        if (brute_distance(r.position[0], q * slab, (q + 1) * slab) <= width) expected.push_back(q);
      }
      EXPECT_EQ(to, expected) << "x = " << r.position[0] << ", width " << width;
    }
  }
  EXPECT_THROW(domain.ghost_ranks(Vec3::Zero(), -1.0, to), std::invalid_argument);
  EXPECT_THROW(domain.ghost_ranks(Vec3::Zero(), std::nan(""), to), std::invalid_argument);
}

TEST(ParticleDomainOnRanks, GhostsOfRecordsThisRankDoesNotOwnAreRefused) {
  const flow::SlabDecomposition d(6, flow::Ranks::world);
  const ParticleDomain domain(d, kLength);
  std::vector<TestRecord> foreign;
  if (d.ranks() > 1) {
    TestRecord r;
    r.id = 1;
    r.position = {(((d.rank() + 1) % d.ranks()) + 0.5) * kLength / d.ranks(), 1.0, 1.0};
    foreign.push_back(r);
    EXPECT_THROW(domain.ghosts(foreign, 0.1), std::logic_error);
  }
  // Every rank refused locally before any exchange; one valid exchange keeps the ranks in step.
  EXPECT_TRUE(domain.ghosts(std::vector<TestRecord>{}, 0.1).empty());
}

TEST(ParticleDomainOnRanks, ExchangeDeliversEachMessageToItsRank) {
  const flow::SlabDecomposition d(6, flow::Ranks::world);
  std::vector<std::vector<std::byte>> out(static_cast<std::size_t>(d.ranks()));
  for (int r = 0; r < d.ranks(); ++r)
    for (int k = 0; k < 3 * r + d.rank(); ++k) out[r].push_back(static_cast<std::byte>(16 * d.rank() + r));
  const auto in = d.exchange(out);
  ASSERT_EQ(in.size(), static_cast<std::size_t>(d.ranks()));
  for (int r = 0; r < d.ranks(); ++r) {
    ASSERT_EQ(in[r].size(), static_cast<std::size_t>(3 * d.rank() + r)) << "from rank " << r;
    for (std::byte b : in[r]) EXPECT_EQ(b, static_cast<std::byte>(16 * r + d.rank()));
  }
  EXPECT_THROW(d.exchange(std::vector<std::vector<std::byte>>(static_cast<std::size_t>(d.ranks()) + 1)),
               std::invalid_argument);
}

}  // namespace
}  // namespace agglo::dem
