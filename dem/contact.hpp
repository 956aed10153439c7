#pragma once
// Pair interaction of two adhesive elastic spheres: the Marshall (2009) soft-sphere contact model of
// the paper (Sec. 2.2, eq:dem_a … eqcrit) plus the squeeze-film lubrication force eq:lubrication.
// It is composed per kind, as LAMMPS' granular pair style and MercuryDPM compose theirs:
//   normal law     elastic force, its damping and rolling stiffness   dem/normal_law.hpp (JKR: dem/jkr.hpp)
//   damping        Tsuji's α(e0), η = α √(2m* k)                       dem/damping.hpp
//   tangential     sliding, twisting and rolling spring–dashpot–sliders dem/contact_tangential.hpp
//   lubrication    squeeze film between h_min and h_max                dem/lubrication.hpp
// The queries that bonds and settled clusters need (equilibrium overlap, bond limits, static
// overlap and springs, time-step limits) go through the normal law as well.
// All quantities are dimensionless (docs/design.md §2: L0 = 1 mm, U0 = 10 m/s, T0 = 1e-4 s, M0 = 1e-9 kg;
// stress unit M0/(L0 T0²) = 100 Pa, surface-energy unit M0/T0² = 0.1 J/m²).
//
// Geometry and sign conventions (used everywhere in dem/contact*, dem/jkr*, dem/lubrication*):
//  * n = (x_j − x_i)/|x_j − x_i| points from i to j; surface gap h = |x_j − x_i| − r_i − r_j.
//  * The paper keeps a minimum gap h_min = 2e-4 r_p between "touching" surfaces and starts the
//    contact mechanics at h < h_min. The JKR overlap is therefore measured from that gap:
//        δ = h_min − h,
//    so a contact forms when δ > 0 (h < h_min) and breaks when δ < −δ_C (h > h_min + δ_C).
//  * Scalar normal forces are positive when repulsive: F_NE = 4 F_C (â³ − â^{3/2}) (eq:dem_a with
//    the paper's sign flipped because the paper writes the force on i along n). The force on i is
//    −(F_NE + F_ND) n, the force on j is the opposite.
//  * r_p in h_max = 0.01 r_p and h_min = 2e-4 r_p is the particle radius for equal spheres; for
//    unequal spheres r_p → 2R with R = (1/r_i + 1/r_j)⁻¹ the reduced radius (identical for r_i = r_j).
#include <stdexcept>
#include <string>

#include "dem/normal_law.hpp"
#include "dem/types.hpp"

namespace agglo::dem {

// Default Young's modulus (dimensionless; 1e6 ≙ 100 MPa). The paper gives none. It is the stiffest
// round value for which dt_C = 6.25e-6 resolves a contact with ≥ 50 steps over the paper's range
// (r_p = 0.005–0.0125, ρ_p = 10–320, Ad ≤ 13; impact speeds up to v_n = 0.5 for the lightest
// particles r_p = 0.005, ρ_p ≤ 20, up to v_n = 1 otherwise; the paper's v_n stay below ≈ 2u' = 0.56).
// The binding constraint is the Hertz duration 2.868 (m*²/(R E_ij² v))^{1/5} of the lightest pair
// (51 steps at r_p = 0.005, ρ_p = 10, v_n = 0.5); the bonded JKR oscillation is slower.
// See PairInteraction::recommended_collision_time_step and tests/dem/contact_test.cpp.
inline constexpr double kDefaultYoungModulus = 1.0e6;
inline constexpr double kDefaultPoissonRatio = 0.3;

// Material-pair properties (both particles of the same material), dimensionless.
struct ContactParameters {
  double young_modulus = kDefaultYoungModulus;  // E of each particle
  double poisson_ratio = kDefaultPoissonRatio;  // σ, in [0, 0.5)
  double surface_energy = 1.0;                  // γ (half the work of separation per area); 0 → Hertz
  double restitution = 0.3;                     // e0 of a non-adhesive collision, (0, 1] (paper gives none)
  double friction_coefficient = 0.3;            // μ_S in eqcrit_a
  double critical_rolling_angle = 0.01;         // θ_crit in eqcrit_c
  bool lubrication = true;                      // eq:lubrication on/off
  double fluid_viscosity = 0.001;               // μ = ρ_f ν with ρ_f = 1
  double lubrication_max_gap_factor = 0.01;     // h_max / r_p: lubrication acts for h_min ≤ h ≤ h_max
  double lubrication_min_gap_factor = 2e-4;     // h_min / r_p; contact mechanics start at h < h_min
  std::string normal_law = "jkr";               // keyword of dem/normal_law.hpp (kNormalLaws)

