#pragma once
// The check table of `agglo validate` (DESIGN.md §7) and the report it writes.
//
// A check compares a measured number with a reference: it passes when |measured - reference| <=
// tolerance (an absolute number; relative tolerances are converted when the check is made, and
// the conversion is stated in the source text). A check that cannot be made (a module or a run
// that is not there) is recorded as "not run: <reason>" and never counts as passed.
//
// summary.json: {"checks": [{name, measured, reference, tolerance, source, pass}], "not_run":
// [{name, reason, source}], "passed": n, "failed": n, "not_run_count": n, ...}.
#include <nlohmann/json.hpp>

#include <filesystem>
#include <string>
#include <vector>

namespace agglo::tools {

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

// A figure for the report: a PNG file beside report.html, and what it mirrors.
struct ValidationFigure {
  std::string file;     // e.g. "fig_psi_collapse.png"
  std::string caption;  // what it shows and which paper figure it mirrors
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

  const std::vector<ValidationCheck>& checks() const { return checks_; }
  const std::vector<NotRunCheck>& skipped() const { return not_run_; }
  std::size_t failures() const;

  nlohmann::json summary_json() const;  // the "checks" and "not_run" arrays and the counts

 private:
  std::vector<ValidationCheck> checks_;
  std::vector<NotRunCheck> not_run_;
};

struct ReportContext {
  std::string title = "agglo validation report";
  std::string mode;                 // quick | full | runs
  std::vector<std::string> runs;    // run folders used
  nlohmann::json extra;             // calibration and other details shown at the end
  std::vector<ValidationFigure> figures;
};

// report.html (self-contained: figures embedded as base64 PNG) and summary.json in dir.
void write_validation_report(const std::filesystem::path& dir, const CheckTable& table, const ReportContext& context,
                             const nlohmann::json& run_record);

// Base64 of a file's bytes (RFC 4648).
std::string base64_file(const std::filesystem::path& file);

}  // namespace agglo::tools
