#include "dem/collision_experiment.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include "dem/jkr.hpp"
#include "flow/reject.hpp"

namespace agglo::dem {

using flow::reject_value;

// ---------------------------------------------------------------------------------------------
// ContactSystem

ContactSystem::ContactSystem(const PairInteraction& interaction, std::vector<SphereBody> bodies)
    : interaction_(&interaction), bodies_(std::move(bodies)) {
  for (const auto& b : bodies_) {
    if (!(b.radius > 0.0)) reject_value("sphere radius", b.radius, "must be > 0");
    if (!(b.mass > 0.0)) reject_value("sphere mass", b.mass, "must be > 0");
    if (!(b.inertia > 0.0)) reject_value("sphere moment of inertia", b.inertia, "must be > 0");
  }
  const std::size_t n = bodies_.size();
  histories_.assign(n * (n - 1) / 2, ContactHistory{});
  forces_.assign(n, Vec3::Zero());
  torques_.assign(n, Vec3::Zero());
  compute_forces(0.0);
  events_.clear();
}

std::size_t ContactSystem::pair_index(std::size_t i, std::size_t j) const {
  if (i == j || i >= bodies_.size() || j >= bodies_.size())
    throw std::invalid_argument("pair (" + std::to_string(i) + ", " + std::to_string(j) + ") is not a pair of this system");
  if (i > j) std::swap(i, j);
  const std::size_t n = bodies_.size();
  return i * n - i * (i + 1) / 2 + (j - i - 1);
}

void ContactSystem::set_history(std::size_t i, std::size_t j, const ContactHistory& history) {
  histories_[pair_index(i, j)] = history;
  if (i > j) {
    // The springs are stored for the ordered pair (min, max).
    auto& h = histories_[pair_index(i, j)];
    h.sliding_spring = -h.sliding_spring;
    h.rolling_spring = -h.rolling_spring;
  }
  compute_forces(0.0);
  events_.clear();
}

const ContactHistory& ContactSystem::history(std::size_t i, std::size_t j) const { return histories_[pair_index(i, j)]; }

void ContactSystem::compute_forces(double dt) {
  events_.clear();
  std::fill(forces_.begin(), forces_.end(), Vec3::Zero());
  std::fill(torques_.begin(), torques_.end(), Vec3::Zero());
  const std::size_t n = bodies_.size();
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = i + 1; j < n; ++j) {
      const SphereBody& a = bodies_[i];
      const SphereBody& b = bodies_[j];
      const BodyKinematics ki{a.position, a.velocity, a.angular_velocity, a.radius, a.mass};
      const BodyKinematics kj{b.position, b.velocity, b.angular_velocity, b.radius, b.mass};
      ContactHistory& h = histories_[pair_index(i, j)];
      PairForces f;
      const double formed_at = h.formed_at;
      const PairEvent event = interaction_->evaluate(ki, kj, b.position - a.position, h, time_, dt, f);
      forces_[i] += f.force_on_i;
      forces_[j] -= f.force_on_i;
      torques_[i] += f.torque_on_i;
      torques_[j] += f.torque_on_j;
      if (event != PairEvent::none) {
        PairEventRecord record{i, j, event, time_, h.impact_normal_velocity, 0.0};
        if (event == PairEvent::contact_broken) record.contact_duration = time_ - formed_at;
        events_.push_back(record);
      }
    }
  }
}

