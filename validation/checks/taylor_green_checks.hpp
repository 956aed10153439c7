#pragma once
// The DNS (flow/navier_stokes.hpp) checked by `agglo validate` against the Taylor-Green Re = 1600
// spectral reference (validation/reference/tgv_re1600_spectral_512.gdiag, 512^3; International
// Workshop on High-Order CFD Methods): E(t) and epsilon(t) over the resolved phase. Group "dns".
#include <filesystem>

#include "validation/checks/check_table.hpp"

namespace agglo::validation {

// A missing reference file makes the check "not run".
void check_taylor_green(CheckTable& table, const std::filesystem::path& reference_file, bool full);

}  // namespace agglo::validation
