#pragma once
// The numbers of the paper (Chen & Li, JFM: DNS-DEM of adhesive particle agglomerates in
// homogeneous isotropic turbulence) that agglo uses as defaults, references of its validation and
// truths of its synthetic runs: defined here once, each with the paper's equation, figure or
// section and its unit (agglo's units: L0 = 1 mm, U0 = 10 m/s, T0 = 1e-4 s, M0 = 1e-9 kg;
// model/units.hpp). The model's laws take them as their defaults (model/transfer_function.hpp,
// model/breakage_laws.hpp, model/sticking.hpp, model/turbulent_collision.hpp), `agglo validate`
// compares its fits with them (validation/checks/run_checks.cpp) and hands them to the report's
// Python scripts through figure_data.json ("laws": {"paper": ...}).
#include <array>

namespace agglo::model::paper {

// ---- the flow (Sec. 2.3, Table 1 "tab:kd") -------------------------------------------------
inline constexpr double viscosity = 0.001;     // nu, L0 U0 (1e-5 m^2/s)
inline constexpr double dissipation = 0.0105;  // epsilon, U0^3/L0 (1.05e4 m^2/s^3)
inline constexpr double u_rms = 0.28;          // u', U0 (2.8 m/s)
inline constexpr double eddy_turnover_time = 7.4;  // T_e, T0 (7.4e-4 s)

// ---- the particles (Sec. 2.3) ---------------------------------------------------------------
// r_p = 10 um = 0.01 L0: the radius of every case except fig_rpnpscaling's, whose r_{p,0} it is.
// Gamma(1,1)/Gamma_0 below is measured at this radius.
inline constexpr double reference_radius = 0.01;  // r_{p,0}, L0

// ---- statistics windows (Sec. 3.2, fig_pdf_vn; Sec. 3.3, fig_sizeeffect), T0 ----------------
inline constexpr std::array<double, 2> pdf_window{15.0, 25.0};   // P_C(v_n), P_B(v_n)
inline constexpr std::array<double, 2> size_window{30.0, 40.0};  // N(A), f_br(A)

// ---- transfer function psi(v_n) (eq_psi_fitting) ---------------------------------------------
// eq_slopad_fitting: (v_C2 - v_C1)^-1 = -a ln(Ad / Ad_0)
inline constexpr double slope_coefficient = 2.1;          // a, 1/U0
inline constexpr double slope_reference_adhesion = 13.0;  // Ad_0, dimensionless
// Sec. 3.2, fig_transformation c: v_C1 = b Ad^p
inline constexpr double onset_prefactor = 7.4e-4;  // b, U0
inline constexpr double onset_exponent = 2.0;      // p ("a quadratic curve")

// ---- breakage rates ---------------------------------------------------------------------
// eq_fbr_vs_adn: f_br(2) tau_k / (r_p^3 n(1)) = C exp(-k Ad_n)
inline constexpr double doublet_breakage_prefactor = 86.0;  // C, dimensionless
inline constexpr double doublet_breakage_exponent = 0.12;   // k, dimensionless
// eq_fbr_vs_A, fig_sizeeffect d: f_br(A)/G = zeta A + chi, zeta = a Ad_n^b
inline constexpr double zeta_prefactor = 0.012;  // a, dimensionless
inline constexpr double zeta_exponent = -0.81;   // b, dimensionless
// eq_fbr_sh: f_sh = (k_f/tau_k) exp(-alpha N); alpha = 4.8 for N < 0.5 and 1.8 for N > 1.5
inline constexpr double shear_alpha_low = 4.8, shear_alpha_high = 1.8;        // dimensionless
inline constexpr double shear_bond_number_low = 0.5, shear_bond_number_high = 1.5;  // N, dimensionless
// eq_fbr_ratio: f_sh/f_co ~ phi^-1 exp(-0.25 alpha Ad_sh) / exp(-k Ad_n), k of eq_fbr_vs_adn

// ---- collision outcomes (Sec. 3.1, fig_nevent2) --------------------------------------------
// Regime boundaries of Ad_n: rebound > 95 % of the collisions below, sticking > 95 % above.
inline constexpr double rebound_regime_adhesion = 1.5;    // Ad_n ...
inline constexpr double rebound_regime_sticking = 0.05;    // ... where p_S = 0.05
inline constexpr double sticking_regime_adhesion = 35.0;   // Ad_n ...
inline constexpr double sticking_regime_sticking = 0.95;   // ... where p_S = 0.95
// The transient regime's case of fig_nevent1 b (St = 5.8, Ad = 6.4): Ad_n = 7.3, where 40 % of the
// collisions stick (the middle anchor of p_S(Ad_n), model/sticking.hpp).
inline constexpr double transient_adhesion = 7.3;           // Ad_n
inline constexpr double transient_sticking_fraction = 0.4;  // p_S there

// ---- collision kernel (Sec. 3.2, below eq_gamma) -------------------------------------------
// Gamma(1,1)/Gamma_0(1,1) measured at the paper's Stokes numbers (dimensionless), r_p = r_{p,0}.
inline constexpr std::array<double, 4> kernel_ratio_stokes{1.4, 2.9, 5.8, 12.0};
inline constexpr std::array<double, 4> kernel_ratio{7.0, 10.2, 11.1, 11.0};
// Gamma(1,1) ∝ r_p^2 at fixed St (fig_rpnpscaling and the text below it: the approach velocity of
// inertial particles does not depend on their size, so r_p enters through the collision area),
// measured at St = 2.9-12, r_p = 0.005-0.015. Dimensionless.
inline constexpr double kernel_radius_exponent = 2.0;

// ---- agglomerate structure (Sec. 3.2, R_ij = R_g(i) + R_g(j)) ------------------------------
// R_g(i) = r_p (i/k_f)^(1/D_f) for i >= 2. The paper cites the gyration radius without its
// constants; D_f = 1.8, k_f = 1.3 are agglo's (docs/design.md §4): R_g(2) = 1.27 r_p, the exact
// gyration radius of two touching spheres.
inline constexpr double fractal_dimension = 1.8;  // D_f, dimensionless
inline constexpr double fractal_prefactor = 1.3;  // k_f, dimensionless

}  // namespace agglo::model::paper
