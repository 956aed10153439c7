#pragma once
// Two- and three-body collision experiments with the contact model of dem/contact.hpp (paper
// Sec. 2.2 and 2.4; issue 4 item 7): a projectile sphere hits a target sphere or a bonded doublet,
// head-on or with an impact parameter, with or without lubrication, in a quiescent fluid that exerts
// no force other than lubrication. Outputs: outcome (stick / rebound / breakage of the doublet),
// normal restitution coefficient, contact duration, maximum overlap. A sweep over impact speeds
// gives the critical sticking velocity (refined by bisection).
//
// Integration: velocity Verlet with the collision time step dt_C. Forces are evaluated once per
// step at the new positions with the predicted velocities v + a·dt (a from the previous step), which
// keeps the velocity-dependent damping second-order; the contact histories advance once per step.
// This small integrator is separate from the DNS-DEM multi-time-step integrator.
//
// Units: dimensionless (docs/design.md §2); the CLI `agglo collide` converts SI inputs.
#include <cstddef>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "dem/contact.hpp"

namespace agglo::dem {

// One sphere of the small system. inertia is the moment of inertia (2/5 m r² for a solid sphere).
struct SphereBody {
  Vec3 position = Vec3::Zero();
  Vec3 velocity = Vec3::Zero();
  Vec3 angular_velocity = Vec3::Zero();
  double radius = 0.0;
  double mass = 0.0;
  double inertia = 0.0;
};

// A pair event seen during the last step.
struct PairEventRecord {
  std::size_t i = 0;
  std::size_t j = 0;
  PairEvent event = PairEvent::none;
  double time = 0.0;
  double impact_normal_velocity = 0.0;  // for collisions
  double contact_duration = 0.0;        // for contact_broken
};

// A few spheres interacting pairwise (all pairs, no neighbour search) through PairInteraction,
// advanced by velocity Verlet (see above).
class ContactSystem {
 public:
  ContactSystem(const PairInteraction& interaction, std::vector<SphereBody> bodies);

  // Presets the history of pair (i, j), e.g. a bond that exists at t = 0. Recomputes the forces.
  void set_history(std::size_t i, std::size_t j, const ContactHistory& history);
  const ContactHistory& history(std::size_t i, std::size_t j) const;

  void step(double dt);
  const std::vector<PairEventRecord>& last_events() const { return events_; }

  double time() const { return time_; }
  const std::vector<SphereBody>& bodies() const { return bodies_; }
  Vec3 linear_momentum() const;
  Vec3 angular_momentum() const;  // about the origin, orbital + spin
  double kinetic_energy() const;

 private:
  std::size_t pair_index(std::size_t i, std::size_t j) const;
  void compute_forces(double dt);

  const PairInteraction* interaction_;
  std::vector<SphereBody> bodies_;
  std::vector<ContactHistory> histories_;  // i < j, row-major upper triangle
  std::vector<Vec3> forces_;
  std::vector<Vec3> torques_;
  std::vector<PairEventRecord> events_;
  double time_ = 0.0;
};

enum class CollisionTarget { sphere, doublet };
// Orientation of the doublet axis: along the approach direction (the projectile hits the near
// sphere and pushes it into the far one) or across it (perpendicular to approach and impact offset).
enum class DoubletAxis { along, across };
enum class CollisionOutcome { no_contact, stick, rebound, breakage };

std::string to_string(CollisionOutcome outcome);
std::string to_string(CollisionTarget target);
std::string to_string(DoubletAxis axis);

struct CollisionSetup {
  ContactParameters contact;
  double radius = 0.01;                  // every sphere
  double density = 100.0;                // ρ_p
  double normal_impact_speed = 0.1;      // relative normal approach speed at the start (far field)
  double impact_parameter = 0.0;         // b / (r_1 + r_2), in [0, 1); 0 = head-on
  CollisionTarget target = CollisionTarget::sphere;
  DoubletAxis doublet_axis = DoubletAxis::along;
  double time_step = 6.25e-6;            // dt_C
  double sticking_time = 0.005;          // τ_C: a contact lasting this long is a sticking collision
  double steps_per_contact = 50.0;       // required resolution, checked at start-up (contact_resolution after)
  double max_overlap = 0.1;              // largest resolved overlap / r_p (as DnsDemConfig::max_overlap)
  double max_steps = 1e7;                // bound on the steps of one collision (collision_budget), checked
  bool check_time_step = true;
  std::function<bool()> stop;            // polled every step; true ends the collision (result.interrupted)

