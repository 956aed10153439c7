#pragma once
// The run folder of `agglo dnsdem`: its file names and the columns of its CSV tables, defined once
// here. The writer (dem/dnsdem.cpp, tools/cmd_dnsdem.cpp), the reader (model/run_folder.cpp) and
// the synthetic writer of the validation (validation/checks/synthetic_run.cpp) all take the names
// from this header. docs/run-folder.md is the reference page: every file, every column, its unit
// and meaning (all values dimensionless: L0 = 1 mm, U0 = 10 m/s, T0 = 1e-4 s, M0 = 1e-9 kg).
//
// Each table is a struct with its file name, an enum of its columns in the order they are written
// (the enumerator is the column's index) and their names. Columns [0, required) are required by
// the reader; a column added later goes at the end, after `required`, so that the run folders of
// an older agglo (without it) still read (the reader checks CsvTable::has before using it).
#include <array>
#include <cstddef>
#include <string>
#include <string_view>

namespace agglo::model::run_folder_format {

// Files that are not CSV tables.
inline constexpr std::string_view run_json = "run.json";      // the run record and summary
inline constexpr std::string_view log_txt = "log.txt";        // the time-stamped log
inline constexpr std::string_view checkpoint = "checkpoint";  // folder of restart checkpoints

// One line per collision, in time order.
struct EventsCsv {
  static constexpr std::string_view file = "events.csv";
  enum Column : std::size_t { t, id_i, id_j, size_i, size_j, v_n, outcome, contact_duration, q, column_count };
  static constexpr std::array<std::string_view, column_count> names{
      "t", "id_i", "id_j", "size_i", "size_j", "v_n", "outcome", "contact_duration", "Q"};
  static constexpr std::size_t required = column_count;
  // The values of the outcome column.
  static constexpr std::string_view stick = "stick", rebound = "rebound", pending = "pending";
};

// One line per breakage, in time order.
struct BreakagesCsv {
  static constexpr std::string_view file = "breakages.csv";
  enum Column : std::size_t {
    t, id_i, id_j, size_target, size_before, size_fragment_1, size_fragment_2, mechanism, v_n_trigger, size_hitter,
    bond_age, q, column_count
  };
  static constexpr std::array<std::string_view, column_count> names{
      "t",         "id_i",        "id_j",        "size_target", "size_before", "size_fragment_1", "size_fragment_2",
      "mechanism", "v_n_trigger", "size_hitter", "bond_age",    "Q"};
  static constexpr std::size_t required = column_count;
  // The values of the mechanism column.
  static constexpr std::string_view collision = "collision", shear = "shear";
};

// Cumulative event counts at every output time.
struct CountsCsv {
  static constexpr std::string_view file = "counts.csv";
  enum Column : std::size_t { t, n_c, n_s, n_r, n_b, n_b_collision, n_b_shear, column_count };
  static constexpr std::array<std::string_view, column_count> names{"t",   "N_C", "N_S", "N_R",
                                                                     "N_B", "N_B_collision", "N_B_shear"};
  static constexpr std::size_t required = column_count;
};

// Histograms of v_n per collision class; the same columns for pdf_collision.csv and pdf_breakage.csv.
struct VelocityPdfCsv {
  enum Column : std::size_t { collision_class, v_lo, v_hi, count, pdf, column_count };
  static constexpr std::array<std::string_view, column_count> names{"class", "v_lo", "v_hi", "count", "pdf"};
  static constexpr std::size_t required = column_count;
};
struct PdfCollisionCsv : VelocityPdfCsv {
  static constexpr std::string_view file = "pdf_collision.csv";
};
struct PdfBreakageCsv : VelocityPdfCsv {
  static constexpr std::string_view file = "pdf_breakage.csv";
};

// The size census N(A) at every size-sample time.
struct AgglomeratesCsv {
  static constexpr std::string_view file = "agglomerates.csv";
  enum Column : std::size_t { t, a, n, column_count };
  static constexpr std::array<std::string_view, column_count> names{"t", "A", "N"};
  static constexpr std::size_t required = column_count;
};

// Breakage rate per size over the size window.
struct BreakageBySizeCsv {
  static constexpr std::string_view file = "breakage_by_size.csv";
  enum Column : std::size_t { a, n_mean, n_breakages, n_breakages_collision, f_br, column_count };
  static constexpr std::array<std::string_view, column_count> names{"A", "N_mean", "N_breakages",
                                                                     "N_breakages_collision", "f_br"};
  static constexpr std::size_t required = column_count;
};

// Flow statistics at every flow-statistics time.
struct FlowStatsCsv {
  static constexpr std::string_view file = "flow_stats.csv";
  enum Column : std::size_t { t, e, epsilon, u_rms, re_lambda, eta, tau_k, t_e, kmax_eta, column_count };
  static constexpr std::array<std::string_view, column_count> names{"t",   "E",     "epsilon", "u_rms",   "Re_lambda",
                                                                     "eta", "tau_k", "T_e",     "kmax_eta"};
  static constexpr std::size_t required = column_count;
};

// The header line of a table: its column names joined by ',' and a newline ("t,A,N\n").
template <class Table>
std::string csv_header() {
  std::string line;
  for (const auto& name : Table::names) {
    if (!line.empty()) line += ',';
    line += name;
  }
  return line + '\n';
}

}  // namespace agglo::model::run_folder_format
