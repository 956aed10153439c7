#pragma once
// The interface of a normal contact law (the elastic normal force of two spheres, its damping and
// the rolling resistance that comes with it), as dem/contact.hpp composes them with the tangential,
// twisting and rolling sliders (dem/contact_tangential.hpp) and lubrication (dem/lubrication.hpp).
// The laws are listed in dem/normal_law.hpp (one keyword each); dem/jkr.hpp (JkrNormalLaw) is the
// reference implementation. Overlaps δ are measured from the minimum gap h_min (dem/contact.hpp).
//
// A normal law is a small class of its material constants (compared with ==, so that per-pair
// caches can tell two laws apart) with:
//   using Scales;                     constants of one pair of radii (built once per pair and cached)
//   using DampingScales;              constants of one pair of bodies (radii and masses) for the damping
//   Scales scales(double R) const;    R the reduced radius
//   DampingScales damping_scales(const Scales&, double alpha, double effective_mass) const;
//                                     alpha = α(e0) of dem/damping.hpp
//   double pull_off_force(const Scales&) const;   F_C (> 0: adhesive, bonds exist; 0: no bonds)
//   double rupture_overlap(const Scales&) const;  a contact breaks when δ falls below this (<= 0)
//   NormalContact contact(const Scales&, const DampingScales&, double overlap, double start_ratio) const;
//                                     the state in contact at δ; start_ratio = the pair's radius_ratio
//                                     at its previous evaluation (0: none)
//   NormalContact bond(const Scales&, double radius_ratio) const;
//                                     a bond at rest at this radius_ratio (0 = at rest under no load):
//                                     force, contact_radius, radius_ratio, rolling_stiffness
//   double static_overlap(const Scales&, double normal_force, double& radius_ratio) const;
//                                     δ of a bond carrying the static normal force (>= −F_C)
//   double equilibrium_overlap(const Scales&) const;    δ at zero elastic force
//   double equilibrium_stiffness(const Scales&) const;  dF_NE/dδ there (0: no bond)

namespace agglo::dem {

// State of a normal contact at overlap δ.
struct NormalContact {
  double force = 0.0;              // F_NE, elastic, positive = repulsive
  double damping = 0.0;            // η_N: F_ND = −η_N dh/dt (also the tangential dashpot η_T)
  double contact_radius = 0.0;     // a (tangential stiffness 8 G a, twisting arm)
  double radius_ratio = 0.0;       // kept in ContactHistory::radius_ratio (0 = none)
  double rolling_stiffness = 0.0;  // k_R of eq:dem_d (units of force)
  double rolling_damping = 0.0;    // η_R
};

}  // namespace agglo::dem