  // Throws std::invalid_argument naming the bad field, its value and what is allowed.
  void validate() const;
};

// What the pair law needs to know about one body (a sphere). angular_velocity is Ω in the lab frame.
struct BodyKinematics {
  Vec3 position = Vec3::Zero();
  Vec3 velocity = Vec3::Zero();
  Vec3 angular_velocity = Vec3::Zero();
  double radius = 0.0;
  double mass = 0.0;
};

// State of one pair that persists between calls (plain data: copy it into a checkpoint as is).
// A default-constructed history means "never touched". The springs live in the tangent plane of
// the current contact normal; evaluate() rotates them with the contact frame.
struct ContactHistory {
  bool in_contact = false;
  double formed_at = 0.0;                // time at which the current contact formed (h reached h_min)
  double impact_normal_velocity = 0.0;   // approach speed −(v_j − v_i)·n when the contact formed (> 0)
  double max_overlap = 0.0;              // largest δ during the current contact
  double overlap = 0.0;                  // δ = h_min − h at the last call (also out of contact)
  double gap = 0.0;                      // h at the last call
  double radius_ratio = 0.0;             // JKR â = a/a0 at the last call in contact (start of the next
                                         // inverse of eq:delta_a; 0 = none)
  Vec3 sliding_spring = Vec3::Zero();    // ∫ v_S dt (tangential displacement, eq:dem_b)
  Vec3 rolling_spring = Vec3::Zero();    // ∫ v_L dt (rolling displacement, eq:dem_d)
  double twisting_spring = 0.0;          // ∫ Ω_T·n dt (twist angle, eq:dem_c)
  bool sliding = false;                  // the sliding spring was truncated at F_S,crit at the last call
  bool rolling = false;                  // the rolling spring was truncated at M_R,crit
  bool twisting = false;                 // the twisting spring was truncated at M_T,crit
};

// Forces and torques of one pair. The force on j is −force_on_i; the torques differ because the
// lever arms differ and the rolling/twisting couples act oppositely.
struct PairForces {
  Vec3 force_on_i = Vec3::Zero();
  Vec3 torque_on_i = Vec3::Zero();
  Vec3 torque_on_j = Vec3::Zero();
};

enum class PairEvent {
  none,
  collision,       // the gap reached h_min: contact formed this call, v_n is in the history
  contact_broken,  // δ fell below −δ_C: the contact (bond) broke this call
};

// Derived pair constants for two radii (reduced radius, JKR scales, lubrication gaps).
struct PairScales {
  double reduced_radius;     // R = (1/r_i + 1/r_j)⁻¹
  double pull_off_force;     // F_C = 3πγR
  double equilibrium_radius; // a0 = (9πγR²/E_ij)^{1/3} (0 for γ = 0)
  double critical_overlap;   // δ_C = a0²/(2·6^{1/3} R) (0 for γ = 0)
  double min_gap;            // h_min = factor · 2R
  double max_gap;            // h_max = factor · 2R
};

// The loads a bond of contact radius ratio â can carry before it ruptures or yields (forces and
// moments, dimensionless): tensile pull-off F_C (the rupture load under force control), the
// sliding limit F_S,crit = μ_S |F_NE + 2F_C| (eqcrit_a), the twisting limit 3π a F_S,crit / 16
// (eqcrit_b) and the rolling limit k_R θ_crit R (eqcrit_c), with F_NE, a and k_R of the normal law's
// bond at â (JKR: F_NE = 4F_C (â³ − â^{3/2}), k_R = 4 F_C â^{3/2}).
struct BondLimits {
  double tensile = 0.0;
  double sliding = 0.0;
  double twisting = 0.0;
  double rolling = 0.0;
};

class PairInteraction {
 public:
  explicit PairInteraction(const ContactParameters& parameters);  // validates the parameters

  const ContactParameters& parameters() const { return parameters_; }
  const NormalLaw& normal_law() const { return normal_law_; }
  double effective_young_modulus() const { return effective_young_; }  // E_ij, eq:delta_eij
  double effective_shear_modulus() const { return effective_shear_; }  // G_ij, eq:delta_eij
  double damping_coefficient_alpha() const { return alpha_; }          // α(e0), DESIGN §3

  PairScales scales(double ri, double rj) const;

