#include "model/population_balance.hpp"

#include <fftw3.h>
#include <gsl/gsl_errno.h>
#include <gsl/gsl_odeiv2.h>

#include <algorithm>
#include <cmath>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <utility>

namespace agglo::model {
namespace {

[[noreturn]] void reject(const std::string& parameter, double value, const std::string& allowed) {
  std::ostringstream message;
  message << parameter << " = " << value << " is not allowed: " << allowed;
  throw std::invalid_argument(message.str());
}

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

}  // namespace

const AdditiveTableau& ark436l2sa_tableau() {
  // Kennedy & Carpenter 2003, Appl. Numer. Math. 44, 139, Table: ARK4(3)6L[2]SA (exact rationals).
  static const AdditiveTableau tableau = [] {
    AdditiveTableau t;
    t.stages = 6;
    t.order = 4;
    t.embedded_order = 3;
    t.c = {0.0, 1.0 / 2.0, 83.0 / 250.0, 31.0 / 50.0, 17.0 / 20.0, 1.0};
    t.explicit_a = {
        {},
        {1.0 / 2.0},
        {13861.0 / 62500.0, 6889.0 / 62500.0},
        {-116923316275.0 / 2393684061468.0, -2731218467317.0 / 15368042101831.0,
         9408046702089.0 / 11113171139209.0},
        {-451086348788.0 / 2902428689909.0, -2682348792572.0 / 7519795681897.0,
         12662868775082.0 / 11960479115383.0, 3355817975965.0 / 11060851509271.0},
        {647845179188.0 / 3216320057751.0, 73281519250.0 / 8382639484533.0, 552539513391.0 / 3454668386233.0,
         3354512671639.0 / 8306763924573.0, 4040.0 / 17871.0},
    };
    t.implicit_a = {
        {0.0},
        {1.0 / 4.0, 1.0 / 4.0},
        {8611.0 / 62500.0, -1743.0 / 31250.0, 1.0 / 4.0},
        {5012029.0 / 34652500.0, -654441.0 / 2922500.0, 174375.0 / 388108.0, 1.0 / 4.0},
        {15267082809.0 / 155376265600.0, -71443401.0 / 120774400.0, 730878875.0 / 902184768.0,
         2285395.0 / 8070912.0, 1.0 / 4.0},
        {82889.0 / 524892.0, 0.0, 15625.0 / 83664.0, 69875.0 / 102672.0, -2260.0 / 8211.0, 1.0 / 4.0},
    };
    t.b = {82889.0 / 524892.0, 0.0, 15625.0 / 83664.0, 69875.0 / 102672.0, -2260.0 / 8211.0, 1.0 / 4.0};
    t.b_hat = {4586570599.0 / 29645900160.0, 0.0,       178811875.0 / 945068544.0, 814220225.0 / 1159782912.0,
               -3700637.0 / 11593932.0,      61727.0 / 225920.0};
    // Pad the explicit rows to full length (zeros on and above the diagonal).
    for (std::size_t i = 0; i < t.stages; ++i) {
      t.explicit_a[i].resize(t.stages, 0.0);
      t.implicit_a[i].resize(t.stages, 0.0);
    }
    return t;
  }();
  return tableau;
}

Moments compute_moments(std::span<const double> n) {
  Moments m;
  for (std::size_t k = 1; k < n.size(); ++k) {
    const double kk = static_cast<double>(k);
    m.m0 += n[k];
    m.m1 += kk * n[k];
    m.m2 += kk * kk * n[k];
  }
  m.mean_size = m.m0 != 0.0 ? m.m1 / m.m0 : 0.0;
  m.mass_mean_size = m.m1 != 0.0 ? m.m2 / m.m1 : 0.0;
  return m;
}

std::vector<double> monodisperse_distribution(std::size_t max_size, double n0) {
  if (max_size < 1) reject("max_size", 0.0, "need at least one size class");
  if (!(n0 >= 0.0) || !std::isfinite(n0)) reject("n0", n0, "must be non-negative and finite");
  std::vector<double> n(max_size + 1, 0.0);
  n[1] = n0;
  return n;
}

struct PopulationBalanceSolver::Impl {
  PopulationBalanceProblem problem;
  std::size_t max_size = 0;
  std::vector<double> fixed_rate;  // N+1, zeros if none
  bool has_breakage = false;

  // Pairs (a <= b) of basis vectors with weight w: gain = 1/2 sum w conv(phi_a n, phi_b n).
  struct Pair {
    std::size_t a, b;
    double weight;
  };
  std::vector<Pair> pairs;
  std::vector<bool> basis_used;

  // FFT machinery (made on first use).
  FftPlanning planning;
  std::size_t fft_size = 0;
  RealBuffer fft_real;
  std::vector<ComplexBuffer> fft_spectra;
  ComplexBuffer fft_sum;
  fftw_plan forward = nullptr, backward = nullptr;

  // Work vectors.
  std::vector<std::vector<double>> weighted;  // phi_a n
  std::vector<double> gain, lambda, rate, breakage_flux, fragment_gain;
  std::vector<double> norms;  // |phi_a n|_2 of the last FFT evaluation
  std::vector<double> psi_by_size;  // Psi(k), from the scalar or the per-size vector

