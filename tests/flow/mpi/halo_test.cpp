// The coupling operators on a distributed grid (flow/halo.hpp), run by ctest under
// `mpirun --oversubscribe -np P`, P = 1, 2, 3 (label mpi). Every rank holds the whole field and the
// whole point set and computes the serial reference in-process: NavierStokesSolver::sample() on one
// rank for the interpolation, dem::spread_particle_forces (the back-reaction of agglo dnsdem) for
// the spreading. The distributed operators see only the rank's slab, its halo and its own points.
// Independent checks: every point belongs to exactly one rank; the spread force sums to the total
// point force; spreading is the transpose of interpolation (Σ_p F_p·If(x_p) = Σ_nodes f·SF).
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "dem/coupling.hpp"
#include "flow/halo.hpp"
#include "flow/initial_conditions.hpp"
#include "flow/interpolation.hpp"
#include "flow/mpi_runtime.hpp"
#include "flow/navier_stokes.hpp"
#include "grid_of.hpp"

namespace agglo::flow {
namespace {

constexpr double kLength = SpectralGrid::length();

// Random points anywhere (periodic images included), then points exactly on every slab boundary
// plane x = b·Δx, on the periodic wrap (0, 2π, just below 0 and just below 2π) and on the y and z
// boundaries.
std::vector<Eigen::Vector3d> test_points(int n, int random_count, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-kLength, 2.0 * kLength);
  std::vector<Eigen::Vector3d> x;
  for (int p = 0; p < random_count; ++p) x.emplace_back(u(rng), u(rng), u(rng));
  std::uniform_real_distribution<double> inside(0.0, kLength);
  const double dx = kLength / n;
  for (int b = 0; b <= n; ++b) x.emplace_back(b * dx, inside(rng), inside(rng));
  for (double edge : {0.0, -0.0, kLength, std::nextafter(kLength, 0.0), std::nextafter(0.0, -1.0), -kLength}) {
    x.emplace_back(edge, inside(rng), inside(rng));
    x.emplace_back(edge, edge, edge);
    x.emplace_back(inside(rng), edge, 0.5 * dx);
  }
  return x;
}

std::vector<double> random_field(int n, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<double> f(static_cast<std::size_t>(n) * n * n);
  for (double& v : f) v = u(rng);
  return f;
}

// This rank's slab (layout real_index(), padded rows on several ranks) of a whole field.
std::vector<double> slab_of(const SlabDecomposition& d, const double* whole) {
  std::vector<double> slab(d.real_size(), 0.0);
  const int n = d.n();
  for (int i = d.x_start(); i < d.x_start() + d.x_count(); ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k) slab[d.real_index(i, j, k)] = whole[(static_cast<std::size_t>(i) * n + j) * n + k];
  return slab;
}

// f(i, j, k, slab index) for every grid point of this rank.
template <class F>
void for_each_owned_node(const SlabDecomposition& d, F&& f) {
  for (int i = d.x_start(); i < d.x_start() + d.x_count(); ++i)
    for (int j = 0; j < d.n(); ++j)
      for (int k = 0; k < d.n(); ++k) f(i, j, k, d.real_index(i, j, k));
}

double whole_at(const std::vector<double>& whole, int n, int i, int j, int k) {
  return whole[(static_cast<std::size_t>(i) * n + j) * n + k];
}

// ---- interpolation ---------------------------------------------------------------------------

TEST(HaloOnRanks, InterpolationAtOwnedPointsIsTheSerialSampleBitForBit) {
  const int n = 12;
  NavierStokesSolver serial(grid_of(n, Ranks::one), SolverParameters{0.01, 0.01});
  set_random_field(serial, {0.1176, 2.0, 5});
  serial.update_physical_fields();
  serial.update_velocity_gradient();
  std::vector<const double*> whole;
  for (int c = 0; c < 3; ++c) whole.push_back(serial.velocity(c).data());
  for (int c = 0; c < 3; ++c) whole.push_back(serial.vorticity(c).data());
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) whole.push_back(serial.velocity_gradient(a, b).data());
  const auto x = test_points(n, 400, 11);
  const SlabDecomposition d(n, Ranks::world);
  for (int points : {4, 6}) {
    std::vector<FlowSample> expected;
    serial.sample(x, expected, true, points);
    const SlabHalo halo(d, points);
    std::vector<std::vector<double>> fields;
    for (const double* w : whole) {
      fields.push_back(halo.make());
      halo.fill(slab_of(d, w).data(), fields.back().data());
    }
    std::vector<const double*> pointers;
    for (const auto& f : fields) pointers.push_back(f.data());
    const PeriodicInterpolator interpolator(n, kLength, points);
    int owned = 0;
    int mismatches = 0;
    std::array<double, 15> v{};
    for (std::size_t p = 0; p < x.size(); ++p) {
      const auto st = interpolator.stencil(x[p]);
      if (!halo.owns(st)) continue;
      ++owned;
      interpolator.apply(halo.localise(st), pointers.data(), 15, v.data());
      const FlowSample& e = expected[p];
      for (int c = 0; c < 3; ++c) {
        mismatches += v[c] != e.velocity[c];
        mismatches += v[3 + c] != e.vorticity[c];
        for (int b = 0; b < 3; ++b) mismatches += v[6 + 3 * c + b] != e.velocity_gradient(c, b);
      }
    }
    EXPECT_EQ(mismatches, 0) << points << " points on " << d.ranks() << " ranks";
    EXPECT_EQ(d.sum(owned), static_cast<double>(x.size())) << "every point is exactly one rank's";
  }
}

