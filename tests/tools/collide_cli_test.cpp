// `agglo collide` end to end: single impacts, the sweep with its CSV and critical sticking velocity,
// SI input conversion, and exit status 2 with a message naming the option for every bad value.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>

#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <thread>

namespace {

struct ProgramResult {
  int status = -1;
  std::string output;  // stdout and stderr together
};

std::string shell_quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += (c == '\'') ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

ProgramResult run_program(const std::vector<std::string>& args) {
  std::string command = shell_quote(AGGLO_BINARY);
  for (const auto& a : args) command += " " + shell_quote(a);
  command += " 2>&1";
  ProgramResult result;
  FILE* pipe = ::popen(command.c_str(), "r");
  if (pipe == nullptr) return result;
  char buffer[4096];
  std::size_t n = 0;
  while ((n = std::fread(buffer, 1, sizeof buffer, pipe)) > 0) result.output.append(buffer, n);
  const int raw = ::pclose(pipe);
  result.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  return result;
}

ProgramResult run_collide(std::vector<std::string> args) {
  args.insert(args.begin(), "collide");
  return run_program(args);
}

template <class... Args>
ProgramResult run_agglo(const Args&... args) {
  return run_program({std::string(args)...});
}

std::filesystem::path fresh_directory(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / ("agglo_test_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  return dir;
}

nlohmann::json read_json(const std::filesystem::path& p) {
  std::ifstream in(p);
  nlohmann::json j;
  in >> j;
  return j;
}

}  // namespace

TEST(CollideCli, SingleImpactPrintsOutcomeAndWritesRunRecord) {
  const auto dir = fresh_directory("collide_single");
  const auto r = run_agglo("collide", "--speed", "2", "--restitution", "0.5", "--out", dir.string());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("rebound"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("restitution coefficient"), std::string::npos);
  const auto j = read_json(dir / "run.json");
  EXPECT_EQ(j["result"]["outcome"], "rebound");
  EXPECT_GT(j["result"]["restitution"].get<double>(), 0.0);
  EXPECT_LT(j["result"]["restitution"].get<double>(), 0.5);
  EXPECT_TRUE(j["configuration"]["options"].contains("young"));
  EXPECT_TRUE(j.contains("version"));
  std::filesystem::remove_all(dir);
}

TEST(CollideCli, SweepWritesCsvAndCriticalVelocity) {
  const auto dir = fresh_directory("collide_sweep");
  const auto r = run_agglo("collide", "--sweep", "0.2:2:10", "--restitution", "0.5", "--lubrication", "off", "--out", dir.string());
  ASSERT_EQ(r.status, 0) << r.output;
  std::ifstream in(dir / "sweep.csv");
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "speed,outcome,restitution,contact_duration");
  int rows = 0, sticks = 0, rebounds = 0;
  while (std::getline(in, line)) {
    ++rows;
    if (line.find(",stick,") != std::string::npos) ++sticks;
    if (line.find(",rebound,") != std::string::npos) ++rebounds;
  }
  EXPECT_EQ(rows, 10);
  EXPECT_GT(sticks, 0);
  EXPECT_GT(rebounds, 0);
  const auto j = read_json(dir / "run.json");
  const double vc = j["critical_sticking_velocity"].get<double>();
  EXPECT_GT(vc, 0.6);  // tests/dem/collision_test.cpp: ≈ 0.73 for these parameters
  EXPECT_LT(vc, 0.85);
  EXPECT_NE(r.output.find("critical sticking velocity"), std::string::npos);
  std::filesystem::remove_all(dir);
}

TEST(CollideCli, SiInputsGiveTheSameResultAsDimensionless) {
  const auto a = fresh_directory("collide_dimless");
  const auto b = fresh_directory("collide_si");
  const auto r1 = run_agglo("collide", "--speed", "2", "--radius", "0.01", "--density", "100", "--young", "1e6",
                            "--surface-energy", "1", "--out", a.string());
  const auto r2 = run_agglo("collide", "--units", "si", "--speed", "20", "--radius", "1e-5", "--density", "100", "--young",
                            "1e8", "--surface-energy", "0.1", "--out", b.string());
  ASSERT_EQ(r1.status, 0) << r1.output;
  ASSERT_EQ(r2.status, 0) << r2.output;
  EXPECT_NE(r2.output.find("L0 = 1e-3 m"), std::string::npos);
  const auto j1 = read_json(a / "run.json"), j2 = read_json(b / "run.json");
  EXPECT_NEAR(j1["result"]["restitution"].get<double>(), j2["result"]["restitution"].get<double>(), 1e-9);
  EXPECT_NEAR(j2["result"]["contact_duration"].get<double>(), 1e-4 * j1["result"]["contact_duration"].get<double>(), 1e-12);
  std::filesystem::remove_all(a);
  std::filesystem::remove_all(b);
}

TEST(CollideCli, DoubletTargetCanBreak) {
  const auto dir = fresh_directory("collide_doublet");
  const auto r = run_agglo("collide", "--speed", "3", "--target", "doublet", "--restitution", "0.5", "--out", dir.string());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(read_json(dir / "run.json")["result"]["outcome"], "breakage");
  std::filesystem::remove_all(dir);
}