  Impl(PopulationBalanceProblem p, FftPlanning plan) : problem(std::move(p)), planning(plan) {
    const SeparableKernel& kernel = problem.kernel;
    max_size = kernel.max_size();
    if (max_size < 1) throw std::invalid_argument("PopulationBalanceProblem.kernel is empty: give a kernel with max_size >= 1");
    const double ps = problem.sticking_probability;
    if (!(ps >= 0.0 && ps <= 1.0)) reject("sticking_probability p_S", ps, "must lie in [0, 1]");
    const double psi = problem.collision_breakage_fraction;
    if (!(psi >= 0.0 && psi <= 1.0)) reject("collision_breakage_fraction Psi", psi, "must lie in [0, 1]");
    psi_by_size.assign(max_size + 1, psi);
    if (!problem.collision_breakage_fraction_by_size.empty()) {
      if (problem.collision_breakage_fraction_by_size.size() != max_size + 1)
        reject("collision_breakage_fraction_by_size size", static_cast<double>(problem.collision_breakage_fraction_by_size.size()),
               "must be max_size+1 = " + std::to_string(max_size + 1) + " (index = size) or empty");
      psi_by_size = problem.collision_breakage_fraction_by_size;
      for (std::size_t k = 2; k <= max_size; ++k)
        if (!(psi_by_size[k] >= 0.0 && psi_by_size[k] <= 1.0))
          reject("collision_breakage_fraction_by_size[" + std::to_string(k) + "]", psi_by_size[k], "must lie in [0, 1]");
    }
    psi_by_size[0] = 0.0;
    if (max_size >= 1) psi_by_size[1] = 0.0;
    fixed_rate.assign(max_size + 1, 0.0);
    if (!problem.fixed_breakage_rate.empty()) {
      if (problem.fixed_breakage_rate.size() != max_size + 1) {
        reject("fixed_breakage_rate size", static_cast<double>(problem.fixed_breakage_rate.size()),
               "must be max_size+1 = " + std::to_string(max_size + 1) + " (index = size) or empty");
      }
      for (std::size_t k = 0; k <= max_size; ++k) {
        const double f = problem.fixed_breakage_rate[k];
        if (!(f >= 0.0) || !std::isfinite(f)) {
          reject("fixed_breakage_rate[" + std::to_string(k) + "]", f, "must be non-negative and finite");
        }
        if (k <= 1 && f != 0.0) {
          reject("fixed_breakage_rate[" + std::to_string(k) + "]", f, "sizes 0 and 1 cannot break; must be 0");
        }
        fixed_rate[k] = f;
      }
    }
    has_breakage = std::any_of(psi_by_size.begin(), psi_by_size.end(), [](double x) { return x > 0.0; }) ||
                   std::any_of(fixed_rate.begin(), fixed_rate.end(), [](double f) { return f > 0.0; });
    if (has_breakage && !problem.fragments) {
      throw std::invalid_argument("PopulationBalanceProblem.fragments is null but breakage is on: give a fragment distribution");
    }

    const std::size_t m = kernel.basis_count();
    basis_used.assign(m, false);
    for (std::size_t a = 0; a < m; ++a) {
      for (std::size_t b = a; b < m; ++b) {
        const double c = kernel.coefficient(a, b);
        if (c == 0.0) continue;
        pairs.push_back({a, b, (a == b ? 1.0 : 2.0) * c * ps});
        basis_used[a] = basis_used[b] = true;
      }
    }
    weighted.assign(m, std::vector<double>(max_size + 1, 0.0));
    gain.assign(max_size + 1, 0.0);
    lambda.assign(max_size + 1, 0.0);
    rate.assign(max_size + 1, 0.0);
    breakage_flux.assign(max_size + 1, 0.0);
    fragment_gain.assign(max_size + 1, 0.0);
  }

  ~Impl() {
    std::lock_guard<std::mutex> lock(fftw_planner_mutex());
    if (forward) fftw_destroy_plan(forward);
    if (backward) fftw_destroy_plan(backward);
  }

  void make_fft_plans() {
    if (forward) return;
    fft_size = fast_fft_size(2 * max_size + 1);
    const std::size_t spectrum = fft_size / 2 + 1;
    fft_real.reset(fftw_alloc_real(fft_size));
    fft_sum.reset(fftw_alloc_complex(spectrum));
    fft_spectra.clear();
    for (std::size_t a = 0; a < basis_used.size(); ++a) {
      fft_spectra.emplace_back(basis_used[a] ? fftw_alloc_complex(spectrum) : nullptr);
    }
    if (!fft_real || !fft_sum) throw std::bad_alloc();
    const unsigned flags = (planning == FftPlanning::measure ? FFTW_MEASURE : FFTW_ESTIMATE) | FFTW_DESTROY_INPUT;
    std::lock_guard<std::mutex> lock(fftw_planner_mutex());
    const int size = static_cast<int>(fft_size);
    forward = fftw_plan_dft_r2c_1d(size, fft_real.get(), fft_sum.get(), flags);
    backward = fftw_plan_dft_c2r_1d(size, fft_sum.get(), fft_real.get(), flags);
    if (!forward || !backward) throw std::runtime_error("FFTW could not plan transforms of size " + std::to_string(fft_size));
  }

