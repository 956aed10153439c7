#include "dem/coupling.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <sstream>
#include <stdexcept>

namespace agglo::dem {

namespace {
int wrap_index(long i, int n) {
  long m = i % n;
  if (m < 0) m += n;
  return static_cast<int>(m);
}
}  // namespace

TwoWayStencil delta_twoway_stencil(const Vec3& x, int n, double length) {
  if (n < 4) throw std::invalid_argument("delta_twoway: grid n = " + std::to_string(n) + " is not allowed: at least 4");
  if (!(length > 0.0)) throw std::invalid_argument("delta_twoway: box length must be > 0");
  TwoWayStencil s;
  for (int d = 0; d < 3; ++d) {
    const int cell = flow::grid_coordinate(x[d], n, length).cell;
    static constexpr std::array<int, 4> counts{1, 2, 2, 1};
    for (int m = 0; m < 4; ++m) {
      s.node[d][m] = wrap_index(cell - 1 + m, n);
      s.count[d][m] = counts[m];
    }
  }
  return s;
}

int delta_twoway_count(const TwoWayStencil& s, int a, int b, int c) {
  return s.count[0][a] * s.count[1][b] * s.count[2][c];
}

double delta_twoway_weight(const TwoWayStencil& s, int a, int b, int c) {
  return static_cast<double>(delta_twoway_count(s, a, b, c)) / kTwoWayNormaliser;
}

namespace {
void check_spread_input(const std::vector<Vec3>& positions, const std::vector<Vec3>& forces, double fluid_density) {
  if (positions.size() != forces.size()) {
    std::ostringstream m;
    m << "spread_particle_forces: " << positions.size() << " positions but " << forces.size() << " forces";
    throw std::invalid_argument(m.str());
  }
  if (!(fluid_density > 0.0)) {
    std::ostringstream m;
    m << "fluid density = " << fluid_density << " is not allowed: must be > 0";
    throw std::invalid_argument(m.str());
  }
}

// Adds -F_p delta_h(x - X_p) / (rho_f dx^3) to arrays of `planes` x planes of N rows of N; the x
// plane of stencil node a of point p is x_plane(p, a). Threads own ranges of x planes, so every
// node receives its contributions in point order, whatever the thread count.
template <class XPlane>
void spread_onto(const std::vector<Vec3>& positions, const std::vector<Vec3>& forces, int n, double length,
                 double fluid_density, std::size_t planes, XPlane&& x_plane, const std::array<double*, 3>& out,
                 ThreadPool* pool) {
  const double dx = length / n;
  const double per_node = 1.0 / (fluid_density * dx * dx * dx * kTwoWayNormaliser);
  const std::size_t nn = static_cast<std::size_t>(n);
  auto spread_onto_planes = [&](std::size_t first_plane, std::size_t end_plane) {
    for (std::size_t p = 0; p < positions.size(); ++p) {
      const TwoWayStencil s = delta_twoway_stencil(positions[p], n, length);
      // -F / (rho_f dx^3 N_g N_b), then times the integer n_bi (a power of two: exact).
      const Vec3 g = -per_node * forces[p];
      for (int a = 0; a < 4; ++a) {
        const std::size_t plane = x_plane(p, s, a);
        if (plane < first_plane || plane >= end_plane) continue;
        const std::size_t ia = plane * nn;
        for (int b = 0; b < 4; ++b) {
          const std::size_t row = (ia + static_cast<std::size_t>(s.node[1][b])) * nn;
          const int cab = s.count[0][a] * s.count[1][b];
          for (int c = 0; c < 4; ++c) {
            const std::size_t idx = row + static_cast<std::size_t>(s.node[2][c]);
            const double w = static_cast<double>(cab * s.count[2][c]);
            out[0][idx] += w * g.x();
            out[1][idx] += w * g.y();
            out[2][idx] += w * g.z();
          }
        }
      }
    }
  };
  if (pool != nullptr) {
    pool->parallel_for(planes, spread_onto_planes, 2);
  } else {
    spread_onto_planes(0, planes);
  }
}
}  // namespace

void spread_particle_forces(const std::vector<Vec3>& positions, const std::vector<Vec3>& forces, int n,
                            double length, double fluid_density, const std::array<double*, 3>& body_force,
                            ThreadPool* pool) {
  check_spread_input(positions, forces, fluid_density);
  auto x_plane = [](std::size_t, const TwoWayStencil& s, int a) { return static_cast<std::size_t>(s.node[0][a]); };
  spread_onto(positions, forces, n, length, fluid_density, static_cast<std::size_t>(n), x_plane, body_force, pool);
}

void spread_particle_forces(const std::vector<Vec3>& positions, const std::vector<Vec3>& forces,
                            const flow::SlabHalo& halo, double length, double fluid_density,
                            const std::array<double*, 3>& body_force, ThreadPool* pool) {
  check_spread_input(positions, forces, fluid_density);
  const flow::SlabDecomposition& d = halo.layout();
  const int n = d.n();
  // The halo's x plane of node a: the unwrapped plane cell - 1 + a, counted from the halo's first.
  std::vector<long> cell(positions.size());
  for (std::size_t p = 0; p < positions.size(); ++p) {
    cell[p] = flow::grid_coordinate(positions[p][0], n, length).cell;
    if (cell[p] < d.x_start() || cell[p] >= d.x_start() + d.x_count()) {
      std::ostringstream m;
      m << "spread_particle_forces: the point (" << positions[p][0] << ", " << positions[p][1] << ", "
        << positions[p][2] << ") of cell plane " << cell[p] << " is not in the slab [" << d.x_start() << ", "
        << d.x_start() + d.x_count() << ") of rank " << d.rank();
      throw std::invalid_argument(m.str());
    }
  }
  const long first = d.x_start() - halo.below();
  auto x_plane = [&](std::size_t p, const TwoWayStencil&, int a) { return static_cast<std::size_t>(cell[p] - 1 + a - first); };
  std::array<std::vector<double>, 3> ghosts{halo.make(), halo.make(), halo.make()};
  spread_onto(positions, forces, n, length, fluid_density, static_cast<std::size_t>(halo.planes()), x_plane,
              {ghosts[0].data(), ghosts[1].data(), ghosts[2].data()}, pool);
  for (int c = 0; c < 3; ++c) halo.accumulate(ghosts[c].data(), body_force[c]);
}

// ---------------------------------------------------------------------------------------------

DnsFluidField::DnsFluidField(int n, double length, int interpolation_points)
    : interpolator_(n, length, interpolation_points), n_(n), length_(length) {}

void DnsFluidField::update(flow::NavierStokesSolver& solver, ThreadPool* pool) {
  if (solver.n() != n_) {
    std::ostringstream m;
    m << "DnsFluidField: the solver grid " << solver.n() << "^3 differs from the field's " << n_ << "^3";
    throw std::invalid_argument(m.str());
  }
  solver.update_physical_fields();
  const std::array<const double*, 6> src{solver.velocity(0).data(),  solver.velocity(1).data(),
                                         solver.velocity(2).data(),  solver.vorticity(0).data(),
                                         solver.vorticity(1).data(), solver.vorticity(2).data()};
  const flow::SlabDecomposition& layout = solver.grid().layout();
  if (!layout.distributed()) {
    halo_.reset();
    first_plane_ = 0;
    pack(src, static_cast<std::size_t>(n_) * n_ * n_, pool);
    return;
  }
  if (!halo_) halo_.emplace(layout, interpolator_.points());
  first_plane_ = layout.x_start() - halo_->below();
  std::array<std::vector<double>, 6> planes;
  std::array<const double*, 6> from{};
  for (int c = 0; c < 6; ++c) {
    planes[c] = halo_->make();
    halo_->fill(src[c], planes[c].data());
    from[c] = planes[c].data();
  }
  pack(from, halo_->size(), pool);
}

void DnsFluidField::pack(const std::array<const double*, 6>& fields, std::size_t nodes, ThreadPool* pool) {
  packed_.resize(nodes * kStride);
  auto pack_nodes = [&](std::size_t begin, std::size_t end) {
    for (std::size_t p = begin; p < end; ++p) {
      double* dst = packed_.data() + p * kStride;
      for (int c = 0; c < 6; ++c) dst[c] = fields[c][p];
      dst[6] = dst[7] = 0.0;
    }
  };
  if (pool != nullptr) {
    pool->parallel_for(nodes, pack_nodes);
  } else {
    pack_nodes(0, nodes);
  }
}

std::size_t DnsFluidField::x_plane(long plane) const {
  if (halo_) return static_cast<std::size_t>(plane - first_plane_);
  return static_cast<std::size_t>(wrap_index(plane, n_));
}

void DnsFluidField::check_owned(long cell, const Vec3& x) const {
  if (!halo_) return;
  const flow::SlabDecomposition& d = halo_->layout();
  if (cell >= d.x_start() && cell < d.x_start() + d.x_count()) return;
  std::ostringstream m;
  m << "DnsFluidField: the point (" << x[0] << ", " << x[1] << ", " << x[2] << ") of cell plane " << cell
    << " is not in the slab [" << d.x_start() << ", " << d.x_start() + d.x_count() << ") of rank " << d.rank();
  throw std::invalid_argument(m.str());
}

namespace {
// Cubic Lagrange weights at t in [0, 1) for the nodes -1, 0, 1, 2 (the 4-point stencil of
// flow::lagrange_weights with i0 = floor(s) - 1), without divisions.
inline void cubic_weights(double t, double* w) {
  const double tm1 = t - 1.0, tm2 = t - 2.0, tp1 = t + 1.0;
  constexpr double sixth = 1.0 / 6.0;
  w[0] = -sixth * t * tm1 * tm2;
  w[1] = 0.5 * tp1 * tm1 * tm2;
  w[2] = -0.5 * tp1 * t * tm2;
  w[3] = sixth * tp1 * t * tm1;
}
}  // namespace

FluidSample DnsFluidField::sample(const Vec3& x) const {
  FluidSample out;
  if (packed_.empty()) return out;
  alignas(64) double acc[kStride] = {0, 0, 0, 0, 0, 0, 0, 0};
  const std::size_t n = static_cast<std::size_t>(n_);
  if (interpolator_.points() == 4) {
    std::size_t index[3][4];
    double weight[3][4];
    for (int d = 0; d < 3; ++d) {
      const flow::GridCoordinate g = flow::grid_coordinate(x[d], n_, length_);
      const long base = g.cell;
      cubic_weights(g.s - static_cast<double>(base), weight[d]);
      if (d == 0) {
        check_owned(base, x);
        for (int m = 0; m < 4; ++m) index[0][m] = x_plane(base - 1 + m);
        continue;
      }
      for (int m = 0; m < 4; ++m) {
        long i = base - 1 + m;
        if (i < 0) i += n_;
        if (i >= n_) i -= n_;
        index[d][m] = static_cast<std::size_t>(i);
      }
    }
    for (int a = 0; a < 4; ++a) {
      const std::size_t ia = index[0][a] * n;
      for (int b = 0; b < 4; ++b) {
        const std::size_t row = (ia + index[1][b]) * n;
        const double wab = weight[0][a] * weight[1][b];
        for (int g = 0; g < 4; ++g) {
          const double w = wab * weight[2][g];
          const double* v = packed_.data() + (row + index[2][g]) * kStride;
          for (int c = 0; c < kStride; ++c) acc[c] += w * v[c];
        }
      }
    }
  } else {
    flow::PeriodicInterpolator::Stencil st = interpolator_.stencil(x);
    if (halo_) {
      check_owned(st.index[0][interpolator_.points() / 2 - 1], x);
      st = halo_->localise(st);
    }
    const int points = interpolator_.points();
    for (int a = 0; a < points; ++a) {
      const std::size_t ia = static_cast<std::size_t>(st.index[0][a]) * n;
      const double wa = st.weight[0][a];
      for (int b = 0; b < points; ++b) {
        const std::size_t row = (ia + static_cast<std::size_t>(st.index[1][b])) * n;
        const double wab = wa * st.weight[1][b];
        for (int g = 0; g < points; ++g) {
          const double w = wab * st.weight[2][g];
          const double* v = packed_.data() + (row + static_cast<std::size_t>(st.index[2][g])) * kStride;
          for (int c = 0; c < kStride; ++c) acc[c] += w * v[c];
        }
      }
    }
  }
  out.velocity = Vec3(acc[0], acc[1], acc[2]);
  out.vorticity = Vec3(acc[3], acc[4], acc[5]);
  out.has_gradient = false;
  return out;
}

namespace {
// Lagrange weights w_m(t) and their derivatives dw_m/dt for the nodes 0, 1, ..., points-1
// (flow::lagrange_weights' convention, t = s - i0): dw_m/dt = sum_{j != m} prod_{l != m, j} (t - l)
// / prod_{l != m} (m - l).
void lagrange_weights_and_slopes(double t, int points, double* w, double* dw) {
  for (int m = 0; m < points; ++m) {
    double denominator = 1.0, value = 1.0, slope = 0.0;
    for (int l = 0; l < points; ++l) {
      if (l == m) continue;
      denominator *= static_cast<double>(m - l);
      slope = slope * (t - l) + value;  // product rule, accumulated factor by factor
      value *= t - l;
    }
    w[m] = value / denominator;
    dw[m] = slope / denominator;
  }
}
}  // namespace

FluidLinearisation DnsFluidField::linearise(const Vec3& x) const {
  FluidLinearisation lin;
  lin.origin = x;
  if (packed_.empty()) return lin;
  const int points = interpolator_.points();
  const double scale = n_ / length_;
  const std::size_t n = static_cast<std::size_t>(n_);
  std::size_t index[3][6];
  double w[3][6], dw[3][6];
  for (int d = 0; d < 3; ++d) {
    const flow::GridCoordinate g = flow::grid_coordinate(x[d], n_, length_);
    const long i0 = g.cell - points / 2 + 1;
    lagrange_weights_and_slopes(g.s - static_cast<double>(i0), points, w[d], dw[d]);
    if (d == 0) check_owned(g.cell, x);
    for (int m = 0; m < points; ++m) {
      index[d][m] = d == 0 ? x_plane(i0 + m) : static_cast<std::size_t>(wrap_index(i0 + m, n_));
      dw[d][m] *= scale;  // d/dx = (n / L) d/dt
    }
  }
  alignas(64) double acc[4][kStride] = {};
  for (int a = 0; a < points; ++a) {
    const std::size_t ia = index[0][a] * n;
    for (int b = 0; b < points; ++b) {
      const std::size_t row = (ia + index[1][b]) * n;
      const double wab = w[0][a] * w[1][b], dxab = dw[0][a] * w[1][b], dyab = w[0][a] * dw[1][b];
      for (int g = 0; g < points; ++g) {
        const double* v = packed_.data() + (row + index[2][g]) * kStride;
        const double w0 = wab * w[2][g], wx = dxab * w[2][g], wy = dyab * w[2][g], wz = wab * dw[2][g];
        for (int c = 0; c < kStride; ++c) {
          acc[0][c] += w0 * v[c];
          acc[1][c] += wx * v[c];
          acc[2][c] += wy * v[c];
          acc[3][c] += wz * v[c];
        }
      }
    }
  }
  lin.at_origin.velocity = Vec3(acc[0][0], acc[0][1], acc[0][2]);
  lin.at_origin.vorticity = Vec3(acc[0][3], acc[0][4], acc[0][5]);
  for (int b = 0; b < 3; ++b) {
    for (int c = 0; c < 3; ++c) {
      lin.velocity_derivative(c, b) = acc[1 + b][c];
      lin.vorticity_derivative(c, b) = acc[1 + b][3 + c];
    }
  }
  return lin;
}

void DnsFluidField::prefetch(const Vec3& x) const {
  if (packed_.empty() || interpolator_.points() != 4) return;
  // The 4-point stencil touches 16 z-rows of 4 packed nodes (256 bytes each) scattered over a
  // 128 MB array at 128^3: the gather is memory-latency bound, so the rows of a later particle are
  // requested while the current one is summed.
  long base[3];
  for (int d = 0; d < 3; ++d) base[d] = flow::grid_coordinate(x[d], n_, length_).cell - 1;
  if (halo_ && (base[0] + 1 < halo_->layout().x_start() ||
                base[0] + 1 >= halo_->layout().x_start() + halo_->layout().x_count()))
    return;  // not this rank's point: sampling it will say so
  const std::size_t n = static_cast<std::size_t>(n_);
  for (int a = 0; a < 4; ++a) {
    const std::size_t ia = x_plane(base[0] + a) * n;
    for (int b = 0; b < 4; ++b) {
      const std::size_t row = (ia + static_cast<std::size_t>(wrap_index(base[1] + b, n_))) * n;
      for (int g = 0; g < 4; ++g) {
        __builtin_prefetch(packed_.data() + (row + static_cast<std::size_t>(wrap_index(base[2] + g, n_))) * kStride);
      }
    }
  }
}

void DnsFluidField::sample(const std::vector<Vec3>& x, std::vector<FluidSample>& out) const {
  out.resize(x.size());
  constexpr std::size_t kAhead = 2;
  const bool cubic = interpolator_.points() == 4 && !packed_.empty();
  if (cubic) {
    for (std::size_t p = 0; p < std::min(kAhead, x.size()); ++p) prefetch(x[p]);
  }
  for (std::size_t p = 0; p < x.size(); ++p) {
    if (cubic && p + kAhead < x.size()) prefetch(x[p + kAhead]);
    out[p] = sample(x[p]);
  }
}

// ---------------------------------------------------------------------------------------------

namespace {
// The 12 sums (u_a, then du_a/dx_b row by row) of x over this rank's spectral rows, in their
// storage order (on one rank the serial loop i, j).
std::array<double, 12> spectral_sums(const flow::SpectralGrid& grid, const flow::SpectralVector& u, const Vec3& x) {
  using flow::Complex;
  const int n = grid.n();
  const int h = grid.half();
  // Modes outside the cubic 2/3 set are zero in every state the solver holds, so only |k| < n/3 per
  // axis is visited (the spherical set lies inside it).
  std::vector<Complex> ex(n), ey(n), ez(h);
  for (int i = 0; i < n; ++i) {
    const int k = grid.wavenumber(i);
    ex[i] = std::polar(1.0, k * x.x());
    ey[i] = std::polar(1.0, k * x.y());
  }
  for (int kz = 0; kz < h; ++kz) ez[kz] = std::polar(1.0, kz * x.z());
  double vel[3] = {0, 0, 0};
  double grad[3][3] = {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}};
  grid.layout().for_each_row([&](int i, int j, std::size_t row) {
    const int kx = grid.wavenumber(i), ky = grid.wavenumber(j);
    if (3 * std::abs(kx) >= n || 3 * std::abs(ky) >= n) return;
    const Complex exy = ex[i] * ey[j];
    for (int kz = 0; 3 * kz < n && kz < h; ++kz) {
      const double w = grid.hermitian_weight(kz);
      const Complex phase = exy * ez[kz];
      const double k[3] = {static_cast<double>(kx), static_cast<double>(ky), static_cast<double>(kz)};
      for (int a = 0; a < 3; ++a) {
        const Complex v = u[a][row + kz] * phase;
        vel[a] += w * v.real();
        const double im = w * v.imag();
        for (int b = 0; b < 3; ++b) grad[a][b] -= k[b] * im;
      }
    }
  });
  std::array<double, 12> sums{};
  for (int a = 0; a < 3; ++a) {
    sums[a] = vel[a];
    for (int b = 0; b < 3; ++b) sums[3 + 3 * a + b] = grad[a][b];
  }
  return sums;
}

SpectralPointValue point_value(const double* sums) {
  SpectralPointValue out;
  for (int a = 0; a < 3; ++a) {
    out.velocity[a] = sums[a];
    for (int b = 0; b < 3; ++b) out.velocity_gradient(a, b) = sums[3 + 3 * a + b];
  }
  return out;
}
}  // namespace

