// The DNS-DEM run-folder reader (model/run_folder.hpp) on the hand-made folder
// tests/data/run_synthetic_small (expected numbers in its EXPECTED.md), the measurements that
// calibrate takes from it (model/fitting_calibration.hpp), and the error messages for broken files:
// each names the file, the line and the problem.
#include "model/run_folder.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "model/fitting_calibration.hpp"

namespace agglo::model {
namespace {

namespace fs = std::filesystem;

const std::string kFolder = std::string(AGGLO_SOURCE_DIR) + "/tests/data/run_synthetic_small";

TEST(RunFolder, ReadsEveryFileOfTheSmallFolder) {
  const auto run = read_run_folder(kFolder);
  EXPECT_EQ(run.name(), "run_synthetic_small");
  EXPECT_DOUBLE_EQ(run.info.stokes, 5.8);
  EXPECT_DOUBLE_EQ(run.info.impact_adhesion, 7.3);
  EXPECT_DOUBLE_EQ(run.info.pdf_window[0], 15.0);
  EXPECT_DOUBLE_EQ(run.info.size_window[1], 40.0);
  EXPECT_DOUBLE_EQ(run.info.singlet_density_pdf_window, 80.6);
  EXPECT_TRUE(run.info.completed);
  ASSERT_TRUE(run.events);
  ASSERT_EQ(run.events->size(), 6u);
  EXPECT_EQ((*run.events)[5].outcome, CollisionOutcome::pending);
  EXPECT_EQ((*run.events)[3].size_i, 2);
  ASSERT_TRUE(run.breakages);
  EXPECT_EQ(run.breakages->size(), 3u);
  EXPECT_EQ((*run.breakages)[1].mechanism, BreakageMechanism::shear);
  // a doublet hit by a singlet still attached at the break: the target is the doublet
  EXPECT_EQ((*run.breakages)[2].size_target, 2);
  EXPECT_EQ((*run.breakages)[2].size_before, 3);
  EXPECT_EQ((*run.breakages)[2].size_hitter, 1);
  ASSERT_EQ(run.counts.size(), 3u);
  EXPECT_DOUBLE_EQ(run.counts.back().collisions, 6.0);
  ASSERT_TRUE(run.flow_statistics);
  EXPECT_EQ(run.flow_statistics->size(), 2u);
  ASSERT_TRUE(run.breakage_by_size);
  EXPECT_EQ(run.breakage_by_size->back().size, 5);

  const auto* sd = run.collision_histogram("singlet-doublet");
  ASSERT_NE(sd, nullptr);
  EXPECT_DOUBLE_EQ(sd->total_count(), 40.0);
  EXPECT_NEAR(sd->normalisation_count(), 41.0, 1e-9);  // one collision above the last bin
  const auto* sdb = run.breakage_histogram("singlet-doublet");
  ASSERT_NE(sdb, nullptr);
  EXPECT_NEAR(sdb->normalisation_count(), 8.0, 1e-9);
  EXPECT_EQ(run.collision_histogram("none"), nullptr);
  EXPECT_EQ(run.collision_pdf.size(), 3u);
  EXPECT_EQ(run.breakage_pdf.size(), 2u);
}

TEST(RunFolder, TimeAverageOfSizes) {
  const auto run = read_run_folder(kFolder);
  std::size_t samples = 0;
  EXPECT_DOUBLE_EQ(mean_number_in_window(*run.agglomerates, 2, 15, 25, &samples), 8.0);
  EXPECT_EQ(samples, 1u);
  EXPECT_NEAR(mean_number_in_window(*run.agglomerates, 2, 10, 30), 19.0 / 3.0, 1e-14);
  EXPECT_NEAR(mean_number_in_window(*run.agglomerates, 3, 10, 30), 1.0, 1e-14);  // absent at t = 10 counts 0
  EXPECT_EQ(mean_number_in_window(*run.agglomerates, 2, 50, 60), 0.0);
}

// Pairs per sample, by hand from the folder's agglomerates.csv: (1,2) 100*5, 90*8, 80*6 and (1,1)
// 100*99/2, 90*89/2, 80*79/2 — averaged per sample, not the product of the averages (1320/3 *
// 270/3 = 7920 would be (1,2) over [10, 30]); (2,3) at t = 10 has no size 3 (0 pairs).
TEST(RunFolder, TimeAverageOfPairs) {
  const auto run = read_run_folder(kFolder);
  EXPECT_NEAR(mean_pairs_in_window(*run.agglomerates, 1, 2, 10, 30), (500.0 + 720.0 + 480.0) / 3.0, 1e-12);
  EXPECT_NEAR(mean_pairs_in_window(*run.agglomerates, 1, 1, 10, 30), (4950.0 + 4005.0 + 3160.0) / 3.0, 1e-12);
  EXPECT_NEAR(mean_pairs_in_window(*run.agglomerates, 2, 3, 10, 30), (0.0 + 8.0 + 12.0) / 3.0, 1e-12);
  EXPECT_NEAR(mean_pairs_in_window(*run.agglomerates, 1, 2, 15, 25), 720.0, 1e-12);
  EXPECT_EQ(mean_pairs_in_window(*run.agglomerates, 1, 2, 50, 60), 0.0);
}

TEST(RunFolder, MeasurementsForCalibration) {
  const auto run = read_run_folder(kFolder);
  CalibrationOptions o;
  o.min_breakages = 1;
  o.skip_sparse = true;
  std::vector<std::string> notes;
  const auto m = measure_run(run, o, notes);
  ASSERT_TRUE(m.doublet_rate);
  // Doublet breakages by singlets are the singlet-doublet class of pdf_breakage.csv (8 in the
  // window, the numerator of Psi = 8/41), not the single size_target = 2 row of breakages.csv there.
  EXPECT_NEAR(m.doublet_rate->value, 8.0 / (8.0 * 10.0), 1e-15);
  EXPECT_NEAR(m.doublet_rate_normalised->value, 0.1 * 0.31 / (1e-6 * 80.6), 1e-9);
  EXPECT_NEAR(m.doublet_rate->sigma, m.doublet_rate->value / std::sqrt(8.0), 1e-15);  // Poisson
  EXPECT_DOUBLE_EQ(m.sticking_fraction.value, 0.5);
  EXPECT_FALSE(m.size_fit);  // no size has more than 20 breakages: left out, with a note
  ASSERT_EQ(notes.size(), 1u);
  EXPECT_NE(notes[0].find("eq_fbr_vs_A"), std::string::npos) << notes[0];
  notes.clear();
  const auto groups = measure_transfer_functions({run}, o, notes);
  ASSERT_EQ(groups.size(), 1u);
  EXPECT_NEAR(groups[0].breakage_fraction.value, 8.0 / 41.0, 1e-14);
  const double psi[] = {0.0, 0.1, 0.5, 1.0};
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(groups[0].bins[i].psi, psi[i], 1e-14) << i;
  // the abscissa of a bin is the mean v_n of its singlet-doublet collisions in the pdf window only
  // when events.csv agrees with the histogram; here it does not (2 events vs 40 counts): centres.
  EXPECT_DOUBLE_EQ(groups[0].bins[1].v, 0.15);
  // the default threshold of 20 breakages makes the size law and f_br(2) sparse: an error naming the run
  try {
    measure_run(run, CalibrationOptions{}, notes);
    FAIL() << "expected InsufficientDataError";
  } catch (const InsufficientDataError& e) {
    const std::string w = e.what();
    EXPECT_NE(w.find("run_synthetic_small"), std::string::npos) << w;
    EXPECT_NE(w.find("8 collision-induced doublet breakages"), std::string::npos) << w;
  }
}

// Copies the folder, applies a change to one file, and returns the reader's error message.
std::string error_after(const std::string& file, const std::function<void(std::string&)>& edit) {
  const auto dir = fs::temp_directory_path() / ("agglo_run_folder_test_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::copy(kFolder, dir, fs::copy_options::recursive);
  std::string text;
  {
    std::ifstream in(dir / file);
    std::stringstream ss;
    ss << in.rdbuf();
    text = ss.str();
  }
  edit(text);
  std::ofstream(dir / file, std::ios::trunc) << text;
  std::string message;
  try {
    read_run_folder(dir.string());
  } catch (const std::invalid_argument& e) {
    message = e.what();
  }
  fs::remove_all(dir);
  return message;
}

void replace(std::string& s, const std::string& from, const std::string& to) {
  const auto at = s.find(from);
  ASSERT_NE(at, std::string::npos) << from;
  s.replace(at, from.size(), to);
}

// A collision-induced row with size_target = 1 (an older build's attribution fault: the bond's own
// forming contact taken as the trigger) is read as size_target = size_before with the hitter
// unknown, and the folder's notes say so; the other rows are untouched.
TEST(RunFolder, ASingletTargetOfAnOlderBuildIsReadAsTheBodyThatBroke) {
  const auto dir = fs::temp_directory_path() / ("agglo_run_folder_singlet_target_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::copy(kFolder, dir, fs::copy_options::recursive);
  std::string text;
  {
    std::ifstream in(dir / "breakages.csv");
    std::stringstream ss;
    ss << in.rdbuf();
    text = ss.str();
  }
  replace(text, "33.0,14,15,2,3,1,2,collision,0.4,1", "33.0,14,15,1,3,1,2,collision,0.4,2");
  std::ofstream(dir / "breakages.csv", std::ios::trunc) << text;
  const auto run = read_run_folder(dir.string());
  ASSERT_TRUE(run.breakages);
  EXPECT_EQ((*run.breakages)[2].size_target, 3);
  EXPECT_EQ((*run.breakages)[2].size_hitter, -1);
  EXPECT_EQ((*run.breakages)[0].size_target, 2);
  EXPECT_EQ((*run.breakages)[0].size_hitter, 1);
  ASSERT_EQ(run.notes.size(), 1u);
  EXPECT_NE(run.notes[0].find("breakages.csv: 1 collision-induced row(s) with size_target = 1"), std::string::npos) << run.notes[0];
  EXPECT_TRUE(read_run_folder(kFolder).notes.empty());
  fs::remove_all(dir);
}

TEST(RunFolder, ErrorsNameFileLineAndProblem) {
  auto expect = [](const std::string& message, const std::vector<std::string>& parts) {
    ASSERT_FALSE(message.empty()) << "no error raised";
    for (const auto& p : parts) EXPECT_NE(message.find(p), std::string::npos) << "'" << p << "' not in: " << message;
  };
  expect(error_after("events.csv", [](std::string& s) { replace(s, "0.15,stick", "0.15,glued"); }),
         {"events.csv, line 4", "outcome 'glued' is unknown"});
  expect(error_after("events.csv", [](std::string& s) { replace(s, "18.0,6,7", "18.0,6"); }),
         {"events.csv, line 5", "has 8 columns, the header has 9"});
  expect(error_after("events.csv", [](std::string& s) { replace(s, "22.0,8,9", "2.0,8,9"); }),
         {"events.csv, line 6", "earlier than the previous row"});
  expect(error_after("counts.csv", [](std::string& s) { replace(s, "20,4,2", "20,x4,2"); }),
         {"counts.csv, line 3", "column 'N_C' = 'x4' is not a number"});
  expect(error_after("counts.csv", [](std::string& s) { replace(s, "40,6,3", "40,3,3"); }),
         {"counts.csv, line 4", "cumulative"});
  expect(error_after("pdf_collision.csv", [](std::string& s) { replace(s, "class,v_lo", "klass,v_lo"); }),
         {"pdf_collision.csv, line 1", "no column 'class'"});
  expect(error_after("pdf_breakage.csv", [](std::string& s) { replace(s, "singlet-doublet,0.2,0.3", "singlet-doublet,0.25,0.3"); }),
         {"pdf_breakage.csv, line 4", "contiguous"});
  expect(error_after("breakages.csv", [](std::string& s) { replace(s, "33.0,14,15,2,3,1,2", "33.0,14,15,2,3,3,2"); }),
         {"breakages.csv, line 4", "size_fragment_1 + size_fragment_2 <= size_before"});
  // A hitter may join a fragment in the breaking sub-step (2 + 1 from a doublet hit by a singlet),
  // but not in a shear breakage, which has no hitter.
  EXPECT_EQ(error_after("breakages.csv", [](std::string& s) { replace(s, "17.0,4,5,2,2,1,1", "17.0,4,5,2,2,1,2"); }), "");
  expect(error_after("breakages.csv", [](std::string& s) { replace(s, "20.0,12,13,2,2,1,1", "20.0,12,13,2,2,1,2"); }),
         {"breakages.csv, line 3", "size_fragment_1 + size_fragment_2 <= size_before"});
  expect(error_after("breakages.csv", [](std::string& s) { replace(s, "20.0,12,13,2,2", "20.0,12,13,1,2"); }),
         {"breakages.csv, line 3", "size_target must be >= 2"});
  expect(error_after("breakages.csv", [](std::string& s) { replace(s, "33.0,14,15,2,3,1,2", "33.0,14,15,2,3,0,2"); }),
         {"breakages.csv, line 4", "1 <= size_fragment_1"});
  expect(error_after("agglomerates.csv", [](std::string& s) { replace(s, "30,3,2", "30,3,nan"); }),
         {"agglomerates.csv, line 9", "not finite"});
  expect(error_after("breakage_by_size.csv", [](std::string& s) { replace(s, "5,0.5,1,1", "3,0.5,1,1"); }),
         {"breakage_by_size.csv, line 4", "sizes A must increase"});
  expect(error_after("run.json", [](std::string& s) { replace(s, "\"kolmogorov_time\": 0.31,", ""); }),
         {"run.json", "derived.kolmogorov_time"});
  expect(error_after("run.json", [](std::string& s) { replace(s, "\"pdf\": [15, 25]", "\"pdf\": [25, 15]"); }),
         {"run.json", "windows.pdf", "t1 > t0"});
  expect(error_after("run.json", [](std::string& s) { s.pop_back(); s.pop_back(); }), {"run.json", "not valid JSON"});
}

TEST(RunFolder, MissingFolderAndRequiredFiles) {
  try {
    read_run_folder("/nonexistent/run");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("'/nonexistent/run' does not exist"), std::string::npos);
  }
  const auto dir = fs::temp_directory_path() / ("agglo_run_folder_missing_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::copy(kFolder, dir, fs::copy_options::recursive);
  fs::remove(dir / "pdf_breakage.csv");
  fs::remove(dir / "events.csv");
  try {
    read_run_folder(dir.string());
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("has no pdf_breakage.csv"), std::string::npos) << e.what();
  }
  // optional files may be absent
  std::ofstream(dir / "pdf_breakage.csv") << "class,v_lo,v_hi,count,pdf\n";
  const auto run = read_run_folder(dir.string());
  EXPECT_FALSE(run.events);
  EXPECT_TRUE(run.breakage_pdf.empty());
  fs::remove_all(dir);
}

}  // namespace
}  // namespace agglo::model
