#pragma once
// Squeeze-film lubrication between two spheres (paper eq:lubrication; Reynolds lubrication theory,
// e.g. Davis, Serayssol & Hinch 1986), dimensionless units (docs/design.md §2; μ = ρ_f ν, ρ_f = 1).
//
//   F_l = −6πμ R² (dh/dt) / h,   R = (1/r_i + 1/r_j)⁻¹,   acting for h_min ≤ h ≤ h_max,
//
// positive = repulsive (it resists approach, dh/dt < 0, and resists separation). For equal spheres
// R = r_p/2 and this is the paper's F_l = −(3πμ r_p²/(2h)) dh/dt. The paper's gaps h_max = 0.01 r_p
// and h_min = 2e-4 r_p are taken with r_p → 2R for unequal spheres. The force is switched off while
// the pair is in contact (the contact forces dominate; paper Sec. 2.2).
//
// Between h_max and h_min the force removes the relative normal velocity
//   Δv = (6πμR²/m*) ln(h_max/h_min)
// from a pair moving under this force alone (integrate m* dv = 6πμR² dh/h): the analytic check of
// tests/dem/lubrication_test.cpp.
namespace agglo::dem {

// F_l (positive = repulsive) at gap h > 0 with gap rate dh/dt.
double lubrication_force(double viscosity, double reduced_radius, double gap, double gap_rate);

// Δv = (6πμR²/m*) ln(h_max/h_min).
double lubrication_velocity_loss(double viscosity, double reduced_radius, double effective_mass, double max_gap,
                                 double min_gap);

}  // namespace agglo::dem
