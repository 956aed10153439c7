#include "tools/initial_distribution.hpp"

#include <cmath>
#include <fstream>
#include <istream>

#include "model/csv.hpp"
#include "tools/cli.hpp"

namespace agglo::tools {

std::vector<double> read_initial_distribution(std::istream& in, const std::string& name, std::size_t max_size,
                                              double number_density_factor) {
  const std::string file = "--initial = " + name;
  std::string line;
  std::getline(in, line);
  model::strip_byte_order_mark(line);
  if (model::split_csv_line(line) != std::vector<std::string>{"A", "n"})
    throw UsageError(file + ": the first line must be the header A,n");
  std::vector<double> n(max_size + 1, 0.0);
  std::vector<bool> seen(max_size + 1, false);
  for (std::size_t row = 2; std::getline(in, line); ++row) {
    const std::string where = file + ", line " + std::to_string(row) + ": ";
    const auto cells = model::split_csv_line(line);
    if (cells.size() == 1 && cells[0].empty()) continue;
    const auto a = cells.size() == 2 ? model::parse_number(cells[0]) : std::nullopt;
    const auto value = cells.size() == 2 ? model::parse_number(cells[1]) : std::nullopt;
    if (!a || !value) throw UsageError(where + "expected exactly 'A,n' (two decimal numbers)");
    if (*a < 1 || *a != std::floor(*a) || *a > static_cast<double>(max_size))
      throw UsageError(where + "size A = " + cells[0] + " must be a whole number in [1, --max-size = " +
                       std::to_string(max_size) + "]");
    if (!(*value >= 0.0)) throw UsageError(where + "n = " + cells[1] + " must be >= 0");
    const auto size = static_cast<std::size_t>(*a);
    if (seen[size]) throw UsageError(where + "size A = " + cells[0] + " appears twice");
    seen[size] = true;
    n[size] = *value * number_density_factor;
    if (!std::isfinite(n[size]))
      throw UsageError(where + "n = " + cells[1] + " leaves the double range in the unit conversion");
  }
  if (in.bad()) throw UsageError(file + ": read error");
  // The moments M0, M1, M2 (sums of A^k n) must be finite for the population balance.
  double m0 = 0, m1 = 0, m2 = 0;
  for (std::size_t k = 1; k <= max_size; ++k) {
    const double a = static_cast<double>(k);
    m0 += n[k];
    m1 += a * n[k];
    m2 += a * a * n[k];
  }
  if (!(m1 > 0.0)) throw UsageError(file + ": the distribution is empty");
  if (!std::isfinite(m2))
    throw UsageError(file + ": the moments of the distribution (M0 = " + std::to_string(m0) +
                     ", M2 = sum A^2 n) leave the double range; give number densities of a real suspension");
  // Sizes up to the largest one listed (the solver lengthens the state as larger sizes fill).
  std::size_t last = 1;
  for (std::size_t k = 1; k <= max_size; ++k)
    if (n[k] > 0.0) last = k;
  n.resize(std::max<std::size_t>(last + 1, 2));
  return n;
}

std::vector<double> read_initial_distribution_file(const std::string& path, std::size_t max_size,
                                                   double number_density_factor) {
  std::ifstream in(require_input_file("initial", path));
  if (!in) throw UsageError("--initial = " + path + ": cannot be read");
  return read_initial_distribution(in, path, max_size, number_density_factor);
}

}  // namespace agglo::tools
