#pragma once
// Verification checks of `agglo validate`: the solvers against independent references.
//  * population balance (model/population_balance.hpp) against the closed-form solutions of
//    model/exact_solutions.hpp: constant, additive and product kernels, random scission,
//    Blatz-Tobolsky reversible polymerisation (M0(t) and the equilibrium n_k); FFT against the
//    direct O(N^2) aggregation sum; primary-particle conservation with truncation;
//  * the calibration pipeline: synthetic run folders drawn from the paper's laws
//    (tools/validation_synthetic.hpp) must give them back through model/fitting_calibration.hpp;
//  * the DNS (flow/navier_stokes.hpp) against the Taylor-Green Re = 1600 spectral reference
//    (validation/reference/tgv_re1600_spectral_512.gdiag, 512^3; International Workshop on
//    High-Order CFD Methods);
//  * the contact model (dem/collision_experiment.hpp) against its analytic limits: e0 recovered by a
//    non-adhesive impact, the elastic JKR sticking threshold, and v_c ∝ gamma^(5/6).
#include <filesystem>

#include "tools/validation_checks.hpp"

namespace agglo::tools {

void check_population_balance(CheckTable& table, bool full);
void check_calibration_pipeline(CheckTable& table, const std::filesystem::path& work_dir, bool full);
void check_taylor_green(CheckTable& table, const std::filesystem::path& reference_file, bool full);
void check_contact_model(CheckTable& table, bool full);

}  // namespace agglo::tools
