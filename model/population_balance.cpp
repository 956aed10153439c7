#include "model/population_balance.hpp"

#include <gsl/gsl_errno.h>
#include <gsl/gsl_odeiv2.h>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "model/zeroed_buffer.hpp"

namespace agglo::model {
namespace {

[[noreturn]] void reject(const std::string& parameter, double value, const std::string& allowed) {
  std::ostringstream message;
  message << parameter << " = " << value << " is not allowed: " << allowed;
  throw std::invalid_argument(message.str());
}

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

std::size_t occupied_size(std::span<const double> n) {
  std::size_t k = n.empty() ? 0 : n.size() - 1;
  while (k >= 1 && n[k] == 0.0) --k;
  return k;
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
  ZeroedBuffer fixed_rate;  // N+1, zeros if none
  double psi = 0.0;         // scalar Psi, or...
  bool psi_per_size = false;  // ...per-size Psi(k) from problem.collision_breakage_fraction_by_size
  bool has_breakage = false;
  std::unique_ptr<AggregationGain> aggregator;

  // Work vectors (N+1 entries each, touched only over the sizes in use).
  ZeroedBuffer gain, lambda, rate, breakage_flux, fragment_gain, rates_dndt;
  std::vector<double> tail;  // lambda_k = sum_m tail_m phi_m(k) above the last evaluation's support
  std::size_t bound = 0;     // occupied_bound()

  Impl(PopulationBalanceProblem p, FftPlanning planning) : problem(std::move(p)) {
    const SeparableKernel& kernel = problem.kernel;
    max_size = kernel.max_size();
    if (max_size < 1) throw std::invalid_argument("PopulationBalanceProblem.kernel is empty: give a kernel with max_size >= 1");
    const double ps = problem.sticking_probability;
    if (!(ps >= 0.0 && ps <= 1.0)) reject("sticking_probability p_S", ps, "must lie in [0, 1]");
    psi = problem.collision_breakage_fraction;
    if (!(psi >= 0.0 && psi <= 1.0)) reject("collision_breakage_fraction Psi", psi, "must lie in [0, 1]");
    has_breakage = psi > 0.0 && max_size >= 2;
    if (!problem.collision_breakage_fraction_by_size.empty()) {
      auto& by_size = problem.collision_breakage_fraction_by_size;
      if (by_size.size() != max_size + 1)
        reject("collision_breakage_fraction_by_size size", static_cast<double>(by_size.size()),
               "must be max_size+1 = " + std::to_string(max_size + 1) + " (index = size) or empty");
      for (std::size_t k = 2; k <= max_size; ++k)
        if (!(by_size[k] >= 0.0 && by_size[k] <= 1.0))
          reject("collision_breakage_fraction_by_size[" + std::to_string(k) + "]", by_size[k], "must lie in [0, 1]");
      by_size[0] = 0.0;
      by_size[1] = 0.0;
      psi_per_size = true;
      has_breakage = std::any_of(by_size.begin(), by_size.end(), [](double x) { return x > 0.0; });
    }
    fixed_rate = ZeroedBuffer(max_size + 1);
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
        if (f > 0.0) has_breakage = true;
      }
    }
    if (has_breakage && !problem.fragments) {
      throw std::invalid_argument("PopulationBalanceProblem.fragments is null but breakage is on: give a fragment distribution");
    }
    aggregator = std::make_unique<AggregationGain>(problem.kernel, ps, planning);
    bound = max_size;
    gain = ZeroedBuffer(max_size + 1);
    lambda = ZeroedBuffer(max_size + 1);
    rate = ZeroedBuffer(max_size + 1);
    breakage_flux = ZeroedBuffer(max_size + 1);
    fragment_gain = ZeroedBuffer(max_size + 1);
    rates_dndt = ZeroedBuffer(max_size + 1);
  }

  double psi_at(std::size_t k) const {
    if (k < 2) return 0.0;
    return psi_per_size ? problem.collision_breakage_fraction_by_size[k] : psi;
  }

