#pragma once
// Statistics of a velocity field on the spectral grid (isotropic-turbulence definitions, Pope 2000
// "Turbulent Flows" ch. 6; Wang & Maxey 1993, JFM 256, for T_e). Units dimensionless (docs/design.md §2).
//   E(k)     shell spectrum: ½|û|² summed over modes with k − ½ ≤ |k| < k + ½ (k = 0, 1, 2, …)
//   E        ½⟨|u|²⟩ = Σ_k E(k)
//   ε        2ν Σ_k k² E(k)  (summed mode by mode, exact for the truncated field)
//   u'       √(2E/3)                         λ     √(15 ν u'² / ε)   (Taylor microscale)
//   Re_λ     u' λ / ν                        η     (ν³/ε)^{1/4}       τ_k  (ν/ε)^{1/2}
//   L        π/(2u'²) Σ_k E(k)/k            (longitudinal integral scale)
//   T_e      u'²/ε                          (large-eddy turnover time; paper Table 1:
//                                             0.28²/0.0105 = 7.47 ≈ 7.4)
//   L/u'     also reported (another common "eddy turnover time")
//   k_max η  k_max = largest wavenumber kept in every direction (spectral_grid.hpp)
// From the velocity gradient A_ab = ∂u_a/∂x_b on the grid:
//   S_der    skewness of the longitudinal derivatives, ⟨(∂u_a/∂x_a)³⟩ / ⟨(∂u_a/∂x_a)²⟩^{3/2}, mean
//            over a = x, y, z
//   Q        (‖R‖² − ‖S‖²)/2 of 𝒜 = τ_k ∇u (paper Sec. 3.5, "Role of flow structure"); ⟨Q⟩ and
//            √⟨Q²⟩ over the grid. Q = −½ 𝒜_ab 𝒜_ba.
#include <vector>

#include "flow/navier_stokes.hpp"

namespace agglo::flow {

// The shell spectrum E(k), k = 0 … ⌈√3 N/2⌉.
std::vector<double> energy_spectrum(const SpectralGrid& grid, const SpectralVector& velocity_hat);

struct FlowStatistics {
  double time = 0.0;
  double energy = 0.0;
  double dissipation = 0.0;  // ε from the spectrum
  double u_rms = 0.0;
  double taylor_microscale = 0.0;
  double re_lambda = 0.0;
  double kolmogorov_length = 0.0;
  double kolmogorov_time = 0.0;
  double integral_length = 0.0;
  double eddy_turnover_time = 0.0;  // T_e = u'²/ε
  double integral_time = 0.0;       // L/u'
  double kmax_eta = 0.0;
  // Filled by add_gradient_statistics():
  bool has_gradient_statistics = false;
  double derivative_skewness = 0.0;
  double q_mean = 0.0;  // ⟨Q⟩ of the τ_k-normalised gradient (0 in homogeneous flow)
  double q_rms = 0.0;   // √⟨Q²⟩
  std::vector<double> spectrum;
};

// Statistics that follow from E(k), ν and k_max (pure: no solver needed).
FlowStatistics spectral_statistics(const std::vector<double>& spectrum, double viscosity, double kmax,
                                   double dissipation_exact, double energy_exact);

// Everything from the solver's current state; with_gradient adds S_der and Q (9 inverse transforms).
FlowStatistics compute_statistics(NavierStokesSolver& solver, bool with_gradient);

// Q = −½ 𝒜_ab 𝒜_ba with 𝒜 = τ_k A at every grid point (for snapshots); needs the current gradient.
RealArray q_criterion_field(const NavierStokesSolver& solver, double kolmogorov_time);

}  // namespace agglo::flow
