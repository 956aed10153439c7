#include "validation/checks/check_table.hpp"

#include <cmath>

namespace agglo::validation {

void CheckTable::add(const std::string& group, const std::string& name, double measured, double reference,
                     double tolerance, const std::string& source) {
  const bool pass = std::isfinite(measured) && std::abs(measured - reference) <= tolerance;
  checks_.push_back({group, name, measured, reference, tolerance, source, pass});
}

void CheckTable::add_upper_bound(const std::string& group, const std::string& name, double measured, double limit,
                                 const std::string& source) {
  const bool pass = std::isfinite(measured) && measured <= limit;
  checks_.push_back({group, name, measured, 0.0, limit, source + " (passes when measured <= tolerance)", pass});
}

void CheckTable::not_run(const std::string& group, const std::string& name, const std::string& reason,
                         const std::string& source) {
  not_run_.push_back({group, name, reason, source});
}

void CheckTable::not_applicable(const std::string& group, const std::string& name, const std::string& reason,
                                const std::string& source) {
  not_applicable_.push_back({group, name, reason, source});
}

std::size_t CheckTable::failures() const {
  std::size_t n = 0;
  for (const auto& c : checks_) n += c.pass ? 0 : 1;
  return n;
}

nlohmann::json CheckTable::summary_json() const {
  auto number = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); };
  nlohmann::json checks = nlohmann::json::array(), skipped = nlohmann::json::array(), inapplicable = nlohmann::json::array();
  for (const auto& c : checks_)
    checks.push_back({{"name", c.name}, {"measured", number(c.measured)}, {"reference", number(c.reference)},
                      {"tolerance", number(c.tolerance)}, {"source", c.source}, {"pass", c.pass}});
  for (const auto& s : not_run_)
    skipped.push_back({{"name", s.name}, {"reason", "not run: " + s.reason}, {"source", s.source}});
  for (const auto& s : not_applicable_)
    inapplicable.push_back({{"name", s.name}, {"reason", "not applicable: " + s.reason}, {"source", s.source}});
  return {{"checks", checks},
          {"not_run", skipped},
          {"not_applicable", inapplicable},
          {"passed", checks_.size() - failures()},
          {"failed", failures()},
          {"not_run_count", not_run_.size()},
          {"not_applicable_count", not_applicable_.size()}};
}

}  // namespace agglo::validation
