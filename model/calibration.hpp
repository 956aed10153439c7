#pragma once
// The reduced-order model's constants: built in from the paper, or read from a calibration.json
// written by `agglo calibrate` (docs/design.md §1, §4).
//
// calibration.json (format "agglo-calibration", format_version 1):
// {
//   "format": "agglo-calibration", "format_version": 1, "version": "<agglo version>",
//   "source": "free text", "runs": ["run folders it came from", ...],
//   "transfer_function": {"slope_coefficient": 2.1, "slope_reference_adhesion": 13,
//                          "onset_prefactor": 7.4e-4, "onset_exponent": 2},
//   "doublet_breakage":  {"prefactor": 86, "exponent": 0.12},
//   "size_breakage":     {"zeta_prefactor": 0.012, "zeta_exponent": -0.81, "intercept": 0},
//   "sticking_probability": {"anchors": [[1.5, 0.05], [7.3, 0.4], [35, 0.95]]},
//   "collision_kernel":  {"stokes": [...], "gamma11_over_gamma0": [...], "value_at_zero": 1},
//   "collision_kernel_radius": {"reference_radius": 0.01, "reference_sweep": 0.0864, "radius_exponent": 2},
//                        (Gamma(1,1) ∝ r_p^beta at fixed St: the table above is at reference_radius in a
//                        flow of u' tau_eta = reference_sweep, model/turbulent_collision.hpp)
//   "mean_impact_velocity": {"stokes": [...], "vbar_over_urms": [...], "value_at_zero": ...},
//   "collision_radius":  {"fractal_dimension": 1.8, "fractal_prefactor": 1.3,
//                         "singlet_doublet_ratio": S_12 it was fitted from (optional, not read)},
//   "uncertainty": { same keys, 1-sigma values, optional },
//   "left_to_paper": ["block: why calibrate could not fit it", ...],     (optional)
//   "provenance": {"command": ..., "version": ..., "git": ..., "created_utc": ...}  (optional)
// }
// Every block is optional; a missing block keeps the paper's value (and is listed in `defaulted`,
// with calibrate's reason in `left_to_paper` when the file gives one).
//
// Built-in calibrations (`agglo predict --calibration NAME`, `select`):
//  * "paper": the paper's fits (the default);
//  * "campaign": validation/campaign/calibration.json, `agglo calibrate` over the committed
//    campaign runs (validation/campaign/README.md regenerates it), embedded at build time.
// Any other value is the path of a calibration.json.
#include <nlohmann/json.hpp>

#include <string>
#include <vector>

#include "model/breakage_laws.hpp"
#include "model/sticking.hpp"
#include "model/transfer_function.hpp"
#include "model/turbulent_collision.hpp"

namespace agglo::model {

struct Calibration {
  SlopeLaw slope;
  OnsetVelocityLaw onset;
  DoubletBreakageLaw doublet_breakage;
  SizeBreakageLaw size_breakage;
  StickingProbability sticking = StickingProbability::paper_default();
  StokesTable kernel_ratio = paper_kernel_ratio_table();
  KernelRadiusScaling kernel_radius;  // Gamma(1,1)/Gamma_0 away from the table's r_p,0
  StokesTable mean_impact_velocity = paper_mean_impact_velocity_table();
  CollisionRadiusLaw collision_radius;
  std::string source = "built-in: Chen & Li (JFM), eq_psi_fitting, eq_slopad_fitting, v_C1 = 7.4e-4 Ad^2, "
                       "eq_fbr_vs_adn, eq_fbr_vs_A, Gamma(1,1)/Gamma_0 table of Sec. 3.2, Gamma(1,1) ∝ r_p^2 "
                       "(fig_rpnpscaling)";
  std::string name = "paper";          // "paper", "campaign" or the file it was read from
  std::vector<std::string> defaulted;  // blocks that were not in the file
  std::vector<std::string> left_to_paper;  // "block: why" of the defaulted blocks, as calibrate wrote them
  std::vector<std::string> runs;           // the run folders it was fitted on (empty: the paper's)
  nlohmann::json provenance = nlohmann::json::object();  // command, version, git, date of the fit
  nlohmann::json uncertainty = nlohmann::json::object();
  nlohmann::json document;  // the calibration.json it was read from (null for the paper's)

  static Calibration paper();
  // The embedded campaign calibration (validation/campaign/calibration.json at build time).
  static Calibration campaign();
  // The names of the built-in calibrations: {"paper", "campaign"}.
  static const std::vector<std::string>& builtin_names();
  // A built-in by name, or a calibration.json by path. A value that names no built-in and no
  // existing file, and does not look like a path (no '/', no ".json"), throws std::invalid_argument
  // "--calibration = VALUE: ... (allowed: paper, campaign or the path of a calibration.json)".
  static Calibration select(const std::string& choice);
  // Throws std::invalid_argument naming the file and the offending key.
  static Calibration read(const std::string& path);
  static Calibration from_json(const nlohmann::json& j, const std::string& origin);
  nlohmann::json to_json() const;
};

}  // namespace agglo::model
