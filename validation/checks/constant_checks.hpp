#pragma once
// The constants fitted from DNS-DEM runs next to the paper's (model/paper_constants.hpp), checks of
// `agglo validate` in the group "constants vs paper":
//  * the Ad laws of psi (eq_slopad_fitting a = 2.1, Ad_0 = 13; v_C1 = b Ad^2, b = 7.4e-4), the
//    doublet rate (eq_fbr_vs_adn C = 86, k = 0.12) and zeta (eq_fbr_vs_A 0.012, -0.81);
//  * the regime boundaries Ad_n = 1.5 and 35 (fig_nevent2) when the runs bracket them, in ln Ad_n;
//  * Gamma(1,1)/Gamma_0 = 7.0, 10.2, 11.1, 11.0 at St = 1.4, 2.9, 5.8, 12 (Sec. 3.2).
// Tolerance 3 sqrt(sigma^2 + sigma_ref^2) + systematic (validation/checks/run_check_support.hpp):
// sigma the fit's standard error (constants, boundaries) or Poisson in N_C(1,1) (the kernel ratio);
// sigma_ref = sigma for the paper's fitted constants and kernel ratios (the paper states none and
// fitted from runs of the campaign's size), 0 for the boundaries; systematic: half a unit of the
// paper's last printed digit, ln sqrt(2) for the boundaries (read off runs about a factor 2 apart in
// Ad_n), and for the kernel ratio also the paper's ratio's change between the run's measured St and
// the paper's. A constant the runs could not fit is "not run".
#include <nlohmann/json.hpp>

#include <vector>

#include "model/fitting_calibration.hpp"
#include "model/run_folder.hpp"
#include "validation/checks/check_table.hpp"

namespace agglo::validation {

void check_fitted_constants(CheckTable& table, const model::CalibrationReport& report);
void check_regime_boundaries(CheckTable& table, const model::CalibrationReport& report);
// By the St a run was configured with (run.json), else its measured St; runs at one St and the
// paper's r_p pooled.
void check_kernel_ratios(CheckTable& table, const model::CalibrationReport& report);

// figure_data.json "laws": the paper's constants (read by validation/report/*.py) and the fitted ones.
nlohmann::json paper_laws_json();
nlohmann::json fitted_laws_json(const model::CalibrationReport& report);

}  // namespace agglo::validation
