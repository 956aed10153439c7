#pragma once
// Time integration of eq:eoma / eq:eomb with the paper's multiple time steps (Sec. 2.4).
//
// Scheme: velocity Verlet (kick-drift-kick) in which the linear drag and drag-torque terms of the
// second half-kick are implicit:
//     v_h   = v_n + dt/(2m) F_n
//     x_n+1 = x_n + dt v_h
//     forces at (x_n+1, v_h): contact F_C, fluid F^F(v) = F_L + beta (u - v)   (beta, u, F_L frozen)
//     v_n+1 = [v_h + dt/(2m) (F_C + F_L + beta u)] / (1 + beta dt/(2m))
//     F_n+1 = F_C + F_L + beta (u - v_n+1)
// with beta, u, F_L re-evaluated once at the end-of-step velocity (second_half_kick) so that
// velocity-dependent lift and drag corrections stay second order.
// (and the same for Omega with I, M_C, beta_r = pi mu d^3 and omega/2). For pure drag this is the
// trapezoidal rule, second order and A-stable, so the particle time step is not limited by tau_p.
// Position-dependent (contact) forces see the standard second-order velocity Verlet; the damping
// and friction of the contact law see the half-step velocity (as in LAMMPS' granular package).
//
// Multiple time steps: every particle advances with dt_P unless a pair it belongs to is "near",
// in which case it and every particle connected to it through near pairs (a cluster) is rewound to
// the start of the step and advanced with dt_C = dt_P / n_sub (n_sub integer). A pair is near if it
// is in contact, or if the surface gap along the free dt_P trajectories (straight segments inside
// one Verlet step) comes below PairInteraction::interaction_gap at any point of the step. Clusters
// are then integrated with dt_C; if a cluster particle comes within interaction range of a particle
// outside its cluster at any collision sub-step (the other one moving on its own trajectory), the two
// are merged and the step of both is redone. The fluid field is frozen over dt_F (the flow updates
// it every dt_F). Free particles see it at their end-of-step position every dt_P (interpolated, or
// carried from a per-fluid-step linearisation: SystemParameters::fluid_sampling). Cluster members
// get their fluid force laws evaluated at the particle time step only (once, at the predicted
// mid-step position; coefficients held over the sub-steps, drag implicit at every sub-step);
// the contact forces are evaluated at every dt_C.
//
// Settled clusters (optional, TimeSteps::bonded > dt_C; not in the paper): a cluster whose near
// pairs are all contacts older than the settle time and not stretched beyond their formation
// overlap (δ >= 0), none of whose members was hit within it, and that no outside particle
// approaches, is an agglomerate at rest in its bonds. dt_C resolves an
// impact (the Hertz duration); such a cluster has no impact to resolve, only its bonded vibration
// modes, so it is integrated with dt_B = dt_P / n_B chosen to resolve the fastest of them
// (PairInteraction::recommended_bonded_time_step). If anything happens in that step (a contact forms
// or breaks or is stretched to δ < 0, a non-contact pair comes within interaction range) the step
// is discarded and redone with dt_C, so every event, and the approach of a bond to its rupture on
// the tensile JKR branch, is resolved as in the paper's scheme.
#include <string>

#include "dem/fluid_force.hpp"
#include "dem/types.hpp"

namespace agglo::dem {

struct TimeSteps {
  double particle = 2.5e-4;     // dt_P
  double collision = 6.25e-6;   // dt_C; dt_P / dt_C must be an integer (within 1e-9)
  // dt_B, the step of settled agglomerates (System, "settled clusters"); 0 = dt_C (the paper's scheme).
  // dt_B / dt_C and dt_P / dt_B must be integers.
  double bonded = 0.0;
  // Throws std::invalid_argument naming "particle time step", "collision time step" or "bonded time step".
  void validate() const;
  int substeps() const;         // dt_P / dt_C
  int bonded_substeps() const;  // dt_P / dt_B (= substeps() for bonded = 0)
};

// First half-kick: v + dt/(2m) F.
inline Vec3 half_kick(const Vec3& v, const Vec3& force, double mass, double dt) { return v + (0.5 * dt / mass) * force; }

// Second half-kick with implicit drag: returns v_n+1 for the half-step velocity v_h, the explicit
// force (contact + lift) and the linear fluid drag (coefficient, target velocity).
inline Vec3 implicit_half_kick(const Vec3& v_half, const Vec3& explicit_force, double drag_coefficient,
                               const Vec3& drag_target, double mass, double dt) {
  const double h = 0.5 * dt / mass;
  const double inverse_denominator = 1.0 / (1.0 + h * drag_coefficient);  // one division, not three
  return inverse_denominator * (v_half + h * (explicit_force + drag_coefficient * drag_target));
}

// The second half-kick of the scheme for one particle. The fluid terms depend on the velocity
// (Re_p in eq:di, the slip in the lift forces), so they are evaluated at the half-step velocity,
// the implicit kick is taken, the terms are evaluated again at that end-of-step estimate and the
// kick is repeated from v_h: the velocity-dependent explicit forces are then centred to O(dt^2)
// and the scheme stays second order. `input` holds the half-step velocities and the fluid sample
// at the new position; v and omega receive the end-of-step values; the returned terms belong to
// them (their total_force(v) is F^F at the end of the step).
FluidForceTerms second_half_kick(const FluidForceModel& model, FluidForceInput& input, const Vec3& contact_force,
                                 const Vec3& contact_torque, double mass, double inertia, double dt, Vec3& v,
                                 Vec3& omega);

// Smallest surface gap between two spheres moving on straight segments over one step:
// relative position d(s) = d0 + s (delta_j - delta_i), s in [0, 1]; gap = |d| - r_i - r_j.
double minimum_gap_along_segments(const Vec3& d0, const Vec3& relative_displacement, double radius_sum);

}  // namespace agglo::dem
