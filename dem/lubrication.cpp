#include "dem/lubrication.hpp"

#include <cmath>
#include <numbers>
#include <sstream>
#include <stdexcept>

namespace agglo::dem {

double lubrication_force(double viscosity, double reduced_radius, double gap, double gap_rate) {
  if (!(gap > 0.0)) {
    std::ostringstream message;
    message << "lubrication gap h = " << gap << " is not allowed: must be > 0 (the law holds for h >= h_min > 0)";
    throw std::invalid_argument(message.str());
  }
  return -6.0 * std::numbers::pi * viscosity * reduced_radius * reduced_radius * gap_rate / gap;
}

double lubrication_velocity_loss(double viscosity, double reduced_radius, double effective_mass, double max_gap,
                                 double min_gap) {
  return 6.0 * std::numbers::pi * viscosity * reduced_radius * reduced_radius / effective_mass *
         std::log(max_gap / min_gap);
}

}  // namespace agglo::dem
