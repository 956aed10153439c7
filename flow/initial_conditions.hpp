#pragma once
// Initial velocity fields for the DNS (dimensionless units, docs/design.md §2).
#include <cstdint>
#include <string>

#include "flow/navier_stokes.hpp"

namespace agglo::flow {

// Model spectrum of the random start (Rogallo 1981, NASA TM-81315; also Orszag & Patterson):
//     E(k) = C k⁴ exp(−2 k²/k_p²),
// peaked at k_p, with C set so that Σ_k E(k) = E0 over the resolved shells. Returns E(k) at the
// integer shell wavenumbers 0 … kmax (E(0) = 0).
std::vector<double> model_spectrum(double total_energy, double peak_wavenumber, int kmax);

struct RandomFieldParameters {
  double energy = 0.1176;         // E0 = 3/2 u'² (L0²/T0²); 0.1176 ↔ u' = 0.28 (paper Table 1)
  double peak_wavenumber = 2.0;   // k_p (1/L0)
  std::uint64_t seed = 1;
};

// A random solenoidal field whose shell spectrum equals model_spectrum() exactly: Gaussian mode
// amplitudes with uniformly random phases, projected onto divergence-free fields, then each shell
// rescaled. Every mode's random numbers come from a counter-based hash of (seed, kx, ky, kz), so the
// field depends only on the seed — not on the thread count, and the same seed gives the same large
// scales on every grid size. Throws std::invalid_argument for E0 ≤ 0 or k_p ≤ 0.
void set_random_field(NavierStokesSolver& solver, const RandomFieldParameters& p);

// Taylor-Green vortex (Taylor & Green 1937; the Re = 1600 benchmark of the International Workshop on
// High-Order CFD Methods): u = V0 sin x cos y cos z, v = −V0 cos x sin y cos z, w = 0; E = V0²/8.
void set_taylor_green(NavierStokesSolver& solver, double v0 = 1.0);

// û of another grid size carried over: modes that both grids resolve are copied, others are zero.
SpectralVector resample_spectral(const SpectralVector& velocity_hat, int from_n, const SpectralGrid& to);

}  // namespace agglo::flow
