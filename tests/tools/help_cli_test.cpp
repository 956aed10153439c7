// `--help` of every command: starts with the usage line, no runs of blank lines, and defaults
// printed the way they were written (1e-06, not 9.9999999999999995e-07).
#include <gtest/gtest.h>

#include <regex>

#include "run_program.hpp"

TEST(HelpCli, EveryCommandPrintsTidyHelp) {
  for (const char* command : {"predict", "flow", "collide", "dnsdem", "calibrate", "validate"}) {
    const auto r = agglo::test::run_agglo(command, "--help");
    ASSERT_EQ(r.status, 0) << command << ": " << r.output;
    EXPECT_EQ(r.output.rfind("Usage: agglo ", 0), 0u) << command << " opens with: " << r.output.substr(0, 40);
    EXPECT_EQ(r.output.find("\n\n\n"), std::string::npos) << command << ": two blank lines in a row";
    EXPECT_NE(r.output.back(), ' ') << command;
    // A default with 12 or more significant digits is binary round-off printed in full.
    const std::regex long_default(R"(\(=-?[0-9]*\.?[0-9]{12,})");
    EXPECT_FALSE(std::regex_search(r.output, long_default)) << command << ":\n" << r.output;
  }
  const auto predict = agglo::test::run_agglo("predict", "--help");
  EXPECT_NE(predict.output.find("--rtol arg (=1e-06)"), std::string::npos) << predict.output;
  // The description column stays aligned after the shorter default.
  const std::regex aligned(R"(--rtol arg \(=1e-06\) +relative tolerance)");
  EXPECT_TRUE(std::regex_search(predict.output, aligned)) << predict.output;
}