TEST(HaloOnRanks, InterpolationOfTheDistributedSolversFieldsFollowsTheSerialSample) {
  // The solver's own slabs (padded FFTW-MPI rows): they differ from the serial fields by the
  // round-off of the distributed transforms only.
  const int n = 12;
  const SolverParameters parameters{0.01, 0.01};
  NavierStokesSolver serial(grid_of(n, Ranks::one), parameters);
  NavierStokesSolver ranks(grid_of(n, Ranks::world), parameters);
  set_random_field(serial, {0.1176, 2.0, 9});
  set_random_field(ranks, {0.1176, 2.0, 9});
  ranks.update_physical_fields();
  const auto x = test_points(n, 200, 12);
  std::vector<FlowSample> expected;
  serial.sample(x, expected, false, 4);
  const SlabHalo halo(ranks.grid().layout(), 4);
  std::array<std::vector<double>, 3> u;
  for (int c = 0; c < 3; ++c) {
    u[c] = halo.make();
    halo.fill(ranks.velocity(c).data(), u[c].data());
  }
  const std::array<const double*, 3> pointers{u[0].data(), u[1].data(), u[2].data()};
  const PeriodicInterpolator interpolator(n, kLength, 4);
  double scale = 0.0, worst = 0.0;
  for (const auto& e : expected) scale = std::max(scale, e.velocity.cwiseAbs().maxCoeff());
  for (std::size_t p = 0; p < x.size(); ++p) {
    const auto st = interpolator.stencil(x[p]);
    if (!halo.owns(st)) continue;
    std::array<double, 3> v{};
    interpolator.apply(halo.localise(st), pointers.data(), 3, v.data());
    for (int c = 0; c < 3; ++c) worst = std::max(worst, std::abs(v[c] - expected[p].velocity[c]) / scale);
  }
  EXPECT_LE(ranks.grid().layout().max(worst), 1e-12);
}

TEST(HaloOnRanks, SlabsThinnerThanTheHaloTakePlanesFromFurtherRanks) {
  // N = 6: on 3 ranks a slab is 2 planes and the quintic stencil needs 3 above it (one from the
  // rank two above, and the halo of 7 planes wraps onto the rank's own); on 1 rank every ghost is
  // an image of its own planes.
  const int n = 6;
  const auto whole = random_field(n, 21);
  const auto x = test_points(n, 300, 22);
  const SlabDecomposition d(n, Ranks::world);
  for (int points : {4, 6}) {
    const SlabHalo halo(d, points);
    auto field = halo.make();
    halo.fill(slab_of(d, whole.data()).data(), field.data());
    // Every halo plane is the periodic image of its global plane.
    int wrong = 0;
    for (int i = d.x_start() - halo.below(); i < d.x_start() + d.x_count() + halo.above(); ++i)
      for (int j = 0; j < n; ++j)
        for (int k = 0; k < n; ++k) wrong += field[halo.index(i, j, k)] != whole_at(whole, n, (i + n) % n, j, k);
    EXPECT_EQ(wrong, 0) << points << " points";
    const PeriodicInterpolator interpolator(n, kLength, points);
    int owned = 0, mismatches = 0;
    for (const auto& p : x) {
      const auto st = interpolator.stencil(p);
      if (!halo.owns(st)) continue;
      ++owned;
      mismatches += interpolator.apply(halo.localise(st), field.data()) != interpolator.apply(st, whole.data());
    }
    EXPECT_EQ(mismatches, 0) << points << " points on " << d.ranks() << " ranks";
    EXPECT_EQ(d.sum(owned), static_cast<double>(x.size()));
  }
}

