#include "flow/interpolation.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace agglo::flow {

void lagrange_weights(double t, int points, double* weights) {
  // t = s − i0: the nodes sit at 0, 1, …, points−1.
  for (int m = 0; m < points; ++m) {
    double w = 1.0;
    for (int l = 0; l < points; ++l) {
      if (l == m) continue;
      w *= (t - l) / static_cast<double>(m - l);
    }
    weights[m] = w;
  }
}

PeriodicInterpolator::PeriodicInterpolator(int n, double length, int points)
    : n_(n), length_(length), points_(points) {
  if (points != 4 && points != 6) {
    std::ostringstream m;
    m << "interpolation points = " << points << " is not allowed: 4 (cubic) or 6 (quintic) per direction";
    throw std::invalid_argument(m.str());
  }
  if (n < points) {
    std::ostringstream m;
    m << "interpolation grid N = " << n << " is not allowed: at least " << points << " points";
    throw std::invalid_argument(m.str());
  }
  if (!(length > 0.0)) throw std::invalid_argument("interpolation box length must be > 0");
}

PeriodicInterpolator::Stencil PeriodicInterpolator::stencil(const Eigen::Vector3d& x) const {
  Stencil st;
  for (int d = 0; d < 3; ++d) {
    const GridCoordinate g = grid_coordinate(x[d], n_, length_);
    const int i0 = g.cell - points_ / 2 + 1;
    lagrange_weights(g.s - i0, points_, st.weight[d].data());
    for (int m = 0; m < points_; ++m) {
      int i = i0 + m;
      i %= n_;
      if (i < 0) i += n_;
      st.index[d][m] = i;
    }
  }
  return st;
}

double PeriodicInterpolator::apply(const Stencil& s, const double* field) const {
  double out = 0.0;
  apply(s, &field, 1, &out);
  return out;
}

namespace {
// Calls visit(w, idx) for every node of the tensor stencil `s` (points^3 nodes of an n^3 row-major
// grid) with its weight w = w_x w_y w_z and flat index: the one loop that interpolation and its
// transpose, spreading, share (so both visit the nodes in the same order).
template <class Visit>
void for_each_node(const PeriodicInterpolator::Stencil& s, int points, int n_int, Visit&& visit) {
  const std::size_t n = static_cast<std::size_t>(n_int);
  for (int a = 0; a < points; ++a) {
    const std::size_t ia = static_cast<std::size_t>(s.index[0][a]) * n;
    const double wa = s.weight[0][a];
    for (int b = 0; b < points; ++b) {
      const std::size_t row = (ia + static_cast<std::size_t>(s.index[1][b])) * n;
      const double wab = wa * s.weight[1][b];
      for (int g = 0; g < points; ++g) visit(wab * s.weight[2][g], row + static_cast<std::size_t>(s.index[2][g]));
    }
  }
}
}  // namespace

void PeriodicInterpolator::apply(const Stencil& s, const double* const* fields, int count, double* out) const {
  for (int c = 0; c < count; ++c) out[c] = 0.0;
  for_each_node(s, points_, n_, [&](double w, std::size_t idx) {
    for (int c = 0; c < count; ++c) out[c] += w * fields[c][idx];
  });
}

void PeriodicInterpolator::spread(const Stencil& s, const double* values, int count, double* const* fields) const {
  for_each_node(s, points_, n_, [&](double w, std::size_t idx) {
    for (int c = 0; c < count; ++c) fields[c][idx] += w * values[c];
  });
}

}  // namespace agglo::flow