void ContactSystem::step(double dt) {
  if (!(dt > 0.0)) reject_value("time step", dt, "must be > 0");
  const std::size_t n = bodies_.size();
  for (std::size_t k = 0; k < n; ++k) {
    SphereBody& b = bodies_[k];
    const Vec3 acceleration = forces_[k] / b.mass;
    const Vec3 angular_acceleration = torques_[k] / b.inertia;
    b.velocity += 0.5 * dt * acceleration;
    b.angular_velocity += 0.5 * dt * angular_acceleration;
    b.position += dt * b.velocity;
    // Predicted end-of-step velocities for the velocity-dependent forces.
    b.velocity += 0.5 * dt * acceleration;
    b.angular_velocity += 0.5 * dt * angular_acceleration;
  }
  std::vector<Vec3> old_forces = forces_;
  std::vector<Vec3> old_torques = torques_;
  time_ += dt;
  compute_forces(dt);
  for (std::size_t k = 0; k < n; ++k) {
    SphereBody& b = bodies_[k];
    // v(t+dt) = v_half + F(t+dt) dt / 2m = v_predicted + (F(t+dt) − F(t)) dt / 2m.
    b.velocity += 0.5 * dt * (forces_[k] - old_forces[k]) / b.mass;
    b.angular_velocity += 0.5 * dt * (torques_[k] - old_torques[k]) / b.inertia;
  }
}

Vec3 ContactSystem::linear_momentum() const {
  Vec3 p = Vec3::Zero();
  for (const auto& b : bodies_) p += b.mass * b.velocity;
  return p;
}

Vec3 ContactSystem::angular_momentum() const {
  Vec3 l = Vec3::Zero();
  for (const auto& b : bodies_) l += b.mass * b.position.cross(b.velocity) + b.inertia * b.angular_velocity;
  return l;
}

double ContactSystem::kinetic_energy() const {
  double e = 0.0;
  for (const auto& b : bodies_)
    e += 0.5 * b.mass * b.velocity.squaredNorm() + 0.5 * b.inertia * b.angular_velocity.squaredNorm();
  return e;
}

// ---------------------------------------------------------------------------------------------
// The experiment

std::string to_string(CollisionOutcome outcome) {
  switch (outcome) {
    case CollisionOutcome::no_contact: return "no_contact";
    case CollisionOutcome::stick: return "stick";
    case CollisionOutcome::rebound: return "rebound";
    case CollisionOutcome::breakage: return "breakage";
  }
  return "unknown";
}
std::string to_string(CollisionTarget target) { return target == CollisionTarget::sphere ? "sphere" : "doublet"; }
std::string to_string(DoubletAxis axis) { return axis == DoubletAxis::along ? "along" : "across"; }

void CollisionSetup::validate() const {
  contact.validate();
  if (!(radius > 0.0) || !std::isfinite(radius)) reject_value("radius", radius, "must be a finite number > 0");
  if (!(density > 0.0) || !std::isfinite(density)) reject_value("density", density, "must be a finite number > 0");
  if (!(normal_impact_speed > 0.0) || !std::isfinite(normal_impact_speed))
    reject_value("normal impact speed", normal_impact_speed, "must be a finite number > 0");
  if (!(impact_parameter >= 0.0 && impact_parameter < 1.0))
    reject_value("impact parameter", impact_parameter, "must lie in [0, 1) (a fraction of r_1 + r_2)");
  if (!(time_step > 0.0) || !std::isfinite(time_step)) reject_value("time step", time_step, "must be a finite number > 0");
  if (!(sticking_time > 0.0) || !std::isfinite(sticking_time))
    reject_value("sticking time", sticking_time, "must be a finite number > 0");
  if (!(steps_per_contact >= 1.0)) reject_value("steps per contact", steps_per_contact, "must be >= 1");
  if (!(max_overlap > 0.0 && max_overlap <= 1.0)) reject_value("maximum overlap", max_overlap, "must lie in (0, 1] (a fraction of r_p)");
  if (!(max_steps >= 1.0)) reject_value("maximum number of steps", max_steps, "must be >= 1");
  const CollisionBudget budget = collision_budget(*this);
  if (!(budget.steps <= max_steps)) {
    std::ostringstream allowed;
    allowed << "the collision may take " << budget.steps << " steps of dt_C (approach over " << 1.5 * budget.interaction_range
            << " at speed " << normal_impact_speed << ", then up to 5 sticking times); at most " << max_steps << " are allowed";
    reject_value("time step", time_step, allowed.str());
  }
}

