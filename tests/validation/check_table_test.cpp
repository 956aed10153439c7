// The check table of `agglo validate` (validation/checks/check_table.hpp): a check passes only
// within its tolerance, a non-finite measurement fails, a check that could not be made is "not
// run" and never counted as passed, and an exception inside a check family is a failed check.
#include "validation/checks/check_table.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

namespace agglo::validation {
namespace {

TEST(CheckTable, PassesOnlyWithinTheTolerance) {
  CheckTable table;
  table.add("g", "inside", 1.09, 1.0, 0.1, "s");
  table.add("g", "outside above", 1.11, 1.0, 0.1, "s");
  table.add("g", "outside below", 0.89, 1.0, 0.1, "s");
  table.add("g", "not a number", NAN, 1.0, 0.1, "s");
  table.add("g", "infinite", INFINITY, 1.0, INFINITY, "s");
  ASSERT_EQ(table.checks().size(), 5u);
  EXPECT_TRUE(table.checks()[0].pass);
  EXPECT_FALSE(table.checks()[1].pass);
  EXPECT_FALSE(table.checks()[2].pass);
  EXPECT_FALSE(table.checks()[3].pass);
  EXPECT_FALSE(table.checks()[4].pass);
  EXPECT_EQ(table.failures(), 4u);
}

TEST(CheckTable, UpperBoundPassesAtOrBelowTheLimit) {
  CheckTable table;
  table.add_upper_bound("solver", "error", 1e-7, 1e-6, "exact solution");
  table.add_upper_bound("solver", "error too large", 2e-6, 1e-6, "exact solution");
  EXPECT_TRUE(table.checks()[0].pass);
  EXPECT_FALSE(table.checks()[1].pass);
  EXPECT_EQ(table.checks()[1].reference, 0.0);
  EXPECT_EQ(table.checks()[1].tolerance, 1e-6);
  EXPECT_NE(table.checks()[1].source.find("passes when measured <= tolerance"), std::string::npos);
}

TEST(CheckTable, NotRunIsNeitherPassedNorFailed) {
  CheckTable table;
  table.add("g", "made", 1.0, 1.0, 0.0, "s");
  table.not_run("g", "missing input", "the run has no agglomerates.csv", "src");
  table.not_applicable("g", "own fit", "only 3 breakages", "src");
  const auto j = table.summary_json();
  EXPECT_EQ(j["passed"], 1);
  EXPECT_EQ(j["failed"], 0);
  EXPECT_EQ(j["not_run_count"], 1);
  EXPECT_EQ(j["not_applicable_count"], 1);
  ASSERT_EQ(j["not_applicable"].size(), 1u);
  EXPECT_EQ(j["not_applicable"][0]["reason"], "not applicable: only 3 breakages");
  ASSERT_EQ(j["checks"].size(), 1u);
  ASSERT_EQ(j["not_run"].size(), 1u);
  EXPECT_EQ(j["not_run"][0]["reason"], "not run: the run has no agglomerates.csv");
  EXPECT_EQ(j["not_run"][0]["name"], "missing input");
}

TEST(CheckTable, SummaryWritesNonFiniteNumbersAsNull) {
  CheckTable table;
  table.add("g", "nan", NAN, 2.0, 0.5, "s");
  const auto c = table.summary_json()["checks"][0];
  EXPECT_TRUE(c["measured"].is_null());
  EXPECT_EQ(c["reference"], 2.0);
  EXPECT_EQ(c["pass"], false);
}

TEST(CheckTable, AnExceptionInACheckFamilyIsAFailedCheck) {
  CheckTable table;
  guarded(table, "dns", "Taylor-Green", [] { throw std::runtime_error("grid too small"); });
  guarded(table, "dns", "fine", [&] { table.add("dns", "a check", 0.0, 0.0, 0.0, "s"); });
  ASSERT_EQ(table.checks().size(), 2u);
  EXPECT_EQ(table.checks()[0].name, "Taylor-Green raised an error: grid too small");
  EXPECT_EQ(table.checks()[0].group, "dns");
  EXPECT_FALSE(table.checks()[0].pass);
  EXPECT_TRUE(table.checks()[1].pass);
}

}  // namespace
}  // namespace agglo::validation