TEST(HaloOnRanks, LocalisingAnotherRanksPointIsRefused) {
  const SlabDecomposition d(12, Ranks::world);
  const SlabHalo halo(d, 4);
  const PeriodicInterpolator interpolator(12, kLength, 4);
  const double dx = kLength / 12;
  const int outside = (d.x_start() + d.x_count()) % 12;  // the next rank's first cell
  const auto st = interpolator.stencil(Eigen::Vector3d((outside + 0.5) * dx, 1.0, 1.0));
  EXPECT_EQ(halo.owns(st), d.ranks() == 1);
  if (d.ranks() > 1) {
    EXPECT_THROW(halo.localise(st), std::invalid_argument);
  }
  EXPECT_THROW(SlabHalo(d, 5), std::invalid_argument);
}

// ---- spreading (the transpose) ---------------------------------------------------------------

// dem's two-way delta (dem/coupling.hpp) as a tensor stencil: weights are the cell counts.
PeriodicInterpolator::Stencil delta_stencil(const Eigen::Vector3d& x, int n) {
  const dem::TwoWayStencil s = dem::delta_twoway_stencil(x, n, kLength);
  PeriodicInterpolator::Stencil st;
  for (int d = 0; d < 3; ++d)
    for (int m = 0; m < 4; ++m) {
      st.index[d][m] = s.node[d][m];
      st.weight[d][m] = s.count[d][m];
    }
  return st;
}

struct Spread {
  std::array<std::vector<double>, 3> slab;  // this rank's slab of f_P
  int owned = 0;
};

// f_P = −(1/(ρ dx³)) Σ F_n δ_h(x − X_n) of this rank's points, onto the slab (the same factor as
// dem::spread_particle_forces), through the halo.
Spread spread_on_ranks(const SlabDecomposition& d, const std::vector<Eigen::Vector3d>& x,
                       const std::vector<Eigen::Vector3d>& force, double rho) {
  const int n = d.n();
  const SlabHalo halo(d, 4);
  const PeriodicInterpolator spreader(n, kLength, 4);
  const double dx = kLength / n;
  const double per_node = 1.0 / (rho * dx * dx * dx * dem::kTwoWayNormaliser);
  std::array<std::vector<double>, 3> ghosts{halo.make(), halo.make(), halo.make()};
  const std::array<double*, 3> pointers{ghosts[0].data(), ghosts[1].data(), ghosts[2].data()};
  Spread out;
  for (std::size_t p = 0; p < x.size(); ++p) {
    const auto st = delta_stencil(x[p], n);
    if (!halo.owns(st)) continue;
    ++out.owned;
    const Eigen::Vector3d g = -per_node * force[p];
    spreader.spread(halo.localise(st), g.data(), 3, pointers.data());
  }
  for (int c = 0; c < 3; ++c) {
    out.slab[c].assign(d.real_size(), 0.0);
    halo.accumulate(ghosts[c].data(), out.slab[c].data());
  }
  return out;
}

std::vector<Eigen::Vector3d> random_forces(std::size_t count, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Eigen::Vector3d> f;
  for (std::size_t p = 0; p < count; ++p) f.emplace_back(u(rng), u(rng), u(rng));
  return f;
}

