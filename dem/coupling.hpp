#pragma once
// Two-way coupling of the DEM with the pseudospectral DNS (paper Sec. 2.1, eq:fmom and
// delta_twoway; issue 5 item 2). Dimensionless units (docs/design.md §2).
//
//  * Fluid -> particles: u and omega of the DNS grid interpolated at the particle centres by periodic
//    tensor-product Lagrange interpolation (flow/interpolation.hpp, 4 or 6 points per direction).
//    DnsFluidField packs the six grid fields node by node so that one stencil touches contiguous
//    memory; it is the dem::FluidField the System samples, frozen over one fluid step.
//  * Particles -> fluid: the body force per unit fluid mass at grid node x_i (eq:fmom)
//        f_P(x_i) = -(1/(rho_f dx^3)) sum_n F^F_n delta_h(x_i - X_n),
//        delta_h(x_i - X) = n_bi / (N_g N_b)  for x_i in N^B(X), 0 otherwise      (delta_twoway)
//    N^B = the grid cell that contains X and one cell on each side (N_b = 27 cells), N_g = 8 nodes
//    per cell, n_bi = number of cells of N^B that contain node x_i. Per direction the four nodes
//    i0-1, i0, i0+1, i0+2 (i0 = floor(X/dx)) lie in 1, 2, 2, 1 of the three cells, so
//    n_bi = c_x c_y c_z with c in {1, 2, 2, 1}, sum n_bi = 6^3 = 216 = N_g N_b: the weights sum to
//    one and the spread force integrates to -sum F^F_n (force conservation). The paper writes
//    delta_h dimensionless (weights); dividing by the cell volume dx^3 makes f_P a force density.
//    F^F_n is the fluid force averaged over the fluid step (System::mean_fluid_force, the exact
//    impulse the particles received), spread at the particle positions of the middle of the step.
//  * Q at an event point: the velocity gradient evaluated exactly from the Fourier coefficients
//    (no interpolation error), A = tau_k grad u, Q = (|R|^2 - |S|^2)/2 (paper Sec. 3.5).
#include <array>
#include <cstdint>
#include <memory>
#include <new>
#include <optional>
#include <vector>

#include "dem/fluid_field.hpp"
#include "dem/particles_parallel.hpp"
#include "dem/types.hpp"
#include "flow/halo.hpp"
#include "flow/interpolation.hpp"
#include "flow/navier_stokes.hpp"

namespace agglo::dem {

inline constexpr int kTwoWayCells = 27;      // N_b
inline constexpr int kNodesPerCell = 8;      // N_g
inline constexpr int kTwoWayNormaliser = kTwoWayCells * kNodesPerCell;  // 216

// The 4 x 4 x 4 nodes of N^B(X) and their cell counts: node[d][m] is the (wrapped) grid index of
// node m along direction d, count[d][m] in {1, 2, 2, 1}; n_bi = count[0][a] count[1][b] count[2][c].
struct TwoWayStencil {
  std::array<std::array<int, 4>, 3> node{};
  std::array<std::array<int, 4>, 3> count{};
};

// Pure function: the stencil of delta_twoway for a point x anywhere (periodic images folded in) on
// an n^3 grid of the box [0, length)^3 with nodes at (i, j, k) dx.
TwoWayStencil delta_twoway_stencil(const Vec3& x, int n, double length);
// n_bi of node (a, b, c) of the stencil (integer, exact) and the weight n_bi / (N_g N_b).
int delta_twoway_count(const TwoWayStencil& s, int a, int b, int c);
double delta_twoway_weight(const TwoWayStencil& s, int a, int b, int c);

// Adds f_P = -(1/(rho_f dx^3)) sum_n F_n delta_h(x - X_n) to the three body-force arrays (layout
// (i n + j) n + k of flow/spectral_grid.hpp). Every node receives its contributions in particle
// order; with a pool the threads own slabs of x planes, so the result is the serial one, bit for
// bit, for any thread count. Throws std::invalid_argument if the sizes disagree or rho_f <= 0.
void spread_particle_forces(const std::vector<Vec3>& positions, const std::vector<Vec3>& forces, int n,
                            double length, double fluid_density, const std::array<double*, 3>& body_force,
                            ThreadPool* pool = nullptr);

// The same on x slabs (flow/halo.hpp): `positions` are this rank's points (dem/particle_domain.hpp;
// std::invalid_argument for another rank's), `body_force` this rank's slab arrays (the layout's
// real_index(), padded rows). The points are spread onto the slab and its ghost planes, which are
// then added into their owners' planes (SlabHalo::accumulate): per node the result is the serial
// one up to the order of the additions. Collective.
void spread_particle_forces(const std::vector<Vec3>& positions, const std::vector<Vec3>& forces,
                            const flow::SlabHalo& halo, double length, double fluid_density,
                            const std::array<double*, 3>& body_force, ThreadPool* pool = nullptr);

// The DNS velocity and vorticity as the DEM sees them: Lagrange interpolation of a packed copy of
// the solver's grid fields. update() re-packs after every flow step; between updates the field is
// frozen and safe to sample concurrently.
// On several MPI ranks (a solver on x slabs, flow/slab_decomposition.hpp) the copy is the rank's
// slab with its ghost planes (flow/halo.hpp), so the field is sampled and linearised at the points
// this rank owns only (dem/particle_domain.hpp), with the serial values bit for bit; another
// rank's point is refused with std::invalid_argument.
class DnsFluidField final : public FluidField {
 public:
  DnsFluidField(int n, double length, int interpolation_points);  // 4 or 6 points per direction
  // Copies u and omega of the solver's current state (calls update_physical_fields()); on several
  // ranks, collective: every rank's slab and the ghost planes from its neighbours.
  void update(flow::NavierStokesSolver& solver, ThreadPool* pool = nullptr);
  FluidSample sample(const Vec3& x) const override;
  void sample(const std::vector<Vec3>& x, std::vector<FluidSample>& out) const override;
  bool provides_gradient() const override { return false; }  // Q comes from spectral_velocity_gradient
  // u, omega and their derivatives from the same Lagrange stencil as sample() (the derivative of
  // the interpolating polynomial in each direction): one gather gives the value and the slope.
  bool provides_linearisation() const override { return true; }
  FluidLinearisation linearise(const Vec3& x) const override;
  int interpolation_points() const { return interpolator_.points(); }
  // The 4-point stencil's 64 cache lines around x (the gathers are memory-latency bound).
  void prefetch(const Vec3& x) const override;

