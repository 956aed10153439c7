#pragma once
// Spring–dashpot–slider resistances of a contact (paper eq:dem_b – eq:dem_d, limits eqcrit;
// Marshall 2009): pure functions, dimensionless units (docs/design.md §2).
//
//   Sliding  (eq:dem_b):  F_S = −[k_T ζ_S + η_T v_S],            |F_S| ≤ F_S,crit = μ_S |F_NE + 2F_C|
//   Twisting (eq:dem_c):  M_T = −[(k_T a²/2) φ_T + (η_T a²/2) Ω_T], |M_T| ≤ M_T,crit = 3π a F_S,crit / 16
//   Rolling  (eq:dem_d):  M_R = −[k_R ζ_R + η_R v_L],             |M_R| ≤ M_R,crit = k_R θ_crit R
//   with k_T = 8 G_ij a, η_T = η_N, k_R = 4 F_C â^{3/2} (the normal law's, dem/jkr.hpp), and (our reading of Marshall 2009, who
//   takes η_R from e0, the elastic normal force and m*) η_R = α(e0) √(m k_R R), m = 2m*: the
//   rolling mode then has the same damping ratio as the normal mode (rotational stiffness k_R R,
//   inertia m R²). F_S,crit = μ_S|F_NE + 2F_C| is eqcrit_a written with F_NE; it reduces to
//   Coulomb friction μ_S F_NE in the Hertz limit γ → 0.
//
// A slider: the trial resistance −(k s + η rate) is used as long as its magnitude stays within the
// limit; beyond it the resistance is scaled to the limit and the spring is truncated so that
// −(k s + η rate) equals the limited value (the slip is irreversible; LAMMPS, Luding 2008).
#include "dem/types.hpp"

namespace agglo::dem {

// Rotates a tangential spring into the plane normal to n, keeping its length.
Vec3 rotate_spring_into_plane(const Vec3& spring, const Vec3& normal);

struct SliderOutcome {
  bool slipping = false;
};

// Vector slider: advances `spring` by rate·dt, returns the resistance, truncates at `limit`.
Vec3 vector_spring_dashpot_slider(Vec3& spring, const Vec3& rate, double dt, double stiffness, double damping,
                                  double limit, SliderOutcome& outcome);
// Scalar slider (twisting).
double scalar_spring_dashpot_slider(double& spring, double rate, double dt, double stiffness, double damping,
                                    double limit, SliderOutcome& outcome);

// eqcrit_a: μ_S |F_NE + 2F_C| (F_NE positive = repulsive).
double sliding_limit(double friction_coefficient, double elastic_normal_force, double pull_off_force);
// eqcrit_b: 3π a F_S,crit / 16.
double twisting_limit(double contact_radius, double sliding_limit_force);
// k_T = 8 G_ij a.
double tangential_stiffness(double effective_shear, double contact_radius);

}  // namespace agglo::dem