TEST(HaloOnRanks, SpreadingOwnedPointForcesGivesTheSerialBackReaction) {
  const double rho = 1.3;
  for (int n : {12, 6}) {
    const SlabDecomposition d(n, Ranks::world);
    const auto x = test_points(n, 500, 31);
    const auto force = random_forces(x.size(), 32);
    std::vector<Eigen::Vector3d> magnitude;
    for (const auto& f : force) magnitude.push_back(f.cwiseAbs());
    const std::size_t size = static_cast<std::size_t>(n) * n * n;
    std::array<std::vector<double>, 3> serial{std::vector<double>(size), std::vector<double>(size),
                                              std::vector<double>(size)};
    std::array<std::vector<double>, 3> bound = serial;  // Σ |contribution| per node
    dem::spread_particle_forces(x, force, n, kLength, rho, {serial[0].data(), serial[1].data(), serial[2].data()});
    dem::spread_particle_forces(x, magnitude, n, kLength, rho, {bound[0].data(), bound[1].data(), bound[2].data()});
    const Spread ranks = spread_on_ranks(d, x, force, rho);
    EXPECT_EQ(d.sum(ranks.owned), static_cast<double>(x.size()));
    double worst = 0.0;  // |ranks − serial| / Σ|contributions|, the round-off of a reordered sum
    int exact = 0, nodes = 0;
    for_each_owned_node(d, [&](int i, int j, int k, std::size_t at) {
      for (int c = 0; c < 3; ++c) {
        const double s = whole_at(serial[c], n, i, j, k);
        const double b = std::abs(whole_at(bound[c], n, i, j, k));
        const double r = ranks.slab[c][at];
        ++nodes;
        exact += r == s;
        if (b > 0.0) worst = std::max(worst, std::abs(r - s) / b);
        else worst = std::max(worst, std::abs(r));  // no contribution: exactly zero
      }
    });
    worst = d.max(worst);
    EXPECT_LE(worst, 1e-14) << "N = " << n << " on " << d.ranks() << " ranks";
    const double exact_all = d.sum(exact), nodes_all = d.sum(nodes);  // collectives: every rank
    if (d.root())
      std::printf("N = %d on %d ranks: %.0f of %.0f node values bit-identical, worst %.3g of sum |contributions|\n", n,
                  d.ranks(), exact_all, nodes_all, worst);
  }
}

TEST(HaloOnRanks, SpreadForceSumsToTheTotalPointForce) {
  // Conservation, independent of the serial spreader: Σ_nodes f_P ρ dx³ = −Σ_n F_n.
  const double rho = 0.7;
  for (int n : {12, 6}) {
    const SlabDecomposition d(n, Ranks::world);
    const auto x = test_points(n, 300, 41);
    const auto force = random_forces(x.size(), 42);
    const Spread ranks = spread_on_ranks(d, x, force, rho);
    const double dx = kLength / n;
    Eigen::Vector3d total = Eigen::Vector3d::Zero(), scale = Eigen::Vector3d::Zero();
    for (std::size_t p = 0; p < force.size(); ++p) {
      total += force[p];
      scale += force[p].cwiseAbs();
    }
    for (int c = 0; c < 3; ++c) {
      double local = 0.0;
      for_each_owned_node(d, [&](int, int, int, std::size_t at) { local += ranks.slab[c][at]; });
      const double grid = d.sum(local) * rho * dx * dx * dx;
      EXPECT_LE(std::abs(grid + total[c]), 1e-13 * scale[c]) << "component " << c << ", N = " << n;
    }
  }
}

TEST(HaloOnRanks, SpreadingIsTheTransposeOfInterpolation) {
  // Σ_p F_p·(I f)(x_p) = Σ_nodes f·(S F) with the Lagrange weights of both stencil sizes, on slabs
  // thinner than the halo (N = 6 on 3 ranks) and not: every ghost plane reaches its owner.
  for (int n : {12, 6}) {
    const SlabDecomposition d(n, Ranks::world);
    const auto whole = random_field(n, 51);
    const auto x = test_points(n, 200, 52);
    const auto force = random_forces(x.size(), 53);
    for (int points : {4, 6}) {
      const SlabHalo halo(d, points);
      const PeriodicInterpolator interpolator(n, kLength, points);
      auto field = halo.make();
      halo.fill(slab_of(d, whole.data()).data(), field.data());
      auto spread = halo.make();
      double* spread_pointer = spread.data();
      double points_side = 0.0, scale = 0.0;
      for (std::size_t p = 0; p < x.size(); ++p) {
        const auto st = interpolator.stencil(x[p]);
        if (!halo.owns(st)) continue;
        const auto local = halo.localise(st);
        const double value = interpolator.apply(local, field.data());
        points_side += force[p].x() * value;
        scale += std::abs(force[p].x() * value);
        interpolator.spread(local, &force[p].x(), 1, &spread_pointer);
      }
      std::vector<double> slab(d.real_size(), 0.0);
      halo.accumulate(spread.data(), slab.data());
      double grid_side = 0.0;
      for_each_owned_node(d, [&](int i, int j, int k, std::size_t at) {
        grid_side += whole_at(whole, n, i, j, k) * slab[at];
      });
      EXPECT_LE(std::abs(d.sum(grid_side) - d.sum(points_side)), 1e-12 * d.sum(scale))
          << points << " points, N = " << n << " on " << d.ranks() << " ranks";
    }
  }
}

}  // namespace
}  // namespace agglo::flow
