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
  EXPECT_EQ(c.collision_radius.fractal_dimension, 1.8);
  EXPECT_EQ(c.collision_radius.fractal_prefactor, 1.3);
}

TEST(Calibration, JsonRoundTrip) {
  auto c = Calibration::paper();
  c.slope.coefficient = 1.9;
  c.doublet_breakage.exponent = 0.15;
  c.sticking = StickingProbability({{2.0, 0.1}, {30.0, 0.9}});
  c.collision_radius.fractal_prefactor = 0.8;
  c.kernel_radius.exponent = 2.3;
  const auto j = c.to_json();
  const auto back = Calibration::from_json(j, "test");
  EXPECT_EQ(back.slope.coefficient, 1.9);
  EXPECT_EQ(back.doublet_breakage.exponent, 0.15);
  EXPECT_NEAR(back.sticking(2.0), 0.1, 1e-12);
  EXPECT_TRUE(back.defaulted.empty());
  EXPECT_EQ(back.kernel_ratio(2.9), 10.2);
  EXPECT_EQ(back.collision_radius.fractal_prefactor, 0.8);
  EXPECT_EQ(back.collision_radius.fractal_dimension, 1.8);
  EXPECT_EQ(back.kernel_radius.exponent, 2.3);
  EXPECT_EQ(back.kernel_radius.reference_radius, 0.01);
}

TEST(Calibration, PartialFileKeepsDefaultsAndSaysSo) {
  nlohmann::json j = {{"format", "agglo-calibration"}, {"format_version", 1}, {"doublet_breakage", {{"prefactor", 50.0}}}};
  const auto c = Calibration::from_json(j, "partial.json");
  EXPECT_EQ(c.doublet_breakage.prefactor, 50.0);
  EXPECT_EQ(c.doublet_breakage.exponent, 0.12);
  EXPECT_EQ(c.defaulted.size(), 7u);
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
  try {
    Calibration::from_json({{"format", "agglo-calibration"}, {"format_version", 1}, {"collision_kernel_radius", {{"radius_exponent", 7.0}}}},
                           "k.json");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("radius exponent = 7 is not allowed: must lie in [0, 4]"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("k.json"), std::string::npos) << e.what();
  }
}

TEST(Calibration, SelectTakesTheBuiltInsAndPaths) {
  EXPECT_EQ(Calibration::builtin_names(), (std::vector<std::string>{"paper", "campaign"}));
  const auto paper = Calibration::select("paper");
  EXPECT_EQ(paper.name, "paper");
  EXPECT_EQ(paper.slope.coefficient, 2.1);
  EXPECT_TRUE(paper.runs.empty());
  EXPECT_EQ(Calibration::select("campaign").name, "campaign");
  const std::string path = ::testing::TempDir() + "/select_calibration.json";
  {
    std::ofstream out(path);
    out << R"json({"format": "agglo-calibration", "format_version": 1, "doublet_breakage": {"prefactor": 40, "exponent": 0.2},
               "left_to_paper": ["transfer_function: psi(v_n) was fitted at 1 adhesion number(s)"]})json";
  }
  const auto file = Calibration::select(path);
  EXPECT_EQ(file.name, path);
  EXPECT_EQ(file.doublet_breakage.prefactor, 40.0);
  ASSERT_EQ(file.left_to_paper.size(), 1u);
  EXPECT_EQ(file.to_json()["left_to_paper"][0], file.left_to_paper[0]);
  EXPECT_EQ(file.to_json()["defaulted"].size(), 7u);
}

TEST(Calibration, SelectRefusesAnUnknownKeywordNamingWhatIsAllowed) {
  try {
    Calibration::select("campain");
    FAIL();
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("--calibration = campain"), std::string::npos) << what;
    EXPECT_NE(what.find("paper, campaign or the path of a calibration.json"), std::string::npos) << what;
  }
  // A path that does not exist is a missing file, not an unknown keyword.
  try {
    Calibration::select("missing/calibration.json");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("no such file"), std::string::npos) << e.what();
  }
}

// The embedded campaign calibration is the committed validation/campaign/calibration.json, with
// its provenance, and says which laws keep the paper's values and why.
TEST(Calibration, CampaignIsTheCommittedFileWithItsProvenance) {
  const auto campaign = Calibration::campaign();
  const auto file = Calibration::read(std::string(AGGLO_SOURCE_DIR) + "/validation/campaign/calibration.json");
  auto values = [](const Calibration& c) {
    auto j = c.to_json();
    for (const char* k : {"name", "source"}) j.erase(k);
    return j;
  };
  EXPECT_EQ(values(campaign), values(file)) << "the build embeds an older validation/campaign/calibration.json: re-run cmake";
  EXPECT_FALSE(campaign.runs.empty());
  for (const char* key : {"command", "version", "git", "created_utc"}) EXPECT_TRUE(campaign.provenance.contains(key)) << key;
  for (const auto& block : campaign.defaulted) {
    bool reason = false;
    for (const auto& why : campaign.left_to_paper) reason = reason || why.rfind(block + ":", 0) == 0;
    EXPECT_TRUE(reason) << block << " is left to the paper without a reason";
  }
}
