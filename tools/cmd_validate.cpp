// `agglo validate --out DIR [--quick | --full] [--runs RUN_DIR...]`: solver verification, the
// calibration pipeline on synthetic runs, and the model against DNS-DEM run folders; writes
// report.html, summary.json and the figures (DESIGN.md §7, issue 6 item 2).
//
// --quick (default): small sizes, and the CI DNS-DEM case validation/cases/dnsdem-small.ini run by
// `agglo dnsdem` (minutes). --full: the paper campaign validation/cases/paper-*.ini, resumable: a
// finished run folder (run.json with "completed": true) is reused, an unfinished one with a
// checkpoint is continued with `agglo dnsdem --restart`. --runs: validate existing run folders and
// run nothing. Exit status 1 if any check fails; checks that cannot be made are listed as
// "not run: <reason>" and never count as passed.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <string>
#include <vector>

#include "model/run_folder.hpp"
#include "tools/cli.hpp"
#include "tools/command_registry.hpp"
#include "tools/output.hpp"
#include "tools/validation_checks.hpp"
#include "tools/validation_runs.hpp"
#include "tools/validation_solver.hpp"

namespace agglo::tools {

namespace {

namespace fs = std::filesystem;

std::string quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += (c == '\'') ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

fs::path this_program() {
  std::error_code ec;
  const auto p = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::path("agglo") : p;
}

// The project folder holding validation/: --source-dir, $AGGLO_SOURCE_DIR, the program's parent
// folders, or the current folder.
fs::path find_source_dir(const std::string& given) {
  auto ok = [](const fs::path& p) { return fs::is_directory(p / "validation"); };
  if (!given.empty()) {
    if (!ok(given)) reject("source-dir", given, "must be the agglo source folder (it holds validation/)");
    return given;
  }
  if (const char* env = std::getenv("AGGLO_SOURCE_DIR"); env && ok(env)) return env;
  for (fs::path p = this_program().parent_path(); !p.empty() && p != p.parent_path(); p = p.parent_path()) {
    if (ok(p)) return p;
    if (ok(p / "main")) return p / "main";
  }
  if (ok(fs::current_path())) return fs::current_path();
  return {};
}

bool completed_run(const fs::path& dir) {
  std::ifstream in(dir / "run.json");
  if (!in) return false;
  try {
    nlohmann::json j;
    in >> j;
    return j.value("completed", false);
  } catch (const std::exception&) {
    return false;
  }
}

// Runs (or resumes) one DNS-DEM case; returns the run folder, or an empty path with `why` set.
fs::path run_case(const fs::path& ini, const fs::path& runs_dir, int threads, std::string& why) {
  const auto name = ini.stem().string();
  const auto dir = runs_dir / name;
  if (completed_run(dir)) {
    std::cout << "[validate] reusing the finished run " << dir.string() << "\n";
    return dir;
  }
  const auto log = runs_dir / (name + ".log");
  std::string command = quote(this_program().string()) + " dnsdem ";
  if (fs::exists(dir / "checkpoint" / "latest"))
    command += "--restart " + quote(dir.string());
  else
    // The folder is validate's own: leftovers of an attempt that never reached a checkpoint go.
    command += "--config " + quote(ini.string()) + " --out " + quote(dir.string()) + " --overwrite";
  command += " --threads " + std::to_string(threads) + " --quiet > " + quote(log.string()) + " 2>&1";
  std::cout << "[validate] running " << name << " (log: " << log.string() << ")\n" << std::flush;
  const auto start = std::chrono::steady_clock::now();
  const int status = std::system(command.c_str());
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (status != 0 || !completed_run(dir)) {
    why = "agglo dnsdem --config " + ini.string() + " did not complete (status " + std::to_string(status) + ", see " +
          log.string() + ")";
    return {};
  }
  std::cout << "[validate] " << name << " finished in " << std::fixed << std::setprecision(0) << seconds << " s\n"
            << std::defaultfloat;
  return dir;
}

template <class F>
void guarded(CheckTable& table, const std::string& group, const std::string& what, F&& f) {
  try {
    f();
  } catch (const std::exception& e) {
    table.add(group, what + " raised an error: " + e.what(), NAN, 0.0, 0.0, "an exception is a failed check");
  }
}

int run_validate(const std::vector<std::string>& args) {
  po::options_description options("agglo validate options");
  options.add_options()
      ("out", po::value<std::string>(), "report folder: report.html, summary.json, figures, runs/ (required)")
      ("quick", po::bool_switch()->default_value(false), "small verification sizes and the CI DNS-DEM case (default)")
      ("full", po::bool_switch()->default_value(false), "full sizes and the paper campaign validation/cases/paper-*.ini (resumable)")
      ("runs", po::value<std::vector<std::string>>()->multitoken(), "validate these DNS-DEM run folders; run no DNS-DEM case")
      ("no-dnsdem", po::bool_switch()->default_value(false), "run no DNS-DEM case (model-vs-DNS-DEM checks need --runs then)")
      ("no-figures", po::bool_switch()->default_value(false), "do not make the matplotlib figures")
      ("python", po::value<std::string>()->default_value("/usr/bin/python3"), "Python with matplotlib for the figures")
      ("source-dir", po::value<std::string>()->default_value(""), "agglo source folder holding validation/ (default: found)")
      ("min-breakages", po::value<double>()->default_value(20.0), "as agglo calibrate --min-breakages")
      ("min-size-breakages", po::value<double>()->default_value(20.0), "as agglo calibrate --min-size-breakages")
      ("threads", po::value<int>()->default_value(2), "threads of the DNS-DEM runs");
  add_overwrite_option(options);
  const auto cl = parse_command_line("validate", "--out DIR [--quick | --full] [--runs RUN_DIR...]", args, options);
  if (!cl) return 0;
  if (!has(*cl, "out")) throw UsageError("--out is required: the folder to write report.html and summary.json into");
  const bool quick_flag = get<bool>(*cl, "quick"), full = get<bool>(*cl, "full");
  if (quick_flag && full) throw UsageError("--quick and --full both given: choose one");
  const int threads = static_cast<int>(require_positive(*cl, "threads"));
  const auto source = find_source_dir(get<std::string>(*cl, "source-dir"));
  std::vector<std::string> given_runs;
  if (has(*cl, "runs")) given_runs = get<std::vector<std::string>>(*cl, "runs");
  // The given run folders are read before anything is written: a damaged one is refused (exit 2).
  std::vector<model::RunFolder> runs;
  for (const auto& r : given_runs) {
    if (!fs::is_directory(r)) throw UsageError("--runs: run folder '" + r + "' does not exist or is not a folder");
    try {
      runs.push_back(model::read_run_folder(r));
    } catch (const std::exception& e) {
      throw UsageError("--runs: run folder '" + r + "' cannot be read: " + e.what());
    }
  }
  // A re-run into the same folder resumes (finished DNS-DEM cases are reused) and replaces the report.
  const OutputFolder output(get<std::string>(*cl, "out"),
                            {.command = "validate",
                             .entries = {"report.html", "summary.json", "synthetic", "runs", "calibration.json",
                                         "figure_data.json", "figures.json", "figures.log"},
                             .overwrite = overwrite_given(*cl),
                             .same_command_may_reuse = true});
  const auto& out = output.path();
  const std::string mode = !given_runs.empty() ? (full ? "full + runs" : "quick + runs") : (full ? "full" : "quick");

  CheckTable table;
  ReportContext context;
  context.mode = mode;
  std::cout << "[validate] solver verification (" << (full ? "full" : "quick") << ")\n" << std::flush;
  guarded(table, "solver", "population balance", [&] { check_population_balance(table, full); });
  guarded(table, "pipeline", "calibration pipeline", [&] {
    const auto dir = out / "synthetic";
    fs::create_directories(dir);
    check_calibration_pipeline(table, dir, full);
  });
  const auto tgv = source.empty() ? fs::path() : source / "validation" / "reference" / "tgv_re1600_spectral_512.gdiag";
  guarded(table, "dns", "Taylor-Green", [&] { check_taylor_green(table, tgv, full); });
  guarded(table, "contact", "contact model", [&] { check_contact_model(table, full); });

  // DNS-DEM runs
  std::vector<std::string> run_paths = given_runs;
  std::string no_runs_reason;
  if (given_runs.empty()) {
    if (get<bool>(*cl, "no-dnsdem")) {
      no_runs_reason = "--no-dnsdem and no --runs given";
    } else if (source.empty()) {
      no_runs_reason = "the agglo source folder (validation/cases) was not found; give --source-dir";
    } else {
      std::vector<fs::path> cases;
      const auto case_dir = source / "validation" / "cases";
      if (full) {
        if (fs::is_directory(case_dir))
          for (const auto& e : fs::directory_iterator(case_dir)) {
            const auto n = e.path().filename().string();
            if (n.rfind("paper-St", 0) == 0 && e.path().extension() == ".ini") cases.push_back(e.path());
          }
        std::sort(cases.begin(), cases.end());
        if (cases.empty()) no_runs_reason = "no validation/cases/paper-St*-Ad*.ini found";
      } else {
        if (fs::exists(case_dir / "dnsdem-small.ini")) cases.push_back(case_dir / "dnsdem-small.ini");
        else no_runs_reason = "validation/cases/dnsdem-small.ini (the CI DNS-DEM case of agglo dnsdem) does not exist yet";
      }
      const auto runs_dir = out / "runs";
      fs::create_directories(runs_dir);
      std::string why;
      for (const auto& c : cases) {
        const auto dir = run_case(c, runs_dir, threads, why);
        if (dir.empty()) {
          table.add("model vs DNS-DEM", "DNS-DEM case " + c.stem().string() + " completes", NAN, 0.0, 0.0, why);
        } else {
          run_paths.push_back(dir.string());
        }
      }
      if (!cases.empty() && run_paths.empty()) no_runs_reason = "no DNS-DEM case completed";
    }
  }
  context.runs = run_paths;
  if (run_paths.empty()) {
    for (const char* name : {"Psi from P_C and psi (eq_Psi) vs measured", "eq_col_bdl2 doublet breakage rate vs measured",
                             "population balance N(A,t), N_B(t) vs DNS-DEM", "f_br(2) ∝ r_p^2 and ∝ n(1) (fig_rpnpscaling)",
                             "fitted constants vs the paper's"})
      table.not_run("model vs DNS-DEM", name, no_runs_reason, "issue 6 item 2");
  } else {
    for (std::size_t k = runs.size(); k < run_paths.size(); ++k) runs.push_back(model::read_run_folder(run_paths[k]));
    model::CalibrationOptions co;
    co.min_breakages = require_non_negative(*cl, "min-breakages");
    co.min_size_breakages = require_non_negative(*cl, "min-size-breakages");
    RunChecksOutput result;
    guarded(table, "model vs DNS-DEM", "run checks", [&] { result = check_runs(table, runs, co); });
    context.extra["calibration_from_runs"] = result.calibration;
    context.extra["notes"] = result.notes;
    if (!result.calibration.is_null()) write_json_atomically(out / "calibration.json", result.calibration);
    if (!result.figure_data.is_null()) {
      write_json_atomically(out / "figure_data.json", result.figure_data);
      const auto script = source.empty() ? fs::path() : source / "validation" / "report" / "make_figures.py";
      if (get<bool>(*cl, "no-figures")) {
        context.extra["figures"] = "not made (--no-figures)";
      } else if (script.empty() || !fs::exists(script)) {
        context.extra["figures"] = "not made: validation/report/make_figures.py not found";
      } else {
        const std::string command = quote(get<std::string>(*cl, "python")) + " " + quote(script.string()) + " " +
                                    quote((out / "figure_data.json").string()) + " " + quote(out.string()) + " > " +
                                    quote((out / "figures.log").string()) + " 2>&1";
        const int status = std::system(command.c_str());
        if (status != 0) context.extra["figures"] = "make_figures.py failed (see figures.log)";
        std::ifstream in(out / "figures.json");
        if (in) {
          nlohmann::json list;
          in >> list;
          for (const auto& f : list) context.figures.push_back({f.at("file").get<std::string>(), f.at("caption").get<std::string>()});
        }
      }
    }
  }

  write_validation_report(out, table, context, run_record("validate", *cl, std::nullopt));
  std::cout << "\n" << std::left << std::setw(8) << "result" << "check\n";
  for (const auto& c : table.checks())
    std::cout << std::setw(8) << (c.pass ? "pass" : "FAIL") << c.name << ": " << std::setprecision(5) << c.measured
              << " (reference " << c.reference << ", tolerance " << c.tolerance << ")\n";
  for (const auto& s : table.skipped()) std::cout << std::setw(8) << "not run" << s.name << ": " << s.reason << "\n";
  std::cout << "\n" << table.checks().size() - table.failures() << " passed, " << table.failures() << " failed, "
            << table.skipped().size() << " not run; report: " << (out / "report.html").string() << "\n";
  return table.failures() > 0 ? 1 : 0;
}

}  // namespace

AGGLO_COMMAND(validate, "verification and validation report (solvers, calibration, model vs DNS-DEM)", run_validate);

}  // namespace agglo::tools
