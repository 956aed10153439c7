// The pieces of the Slurm job-array script (tools/slurm_script.hpp): Slurm's time-limit forms
// (sbatch(1), --time) against hand-computed seconds, and shell quoting checked by the shell itself.
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <stdexcept>

#include "tools/slurm_script.hpp"

using agglo::tools::shell_quoted;
using agglo::tools::slurm_time_seconds;

TEST(SlurmScript, TimeLimitsInEverySlurmForm) {
  EXPECT_EQ(slurm_time_seconds("90"), 90 * 60);                       // minutes
  EXPECT_EQ(slurm_time_seconds("30:15"), 30 * 60 + 15);               // minutes:seconds
  EXPECT_EQ(slurm_time_seconds("2:00:00"), 7200);                     // hours:minutes:seconds
  EXPECT_EQ(slurm_time_seconds("36:00:00"), 36 * 3600);               // hours past a day
  EXPECT_EQ(slurm_time_seconds("1-12"), 36 * 3600);                   // days-hours
  EXPECT_EQ(slurm_time_seconds("2-03:04"), 2 * 86400 + 3 * 3600 + 4 * 60);
  EXPECT_EQ(slurm_time_seconds("0-00:00:30"), 30);
  for (const char* bad : {"", "0", "0:00", "1:60", "1:00:60", "1-24", "x", "1h", "-5", "1-2-3", "1234567"})
    EXPECT_THROW(slurm_time_seconds(bad), std::invalid_argument) << bad;
}

TEST(SlurmScript, QuotedWordsReachTheShellUnchanged) {
  for (const std::string value : {"plain", "two words", "it's", "$HOME `id` \"q\" \\ ;|&", "'"}) {
    const std::string command = "printf %s " + shell_quoted(value);
    FILE* pipe = ::popen(command.c_str(), "r");
    ASSERT_NE(pipe, nullptr);
    std::string out;
    std::array<char, 256> buffer{};
    for (std::size_t n; (n = std::fread(buffer.data(), 1, buffer.size(), pipe)) > 0;) out.append(buffer.data(), n);
    ::pclose(pipe);
    EXPECT_EQ(out, value);
  }
}
