#pragma once
// The normal contact laws, one configuration keyword each (ContactParameters::normal_law).
// PairInteraction (dem/contact.hpp) holds one as a NormalLaw and dispatches once per pair
// evaluation to code compiled for that law (std::visit; no virtual call in the contact loop).
//
// Adding a law: its header dem/<law>.hpp (formula, source and units in the header comment; a class
// with the interface described in dem/normal_contact.hpp), its alternative in NormalLaw, its row
// in kNormalLaws, and a test tests/dem/<law>_test.cpp.
#include <string>
#include <string_view>
#include <variant>

#include "dem/jkr.hpp"

namespace agglo::dem {

using NormalLaw = std::variant<JkrNormalLaw>;

struct NormalLawEntry {
  std::string_view keyword;
  std::string_view summary;
  NormalLaw (*make)(double effective_young, double surface_energy);  // E_ij of eq:delta_eij, γ
};

inline constexpr NormalLawEntry kNormalLaws[] = {
    {"jkr", "Johnson-Kendall-Roberts adhesive elastic spheres; Hertz for surface energy 0 (dem/jkr.hpp)",
     [](double young, double gamma) -> NormalLaw { return JkrNormalLaw(young, gamma); }},
};

// The entry of a keyword, nullptr if none.
const NormalLawEntry* find_normal_law(std::string_view keyword);
// The law of a keyword; throws std::invalid_argument naming normal_law, the value and the keywords.
NormalLaw make_normal_law(std::string_view keyword, double effective_young, double surface_energy);
std::string normal_law_keywords();  // "jkr, ..."

}  // namespace agglo::dem
