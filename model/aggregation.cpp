#include "model/aggregation.hpp"

#include <fftw3.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <mutex>
#include <stdexcept>
#include <string>


namespace agglo::model {
namespace {

// FFTW's planner is not thread-safe; plan creation and destruction go through this lock.
std::mutex& fftw_planner_mutex() {
  static std::mutex m;
  return m;
}

// Smallest even L >= minimum whose only prime factors are 2, 3, 5, 7 (FFTW's fast sizes).
std::size_t fast_fft_size(std::size_t minimum) {
  std::size_t best = 2;
  while (best < minimum) best *= 2;
  for (std::size_t p7 = 1; p7 <= best; p7 *= 7) {
    for (std::size_t p5 = p7; p5 <= best; p5 *= 5) {
      for (std::size_t p3 = p5; p3 <= best; p3 *= 3) {
        std::size_t l = p3;
        while (l < minimum) l *= 2;
        if (l % 2 == 0 && l < best) best = l;
      }
    }
  }
  return best;
}

template <class T>
struct FftwFree {
  void operator()(T* p) const { fftw_free(p); }
};
using RealBuffer = std::unique_ptr<double, FftwFree<double>>;
using ComplexBuffer = std::unique_ptr<fftw_complex, FftwFree<fftw_complex>>;

constexpr std::size_t ordered_direct_block = 64;  // blocks of at most this many sizes: direct sum

}  // namespace

struct AggregationGain::Plans {
  fftw_plan forward = nullptr, backward = nullptr;
  ~Plans() {
    std::lock_guard<std::mutex> lock(fftw_planner_mutex());
    if (forward) fftw_destroy_plan(forward);
    if (backward) fftw_destroy_plan(backward);
  }
};

// Work arrays of the transforms, sized for the longest transform so far; FFTW's new-array execute
// runs every plan on them (fftw_alloc gives them all the same alignment).
struct AggregationGain::Buffers {
  std::size_t length = 0;
  RealBuffer real;
  ComplexBuffer sum;
  std::vector<ComplexBuffer> spectra, low_spectra;  // per basis vector (used ones only)
};

std::size_t AggregationGain::transform_length(std::size_t minimum, std::size_t max_size) {
  const std::size_t full = fast_fft_size(2 * max_size + 1);
  std::size_t p = 16;
  while (p < minimum) p *= 2;
  return std::min(p, full);
}

AggregationGain::AggregationGain(const SeparableKernel& kernel, double sticking_probability, FftPlanning planning)
    : kernel_(kernel), max_size_(kernel.max_size()), planning_(planning), buffers_(std::make_unique<Buffers>()) {
  const std::size_t m = kernel.basis_count();
  used_.assign(m, false);
  used_high_.assign(m, false);
  used_low_.assign(m, false);
  for (std::size_t a = 0; a < m; ++a) {
    for (std::size_t b = a; b < m; ++b) {
      const double c = kernel.coefficient(a, b);
      if (c == 0.0 || sticking_probability == 0.0) continue;
      pairs_.push_back({a, b, (a == b ? 1.0 : 2.0) * c * sticking_probability});
      used_[a] = used_[b] = true;
    }
  }
  for (std::size_t a = 0; a < m; ++a) {
    for (std::size_t b = 0; b < m; ++b) {
      const double d = kernel.ordered_coefficient(a, b);
      if (d == 0.0 || sticking_probability == 0.0) continue;
      ordered_.push_back({a, b, d * sticking_probability});
      used_high_[a] = used_low_[b] = true;
    }
  }
  weighted_.resize(m);
  for (std::size_t a = 0; a < m; ++a) {
    if (used_[a] || used_high_[a] || used_low_[a]) weighted_[a] = ZeroedBuffer(max_size_ + 1);
  }
  raw_ = ZeroedBuffer(2 * max_size_ + 2);
}

AggregationGain::~AggregationGain() = default;

const AggregationGain::Plans& AggregationGain::plans_for(std::size_t length) {
  Buffers& w = *buffers_;
  if (length > w.length) {
    const std::size_t spectrum = length / 2 + 1;
    w.real.reset(fftw_alloc_real(length));
    w.sum.reset(fftw_alloc_complex(spectrum));
    w.spectra.clear();
    w.low_spectra.clear();
    for (std::size_t a = 0; a < used_.size(); ++a) {
      w.spectra.emplace_back(used_[a] || used_high_[a] ? fftw_alloc_complex(spectrum) : nullptr);
      w.low_spectra.emplace_back(used_low_[a] ? fftw_alloc_complex(spectrum) : nullptr);
    }
    if (!w.real || !w.sum) throw std::bad_alloc();
    w.length = length;
  }
  auto& slot = plans_[length];
  if (!slot) {
    auto p = std::make_unique<Plans>();
    const unsigned flags = (planning_ == FftPlanning::measure ? FFTW_MEASURE : FFTW_ESTIMATE) | FFTW_DESTROY_INPUT;
    std::lock_guard<std::mutex> lock(fftw_planner_mutex());
    const int size = static_cast<int>(length);
    p->forward = fftw_plan_dft_r2c_1d(size, w.real.get(), w.sum.get(), flags);
    p->backward = fftw_plan_dft_c2r_1d(size, w.sum.get(), w.real.get(), flags);
    if (!p->forward || !p->backward) throw std::runtime_error("FFTW could not plan transforms of size " + std::to_string(length));
    slot = std::move(p);
  }
  return *slot;
}

void AggregationGain::fill_weighted(std::span<const double> n, std::size_t support) {
  for (std::size_t a = 0; a < weighted_.size(); ++a) {
    auto& u = weighted_[a];
    if (u.size() == 0) continue;
    const auto phi = kernel_.basis(a, support);
    u[0] = 0.0;
    for (std::size_t k = 1; k <= support; ++k) u[k] = phi[k] * n[k];
    for (std::size_t k = support + 1; k <= weighted_extent_; ++k) u[k] = 0.0;
  }
  weighted_extent_ = support;
}

std::size_t AggregationGain::compute(std::span<const double> n, std::size_t support, std::span<double> gain,
                                     AggregationMethod method) {
  support = std::min(support, max_size_);
  const std::size_t top = std::min(max_size_, 2 * support);
  if (!active() || support == 0) {
    std::fill(gain.begin(), gain.begin() + static_cast<std::ptrdiff_t>(top + 1), 0.0);
    return top;
  }
  fill_weighted(n, support);
  if (method == AggregationMethod::direct) {
    symmetric_direct(top, gain);
    if (!ordered_.empty()) ordered_direct(1, support + 1, top, gain);
    return top;
  }
  std::span<double> raw = raw_.span().first(top + 1);
  std::fill(raw.begin(), raw.end(), 0.0);
  // Round-off floor (header comment) from the 2-norms of the weighted vectors.
  std::vector<double> norms(weighted_.size(), 0.0);
  for (std::size_t a = 0; a < weighted_.size(); ++a) {
    double sq = 0.0;
    for (std::size_t k = 0; k <= support && weighted_[a].size() != 0; ++k) sq += weighted_[a][k] * weighted_[a][k];
    norms[a] = std::sqrt(sq);
  }
  double floor = 0.0;
  if (!pairs_.empty()) {
    symmetric_fft(support, top, raw);
    for (const Term& t : pairs_) floor += 0.5 * std::abs(t.weight) * norms[t.a] * norms[t.b];
  }
  if (!ordered_.empty()) {
    std::size_t depth = 0;
    ordered_fft(1, support + 1, top, raw, depth, 1);
    double ordered_floor = 0.0;
    for (const Term& t : ordered_) ordered_floor += std::abs(t.weight) * norms[t.a] * norms[t.b];
    floor += static_cast<double>(depth + 1) * ordered_floor;
  }
  floor *= 16.0 * std::numeric_limits<double>::epsilon();
  gain[0] = 0.0;
  if (top >= 1) gain[1] = 0.0;  // no pair sums to 1: exact zero instead of round-off
  for (std::size_t k = 2; k <= top; ++k) gain[k] = std::abs(raw[k]) < floor ? 0.0 : raw[k];
  return top;
}

void AggregationGain::symmetric_fft(std::size_t support, std::size_t top, std::span<double> raw) {
  // Linear convolution of sequences on 0..S, needed up to index min(2S, N): no wrap-around onto
  // those indices when L >= min(2S, N+S) + 1.
  const std::size_t length = transform_length(std::min(2 * support, max_size_ + support) + 1, max_size_);
  const Plans& plans = plans_for(length);
  Buffers& w = *buffers_;
  last_length_ = length;
  const std::size_t spectrum = length / 2 + 1;
  double* real = w.real.get();
  for (std::size_t a = 0; a < weighted_.size(); ++a) {
    if (!used_[a]) continue;
    std::copy(weighted_[a].data(), weighted_[a].data() + support + 1, real);
    std::fill(real + support + 1, real + length, 0.0);
    fftw_execute_dft_r2c(plans.forward, real, w.spectra[a].get());
  }
  fftw_complex* sum = w.sum.get();
  std::fill(&sum[0][0], &sum[0][0] + 2 * spectrum, 0.0);
  // 1/2 from the gain, 1/L from FFTW's unnormalised inverse.
  const double norm = 0.5 / static_cast<double>(length);
  for (const Term& pair : pairs_) {
    const fftw_complex* ua = w.spectra[pair.a].get();
    const fftw_complex* ub = w.spectra[pair.b].get();
    const double wt = pair.weight * norm;
    for (std::size_t q = 0; q < spectrum; ++q) {
      sum[q][0] += wt * (ua[q][0] * ub[q][0] - ua[q][1] * ub[q][1]);
      sum[q][1] += wt * (ua[q][0] * ub[q][1] + ua[q][1] * ub[q][0]);
    }
  }
  fftw_execute_dft_c2r(plans.backward, sum, real);
  for (std::size_t k = 0; k <= top; ++k) raw[k] += real[k];
}

// Pairs lo <= j < i < hi: the rectangle between the two halves by FFT, then each half.
void AggregationGain::ordered_fft(std::size_t lo, std::size_t hi, std::size_t top, std::span<double> raw,
                                  std::size_t& depth, std::size_t level) {
  if (hi - lo < 2 || 2 * lo + 1 > top) return;  // no pair, or every pair lands above N
  depth = std::max(depth, level);
  if (hi - lo <= ordered_direct_block) {
    ordered_direct(lo, hi, top, raw);
    return;
  }
  const std::size_t mid = lo + (hi - lo) / 2;
  ordered_rectangle(lo, mid, hi, top, raw);
  ordered_fft(lo, mid, top, raw, depth, level + 1);
  ordered_fft(mid, hi, top, raw, depth, level + 1);
}

// i in [mid, hi) (larger sizes, weighted by the ordered part's first index), j in [lo, mid).
void AggregationGain::ordered_rectangle(std::size_t lo, std::size_t mid, std::size_t hi, std::size_t top,
                                        std::span<double> raw) {
  const std::size_t nx = hi - mid, ny = mid - lo, base = lo + mid;
  if (base > top) return;
  const std::size_t count = std::min(nx + ny - 1, top - base + 1);  // outputs base .. base+count-1
  const std::size_t length = transform_length(nx + ny - 1, max_size_);
  const Plans& plans = plans_for(length);
  Buffers& w = *buffers_;
  const std::size_t spectrum = length / 2 + 1;
  double* real = w.real.get();
  for (std::size_t a = 0; a < weighted_.size(); ++a) {
    if (used_high_[a]) {
      std::copy(weighted_[a].data() + mid, weighted_[a].data() + hi, real);
      std::fill(real + nx, real + length, 0.0);
      fftw_execute_dft_r2c(plans.forward, real, w.spectra[a].get());
    }
    if (used_low_[a]) {
      std::copy(weighted_[a].data() + lo, weighted_[a].data() + mid, real);
      std::fill(real + ny, real + length, 0.0);
      fftw_execute_dft_r2c(plans.forward, real, w.low_spectra[a].get());
    }
  }
  fftw_complex* sum = w.sum.get();
  std::fill(&sum[0][0], &sum[0][0] + 2 * spectrum, 0.0);
  const double norm = 1.0 / static_cast<double>(length);
  for (const Term& t : ordered_) {
    const fftw_complex* ua = w.spectra[t.a].get();
    const fftw_complex* ub = w.low_spectra[t.b].get();
    const double wt = t.weight * norm;
    for (std::size_t q = 0; q < spectrum; ++q) {
      sum[q][0] += wt * (ua[q][0] * ub[q][0] - ua[q][1] * ub[q][1]);
      sum[q][1] += wt * (ua[q][0] * ub[q][1] + ua[q][1] * ub[q][0]);
    }
  }
  fftw_execute_dft_c2r(plans.backward, sum, real);
  for (std::size_t t = 0; t < count; ++t) raw[base + t] += real[t];
}

void AggregationGain::ordered_direct(std::size_t lo, std::size_t hi, std::size_t top, std::span<double> out) const {
  for (std::size_t i = lo + 1; i < hi; ++i) {
    for (std::size_t j = lo; j < i && i + j <= top; ++j) {
      double s = 0.0;
      for (const Term& t : ordered_) s += t.weight * weighted_[t.a][i] * weighted_[t.b][j];
      out[i + j] += s;
    }
  }
}

// Direct O(S^2) convolution for k <= top; symmetric pairs use the half sum.
void AggregationGain::symmetric_direct(std::size_t top, std::span<double> out) const {
  std::fill(out.begin(), out.begin() + static_cast<std::ptrdiff_t>(top + 1), 0.0);
  for (const Term& pair : pairs_) {
    const double* ua = weighted_[pair.a].data();
    const double* ub = weighted_[pair.b].data();
    const double w = 0.5 * pair.weight;
    for (std::size_t k = 2; k <= top; ++k) {
      double s0 = 0.0, s1 = 0.0, s2 = 0.0, s3 = 0.0;
      if (pair.a == pair.b) {
        // sum_{i=1}^{k-1} u_i u_{k-i} = 2 sum_{i < k/2} u_i u_{k-i} + [k even] u_{k/2}^2
        const std::size_t half = (k - 1) / 2;
        std::size_t i = 1;
        for (; i + 3 <= half; i += 4) {
          s0 += ua[i] * ua[k - i];
          s1 += ua[i + 1] * ua[k - i - 1];
          s2 += ua[i + 2] * ua[k - i - 2];
          s3 += ua[i + 3] * ua[k - i - 3];
        }
        for (; i <= half; ++i) s0 += ua[i] * ua[k - i];
        double s = 2.0 * ((s0 + s1) + (s2 + s3));
        if (k % 2 == 0) s += ua[k / 2] * ua[k / 2];
        out[k] += w * s;
      } else {
        std::size_t i = 1;
        for (; i + 3 <= k - 1; i += 4) {
          s0 += ua[i] * ub[k - i];
          s1 += ua[i + 1] * ub[k - i - 1];
          s2 += ua[i + 2] * ub[k - i - 2];
          s3 += ua[i + 3] * ub[k - i - 3];
        }
        for (; i <= k - 1; ++i) s0 += ua[i] * ub[k - i];
        out[k] += w * ((s0 + s1) + (s2 + s3));
      }
    }
  }
}

}  // namespace agglo::model
