// The two-way coupling on x slabs (dem/coupling.hpp), run by ctest under
// `mpirun --oversubscribe -np P`, P = 1, 2, 3 (label mpi).
// DnsFluidField: every rank also runs the serial solver of the same random field (its modes depend
// on the wavenumbers only, not on the rank count) and its serial DnsFluidField. At every point a
// rank owns (dem/particle_domain.hpp) — random points, points on every slab boundary and at the
// periodic wrap — the rank's field samples and linearises as the serial one to the round-off of the
// distributed transforms; at other ranks' points it refuses.
// Q at event points: the spectral velocity gradient summed over each rank's modes and added across
// the ranks equals the serial sum over the whole spectrum to round-off.
// Back-reaction: every rank spreads the forces of its own points onto its slab; the slabs are the
// serial spread_particle_forces of all the points, up to the order of the additions.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <random>
#include <stdexcept>
#include <vector>

#include "../../flow/mpi/grid_of.hpp"
#include "dem/coupling.hpp"
#include "dem/particle_domain.hpp"
#include "flow/halo.hpp"
#include "flow/initial_conditions.hpp"
#include "flow/navier_stokes.hpp"

namespace agglo::dem {
namespace {

constexpr double kLength = flow::SpectralGrid::length();

std::vector<Vec3> test_points(int n, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-kLength, 2.0 * kLength), inside(0.0, kLength);
  std::vector<Vec3> x;
  for (int p = 0; p < 300; ++p) x.emplace_back(u(rng), u(rng), u(rng));
  const double dx = kLength / n;
  for (int b = 0; b <= n; ++b) {
    x.emplace_back(b * dx, inside(rng), inside(rng));
    x.emplace_back(std::nextafter(b * dx, -1.0), inside(rng), inside(rng));
  }
  for (double edge : {0.0, kLength, std::nextafter(kLength, 0.0), std::nextafter(0.0, -1.0)})
    x.emplace_back(edge, edge, inside(rng));
  return x;
}

double relative(const Vec3& a, const Vec3& b, double scale) { return (a - b).cwiseAbs().maxCoeff() / scale; }

// The same random field on a serial solver and on the solver of every rank.
struct TwoSolvers {
  explicit TwoSolvers(int n)
      : serial(flow::grid_of(n, flow::Ranks::one), flow::SolverParameters{0.01, 0.01}),
        ranks(flow::grid_of(n, flow::Ranks::world), flow::SolverParameters{0.01, 0.01}) {
    flow::set_random_field(serial, {0.1176, 2.0, 9});
    flow::set_random_field(ranks, {0.1176, 2.0, 9});
  }
  flow::NavierStokesSolver serial, ranks;
};

TEST(DnsFluidFieldOnRanks, OwnedPointsSampleAndLineariseAsTheSerialField) {
  const int n = 12;
  TwoSolvers solvers(n);
  flow::NavierStokesSolver& serial = solvers.serial;
  flow::NavierStokesSolver& ranks = solvers.ranks;
  const ParticleDomain domain(ranks.grid().layout(), kLength);
  for (int points : {4, 6}) {
    DnsFluidField whole(n, kLength, points), slab(n, kLength, points);
    whole.update(serial);
    slab.update(ranks);
    double scale = 0.0;
    const auto x = test_points(n, 3);
    for (const Vec3& p : x) scale = std::max(scale, whole.sample(p).velocity.cwiseAbs().maxCoeff());
    double worst = 0.0;
    int owned = 0, refused = 0;
    for (const Vec3& p : x) {
      if (!domain.owns(p)) {
        EXPECT_THROW(slab.sample(p), std::invalid_argument);
        EXPECT_THROW(slab.linearise(p), std::invalid_argument);
        ++refused;
        continue;
      }
      ++owned;
      const FluidSample a = slab.sample(p), b = whole.sample(p);
      worst = std::max({worst, relative(a.velocity, b.velocity, scale), relative(a.vorticity, b.vorticity, scale)});
      const FluidLinearisation la = slab.linearise(p), lb = whole.linearise(p);
      worst = std::max({worst, relative(la.at_origin.velocity, lb.at_origin.velocity, scale),
                        relative(la.at_origin.vorticity, lb.at_origin.vorticity, scale)});
      for (int c = 0; c < 3; ++c) {
        worst = std::max(worst, relative(la.velocity_derivative.col(c), lb.velocity_derivative.col(c), scale));
        worst = std::max(worst, relative(la.vorticity_derivative.col(c), lb.vorticity_derivative.col(c), scale));
      }
    }
    EXPECT_LE(worst, 1e-12) << points << " points, rank " << domain.rank() << " of " << domain.ranks();
    EXPECT_EQ(ranks.grid().layout().sum(owned), static_cast<double>(x.size())) << "every point is one rank's";
    if (domain.ranks() == 1) {
      EXPECT_EQ(refused, 0);
    }
  }
}

TEST(DnsFluidFieldOnRanks, OneRankIsTheSerialFieldBitForBit) {
  // Under mpirun -np 1 the solver is the serial one: no halo, the serial packing.
  const flow::SlabDecomposition layout(12, flow::Ranks::world);
  if (layout.distributed()) GTEST_SKIP() << "one rank only";
  TwoSolvers solvers(12);
  DnsFluidField a(12, kLength, 4), b(12, kLength, 4);
  a.update(solvers.serial);
  b.update(solvers.ranks);
  for (const Vec3& p : test_points(12, 4)) {
    EXPECT_EQ(a.sample(p).velocity, b.sample(p).velocity);
    EXPECT_EQ(a.linearise(p).velocity_derivative, b.linearise(p).velocity_derivative);
  }
}

TEST(SpectralValueOnRanks, PointValuesAndGradientsAreTheSerialSpectralSums) {
  const int n = 12;
  TwoSolvers solvers(n);
  flow::NavierStokesSolver& serial = solvers.serial;
  flow::NavierStokesSolver& ranks = solvers.ranks;
  const auto x = test_points(n, 5);
  const auto want = evaluate_spectral(serial.grid(), serial.velocity_hat(), x);
  const auto got = evaluate_spectral(ranks.grid(), ranks.velocity_hat(), x);
  ASSERT_EQ(got.size(), x.size());
  double scale_u = 0.0, scale_a = 0.0, worst_u = 0.0, worst_a = 0.0;
  for (const auto& w : want) {
    scale_u = std::max(scale_u, w.velocity.cwiseAbs().maxCoeff());
    scale_a = std::max(scale_a, w.velocity_gradient.cwiseAbs().maxCoeff());
  }
  for (std::size_t p = 0; p < x.size(); ++p) {
    worst_u = std::max(worst_u, (got[p].velocity - want[p].velocity).cwiseAbs().maxCoeff() / scale_u);
    worst_a = std::max(worst_a, (got[p].velocity_gradient - want[p].velocity_gradient).cwiseAbs().maxCoeff() / scale_a);
  }
  EXPECT_LE(worst_u, 1e-13);
  EXPECT_LE(worst_a, 1e-13);
  // The sums are added in rank order after an all-gather: every rank holds the same values.
  const flow::SlabDecomposition& d = ranks.grid().layout();
  EXPECT_EQ(d.sum(got[0].velocity.x()), d.ranks() * got[0].velocity.x()) << "every rank holds the same sum";
}

TEST(SpreadOnRanks, OwnedPointForcesGiveTheSerialBackReaction) {
  const double rho = 1.3;
  for (int n : {12, 6}) {
    const flow::SlabDecomposition d(n, flow::Ranks::world);
    const flow::SlabHalo halo(d, 4);
    const ParticleDomain domain(d, kLength);
    const auto x = test_points(n, 7);
    std::mt19937_64 rng(8);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    std::vector<Vec3> force;
    for (std::size_t p = 0; p < x.size(); ++p) force.emplace_back(u(rng), u(rng), u(rng));
    const std::size_t nodes = static_cast<std::size_t>(n) * n * n;
    std::array<std::vector<double>, 3> serial{std::vector<double>(nodes), std::vector<double>(nodes),
                                              std::vector<double>(nodes)};
    spread_particle_forces(x, force, n, kLength, rho, {serial[0].data(), serial[1].data(), serial[2].data()});
    std::vector<Vec3> mine_x, mine_f;
    for (std::size_t p = 0; p < x.size(); ++p) {
      if (!domain.owns(x[p])) continue;
      mine_x.push_back(x[p]);
      mine_f.push_back(force[p]);
    }
    std::array<std::vector<double>, 3> slab{std::vector<double>(d.real_size(), 0.0),
                                            std::vector<double>(d.real_size(), 0.0),
                                            std::vector<double>(d.real_size(), 0.0)};
    spread_particle_forces(mine_x, mine_f, halo, kLength, rho, {slab[0].data(), slab[1].data(), slab[2].data()});
    double worst = 0.0, scale = 0.0;
    for (const auto& c : serial)
      for (double v : c) scale = std::max(scale, std::abs(v));
    for (int i = d.x_start(); i < d.x_start() + d.x_count(); ++i)
      for (int j = 0; j < n; ++j)
        for (int k = 0; k < n; ++k)
          for (int c = 0; c < 3; ++c)
            worst = std::max(worst, std::abs(slab[c][d.real_index(i, j, k)] -
                                             serial[c][(static_cast<std::size_t>(i) * n + j) * n + k]));
    EXPECT_LE(worst, 1e-13 * scale) << "N = " << n << ", rank " << d.rank() << " of " << d.ranks();
    if (d.distributed()) {
      const Vec3 outside(((d.x_start() + d.x_count()) % n + 0.5) * kLength / n, 1.0, 1.0);
      EXPECT_THROW(spread_particle_forces({outside}, {Vec3::UnitX()}, halo, kLength, rho,
                                          {slab[0].data(), slab[1].data(), slab[2].data()}),
                   std::invalid_argument);
    }
  }
}

}  // namespace
}  // namespace agglo::dem