  // Largest k <= bound with n_k != 0 (0 if none).
  static std::size_t occupied(std::span<const double> n, std::size_t bound) {
    std::size_t k = bound;
    while (k >= 1 && n[k] == 0.0) --k;
    return k;
  }

  // Gain into `out` (sizes 0..reach), collision frequency into `lambda` (0..reach) and the tail
  // weights of lambda above the support; reach = max(bound, min(N, 2 S)), S the largest occupied
  // size of n (n_j = 0 for j > bound is required). Returns the lost-mass rate from the exact
  // identity sum_k k (gain_k - p_S lambda_k n_k) + lost = 0 over the untruncated system:
  // lost = sum_k k p_S lambda_k n_k - sum_{k<=N} k gain_k.
  double aggregation(std::span<const double> n, std::span<double> out, AggregationMethod method, std::size_t& bound) {
    if (n.empty() || n.size() > max_size + 1) {
      reject("population vector length", static_cast<double>(n.size()), "must lie in [1, max_size+1 = " + std::to_string(max_size + 1) + "]");
    }
    const std::size_t support = occupied(n, std::min(bound, n.size() - 1));
    const std::size_t top = aggregator->compute(n, support, out, method);
    const std::size_t reach = std::max(bound, top);
    std::fill(out.begin() + static_cast<std::ptrdiff_t>(top + 1), out.begin() + static_cast<std::ptrdiff_t>(reach + 1), 0.0);
    problem.kernel.collision_frequency(n, lambda, support, reach);
    tail = problem.kernel.tail_weights(problem.kernel.basis_moments(n, support));
    bound = reach;
    const double ps = problem.sticking_probability;
    double removed = 0.0, formed = 0.0;
    for (std::size_t k = 1; k <= support; ++k) removed += static_cast<double>(k) * ps * lambda[k] * n[k];
    for (std::size_t k = 1; k <= top; ++k) formed += static_cast<double>(k) * out[k];
    return removed - formed;
  }

  // lambda_k above the support of the last evaluation's input, from its tail weights.
  double tail_lambda(const std::vector<double>& weights, std::size_t k) const {
    double sum = 0.0;
    for (std::size_t a = 0; a < weights.size(); ++a) {
      if (weights[a] != 0.0) sum += weights[a] * problem.kernel.basis(a, k)[k];
    }
    return sum;
  }

  // f_br(k) for k = 0..up_to from the current lambda.
  void breakage_rates(std::span<double> f, std::size_t up_to) const {
    f[0] = 0.0;
    if (up_to >= 1) f[1] = 0.0;
    for (std::size_t k = 2; k <= up_to; ++k) f[k] = fixed_rate[k] + psi_at(k) * lambda[k];
  }

