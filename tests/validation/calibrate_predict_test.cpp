// The calibrate -> predict cross-check (validation/checks/prediction_checks.hpp) on a run folder
// whose counts are the exact constant-kernel Smoluchowski solution without breakage
// (Smoluchowski 1916): n_k(t) = n0 tau^(k-1) / (1 + tau)^(k+1), tau = K n0 t / 2, computed here
// from the formula. The cross-check's prediction, errors and verdicts are checked against it.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "validation/checks/prediction_checks.hpp"

namespace agglo::validation {
namespace {

constexpr double kVolume = 248.0, kParticles = 20000.0;

// N(k) = V n_k of the exact solution with kernel K at time t.
double exact_number(long k, double t, double scale) {
  const double n0 = kParticles / kVolume, tau = scale * n0 * t / 2.0;
  return kVolume * n0 * std::pow(tau, static_cast<double>(k - 1)) / std::pow(1.0 + tau, static_cast<double>(k + 1));
}

// A run folder (as model/run_folder.hpp reads it) at the paper's flow and particles whose
// agglomerates.csv follows the exact solution with kernel K and whose counts.csv has no breakage.
model::RunFolder exact_run(double scale, double t_end) {
  model::RunFolder run;
  run.path = "runs/exact-constant-kernel";
  auto& info = run.info;
  info.viscosity = 0.001;
  info.dissipation = 0.0105;
  info.u_rms = 0.28;
  info.radius = 0.01;
  info.density = 80.9;
  info.surface_energy = 0.41;
  info.particle_count = kParticles;
  info.volume = kVolume;
  info.stokes = 5.8;
  info.adhesion = 6.4;
  run.agglomerates.emplace();
  for (int i = 0; i <= static_cast<int>(t_end * 2); ++i) {
    const double t = 0.5 * i;
    for (long k = 1; k <= 400; ++k) run.agglomerates->push_back({t, k, exact_number(k, t, scale)});
    run.counts.push_back({t, 0, 0, 0, 0, 0, 0});
  }
  return run;
}

// A calibration whose run list holds the exact run (so the run is "in its fit").
model::Calibration calibration_listing_the_run() {
  const nlohmann::json j = {{"format", "agglo-calibration"},
                            {"format_version", 1},
                            {"runs", {"elsewhere/exact-constant-kernel"}},
                            {"measurements", {{"runs", {{{"stokes", 5.8}, {"adhesion", 6.4}}}}}}};
  return model::Calibration::from_json(j, "test calibration");
}

CrossCheckOptions constant_kernel(double scale) {
  CrossCheckOptions o;
  o.kernel = "constant";
  o.kernel_scale = scale;
  o.breakage = "none";
  o.sticking_probability = 1.0;
  return o;
}

// Row columns: run, role, calibration, t, quantity, DNS-DEM, prediction, relative, in sigma, sigma_cal.
const nlohmann::json* row(const CrossCheckOutput& out, double t, const std::string& quantity) {
  for (const auto& r : out.table["rows"])
    if (std::abs(r[3].get<double>() - t) < 1e-9 && r[4] == quantity) return &r;
  return nullptr;
}

TEST(CalibratePredict, MatchesTheExactConstantKernelSolution) {
  const double scale = 2e-3;  // tau(40) = 3.2: N(1) falls 18-fold
  CheckTable table;
  const auto out = check_calibrate_predict(table, {exact_run(scale, 40.0)}, calibration_listing_the_run(), constant_kernel(scale));
  for (double t : {10.0, 20.0, 30.0, 40.0}) {
    for (long k = 1; k <= 3; ++k) {
      const auto* r = row(out, t, "N(" + std::to_string(k) + ")");
      ASSERT_NE(r, nullptr) << t << " " << k;
      EXPECT_NEAR((*r)[5].get<double>(), exact_number(k, t, scale), 1e-9 * kParticles);
      EXPECT_NEAR((*r)[6].get<double>(), exact_number(k, t, scale), 1e-5 * exact_number(k, t, scale)) << "t = " << t << ", k = " << k;
      EXPECT_LT(std::abs((*r)[7].get<double>()), 1e-5);
    }
    const auto* nb = row(out, t, "N_B");
    ASSERT_NE(nb, nullptr);
    EXPECT_EQ((*nb)[6].get<double>(), 0.0);
  }
  EXPECT_NE(out.table["rows"][0][1].get<std::string>().find("calibration check"), std::string::npos);
  ASSERT_EQ(table.checks().size(), 4u);  // N(1), N(2), N(3), N_B at t = 40
  EXPECT_EQ(table.failures(), 0u);
  ASSERT_EQ(out.figure_data.size(), 1u);
  EXPECT_TRUE(out.figure_data[0]["in_fit"].get<bool>());
}

TEST(CalibratePredict, AWrongPredictionFailsWithTheExactError) {
  // The run follows K, the prediction uses 1.2 K: the table's errors are the exact solutions'
  // difference, and the checks fail (the difference is far beyond 3 sqrt(N)).
  const double scale = 2e-3;
  CheckTable table;
  const auto out =
      check_calibrate_predict(table, {exact_run(scale, 40.0)}, calibration_listing_the_run(), constant_kernel(1.2 * scale));
  for (double t : {10.0, 40.0}) {
    const double dns = exact_number(1, t, scale), model = exact_number(1, t, 1.2 * scale);
    const auto* r = row(out, t, "N(1)");
    ASSERT_NE(r, nullptr);
    EXPECT_NEAR((*r)[7].get<double>(), (model - dns) / dns, 1e-5);
    EXPECT_NEAR((*r)[8].get<double>(), (model - dns) / std::sqrt(dns), 1e-3 * std::abs(model - dns) / std::sqrt(dns));
  }
  EXPECT_GE(table.failures(), 3u);  // N(1), N(2), N(3); N_B = 0 on both sides passes
  for (const auto& c : table.checks()) {
    if (c.name.find("N_B") == std::string::npos) {
      EXPECT_FALSE(c.pass) << c.name;
    }
  }
}

TEST(CalibratePredict, ARunOutsideTheCalibrationIsJudgedAndLabelledAnExtrapolation) {
  // St 12 against a calibration of runs at St 5.8: out of sample, so judged; the check's name and
  // the table's role say that it is an extrapolation. The exact solution passes; with 1.2 K, N(1) fails.
  for (const double factor : {1.0, 1.2}) {
    CheckTable table;
    auto run = exact_run(2e-3, 5.0);  // ends at t = 5: the table holds the end only
    run.path = "runs/another-run";
    run.info.stokes = 12.0;
    const auto out = check_calibrate_predict(table, {run}, calibration_listing_the_run(), constant_kernel(factor * 2e-3));
    EXPECT_TRUE(table.skipped().empty());
    ASSERT_EQ(table.checks().size(), 4u);
    for (const auto& c : table.checks()) EXPECT_NE(c.name.find("an extrapolation: St 12, Ad 6.4"), std::string::npos) << c.name;
    if (factor == 1.0) EXPECT_EQ(table.failures(), 0u);
    else EXPECT_FALSE(table.checks()[0].pass) << table.checks()[0].name;  // N(1): 9131 against 10 204 +- 303
    ASSERT_EQ(out.table["rows"].size(), 4u);
    EXPECT_DOUBLE_EQ(out.table["rows"][0][3].get<double>(), 5.0);
    const auto role = out.table["rows"][0][1].get<std::string>();
    EXPECT_NE(role.find("not in its fit"), std::string::npos);
    EXPECT_NE(role.find("outside the calibration's runs (St 5.8-5.8, Ad 6.4-6.4)"), std::string::npos) << role;
  }
}

TEST(CalibratePredict, ARunWithoutCensusIsNotRun) {
  CheckTable table;
  auto run = exact_run(2e-3, 5.0);
  run.agglomerates.reset();
  check_calibrate_predict(table, {run}, calibration_listing_the_run(), constant_kernel(2e-3));
  EXPECT_TRUE(table.checks().empty());
  ASSERT_EQ(table.skipped().size(), 1u);
}

}  // namespace
}  // namespace agglo::validation
