#pragma once
// Small-wavenumber forcing that holds the turbulence stationary (paper Sec. 2.1, f_F in eq:fmom).
//
// Law (deterministic linear band forcing, Lamorgese, Caughey & Pope 2005, Phys. Fluids 17, 015106,
// their eq. 8):
//     f̂(k) = α û(k)  for 0 < |k| ≤ k_f,   f̂(k) = 0 otherwise,      α = P / (2 E_f),
// E_f = ½ Σ_{0<|k|≤k_f} |û(k)|² the energy of the forced band. f̂ ∥ û keeps f solenoidal and the
// injected power Σ Re(û*·f̂) is exactly P. Two ways of choosing P (units L0²/T0³, like ε):
//   constant-power   P = P0: the stationary mean dissipation is ⟨ε⟩ = P0 (Lamorgese et al.).
//   constant-energy  P = ε(t) − P_body(t) + (E* − E(t)) / τ_r: what viscosity and the particles
//                    remove is put back each step, so E stays at E* — the paper's "small wavenumber
//                    forcing … with an approximately constant kinetic energy". The relaxation term is
//                    the proportional feedback of the constant-kinetic-energy forcing of Bassenne,
//                    Urzay, Park & Moin 2016 (Phys. Fluids 28, 035114, eq. 9) moved to the band.
// ε(t) is the spectral dissipation 2ν Σ k²|û|², P_body = ⟨u·f_P⟩ the work of the body force.
#include <string>

namespace agglo::flow {

enum class ForcingScheme { none, constant_power, constant_energy };

ForcingScheme parse_forcing_scheme(const std::string& keyword);  // "none" | "constant-power" | "constant-energy"
std::string to_string(ForcingScheme scheme);

struct ForcingParameters {
  ForcingScheme scheme = ForcingScheme::none;
  double band_wavenumber = 2.5;   // k_f: modes with 0 < |k| ≤ k_f are forced (units 1/L0)
  double power = 0.0105;          // P0 of constant-power (L0²/T0³)
  double target_energy = 0.1176;  // E* of constant-energy (= 3/2 u'², u' = 0.28; L0²/T0²)
  double relaxation_time = 1.0;   // τ_r of constant-energy (T0)
};

// Throws std::invalid_argument naming the parameter if a value is out of range.
void validate(const ForcingParameters& p);

// α = P / (2 E_f); zero when the band holds no energy (nothing to amplify).
double band_forcing_coefficient(double power, double band_energy);

// P = ε − P_body + (E* − E)/τ_r of the constant-energy scheme.
double constant_energy_power(double dissipation, double body_force_power, double energy, double target_energy,
                             double relaxation_time);

// The injected power P for the state (E, ε, P_body), by scheme.
double forcing_power(const ForcingParameters& p, double energy, double dissipation, double body_force_power);

}  // namespace agglo::flow
