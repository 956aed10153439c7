#include "model/breakage_laws.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>
#include <stdexcept>

namespace agglo::model {

double collision_breakage_rate(double psi, double frequency) { return psi * frequency; }

double DoubletBreakageLaw::normalised(double adn) const { return prefactor * std::exp(-exponent * adn); }

double DoubletBreakageLaw::rate(double adn, double radius, double n1, double tau_k) const {
  return normalised(adn) * radius * radius * radius * n1 / tau_k;
}

double SizeBreakageLaw::zeta(double adn) const {
  if (!(adn > 0.0)) {
    std::ostringstream m;
    m << "Ad_n = " << adn << ": the size-dependent breakage law (eq_fbr_vs_A) needs Ad_n > 0";
    throw std::domain_error(m.str());
  }
  return zeta_prefactor * std::pow(adn, zeta_exponent);
}

double SizeBreakageLaw::rate(std::size_t size, double adn, double g) const {
  if (size < 2) return 0.0;
  return std::max(0.0, g * (zeta(adn) * static_cast<double>(size) + intercept));
}

double ShearBreakageLaw::alpha(double n) const {
  if (n <= low_limit) return alpha_low;
  if (n >= high_limit) return alpha_high;
  // Interpolate the exponent alpha*N, not alpha: alpha*N stays continuous and increasing.
  const double low = alpha_low * low_limit, high = alpha_high * high_limit;
  return (low + (high - low) * (n - low_limit) / (high_limit - low_limit)) / n;
}

double ShearBreakageLaw::rate(double n, double tau_k) const { return prefactor / tau_k * std::exp(-alpha(n) * n); }

double shear_bond_number(double gamma, double radius, double viscosity, double g_eff) {
  const double pull_off_force = 3.0 * std::numbers::pi * gamma * (0.5 * radius);
  return pull_off_force / (6.0 * std::numbers::pi * viscosity * radius * radius * g_eff);
}

double shear_to_collision_breakage_ratio(double phi, double alpha, double ad_sh, double adn, double k) {
  if (!(phi > 0.0)) throw std::invalid_argument("volume fraction must be > 0 for the breakage-mechanism ratio");
  return std::exp(-0.25 * alpha * ad_sh + k * adn) / phi;
}

double log10_shear_to_collision_breakage_ratio(double phi, double alpha, double ad_sh, double adn, double k) {
  if (!(phi > 0.0)) throw std::invalid_argument("volume fraction must be > 0 for the breakage-mechanism ratio");
  return (-0.25 * alpha * ad_sh + k * adn - std::log(phi)) / std::log(10.0);
}

double linear_breakage_rate(std::size_t size, double scale) {
  return size < 2 ? 0.0 : scale * static_cast<double>(size - 1);
}

}  // namespace agglo::model