TEST(CollideCli, EveryBadValueExitsWithStatusTwoNamingTheOption) {
  const auto dir = fresh_directory("collide_bad");
  const std::vector<std::pair<std::vector<std::string>, std::string>> cases = {
      {{"--speed", "1", "--radius", "-0.01"}, "--radius"},
      {{"--speed", "1", "--radius", "0"}, "--radius"},
      {{"--speed", "1", "--density", "0"}, "--density"},
      {{"--speed", "1", "--young", "-5"}, "--young"},
      {{"--speed", "1", "--poisson", "0.5"}, "--poisson"},
      {{"--speed", "1", "--poisson", "-0.1"}, "--poisson"},
      {{"--speed", "1", "--surface-energy", "-1"}, "--surface-energy"},
      {{"--speed", "1", "--restitution", "0"}, "--restitution"},
      {{"--speed", "1", "--restitution", "1.5"}, "--restitution"},
      {{"--speed", "1", "--friction", "-0.3"}, "--friction"},
      {{"--speed", "1", "--rolling-angle", "-1"}, "--rolling-angle"},
      {{"--speed", "1", "--lubrication", "maybe"}, "--lubrication"},
      {{"--speed", "1", "--viscosity", "-1"}, "--viscosity"},
      {{"--speed", "-1"}, "--speed"},
      {{"--speed", "0"}, "--speed"},
      {{"--speed", "fast"}, "speed"},
      {{"--sweep", "0.1:1"}, "--sweep"},
      {{"--sweep", "0:1:10"}, "--sweep"},
      {{"--sweep", "1:0.5:10"}, "--sweep"},
      {{"--sweep", "0.1:1:1"}, "--sweep"},
      {{"--sweep", "0.1:1:10x"}, "--sweep"},
      {{"--speed", "1", "--sweep", "0.1:1:10"}, "--speed"},
      {{}, "--speed"},
      {{"--speed", "1", "--impact-parameter", "1"}, "--impact-parameter"},
      {{"--speed", "1", "--impact-parameter", "-0.2"}, "--impact-parameter"},
      {{"--speed", "1", "--target", "triplet"}, "--target"},
      {{"--speed", "1", "--target", "doublet", "--surface-energy", "0"}, "--surface-energy"},
      {{"--speed", "1", "--doublet-axis", "diagonal"}, "--doublet-axis"},
      {{"--speed", "1", "--dt", "0"}, "--dt"},
      {{"--speed", "1", "--dt", "1e-3"}, "--dt"},  // cannot resolve the contact
      {{"--speed", "1", "--young", "1e9"}, "--dt"},  // too stiff for dt_C
      {{"--speed", "1", "--sticking-time", "-1"}, "--sticking-time"},
      {{"--speed", "1", "--tolerance", "0"}, "--tolerance"},
      {{"--speed", "1", "--units", "cgs"}, "--units"},
      {{"--speed", "1", "--no-such-option", "1"}, "no-such-option"},
      {{"--speed", "1", "--config", "/nonexistent/collide.ini"}, "--config"},
  };
  for (const auto& [args, option] : cases) {
    std::vector<std::string> full = args;
    full.push_back("--out");
    full.push_back(dir.string());
    const auto r = run_collide(full);
    std::string joined;
    for (const auto& a : args) joined += a + " ";
    EXPECT_EQ(r.status, 2) << joined << "\n" << r.output;
    EXPECT_NE(r.output.find(option), std::string::npos) << joined << " -> " << r.output;
  }
  // --out naming an existing file.
  const auto file = fresh_directory("collide_out_is_a_file");
  { std::ofstream(file.string()) << "x"; }
  const auto r = run_collide({"--speed", "1", "--out", file.string()});
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("--out"), std::string::npos) << r.output;
  std::filesystem::remove(file);
  std::filesystem::remove_all(dir);
}

// Runs collide killed after `seconds` (status -1 then): the probes below ran for many minutes.
ProgramResult run_collide_bounded(int seconds, std::vector<std::string> args) {
  std::string command = "timeout -s KILL " + std::to_string(seconds) + " " + shell_quote(AGGLO_BINARY) + " collide";
  for (const auto& a : args) command += " " + shell_quote(a);
  command += " 2>&1";
  ProgramResult result;
  FILE* pipe = ::popen(command.c_str(), "r");
  if (pipe == nullptr) return result;
  char buffer[4096];
  std::size_t n = 0;
  while ((n = std::fread(buffer, 1, sizeof buffer, pipe)) > 0) result.output.append(buffer, n);
  const int raw = ::pclose(pipe);
  result.status = WIFEXITED(raw) && WEXITSTATUS(raw) != 137 ? WEXITSTATUS(raw) : -1;
  return result;
}

