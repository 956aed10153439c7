// explicit_rk8pd: GSL's Prince-Dormand 8(9) with GSL's own step control (gsl_odeiv2_evolve), on
// y = (n_1..n_N, lost_mass) over all N+1 sizes; for non-stiff problems and cross-checks.
#include <gsl/gsl_errno.h>
#include <gsl/gsl_odeiv2.h>

#include <algorithm>
#include <memory>
#include <stdexcept>
#include <string>

#include "model/population_balance_stepper.hpp"

namespace agglo::model {
namespace {

struct GslContext {
  PopulationBalanceRhs* rhs;
  AggregationMethod method;
  std::vector<double> n, dndt;
  std::size_t calls = 0;
};

int gsl_rhs(double, const double y[], double dydt[], void* params) {
  auto* c = static_cast<GslContext*>(params);
  const std::size_t max_size = c->n.size() - 1;
  std::copy(y, y + max_size, c->n.begin() + 1);
  std::size_t bound = max_size;
  const double lost_rate = c->rhs->evaluate(c->n, c->dndt, c->method, bound);
  std::copy(c->dndt.begin() + 1, c->dndt.end(), dydt);
  dydt[max_size] = lost_rate;
  ++c->calls;
  return GSL_SUCCESS;
}

}  // namespace

void integrate_explicit_rk8pd(PopulationBalanceRhs& rhs, IntegrationRun& run, const IntegratorOptions& options,
                              ErrorScale norm) {
  PopulationState& state = run.state;
  const std::size_t max_size = rhs.max_size;
  state.n.resize(max_size + 1, 0.0);  // GSL integrates every size
  rhs.bound = max_size;
  GslContext context{&rhs, options.aggregation, state.n, std::vector<double>(max_size + 1, 0.0), 0};
  gsl_odeiv2_system system{gsl_rhs, nullptr, max_size + 1, &context};
  std::unique_ptr<gsl_odeiv2_step, decltype(&gsl_odeiv2_step_free)> step(
      gsl_odeiv2_step_alloc(gsl_odeiv2_step_rk8pd, max_size + 1), &gsl_odeiv2_step_free);
  std::unique_ptr<gsl_odeiv2_control, decltype(&gsl_odeiv2_control_free)> control(
      gsl_odeiv2_control_y_new(norm.atol, norm.rtol), &gsl_odeiv2_control_free);
  std::unique_ptr<gsl_odeiv2_evolve, decltype(&gsl_odeiv2_evolve_free)> evolve(
      gsl_odeiv2_evolve_alloc(max_size + 1), &gsl_odeiv2_evolve_free);
  std::vector<double> y(max_size + 1);
  std::copy(state.n.begin() + 1, state.n.end(), y.begin());
  y[max_size] = state.lost_mass;
  double t = state.time;
  double h = options.initial_step > 0.0 ? options.initial_step : std::max((run.t_end - t) * 1e-6, 1e-300);
  while (t < run.t_end) {
    const double stop = run.next_stop();
    const int status = gsl_odeiv2_evolve_apply(evolve.get(), control.get(), step.get(), &system, &t, stop, &h, y.data());
    if (status != GSL_SUCCESS) throw std::runtime_error(std::string("GSL rk8pd failed: ") + gsl_strerror(status));
    h = std::min(h, options.max_step);
    std::copy(y.begin(), y.begin() + static_cast<std::ptrdiff_t>(max_size), state.n.begin() + 1);
    state.lost_mass = y[max_size];
    state.time = t;
    run.stats.accepted_steps = evolve->count - evolve->failed_steps;
    run.stats.rejected_steps = evolve->failed_steps;
    run.stats.last_step = evolve->last_step;
    run.record_mass(max_size);
    run.emit_outputs_at_current_time();
    if (!run.progress(h)) {
      run.stats.stopped_by_callback = true;
      break;
    }
    if (evolve->count >= options.max_steps) {
      throw std::runtime_error("population balance: more than max_steps = " + std::to_string(options.max_steps) + " steps");
    }
  }
  run.stats.rhs_evaluations = context.calls;
}

}  // namespace agglo::model
