#include "dem/contact.hpp"

#include <algorithm>
#include <cmath>
#include <iterator>
#include <limits>
#include <numbers>
#include <sstream>

#include "dem/contact_tangential.hpp"
#include "dem/jkr.hpp"
#include "dem/lubrication.hpp"

namespace agglo::dem {

namespace {
[[noreturn]] void reject(const std::string& name, double value, const std::string& allowed) {
  std::ostringstream message;
  message << name << " = " << value << " is not allowed: " << allowed;
  throw std::invalid_argument(message.str());
}

void require_positive(const std::string& name, double value) {
  if (!(value > 0.0) || !std::isfinite(value)) reject(name, value, "must be a finite number > 0");
}
void require_non_negative(const std::string& name, double value) {
  if (!(value >= 0.0) || !std::isfinite(value)) reject(name, value, "must be a finite number >= 0");
}

double effective_mass(double mi, double mj) { return mi * mj / (mi + mj); }

// The JKR scales of a radius pair, one cube root per pair of radii and thread rather than per call
// (rigid agglomerates ask for every bond at every step).
const JkrScales& jkr_scales_of_pair(double ri, double rj, double effective_young, double surface_energy) {
  struct Cached {
    double ri = -1.0, rj = -1.0, young = 0.0, surface_energy = -1.0;
    JkrScales jkr;
  };
  thread_local Cached cached;
  if (cached.ri != ri || cached.rj != rj || cached.young != effective_young || cached.surface_energy != surface_energy) {
    cached.jkr = jkr_scales(ri * rj / (ri + rj), effective_young, surface_energy);
    cached.ri = ri;
    cached.rj = rj;
    cached.young = effective_young;
    cached.surface_energy = surface_energy;
  }
  return cached.jkr;
}
}  // namespace

void ContactParameters::validate() const {
  require_positive("young_modulus", young_modulus);
  if (!(poisson_ratio >= 0.0 && poisson_ratio < 0.5)) reject("poisson_ratio", poisson_ratio, "must lie in [0, 0.5)");
  require_non_negative("surface_energy", surface_energy);
  if (!(restitution > 0.0 && restitution <= 1.0)) reject("restitution", restitution, "must lie in (0, 1]");
  require_non_negative("friction_coefficient", friction_coefficient);
  require_non_negative("critical_rolling_angle", critical_rolling_angle);
  require_non_negative("fluid_viscosity", fluid_viscosity);
  require_positive("lubrication_min_gap_factor", lubrication_min_gap_factor);
  require_positive("lubrication_max_gap_factor", lubrication_max_gap_factor);
  if (lubrication && !(lubrication_max_gap_factor > lubrication_min_gap_factor))
    reject("lubrication_max_gap_factor", lubrication_max_gap_factor,
           "must exceed lubrication_min_gap_factor = " + std::to_string(lubrication_min_gap_factor));
}

PairInteraction::PairInteraction(const ContactParameters& parameters) : parameters_(parameters) {
  parameters_.validate();
  const double e = parameters_.young_modulus;
  const double sigma = parameters_.poisson_ratio;
  // eq:delta_eij for two particles of the same material.
  effective_young_ = e / (2.0 * (1.0 - sigma * sigma));
  const double shear = e / (2.0 * (1.0 + sigma));
  effective_shear_ = shear / (2.0 * (2.0 - sigma));
  alpha_ = restitution_damping_alpha(parameters_.restitution);
}

PairScales PairInteraction::scales(double ri, double rj) const {
  require_positive("radius of body i", ri);
  require_positive("radius of body j", rj);
  const double reduced = ri * rj / (ri + rj);
  const JkrScales jkr = jkr_scales(reduced, effective_young_, parameters_.surface_energy);
  return {reduced,
          jkr.pull_off_force,
          jkr.equilibrium_radius,
          jkr.critical_overlap,
          parameters_.lubrication_min_gap_factor * 2.0 * reduced,
          parameters_.lubrication_max_gap_factor * 2.0 * reduced};
}

double PairInteraction::interaction_gap(double ri, double rj) const {
  const PairScales s = scales(ri, rj);
  const double contact_reach = s.min_gap + s.critical_overlap;
  return parameters_.lubrication ? std::max(s.max_gap, contact_reach) : contact_reach;
}

PairEvent PairInteraction::evaluate(const BodyKinematics& i, const BodyKinematics& j, const Vec3& i_to_j,
                                    ContactHistory& history, double time, double dt, PairForces& out) const {
  out = PairForces{};
  const double distance = i_to_j.norm();
  if (!(distance > 0.0)) reject("distance between the centres of a pair", distance, "must be > 0");
  const Vec3 n = i_to_j / distance;
  const double ri = i.radius;
  const double rj = j.radius;
  const double reduced = ri * rj / (ri + rj);
  const double min_gap = parameters_.lubrication_min_gap_factor * 2.0 * reduced;
  const double gap = distance - ri - rj;
  const double overlap = min_gap - gap;  // δ, measured from the h_min gap
  const double gap_rate = (j.velocity - i.velocity).dot(n);
  history.gap = gap;
  history.overlap = overlap;

  // Outside any range and not in contact: no JKR scales needed (the common case in a neighbour list).
  if (!history.in_contact && overlap <= 0.0) {
    if (!parameters_.lubrication || parameters_.fluid_viscosity == 0.0) return PairEvent::none;
    const double max_gap = parameters_.lubrication_max_gap_factor * 2.0 * reduced;
    if (gap > max_gap) return PairEvent::none;
    const double f = lubrication_force(parameters_.fluid_viscosity, reduced, gap, gap_rate);
    out.force_on_i = -f * n;
    return PairEvent::none;
  }

  // The scales depend on the pair's radii, masses and the material only; a run evaluates the same
  // few pairs millions of times per unit time, and jkr_scales takes a cube root. One entry per thread.
  // With â = s² the damping coefficients are a constant times a power of s:
  //   η_N = α √(2m* k_N) = α √(2m* (4/3) E a0) s,   η_R = α √(2m* k_R R) = α √(8 m* F_C R) s^{3/2}
  // (normal_damping_coefficient and rolling_damping_coefficient with k_N = (4/3)E a0 s², k_R = 4F_C s³).
  struct CachedPair {
    bool valid = false;
    double reduced = 0.0, mass = 0.0, young = 0.0, surface_energy = 0.0, alpha = 0.0;
    JkrScales jkr;
    double normal_damping_per_root = 0.0;
    double rolling_damping_per_root = 0.0;
  };
  thread_local CachedPair cached;
  const double mass = effective_mass(i.mass, j.mass);
  if (!cached.valid || cached.reduced != reduced || cached.mass != mass || cached.young != effective_young_ ||
      cached.surface_energy != parameters_.surface_energy || cached.alpha != alpha_) {
    cached.jkr = jkr_scales(reduced, effective_young_, parameters_.surface_energy);
    cached.reduced = reduced;
    cached.mass = mass;
    cached.young = effective_young_;
    cached.surface_energy = parameters_.surface_energy;
    cached.alpha = alpha_;
    cached.normal_damping_per_root =
        alpha_ * std::sqrt(2.0 * mass * (4.0 / 3.0) * effective_young_ * cached.jkr.equilibrium_radius);
    cached.rolling_damping_per_root = alpha_ * std::sqrt(8.0 * mass * cached.jkr.pull_off_force * reduced);
    cached.valid = true;
  }
  const JkrScales& jkr = cached.jkr;
  PairEvent event = PairEvent::none;
  if (!history.in_contact) {
    history = ContactHistory{};
    history.in_contact = true;
    history.formed_at = time;
    history.impact_normal_velocity = -gap_rate;
    history.gap = gap;
    history.overlap = overlap;
    event = PairEvent::collision;
  } else if (overlap < -jkr.critical_overlap) {
    const double formed_at = history.formed_at;
    const double impact = history.impact_normal_velocity;
    const double max_overlap = history.max_overlap;
    history = ContactHistory{};
    history.formed_at = formed_at;  // kept so that the caller can compute the contact duration
    history.impact_normal_velocity = impact;
    history.max_overlap = max_overlap;
    history.gap = gap;
    history.overlap = overlap;
    return PairEvent::contact_broken;
  }
  history.max_overlap = std::max(history.max_overlap, overlap);

  const NormalElasticState elastic = jkr_elastic_state(jkr, overlap, history.radius_ratio);
  history.radius_ratio = elastic.radius_ratio;
  const double a = elastic.contact_radius;
  const double root = elastic.radius_ratio_root;

  // Normal force (eq:dem_a), positive = repulsive; the damping resists the normal relative motion.
  const double eta_n = jkr.adhesive() ? cached.normal_damping_per_root * root
                                      : normal_damping_coefficient(alpha_, mass, elastic.stiffness);
  const double normal_force = elastic.force - eta_n * gap_rate;
  Vec3 force_on_i = -normal_force * n;

  // Contact-point kinematics. The lever arms l_i + l_j = |x_j − x_i| make the torques of the
  // tangential force conserve angular momentum exactly.
  const double arm_i = distance * ri / (ri + rj);
  const double arm_j = distance * rj / (ri + rj);
  const Vec3 relative_velocity = i.velocity - j.velocity + (arm_i * i.angular_velocity + arm_j * j.angular_velocity).cross(n);
  const Vec3 sliding_velocity = relative_velocity - relative_velocity.dot(n) * n;
  const Vec3 relative_spin = i.angular_velocity - j.angular_velocity;
  const double twist_rate = relative_spin.dot(n);
  const Vec3 rolling_velocity = -reduced * relative_spin.cross(n);

  history.sliding_spring = rotate_spring_into_plane(history.sliding_spring, n);
  history.rolling_spring = rotate_spring_into_plane(history.rolling_spring, n);

  // Sliding friction (eq:dem_b, eqcrit_a), η_T = η_N.
  const double k_t = tangential_stiffness(effective_shear_, a);
  const double slide_limit = sliding_limit(parameters_.friction_coefficient, elastic.force, jkr.pull_off_force);
  SliderOutcome slide;
  const Vec3 sliding_force =
      vector_spring_dashpot_slider(history.sliding_spring, sliding_velocity, dt, k_t, eta_n, slide_limit, slide);
  history.sliding = slide.slipping;
  force_on_i += sliding_force;
  Vec3 torque_i = (arm_i * n).cross(sliding_force);
  Vec3 torque_j = (arm_j * n).cross(sliding_force);

  // Twisting (eq:dem_c, eqcrit_b): a couple about n.
  SliderOutcome twist;
  const double twist_torque = scalar_spring_dashpot_slider(history.twisting_spring, twist_rate, dt, 0.5 * k_t * a * a,
                                                           0.5 * eta_n * a * a, twisting_limit(a, slide_limit), twist);
  history.twisting = twist.slipping;
  torque_i += twist_torque * n;
  torque_j -= twist_torque * n;

  // Rolling (eq:dem_d, eqcrit_c): a couple about the axis n × ζ_R.
  const double k_r = 4.0 * jkr.pull_off_force * root * root * root;  // rolling_stiffness, â^{3/2} = s³
  const double eta_r = cached.rolling_damping_per_root * root * std::sqrt(root);
  SliderOutcome roll;
  const Vec3 rolling_resistance = vector_spring_dashpot_slider(history.rolling_spring, rolling_velocity, dt, k_r, eta_r,
                                                               k_r * parameters_.critical_rolling_angle * reduced, roll);
  history.rolling = roll.slipping;
  const Vec3 rolling_torque = rolling_resistance.cross(n);
  torque_i += rolling_torque;
  torque_j -= rolling_torque;

  out.force_on_i = force_on_i;
  out.torque_on_i = torque_i;
  out.torque_on_j = torque_j;
  return event;
}

BondLimits PairInteraction::bond_limits(double ri, double rj, double radius_ratio) const {
  const JkrScales& jkr = jkr_scales_of_pair(ri, rj, effective_young_, parameters_.surface_energy);
  BondLimits limits;
  if (!jkr.adhesive()) return limits;
  const double ratio = radius_ratio > 0.0 ? radius_ratio : 1.0;
  const double elastic = jkr.pull_off_force * jkr_force_ratio(ratio);
  limits.tensile = jkr.pull_off_force;
  limits.sliding = sliding_limit(parameters_.friction_coefficient, elastic, jkr.pull_off_force);
  limits.twisting = twisting_limit(ratio * jkr.equilibrium_radius, limits.sliding);
  limits.rolling = rolling_limit(jkr.pull_off_force, ratio, parameters_.critical_rolling_angle, ri * rj / (ri + rj));
  return limits;
}

double PairInteraction::static_overlap(double ri, double rj, double normal_force, double& radius_ratio) const {
  const JkrScales& jkr = jkr_scales_of_pair(ri, rj, effective_young_, parameters_.surface_energy);
  if (!jkr.adhesive()) reject("static_overlap: surface energy", parameters_.surface_energy, "must be > 0 (a bond)");
  const double f = normal_force / jkr.pull_off_force;
  if (!(f >= -1.0)) reject("static normal force / F_C", f, "must be >= -1 (beyond the pull-off force no bond holds)");
  const double y = 0.5 * (1.0 + std::sqrt(1.0 + f));  // â^{3/2}
  radius_ratio = std::cbrt(y * y);
  return jkr.critical_overlap * jkr_overlap_ratio(radius_ratio);
}

void PairInteraction::set_static_springs(double ri, double rj, const Vec3& n, const Vec3& force_on_i,
                                         const Vec3& couple_on_i, ContactHistory& history) const {
  const JkrScales& jkr = jkr_scales_of_pair(ri, rj, effective_young_, parameters_.surface_energy);
  if (!jkr.adhesive()) return;  // γ = 0: no bond to load
  const double ratio = history.radius_ratio > 0.0 ? history.radius_ratio : 1.0;
  const double a = ratio * jkr.equilibrium_radius;
  const double k_t = tangential_stiffness(effective_shear_, a);
  const double k_r = rolling_stiffness(jkr.pull_off_force, ratio);
  const Vec3 shear = force_on_i - force_on_i.dot(n) * n;
  const double twist = couple_on_i.dot(n);
  const Vec3 rolling = couple_on_i - twist * n;
  history.sliding_spring = -shear / k_t;
  history.twisting_spring = -twist / (0.5 * k_t * a * a);
  history.rolling_spring = rolling.cross(n) / k_r;
}

double PairInteraction::recommended_collision_time_step(double ri, double rj, double mi, double mj,
                                                        double max_impact_speed, double steps_per_contact) const {
  require_positive("mass of body i", mi);
  require_positive("mass of body j", mj);
  require_non_negative("maximum impact speed", max_impact_speed);
  require_positive("steps per contact", steps_per_contact);
  const PairScales s = scales(ri, rj);
  const double mass = effective_mass(mi, mj);
  double shortest = std::numeric_limits<double>::infinity();
  if (max_impact_speed > 0.0)
    shortest = hertz_contact_duration(mass, s.reduced_radius, effective_young_, max_impact_speed);
  const JkrScales jkr = jkr_scales(s.reduced_radius, effective_young_, parameters_.surface_energy);
  if (jkr.adhesive())
    shortest = std::min(shortest, 2.0 * std::numbers::pi * std::sqrt(mass / jkr_equilibrium_stiffness(jkr)));
  if (!std::isfinite(shortest))
    reject("maximum impact speed", max_impact_speed, "must be > 0 for a non-adhesive contact (nothing else sets the contact time)");
  return shortest / steps_per_contact;
}

double PairInteraction::recommended_bonded_time_step(double ri, double rj, double mi, double mj, double inertia_i,
                                                     double inertia_j, double steps_per_period) const {
  require_positive("mass of body i", mi);
  require_positive("mass of body j", mj);
  require_positive("moment of inertia of body i", inertia_i);
  require_positive("moment of inertia of body j", inertia_j);
  require_positive("steps per period", steps_per_period);
  const PairScales s = scales(ri, rj);
  const JkrScales jkr = jkr_scales(s.reduced_radius, effective_young_, parameters_.surface_energy);
  if (!jkr.adhesive()) return std::numeric_limits<double>::infinity();
  const double a0 = jkr.equilibrium_radius;
  const double sliding_stiffness = tangential_stiffness(effective_shear_, a0);
  const double inverse_sliding_mass = 1.0 / mi + 1.0 / mj + ri * ri / inertia_i + rj * rj / inertia_j;
  const double inverse_relative_inertia = 1.0 / inertia_i + 1.0 / inertia_j;
  // ω² = stiffness × inverse inertia of each mode.
  const double omega_squared[] = {
      jkr_equilibrium_stiffness(jkr) / effective_mass(mi, mj),
      sliding_stiffness * inverse_sliding_mass,
      0.5 * sliding_stiffness * a0 * a0 * inverse_relative_inertia,
      rolling_stiffness(jkr.pull_off_force, 1.0) * s.reduced_radius * inverse_relative_inertia,
  };
  const double fastest = *std::max_element(std::begin(omega_squared), std::end(omega_squared));
  return 2.0 * std::numbers::pi / std::sqrt(fastest) / steps_per_period;
}

void PairInteraction::check_collision_time_step(double dt, double ri, double rj, double mi, double mj,
                                                double max_impact_speed, double steps_per_contact) const {
  const double largest = recommended_collision_time_step(ri, rj, mi, mj, max_impact_speed, steps_per_contact);
  if (!(dt > 0.0) || dt > largest) {
    std::ostringstream message;
    message << "collision time step = " << dt << " is not allowed: a contact of radii " << ri << ", " << rj
            << " and masses " << mi << ", " << mj << " at impact speed " << max_impact_speed << " needs dt <= "
            << largest << " (" << steps_per_contact << " steps per contact; lower the Young's modulus or dt)";
    throw std::invalid_argument(message.str());
  }
}

}  // namespace agglo::dem
