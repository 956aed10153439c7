#pragma once
// Model-against-DNS-DEM checks of `agglo validate` on run folders of `agglo dnsdem`, and the data
// of the report's figures (paper figures fig_nevent1 ... fig_vortex): group "model vs DNS-DEM"
// here (run_checks.cpp, prediction_checks.cpp), the fitted constants against the paper's in
// validation/checks/constant_checks.hpp.
//
// Checks (tolerance 3 sqrt(sigma^2 + sigma_ref^2) + systematic, validation/checks/run_check_support.hpp;
// each check's source states its numbers and their basis):
//  * Psi = int P_C psi dv (eq_Psi) with the measured P_C and the run's own fitted psi, against the
//    measured breakage fraction N_B/N_C of singlet-doublet collisions: sigma from the fit's
//    covariance, sigma_ref binomial; the fit's consistency;
//  * the same with psi from the calibrated Ad laws (sigma from their fits' covariances) and from the
//    paper's laws (sigma_ref = the binomial sigma, as the paper fitted from runs of this size; systematic:
//    the change of Psi with the paper's a, Ad_0, b moved by half their last digit) (fig_psi b);
//  * eq_col_bdl2 f_br(2) = n(1) S_12 Psi Gamma(1,1) with the run's Psi and Gamma(1,1) against the
//    measured doublet breakage rate (fig_fbrcompare a), S_12 = (R_g(1)+R_g(2))^2/(2 r_p)^2: the
//    breakages cancel between Psi and f_br(2), sigma from N_C(1,2) and N_C(1,1) (Poisson);
//  * the population-balance prediction (model/prediction.hpp, calibrated, the run's St, Ad, n0,
//    measured vbar_n and Gamma(1,1)/Gamma_0, monodisperse start) against N(1), N(2) and N_B at the
//    last sample of the run (prediction_checks.cpp);
//  * f_br(2) ∝ r_p^2 and ∝ n(1) (fig_rpnpscaling) from runs at the same St and Ad that vary them:
//    fitted log-log exponent against 2 and 1, 3 sigma of the fit;
//  * the fitted constants against the paper's (validation/checks/constant_checks.hpp).
#include <nlohmann/json.hpp>

#include <string>
#include <vector>

#include "model/fitting_calibration.hpp"
#include "model/run_folder.hpp"
#include "validation/checks/check_table.hpp"

namespace agglo::validation {

struct RunChecksOutput {
  nlohmann::json figure_data;  // input of validation/report/make_figures.py
  nlohmann::json calibration;  // the calibration fitted from the runs (or null)
  std::vector<std::string> notes;
};

RunChecksOutput check_runs(CheckTable& table, const std::vector<model::RunFolder>& runs, const model::CalibrationOptions& options);

}  // namespace agglo::validation