  void validate() const;  // std::invalid_argument naming the bad field
};

// The longest a collision of `setup` can run: the free approach over 1.5 interaction ranges at the
// normal impact speed, given up without contact after four times its duration plus tau_C, then at most
// 4 tau_C from the first contact. No wall-clock limit is needed: run_collision stops within `steps`.
struct CollisionBudget {
  double interaction_range = 0.0;  // interaction gap of the pair (lubrication, JKR pull-off)
  double approach_time = 0.0;      // 1.5 interaction ranges at the normal impact speed
  double time = 0.0;               // 4 approach_time + 5 tau_C
  double steps = 0.0;              // time / dt_C, plus the two steps of the last check
};
CollisionBudget collision_budget(const CollisionSetup& setup);

struct CollisionResult {
  CollisionOutcome outcome = CollisionOutcome::no_contact;
  bool contact_formed = false;
  bool projectile_stuck = false;  // the projectile's contact lasted sticking_time
  bool doublet_broken = false;
  double restitution = 0.0;              // −(dh/dt)_after / (dh/dt)_before along the line of centres; 0 if stuck
  double contact_duration = 0.0;         // of the projectile's first contact (≥ sticking_time if stuck)
  double max_overlap = 0.0;              // largest δ of that contact
  double impact_normal_velocity = 0.0;   // normal approach speed when the gap reached h_min
  double simulated_time = 0.0;
  std::size_t steps = 0;
  bool interrupted = false;              // setup.stop() ended it early: the other fields are incomplete
  Vec3 momentum_before = Vec3::Zero(), momentum_after = Vec3::Zero();
  Vec3 angular_momentum_before = Vec3::Zero(), angular_momentum_after = Vec3::Zero();
  double kinetic_energy_before = 0.0, kinetic_energy_after = 0.0;
};

CollisionResult run_collision(const CollisionSetup& setup);

// Why the projectile's contact in `result` is not resolved, or an empty string if it is: it must last
// at least setup.steps_per_contact steps of dt_C (the start-up check predicts this from the Hertz
// contact time, which large overlaps shorten) and its largest overlap must stay within
// setup.max_overlap r_p (the contact laws are small-deformation laws).
std::string contact_resolution(const CollisionSetup& setup, const CollisionResult& result);

struct SweepPoint {
  double speed = 0.0;
  CollisionResult result;
};

struct SweepResult {
  std::vector<SweepPoint> points;                  // the requested speeds, in order
  std::optional<double> critical_sticking_velocity;  // lowest stick → no-stick transition, bisected
  double critical_velocity_bracket = 0.0;           // width of the final bisection bracket
  bool interrupted = false;                         // setup.stop() ended it: points holds the finished ones
};

// Runs `count` speeds evenly spaced in [min_speed, max_speed] (count ≥ 1) and bisects the first
// transition from sticking to not sticking to a relative width `relative_tolerance`.
SweepResult sweep_impact_speeds(const CollisionSetup& setup, double min_speed, double max_speed, int count,
                                double relative_tolerance = 1e-3);

// Bisection of the sticking threshold between a sticking speed and a non-sticking speed; NaN if
// setup.stop() ended it.
double bisect_critical_sticking_velocity(const CollisionSetup& setup, double sticking_speed,
                                         double non_sticking_speed, double relative_tolerance = 1e-3);

}  // namespace agglo::dem
