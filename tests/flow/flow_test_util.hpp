#pragma once
// Helpers shared by the flow tests.
#include <cmath>
#include <functional>

#include "flow/navier_stokes.hpp"

namespace agglo::flow::test {

// Grid values of an analytic vector field u(x, y, z).
inline RealVector grid_field(const SpectralGrid& g,
                             const std::function<void(double, double, double, double*)>& u) {
  RealVector out{g.make_real(), g.make_real(), g.make_real()};
  const int n = g.n();
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k) {
        double v[3];
        u(i * g.dx(), j * g.dx(), k * g.dx(), v);
        const std::size_t idx = g.real_index(i, j, k);
        for (int c = 0; c < 3; ++c) out[c][idx] = v[c];
      }
  return out;
}

inline GridOptions small_grid(int n, int threads = 1) {
  GridOptions g;
  g.n = n;
  g.threads = threads;
  g.planner = FftwPlanner::estimate;
  return g;
}

}  // namespace agglo::flow::test
