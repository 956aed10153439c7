// libFuzzer target: the `agglo predict --initial` reader (tools/initial_distribution.hpp) on
// arbitrary bytes. Bad input must end in UsageError; an accepted distribution must be finite,
// non-negative, not empty, and end at its largest occupied size within --max-size (anything else is
// a finding, as are crashes and undefined behaviour).
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <sstream>
#include <string>

#include "tools/cli.hpp"
#include "tools/initial_distribution.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::istringstream in(std::string(reinterpret_cast<const char*>(data), size));
  try {
    const auto n = agglo::tools::read_initial_distribution(in, "fuzz.csv", 64, 1.0);
    double total = 0.0;
    for (double x : n) {
      if (!(x >= 0.0) || !std::isfinite(x)) __builtin_trap();
      total += x;
    }
    if (n.size() < 2 || n.size() > 65 || n[0] != 0.0 || !(total > 0.0)) __builtin_trap();
    if (n.size() > 2 && !(n.back() > 0.0)) __builtin_trap();
  } catch (const agglo::tools::UsageError&) {
  }
  return 0;
}