 private:
  static constexpr int kStride = 8;  // u (3), omega (3), padding (2): one 64-byte line per node
  // The packed x plane of global plane i0 + m of a stencil around cell i0 (unwrapped: i0 + m may lie
  // outside [0, N)); on slabs the cell must be this rank's.
  std::size_t x_plane(long plane) const;
  void check_owned(long cell, const Vec3& x) const;
  void pack(const std::array<const double*, 6>& fields, std::size_t nodes, ThreadPool* pool);

  flow::PeriodicInterpolator interpolator_;
  int n_;
  double length_;
  std::optional<flow::SlabHalo> halo_;  // on several ranks
  long first_plane_ = 0;                // global plane of packed plane 0 (x_start - below on slabs)
  // 64-byte aligned so that each packed node is exactly one cache line (a 16-byte aligned block
  // would make every node straddle two lines of the gather).
  template <class T>
  struct CacheLineAllocator {
    using value_type = T;
    CacheLineAllocator() = default;
    template <class U>
    CacheLineAllocator(const CacheLineAllocator<U>&) {}
    T* allocate(std::size_t count) { return static_cast<T*>(::operator new(count * sizeof(T), std::align_val_t{64})); }
    void deallocate(T* p, std::size_t) { ::operator delete(p, std::align_val_t{64}); }
    friend bool operator==(const CacheLineAllocator&, const CacheLineAllocator&) { return true; }
  };
  std::vector<double, CacheLineAllocator<double>> packed_;
};

// u and grad u at x from the Fourier coefficients: u_a(x) = sum w Re(u_a^(k) e^{ik.x}),
// du_a/dx_b = -sum w k_b Im(u_a^(k) e^{ik.x}) over the stored half spectrum (w = Hermitian weight).
// Exact for the truncated field; O(retained modes) per point. On a distributed spectrum each rank
// sums its own modes and the partial sums of all the points are added across the ranks at once
// (one collective; every rank passes the same points and receives every value).
struct SpectralPointValue {
  Vec3 velocity = Vec3::Zero();
  Mat3 velocity_gradient = Mat3::Zero();  // A_ab = du_a/dx_b
};
SpectralPointValue evaluate_spectral(const flow::SpectralGrid& grid, const flow::SpectralVector& velocity_hat,
                                     const Vec3& x);
std::vector<SpectralPointValue> evaluate_spectral(const flow::SpectralGrid& grid,
                                                  const flow::SpectralVector& velocity_hat,
                                                  const std::vector<Vec3>& points);

// Q of the tau_k-normalised velocity gradient A = tau_k grad u (paper Sec. 3.5).
double normalised_q(const Mat3& velocity_gradient, double kolmogorov_time);

// Total momentum bookkeeping of the coupled system (per unit fluid density; rho_f = 1 in agglo):
// the fluid's k = 0 mode times the volume, and the particles' sum m v.
Vec3 fluid_mean_velocity(const flow::SpectralVector& velocity_hat);  // u^(k = 0)

}  // namespace agglo::dem
