#include "validation/checks/taylor_green_checks.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "flow/initial_conditions.hpp"
#include "flow/navier_stokes.hpp"

namespace agglo::validation {

void check_taylor_green(CheckTable& table, const std::filesystem::path& reference_file, bool full) {
  const char* group = "dns";
  const std::string source = "Taylor-Green Re = 1600, 512^3 spectral reference (" + reference_file.filename().string() + ")";
  std::ifstream in(reference_file);
  if (!in) {
    table.not_run(group, "Taylor-Green vortex E(t), epsilon(t)", "reference file " + reference_file.string() + " not found", source);
    return;
  }
  std::vector<double> rt, re, rd;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ss(line);
    double t, e, d;
    if (ss >> t >> e >> d) {
      rt.push_back(t);
      re.push_back(e);
      rd.push_back(d);
    }
  }
  auto interp = [&](const std::vector<double>& y, double t) {
    const auto it = std::lower_bound(rt.begin(), rt.end(), t);
    if (it == rt.begin()) return y.front();
    if (it == rt.end()) return y.back();
    const std::size_t i = static_cast<std::size_t>(it - rt.begin());
    const double w = (t - rt[i - 1]) / (rt[i] - rt[i - 1]);
    return y[i - 1] + w * (y[i] - y[i - 1]);
  };
  // The resolved phase only: quick 32^3 to t = 2, full 128^3 to t = 5. Later the 128^3 grid
  // under-resolves the cascade (k_max eta ~ 0.5 near the peak at t = 9: E -4 %, epsilon +8 %,
  // validation/cases/flow-taylor-green-re1600.ini), which is resolution, not an error of the solver.
  const int n = full ? 128 : 32;
  const double t_end = full ? 5.0 : 2.0;
  flow::GridOptions grid;
  grid.n = n;
  flow::SolverParameters sp;
  sp.viscosity = 1.0 / 1600.0;
  sp.dt = 0.01;
  flow::ForcingParameters forcing;
  forcing.scheme = flow::ForcingScheme::none;
  flow::NavierStokesSolver solver(grid, sp, forcing);
  flow::set_taylor_green(solver, 1.0);
  double max_e = 0.0, max_d = 0.0;
  const int steps = static_cast<int>(std::lround(t_end / sp.dt));
  for (int s = 0; s <= steps; ++s) {
    if (s % 10 == 0) {
      const double t = solver.time();
      max_e = std::max(max_e, std::abs(solver.energy() - interp(re, t)) / interp(re, t));
      max_d = std::max(max_d, std::abs(solver.dissipation() - interp(rd, t)) / interp(rd, t));
    }
    if (s < steps) solver.step();
  }
  const std::string at = std::to_string(n) + "^3, t <= " + (full ? std::string("5") : std::string("2"));
  table.add_upper_bound(group, "Taylor-Green max relative error of E(t), " + at, max_e, full ? 1e-3 : 2e-3, source);
  table.add_upper_bound(group, "Taylor-Green max relative error of epsilon(t), " + at, max_d, 0.02,
                        source + "; epsilon = 2 nu sum k^2 E(k) against -dE/dt");
}

}  // namespace agglo::validation
