#include "dem/damping.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace agglo::dem {

double restitution_damping_alpha(double e) {
  if (!(e > 0.0 && e <= 1.0)) {
    std::ostringstream message;
    message << "restitution coefficient e0 = " << e << " is not allowed: must lie in (0, 1]";
    throw std::invalid_argument(message.str());
  }
  return 1.2728 + e * (-4.2783 + e * (11.087 + e * (-22.348 + e * (27.467 + e * (-18.022 + e * 4.8218)))));
}

double normal_damping_coefficient(double alpha, double effective_mass, double normal_stiffness) {
  return alpha * std::sqrt(2.0 * effective_mass * normal_stiffness);
}

double rolling_damping_coefficient(double alpha, double effective_mass, double rolling_stiffness_value,
                                   double reduced_radius) {
  return alpha * std::sqrt(2.0 * effective_mass * rolling_stiffness_value * reduced_radius);
}

}  // namespace agglo::dem