TEST(CollideCli, RunsThatWouldTakeTooManyStepsAreRefusedNamingTheOption) {
  const auto dir = fresh_directory("collide_steps");
  // The approach through the interaction range at 1e-9 U0 takes 1e11 steps; a contact time of
  // 1e102 T0 (E = 1e-308) and a step of 1e-308 T0 are no better.
  const std::vector<std::pair<std::vector<std::string>, std::string>> cases = {
      {{"--speed", "1e-9"}, "--speed = 1e-09 is not allowed"},
      {{"--sweep", "1e-9:1:3"}, "--sweep = 1e-9:1:3 is not allowed"},
      {{"--speed", "1", "--young", "1e-308"}, "--young = 1e-308 is not allowed"},
      {{"--speed", "1", "--dt", "1e-308"}, "--dt = 1e-308 is not allowed"},
      {{"--speed", "1", "--young", "1e308"}, "--young = 1e+308 is not allowed"},  // was "--dt ... needs dt <= 0"
      {{"--speed", "1e308"}, "--speed = 1e+308 is not allowed"},
  };
  for (auto [args, expected] : cases) {
    args.insert(args.end(), {"--out", dir.string()});
    const auto r = run_collide_bounded(30, args);
    EXPECT_EQ(r.status, 2) << args[0] << " " << args[1] << ": " << r.output;
    EXPECT_NE(r.output.find(expected), std::string::npos) << r.output;
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "run.json"));
  std::filesystem::remove_all(dir);
}

TEST(CollideCli, UnresolvedContactsAreRefused) {
  const auto dir = fresh_directory("collide_unresolved");
  // At 1000 U0 the contact lasts 6 steps of dt_C and the overlap reaches 1.8 r_p; e came out 0.857
  // for e0 = 0.3. The start-up estimate (Hertz, 50 steps) does not see it; the contact itself does.
  auto r = run_collide({"--speed", "1000", "--out", dir.string()});
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("not resolved: the contact lasted 6 steps"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("the overlap reached 1.8"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "run.json"));
  // A sweep is refused for its worst point.
  r = run_collide({"--sweep", "0.5:20:2", "--out", dir.string()});
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("speed 20 U0 is not resolved"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "sweep.csv"));
  // At 10 U0 the overlap is 0.21 r_p: beyond the default 0.1, within an explicit 0.3.
  r = run_collide({"--speed", "10", "--out", dir.string()});
  EXPECT_EQ(r.status, 2) << r.output;
  r = run_collide({"--speed", "10", "--max-overlap", "0.3", "--out", dir.string()});
  ASSERT_EQ(r.status, 0) << r.output;
  const auto j = read_json(dir / "run.json");
  EXPECT_GT(j["result"]["max_overlap"].get<double>(), 0.1 * 0.01);
  EXPECT_LT(j["result"]["max_overlap"].get<double>(), 0.3 * 0.01);
  EXPECT_FALSE(j["interrupted"].get<bool>());
  std::filesystem::remove_all(dir);
}

TEST(CollideCli, SigtermEndsASweepWithWhatIsDone) {
  const auto dir = fresh_directory("collide_sigterm");
  std::vector<std::string> args{AGGLO_BINARY, "collide", "--sweep", "0.05:2:100000", "--out", dir.string()};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 2, "/dev/null", O_WRONLY, 0);
  ASSERT_EQ(posix_spawn(&pid, AGGLO_BINARY, &actions, nullptr, argv.data(), environ), 0);
  posix_spawn_file_actions_destroy(&actions);
  // Wait until it catches SIGTERM (bit 14 of SigCgt in /proc/PID/status), i.e. it is sweeping.
  auto catches_sigterm = [&] {
    std::ifstream status("/proc/" + std::to_string(pid) + "/status");
    std::string line;
    while (std::getline(status, line))
      if (line.rfind("SigCgt:", 0) == 0) return (std::stoull(line.substr(7), nullptr, 16) >> (SIGTERM - 1)) & 1ULL;
    return 0ULL;
  };
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (!catches_sigterm() && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  ASSERT_EQ(::kill(pid, SIGTERM), 0);
  int raw = 0;
  ASSERT_EQ(::waitpid(pid, &raw, 0), pid);
  ASSERT_TRUE(WIFEXITED(raw)) << "killed by the signal instead of stopping";
  EXPECT_EQ(WEXITSTATUS(raw), 130);
  const auto j = read_json(dir / "run.json");
  EXPECT_TRUE(j["interrupted"].get<bool>());
  EXPECT_LT(j["sweep"].size(), 100000u);
  EXPECT_TRUE(j["critical_sticking_velocity"].is_null());
  std::filesystem::remove_all(dir);
}

TEST(CollideCli, HelpListsOptionsWithUnits) {
  const auto r = run_agglo("collide", "--help");
  ASSERT_EQ(r.status, 0);
  for (const char* option : {"--radius", "--density", "--young", "--poisson", "--surface-energy", "--restitution", "--speed",
                             "--sweep", "--impact-parameter", "--lubrication", "--units", "--out", "J/m^2", "m/s"})
    EXPECT_NE(r.output.find(option), std::string::npos) << option;
}
