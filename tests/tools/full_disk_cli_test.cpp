// Nothing lost, nothing silent on a full disk: `agglo flow` and `agglo dnsdem` with every file
// limited in size (RLIMIT_FSIZE, a write past it fails like one to a full disk) exit 1 with a
// message naming the file and the cause, record it in log.txt, leave no damaged checkpoint and no
// temporary file, and do not crash at exit.
#include <gtest/gtest.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <string>

#include "run_program.hpp"

using agglo::test::fresh_directory;
using agglo::test::read_text;
using agglo::test::run_agglo_with_file_size_limit;

namespace {

void expect_no_temporary_files(const std::filesystem::path& dir) {
  for (const auto& e : std::filesystem::recursive_directory_iterator(dir))
    EXPECT_EQ(e.path().filename().string().find(".tmp."), std::string::npos) << "left behind: " << e.path();
}

TEST(FullDisk, FlowNamesTheFileAndTheCauseAndKeepsNoDamagedCheckpoint) {
  const auto out = fresh_directory("full_flow");
  // Its statistics files fit in 100 KB, its 16^3 checkpoint (~230 KB) does not.
  const auto r = run_agglo_with_file_size_limit(
      100 * 1024, {"flow", "--grid", "16", "--t-end", "0.05", "--fftw-planner", "estimate", "--out", out.string()});
  EXPECT_EQ(r.status, 1) << r.output;
  const std::string checkpoint = (out / "checkpoint" / "flow.h5").string();
  EXPECT_NE(r.output.find("cannot write " + checkpoint), std::string::npos) << r.output;
  EXPECT_NE(r.output.find(std::strerror(EFBIG)), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(checkpoint)) << "a checkpoint was left behind";
  expect_no_temporary_files(out);
  const std::string log = read_text(out / "log.txt");
  EXPECT_NE(log.find("FAILED: cannot write " + checkpoint), std::string::npos) << log;
  std::filesystem::remove_all(out);
}

TEST(FullDisk, DnsdemExitsWithTheFileAndTheCauseInsteadOfCrashing) {
  const auto out = fresh_directory("full_dnsdem");
  const auto r = run_agglo_with_file_size_limit(
      150 * 1024, {"dnsdem", "--out", out.string(), "--grid", "16", "--viscosity", "0.01", "--spin-up", "0.5",
                   "--particles", "200", "--radius", "0.03", "--young", "1e8", "--max-impact-speed", "0.5",
                   "--t-end", "0.05", "--quiet"});
  EXPECT_EQ(r.status, 1) << "(139: the segmentation fault at exit)\n" << r.output;
  const std::string checkpoint = (out / "checkpoint" / "checkpoint_0.h5").string();
  EXPECT_NE(r.output.find("cannot write " + checkpoint), std::string::npos) << r.output;
  EXPECT_NE(r.output.find(std::strerror(EFBIG)), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(checkpoint));
  EXPECT_FALSE(std::filesystem::exists(out / "checkpoint" / "latest"));
  expect_no_temporary_files(out);
  const std::string log = read_text(out / "log.txt");
  EXPECT_NE(log.find("FAILED: cannot write " + checkpoint + ": " + std::strerror(EFBIG)), std::string::npos) << log;
  std::filesystem::remove_all(out);
}

}  // namespace
