// Taylor-Green vortex at Re = 1600 on 64³ against the 512³ spectral reference of the International
// Workshop on High-Order CFD Methods (validation/reference/tgv_re1600_spectral_512.gdiag, see the
// README there): kinetic energy E(t) and dissipation rate ε = −dE/dt (ours: 2ν Σ k² E(k)).
//
// Tolerances and why:
//  * t ≤ 2: the spectrum has not reached the 64³ cut-off (k = 21); the run is resolved and differs
//    from the reference only by AB2's O(Δt²) error (measured at Δt = 0.01: 4.8e-7 in E, shrinking
//    4× at Δt = 0.005; 1.3e-5 in ε). Bounds: E 2e-6, ε 1e-4.
//  * 2 < t ≤ 6: the cascade reaches the cut-off; the error is spatial (unchanged when Δt is halved)
//    and grows the way truncation error of an under-resolved spectral run does: ε first low
//    (energy missing beyond k_max), then high. Measured: E 0.23 %, ε 5.5 %. Bounds: 0.5 %, 8 %.
//  * the dissipation peak (reference 0.0128575 at t = 8.97): 64³ has k_max η ≈ 0.25 there, and an
//    under-resolved spectral run overshoots it by a few per cent (measured +4 % near t = 9).
//    Bounds: peak within 8 %, peak time within 0.5.
// The 128³ comparison (long run) is in validation/cases/flow-taylor-green-re1600.ini.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "flow/initial_conditions.hpp"
#include "flow/navier_stokes.hpp"
#include "flow_test_util.hpp"

namespace agglo::flow {
namespace {

struct Reference {
  std::vector<double> t, energy, dissipation;
};

Reference read_reference() {
  Reference r;
  std::ifstream in(std::string(AGGLO_SOURCE_DIR) + "/validation/reference/tgv_re1600_spectral_512.gdiag");
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream s(line);
    double t, e, d, z;
    if (s >> t >> e >> d >> z) {
      r.t.push_back(t);
      r.energy.push_back(e);
      r.dissipation.push_back(d);
    }
  }
  return r;
}

TEST(TaylorGreen, Re1600On64CubedFollowsTheSpectralReference) {
  const Reference ref = read_reference();
  ASSERT_EQ(ref.t.size(), 2000u) << "reference file missing or truncated";
  const double dt = 0.01;
  NavierStokesSolver solver(test::small_grid(64), {1.0 / 1600.0, dt});
  set_taylor_green(solver, 1.0);
  double e_resolved = 0.0, d_resolved = 0.0, e_mid = 0.0, d_mid = 0.0;
  double peak = 0.0, peak_time = 0.0;
  while (solver.time() < 10.0 - 1e-9) {
    solver.advance(10);  // compare every 0.1
    const double t = solver.time();
    const auto index = static_cast<std::size_t>(std::lround(t / 0.01));
    ASSERT_NEAR(ref.t[index], t, 1e-9);
    const double eps = solver.dissipation();
    const double e_err = std::abs(solver.energy() / ref.energy[index] - 1.0);
    const double d_err = std::abs(eps / ref.dissipation[index] - 1.0);
    if (t <= 2.0 + 1e-9) {
      e_resolved = std::max(e_resolved, e_err);
      d_resolved = std::max(d_resolved, d_err);
    } else if (t <= 6.0 + 1e-9) {
      e_mid = std::max(e_mid, e_err);
      d_mid = std::max(d_mid, d_err);
    }
    if (eps > peak) {
      peak = eps;
      peak_time = t;
    }
  }
  RecordProperty("max_rel_error_E_t_le_2", std::to_string(e_resolved));
  RecordProperty("max_rel_error_eps_t_le_2", std::to_string(d_resolved));
  RecordProperty("max_rel_error_E_2_6", std::to_string(e_mid));
  RecordProperty("max_rel_error_eps_2_6", std::to_string(d_mid));
  RecordProperty("peak_eps", std::to_string(peak));
  RecordProperty("peak_time", std::to_string(peak_time));
  EXPECT_LT(e_resolved, 2e-6);
  EXPECT_LT(d_resolved, 1e-4);
  EXPECT_LT(e_mid, 5e-3);
  EXPECT_LT(d_mid, 0.08);
  EXPECT_NEAR(peak, 0.0128575, 0.08 * 0.0128575);
  EXPECT_NEAR(peak_time, 8.97, 0.5);
}

}  // namespace
}  // namespace agglo::flow
