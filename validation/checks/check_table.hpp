#pragma once
// The check table of `agglo validate` (docs/design.md §7): every check family
// (validation/checks/*_checks.hpp) adds its checks to one table, which the report writes
// (validation/checks/report.hpp).
//
// A check compares a measured number with a reference: it passes when |measured - reference| <=
// tolerance (an absolute number; relative tolerances are converted when the check is made, and
// the conversion is stated in the source text). A check that cannot be made because an input is
// missing (a module, a run, a file) is recorded as "not run: <reason>"; one that the data at hand
// leave undefined (a fit of breakage events at a point where there are none to fit) as "not
// applicable: <reason>", and the family adds a check that is defined there (docs/validate.md).
// Neither ever counts as passed.
//
// summary.json: {"checks": [{name, measured, reference, tolerance, source, pass}], "not_run":
// [{name, reason, source}], "not_applicable": [{name, reason, source}], "passed": n, "failed": n,
// "not_run_count": n, "not_applicable_count": n, ...}.
//
// guarded() runs one family: an exception it throws is a failed check naming what raised it.
#include <nlohmann/json.hpp>

#include <cmath>
#include <exception>
#include <string>
#include <vector>

namespace agglo::validation {

struct ValidationCheck {
  std::string group;  // "solver", "pipeline", "dns", "contact", "model vs DNS-DEM", "constants"
  std::string name;
  double measured = 0.0;
  double reference = 0.0;
  double tolerance = 0.0;
  std::string source;
  bool pass = false;
};

struct NotRunCheck {
  std::string group, name, reason, source;
};

class CheckTable {
 public:
  // |measured - reference| <= tolerance. A non-finite measured value fails.
  void add(const std::string& group, const std::string& name, double measured, double reference, double tolerance,
           const std::string& source);
  // measured <= limit (reference 0, tolerance = limit): errors, residuals.
  void add_upper_bound(const std::string& group, const std::string& name, double measured, double limit,
                       const std::string& source);
  void not_run(const std::string& group, const std::string& name, const std::string& reason, const std::string& source);
  void not_applicable(const std::string& group, const std::string& name, const std::string& reason,
                      const std::string& source);

  const std::vector<ValidationCheck>& checks() const { return checks_; }
  const std::vector<NotRunCheck>& skipped() const { return not_run_; }
  const std::vector<NotRunCheck>& inapplicable() const { return not_applicable_; }
  std::size_t failures() const;

  nlohmann::json summary_json() const;  // the "checks" and "not_run" arrays and the counts

 private:
  std::vector<ValidationCheck> checks_;
  std::vector<NotRunCheck> not_run_, not_applicable_;
};

// Runs `checks`; an exception is recorded as a failed check "<what> raised an error: <message>".
template <class F>
void guarded(CheckTable& table, const std::string& group, const std::string& what, F&& checks) {
  try {
    checks();
  } catch (const std::exception& e) {
    table.add(group, what + " raised an error: " + e.what(), NAN, 0.0, 0.0, "an exception is a failed check");
  }
}

}  // namespace agglo::validation