CollisionBudget collision_budget(const CollisionSetup& setup) {
  const PairInteraction interaction(setup.contact);
  CollisionBudget b;
  b.interaction_range = interaction.interaction_gap(setup.radius, setup.radius);
  b.approach_time = 1.5 * b.interaction_range / setup.normal_impact_speed;
  b.time = 4.0 * b.approach_time + 5.0 * setup.sticking_time;
  b.steps = b.time / setup.time_step + 2.0;
  return b;
}

namespace {
SphereBody make_sphere(const CollisionSetup& s, const Vec3& position) {
  SphereBody b;
  b.position = position;
  b.radius = s.radius;
  b.mass = 4.0 / 3.0 * std::numbers::pi * s.radius * s.radius * s.radius * s.density;
  b.inertia = 0.4 * b.mass * s.radius * s.radius;
  return b;
}

double normal_gap_rate(const SphereBody& a, const SphereBody& b) {
  const Vec3 d = b.position - a.position;
  return (b.velocity - a.velocity).dot(d / d.norm());
}

double surface_gap(const SphereBody& a, const SphereBody& b) {
  return (b.position - a.position).norm() - a.radius - b.radius;
}
}  // namespace

namespace {
// Projectile (0) on the −x side of the target sphere (1) at the origin, doublet partner (2) bonded
// at rest to it; velocities in the centre-of-mass frame, relative speed along x.
std::vector<SphereBody> initial_bodies(const CollisionSetup& setup, const PairInteraction& interaction,
                                       double relative_speed) {
  const double r = setup.radius;
  const PairScales scales = interaction.scales(r, r);
  const double reach = interaction.interaction_gap(r, r);
  const double contact_distance = 2.0 * r + scales.min_gap;
  const double offset = setup.impact_parameter * contact_distance;
  const double start_distance = 2.0 * r + 1.5 * reach;
  std::vector<SphereBody> bodies;
  bodies.push_back(make_sphere(setup, Vec3(-std::sqrt(start_distance * start_distance - offset * offset), offset, 0.0)));
  bodies.push_back(make_sphere(setup, Vec3::Zero()));
  if (setup.target == CollisionTarget::doublet) {
    if (!(scales.pull_off_force > 0.0))
      reject_value("surface energy", setup.contact.surface_energy, "must be > 0 for a doublet target (nothing holds it together)");
    const double bond_distance = 2.0 * r + scales.min_gap - interaction.equilibrium_overlap(r, r);
    const Vec3 axis = setup.doublet_axis == DoubletAxis::along ? Vec3::UnitX() : Vec3::UnitZ();
    bodies.push_back(make_sphere(setup, bond_distance * axis));
  }
  double target_mass = 0.0;
  for (std::size_t k = 1; k < bodies.size(); ++k) target_mass += bodies[k].mass;
  const double total_mass = target_mass + bodies[0].mass;
  bodies[0].velocity = Vec3(relative_speed * target_mass / total_mass, 0.0, 0.0);
  for (std::size_t k = 1; k < bodies.size(); ++k)
    bodies[k].velocity = Vec3(-relative_speed * bodies[0].mass / total_mass, 0.0, 0.0);
  return bodies;
}

// The projectile's contact as the experiment follows it, step by step.
struct ContactWatch {
  double first_contact_time = 0.0;
  double contact_end_time = 0.0;
  bool in_contact = false;
  bool contact_ended = false;
  std::size_t struck = 1;

  void note_events(const ContactSystem& system, CollisionResult& result) {
    for (const auto& ev : system.last_events()) {
      const bool projectile_pair = ev.i == 0;
      if (!projectile_pair) {
        if (ev.event == PairEvent::contact_broken) result.doublet_broken = true;
        continue;
      }
      if (ev.event == PairEvent::collision) {
        if (!result.contact_formed) {
          result.contact_formed = true;
          first_contact_time = ev.time;
          result.impact_normal_velocity = ev.impact_normal_velocity;
          struck = ev.j;
        }
        in_contact = true;
      } else if (ev.event == PairEvent::contact_broken && ev.j == struck && !contact_ended) {
        contact_ended = true;
        contact_end_time = ev.time;
        result.max_overlap = system.history(0, struck).max_overlap;
      }
    }
    bool projectile_touching = false;
    for (std::size_t k = 1; k < system.bodies().size(); ++k)
      projectile_touching = projectile_touching || system.history(0, k).in_contact;
    in_contact = projectile_touching;
  }

