#include "model/exact_solutions.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace agglo::model {
namespace {

[[noreturn]] void reject(const std::string& parameter, double value, const std::string& allowed) {
  std::ostringstream message;
  message << parameter << " = " << value << " is not allowed: " << allowed;
  throw std::invalid_argument(message.str());
}

void require_size(std::size_t k) {
  if (k < 1) reject("size k", 0.0, "sizes start at 1");
}

double log_factorial(std::size_t k) { return std::lgamma(static_cast<double>(k) + 1.0); }

}  // namespace

double constant_kernel_solution(std::size_t k, double t, double scale, double n0) {
  require_size(k);
  const double tau = 0.5 * scale * n0 * t;
  if (tau == 0.0) return k == 1 ? n0 : 0.0;
  const double kk = static_cast<double>(k);
  return n0 * std::exp((kk - 1.0) * std::log(tau) - (kk + 1.0) * std::log1p(tau));
}

double constant_kernel_number_density(double t, double scale, double n0) {
  return n0 / (1.0 + 0.5 * scale * n0 * t);
}

double constant_kernel_second_moment(double t, double scale, double n0) { return n0 * (1.0 + scale * n0 * t); }

double additive_kernel_solution(std::size_t k, double t, double scale, double n0) {
  require_size(k);
  const double kn0t = scale * n0 * t;
  if (kn0t == 0.0) return k == 1 ? n0 : 0.0;
  const double big_t = -std::expm1(-kn0t);  // T = 1 - exp(-K n0 t)
  const double kk = static_cast<double>(k);
  const double log_value = (kk - 1.0) * std::log(kk * big_t) - kk * big_t - log_factorial(k);
  return n0 * std::exp(-kn0t) * std::exp(log_value);
}

double additive_kernel_number_density(double t, double scale, double n0) { return n0 * std::exp(-scale * n0 * t); }

double additive_kernel_second_moment(double t, double scale, double n0) {
  return n0 * std::exp(2.0 * scale * n0 * t);
}

double product_kernel_solution(std::size_t k, double t, double scale, double n0) {
  require_size(k);
  const double tau = scale * n0 * t;
  if (!(tau < 1.0)) reject("product kernel time K n0 t", tau, "the closed form holds before gelation, K n0 t < 1");
  if (tau == 0.0) return k == 1 ? n0 : 0.0;
  const double kk = static_cast<double>(k);
  const double log_value = (kk - 2.0) * std::log(kk) + (kk - 1.0) * std::log(tau) - kk * tau - log_factorial(k);
  return n0 * std::exp(log_value);
}

double product_kernel_second_moment(double t, double scale, double n0) {
  const double tau = scale * n0 * t;
  if (!(tau < 1.0)) reject("product kernel time K n0 t", tau, "the second moment diverges at gelation, K n0 t = 1");
  return n0 / (1.0 - tau);
}

double random_scission_solution(std::size_t k, double t, double rate_scale, std::size_t initial_size, double n0) {
  require_size(k);
  if (k > initial_size) return 0.0;
  const double p = -std::expm1(-rate_scale * t);  // probability that a given bond is broken
  const double intact = std::exp(-rate_scale * t);
  const double kk = static_cast<double>(k), ll = static_cast<double>(initial_size);
  const double chain = std::pow(intact, kk - 1.0);
  if (k == initial_size) return n0 * chain;
  return n0 * chain * (2.0 * p + (ll - kk - 1.0) * p * p);
}

double binary_linear_breakage_number_density(double t, double rate_scale, double m0_initial, double m1) {
  return m1 - (m1 - m0_initial) * std::exp(-rate_scale * t);
}

double reversible_polymerization_ratio(double aggregation_scale, double rate_scale, double m1) {
  if (!(aggregation_scale > 0.0)) reject("aggregation scale K", aggregation_scale, "must be positive");
  if (!(rate_scale > 0.0)) reject("breakage scale s", rate_scale, "must be positive");
  if (!(m1 > 0.0)) reject("M1", m1, "must be positive");
  // x/(1-x)^2 = c  <=>  c x^2 - (2c+1) x + c = 0, root in (0,1): x = (2c+1 - sqrt(4c+1)) / (2c),
  // written without cancellation as 2c / (2c+1 + sqrt(4c+1)).
  const double c = aggregation_scale * m1 / (2.0 * rate_scale);
  return 2.0 * c / (2.0 * c + 1.0 + std::sqrt(4.0 * c + 1.0));
}

double reversible_polymerization_equilibrium(std::size_t k, double aggregation_scale, double rate_scale, double m1) {
  require_size(k);
  const double x = reversible_polymerization_ratio(aggregation_scale, rate_scale, m1);
  return 2.0 * rate_scale / aggregation_scale * std::pow(x, static_cast<double>(k));
}

double constant_linear_number_density(double t, double aggregation_scale, double rate_scale, double m0_initial,
                                      double m1) {
  // dM0/dt = -a (M0 - m+)(M0 - m-), a = K/2, m+- the roots of a m^2 + s m - s M1.
  const double a = 0.5 * aggregation_scale, s = rate_scale;
  const double root_d = std::sqrt(s * s + 4.0 * a * s * m1);
  const double m_plus = 2.0 * s * m1 / (s + root_d);  // (-s + root_d)/(2a) without cancellation
  const double m_minus = (-s - root_d) / (2.0 * a);
  const double c = (m0_initial - m_plus) / (m0_initial - m_minus);
  const double decay = c * std::exp(-root_d * t);
  return (m_plus - m_minus * decay) / (1.0 - decay);
}

std::vector<double> tabulate_distribution(std::size_t max_size, const std::function<double(std::size_t)>& f) {
  std::vector<double> v(max_size + 1, 0.0);
  for (std::size_t k = 1; k <= max_size; ++k) v[k] = f(k);
  return v;
}

}  // namespace agglo::model
