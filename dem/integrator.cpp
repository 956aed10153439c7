#include "dem/integrator.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace agglo::dem {

void TimeSteps::validate() const {
  if (!(particle > 0.0) || !std::isfinite(particle)) {
    std::ostringstream m;
    m << "particle time step = " << particle << " is not allowed: must be > 0";
    throw std::invalid_argument(m.str());
  }
  if (!(collision > 0.0) || !(collision <= particle)) {
    std::ostringstream m;
    m << "collision time step = " << collision << " is not allowed: must be > 0 and <= the particle time step "
      << particle;
    throw std::invalid_argument(m.str());
  }
  const double ratio = particle / collision;
  if (std::abs(ratio - std::round(ratio)) > 1e-9 * ratio) {
    std::ostringstream m;
    m << "collision time step = " << collision << " is not allowed: the particle time step " << particle
      << " must be an integer multiple of it (ratio " << ratio << ")";
    throw std::invalid_argument(m.str());
  }
  if (bonded != 0.0) {
    const double fine = bonded / collision;
    const double coarse = particle / bonded;
    if (!(bonded >= collision) || !(bonded <= particle) || std::abs(fine - std::round(fine)) > 1e-9 * fine ||
        std::abs(coarse - std::round(coarse)) > 1e-9 * coarse) {
      std::ostringstream m;
      m << "bonded time step = " << bonded << " is not allowed: must be 0 (= the collision time step) or an integer "
        << "multiple of the collision time step " << collision << " that divides the particle time step " << particle;
      throw std::invalid_argument(m.str());
    }
  }
}

int TimeSteps::substeps() const { return static_cast<int>(std::lround(particle / collision)); }

int TimeSteps::bonded_substeps() const {
  return bonded == 0.0 ? substeps() : static_cast<int>(std::lround(particle / bonded));
}

FluidForceTerms second_half_kick(const FluidForceModel& model, FluidForceInput& input, const Vec3& contact_force,
                                 const Vec3& contact_torque, double mass, double inertia, double dt, Vec3& v,
                                 Vec3& omega) {
  const Vec3 v_half = input.velocity;
  const Vec3 omega_half = input.angular_velocity;
  FluidForceTerms terms = model.evaluate(input);
  for (int pass = 0; pass < 2; ++pass) {
    v = implicit_half_kick(v_half, contact_force + terms.force, terms.drag_coefficient, terms.drag_velocity, mass, dt);
    omega = implicit_half_kick(omega_half, contact_torque + terms.torque, terms.rotation_coefficient,
                               terms.rotation_target, inertia, dt);
    if (pass == 0) {
      input.velocity = v;
      input.angular_velocity = omega;
      terms = model.evaluate(input);
    }
  }
  return terms;
}

double minimum_gap_along_segments(const Vec3& d0, const Vec3& w, double radius_sum) {
  const double ww = w.squaredNorm();
  double s = 0.0;
  if (ww > 0.0) s = std::clamp(-d0.dot(w) / ww, 0.0, 1.0);
  return (d0 + s * w).norm() - radius_sum;
}

}  // namespace agglo::dem