  // The projectile is done once it has stuck (contact for sticking_time) or has left the range of
  // every target sphere; the doublet is done once its bond broke or survived sticking_time after
  // the impact. Slow departures through the lubrication film are cut off after 2 sticking times.
  bool done(const ContactSystem& system, const CollisionSetup& setup, double reach, CollisionResult& result) const {
    const double t = system.time();
    bool projectile_done = false;
    if (in_contact && t - first_contact_time >= setup.sticking_time) {
      result.projectile_stuck = true;
      projectile_done = true;
    } else if (!in_contact) {
      bool free = true;
      for (std::size_t k = 1; k < system.bodies().size(); ++k) {
        const double g = surface_gap(system.bodies()[0], system.bodies()[k]);
        free = free && g > reach && normal_gap_rate(system.bodies()[0], system.bodies()[k]) >= 0.0;
      }
      projectile_done = free || t - contact_end_time > 2.0 * setup.sticking_time;
    }
    const bool doublet = setup.target == CollisionTarget::doublet;
    const bool doublet_done = !doublet || result.doublet_broken || t - first_contact_time >= setup.sticking_time;
    if (projectile_done && doublet_done) return true;
    return t - first_contact_time > 4.0 * setup.sticking_time;  // safety net; cannot normally trigger
  }
};

// The outcome once the experiment has stopped.
void finish(const ContactSystem& system, const CollisionSetup& setup, const ContactWatch& watch, CollisionResult& result) {
  if (result.contact_formed && result.max_overlap == 0.0) result.max_overlap = system.history(0, watch.struck).max_overlap;
  result.simulated_time = system.time();
  result.momentum_after = system.linear_momentum();
  result.angular_momentum_after = system.angular_momentum();
  result.kinetic_energy_after = system.kinetic_energy();
  if (result.contact_formed)
    result.contact_duration = (watch.contact_ended ? watch.contact_end_time : system.time()) - watch.first_contact_time;
  if (result.projectile_stuck) {
    result.restitution = 0.0;
    result.outcome = CollisionOutcome::stick;
  } else if (result.contact_formed) {
    result.restitution =
        normal_gap_rate(system.bodies()[0], system.bodies()[watch.struck]) / setup.normal_impact_speed;
    result.outcome = CollisionOutcome::rebound;
  }
  if (setup.target == CollisionTarget::doublet)
    result.doublet_broken = result.doublet_broken || !system.history(1, 2).in_contact;
  if (result.doublet_broken) result.outcome = CollisionOutcome::breakage;
}
}  // namespace

CollisionResult run_collision(const CollisionSetup& setup) {
  setup.validate();
  const PairInteraction interaction(setup.contact);
  const double r = setup.radius;
  const double reach = interaction.interaction_gap(r, r);
  const double cos_angle = std::sqrt(1.0 - setup.impact_parameter * setup.impact_parameter);
  const double relative_speed = setup.normal_impact_speed / cos_angle;
  const std::vector<SphereBody> bodies = initial_bodies(setup, interaction, relative_speed);
  if (setup.check_time_step)
    interaction.check_collision_time_step(setup.time_step, r, r, bodies[0].mass, bodies[1].mass, relative_speed,
                                          setup.steps_per_contact);

  ContactSystem system(interaction, bodies);
  if (setup.target == CollisionTarget::doublet) {
    ContactHistory bond;
    bond.in_contact = true;
    bond.formed_at = -std::numeric_limits<double>::infinity();  // bonded long before the experiment
    system.set_history(1, 2, bond);
  }

  CollisionResult result;
  result.momentum_before = system.linear_momentum();
  result.angular_momentum_before = system.angular_momentum();
  result.kinetic_energy_before = system.kinetic_energy();

  // Time limits (collision_budget): the free approach, then at most the sticking time in contact,
  // then the departure.
  const double dt = setup.time_step;
  const double give_up_without_contact = 4.0 * collision_budget(setup).approach_time + setup.sticking_time;
  ContactWatch watch;
  while (true) {
    if (setup.stop && setup.stop()) {
      result.interrupted = true;
      break;
    }
    system.step(dt);
    ++result.steps;
    watch.note_events(system, result);
    if (!result.contact_formed) {
      if (system.time() > give_up_without_contact) break;
      continue;
    }
    if (watch.done(system, setup, reach, result)) break;
  }
  finish(system, setup, watch, result);
  return result;
}