  // Full right-hand side for sizes 0..bound (bound grows to the reach of the gain, see
  // aggregation()); leaves lambda and rate (f_br) of n in the work vectors. n may be shorter than
  // N+1: the sizes beyond it are empty.
  double evaluate(std::span<const double> n, std::span<double> dndt, AggregationMethod method, std::size_t& bound) {
    const double lost_rate = aggregation(n, gain, method, bound);
    const std::size_t reach = bound;
    const double ps = problem.sticking_probability;
    breakage_rates(rate, reach);
    auto n_at = [&](std::size_t k) { return k < n.size() ? n[k] : 0.0; };
    if (has_breakage) {
      for (std::size_t k = 0; k <= reach; ++k) breakage_flux[k] = rate[k] * n_at(k);
      problem.fragments->breakage_gain(breakage_flux.span().first(reach + 1), fragment_gain.span().first(reach + 1));
    }
    dndt[0] = 0.0;
    for (std::size_t k = 1; k <= reach; ++k) {
      double d = gain[k] - ps * lambda[k] * n_at(k);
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
std::size_t PopulationBalanceSolver::occupied_bound() const { return impl_->bound; }
const PopulationBalanceProblem& PopulationBalanceSolver::problem() const { return impl_->problem; }

double PopulationBalanceSolver::rhs(std::span<const double> n, std::span<double> dndt, AggregationMethod method) {
  if (dndt.size() != impl_->max_size + 1) {
    reject("dndt length", static_cast<double>(dndt.size()), "must be max_size+1 = " + std::to_string(impl_->max_size + 1));
  }
  std::size_t bound = impl_->max_size;
  return impl_->evaluate(n, dndt, method, bound);
}

double PopulationBalanceSolver::aggregation_gain(std::span<const double> n, std::span<double> gain,
                                                 AggregationMethod method) {
  if (gain.size() != impl_->max_size + 1) {
    reject("gain length", static_cast<double>(gain.size()), "must be max_size+1 = " + std::to_string(impl_->max_size + 1));
  }
  std::size_t bound = impl_->max_size;
  return impl_->aggregation(n, gain, method, bound);
}

std::vector<double> PopulationBalanceSolver::breakage_rate(std::span<const double> n) const {
  if (n.size() != impl_->max_size + 1) {
    reject("population vector length", static_cast<double>(n.size()),
           "must be max_size+1 = " + std::to_string(impl_->max_size + 1));
  }
  std::vector<double> lambda(impl_->max_size + 1), f(impl_->max_size + 1);
  impl_->problem.kernel.collision_frequency(n, lambda);
  for (std::size_t k = 2; k <= impl_->max_size; ++k) f[k] = impl_->fixed_rate[k] + impl_->psi_at(k) * lambda[k];
  return f;
}

PopulationRates PopulationBalanceSolver::rates(std::span<const double> n, AggregationMethod method) {
  return rates(n, method, impl_->max_size);
}

PopulationRates PopulationBalanceSolver::rates(std::span<const double> n, AggregationMethod method, std::size_t up_to) {
  Impl& s = *impl_;
  if (up_to < 1 || up_to > s.max_size) {
    reject("rates up_to", static_cast<double>(up_to), "must lie in [1, max_size = " + std::to_string(s.max_size) + "]");
  }
  if (n.empty() || n.size() > s.max_size + 1) {
    reject("population vector length", static_cast<double>(n.size()),
           "must lie in [1, max_size+1 = " + std::to_string(s.max_size + 1) + "]");
  }
  const std::size_t size = up_to + 1;
  ZeroedBuffer& work = s.rates_dndt;
  PopulationRates r;
  std::size_t bound = up_to;
  r.lost_mass_rate = s.evaluate(n, work, method, bound);
  auto first = [size](const ZeroedBuffer& v) { return std::vector<double>(v.data(), v.data() + size); };
  r.dndt = first(work);
  r.aggregation_gain = first(s.gain);
  r.collision_frequency = first(s.lambda);
  r.breakage_rate = first(s.rate);
  r.aggregation_loss.assign(size, 0.0);
  r.breakage_loss.assign(size, 0.0);
  r.breakage_gain.assign(size, 0.0);
  r.collision_breakage_rate.assign(size, 0.0);
  const double ps = s.problem.sticking_probability;
  for (std::size_t k = 1; k <= up_to; ++k) {
    const double nk = k < n.size() ? n[k] : 0.0;
    r.aggregation_loss[k] = ps * s.lambda[k] * nk;
    r.breakage_loss[k] = s.rate[k] * nk;
    if (s.has_breakage) r.breakage_gain[k] = s.fragment_gain[k];
    if (k >= 2) r.collision_breakage_rate[k] = s.psi_at(k) * s.lambda[k];
    r.collision_rate += 0.5 * s.lambda[k] * nk;
  }
  return r;
}

namespace {

void validate_state(const PopulationState& state, std::size_t max_size, double t_end) {
  if (state.n.empty() || state.n.size() > max_size + 1) {
    reject("PopulationState.n length", static_cast<double>(state.n.size()),
           "must lie in [1, max_size+1 = " + std::to_string(max_size + 1) + "]");
  }
  double largest = 0.0;
  for (std::size_t k = 0; k < state.n.size(); ++k) {
    if (!std::isfinite(state.n[k])) reject("PopulationState.n[" + std::to_string(k) + "]", state.n[k], "must be finite");
    largest = std::max(largest, std::abs(state.n[k]));
  }
  // Round-off negatives of a previous run (bounded by its atol) are accepted on restart.
  for (std::size_t k = 1; k < state.n.size(); ++k) {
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
  // n_k = 0 for k > bound.
  void record_mass(const PopulationState& s, std::size_t bound) {
    const std::span<const double> n = std::span<const double>(s.n).first(bound + 1);
    const double m1 = compute_moments(n).m1;
    const double error = initial_mass != 0.0 ? std::abs(m1 + s.lost_mass - initial_mass) / initial_mass : 0.0;
    stats.max_mass_error = std::max(stats.max_mass_error, error);
    stats.mass_error = error;
    stats.final_m1 = m1;
    stats.final_lost_mass = s.lost_mass;
    for (std::size_t k = 1; k < n.size(); ++k) stats.most_negative = std::min(stats.most_negative, n[k]);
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
  s.bound = occupied_size(state.n);

  const double n_max = *std::max_element(state.n.begin(), state.n.end());
  double atol = options.atol;
  if (atol < 0.0) atol = std::max(options.rtol * 1e-4, 1e-14) * std::max(n_max, std::numeric_limits<double>::min());
  const double rtol = options.rtol;

  Bookkeeping book;
  book.initial_mass = compute_moments(state.n).m1 + state.lost_mass;
  book.stats.initial_mass = book.initial_mass;
  book.stats.atol = atol;
  book.record_mass(state, s.bound);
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
    state.n.resize(max_size + 1, 0.0);  // GSL integrates every size
    s.bound = max_size;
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
      book.record_mass(state, max_size);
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
  // Every loop runs over sizes 0..hi only: hi bounds the occupied sizes of every vector in use
  // (the state, the stages, their derivatives). It starts at the largest occupied size and grows
  // with the reach of each aggregation gain (twice the occupied range, capped at N); entries above
  // hi are exactly zero and never touched, so the cost follows the occupied sizes (the work
  // arrays are ZeroedBuffers: their pages are not even mapped until used).
  const AdditiveTableau& tab = ark436l2sa_tableau();
  const std::size_t stages = tab.stages;
  const std::size_t len = max_size + 1;
  const double ps = s.problem.sticking_probability;
  std::size_t hi = s.bound;
  auto upto = [&](auto&& body) {
    for (std::size_t k = 0; k <= hi; ++k) body(k);
  };
  // A state shorter than N+1 is lengthened (zeros, doubling) to hold sizes 0..hi.
  auto cover = [&] {
    if (state.n.size() <= hi) state.n.resize(std::min(len, std::max(hi + 1, 2 * state.n.size())), 0.0);
  };
  // Stage derivatives: explicit and implicit parts for n (len) and for lost mass (explicit only).
  std::vector<ZeroedBuffer> fe, fi;
  for (std::size_t i = 0; i < stages; ++i) {
    fe.emplace_back(len);
    fi.emplace_back(len);
  }
  std::vector<double> fe_lost(stages, 0.0);
  ZeroedBuffer stage(len), rhs_vec(len), dndt(len), error(len), flux(len), f0(len), y_new(len);
  double f0_lost = 0.0;
  bool have_f0 = false;

  // The removal operator A* frozen at a state: decay d*_k = p_S lambda*_k + f*_k and breakage
  // rate f*_k, valid for sizes 0..extent; above, lambda* follows from the state's tail weights.
  struct Frozen {
    ZeroedBuffer decay, rate;
    std::vector<double> tail;
    std::size_t extent = 0;
  };
  Frozen frozen{ZeroedBuffer(len), ZeroedBuffer(len), {}, 0};
  auto freeze_last_evaluation = [&](Frozen& f, std::size_t reach) {
    for (std::size_t k = 0; k <= reach; ++k) {
      f.decay[k] = ps * s.lambda[k] + s.rate[k];
      f.rate[k] = s.rate[k];
    }
    f.tail = s.tail;
    f.extent = reach;
  };
  auto extend_frozen = [&](Frozen& f) {
    for (std::size_t k = f.extent + 1; k <= hi; ++k) {
      const double lambda = s.tail_lambda(f.tail, k);
      const double rate = k >= 2 ? s.fixed_rate[k] + s.psi_at(k) * lambda : 0.0;
      f.decay[k] = ps * lambda + rate;
      f.rate[k] = rate;
    }
    f.extent = std::max(f.extent, hi);
  };

  auto full_rhs = [&](std::span<const double> n, std::span<double> out) {
    ++book.stats.rhs_evaluations;
    const double lost = s.evaluate(n, out, options.aggregation, hi);
    cover();
    return lost;
  };
  // A* x with the frozen decay d* and breakage rate F*: d*_k x_k - sum_{i>k} b(k|i) F*_i x_i.
  auto apply_frozen = [&](std::span<const double> x, std::span<double> out) {
    extend_frozen(frozen);
    upto([&](std::size_t k) { out[k] = frozen.decay[k] * x[k]; });
    if (s.has_breakage) {
      upto([&](std::size_t k) { flux[k] = frozen.rate[k] * x[k]; });
      double running = 0.0;
      const std::span<const double> r = flux.span().first(hi + 1);
      for (std::size_t k = hi; k >= 1; --k) out[k] -= s.problem.fragments->sweep_gain(k, r, running);
    }
    out[0] = 0.0;
  };
  // Solves (I + hg A*) x = r by back substitution from the largest size down.
  auto solve_frozen = [&](double hg, std::span<const double> r, std::span<double> x) {
    ++book.stats.implicit_solves;
    extend_frozen(frozen);
    double running = 0.0;
    const std::span<const double> fl = flux.span().first(hi + 1);
    for (std::size_t k = hi; k >= 1; --k) {
      double g = 0.0;
      if (s.has_breakage) g = s.problem.fragments->sweep_gain(k, fl, running);
      x[k] = (r[k] + hg * g) / (1.0 + hg * frozen.decay[k]);
      if (s.has_breakage) flux[k] = frozen.rate[k] * x[k];
    }
    x[0] = 0.0;
  };
  auto error_scale = [&](double a, double b) { return atol + rtol * std::max(std::abs(a), std::abs(b)); };

  // Extrapolation tables (only for the extrapolated IMEX Euler scheme).
  const std::size_t extrapolation_order = options.extrapolation_order;
  std::vector<std::vector<ZeroedBuffer>> table;
  std::vector<std::vector<double>> table_lost;
  ZeroedBuffer gain_work(len), f0_gain(len);
  Frozen f0_frozen{ZeroedBuffer(len), ZeroedBuffer(len), {}, 0};
  if (options.scheme == TimeScheme::imex_euler_extrapolation) {
    table.resize(extrapolation_order);
    for (auto& row : table) {
      for (std::size_t l = 0; l < extrapolation_order; ++l) row.emplace_back(len);
    }
    table_lost.assign(extrapolation_order, std::vector<double>(extrapolation_order, 0.0));
  }
  // Aggregation gain and frozen removal operator at y (into gain_work and `frozen`).
  auto freeze_at = [&](std::span<const double> y) {
    ++book.stats.rhs_evaluations;
    s.aggregation(y, gain_work, options.aggregation, hi);
    cover();
    s.breakage_rates(s.rate, hi);
    freeze_last_evaluation(frozen, hi);
  };
  auto copy_frozen = [&](const Frozen& from, Frozen& to) {
    for (std::size_t k = 0; k <= from.extent; ++k) {
      to.decay[k] = from.decay[k];
      to.rate[k] = from.rate[k];
    }
    to.tail = from.tail;
    to.extent = from.extent;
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
      freeze_last_evaluation(frozen, hi);
      if (options.scheme == TimeScheme::imex_euler_extrapolation) {
        upto([&](std::size_t k) { f0_gain[k] = s.gain[k]; });
        copy_frozen(frozen, f0_frozen);
      }
      have_f0 = true;
    }
    if (h <= 0.0) {
      // Hairer, Norsett & Wanner, Solving ODEs I, Sec. II.4: h0 = 0.01 |y0| / |f(y0)| in the error norm.
      double d0 = 0.0, d1 = 0.0;
      for (std::size_t k = 1; k <= hi; ++k) {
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
        ZeroedBuffer& y = table[j - 1][0];
        upto([&](std::size_t k) { y[k] = state.n[k]; });
        double lost = 0.0;
        for (std::size_t m = 0; m < j; ++m) {
          if (m == 0) {
            copy_frozen(f0_frozen, frozen);
            upto([&](std::size_t k) { gain_work[k] = f0_gain[k]; });
          } else {
            freeze_at(y);
          }
          upto([&](std::size_t k) { rhs_vec[k] = y[k] + hs * gain_work[k]; });
          solve_frozen(hs, rhs_vec, stage);
          double removed = 0.0, formed = 0.0;
          for (std::size_t k = 1; k <= hi; ++k) {
            const double kk = static_cast<double>(k);
            removed += kk * (frozen.decay[k] - frozen.rate[k]) * stage[k];
            formed += kk * gain_work[k];
          }
          lost += hs * (removed - formed);
          std::swap(y, stage);
        }
        table_lost[j - 1][0] = lost;
        for (std::size_t l = 1; l < j; ++l) {
          const double ratio = static_cast<double>(j) / static_cast<double>(j - l) - 1.0;
          const ZeroedBuffer& a = table[j - 1][l - 1];
          const ZeroedBuffer& b = table[j - 2][l - 1];
          ZeroedBuffer& out = table[j - 1][l];
          upto([&](std::size_t k) { out[k] = a[k] + (a[k] - b[k]) / ratio; });
          table_lost[j - 1][l] = table_lost[j - 1][l - 1] + (table_lost[j - 1][l - 1] - table_lost[j - 2][l - 1]) / ratio;
        }
      }
      const ZeroedBuffer& best = table[order - 1][order - 1];
      const ZeroedBuffer& lower = table[order - 1][order - 2];
      for (std::size_t k = 0; k <= hi; ++k) {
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
      upto([&](std::size_t k) {
        fi[0][k] = -fi[0][k];
        fe[0][k] = f0[k] - fi[0][k];
      });
      fe_lost[0] = f0_lost;
      for (std::size_t i = 1; i < stages; ++i) {
        for (std::size_t k = 0; k <= hi; ++k) {
          double acc = 0.0;
          for (std::size_t j = 0; j < i; ++j) acc += tab.explicit_a[i][j] * fe[j][k] + tab.implicit_a[i][j] * fi[j][k];
          rhs_vec[k] = state.n[k] + step * acc;
        }
        solve_frozen(step * tab.implicit_a[i][i], rhs_vec, stage);
        const double lost_rate = full_rhs(stage, dndt);  // may raise hi
        apply_frozen(stage, fi[i]);
        upto([&](std::size_t k) {
          fi[i][k] = -fi[i][k];
          fe[i][k] = dndt[k] - fi[i][k];
        });
        fe_lost[i] = lost_rate;
      }
      // Solution and embedded error; both tableaus share b, so sum b (fe + fi) = sum b f.
      for (std::size_t k = 0; k <= hi; ++k) {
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
    std::copy(y_new.data(), y_new.data() + hi + 1, state.n.begin());
    state.n[0] = 0.0;
    s.bound = hi;
    state.lost_mass += step * lost_increment;
    state.time = lands ? stop : state.time + step;
    have_f0 = false;
    book.record_step(step);
    book.record_mass(state, hi);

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
