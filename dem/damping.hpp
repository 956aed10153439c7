#pragma once
// Viscous contact damping from the restitution coefficient (paper Sec. 2.2, Marshall 2009, α from
// Tsuji, Tanaka & Ishida 1992): pure functions, dimensionless units (docs/design.md §2).
//
//   F_ND = η_N · (approach rate −dh/dt),  η_N = α(e0) √(m k_N)       (normal, k_N the normal stiffness)
//   η_R = α(e0) √(m k_R R)                                            (rolling, k_R the rolling stiffness)
//   α(e0) = 1.2728 − 4.2783 e0 + 11.087 e0² − 22.348 e0³ + 27.467 e0⁴ − 18.022 e0⁵ + 4.8218 e0⁶.
//   MASS CONVENTION: m = 2 m* (m* = m_i m_j /(m_i + m_j); m = particle mass for equal spheres).
//   The Hertz collision with this damping is self-similar: its restitution depends only on
//   α √(m/m*). The polynomial reproduces e0 to < 0.6 % for e0 = 0.1…0.95 only with m = 2m*; with the
//   naive m = m* it gives e = 0.235 for e0 = 0.1, 0.616 for 0.5, 0.965 for 0.95 (Tsuji's α was fitted
//   for a sphere on a wall, where the mass in η is the particle mass, i.e. 2m* of a like pair).
//   tests/dem/jkr_test.cpp checks it. The tangential and twisting dashpots take η_T = η_N
//   (dem/contact_tangential.hpp).
//
// A law whose stiffness is a power of one state variable, k = K s^p, has η = [α √(2m* K)] s^{p/2}:
// damping_scale gives the bracket once per pair, so that a contact evaluation needs no square root
// of the stiffness (dem/jkr.hpp: k_N = (4/3) E a0 s², k_R = 4 F_C s³ with s = â^{1/2}).
#include <cmath>

namespace agglo::dem {

// α(e0), the polynomial of DESIGN §3; e0 in (0, 1].
double restitution_damping_alpha(double restitution);
// η_N = α √(m k_N) with m = 2m* (see the mass convention above).
double normal_damping_coefficient(double alpha, double effective_mass, double normal_stiffness);
// η_R = α √(2 m* k_R R).
double rolling_damping_coefficient(double alpha, double effective_mass, double rolling_stiffness_value,
                                   double reduced_radius);
// α √(2 m* K) for K = k1 · k2 · k3 (multiplied in this order, after 2 m*).
inline double damping_scale(double alpha, double effective_mass, double k1, double k2, double k3) {
  return alpha * std::sqrt(2.0 * effective_mass * k1 * k2 * k3);
}

}  // namespace agglo::dem