double bisect_critical_sticking_velocity(const CollisionSetup& setup, double sticking_speed,
                                         double non_sticking_speed, double relative_tolerance) {
  if (!(relative_tolerance > 0.0)) reject_value("relative tolerance", relative_tolerance, "must be > 0");
  CollisionSetup trial = setup;
  double lo = sticking_speed;
  double hi = non_sticking_speed;
  while (std::abs(hi - lo) > relative_tolerance * std::abs(hi)) {
    trial.normal_impact_speed = 0.5 * (lo + hi);
    const CollisionResult r = run_collision(trial);
    if (r.interrupted) return std::numeric_limits<double>::quiet_NaN();
    (r.outcome == CollisionOutcome::stick ? lo : hi) = trial.normal_impact_speed;
  }
  return 0.5 * (lo + hi);
}

std::string contact_resolution(const CollisionSetup& setup, const CollisionResult& result) {
  if (!result.contact_formed || result.interrupted) return {};
  std::ostringstream why;
  const double steps = result.contact_duration / setup.time_step;
  if (steps < setup.steps_per_contact * (1.0 - 1e-9))
    why << "the contact lasted " << steps << " steps of dt_C, fewer than the " << setup.steps_per_contact << " required";
  if (result.max_overlap > setup.max_overlap * setup.radius)
    why << (why.tellp() > 0 ? "; " : "") << "the overlap reached " << result.max_overlap / setup.radius
        << " r_p, beyond the " << setup.max_overlap << " r_p of the small-deformation contact laws";
  return why.str();
}

SweepResult sweep_impact_speeds(const CollisionSetup& setup, double min_speed, double max_speed, int count,
                                double relative_tolerance) {
  if (!(min_speed > 0.0)) reject_value("minimum sweep speed", min_speed, "must be > 0");
  if (!(max_speed >= min_speed)) reject_value("maximum sweep speed", max_speed, "must be >= the minimum speed");
  if (count < 1) reject_value("number of sweep speeds", count, "must be >= 1");
  SweepResult sweep;
  CollisionSetup trial = setup;
  for (int k = 0; k < count; ++k) {
    trial.normal_impact_speed = count == 1 ? min_speed : min_speed + (max_speed - min_speed) * k / (count - 1);
    const CollisionResult r = run_collision(trial);
    if (r.interrupted) {
      sweep.interrupted = true;
      return sweep;
    }
    sweep.points.push_back({trial.normal_impact_speed, r});
  }
  for (std::size_t k = 0; k + 1 < sweep.points.size(); ++k) {
    if (sweep.points[k].result.outcome == CollisionOutcome::stick &&
        sweep.points[k + 1].result.outcome != CollisionOutcome::stick) {
      const double v = bisect_critical_sticking_velocity(setup, sweep.points[k].speed, sweep.points[k + 1].speed,
                                                         relative_tolerance);
      if (std::isnan(v)) {
        sweep.interrupted = true;
        break;
      }
      sweep.critical_sticking_velocity = v;
      sweep.critical_velocity_bracket = relative_tolerance * v;
      break;
    }
  }
  return sweep;
}

}  // namespace agglo::dem
