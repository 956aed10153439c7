#include "model/population_balance_rhs.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>

namespace agglo::model {

[[noreturn]] void reject_solver_input(const std::string& parameter, double value, const std::string& allowed) {
  std::ostringstream message;
  message << parameter << " = " << value << " is not allowed: " << allowed;
  throw std::invalid_argument(message.str());
}

PopulationBalanceRhs::PopulationBalanceRhs(PopulationBalanceProblem p, FftPlanning planning) : problem(std::move(p)) {
  const SeparableKernel& kernel = problem.kernel;
  max_size = kernel.max_size();
  if (max_size < 1) throw std::invalid_argument("PopulationBalanceProblem.kernel is empty: give a kernel with max_size >= 1");
  const double ps = problem.sticking_probability;
  if (!(ps >= 0.0 && ps <= 1.0)) reject_solver_input("sticking_probability p_S", ps, "must lie in [0, 1]");
  psi = problem.collision_breakage_fraction;
  if (!(psi >= 0.0 && psi <= 1.0)) reject_solver_input("collision_breakage_fraction Psi", psi, "must lie in [0, 1]");
  has_breakage = psi > 0.0 && max_size >= 2;
  if (!problem.collision_breakage_fraction_by_size.empty()) {
    auto& by_size = problem.collision_breakage_fraction_by_size;
    if (by_size.size() != max_size + 1)
      reject_solver_input("collision_breakage_fraction_by_size size", static_cast<double>(by_size.size()),
             "must be max_size+1 = " + std::to_string(max_size + 1) + " (index = size) or empty");
    for (std::size_t k = 2; k <= max_size; ++k)
      if (!(by_size[k] >= 0.0 && by_size[k] <= 1.0))
        reject_solver_input("collision_breakage_fraction_by_size[" + std::to_string(k) + "]", by_size[k], "must lie in [0, 1]");
    by_size[0] = 0.0;
    by_size[1] = 0.0;
    psi_per_size = true;
    has_breakage = std::any_of(by_size.begin(), by_size.end(), [](double x) { return x > 0.0; });
  }
  fixed_rate = ZeroedBuffer(max_size + 1);
  if (!problem.fixed_breakage_rate.empty()) {
    if (problem.fixed_breakage_rate.size() != max_size + 1) {
      reject_solver_input("fixed_breakage_rate size", static_cast<double>(problem.fixed_breakage_rate.size()),
             "must be max_size+1 = " + std::to_string(max_size + 1) + " (index = size) or empty");
    }
    for (std::size_t k = 0; k <= max_size; ++k) {
      const double f = problem.fixed_breakage_rate[k];
      if (!(f >= 0.0) || !std::isfinite(f)) {
        reject_solver_input("fixed_breakage_rate[" + std::to_string(k) + "]", f, "must be non-negative and finite");
      }
      if (k <= 1 && f != 0.0) {
        reject_solver_input("fixed_breakage_rate[" + std::to_string(k) + "]", f, "sizes 0 and 1 cannot break; must be 0");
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

double PopulationBalanceRhs::aggregation(std::span<const double> n, std::span<double> out, AggregationMethod method, std::size_t& bound) {
  if (n.empty() || n.size() > max_size + 1) {
    reject_solver_input("population vector length", static_cast<double>(n.size()), "must lie in [1, max_size+1 = " + std::to_string(max_size + 1) + "]");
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

double PopulationBalanceRhs::evaluate(std::span<const double> n, std::span<double> dndt, AggregationMethod method, std::size_t& bound) {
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

}  // namespace agglo::model
