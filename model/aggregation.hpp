#pragma once
// Aggregation gain of the discrete population balance (docs/design.md §4) for a SeparableKernel:
//
//   G_k = 1/2 sum_{i+j=k} p_S Gamma(i,j) n_i n_j
//       = 1/2 sum_{a,b} p_S C_ab (u_a * u_b)_k + sum_{a,b} p_S D_ab sum_{i+j=k, i>j} u_a(i) u_b(j),
//
// u_a = phi_a n (the kernel's basis vectors times n). The first sum is a few convolutions, the
// second (the kernel's ordered part) an ordered convolution.
//
// Cost follows the occupied sizes. With n_j = 0 for j > S (the support), G_k = 0 for k > 2S, so
// a call needs sizes 1..min(N, 2S) only and transforms of length L >= min(2S, N+S) + 1, whatever
// the largest tracked size N: O(S log S) per call, not O(N log N). L is the next power of two
// (at most 2x padding), so that a run whose distribution grows makes one FFTW plan per octave —
// planning, even FFTW_ESTIMATE, costs ~1 ms a length, far more than a transform of a few thousand
// points (with four lengths per octave bench_pbe's IntegrateTurbulent/1024 took 3x longer) — and
// never exceeds the smallest 2,3,5,7-smooth L >= 2N+1 (the full-range length, as before).
//
// * Symmetric part: FFTW r2c of every used u_a, the products summed in Fourier space, one c2r.
// * Ordered part: divide and conquer over the occupied range [1, S]: a block [lo, hi) split at
//   mid contributes the full rectangle i in [mid, hi), j in [lo, mid) — an ordinary convolution
//   of the two halves, by FFT — and recurses into both halves; blocks of <= 64 sizes are summed
//   directly. Every pair i > j is counted once: O(S log^2 S).
// * Round-off floor: values below 16 eps sum_t |w_t| |u_a|_2 |u_b|_2 (w_t the pair weights, for
//   the ordered part multiplied by the number of divide-and-conquer levels) are FFT noise, not
//   gain, and are set to zero, so that empty size classes stay exactly empty (as in the direct
//   sum) and the occupied range does not creep up through noise. (Measured FFT error ~3e-16 of
//   that bound for N = 2^12..2^15; left in, the noise is amplified along the size axis by the
//   explicit upward transfer at stiff sizes and pins the time step to the loss rate of the
//   largest, empty, sizes.)
// * Direct: the O(S^2) sums, the reference path; no floor.
#include <cstddef>
#include <map>
#include <memory>
#include <span>
#include <vector>

#include "model/kernel.hpp"
#include "model/zeroed_buffer.hpp"

namespace agglo::model {

enum class AggregationMethod { fft, direct };
enum class FftPlanning { estimate, measure };

class AggregationGain {
 public:
  // `kernel` must outlive this object.
  AggregationGain(const SeparableKernel& kernel, double sticking_probability, FftPlanning planning);
  ~AggregationGain();
  AggregationGain(const AggregationGain&) = delete;
  AggregationGain& operator=(const AggregationGain&) = delete;

  // False when the kernel times p_S is identically zero.
  bool active() const { return !pairs_.empty() || !ordered_.empty(); }

  // Writes G_k for k = 0..top, top = min(N, 2 support), and returns top; n has N+1 entries with
  // n_j = 0 for j > support; gain has at least top+1 entries, those above top are not touched.
  std::size_t compute(std::span<const double> n, std::size_t support, std::span<double> gain, AggregationMethod method);

  // Transform length of the last FFT evaluation of the symmetric part (0 before the first).
  std::size_t last_transform_length() const { return last_length_; }

  // The transform length used for at least `minimum` points (see the header comment), for a
  // largest tracked size `max_size`.
  static std::size_t transform_length(std::size_t minimum, std::size_t max_size);

 private:
  struct Term {  // weight * (u_a conv u_b)
    std::size_t a, b;
    double weight;
  };
  struct Plans;
  struct Buffers;

  void fill_weighted(std::span<const double> n, std::size_t support);
  void symmetric_fft(std::size_t support, std::size_t top, std::span<double> raw);
  void ordered_fft(std::size_t lo, std::size_t hi, std::size_t top, std::span<double> raw, std::size_t& depth,
                   std::size_t level);
  void ordered_rectangle(std::size_t lo, std::size_t mid, std::size_t hi, std::size_t top, std::span<double> raw);
  void ordered_direct(std::size_t lo, std::size_t hi, std::size_t top, std::span<double> raw) const;
  void symmetric_direct(std::size_t top, std::span<double> out) const;
  const Plans& plans_for(std::size_t length);

  const SeparableKernel& kernel_;
  std::size_t max_size_;
  FftPlanning planning_;
  std::vector<Term> pairs_;    // symmetric: a <= b, weight (a == b ? 1 : 2) p_S C_ab
  std::vector<Term> ordered_;  // ordered: p_S D_ab, a on the larger size
  std::vector<bool> used_, used_high_, used_low_;
  std::vector<ZeroedBuffer> weighted_;  // u_a, N+1 entries (used vectors only), zero above weighted_extent_
  std::size_t weighted_extent_ = 0;
  ZeroedBuffer raw_;                    // un-floored FFT gain, 2N+2 entries
  std::map<std::size_t, std::unique_ptr<Plans>> plans_;
  std::unique_ptr<Buffers> buffers_;
  std::size_t last_length_ = 0;
};

}  // namespace agglo::model
