#pragma once
// The contact model (dem/collision_experiment.hpp) checked by `agglo validate` against its
// analytic limits: e0 recovered by a non-adhesive impact, the elastic JKR sticking threshold, and
// v_c ∝ gamma^(5/6). Group "contact".
#include "validation/checks/check_table.hpp"

namespace agglo::validation {

void check_contact_model(CheckTable& table, bool full);

}  // namespace agglo::validation
