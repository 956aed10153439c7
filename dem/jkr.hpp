#pragma once
// JKR normal contact law with the Marshall (2009) normal damping: pure functions (dimensionless,
// DESIGN.md §2 units). Sign convention: scalar normal forces are positive when REPULSIVE.
//
//   Elastic force (eq:dem_a):  F_NE = 4 F_C (â³ − â^{3/2}),  â = a / a0,
//   F_C = 3πγR (pull-off force), a0 = (9πγR²/E)^{1/3} (zero-load contact radius),
//   δ_C = a0² / (2·6^{1/3} R) (critical overlap; the contact breaks at δ < −δ_C).
//   Overlap ↔ contact radius (eq:delta_a):  Δ = δ/δ_C = 6^{1/3} [2 â² − (4/3) â^{1/2}],
//   closed-form inverse for Δ ≥ −1 (DESIGN §3), polished by Newton steps.
//   Known points: Δ = −1 → â = 6^{−2/3}, F = −5/9 F_C;  â = 2^{−2/3} → F = −F_C (minimum);
//                 Δ = 0 → â = (2/3)^{2/3}, F = −8/9 F_C;  â = 1 → F = 0 (equilibrium).
//   Hertz limit γ → 0: a = √(R δ), F_NE = (4/3) E a³ / R (F_C, a0, δ_C → 0).
//
//   Damping (paper Sec. 2.2, Marshall 2009, α from Tsuji et al. 1992):
//   F_ND = η_N · (approach rate −dh/dt),  η_N = α(e0) √(m k_N),  k_N = (4/3) E a,
//   α(e0) = 1.2728 − 4.2783 e0 + 11.087 e0² − 22.348 e0³ + 27.467 e0⁴ − 18.022 e0⁵ + 4.8218 e0⁶.
//   MASS CONVENTION: m = 2 m* (m* = m_i m_j /(m_i + m_j); m = particle mass for equal spheres).
//   The Hertz collision with this damping is self-similar: its restitution depends only on
//   α √(m/m*). The polynomial reproduces e0 to < 0.6 % for e0 = 0.1…0.95 only with m = 2m*; with the
//   naive m = m* it gives e = 0.235 for e0 = 0.1, 0.616 for 0.5, 0.965 for 0.95 (Tsuji's α was fitted
//   for a sphere on a wall, where the mass in η is the particle mass, i.e. 2m* of a like pair).
//   tests/dem/jkr_test.cpp checks it.
#include "dem/types.hpp"

namespace agglo::dem {

// 6^{1/3}, used throughout eq:delta_a.
inline constexpr double kCubeRootSix = 1.8171205928321397;

// Scales of the JKR law for one pair. effective_young is E_ij of eq:delta_eij.
struct JkrScales {
  double reduced_radius = 0.0;      // R
  double effective_young = 0.0;     // E_ij
  double surface_energy = 0.0;      // γ
  double pull_off_force = 0.0;      // F_C = 3πγR
  double equilibrium_radius = 0.0;  // a0
  double critical_overlap = 0.0;    // δ_C
  bool adhesive() const { return surface_energy > 0.0; }
};
JkrScales jkr_scales(double reduced_radius, double effective_young, double surface_energy);

// Δ(â) = 6^{1/3} [2â² − (4/3)â^{1/2}] (eq:delta_a).
double jkr_overlap_ratio(double contact_radius_ratio);
// dΔ/dâ.
double jkr_overlap_ratio_derivative(double contact_radius_ratio);
// The closed-form inverse â(Δ) of DESIGN §3 (exact algebra, no polishing); requires Δ ≥ −1.
double jkr_contact_radius_ratio_closed_form(double overlap_ratio);
// The inverse by safeguarded Newton iteration alone (the reference the closed form is tested against).
double jkr_contact_radius_ratio_newton(double overlap_ratio);
// The inverse used by the contact law: closed form + Newton polish (full precision even for
// Δ ≫ 1 where the closed form cancels). Throws std::invalid_argument for Δ < −1.
double jkr_contact_radius_ratio(double overlap_ratio);
// The inverse started from a nearby ratio (the pair's value at its previous collision time step):
// Newton's method on s = â^{1/2}, for which eq:delta_a is the polynomial
// Δ/6^{1/3} = 2s⁴ − (4/3)s (convex for s > 0, root-free iteration). From a warm start it converges to
// full precision in two or three steps, against a cube root and seven square roots of the closed form
// + polish. Falls back to jkr_contact_radius_ratio for start_ratio <= 0 or when Newton has not
// converged in a few steps (near Δ = −1, where the root is double). Throws as that for Δ < −1.
double jkr_contact_radius_ratio_from(double overlap_ratio, double start_ratio);
// F_NE / F_C = 4(â³ − â^{3/2}) (positive = repulsive).
double jkr_force_ratio(double contact_radius_ratio);

// State of the elastic JKR (or Hertz for γ = 0) contact at overlap δ.
struct NormalElasticState {
  double contact_radius = 0.0;  // a
  double radius_ratio = 0.0;    // â (0 for Hertz)
  double force = 0.0;           // F_NE, positive = repulsive
  double stiffness = 0.0;       // k_N = (4/3) E a
  double radius_ratio_root = 0.0;  // â^{1/2} (0 for Hertz)
};
NormalElasticState jkr_elastic_state(const JkrScales& scales, double overlap);
// The same with the inverse started from start_ratio (jkr_contact_radius_ratio_from; 0 = no start).
NormalElasticState jkr_elastic_state(const JkrScales& scales, double overlap, double start_ratio);

// δ at â = 1 (zero elastic force): (2/3)·6^{1/3} δ_C; 0 for Hertz.
double jkr_equilibrium_overlap(const JkrScales& scales);
// dF_NE/dδ at the zero-force overlap: 1.8 F_C / (6^{1/3} δ_C).
double jkr_equilibrium_stiffness(const JkrScales& scales);

// α(e0), the polynomial of DESIGN §3; e0 in (0, 1].
double restitution_damping_alpha(double restitution);
// η_N = α √(m k_N) with m = 2m* (see the mass convention above).
double normal_damping_coefficient(double alpha, double effective_mass, double normal_stiffness);

// Duration of an undamped Hertz impact (Johnson 1985, eq. 11.24): t = 2.868 (m*²/(R E² v))^{1/5}.
double hertz_contact_duration(double effective_mass, double reduced_radius, double effective_young,
                              double impact_speed);

}  // namespace agglo::dem
