// `agglo campaign --manifest FILE --runs DIR [--flow-field FILE] [--collect DIR] [--only NAME...]
// [--list] [--threads N]`: the DNS-DEM campaign of tools/campaign.hpp. Runs every run of the
// manifest that has not finished into DIR/NAME (a run with a checkpoint is continued with
// `agglo dnsdem --restart`, never started over), one after another, and copies the statistics of
// each finished run into --collect DIR/NAME. Interrupted (SIGINT/SIGTERM): the running run
// checkpoints, the campaign stops; the same command resumes it.
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <string>
#include <vector>

#include "tools/campaign.hpp"
#include "tools/cli.hpp"
#include "tools/command_registry.hpp"
#include "tools/interrupt.hpp"
#include "tools/output.hpp"

namespace agglo::tools {

namespace {

namespace fs = std::filesystem;

// Creates `dir` (and its parents) for --<option>; refuses a file of that name or a folder that
// cannot be created.
void make_folder(const std::string& option, const fs::path& dir) {
  std::error_code ec;
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec)) reject(option, dir.string(), "a folder, not an existing file");
  fs::create_directories(dir, ec);
  if (ec) reject(option, dir.string(), "a folder that can be created (" + ec.message() + ")");
}

std::vector<CampaignRun> selected(const std::vector<CampaignRun>& all, const std::vector<std::string>& only) {
  if (only.empty()) return all;
  std::vector<CampaignRun> out;
  for (const auto& name : only) {
    bool found = false;
    for (const auto& r : all)
      if (r.name == name) {
        out.push_back(r);
        found = true;
      }
    if (!found) reject("only", name, "must name a run of the manifest (agglo campaign --list shows them)");
  }
  return out;
}

void print_list(const std::vector<CampaignRun>& runs, const fs::path& runs_dir, const fs::path& collect) {
  for (const auto& r : runs) {
    std::cout << std::left << std::setw(26) << r.name << std::setw(12) << to_string(run_state(runs_dir / r.name));
    if (!collect.empty()) std::cout << std::setw(14) << (fs::exists(collect / r.name / "campaign.json") ? "collected" : "-");
    std::cout << r.case_file.filename().string();
    for (const auto& o : r.options) std::cout << ' ' << o;
    std::cout << '\n';
  }
}

int run_campaign(const std::vector<std::string>& args) {
  po::options_description options("agglo campaign options");
  options.add_options()
      ("manifest", po::value<std::string>(), "campaign manifest (validation/campaign/campaign.txt; required)")
      ("runs", po::value<std::string>(), "folder of the run folders DIR/NAME and their logs DIR/NAME.log (required)")
      ("flow-field", po::value<std::string>()->default_value(""),
       "stationary flow-state file of `agglo flow` every new run starts from (`agglo dnsdem --flow-field`); "
       "empty: each run spins up its own field")
      ("collect", po::value<std::string>()->default_value(""),
       "copy the statistics of every finished run into this folder (DIR/NAME; validation/campaign/runs)")
      ("only", po::value<std::vector<std::string>>()->multitoken(), "run only these runs of the manifest")
      ("list", po::bool_switch()->default_value(false), "list the runs and their state; run nothing")
      ("threads", po::value<int>()->default_value(2), "threads of each `agglo dnsdem` run");
  const auto cl = parse_command_line("campaign", "--manifest FILE --runs DIR [--flow-field FILE] [--collect DIR]", args,
                                     options);
  if (!cl) return 0;
  if (!has(*cl, "manifest")) throw UsageError("--manifest is required: the campaign's list of runs");
  if (!has(*cl, "runs")) throw UsageError("--runs is required: the folder the run folders go in");
  const int threads = static_cast<int>(require_positive(*cl, "threads"));
  const auto all = read_campaign_manifest(get<std::string>(*cl, "manifest"));
  const auto runs = selected(all, has(*cl, "only") ? get<std::vector<std::string>>(*cl, "only") : std::vector<std::string>{});
  const fs::path flow_field = get<std::string>(*cl, "flow-field");
  if (!flow_field.empty() && !fs::is_regular_file(flow_field))
    reject("flow-field", flow_field.string(), "must be a flow-state file written by `agglo flow`");
  const fs::path collect = get<std::string>(*cl, "collect");
  const fs::path runs_dir = get<std::string>(*cl, "runs");
  if (get<bool>(*cl, "list")) {
    print_list(runs, runs_dir, collect);
    return 0;
  }
  // The runs folder is the campaign's own (its lock keeps a second campaign out); the collect folder
  // gathers finished runs by name and may be under version control, so it takes no lock.
  const OutputFolder runs_folder(runs_dir.string(), {.command = "campaign", .same_command_may_reuse = true}, "runs");
  if (!collect.empty()) make_folder("collect", collect);
  LaunchOptions launch{this_program(), flow_field.empty() ? fs::path() : fs::absolute(flow_field), threads};
  install_interrupt_handlers();
  std::size_t finished = 0;
  for (const auto& r : runs) {
    const fs::path dir = runs_dir / r.name;
    const RunState before = run_state(dir);
    if (before != RunState::finished) {
      std::cout << "[campaign] " << (before == RunState::resumable ? "resuming " : "running ") << r.name << " (log "
                << dir.string() << ".log)\n"
                << std::flush;
      const int status = launch_run(r, dir, launch);
      if (run_state(dir) != RunState::finished) {
        std::cout << "[campaign] " << r.name << " did not finish (agglo dnsdem exit status " << status << ", see "
                  << dir.string() << ".log); the same command resumes the campaign\n";
        return stop_requested() ? 130 : 1;
      }
    }
    ++finished;
    if (!collect.empty() && !(before == RunState::finished && fs::exists(collect / r.name / "campaign.json"))) {
      collect_run(r, dir, collect / r.name, launch.flow_field);
      std::cout << "[campaign] " << r.name << " collected into " << (collect / r.name).string() << "\n" << std::flush;
    }
    if (stop_requested()) return 130;
  }
  std::cout << "[campaign] " << finished << " of " << runs.size() << " runs finished\n";
  return 0;
}

}  // namespace

AGGLO_COMMAND(campaign, "run the DNS-DEM campaign of a manifest resumably and collect its statistics", run_campaign);

}  // namespace agglo::tools
