#include "dem/normal_law.hpp"

#include <stdexcept>

namespace agglo::dem {

const NormalLawEntry* find_normal_law(std::string_view keyword) {
  for (const NormalLawEntry& entry : kNormalLaws) {
    if (entry.keyword == keyword) return &entry;
  }
  return nullptr;
}

std::string normal_law_keywords() {
  std::string list;
  for (const NormalLawEntry& entry : kNormalLaws) {
    if (!list.empty()) list += ", ";
    list += entry.keyword;
  }
  return list;
}

NormalLaw make_normal_law(std::string_view keyword, double effective_young, double surface_energy) {
  const NormalLawEntry* entry = find_normal_law(keyword);
  if (entry == nullptr) {
    throw std::invalid_argument("normal_law = " + std::string(keyword) +
                                " is not allowed: must be one of " + normal_law_keywords());
  }
  return entry->make(effective_young, surface_energy);
}

}  // namespace agglo::dem
