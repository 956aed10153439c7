// Check families of `agglo validate` on small inputs: a missing input makes a check "not run"
// (never passed), and the DNS-DEM run checks on one synthetic run folder.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>

#include "model/run_folder.hpp"
#include "validation/checks/run_checks.hpp"
#include "validation/checks/synthetic_run.hpp"
#include "validation/checks/taylor_green_checks.hpp"

namespace agglo::validation {
namespace {

namespace fs = std::filesystem;

TEST(TaylorGreenChecks, MissingReferenceIsNotRun) {
  CheckTable table;
  check_taylor_green(table, "/nonexistent/tgv_reference.gdiag", false);
  EXPECT_TRUE(table.checks().empty());
  ASSERT_EQ(table.skipped().size(), 1u);
  EXPECT_EQ(table.skipped()[0].group, "dns");
  EXPECT_NE(table.skipped()[0].reason.find("not found"), std::string::npos);
  EXPECT_EQ(table.summary_json()["passed"], 0);
}

TEST(RunChecks, OneSyntheticRunWithoutSizeCensus) {
  const auto dir = fs::temp_directory_path() / ("agglo_run_checks_test_" + std::to_string(getpid()));
  fs::remove_all(dir);
  SyntheticRunSpec spec;
  spec.singlet_doublet_collisions = 4000;
  spec.seed = 5;
  write_synthetic_run(dir, spec);
  fs::remove(dir / "agglomerates.csv");  // no size census: the prediction cannot be compared
  const std::vector<model::RunFolder> runs{model::read_run_folder(dir.string())};
  CheckTable table;
  const auto out = check_runs(table, runs, {});

  const auto not_run = [&](const std::string& prefix) -> const NotRunCheck* {
    for (const auto& s : table.skipped())
      if (s.name.rfind(prefix, 0) == 0) return &s;
    return nullptr;
  };
  const auto* prediction = not_run("population balance vs DNS-DEM");
  ASSERT_NE(prediction, nullptr);
  EXPECT_EQ(prediction->reason, "the run has no agglomerates.csv or no volume");
  for (const auto& c : table.checks()) EXPECT_EQ(c.name.find("population balance"), std::string::npos) << c.name;
  // One run varies neither r_p nor n(1); one Ad fits no Ad law.
  EXPECT_NE(not_run("f_br(2) ∝ r_p^2"), nullptr);
  EXPECT_NE(not_run("f_br(2) ∝ n(1)"), nullptr);
  EXPECT_NE(not_run("slope coefficient a"), nullptr);
  // The run's own psi fit against its measured Psi (drawn from the paper's psi) is made.
  bool psi_made = false;
  for (const auto& c : table.checks())
    if (c.name.rfind("Psi = int P_C psi (run's own psi fit)", 0) == 0) psi_made = true;
  EXPECT_TRUE(psi_made);
  EXPECT_TRUE(out.figure_data["prediction"].empty());
  EXPECT_EQ(out.figure_data["runs"].size(), 1u);
  EXPECT_EQ(out.figure_data["laws"]["paper"]["doublet_prefactor"], 86.0);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace agglo::validation
