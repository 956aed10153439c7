#pragma once
// The calibrate -> predict cross-check of `agglo validate --runs` (prediction_checks.cpp): for every
// run, the population balance that `agglo predict --calibration C` solves at the run's point (its
// St, Ad, n0 and flow from run.json: nu, the measured epsilon and u'; monodisperse start; every
// collision statistic from the calibration, none from the run) against the run's N(1), N(2), N(3)
// (agglomerates.csv) and its collision-induced N_B(t) (counts.csv).
//
// Table: per run, at t = 10, 20, 30, 40 (those the run reaches) and its end, the DNS-DEM count, the
// prediction, the relative error and the error in units of the counting sigma = sqrt(N).
// Checks (at the end of the run): |prediction - DNS-DEM| <= 3 sqrt(N + sigma_cal^2), sigma_cal the
// change of the prediction when each fitted constant of the calibration moves by its 1-sigma
// (linear propagation in quadrature, correlations neglected; laws left to the paper carry none).
// At Ad >= Ad_0 of the calibration's psi law (the slope law reaches 0: no collision breakage), where
// agglo predict refuses --breakage collision, the prediction is --breakage none, and says so.
// A run in the calibration's fit is a calibration check, not an independent validation; a run
// outside the St, Ad range of the calibration's runs is an extrapolation, judged by the same rule
// and labelled so in the check's name and the table's role. With leave_one_out, each run is also
// predicted by a calibration fitted on all the other runs (an out-of-sample prediction).
#include <nlohmann/json.hpp>

#include <optional>
#include <string>
#include <vector>

#include "model/calibration.hpp"
#include "model/fitting_calibration.hpp"
#include "model/run_folder.hpp"
#include "validation/checks/check_table.hpp"

namespace agglo::validation {

struct CrossCheckOptions {
  bool leave_one_out = false;
  model::CalibrationOptions calibration;  // for the leave-one-out fits (sparse runs are skipped)
  // The model, as agglo predict's options (defaults: its defaults); the tests set a verification
  // kernel without breakage to compare with an exact solution.
  std::string kernel = "turbulent";
  double kernel_scale = 1.0;
  std::string breakage = "collision";
  std::optional<double> sticking_probability;
};

struct CrossCheckOutput {
  nlohmann::json figure_data = nlohmann::json::array();  // per run: the time series (fig_calibrate_predict)
  nlohmann::json table = nlohmann::json::object();       // heading, columns, rows
};

CrossCheckOutput check_calibrate_predict(CheckTable& table, const std::vector<model::RunFolder>& runs,
                                         const model::Calibration& calibration, const CrossCheckOptions& options);

}  // namespace agglo::validation
