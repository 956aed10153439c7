#pragma once
// The initial size distribution of `agglo predict --initial FILE`: a CSV with the header A,n and one
// row per size A (a whole number in [1, max_size], each at most once) with its number density
// n >= 0 (finite). Blank lines are skipped; every other problem throws UsageError naming the file
// and the line.
#include <cstddef>
#include <iosfwd>
#include <string>
#include <vector>

namespace agglo::tools {

// n[A] for A = 0 ... the largest size with n > 0 (at most max_size; n[0] = 0, at least n[0], n[1]),
// each value multiplied by number_density_factor; the solver lengthens the state as larger sizes
// fill. `name` is the file name for the messages.
std::vector<double> read_initial_distribution(std::istream& in, const std::string& name, std::size_t max_size,
                                              double number_density_factor);

// The same from the file `path` (a regular file of at most kMaxInputFileBytes, tools/cli.hpp).
std::vector<double> read_initial_distribution_file(const std::string& path, std::size_t max_size,
                                                   double number_density_factor);

}  // namespace agglo::tools
