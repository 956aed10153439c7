#pragma once
// JKR normal contact law with the Marshall (2009) normal damping: pure functions (dimensionless,
// docs/design.md §2 units). Sign convention: scalar normal forces are positive when REPULSIVE.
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
//   Rolling stiffness (eq:dem_d, Marshall 2009): k_R = 4 F_C â^{3/2}.
//   Damping: dem/damping.hpp (Tsuji), with k_N = (4/3) E a.
//   JkrNormalLaw (below) is this law behind the normal-law interface of dem/normal_contact.hpp.
#include <cmath>

#include "dem/damping.hpp"
#include "dem/normal_contact.hpp"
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

// Duration of an undamped Hertz impact (Johnson 1985, eq. 11.24): t = 2.868 (m*²/(R E² v))^{1/5}.
double hertz_contact_duration(double effective_mass, double reduced_radius, double effective_young,
                              double impact_speed);

// k_R = 4 F_C â^{3/2} (rolling stiffness of eq:dem_d, units of force).
inline double jkr_rolling_stiffness(double pull_off_force, double radius_ratio) {
  return 4.0 * pull_off_force * radius_ratio * std::sqrt(radius_ratio);
}

// F_NE of a bond at rest at â, for the overlap of a bond under a static load (inverse of
// jkr_force_ratio on the stable branch â >= 2^{−2/3}): â^{3/2} = [1 + (1 + F/F_C)^{1/2}]/2, then
// δ = δ_C Δ(â). Throws std::invalid_argument for γ = 0 or F < −F_C. radius_ratio receives â.
double jkr_static_overlap(const JkrScales& scales, double normal_force, double& radius_ratio);

// The JKR law (Hertz for γ = 0) behind the normal-law interface (dem/normal_contact.hpp).
class JkrNormalLaw {
 public:
  JkrNormalLaw(double effective_young, double surface_energy)
      : effective_young_(effective_young), surface_energy_(surface_energy) {}
  bool operator==(const JkrNormalLaw&) const = default;

  using Scales = JkrScales;
  // η_N = α √(2m* (4/3) E a0) â^{1/2},  η_R = α √(2m* 4F_C R) â^{3/4} (dem/damping.hpp, damping_scale).
  struct DampingScales {
    double alpha = 0.0, effective_mass = 0.0;
    double normal_per_root = 0.0, rolling_per_root = 0.0;
  };

  Scales scales(double reduced_radius) const { return jkr_scales(reduced_radius, effective_young_, surface_energy_); }
  DampingScales damping_scales(const Scales& s, double alpha, double effective_mass) const {
    return {alpha, effective_mass,
            damping_scale(alpha, effective_mass, 4.0 / 3.0, s.effective_young, s.equilibrium_radius),
            damping_scale(alpha, effective_mass, 4.0, s.pull_off_force, s.reduced_radius)};
  }
  double pull_off_force(const Scales& s) const { return s.pull_off_force; }
  double rupture_overlap(const Scales& s) const { return -s.critical_overlap; }

  NormalContact contact(const Scales& s, const DampingScales& d, double overlap, double start_ratio) const {
    const NormalElasticState elastic = jkr_elastic_state(s, overlap, start_ratio);
    const double root = elastic.radius_ratio_root;
    NormalContact c;
    c.force = elastic.force;
    c.damping = s.adhesive() ? d.normal_per_root * root
                             : normal_damping_coefficient(d.alpha, d.effective_mass, elastic.stiffness);
    c.contact_radius = elastic.contact_radius;
    c.radius_ratio = elastic.radius_ratio;
    c.rolling_stiffness = 4.0 * s.pull_off_force * root * root * root;  // â^{3/2} = root³
    c.rolling_damping = d.rolling_per_root * root * std::sqrt(root);
    return c;
  }
  NormalContact bond(const Scales& s, double radius_ratio) const {
    const double ratio = radius_ratio > 0.0 ? radius_ratio : 1.0;
    NormalContact c;
    c.force = s.pull_off_force * jkr_force_ratio(ratio);
    c.contact_radius = ratio * s.equilibrium_radius;
    c.radius_ratio = ratio;
    c.rolling_stiffness = jkr_rolling_stiffness(s.pull_off_force, ratio);
    return c;
  }
  double static_overlap(const Scales& s, double normal_force, double& radius_ratio) const {
    return jkr_static_overlap(s, normal_force, radius_ratio);
  }
  double equilibrium_overlap(const Scales& s) const { return jkr_equilibrium_overlap(s); }
  double equilibrium_stiffness(const Scales& s) const { return jkr_equilibrium_stiffness(s); }

 private:
  double effective_young_;
  double surface_energy_;
};

}  // namespace agglo::dem
