#pragma once
// The right-hand side of the discrete population balance (model/population_balance.hpp), apart
// from any time scheme: the validated problem, its work vectors and the evaluations the solver
// and the time steppers (model/population_balance_stepper.hpp) call. Internal to agglo_model.
//
//   dn_k/dt = G_k - p_S lambda_k n_k - f_br(k) n_k + sum_{i>k} b(k|i) f_br(i) n_i,
//   lambda_k = sum_j Gamma(k,j) n_j,  f_br(k) = f_fixed(k) + Psi(k) lambda_k (k >= 2),
//
// G_k the aggregation gain (model/aggregation.hpp). Every evaluation runs over sizes 0..bound
// only, where bound is an upper bound of the occupied sizes that grows with the reach min(N, 2S)
// of the gain (S the largest occupied size); entries above are exactly zero and never touched.
#include <cstddef>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "model/aggregation.hpp"
#include "model/population_balance.hpp"
#include "model/zeroed_buffer.hpp"

namespace agglo::model {

// Throws std::invalid_argument "<parameter> = <value> is not allowed: <allowed>".
[[noreturn]] void reject_solver_input(const std::string& parameter, double value, const std::string& allowed);

class PopulationBalanceRhs {
 public:
  // Validates the problem (std::invalid_argument naming the bad field).
  PopulationBalanceRhs(PopulationBalanceProblem p, FftPlanning planning);

  PopulationBalanceProblem problem;
  std::size_t max_size = 0;
  ZeroedBuffer fixed_rate;    // N+1, zeros if none
  double psi = 0.0;           // scalar Psi, or...
  bool psi_per_size = false;  // ...per-size Psi(k) from problem.collision_breakage_fraction_by_size
  bool has_breakage = false;
  std::unique_ptr<AggregationGain> aggregator;

  // Work vectors (N+1 entries each, touched only over the sizes in use).
  ZeroedBuffer gain, lambda, rate, breakage_flux, fragment_gain, rates_dndt;
  std::vector<double> tail;  // lambda_k = sum_m tail_m phi_m(k) above the last evaluation's support
  std::size_t bound = 0;     // occupied_bound() of the solver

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
  double aggregation(std::span<const double> n, std::span<double> out, AggregationMethod method, std::size_t& bound);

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
  double evaluate(std::span<const double> n, std::span<double> dndt, AggregationMethod method, std::size_t& bound);
};

}  // namespace agglo::model
