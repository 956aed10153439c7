#pragma once
// Time integration of the population balance (model/population_balance.hpp), internal to
// agglo_model. Three pieces:
//
//  * IntegrationRun: what one integrate() call shares between its controller and its scheme —
//    the state, t_end, the output times and callbacks, the statistics and the mass record.
//  * TimeStepper: one adaptive scheme behind one interface. The controller
//    (run_adaptive_controller in model/population_balance.cpp: step-size control, landing on
//    output times, rejections of non-finite, too large or negative steps, interruption) calls
//        start_derivative()  f(y_n), evaluated once per accepted step (for the first step size);
//        attempt(h)          one step of size h from y_n: candidate y_{n+1} and its error estimate;
//        accept(state)       y_n <- candidate.
//    Implementations (model/population_balance_stepper.cpp): ARK4(3)6L[2]SA (imex_ark436) and the
//    extrapolated linearly implicit IMEX Euler (imex_euler_extrapolation), both on the frozen
//    removal operator of ImexWorkspace.
//  * integrate_explicit_rk8pd (model/population_balance_rk8pd.cpp): GSL's rk8pd brings its own
//    error control (gsl_odeiv2_evolve), so it drives the IntegrationRun itself.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <memory>
#include <span>
#include <vector>

#include "model/population_balance.hpp"
#include "model/population_balance_rhs.hpp"
#include "model/zeroed_buffer.hpp"

namespace agglo::model {

// The error norm of the adaptive schemes: |e_k| / (atol + rtol max(|a_k|, |b_k|)).
struct ErrorScale {
  double atol = 0.0, rtol = 0.0;
  double operator()(double a, double b) const { return atol + rtol * std::max(std::abs(a), std::abs(b)); }
};

class IntegrationRun {
 public:
  // Records the initial mass and emits the outputs at the start time.
  IntegrationRun(PopulationState& state, double t_end, double atol, const std::vector<double>& output_times,
                 const OutputCallback& on_output, const ProgressCallback& on_progress, std::size_t bound);

  PopulationState& state;
  const double t_end, t0;
  IntegrationStatistics stats;

  // The next time the integrator must land on exactly: the next output time, or t_end.
  double next_stop() const { return next_output_ < outputs_.size() ? outputs_[next_output_] : t_end; }
  void emit_outputs_at_current_time();
  // Calls the progress callback (if any) with the step h; false: stop.
  bool progress(double h) const;
  // Mass error and most negative value of the state (n_k = 0 for k > bound).
  void record_mass(std::size_t bound);
  void record_step(double h);
  // Throws std::runtime_error once accepted + rejected steps reach max_steps.
  void check_step_budget(std::size_t max_steps) const;
  // time_reached and completed.
  const IntegrationStatistics& finish();

 private:
  std::vector<double> outputs_;
  std::size_t next_output_ = 0;
  double initial_mass_ = 0.0;
  const OutputCallback& on_output_;
  const ProgressCallback& on_progress_;
};

// One attempted step.
struct StepTrial {
  double error = 0.0;           // max_k>=1 |e_k| / ErrorScale(y_n, y_{n+1}); may be non-finite
  double min_value = 0.0;       // min(0, min_k>=1 y_{n+1,k})
  double lost_increment = 0.0;  // mean d(lost_mass)/dt over the step
};

class TimeStepper {
 public:
  virtual ~TimeStepper() = default;
  // q of the step-size controller: the error estimate scales as h^q.
  virtual double error_order() const = 0;
  // f(y_n) over sizes 0..bound(); evaluated on the first call after an accepted step.
  virtual std::span<const double> start_derivative() = 0;
  virtual StepTrial attempt(double step) = 0;
  // Copies the candidate of the last attempt into state.n (time and lost mass: the controller).
  virtual void accept(PopulationState& state) = 0;
  // Bound of the occupied sizes of every vector in use (it only grows within a run).
  virtual std::size_t bound() const = 0;
};

// ARK4(3)6L[2]SA or the extrapolated IMEX Euler for `state` (which they lengthen as sizes fill).
std::unique_ptr<TimeStepper> make_imex_stepper(PopulationBalanceRhs& rhs, PopulationState& state,
                                               IntegrationStatistics& stats, const IntegratorOptions& options,
                                               ErrorScale norm);

void integrate_explicit_rk8pd(PopulationBalanceRhs& rhs, IntegrationRun& run, const IntegratorOptions& options,
                              ErrorScale norm);

}  // namespace agglo::model
