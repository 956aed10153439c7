#include "model/population_balance.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <utility>

#include "model/population_balance_rhs.hpp"
#include "model/population_balance_stepper.hpp"
#include "model/zeroed_buffer.hpp"

namespace agglo::model {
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
  if (max_size < 1) reject_solver_input("max_size", 0.0, "need at least one size class");
  if (!(n0 >= 0.0) || !std::isfinite(n0)) reject_solver_input("n0", n0, "must be non-negative and finite");
  std::vector<double> n(max_size + 1, 0.0);
  n[1] = n0;
  return n;
}

struct PopulationBalanceSolver::Impl : PopulationBalanceRhs {
  using PopulationBalanceRhs::PopulationBalanceRhs;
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
    reject_solver_input("dndt length", static_cast<double>(dndt.size()), "must be max_size+1 = " + std::to_string(impl_->max_size + 1));
  }
  std::size_t bound = impl_->max_size;
  return impl_->evaluate(n, dndt, method, bound);
}

double PopulationBalanceSolver::aggregation_gain(std::span<const double> n, std::span<double> gain,
                                                 AggregationMethod method) {
  if (gain.size() != impl_->max_size + 1) {
    reject_solver_input("gain length", static_cast<double>(gain.size()), "must be max_size+1 = " + std::to_string(impl_->max_size + 1));
  }
  std::size_t bound = impl_->max_size;
  return impl_->aggregation(n, gain, method, bound);
}

