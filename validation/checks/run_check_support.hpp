#pragma once
// Shared by the DNS-DEM run checks (run_checks.cpp, prediction_checks.cpp, constant_checks.cpp):
// number formatting for check names and the tolerance rule tol = max(3 sigma, r |reference|).
#include <algorithm>
#include <cmath>
#include <optional>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "model/calibration.hpp"
#include "model/fitting_calibration.hpp"
#include "model/run_folder.hpp"
#include "validation/checks/check_table.hpp"

namespace agglo::validation {

// Three significant digits, as check names show numbers.
inline std::string fmt(double v) {
  std::ostringstream s;
  s.precision(3);
  s << v;
  return s.str();
}
// The tolerance of a model-against-measurement check: max(3 sigma, r |reference|).
inline double tol(double sigma, double r, double reference) { return std::max(3.0 * sigma, r * std::abs(reference)); }
inline std::string tol_text(double r) { return "tolerance max(3 sigma, " + fmt(r) + " |reference|)"; }
// "name (St .., Ad .., Ad_n ..)" of a run in check names.
inline std::string run_label(const model::RunMeasurement& r) {
  return r.name + " (St " + fmt(r.stokes) + ", Ad " + fmt(r.adhesion) + ", Ad_n " + fmt(r.impact_adhesion) + ")";
}

// The population-balance prediction of one run against its N(1), N(2) and N_B at the last sample
// (prediction_checks.cpp); returns the run's time series for fig_prediction, nothing when the
// check could not be made (it is then "not run").
std::optional<nlohmann::json> check_prediction(CheckTable& table, const model::RunFolder& run, const model::RunMeasurement& r,
                                               const model::CalibrationReport& rep, const model::Calibration& cal);

}  // namespace agglo::validation