std::vector<SpectralPointValue> evaluate_spectral(const flow::SpectralGrid& grid, const flow::SpectralVector& u,
                                                  const std::vector<Vec3>& points) {
  for (const auto& c : u) {
    if (c.size() != grid.spectral_size()) throw std::invalid_argument("evaluate_spectral: velocity_hat has the wrong size");
  }
  std::vector<double> sums(12 * points.size());
  for (std::size_t p = 0; p < points.size(); ++p) {
    const std::array<double, 12> s = spectral_sums(grid, u, points[p]);
    std::copy(s.begin(), s.end(), sums.begin() + static_cast<std::ptrdiff_t>(12 * p));
  }
  grid.layout().sum(sums);  // the ranks' partial sums, added in rank order (identity on one rank)
  std::vector<SpectralPointValue> out(points.size());
  for (std::size_t p = 0; p < points.size(); ++p) out[p] = point_value(sums.data() + 12 * p);
  return out;
}

SpectralPointValue evaluate_spectral(const flow::SpectralGrid& grid, const flow::SpectralVector& u,
                                     const Vec3& x) {
  return evaluate_spectral(grid, u, std::vector<Vec3>{x}).front();
}

double normalised_q(const Mat3& velocity_gradient, double kolmogorov_time) {
  return q_criterion(kolmogorov_time * velocity_gradient);
}

Vec3 fluid_mean_velocity(const flow::SpectralVector& velocity_hat) {
  Vec3 m;
  for (int c = 0; c < 3; ++c) m[c] = velocity_hat[c].empty() ? 0.0 : velocity_hat[c][0].real();
  return m;
}

}  // namespace agglo::dem
