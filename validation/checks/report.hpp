#pragma once
// The report of `agglo validate` (docs/design.md §7): summary.json (the check table, the run
// folders used, the figures and the details) and a self-contained report.html.
#include <nlohmann/json.hpp>

#include <filesystem>
#include <string>
#include <vector>

#include "validation/checks/check_table.hpp"

namespace agglo::validation {

// A figure for the report: a PNG file beside report.html, and what it mirrors.
struct ValidationFigure {
  std::string file;     // e.g. "fig_psi_collapse.png"
  std::string caption;  // what it shows and which paper figure it mirrors
};

// A table of the report beside the checks (e.g. the calibrate -> predict cross-check): a heading,
// column names and rows of numbers or strings.
struct ReportTable {
  std::string heading;
  std::vector<std::string> columns;
  nlohmann::json rows = nlohmann::json::array();  // arrays of numbers or strings, one per row
};

struct ReportContext {
  std::string title = "agglo validation report";
  std::string mode;                 // quick | full | runs
  std::vector<std::string> runs;    // run folders used
  nlohmann::json extra;             // calibration and other details shown at the end
  std::vector<ValidationFigure> figures;
  std::vector<ReportTable> tables;  // after the checks in report.html, "tables" in summary.json
};

// report.html (self-contained: figures embedded as base64 PNG) and summary.json in dir.
void write_validation_report(const std::filesystem::path& dir, const CheckTable& table, const ReportContext& context,
                             const nlohmann::json& run_record);

// Base64 of a file's bytes (RFC 4648).
std::string base64_file(const std::filesystem::path& file);

}  // namespace agglo::validation
