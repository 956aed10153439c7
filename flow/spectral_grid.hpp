#pragma once
// The periodic box [0, 2π)³ sampled on N³ points and its Fourier dual, with the FFTW real-to-complex
// plans every spectral operation of the DNS uses.
//
// Layouts (row-major, z fastest) on one rank:
//   physical  u(i, j, k) at x = (i, j, k)·dx, dx = 2π/N, index (i·N + j)·N + k;
//   spectral  û(kx, ky, kz) with kx = wavenumber(i), ky = wavenumber(j), kz = 0..N/2,
//             index (i·N + j)·(N/2 + 1) + kz (the other half follows from û(−k) = conj û(k)).
// On several MPI ranks (GridOptions::ranks = Ranks::world under mpirun) each rank holds a slab:
// x planes of the physical field, y planes of the (transposed) spectrum, with FFTW-MPI's padded
// real rows — flow/slab_decomposition.hpp owns that layout; real_index(), spectral_index() and
// for_each_row() below hide it. Loops over modes use for_each_row(), loops over points
// for_each_real_row(); sums over the grid go through layout().sum().
// Normalisation: û(k) = N⁻³ Σ_x u(x) e^{−ik·x}, so u(x) = Σ_k û(k) e^{ik·x}. forward() returns the
// unnormalised FFTW sum; the caller multiplies by normalisation() where it touches the data anyway.
//
// Dealiasing (2/3 rule, Orszag 1971), two truncations:
//   cubic      keep |kx|, |ky|, |kz| < N/3 — removes every alias of a quadratic product and keeps
//              the most modes; the retained set is a cube, so shells beyond N/3 are partly filled.
//   spherical  keep |k| < N/3 — isotropic, alias-free, but drops the cube's corners (≈ 48 % fewer
//              modes).
// Either way the largest wavenumber resolved in every direction is k_max = ⌈N/3⌉ − 1 (42 at 128³),
// the k_max of the reported k_max·η.
// The default is cubic (more resolution per transform); the spectrum and every statistic sum over
// the retained modes, whichever truncation is chosen.
#include <fftw3.h>

#include <array>
#include <cstdlib>
#include <complex>
#include <cstddef>
#include <memory>
#include <new>
#include <string>
#include <utility>
#include <vector>

#include "flow/slab_decomposition.hpp"

namespace agglo::flow {

using Complex = std::complex<double>;

// std::vector storage from fftw_malloc, so every array has the alignment the plans were made for
// and fftw_execute_dft_* may be called on any of them.
template <class T>
struct FftwAllocator {
  using value_type = T;
  FftwAllocator() = default;
  template <class U>
  FftwAllocator(const FftwAllocator<U>&) noexcept {}
  T* allocate(std::size_t n) {
    void* p = fftw_malloc(n * sizeof(T));
    if (p == nullptr) throw std::bad_alloc();
    return static_cast<T*>(p);
  }
  void deallocate(T* p, std::size_t) noexcept { fftw_free(p); }
  template <class U>
  bool operator==(const FftwAllocator<U>&) const noexcept { return true; }
};

using RealArray = std::vector<double, FftwAllocator<double>>;
using SpectralArray = std::vector<Complex, FftwAllocator<Complex>>;
using RealVector = std::array<RealArray, 3>;
using SpectralVector = std::array<SpectralArray, 3>;

enum class Dealiasing { cubic, spherical };
enum class FftwPlanner { estimate, measure, patient };

Dealiasing parse_dealiasing(const std::string& name);  // "cubic" | "spherical"
std::string to_string(Dealiasing d);
FftwPlanner parse_fftw_planner(const std::string& name);  // "estimate" | "measure" | "patient"
std::string to_string(FftwPlanner p);

// The most threads a run may ask for (FFTW's and the DEM pool's): more only adds start-up cost
// and memory on any machine agglo targets.
inline constexpr int kMaxThreads = 256;

struct GridOptions {
  int n = 64;                      // points per direction, even, >= 8
  int threads = 1;                 // FFTW threads, 1 to kMaxThreads
  Dealiasing dealiasing = Dealiasing::cubic;
  FftwPlanner planner = FftwPlanner::estimate;  // estimate: deterministic plans, instant planning
  std::string wisdom_file;         // optional FFTW wisdom cache: read before planning, updated after
  std::string wisdom;              // optional wisdom text (e.g. from a checkpoint), imported first
  Ranks ranks = Ranks::one;        // world: the slab of this MPI rank (every rank makes the grid)
};

class SpectralGrid {
 public:
  explicit SpectralGrid(const GridOptions& options);  // throws std::invalid_argument on bad n/threads
  ~SpectralGrid();
  SpectralGrid(const SpectralGrid&) = delete;
  SpectralGrid& operator=(const SpectralGrid&) = delete;

