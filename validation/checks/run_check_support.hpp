#pragma once
// Shared by the DNS-DEM run checks (run_checks.cpp, prediction_checks.cpp, constant_checks.cpp):
// number formatting for check names and the tolerance rules.
//
// The tolerance of a measured value against a reference (struct Tolerance):
//   tol = 3 sqrt(sigma^2 + sigma_ref^2) + systematic
// sigma: the measured value's 1-sigma from the data (counting statistics of N_C, N_S, N_B; standard
// errors of a fit, inflated by sqrt(chi^2/dof) where the scatter exceeds the counts); sigma_ref: the
// reference's 1-sigma (the paper states none for its numbers; where a check takes one, it says
// why); systematic: an allowance for a named, quantified effect. Each check's source text in
// summary.json ends with the numbers and their basis.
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
// A tolerance with its basis (above).
struct Tolerance {
  double sigma = 0.0, reference_sigma = 0.0, systematic = 0.0;
  std::string basis;  // what sigma, sigma_ref and the systematic allowance are
  double value() const { return 3.0 * std::hypot(sigma, reference_sigma) + systematic; }
  std::string text() const {
    return "tolerance 3 sqrt(sigma^2 + sigma_ref^2) + systematic = 3 sqrt(" + fmt(sigma) + "^2 + " + fmt(reference_sigma) +
           "^2) + " + fmt(systematic) + " = " + fmt(value()) + "; " + basis;
  }
};
// Adds a check whose tolerance is `t`; its source is `source` followed by the tolerance's basis.
inline void add_with(CheckTable& table, const std::string& group, const std::string& name, double measured, double reference,
                     const Tolerance& t, const std::string& source) {
  table.add(group, name, measured, reference, t.value(), source + "; " + t.text());
}
// The paper states no uncertainty for its fitted numbers. They were fitted from runs of the size of
// agglo's campaign (N = 20 000, 128^3, t = 0-40, the same St and Ad), so the paper's statistical
// 1-sigma is taken equal to the measured one (sigma_ref = sigma), and half a unit of the paper's last
// printed digit is allowed for its rounding.
inline Tolerance paper_reference(double sigma, const std::string& sigma_basis, double systematic,
                                 const std::string& systematic_basis) {
  return {sigma, sigma, systematic,
          sigma_basis + "; sigma_ref = sigma (the paper states no uncertainty and fitted from runs of the campaign's size); "
                        "systematic = " + systematic_basis};
}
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
