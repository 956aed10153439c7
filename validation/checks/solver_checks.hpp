#pragma once
// Verification of the population-balance solver (model/population_balance.hpp) by `agglo validate`
// against the closed-form solutions of model/exact_solutions.hpp: constant, additive and product
// kernels, random scission, Blatz-Tobolsky reversible polymerisation (M0(t) and the equilibrium
// n_k); FFT against the direct O(N^2) aggregation sum; primary-particle conservation with
// truncation. Group "solver".
#include "validation/checks/check_table.hpp"

namespace agglo::validation {

// full: the larger sizes and tighter tolerances of `agglo validate --full`.
void check_population_balance(CheckTable& table, bool full);

}  // namespace agglo::validation