  int n() const { return n_; }
  int half() const { return n_ / 2 + 1; }  // spectral extent along z
  int threads() const { return threads_; }
  Dealiasing dealiasing() const { return dealiasing_; }
  FftwPlanner planner() const { return planner_; }
  const SlabDecomposition& layout() const { return layout_; }
  std::size_t real_size() const { return real_size_; }          // of this rank's arrays
  std::size_t spectral_size() const { return spectral_size_; }
  double points() const { return static_cast<double>(n_) * n_ * n_; }  // N³, of the whole grid
  static constexpr double length() { return 6.283185307179586476925286766559; }
  double dx() const { return length() / n_; }
  double normalisation() const { return 1.0 / points(); }

  // Point (i, j, k), i one of this rank's x planes (any i on one rank).
  std::size_t real_index(int i, int j, int k) const { return layout_.real_index(i, j, k); }
  // Mode of FFT indices (i, j, kz), held by this rank (any on one rank).
  std::size_t spectral_index(int i, int j, int kz) const { return layout_.spectral_index(i, j, kz); }
  // f(i, j, row) for this rank's spectral rows in storage order (on one rank: i, then j).
  template <class F>
  void for_each_row(F&& f) const {
    layout_.for_each_row(std::forward<F>(f));
  }
  // f(offset) for this rank's physical rows: grid values at [offset, offset + N).
  template <class F>
  void for_each_real_row(F&& f) const {
    layout_.for_each_real_row(std::forward<F>(f));
  }
  // Signed wavenumber of FFT index i along x or y (the Nyquist index N/2 maps to −N/2).
  int wavenumber(int index) const { return index < n_ / 2 ? index : index - n_; }
  // Whether the mode survives the 2/3-rule truncation (Nyquist modes never do).
  bool retained(int kx, int ky, int kz) const {
    if (dealiasing_ == Dealiasing::cubic) return 3 * std::abs(kx) < n_ && 3 * std::abs(ky) < n_ && 3 * kz < n_;
    return 9 * (kx * kx + ky * ky + kz * kz) < n_ * n_;
  }
  // The largest wavenumber resolved in every direction: the largest integer k with 3k < N.
  double max_resolved_wavenumber() const { return static_cast<double>((n_ - 1) / 3); }
  // Weight of a stored mode in sums over the full (Hermitian) spectrum: 1 on the kz = 0 and
  // kz = N/2 planes, 2 elsewhere (the conjugate half is not stored).
  double hermitian_weight(int kz) const { return (kz == 0 || 2 * kz == n_) ? 1.0 : 2.0; }

  RealArray make_real() const { return RealArray(real_size_, 0.0); }
  SpectralArray make_spectral() const { return SpectralArray(spectral_size_, Complex(0.0, 0.0)); }

  // u(x) = Σ û e^{ik·x}. Destroys `spectral` (FFTW c2r works in its input).
  void inverse(SpectralArray& spectral, RealArray& physical) const;
  // Σ_x u(x) e^{−ik·x} (not normalised). `physical` is preserved.
  void forward(RealArray& physical, SpectralArray& spectral) const;

  // The accumulated FFTW wisdom (to store in a checkpoint so a restart makes the same plans).
  static std::string wisdom_text();

 private:
  void make_plans(RealArray& real, SpectralArray& spectral, unsigned flags);
  int n_;
  SlabDecomposition layout_;
  int threads_;
  Dealiasing dealiasing_;
  FftwPlanner planner_;
  std::size_t real_size_;
  std::size_t spectral_size_;
  fftw_plan forward_plan_ = nullptr;
  fftw_plan inverse_plan_ = nullptr;
};

}  // namespace agglo::flow