std::vector<double> PopulationBalanceSolver::breakage_rate(std::span<const double> n) const {
  if (n.size() != impl_->max_size + 1) {
    reject_solver_input("population vector length", static_cast<double>(n.size()),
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
    reject_solver_input("rates up_to", static_cast<double>(up_to), "must lie in [1, max_size = " + std::to_string(s.max_size) + "]");
  }
  if (n.empty() || n.size() > s.max_size + 1) {
    reject_solver_input("population vector length", static_cast<double>(n.size()),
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
    reject_solver_input("PopulationState.n length", static_cast<double>(state.n.size()),
           "must lie in [1, max_size+1 = " + std::to_string(max_size + 1) + "]");
  }
  double largest = 0.0;
  for (std::size_t k = 0; k < state.n.size(); ++k) {
    if (!std::isfinite(state.n[k])) reject_solver_input("PopulationState.n[" + std::to_string(k) + "]", state.n[k], "must be finite");
    largest = std::max(largest, std::abs(state.n[k]));
  }
  // Round-off negatives of a previous run (bounded by its atol) are accepted on restart.
  for (std::size_t k = 1; k < state.n.size(); ++k) {
    if (state.n[k] < -1e-6 * largest) {
      reject_solver_input("PopulationState.n[" + std::to_string(k) + "]", state.n[k], "number densities must be non-negative");
    }
  }
  if (!std::isfinite(state.time)) reject_solver_input("PopulationState.time", state.time, "must be finite");
  if (!std::isfinite(state.lost_mass)) reject_solver_input("PopulationState.lost_mass", state.lost_mass, "must be finite");
  if (!(t_end >= state.time) || !std::isfinite(t_end)) {
    reject_solver_input("t_end", t_end, "must be finite and not before the state's time " + std::to_string(state.time));
  }
}

void validate_options(const IntegratorOptions& o) {
  if (!(o.rtol > 0.0) || !(o.rtol < 1.0)) reject_solver_input("rtol", o.rtol, "must lie in (0, 1)");
  if (std::isnan(o.atol) || std::isinf(o.atol)) reject_solver_input("atol", o.atol, "must be finite (negative: automatic)");
  if (!(o.initial_step >= 0.0) || std::isinf(o.initial_step)) reject_solver_input("initial_step", o.initial_step, "must be >= 0 and finite (0: automatic)");
  if (!(o.max_step > 0.0)) reject_solver_input("max_step", o.max_step, "must be positive");
  if (o.max_steps < 1) reject_solver_input("max_steps", 0.0, "must be at least 1");
  if (o.extrapolation_order < 2 || o.extrapolation_order > 8) {
    reject_solver_input("extrapolation_order", static_cast<double>(o.extrapolation_order), "must lie in 2..8");
  }
}

// Output times inside [t0, t_end], ascending, duplicates removed.
std::vector<double> pending_outputs(const std::vector<double>& output_times, double t0, double t_end) {
  std::vector<double> out;
  for (double t : output_times) {
    if (std::isnan(t)) reject_solver_input("output time", t, "must be a number");
    if (t >= t0 && t <= t_end) out.push_back(t);
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

}  // namespace

IntegrationRun::IntegrationRun(PopulationState& s, double end, double atol, const std::vector<double>& output_times,
                               const OutputCallback& on_output, const ProgressCallback& on_progress, std::size_t bound)
    : state(s), t_end(end), t0(s.time), on_output_(on_output), on_progress_(on_progress) {
  initial_mass_ = compute_moments(state.n).m1 + state.lost_mass;
  stats.initial_mass = initial_mass_;
  stats.atol = atol;
  record_mass(bound);
  stats.max_mass_error = 0.0;
  outputs_ = pending_outputs(output_times, state.time, t_end);
  emit_outputs_at_current_time();
}

void IntegrationRun::emit_outputs_at_current_time() {
  while (next_output_ < outputs_.size() && outputs_[next_output_] <= state.time) {
    if (on_output_) on_output_(state);
    ++next_output_;
  }
}

bool IntegrationRun::progress(double h) const {
  if (!on_progress_) return true;
  IntegrationProgress p{state.time, t0, t_end, h, stats.accepted_steps, stats.rejected_steps};
  return on_progress_(p);
}

void IntegrationRun::record_mass(std::size_t bound) {
  const std::span<const double> n = std::span<const double>(state.n).first(bound + 1);
  const double m1 = compute_moments(n).m1;
  const double error = initial_mass_ != 0.0 ? std::abs(m1 + state.lost_mass - initial_mass_) / initial_mass_ : 0.0;
  stats.max_mass_error = std::max(stats.max_mass_error, error);
  stats.mass_error = error;
  stats.final_m1 = m1;
  stats.final_lost_mass = state.lost_mass;
  for (std::size_t k = 1; k < n.size(); ++k) stats.most_negative = std::min(stats.most_negative, n[k]);
}

void IntegrationRun::record_step(double h) {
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

void IntegrationRun::check_step_budget(std::size_t max_steps) const {
  if (stats.accepted_steps + stats.rejected_steps >= max_steps) {
    throw std::runtime_error("population balance: more than max_steps = " + std::to_string(max_steps) +
                             " steps before t = " + std::to_string(t_end) + " (reached t = " + std::to_string(state.time) + ")");
  }
}

const IntegrationStatistics& IntegrationRun::finish() {
  stats.time_reached = state.time;
  stats.completed = state.time >= t_end;
  return stats;
}

namespace {

// Step-size control of the adaptive schemes: the first step, the step of each attempt (capped
// by max_step, shortened to land exactly on the next stop), the reduction after a rejection and
// the PI controller after an acceptance. q: the error estimate scales as h^q.
class StepSizeController {
 public:
  StepSizeController(const IntegratorOptions& options, double q, double t_span)
      : h_(options.initial_step), max_step_(options.max_step), q_(q), t_span_(t_span) {}

  // Hairer, Norsett & Wanner, Solving ODEs I, Sec. II.4: h0 = 0.01 |y0| / |f(y0)| in the error
  // norm, unless a step is already known.
  void choose_first_step(std::span<const double> n, std::span<const double> f0, std::size_t hi, ErrorScale norm) {
    if (h_ > 0.0) return;
    double d0 = 0.0, d1 = 0.0;
    for (std::size_t k = 1; k <= hi; ++k) {
      const double sc = norm(n[k], n[k]);
      d0 = std::max(d0, std::abs(n[k]) / sc);
      d1 = std::max(d1, std::abs(f0[k]) / sc);
    }
    h_ = (d0 < 1e-5 || d1 < 1e-5) ? 1e-6 * t_span_ : 0.01 * d0 / d1;
  }

  struct Step {
    double size;
    bool lands;  // ends exactly on `stop`
  };
  Step next_step(double time, double stop) {
    h_ = std::min(h_, max_step_);
    Step step{h_, false};
    if (time + step.size >= stop - 1e-12 * std::abs(stop)) step = {stop - time, true};
    if (!(step.size > 1e-15 * std::max(std::abs(time), t_span_))) {
      throw std::runtime_error("population balance: step size underflow at t = " + std::to_string(time) +
                               " (h = " + std::to_string(step.size) + ")");
    }
    return step;
  }

  // False (and the step reduced) when the trial is rejected: a non-finite or too large error,
  // or n_k < -atol.
  bool admit(const StepTrial& trial, double step, double atol, IntegrationStatistics& stats) {
    if (!std::isfinite(trial.error) || trial.error > 1.0) {
      ++stats.rejected_steps;
      const double factor = std::isfinite(trial.error) ? std::max(0.2, 0.9 * std::pow(trial.error, -1.0 / q_)) : 0.1;
      h_ = step * factor;
      last_rejected_ = true;
      return false;
    }
    if (trial.min_value < -atol) {
      ++stats.rejected_steps;
      ++stats.negativity_rejections;
      h_ = 0.25 * step;
      last_rejected_ = true;
      return false;
    }
    return true;
  }

  // PI controller (Gustafsson 1991): exponents 0.7/q and 0.4/q; no growth right after a rejection.
  void accepted(const Step& step, double error) {
    const double e = std::max(error, 1e-10);
    double factor = 0.9 * std::pow(e, -0.7 / q_) * std::pow(previous_error_, 0.4 / q_);
    factor = std::clamp(factor, 0.2, 5.0);
    if (last_rejected_) factor = std::min(factor, 1.0);
    previous_error_ = e;
    last_rejected_ = false;
    // A step shortened to land on an output time does not shrink the next proposal.
    h_ = step.lands ? std::max(step.size * factor, h_) : step.size * factor;
  }

 private:
  double h_;
  const double max_step_, q_, t_span_;
  double previous_error_ = 1.0;
  bool last_rejected_ = false;
};

// The one controller loop of the adaptive schemes: step-size control, landing on the output
// times, rejections, the accepted state's bookkeeping, outputs and interruption.
void run_adaptive_controller(TimeStepper& stepper, IntegrationRun& run, const IntegratorOptions& options,
                             ErrorScale norm) {
  PopulationState& state = run.state;
  const double t_span = run.t_end - state.time;
  if (t_span == 0.0) return;
  StepSizeController control(options, stepper.error_order(), t_span);
  while (state.time < run.t_end) {
    run.check_step_budget(options.max_steps);
    const std::span<const double> f0 = stepper.start_derivative();
    control.choose_first_step(state.n, f0, stepper.bound(), norm);
    const double stop = run.next_stop();
    const StepSizeController::Step step = control.next_step(state.time, stop);
    const StepTrial trial = stepper.attempt(step.size);
    if (!control.admit(trial, step.size, norm.atol, run.stats)) continue;

    stepper.accept(state);
    state.lost_mass += step.size * trial.lost_increment;
    state.time = step.lands ? stop : state.time + step.size;
    run.record_step(step.size);
    run.record_mass(stepper.bound());
    control.accepted(step, trial.error);

    run.emit_outputs_at_current_time();
    if (!run.progress(step.size)) {
      run.stats.stopped_by_callback = true;
      break;
    }
  }
}

}  // namespace

IntegrationStatistics PopulationBalanceSolver::integrate(PopulationState& state, double t_end,
                                                         const IntegratorOptions& options,
                                                         const std::vector<double>& output_times,
                                                         const OutputCallback& on_output,
                                                         const ProgressCallback& on_progress) {
  Impl& s = *impl_;
  validate_state(state, s.max_size, t_end);
  validate_options(options);
  state.n[0] = 0.0;
  s.bound = occupied_size(state.n);

  const double n_max = *std::max_element(state.n.begin(), state.n.end());
  double atol = options.atol;
  if (atol < 0.0) atol = std::max(options.rtol * 1e-4, 1e-14) * std::max(n_max, std::numeric_limits<double>::min());
  const ErrorScale norm{atol, options.rtol};

  IntegrationRun run(state, t_end, atol, output_times, on_output, on_progress, s.bound);
  if (options.scheme == TimeScheme::explicit_rk8pd) {
    integrate_explicit_rk8pd(s, run, options, norm);
  } else {
    const std::unique_ptr<TimeStepper> stepper = make_imex_stepper(s, state, run.stats, options, norm);
    run_adaptive_controller(*stepper, run, options, norm);
  }
  return run.finish();
}

}  // namespace agglo::model
