#pragma once
// Periodic tensor-product Lagrange interpolation of grid fields at arbitrary points, for sampling
// u, ω and ∇u at particle positions.
//   points = 4: cubic Lagrange through the 4 nodes around x in each direction (64-node stencil),
//               error O(Δx⁴);
//   points = 6: quintic Lagrange, 216-node stencil, error O(Δx⁶).
// Node (i, j, k) sits at (i, j, k)·Δx; positions may lie anywhere (periodic images are folded in).
// The weights of one point are computed once and applied to any number of fields, so sampling 15
// components at a particle costs one weight evaluation.
// spread() is the transpose of apply(): it adds w·value to every node of a stencil, so that
// Σ_nodes f·spread(v) = v·apply(f) for any field f. It takes any tensor-product stencil of points()
// nodes per direction with the node layout of stencil() (the two-way delta of dem/coupling.hpp is
// one, with the cell counts 1, 2, 2, 1 as weights).
// A Stencil's x indices may be rewritten to the local planes of a halo array (flow/halo.hpp): both
// functions only need rows of N values and planes of N² rows.
#include <Eigen/Core>

#include <array>
#include <cmath>
#include <cstddef>
#include <vector>

namespace agglo::flow {

// Lagrange weights of the `points` nodes i0, i0+1, …, i0+points−1 around s (in units of Δx, with
// i0 = floor(s) − points/2 + 1 ≤ s): w_m = Π_{l≠m} (s − (i0+l)) / (m − l). Pure function.
void lagrange_weights(double s_minus_i0, int points, double* weights);

// A coordinate in grid units folded into [0, N) and the cell that holds it: s = x·N/L − ⌊x/L⌋·N,
// cell = ⌊s⌋ ∈ [0, N). The one rule for which cell holds a point: the interpolation stencil's base,
// the two-way delta's centre (dem/coupling.hpp) and the rank that owns a particle
// (dem/particle_domain.hpp) all use it, so they agree on every point, slab boundaries included.
struct GridCoordinate {
  double s = 0.0;  // [0, N)
  int cell = 0;    // ⌊s⌋
};
inline GridCoordinate grid_coordinate(double x, int n, double length) {
  double s = x * (n / length);
  if (s < 0.0 || s >= n) {
    // Fold into [0, N) first so floor() works on a small number and the weights do not lose bits.
    s -= std::floor(s / n) * n;
    if (s >= n) s -= n;
  }
  return GridCoordinate{s, static_cast<int>(s)};  // s >= 0: truncation is floor
}

class PeriodicInterpolator {
 public:
  // throws std::invalid_argument unless n >= points and points is 4 or 6
  PeriodicInterpolator(int n, double length, int points = 4);

  struct Stencil {
    std::array<std::array<int, 6>, 3> index{};      // node indices (already wrapped) per direction
    std::array<std::array<double, 6>, 3> weight{};  // Lagrange weights per direction
  };
  Stencil stencil(const Eigen::Vector3d& x) const;
  // Σ_stencil w·f for a field in the layout (i·N + j)·N + k.
  double apply(const Stencil& s, const double* field) const;
  // The same for several fields at once (one pass over the stencil).
  void apply(const Stencil& s, const double* const* fields, int count, double* out) const;
  // fields[c][node] += w(node)·values[c] for every stencil node, nodes in the order apply() visits.
  void spread(const Stencil& s, const double* values, int count, double* const* fields) const;

  int points() const { return points_; }
  int n() const { return n_; }

 private:
  int n_;
  double length_;
  int points_;
};

}  // namespace agglo::flow
