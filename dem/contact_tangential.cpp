#include "dem/contact_tangential.hpp"

#include <cmath>
#include <numbers>

namespace agglo::dem {

Vec3 rotate_spring_into_plane(const Vec3& spring, const Vec3& normal) {
  const double length_squared = spring.squaredNorm();
  if (length_squared == 0.0) return spring;
  const Vec3 projected = spring - spring.dot(normal) * normal;
  const double projected_squared = projected.squaredNorm();
  if (projected_squared <= 1e-24 * length_squared) return Vec3::Zero();  // spring along n: no tangential meaning left
  return projected * std::sqrt(length_squared / projected_squared);
}

Vec3 vector_spring_dashpot_slider(Vec3& spring, const Vec3& rate, double dt, double stiffness, double damping,
                                  double limit, SliderOutcome& outcome) {
  spring += rate * dt;
  Vec3 resistance = -(stiffness * spring + damping * rate);
  // Compared squared: a bonded contact sticks at almost every call and needs no square root.
  const double magnitude_squared = resistance.squaredNorm();
  outcome.slipping = magnitude_squared > limit * limit;
  if (outcome.slipping) {
    const double magnitude = std::sqrt(magnitude_squared);
    resistance *= (magnitude > 0.0 ? limit / magnitude : 0.0);
    spring = stiffness > 0.0 ? Vec3(-(resistance + damping * rate) / stiffness) : Vec3(Vec3::Zero());
  }
  return resistance;
}

double scalar_spring_dashpot_slider(double& spring, double rate, double dt, double stiffness, double damping,
                                    double limit, SliderOutcome& outcome) {
  spring += rate * dt;
  double resistance = -(stiffness * spring + damping * rate);
  outcome.slipping = std::abs(resistance) > limit;
  if (outcome.slipping) {
    resistance = std::copysign(limit, resistance);
    spring = stiffness > 0.0 ? -(resistance + damping * rate) / stiffness : 0.0;
  }
  return resistance;
}

double sliding_limit(double friction_coefficient, double elastic_normal_force, double pull_off_force) {
  return friction_coefficient * std::abs(elastic_normal_force + 2.0 * pull_off_force);
}

double twisting_limit(double contact_radius, double sliding_limit_force) {
  return 3.0 * std::numbers::pi * contact_radius * sliding_limit_force / 16.0;
}

double tangential_stiffness(double effective_shear, double contact_radius) {
  return 8.0 * effective_shear * contact_radius;
}

}  // namespace agglo::dem
