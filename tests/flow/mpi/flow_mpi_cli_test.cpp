// `mpirun -np P agglo flow` as a user runs it (label mpi; the program is started through
// AGGLO_MPIEXEC with --oversubscribe, so 3 ranks run on a 2-core machine):
//  * bad rank counts are refused with exit status 2, a message naming the allowed counts, and no
//    output folder left behind; dnsdem on 2 ranks is refused likewise;
//  * one rank under mpirun is the serial program, bit for bit;
//  * a checkpoint written on 2 ranks restarts on 3 ranks and on 1 and continues to the state of an
//    uninterrupted serial run, to round-off (the file format does not depend on the rank count).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "../../tools/run_program.hpp"
#include "flow/field_io.hpp"

namespace agglo::test {
namespace {

namespace fs = std::filesystem;

ProgramResult run_on_ranks(int ranks, const std::vector<std::string>& args) {
  // mpirun refuses root unless told; CI runs as root.
  ::setenv("OMPI_ALLOW_RUN_AS_ROOT", "1", 1);
  ::setenv("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1", 1);
  ::setenv("OMPI_MCA_mpi_yield_when_idle", "1", 1);  // waiting ranks yield the core (3 ranks on 2 cores)
  std::vector<std::string> all{"--oversubscribe", "-np", std::to_string(ranks), AGGLO_BINARY};
  all.insert(all.end(), args.begin(), args.end());
  std::string command = shell_quote(AGGLO_MPIEXEC);
  for (const auto& a : all) command += ' ' + shell_quote(a);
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

// A short forced run on 24³ (3 ranks divide it), deterministic FFTW plans.
std::vector<std::string> forced_run(const fs::path& out, double t_end) {
  return {"flow", "--grid", "24", "--viscosity", "0.01", "--dt", "0.01", "--t-end", std::to_string(t_end),
          "--flow-seed", "5", "--fftw-planner", "estimate", "--stats-interval", "0.05", "--out", out.string()};
}

double relative_difference(const flow::FlowState& a, const flow::FlowState& b) {
  double diff = 0.0, scale = 0.0;
  for (int c = 0; c < 3; ++c)
    for (std::size_t m = 0; m < b.velocity_hat[c].size(); ++m) {
      diff = std::max(diff, std::abs(a.velocity_hat[c][m] - b.velocity_hat[c][m]));
      scale = std::max(scale, std::abs(b.velocity_hat[c][m]));
    }
  return diff / scale;
}

TEST(FlowMpiCli, BadRankCountsAreRefused) {
  const fs::path dir = fresh_directory("mpi_bad_ranks");
  const auto indivisible = run_on_ranks(3, {"flow", "--grid", "16", "--t-end", "0.01", "--out", (dir / "a").string()});
  EXPECT_EQ(indivisible.status, 2) << indivisible.output;
  EXPECT_NE(indivisible.output.find("3 MPI ranks are not allowed for the grid N = 16"), std::string::npos)
      << indivisible.output;
  EXPECT_NE(indivisible.output.find("(1, 2, 4, 8, 16)"), std::string::npos) << indivisible.output;
  EXPECT_FALSE(fs::exists(dir / "a"));
  const auto too_many = run_on_ranks(9, {"flow", "--grid", "8", "--t-end", "0.01", "--out", (dir / "b").string()});
  EXPECT_EQ(too_many.status, 2) << too_many.output;
  EXPECT_NE(too_many.output.find("more ranks than grid planes"), std::string::npos) << too_many.output;
  EXPECT_FALSE(fs::exists(dir / "b"));
  const auto dnsdem = run_on_ranks(2, {"dnsdem", "--out", (dir / "c").string()});
  EXPECT_EQ(dnsdem.status, 2) << dnsdem.output;
  EXPECT_NE(dnsdem.output.find("dnsdem on more than one rank is not supported yet"), std::string::npos)
      << dnsdem.output;
  EXPECT_FALSE(fs::exists(dir / "c"));
  fs::remove_all(dir);
}

TEST(FlowMpiCli, OneRankIsTheSerialProgram) {
  const fs::path dir = fresh_directory("mpi_one_rank");
  const auto serial = run_agglo_arguments(forced_run(dir / "serial", 0.1));
  ASSERT_EQ(serial.status, 0) << serial.output;
  const auto one = run_on_ranks(1, forced_run(dir / "one", 0.1));
  ASSERT_EQ(one.status, 0) << one.output;
  EXPECT_EQ(read_text(dir / "one" / "flow_stats_extended.csv"), read_text(dir / "serial" / "flow_stats_extended.csv"));
  EXPECT_EQ(read_text(dir / "one" / "spectrum.csv"), read_text(dir / "serial" / "spectrum.csv"));
  EXPECT_EQ(relative_difference(flow::read_flow_state(dir / "one" / "field.h5"),
                                flow::read_flow_state(dir / "serial" / "field.h5")),
            0.0);
  fs::remove_all(dir);
}

TEST(FlowMpiCli, CheckpointOfTwoRanksRestartsOnThreeAndOnOne) {
  const fs::path dir = fresh_directory("mpi_restart");
  const auto whole = run_agglo_arguments(forced_run(dir / "whole", 0.2));
  ASSERT_EQ(whole.status, 0) << whole.output;
  const auto first = run_on_ranks(2, forced_run(dir / "two", 0.1));
  ASSERT_EQ(first.status, 0) << first.output;
  // Only rank 0 wrote: the run folder holds the serial run's files and nothing else.
  for (const char* entry : {"run.json", "log.txt", "flow_stats.csv", "summary.json", "field.h5", "checkpoint"})
    EXPECT_TRUE(fs::exists(dir / "two" / entry)) << entry;
  const fs::path checkpoint = dir / "two" / "checkpoint" / "flow.h5";
  ASSERT_TRUE(fs::exists(checkpoint));
  for (const auto& [ranks, name] : {std::pair{3, "three"}, std::pair{1, "one"}}) {
    fs::copy(dir / "two", dir / name, fs::copy_options::recursive);
    const std::vector<std::string> args{"flow", "--restart", (dir / name / "checkpoint" / "flow.h5").string(),
                                        "--t-end", "0.2", "--out", (dir / name).string()};
    const auto second = ranks == 1 ? run_agglo_arguments(args) : run_on_ranks(ranks, args);
    ASSERT_EQ(second.status, 0) << second.output;
    const flow::FlowState continued = flow::read_flow_state(dir / name / "field.h5");
    const flow::FlowState reference = flow::read_flow_state(dir / "whole" / "field.h5");
    EXPECT_EQ(continued.step, reference.step) << name;
    EXPECT_LE(relative_difference(continued, reference), 1e-11) << "restarted on " << name << " rank(s)";
    EXPECT_NEAR(continued.forcing_work, reference.forcing_work, 1e-12 * std::abs(reference.forcing_work)) << name;
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace agglo::test
