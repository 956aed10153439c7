#pragma once
// The calibration pipeline checked end to end by `agglo validate`: synthetic run folders drawn
// from the paper's laws (validation/checks/synthetic_run.hpp) must give them back through
// model/fitting_calibration.hpp, each fitted constant within 3 sigma of the truth. Group "pipeline".
#include <filesystem>

#include "validation/checks/check_table.hpp"

namespace agglo::validation {

// Writes the synthetic folders into work_dir/synthetic_<i>.
void check_calibration_pipeline(CheckTable& table, const std::filesystem::path& work_dir, bool full);

}  // namespace agglo::validation
