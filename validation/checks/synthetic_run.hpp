#pragma once
// Synthetic DNS-DEM run folders drawn from KNOWN laws, in the run-folder format of `agglo dnsdem`
// (model/run_folder_format.hpp, docs/run-folder.md). They test the calibration pipeline end to end: `agglo calibrate`
// on these folders must give back the laws they were drawn from, within its reported uncertainty.
//
// What is drawn (GSL's MT19937 generator, so a seed gives the same folder on every platform):
//  * singlet-doublet collisions in the pdf window, v_n from a Rayleigh P_C with rms vbar_n
//    (model/impact_velocity.hpp); each breaks the doublet with probability psi(v_n; Ad) of
//    eq_psi_fitting with the truth's slope law and onset law;
//  * as many singlet-singlet collisions in the pdf window and again as many outside it; every
//    collision sticks with probability p_S(Ad_n) of the truth (else it rebounds);
//  * the doublet number Nbar(2) is set so that the singlet-doublet breakages give the truth's
//    f_br(2) (eq_fbr_vs_adn) at singlet density n(1); the singlet number Nbar(1) = 2 S_12 Nbar(2) + 1
//    so that the collision counts per pair give the truth's S_12 = Gamma(1,2)/Gamma(1,1) (its
//    collision radius, model/turbulent_collision.hpp); the box volume follows from n(1);
//  * in the size window, sizes A = 2..max_size with Nbar(A) = Nbar(2) q^(A-2) and Poisson numbers of
//    breakages with mean G (zeta(Ad_n) A + chi) Nbar(A) (t1 - t0) (eq_fbr_vs_A);
//  * run.json with St, Ad, Ad_n (from the drawn v_n), vbar_n, tau_k, Gamma(1,1)/Gamma_0 (the truth's
//    table at r_p,0 times its r_p scaling, model/turbulent_collision.hpp).
#include <array>
#include <cstdint>
#include <filesystem>
#include <string>

#include "model/calibration.hpp"
#include "model/paper_constants.hpp"

namespace agglo::validation {

struct SyntheticRunSpec {
  double stokes = 5.8;
  double adhesion = 1.3;     // Ad = gamma/(rho_p u'^2 r_p); must be < the truth's slope reference Ad_0
  double radius = 0.01;
  double viscosity = model::paper::viscosity, dissipation = model::paper::dissipation, u_rms = model::paper::u_rms;
  double singlet_density = 80.6;  // n(1) (the paper's 20 000 particles in (2 pi)^3)
  // run.json's particles.count, the N a run is configured with (0: singlets + 2 doublets drawn; the
  // box volume follows the drawn populations, so N does not fix n(1) here)
  double particle_count = 0.0;
  std::size_t singlet_doublet_collisions = 20000;  // in the pdf window
  std::array<double, 2> pdf_window = model::paper::pdf_window, size_window = model::paper::size_window;
  double t_end = model::paper::size_window[1];
  double bin_width = 0.01, v_max = 1.0;  // v_n histogram bins [0, v_max)
  long max_size = 12;
  double size_ratio = 0.8;               // Nbar(A+1)/Nbar(A)
  double size_window_doublets = 4000.0;  // Nbar(2) in the size window
  model::Calibration truth = model::Calibration::paper();
  bool lubrication = true;  // run.json particles.lubrication (the data do not depend on it)
  std::uint64_t seed = 1;
};

// Writes run.json, events.csv, breakages.csv, counts.csv, pdf_collision.csv, pdf_breakage.csv,
// agglomerates.csv, breakage_by_size.csv and flow_stats.csv into dir (created). Every file atomically.
void write_synthetic_run(const std::filesystem::path& dir, const SyntheticRunSpec& spec);

}  // namespace agglo::validation