  // Computes the pair forces for this time step and advances the pair history by dt.
  // i_to_j = x_j − x_i with the minimum image already applied (positions are not used for the
  // geometry). Call exactly once per pair per (collision) time step, with the velocities at which
  // the forces are wanted. `out` is overwritten; it is zero when the pair is out of range
  // (gap above interaction_gap and not in contact). Events are reported through the return value.
  PairEvent evaluate(const BodyKinematics& i, const BodyKinematics& j, const Vec3& i_to_j,
                     ContactHistory& history, double time, double dt, PairForces& out) const;

  // Limits of a bond between spheres of radii ri, rj at contact radius ratio â (ContactHistory::
  // radius_ratio; 0, "not known", is read as â = 1, the bond at rest). Zero without adhesion.
  BondLimits bond_limits(double ri, double rj, double radius_ratio) const;

  // Sets the tangential springs of a bond at rest under a static load: the bond exerts on body i
  // the force force_on_i (its part across n is the sliding force) and the couple couple_on_i about
  // the contact point (its part along n the twisting, across n the rolling resistance); n is the
  // unit vector from i to j. With the rates zero, eq:dem_b – eq:dem_d give
  //   ζ_S = −F_⊥ / k_T,   φ_T = −(M·n) / (k_T a²/2),   ζ_R = (M_⊥ × n) / k_R,
  // k_T = 8 G_ij a, k_R of the normal law's bond, at the history's â. The normal state (overlap) is
  // left alone.
  void set_static_springs(double ri, double rj, const Vec3& n, const Vec3& force_on_i, const Vec3& couple_on_i,
                          ContactHistory& history) const;

  // The overlap δ (from h_min) of a bond at rest: zero elastic normal force.
  double equilibrium_overlap(double ri, double rj) const;

  // The overlap δ (measured from h_min) at which a bond carries the static normal force F
  // (positive = repulsive, F >= −F_C) on the stable branch of the normal law (JKR:
  // jkr_static_overlap). radius_ratio receives â.
  double static_overlap(double ri, double rj, double normal_force, double& radius_ratio) const;

  // Surface gap h below which the pair can interact (lubrication h_max, or h_min + δ_C for a
  // contact that is still stretched): neighbour lists must contain every pair with h below this.
  double interaction_gap(double ri, double rj) const;

  // Largest collision time step that resolves a contact of these two bodies with ≥ steps_per_contact
  // steps: the shorter of the Hertz contact duration at max_impact_speed and the period of the
  // bonded JKR oscillation about the zero-force overlap (both from the closed forms in
  // dem/jkr.hpp), divided by steps_per_contact.
  double recommended_collision_time_step(double ri, double rj, double mi, double mj, double max_impact_speed,
                                         double steps_per_contact = 50.0) const;

  // Largest step that resolves every vibration mode of a bonded pair at rest (â = 1) with
  // steps_per_period steps: normal (JKR stiffness at the zero-force overlap, mass m*), sliding
  // (k_T = 8 G_ij a0; the contact point moves with 1/m_t = 1/m_i + 1/m_j + r_i²/I_i + r_j²/I_j),
  // twisting (k_T a0²/2, 1/I_t = 1/I_i + 1/I_j) and rolling (k_R R with k_R = 4F_C, same I_t).
  // With 30 steps per period velocity Verlet's frequency error is (2π/30)²/24 = 0.2 %. Infinite for
  // γ = 0 (no bonds).
  double recommended_bonded_time_step(double ri, double rj, double mi, double mj, double inertia_i, double inertia_j,
                                      double steps_per_period = 30.0) const;

  // Start-up check of a bonded time step dt_B: throws std::invalid_argument (naming "bonded time
  // step") if dt exceeds recommended_bonded_time_step (with a relative tolerance of 1e-12, so that a
  // limit computed the same way passes).
  void check_bonded_time_step(double dt, double ri, double rj, double mi, double mj, double inertia_i,
                              double inertia_j, double steps_per_period = 30.0) const;

  // Start-up check: throws std::invalid_argument (naming "collision time step") if dt cannot
  // resolve the contact of these bodies at max_impact_speed.
  void check_collision_time_step(double dt, double ri, double rj, double mi, double mj, double max_impact_speed,
                                 double steps_per_contact = 50.0) const;

 private:
  ContactParameters parameters_;
  double effective_young_ = 0.0;
  double effective_shear_ = 0.0;
  double alpha_ = 0.0;
  NormalLaw normal_law_;
};

}  // namespace agglo::dem