  void fill_weighted(std::span<const double> n) {
    for (std::size_t a = 0; a < weighted.size(); ++a) {
      if (!basis_used[a]) continue;
      const auto& phi = problem.kernel.basis(a);
      auto& u = weighted[a];
      u[0] = 0.0;
      for (std::size_t k = 1; k <= max_size; ++k) u[k] = phi[k] * n[k];
    }
  }

  void gain_fft(std::span<double> out) {
    make_fft_plans();
    const std::size_t spectrum = fft_size / 2 + 1;
    double* real = fft_real.get();
    norms.assign(weighted.size(), 0.0);
    for (std::size_t a = 0; a < weighted.size(); ++a) {
      if (!basis_used[a]) continue;
      double sq = 0.0;
      for (double v : weighted[a]) sq += v * v;
      norms[a] = std::sqrt(sq);
      std::copy(weighted[a].begin(), weighted[a].end(), real);
      std::fill(real + max_size + 1, real + fft_size, 0.0);
      fftw_execute_dft_r2c(forward, real, fft_spectra[a].get());
    }
    fftw_complex* sum = fft_sum.get();
    std::fill(&sum[0][0], &sum[0][0] + 2 * spectrum, 0.0);
    // 1/2 from the gain, 1/L from FFTW's unnormalised inverse.
    const double norm = 0.5 / static_cast<double>(fft_size);
    for (const Pair& pair : pairs) {
      const fftw_complex* ua = fft_spectra[pair.a].get();
      const fftw_complex* ub = fft_spectra[pair.b].get();
      const double w = pair.weight * norm;
      for (std::size_t q = 0; q < spectrum; ++q) {
        sum[q][0] += w * (ua[q][0] * ub[q][0] - ua[q][1] * ub[q][1]);
        sum[q][1] += w * (ua[q][0] * ub[q][1] + ua[q][1] * ub[q][0]);
      }
    }
    fftw_execute_dft_c2r(backward, sum, real);
    // Round-off floor of the FFT convolution: |error_k| <~ eps sum |w/2| |u_a|_2 |u_b|_2 (measured
    // ~3e-16 of that bound for N = 2^12..2^15). Values below 16x the floor are noise, not gain:
    // they are set to zero so that empty size classes stay exactly empty. Left in, the noise is
    // amplified along the size axis by the explicit upward transfer at stiff sizes, and at large N
    // it pins the time step to the loss rate of the largest (empty) sizes.
    double floor = 0.0;
    for (const Pair& pair : pairs) floor += 0.5 * std::abs(pair.weight) * norms[pair.a] * norms[pair.b];
    floor *= 16.0 * std::numeric_limits<double>::epsilon();
    out[0] = 0.0;
    if (max_size >= 1) out[1] = 0.0;  // no pair sums to 1: exact zero instead of round-off
    for (std::size_t k = 2; k <= max_size; ++k) out[k] = std::abs(real[k]) < floor ? 0.0 : real[k];
  }

