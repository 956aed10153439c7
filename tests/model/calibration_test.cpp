// calibration.json round trip and validation.
#include <gtest/gtest.h>

#include <fstream>

#include "model/calibration.hpp"

using namespace agglo::model;

TEST(Calibration, BuiltInIsThePaper) {
  const auto c = Calibration::paper();
  EXPECT_EQ(c.slope.coefficient, 2.1);
  EXPECT_EQ(c.slope.reference_adhesion, 13.0);
  EXPECT_EQ(c.onset.prefactor, 7.4e-4);
  EXPECT_EQ(c.doublet_breakage.prefactor, 86.0);
  EXPECT_EQ(c.doublet_breakage.exponent, 0.12);
  EXPECT_EQ(c.size_breakage.zeta_prefactor, 0.012);
  EXPECT_EQ(c.size_breakage.zeta_exponent, -0.81);
  EXPECT_EQ(c.kernel_ratio(5.8), 11.1);
}

TEST(Calibration, JsonRoundTrip) {
  auto c = Calibration::paper();
  c.slope.coefficient = 1.9;
  c.doublet_breakage.exponent = 0.15;
  c.sticking = StickingProbability({{2.0, 0.1}, {30.0, 0.9}});
  const auto j = c.to_json();
  const auto back = Calibration::from_json(j, "test");
  EXPECT_EQ(back.slope.coefficient, 1.9);
  EXPECT_EQ(back.doublet_breakage.exponent, 0.15);
  EXPECT_NEAR(back.sticking(2.0), 0.1, 1e-12);
  EXPECT_TRUE(back.defaulted.empty());
  EXPECT_EQ(back.kernel_ratio(2.9), 10.2);
}

TEST(Calibration, PartialFileKeepsDefaultsAndSaysSo) {
  nlohmann::json j = {{"format", "agglo-calibration"}, {"format_version", 1}, {"doublet_breakage", {{"prefactor", 50.0}}}};
  const auto c = Calibration::from_json(j, "partial.json");
  EXPECT_EQ(c.doublet_breakage.prefactor, 50.0);
  EXPECT_EQ(c.doublet_breakage.exponent, 0.12);
  EXPECT_EQ(c.defaulted.size(), 5u);
}

TEST(Calibration, BadFilesNameThemselves) {
  EXPECT_THROW(Calibration::read("/nonexistent/calibration.json"), std::invalid_argument);
  const std::string path = ::testing::TempDir() + "/bad_calibration.json";
  {
    std::ofstream out(path);
    out << "{\"format\": \"agglo-calibration\", \"format_version\": 1, \"transfer_function\": {\"slope_coefficient\": \"x\"}}";
  }
  try {
    Calibration::read(path);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("slope_coefficient"), std::string::npos) << e.what();
  }
  EXPECT_THROW(Calibration::from_json(nlohmann::json{{"format", "other"}}, "x"), std::invalid_argument);
}
