#include "dem/contact.hpp"
#include "flow/reject.hpp"

#include <algorithm>
#include <cmath>
#include <iterator>
#include <limits>
#include <numbers>
#include <sstream>

#include <optional>
#include <variant>

#include "dem/contact_tangential.hpp"
#include "dem/damping.hpp"
#include "dem/jkr.hpp"
#include "dem/lubrication.hpp"

namespace agglo::dem {

namespace {

void require_positive(const std::string& name, double value) {
  if (!(value > 0.0) || !std::isfinite(value)) flow::reject_value(name, value, "must be a finite number > 0");
}
void require_non_negative(const std::string& name, double value) {
  if (!(value >= 0.0) || !std::isfinite(value)) flow::reject_value(name, value, "must be a finite number >= 0");
}

double effective_mass(double mi, double mj) { return mi * mj / (mi + mj); }

// The normal law's scales of a radius pair, once per pair of radii and thread rather than per call
// (rigid agglomerates ask for every bond at every step; the JKR scales take a cube root).
template <class Law>
const typename Law::Scales& bond_scales(const Law& law, double ri, double rj) {
  struct Cached {
    double ri = -1.0, rj = -1.0;
    std::optional<Law> law;
    typename Law::Scales scales;
  };
  thread_local Cached cached;
  if (cached.ri != ri || cached.rj != rj || !cached.law || !(*cached.law == law)) {
    cached.scales = law.scales(ri * rj / (ri + rj));
    cached.ri = ri;
    cached.rj = rj;
    cached.law = law;
  }
  return cached.scales;
}

// The scales and damping constants of a pair of bodies. They depend on the pair's radii, masses
// and the material only; a run evaluates the same few pairs millions of times per unit time, so
// they are kept for the last pair, one entry per thread and law.
template <class Law>
struct PairConstants {
  double reduced = 0.0, mass = 0.0, alpha = 0.0;
  std::optional<Law> law;
  typename Law::Scales scales;
  typename Law::DampingScales damping;
};

template <class Law>
const PairConstants<Law>& pair_constants(const Law& law, double reduced, double mass, double alpha) {
  thread_local PairConstants<Law> cached;
  if (!cached.law || cached.reduced != reduced || cached.mass != mass || !(*cached.law == law) || cached.alpha != alpha) {
    cached.scales = law.scales(reduced);
    cached.damping = law.damping_scales(cached.scales, alpha, mass);
    cached.reduced = reduced;
    cached.mass = mass;
    cached.alpha = alpha;
    cached.law = law;
  }
  return cached;
}

// Lubrication (eq:lubrication) of a pair out of contact: zero beyond h_max.
void add_lubrication(const ContactParameters& p, double reduced, double gap, double gap_rate, const Vec3& n,
                     PairForces& out) {
  if (!p.lubrication || p.fluid_viscosity == 0.0) return;
  const double max_gap = p.lubrication_max_gap_factor * 2.0 * reduced;
  if (gap > max_gap) return;
  const double f = lubrication_force(p.fluid_viscosity, reduced, gap, gap_rate);
  out.force_on_i = -f * n;
}

// Formation and rupture: a pair out of contact at δ > 0 forms a contact (a collision), one in
// contact below the law's rupture overlap breaks (the history then keeps formed_at, the impact
// velocity and the largest overlap for the event).
PairEvent update_contact_state(ContactHistory& history, double overlap, double rupture_overlap, double gap,
                               double gap_rate, double time) {
  if (!history.in_contact) {
    history = ContactHistory{};
    history.in_contact = true;
    history.formed_at = time;
    history.impact_normal_velocity = -gap_rate;
    history.gap = gap;
    history.overlap = overlap;
    return PairEvent::collision;
  }
  if (overlap < rupture_overlap) {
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
  return PairEvent::none;
}

// The forces of a pair in contact: the normal force (elastic minus damping, positive = repulsive)
// along n, and the three spring–dashpot–sliders at the contact point (eq:dem_b – eq:dem_d).
void contact_forces(const BodyKinematics& i, const BodyKinematics& j, const Vec3& n, double distance,
                    double reduced, double normal_force, const NormalContact& c, double pull_off_force,
                    const ContactParameters& p, double effective_shear, double dt, ContactHistory& history,
                    PairForces& out) {
  const double ri = i.radius;
  const double rj = j.radius;
  const double a = c.contact_radius;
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
  const double k_t = tangential_stiffness(effective_shear, a);
  const double slide_limit = sliding_limit(p.friction_coefficient, c.force, pull_off_force);
  SliderOutcome slide;
  const Vec3 sliding_force =
      vector_spring_dashpot_slider(history.sliding_spring, sliding_velocity, dt, k_t, c.damping, slide_limit, slide);
  history.sliding = slide.slipping;
  force_on_i += sliding_force;
  Vec3 torque_i = (arm_i * n).cross(sliding_force);
  Vec3 torque_j = (arm_j * n).cross(sliding_force);

  // Twisting (eq:dem_c, eqcrit_b): a couple about n.
  SliderOutcome twist;
  const double twist_torque = scalar_spring_dashpot_slider(history.twisting_spring, twist_rate, dt, 0.5 * k_t * a * a,
                                                           0.5 * c.damping * a * a, twisting_limit(a, slide_limit), twist);
  history.twisting = twist.slipping;
  torque_i += twist_torque * n;
  torque_j -= twist_torque * n;

  // Rolling (eq:dem_d, eqcrit_c): a couple about the axis n × ζ_R.
  SliderOutcome roll;
  const Vec3 rolling_resistance =
      vector_spring_dashpot_slider(history.rolling_spring, rolling_velocity, dt, c.rolling_stiffness, c.rolling_damping,
                                   c.rolling_stiffness * p.critical_rolling_angle * reduced, roll);
  history.rolling = roll.slipping;
  const Vec3 rolling_torque = rolling_resistance.cross(n);
  torque_i += rolling_torque;
  torque_j -= rolling_torque;

  out.force_on_i = force_on_i;
  out.torque_on_i = torque_i;
  out.torque_on_j = torque_j;
}

// The geometry of a pair: n from i to j, the surface gap h, the overlap δ = h_min − h, dh/dt.
struct PairGeometry {
  double distance, reduced, gap, overlap, gap_rate;
  Vec3 n;
};

// The pair in contact (or coming into it): the normal law, formation and rupture, the sliders.
template <class Law>
PairEvent evaluate_contact(const Law& law, const ContactParameters& p, double effective_shear, double alpha,
                           const BodyKinematics& i, const BodyKinematics& j, const PairGeometry& g,
                           ContactHistory& history, double time, double dt, PairForces& out) {
  const double mass = effective_mass(i.mass, j.mass);
  const PairConstants<Law>& pair = pair_constants(law, g.reduced, mass, alpha);
  const PairEvent event =
      update_contact_state(history, g.overlap, law.rupture_overlap(pair.scales), g.gap, g.gap_rate, time);
  if (event == PairEvent::contact_broken) return event;
  history.max_overlap = std::max(history.max_overlap, g.overlap);

  const NormalContact c = law.contact(pair.scales, pair.damping, g.overlap, history.radius_ratio);
  history.radius_ratio = c.radius_ratio;
  // Normal force (eq:dem_a), positive = repulsive; the damping resists the normal relative motion.
  const double normal_force = c.force - c.damping * g.gap_rate;
  contact_forces(i, j, g.n, g.distance, g.reduced, normal_force, c, law.pull_off_force(pair.scales), p,
                 effective_shear, dt, history, out);
  return event;
}

double effective_young_of(const ContactParameters& p) {
  // eq:delta_eij for two particles of the same material.
  return p.young_modulus / (2.0 * (1.0 - p.poisson_ratio * p.poisson_ratio));
}

}  // namespace

void ContactParameters::validate() const {
  require_positive("young_modulus", young_modulus);
  if (!(poisson_ratio >= 0.0 && poisson_ratio < 0.5)) flow::reject_value("poisson_ratio", poisson_ratio, "must lie in [0, 0.5)");
  require_non_negative("surface_energy", surface_energy);
  if (!(restitution > 0.0 && restitution <= 1.0)) flow::reject_value("restitution", restitution, "must lie in (0, 1]");
  require_non_negative("friction_coefficient", friction_coefficient);
  require_non_negative("critical_rolling_angle", critical_rolling_angle);
  require_non_negative("fluid_viscosity", fluid_viscosity);
  require_positive("lubrication_min_gap_factor", lubrication_min_gap_factor);
  require_positive("lubrication_max_gap_factor", lubrication_max_gap_factor);
  if (lubrication && !(lubrication_max_gap_factor > lubrication_min_gap_factor))
    flow::reject_value("lubrication_max_gap_factor", lubrication_max_gap_factor,
           "must exceed lubrication_min_gap_factor = " + std::to_string(lubrication_min_gap_factor));
  if (find_normal_law(normal_law) == nullptr)
    throw std::invalid_argument("normal_law = " + normal_law + " is not allowed: must be one of " + normal_law_keywords());
}

PairInteraction::PairInteraction(const ContactParameters& parameters)
    : parameters_((parameters.validate(), parameters)),
      effective_young_(effective_young_of(parameters_)),
      normal_law_(make_normal_law(parameters_.normal_law, effective_young_, parameters_.surface_energy)) {
  const double e = parameters_.young_modulus;
  const double sigma = parameters_.poisson_ratio;
  const double shear = e / (2.0 * (1.0 + sigma));
  effective_shear_ = shear / (2.0 * (2.0 - sigma));
  alpha_ = restitution_damping_alpha(parameters_.restitution);
}

PairScales PairInteraction::scales(double ri, double rj) const {
  require_positive("radius of body i", ri);
  require_positive("radius of body j", rj);
  const double reduced = ri * rj / (ri + rj);
  return std::visit(
      [&](const auto& law) {
        const auto s = law.scales(reduced);
        return PairScales{reduced,
                          law.pull_off_force(s),
                          law.bond(s, 0.0).contact_radius,
                          -law.rupture_overlap(s),
                          parameters_.lubrication_min_gap_factor * 2.0 * reduced,
                          parameters_.lubrication_max_gap_factor * 2.0 * reduced};
      },
      normal_law_);
}

double PairInteraction::equilibrium_overlap(double ri, double rj) const {
  const double reduced = scales(ri, rj).reduced_radius;
  return std::visit([&](const auto& law) { return law.equilibrium_overlap(law.scales(reduced)); }, normal_law_);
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
  if (!(distance > 0.0)) flow::reject_value("distance between the centres of a pair", distance, "must be > 0");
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

  // Outside any range and not in contact: no law needed (the common case in a neighbour list).
  if (!history.in_contact && overlap <= 0.0) {
    add_lubrication(parameters_, reduced, gap, gap_rate, n, out);
    return PairEvent::none;
  }
  // In contact: one dispatch to the code of the normal law.
  const PairGeometry g{distance, reduced, gap, overlap, gap_rate, n};
  return std::visit(
      [&](const auto& law) {
        return evaluate_contact(law, parameters_, effective_shear_, alpha_, i, j, g, history, time, dt, out);
      },
      normal_law_);
}

BondLimits PairInteraction::bond_limits(double ri, double rj, double radius_ratio) const {
  return std::visit(
      [&](const auto& law) {
        const auto& s = bond_scales(law, ri, rj);
        BondLimits limits;
        const double pull_off = law.pull_off_force(s);
        if (!(pull_off > 0.0)) return limits;
        const NormalContact bond = law.bond(s, radius_ratio);
        limits.tensile = pull_off;
        limits.sliding = sliding_limit(parameters_.friction_coefficient, bond.force, pull_off);
        limits.twisting = twisting_limit(bond.contact_radius, limits.sliding);
        limits.rolling = bond.rolling_stiffness * parameters_.critical_rolling_angle * (ri * rj / (ri + rj));
        return limits;
      },
      normal_law_);
}

double PairInteraction::static_overlap(double ri, double rj, double normal_force, double& radius_ratio) const {
  return std::visit(
      [&](const auto& law) { return law.static_overlap(bond_scales(law, ri, rj), normal_force, radius_ratio); },
      normal_law_);
}

void PairInteraction::set_static_springs(double ri, double rj, const Vec3& n, const Vec3& force_on_i,
                                         const Vec3& couple_on_i, ContactHistory& history) const {
  std::visit(
      [&](const auto& law) {
        const auto& s = bond_scales(law, ri, rj);
        if (!(law.pull_off_force(s) > 0.0)) return;  // no adhesion: no bond to load
        const NormalContact bond = law.bond(s, history.radius_ratio);
        const double a = bond.contact_radius;
        const double k_t = tangential_stiffness(effective_shear_, a);
        const double k_r = bond.rolling_stiffness;
        const Vec3 shear = force_on_i - force_on_i.dot(n) * n;
        const double twist = couple_on_i.dot(n);
        const Vec3 rolling = couple_on_i - twist * n;
        history.sliding_spring = -shear / k_t;
        history.twisting_spring = -twist / (0.5 * k_t * a * a);
        history.rolling_spring = rolling.cross(n) / k_r;
      },
      normal_law_);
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
  std::visit(
      [&](const auto& law) {
        const auto bond = law.scales(s.reduced_radius);
        if (law.pull_off_force(bond) > 0.0)
          shortest = std::min(shortest, 2.0 * std::numbers::pi * std::sqrt(mass / law.equilibrium_stiffness(bond)));
      },
      normal_law_);
  if (!std::isfinite(shortest))
    flow::reject_value("maximum impact speed", max_impact_speed, "must be > 0 for a non-adhesive contact (nothing else sets the contact time)");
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
  return std::visit(
      [&](const auto& law) {
        const auto scales = law.scales(s.reduced_radius);
        if (!(law.pull_off_force(scales) > 0.0)) return std::numeric_limits<double>::infinity();
        const NormalContact rest = law.bond(scales, 1.0);
        const double a0 = rest.contact_radius;
        const double sliding_stiffness = tangential_stiffness(effective_shear_, a0);
        const double inverse_sliding_mass = 1.0 / mi + 1.0 / mj + ri * ri / inertia_i + rj * rj / inertia_j;
        const double inverse_relative_inertia = 1.0 / inertia_i + 1.0 / inertia_j;
        // ω² = stiffness × inverse inertia of each mode.
        const double omega_squared[] = {
            law.equilibrium_stiffness(scales) / effective_mass(mi, mj),
            sliding_stiffness * inverse_sliding_mass,
            0.5 * sliding_stiffness * a0 * a0 * inverse_relative_inertia,
            rest.rolling_stiffness * s.reduced_radius * inverse_relative_inertia,
        };
        const double fastest = *std::max_element(std::begin(omega_squared), std::end(omega_squared));
        return 2.0 * std::numbers::pi / std::sqrt(fastest) / steps_per_period;
      },
      normal_law_);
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

void PairInteraction::check_bonded_time_step(double dt, double ri, double rj, double mi, double mj, double inertia_i,
                                             double inertia_j, double steps_per_period) const {
  const double largest = recommended_bonded_time_step(ri, rj, mi, mj, inertia_i, inertia_j, steps_per_period);
  if (!(dt > 0.0) || dt > largest * (1.0 + 1e-12)) {
    std::ostringstream message;
    message << "bonded time step = " << dt << " is not allowed: the bonded contact of radii " << ri << ", " << rj
            << " and masses " << mi << ", " << mj << " needs dt <= " << largest << " (" << steps_per_period
            << " steps per period of its fastest vibration mode)";
    throw std::invalid_argument(message.str());
  }
}

}  // namespace agglo::dem