  // Direct O(N^2) convolution; symmetric pairs use the half sum.
  void gain_direct(std::span<double> out) {
    std::fill(out.begin(), out.end(), 0.0);
    for (const Pair& pair : pairs) {
      const double* ua = weighted[pair.a].data();
      const double* ub = weighted[pair.b].data();
      const double w = 0.5 * pair.weight;
      for (std::size_t k = 2; k <= max_size; ++k) {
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

  // Gain into `out`, collision frequency into `lambda`; returns the lost-mass rate computed from
  // the exact identity sum_k k (gain_k - p_S lambda_k n_k) + lost = 0 over the untruncated system:
  // lost = sum_k k p_S lambda_k n_k - sum_{k<=N} k gain_k.
  double aggregation(std::span<const double> n, std::span<double> out, AggregationMethod method) {
    if (n.size() != max_size + 1) {
      reject("population vector length", static_cast<double>(n.size()), "must be max_size+1 = " + std::to_string(max_size + 1));
    }
    problem.kernel.collision_frequency(n, lambda);
    if (pairs.empty()) {
      std::fill(out.begin(), out.end(), 0.0);
      return 0.0;
    }
    fill_weighted(n);
    if (method == AggregationMethod::fft) {
      gain_fft(out);
    } else {
      gain_direct(out);
    }
    const double ps = problem.sticking_probability;
    double removed = 0.0, formed = 0.0;
    for (std::size_t k = 1; k <= max_size; ++k) {
      const double kk = static_cast<double>(k);
      removed += kk * ps * lambda[k] * n[k];
      formed += kk * out[k];
    }
    return removed - formed;
  }

  // f_br(k) from the current lambda.
  void breakage_rates(std::span<double> f) const {
    f[0] = 0.0;
    if (max_size >= 1) f[1] = 0.0;
    for (std::size_t k = 2; k <= max_size; ++k) f[k] = fixed_rate[k] + psi_by_size[k] * lambda[k];
  }

  // Full right-hand side; leaves lambda and rate (f_br) of n in the work vectors.
  double evaluate(std::span<const double> n, std::span<double> dndt, AggregationMethod method) {
    const double lost_rate = aggregation(n, gain, method);
    const double ps = problem.sticking_probability;
    breakage_rates(rate);
    if (has_breakage) {
      for (std::size_t k = 0; k <= max_size; ++k) breakage_flux[k] = rate[k] * n[k];
      problem.fragments->breakage_gain(breakage_flux, fragment_gain);
    }
    dndt[0] = 0.0;
    for (std::size_t k = 1; k <= max_size; ++k) {
      double d = gain[k] - ps * lambda[k] * n[k];
      if (has_breakage) d += fragment_gain[k] - breakage_flux[k];
      dndt[k] = d;
    }
    return lost_rate;
  }
};

PopulationBalanceSolver::PopulationBalanceSolver(PopulationBalanceProblem problem, FftPlanning planning)
    : impl_(std::make_unique<Impl>(std::move(problem), planning)) {}
PopulationBalanceSolver::~PopulationBalanceSolver() = default;
PopulationBalanceSolver::PopulationBalanceSolver(PopulationBalanceSolver&&) noexcept = default;
PopulationBalanceSolver& PopulationBalanceSolver::operator=(PopulationBalanceSolver&&) noexcept = default;

std::size_t PopulationBalanceSolver::max_size() const { return impl_->max_size; }
const PopulationBalanceProblem& PopulationBalanceSolver::problem() const { return impl_->problem; }

double PopulationBalanceSolver::rhs(std::span<const double> n, std::span<double> dndt, AggregationMethod method) {
  if (dndt.size() != impl_->max_size + 1) {
    reject("dndt length", static_cast<double>(dndt.size()), "must be max_size+1 = " + std::to_string(impl_->max_size + 1));
  }
  return impl_->evaluate(n, dndt, method);
}

double PopulationBalanceSolver::aggregation_gain(std::span<const double> n, std::span<double> gain,
                                                 AggregationMethod method) {
  if (gain.size() != impl_->max_size + 1) {
    reject("gain length", static_cast<double>(gain.size()), "must be max_size+1 = " + std::to_string(impl_->max_size + 1));
  }
  return impl_->aggregation(n, gain, method);
}

std::vector<double> PopulationBalanceSolver::breakage_rate(std::span<const double> n) const {
  if (n.size() != impl_->max_size + 1) {
    reject("population vector length", static_cast<double>(n.size()),
           "must be max_size+1 = " + std::to_string(impl_->max_size + 1));
  }
  std::vector<double> lambda(impl_->max_size + 1), f(impl_->max_size + 1);
  impl_->problem.kernel.collision_frequency(n, lambda);
  for (std::size_t k = 2; k <= impl_->max_size; ++k) f[k] = impl_->fixed_rate[k] + impl_->psi_by_size[k] * lambda[k];
  return f;
}

PopulationRates PopulationBalanceSolver::rates(std::span<const double> n, AggregationMethod method) {
  Impl& s = *impl_;
  const std::size_t size = s.max_size + 1;
  PopulationRates r;
  r.dndt.assign(size, 0.0);
  r.lost_mass_rate = s.evaluate(n, r.dndt, method);
  r.aggregation_gain = s.gain;
  r.collision_frequency = s.lambda;
  r.breakage_rate = s.rate;
  r.aggregation_loss.assign(size, 0.0);
  r.breakage_loss.assign(size, 0.0);
  r.breakage_gain.assign(size, 0.0);
  r.collision_breakage_rate.assign(size, 0.0);
  const double ps = s.problem.sticking_probability;
  for (std::size_t k = 1; k <= s.max_size; ++k) {
    r.aggregation_loss[k] = ps * s.lambda[k] * n[k];
    r.breakage_loss[k] = s.rate[k] * n[k];
    if (s.has_breakage) r.breakage_gain[k] = s.fragment_gain[k];
    if (k >= 2) r.collision_breakage_rate[k] = s.psi_by_size[k] * s.lambda[k];
    r.collision_rate += 0.5 * s.lambda[k] * n[k];
  }
  return r;
}

namespace {

void validate_state(const PopulationState& state, std::size_t max_size, double t_end) {
  if (state.n.size() != max_size + 1) {
    reject("PopulationState.n length", static_cast<double>(state.n.size()),
           "must be max_size+1 = " + std::to_string(max_size + 1));
  }
  double largest = 0.0;
  for (std::size_t k = 0; k <= max_size; ++k) {
    if (!std::isfinite(state.n[k])) reject("PopulationState.n[" + std::to_string(k) + "]", state.n[k], "must be finite");
    largest = std::max(largest, std::abs(state.n[k]));
  }
  // Round-off negatives of a previous run (bounded by its atol) are accepted on restart.
  for (std::size_t k = 1; k <= max_size; ++k) {
    if (state.n[k] < -1e-6 * largest) {
      reject("PopulationState.n[" + std::to_string(k) + "]", state.n[k], "number densities must be non-negative");
    }
  }
  if (!std::isfinite(state.time)) reject("PopulationState.time", state.time, "must be finite");
  if (!std::isfinite(state.lost_mass)) reject("PopulationState.lost_mass", state.lost_mass, "must be finite");
  if (!(t_end >= state.time) || !std::isfinite(t_end)) {
    reject("t_end", t_end, "must be finite and not before the state's time " + std::to_string(state.time));
  }
}

void validate_options(const IntegratorOptions& o) {
  if (!(o.rtol > 0.0) || !(o.rtol < 1.0)) reject("rtol", o.rtol, "must lie in (0, 1)");
  if (std::isnan(o.atol) || std::isinf(o.atol)) reject("atol", o.atol, "must be finite (negative: automatic)");
  if (!(o.initial_step >= 0.0) || std::isinf(o.initial_step)) reject("initial_step", o.initial_step, "must be >= 0 and finite (0: automatic)");
  if (!(o.max_step > 0.0)) reject("max_step", o.max_step, "must be positive");
  if (o.max_steps < 1) reject("max_steps", 0.0, "must be at least 1");
  if (o.extrapolation_order < 2 || o.extrapolation_order > 8) {
    reject("extrapolation_order", static_cast<double>(o.extrapolation_order), "must lie in 2..8");
  }
}

struct Bookkeeping {
  IntegrationStatistics stats;
  double initial_mass = 0.0;
  void record_mass(const PopulationState& s) {
    const double m1 = compute_moments(s.n).m1;
    const double error = initial_mass != 0.0 ? std::abs(m1 + s.lost_mass - initial_mass) / initial_mass : 0.0;
    stats.max_mass_error = std::max(stats.max_mass_error, error);
    stats.mass_error = error;
    stats.final_m1 = m1;
    stats.final_lost_mass = s.lost_mass;
    for (std::size_t k = 1; k < s.n.size(); ++k) stats.most_negative = std::min(stats.most_negative, s.n[k]);
  }
  void record_step(double h) {
    if (stats.accepted_steps == 0) {
      stats.first_step = h;
      stats.smallest_step = h;
      stats.largest_step = h;
    }
    ++stats.accepted_steps;
    stats.last_step = h;
    stats.smallest_step = std::min(stats.smallest_step, h);
    stats.largest_step = std::max(stats.largest_step, h);
  }
};

// Output times inside [t0, t_end], ascending, duplicates removed.
std::vector<double> pending_outputs(const std::vector<double>& output_times, double t0, double t_end) {
  std::vector<double> out;
  for (double t : output_times) {
    if (std::isnan(t)) reject("output time", t, "must be a number");
    if (t >= t0 && t <= t_end) out.push_back(t);
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

// GSL adaptor for the explicit path: y = (n_1..n_N, lost).
struct GslContext {
  PopulationBalanceSolver* solver;
  AggregationMethod method;
  std::vector<double> n, dndt;
  std::size_t calls = 0;
};

int gsl_rhs(double, const double y[], double dydt[], void* params) {
  auto* c = static_cast<GslContext*>(params);
  const std::size_t max_size = c->n.size() - 1;
  std::copy(y, y + max_size, c->n.begin() + 1);
  const double lost_rate = c->solver->rhs(c->n, c->dndt, c->method);
  std::copy(c->dndt.begin() + 1, c->dndt.end(), dydt);
  dydt[max_size] = lost_rate;
  ++c->calls;
  return GSL_SUCCESS;
}

}  // namespace

IntegrationStatistics PopulationBalanceSolver::integrate(PopulationState& state, double t_end,
                                                         const IntegratorOptions& options,
                                                         const std::vector<double>& output_times,
                                                         const OutputCallback& on_output,
                                                         const ProgressCallback& on_progress) {
  Impl& s = *impl_;
  const std::size_t max_size = s.max_size;
  validate_state(state, max_size, t_end);
  validate_options(options);
  state.n[0] = 0.0;

  const double n_max = *std::max_element(state.n.begin(), state.n.end());
  double atol = options.atol;
  if (atol < 0.0) atol = std::max(options.rtol * 1e-4, 1e-14) * std::max(n_max, std::numeric_limits<double>::min());
  const double rtol = options.rtol;

  Bookkeeping book;
  book.initial_mass = compute_moments(state.n).m1 + state.lost_mass;
  book.stats.initial_mass = book.initial_mass;
  book.stats.atol = atol;
  book.record_mass(state);
  book.stats.max_mass_error = 0.0;

  const std::vector<double> outputs = pending_outputs(output_times, state.time, t_end);
  std::size_t next_output = 0;
  auto emit_outputs_at_current_time = [&] {
    while (next_output < outputs.size() && outputs[next_output] <= state.time) {
      if (on_output) on_output(state);
      ++next_output;
    }
  };
  emit_outputs_at_current_time();

  const double t0 = state.time;
  auto progress = [&](double h) {
    if (!on_progress) return true;
    IntegrationProgress p{state.time, t0, t_end, h, book.stats.accepted_steps, book.stats.rejected_steps};
    return on_progress(p);
  };

  // Next time the integrator must land on exactly.
  auto next_stop = [&] { return next_output < outputs.size() ? outputs[next_output] : t_end; };

  if (options.scheme == TimeScheme::explicit_rk8pd) {
    GslContext context{this, options.aggregation, state.n, std::vector<double>(max_size + 1, 0.0), 0};
    gsl_odeiv2_system system{gsl_rhs, nullptr, max_size + 1, &context};
    std::unique_ptr<gsl_odeiv2_step, decltype(&gsl_odeiv2_step_free)> step(
        gsl_odeiv2_step_alloc(gsl_odeiv2_step_rk8pd, max_size + 1), &gsl_odeiv2_step_free);
    std::unique_ptr<gsl_odeiv2_control, decltype(&gsl_odeiv2_control_free)> control(
        gsl_odeiv2_control_y_new(atol, rtol), &gsl_odeiv2_control_free);
    std::unique_ptr<gsl_odeiv2_evolve, decltype(&gsl_odeiv2_evolve_free)> evolve(
        gsl_odeiv2_evolve_alloc(max_size + 1), &gsl_odeiv2_evolve_free);
    std::vector<double> y(max_size + 1);
    std::copy(state.n.begin() + 1, state.n.end(), y.begin());
    y[max_size] = state.lost_mass;
    double t = state.time;
    double h = options.initial_step > 0.0 ? options.initial_step : std::max((t_end - t) * 1e-6, 1e-300);
    while (t < t_end) {
      const double stop = next_stop();
      const int status = gsl_odeiv2_evolve_apply(evolve.get(), control.get(), step.get(), &system, &t, stop, &h, y.data());
      if (status != GSL_SUCCESS) throw std::runtime_error(std::string("GSL rk8pd failed: ") + gsl_strerror(status));
      h = std::min(h, options.max_step);
      std::copy(y.begin(), y.begin() + static_cast<std::ptrdiff_t>(max_size), state.n.begin() + 1);
      state.lost_mass = y[max_size];
      state.time = t;
      book.stats.accepted_steps = evolve->count - evolve->failed_steps;
      book.stats.rejected_steps = evolve->failed_steps;
      book.stats.last_step = evolve->last_step;
      book.record_mass(state);
      emit_outputs_at_current_time();
      if (!progress(h)) {
        book.stats.stopped_by_callback = true;
        break;
      }
      if (evolve->count >= options.max_steps) {
        throw std::runtime_error("population balance: more than max_steps = " + std::to_string(options.max_steps) + " steps");
      }
    }
    book.stats.rhs_evaluations = context.calls;
    book.stats.time_reached = state.time;
    book.stats.completed = state.time >= t_end;
    return book.stats;
  }

  // ---- IMEX ARK4(3)6L[2]SA ----
  const AdditiveTableau& tab = ark436l2sa_tableau();
  const std::size_t stages = tab.stages;
  const std::size_t len = max_size + 1;
  const double ps = s.problem.sticking_probability;
  // Stage derivatives: explicit and implicit parts for n (len) and for lost mass (explicit only).
  std::vector<std::vector<double>> fe(stages, std::vector<double>(len)), fi(stages, std::vector<double>(len));
  std::vector<double> fe_lost(stages, 0.0);
  std::vector<double> stage(len), rhs_vec(len), dndt(len), y_new(len), error(len);
  std::vector<double> decay(len), frozen_rate(len), flux(len);
  std::vector<double> f0(len);  // f(y_n), reused across a rejected step
  double f0_lost = 0.0;
  bool have_f0 = false;

  auto full_rhs = [&](std::span<const double> n, std::span<double> out) {
    ++book.stats.rhs_evaluations;
    return s.evaluate(n, out, options.aggregation);
  };
  // A* x with the frozen decay d* and breakage rate F*: d*_k x_k - sum_{i>k} b(k|i) F*_i x_i.
  auto apply_frozen = [&](std::span<const double> x, std::span<double> out) {
    for (std::size_t k = 0; k < len; ++k) out[k] = decay[k] * x[k];
    if (s.has_breakage) {
      for (std::size_t k = 0; k < len; ++k) flux[k] = frozen_rate[k] * x[k];
      double running = 0.0;
      for (std::size_t k = max_size; k >= 1; --k) out[k] -= s.problem.fragments->sweep_gain(k, flux, running);
    }
    out[0] = 0.0;
  };
  // Solves (I + hg A*) x = r by back substitution from the largest size down.
  auto solve_frozen = [&](double hg, std::span<const double> r, std::span<double> x) {
    ++book.stats.implicit_solves;
    double running = 0.0;
    for (std::size_t k = max_size; k >= 1; --k) {
      double g = 0.0;
      if (s.has_breakage) g = s.problem.fragments->sweep_gain(k, flux, running);
      x[k] = (r[k] + hg * g) / (1.0 + hg * decay[k]);
      if (s.has_breakage) flux[k] = frozen_rate[k] * x[k];
    }
    x[0] = 0.0;
  };
  auto error_scale = [&](double a, double b) { return atol + rtol * std::max(std::abs(a), std::abs(b)); };

  // Extrapolation tables (only for the extrapolated IMEX Euler scheme).
  const std::size_t extrapolation_order = options.extrapolation_order;
  std::vector<std::vector<std::vector<double>>> table;
  std::vector<std::vector<double>> table_lost;
  std::vector<double> gain_work(len), f0_gain(len), f0_decay(len), f0_rate(len);
  if (options.scheme == TimeScheme::imex_euler_extrapolation) {
    table.assign(extrapolation_order, std::vector<std::vector<double>>(extrapolation_order, std::vector<double>(len)));
    table_lost.assign(extrapolation_order, std::vector<double>(extrapolation_order, 0.0));
  }
  // Aggregation gain and frozen removal operator at y (into gain_work, decay, frozen_rate).
  auto freeze_at = [&](std::span<const double> y) {
    ++book.stats.rhs_evaluations;
    s.aggregation(y, gain_work, options.aggregation);
    s.breakage_rates(s.rate);
    for (std::size_t k = 0; k < len; ++k) {
      decay[k] = ps * s.lambda[k] + s.rate[k];
      frozen_rate[k] = s.rate[k];
    }
  };

  double h = options.initial_step;
  double t_span = t_end - state.time;
  if (t_span == 0.0) {
    book.stats.completed = true;
    book.stats.time_reached = state.time;
    return book.stats;
  }
  const double q = options.scheme == TimeScheme::imex_euler_extrapolation
                       ? static_cast<double>(extrapolation_order)
                       : static_cast<double>(tab.embedded_order + 1);
  double previous_error = 1.0;
  bool last_rejected = false;

  while (state.time < t_end) {
    if (book.stats.accepted_steps + book.stats.rejected_steps >= options.max_steps) {
      throw std::runtime_error("population balance: more than max_steps = " + std::to_string(options.max_steps) +
                               " steps before t = " + std::to_string(t_end) + " (reached t = " + std::to_string(state.time) + ")");
    }
    if (!have_f0) {
      f0_lost = full_rhs(state.n, f0);
      for (std::size_t k = 0; k < len; ++k) {
        decay[k] = ps * s.lambda[k] + s.rate[k];
        frozen_rate[k] = s.rate[k];
      }
      f0_gain = s.gain;
      f0_decay = decay;
      f0_rate = frozen_rate;
      have_f0 = true;
    }
    if (options.scheme != TimeScheme::imex_euler_extrapolation) {
      decay = f0_decay;  // a rejected ARK step reuses the operator frozen at y_n
      frozen_rate = f0_rate;
    }
    if (h <= 0.0) {
      // Hairer, Norsett & Wanner, Solving ODEs I, Sec. II.4: h0 = 0.01 |y0| / |f(y0)| in the error norm.
      double d0 = 0.0, d1 = 0.0;
      for (std::size_t k = 1; k < len; ++k) {
        const double sc = error_scale(state.n[k], state.n[k]);
        d0 = std::max(d0, std::abs(state.n[k]) / sc);
        d1 = std::max(d1, std::abs(f0[k]) / sc);
      }
      h = (d0 < 1e-5 || d1 < 1e-5) ? 1e-6 * t_span : 0.01 * d0 / d1;
    }
    h = std::min(h, options.max_step);
    const double stop = next_stop();
    double step = h;
    bool lands = false;
    if (state.time + step >= stop - 1e-12 * std::abs(stop)) {
      step = stop - state.time;
      lands = true;
    }
    if (!(step > 1e-15 * std::max(std::abs(state.time), t_span))) {
      throw std::runtime_error("population balance: step size underflow at t = " + std::to_string(state.time) +
                               " (h = " + std::to_string(step) + ")");
    }

    double err = 0.0, min_value = 0.0, lost_increment = 0.0;
    if (options.scheme == TimeScheme::imex_euler_extrapolation) {
      // Linearly implicit IMEX Euler, (I + hs A(y)) y' = y + hs G(y) (G: aggregation gain), on
      // j = 1..K equal substeps, extrapolated by Aitken-Neville (error expansion in powers of h).
      // Every base value is positive and exactly mass-conserving; the substeps re-freeze A.
      const std::size_t order = extrapolation_order;
      for (std::size_t j = 1; j <= order; ++j) {
        const double hs = step / static_cast<double>(j);
        std::vector<double>& y = table[j - 1][0];
        y = state.n;
        double lost = 0.0;
        for (std::size_t m = 0; m < j; ++m) {
          if (m == 0) {
            std::copy(f0_gain.begin(), f0_gain.end(), gain_work.begin());
            std::copy(f0_decay.begin(), f0_decay.end(), decay.begin());
            std::copy(f0_rate.begin(), f0_rate.end(), frozen_rate.begin());
          } else {
            freeze_at(y);
          }
          for (std::size_t k = 0; k < len; ++k) rhs_vec[k] = y[k] + hs * gain_work[k];
          solve_frozen(hs, rhs_vec, stage);
          double removed = 0.0, formed = 0.0;
          for (std::size_t k = 1; k < len; ++k) {
            const double kk = static_cast<double>(k);
            removed += kk * (decay[k] - frozen_rate[k]) * stage[k];
            formed += kk * gain_work[k];
          }
          lost += hs * (removed - formed);
          y.swap(stage);
        }
        table_lost[j - 1][0] = lost;
        for (std::size_t l = 1; l < j; ++l) {
          const double ratio = static_cast<double>(j) / static_cast<double>(j - l) - 1.0;
          const std::vector<double>& a = table[j - 1][l - 1];
          const std::vector<double>& b = table[j - 2][l - 1];
          std::vector<double>& out = table[j - 1][l];
          for (std::size_t k = 0; k < len; ++k) out[k] = a[k] + (a[k] - b[k]) / ratio;
          table_lost[j - 1][l] = table_lost[j - 1][l - 1] + (table_lost[j - 1][l - 1] - table_lost[j - 2][l - 1]) / ratio;
        }
      }
      const std::vector<double>& best = table[order - 1][order - 1];
      const std::vector<double>& lower = table[order - 1][order - 2];
      for (std::size_t k = 0; k < len; ++k) {
        y_new[k] = best[k];
        if (k >= 1) {
          err = std::max(err, std::abs(best[k] - lower[k]) / error_scale(state.n[k], best[k]));
          min_value = std::min(min_value, best[k]);
        }
      }
      lost_increment = table_lost[order - 1][order - 1] / step;
    } else {
      // Stage 0 is y_n itself (explicit first stage of the ESDIRK).
      apply_frozen(state.n, fi[0]);
      for (std::size_t k = 0; k < len; ++k) {
        fi[0][k] = -fi[0][k];
        fe[0][k] = f0[k] - fi[0][k];
      }
      fe_lost[0] = f0_lost;
      for (std::size_t i = 1; i < stages; ++i) {
        for (std::size_t k = 0; k < len; ++k) {
          double acc = 0.0;
          for (std::size_t j = 0; j < i; ++j) acc += tab.explicit_a[i][j] * fe[j][k] + tab.implicit_a[i][j] * fi[j][k];
          rhs_vec[k] = state.n[k] + step * acc;
        }
        solve_frozen(step * tab.implicit_a[i][i], rhs_vec, stage);
        const double lost_rate = full_rhs(stage, dndt);
        apply_frozen(stage, fi[i]);
        for (std::size_t k = 0; k < len; ++k) {
          fi[i][k] = -fi[i][k];
          fe[i][k] = dndt[k] - fi[i][k];
        }
        fe_lost[i] = lost_rate;
      }
      // Solution and embedded error; both tableaus share b, so sum b (fe + fi) = sum b f.
      for (std::size_t k = 0; k < len; ++k) {
        double inc = 0.0, diff = 0.0;
        for (std::size_t j = 0; j < stages; ++j) {
          const double f = fe[j][k] + fi[j][k];
          inc += tab.b[j] * f;
          diff += (tab.b[j] - tab.b_hat[j]) * f;
        }
        y_new[k] = state.n[k] + step * inc;
        error[k] = step * diff;
        if (k >= 1) {
          err = std::max(err, std::abs(error[k]) / error_scale(state.n[k], y_new[k]));
          min_value = std::min(min_value, y_new[k]);
        }
      }
      for (std::size_t j = 0; j < stages; ++j) lost_increment += tab.b[j] * fe_lost[j];
    }

    if (!std::isfinite(err) || err > 1.0) {
      ++book.stats.rejected_steps;
      const double factor = std::isfinite(err) ? std::max(0.2, 0.9 * std::pow(err, -1.0 / q)) : 0.1;
      h = step * factor;
      last_rejected = true;
      continue;
    }
    if (min_value < -atol) {
      ++book.stats.rejected_steps;
      ++book.stats.negativity_rejections;
      h = 0.25 * step;
      last_rejected = true;
      continue;
    }

    // Accept.
    state.n.swap(y_new);
    state.n[0] = 0.0;
    state.lost_mass += step * lost_increment;
    state.time = lands ? stop : state.time + step;
    have_f0 = false;
    book.record_step(step);
    book.record_mass(state);

    // PI controller (Gustafsson 1991): exponents 0.7/q and 0.4/q; no growth right after a rejection.
    const double e = std::max(err, 1e-10);
    double factor = 0.9 * std::pow(e, -0.7 / q) * std::pow(previous_error, 0.4 / q);
    factor = std::clamp(factor, 0.2, 5.0);
    if (last_rejected) factor = std::min(factor, 1.0);
    previous_error = e;
    last_rejected = false;
    // A step shortened to land on an output time does not shrink the next proposal.
    h = lands ? std::max(step * factor, h) : step * factor;

    emit_outputs_at_current_time();
    if (!progress(step)) {
      book.stats.stopped_by_callback = true;
      break;
    }
  }
  book.stats.time_reached = state.time;
  book.stats.completed = state.time >= t_end;
  return book.stats;
}

}  // namespace agglo::model
