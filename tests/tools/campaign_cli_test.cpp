// `agglo campaign` end to end: manifest errors (exit 2 naming the manifest line), a campaign of two
// identical tiny runs from one flow field, interrupted by SIGTERM in the first run and resumed by the
// same command (the resumed run ends byte-identical to the uninterrupted one), and the collected
// statistics (event logs gzip-compressed) read back by the run-folder reader.
#include <gtest/gtest.h>
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <thread>

#include "model/compressed_text.hpp"
#include "model/run_folder.hpp"
#include "run_program.hpp"

using agglo::test::fresh_directory;
using agglo::test::read_text;
using agglo::test::run_agglo;

namespace {

namespace fs = std::filesystem;

void write(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream(p) << text;
}

// A tiny colliding DNS-DEM case (as in dnsdem_cli_test.cpp), taking a few seconds.
const char* kTinyCase =
    "particles = 4000\nradius = 0.05\nstokes = 2\nadhesion = 2\nyoung = 1e8\nmax-impact-speed = 0.5\n"
    "t-end = 0.4\noutput-interval = 0.025\ncheckpoint-interval = 0.025\npdf-window = 0:0.4\n"
    "size-window = 0:0.4\n";

}  // namespace

TEST(CampaignCli, ManifestErrorsExitWithStatus2NamingTheLine) {
  const auto dir = fresh_directory("campaign_bad");
  write(dir / "tiny.ini", kTinyCase);
  struct Case {
    std::string manifest, expected;
  };
  const std::vector<Case> cases = {
      {"a tiny.ini\na tiny.ini\n", "line 2: run name 'a' appears twice"},
      {"# comment\nb missing.ini\n", "line 2: case file"},
      {"c/d tiny.ini\n", "line 1: run name 'c/d'"},
      {"e tiny.ini --out x\n", "line 1: --out is set by agglo campaign"},
      {"lonely\n", "line 1: expected NAME CASE"},
      {"# nothing\n", "lists no run"},
  };
  for (const auto& c : cases) {
    write(dir / "campaign.txt", c.manifest);
    const auto r = run_agglo("campaign", "--manifest", (dir / "campaign.txt").string(), "--runs", (dir / "runs").string(),
                             "--list");
    EXPECT_EQ(r.status, 2) << c.manifest << r.output;
    EXPECT_NE(r.output.find("--manifest"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find(c.expected), std::string::npos) << c.manifest << r.output;
  }
  write(dir / "campaign.txt", "a tiny.ini\n");
  const auto only = run_agglo("campaign", "--manifest", (dir / "campaign.txt").string(), "--runs",
                              (dir / "runs").string(), "--only", "zz");
  EXPECT_EQ(only.status, 2);
  EXPECT_NE(only.output.find("--only = zz"), std::string::npos) << only.output;
  const auto field = run_agglo("campaign", "--manifest", (dir / "campaign.txt").string(), "--runs",
                               (dir / "runs").string(), "--flow-field", (dir / "none.h5").string());
  EXPECT_EQ(field.status, 2);
  EXPECT_NE(field.output.find("--flow-field"), std::string::npos) << field.output;
  EXPECT_FALSE(fs::exists(dir / "runs"));
  fs::remove_all(dir);
}

TEST(CampaignCli, InterruptedCampaignResumesAndCollectsExactly) {
  const auto dir = fresh_directory("campaign_run");
  // One stationary-enough field for both runs.
  const auto flow = run_agglo("flow", "--grid", "16", "--viscosity", "0.01", "--t-end", "0.5", "--checkpoint-interval",
                              "0.5", "--out", (dir / "field").string());
  ASSERT_EQ(flow.status, 0) << flow.output;
  const fs::path field = dir / "field" / "checkpoint" / "flow.h5";
  ASSERT_TRUE(fs::exists(field));
  write(dir / "cases" / "tiny.ini", kTinyCase);
  write(dir / "campaign" / "campaign.txt", "# two identical runs\nA ../cases/tiny.ini\nB ../cases/tiny.ini --particle-seed 12345\n");
  const std::vector<std::string> args = {AGGLO_BINARY,          "campaign", "--manifest", (dir / "campaign" / "campaign.txt").string(),
                                         "--runs",              (dir / "runs").string(), "--collect",
                                         (dir / "kept").string(), "--flow-field", field.string(), "--threads", "1"};
  // First attempt: SIGTERM once run A has written a checkpoint.
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    std::vector<char*> argv;
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    const int null = ::open("/dev/null", O_WRONLY);
    dup2(null, STDOUT_FILENO);
    execv(argv[0], argv.data());
    _exit(127);
  }
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (!fs::exists(dir / "runs" / "A" / "checkpoint" / "latest") && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  ::kill(pid, SIGTERM);
  int raw = 0;
  ::waitpid(pid, &raw, 0);
  ASSERT_TRUE(WIFEXITED(raw));
  EXPECT_EQ(WEXITSTATUS(raw), 130);  // interrupted
  EXPECT_FALSE(fs::exists(dir / "kept" / "A"));
  EXPECT_FALSE(fs::exists(dir / "runs" / "B"));
  const auto listed = run_agglo("campaign", "--manifest", args[3], "--runs", args[5], "--collect", args[7], "--list");
  EXPECT_NE(listed.output.find("resumable"), std::string::npos) << listed.output;

  // The same command resumes A (restart, not a new start) and runs B.
  std::vector<std::string> rest(args.begin() + 1, args.end());
  const auto second = agglo::test::run_agglo_arguments(rest);
  ASSERT_EQ(second.status, 0) << second.output;
  EXPECT_NE(second.output.find("resuming A"), std::string::npos) << second.output;
  EXPECT_NE(read_text(dir / "runs" / "A" / "log.txt").find("restart from"), std::string::npos);
  // The resumed run is the uninterrupted one, event for event.
  const std::string events_a = read_text(dir / "runs" / "A" / "events.csv");
  EXPECT_EQ(events_a, read_text(dir / "runs" / "B" / "events.csv"));
  EXPECT_EQ(read_text(dir / "runs" / "A" / "breakages.csv"), read_text(dir / "runs" / "B" / "breakages.csv"));
  EXPECT_GT(std::count(events_a.begin(), events_a.end(), '\n'), 8);  // the case does collide (14 times)

  // Collected: the statistics, the logs compressed, no checkpoint; the reader takes them as they are.
  for (const auto& f : {"run.json", "counts.csv", "pdf_collision.csv", "pdf_breakage.csv", "agglomerates.csv",
                        "breakage_by_size.csv", "flow_stats.csv", "events.csv.gz", "breakages.csv.gz", "campaign.json"})
    EXPECT_TRUE(fs::is_regular_file(dir / "kept" / "A" / f)) << f;
  EXPECT_FALSE(fs::exists(dir / "kept" / "A" / "checkpoint"));
  EXPECT_FALSE(fs::exists(dir / "kept" / "A" / "events.csv"));
  EXPECT_EQ(agglo::model::read_text_file((dir / "kept" / "A" / "events.csv.gz").string()), events_a);
  agglo::model::RunFolderReadOptions every_file;
  every_file.require_all_files = true;  // as agglo calibrate reads: the .gz logs count as present
  const auto kept = agglo::model::read_run_folder((dir / "kept" / "A").string(), every_file);
  const auto original = agglo::model::read_run_folder((dir / "runs" / "A").string());
  ASSERT_TRUE(kept.events && original.events && kept.breakages && original.breakages);
  EXPECT_EQ(kept.events->size(), original.events->size());
  EXPECT_EQ(kept.breakages->size(), original.breakages->size());
  const auto record = agglo::test::read_json(dir / "kept" / "B" / "campaign.json");
  EXPECT_EQ(record["case"], "tiny.ini");
  EXPECT_EQ(record["flow_field"], "flow.h5");
  EXPECT_EQ(record["options"][1], "12345");

  // Nothing left to do: a third call runs nothing and says so.
  const auto third = agglo::test::run_agglo_arguments(rest);
  EXPECT_EQ(third.status, 0);
  EXPECT_NE(third.output.find("2 of 2 runs finished"), std::string::npos) << third.output;
  EXPECT_EQ(third.output.find("running"), std::string::npos) << third.output;
  fs::remove_all(dir);
}
