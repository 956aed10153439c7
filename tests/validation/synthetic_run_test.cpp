// The synthetic run folders of the validation (validation/checks/synthetic_run.hpp): written in
// the run-folder format (headers of model/run_folder_format.hpp, read back by
// model::read_run_folder), the same folder for the same seed, and holding what was drawn.
#include "validation/checks/synthetic_run.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "model/run_folder.hpp"
#include "model/run_folder_format.hpp"
#include "model/turbulent_collision.hpp"

namespace agglo::validation {
namespace {

namespace fs = std::filesystem;
namespace format = model::run_folder_format;

fs::path scratch(const std::string& name) {
  const auto dir = fs::temp_directory_path() / ("agglo_synthetic_test_" + std::to_string(getpid()) + "_" + name);
  fs::remove_all(dir);
  return dir;
}

std::string read(const fs::path& file) {
  std::ifstream in(file);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}
std::string first_line(const fs::path& file) { return read(file).substr(0, read(file).find('\n') + 1); }

SyntheticRunSpec small_spec(std::uint64_t seed) {
  SyntheticRunSpec spec;
  spec.singlet_doublet_collisions = 2000;
  spec.seed = seed;
  return spec;
}

TEST(SyntheticRun, WritesTheRunFolderFormat) {
  const auto dir = scratch("format");
  write_synthetic_run(dir, small_spec(3));
  EXPECT_EQ(first_line(dir / "events.csv"), "t,id_i,id_j,size_i,size_j,v_n,outcome,contact_duration,Q\n");
  EXPECT_EQ(first_line(dir / "events.csv"), format::csv_header<format::EventsCsv>());
  EXPECT_EQ(first_line(dir / "breakages.csv"), format::csv_header<format::BreakagesCsv>());
  EXPECT_EQ(first_line(dir / "counts.csv"), format::csv_header<format::CountsCsv>());
  EXPECT_EQ(first_line(dir / "pdf_collision.csv"), format::csv_header<format::PdfCollisionCsv>());
  EXPECT_EQ(first_line(dir / "pdf_breakage.csv"), format::csv_header<format::PdfBreakageCsv>());
  EXPECT_EQ(first_line(dir / "agglomerates.csv"), format::csv_header<format::AgglomeratesCsv>());
  EXPECT_EQ(first_line(dir / "breakage_by_size.csv"), format::csv_header<format::BreakageBySizeCsv>());
  EXPECT_EQ(first_line(dir / "flow_stats.csv"), format::csv_header<format::FlowStatsCsv>());

  model::RunFolderReadOptions all;
  all.require_all_files = true;
  const auto run = model::read_run_folder(dir.string(), all);
  EXPECT_EQ(run.info.stokes, 5.8);
  EXPECT_EQ(run.info.adhesion, 1.3);
  EXPECT_TRUE(run.info.completed);
  // 2000 singlet-doublet and 2000 singlet-singlet collisions in the pdf window, 2000 outside it.
  ASSERT_TRUE(run.events);
  EXPECT_EQ(run.events->size(), 6000u);
  std::size_t inside = 0;
  for (const auto& e : *run.events) inside += (e.t >= 15.0 && e.t <= 25.0) ? 1 : 0;
  EXPECT_EQ(inside, 4000u);
  EXPECT_EQ(run.counts.back().collisions, 6000.0);
  EXPECT_EQ(run.info.total_collisions, 6000.0);
  // The singlet-doublet histogram holds the singlet-doublet collisions below v_max.
  const auto* sd = run.collision_histogram("singlet-doublet");
  ASSERT_NE(sd, nullptr);
  EXPECT_LE(sd->total_count(), 2000.0);
  EXPECT_GT(sd->total_count(), 1990.0);
  fs::remove_all(dir);
}

TEST(SyntheticRun, CensusInFullPrecision) {
  // Outside the size window the census holds the singlets and the doublets that make up the
  // particle count of run.json (to the rounding of the count); with the default 20 000
  // collisions there are over a million singlets, more digits than a default stream prints (for
  // the first folder of the pipeline check, St 2.9, Ad 0.64, 6 digits would be off by 1.8). A
  // collision radius with S_12 = 9.5 makes Nbar(1) = 2 S_12 Nbar(2) + 1 = 20 Nbar(2).
  const auto dir = scratch("census");
  SyntheticRunSpec spec;
  spec.stokes = 2.9;
  spec.adhesion = 0.64;
  spec.truth.collision_radius.fractal_prefactor = model::prefactor_for_singlet_doublet_ratio(9.5, 1.8);
  spec.seed = 1000;
  write_synthetic_run(dir, spec);
  const auto run = model::read_run_folder(dir.string());
  ASSERT_TRUE(run.agglomerates);
  const double n1 = model::mean_number_in_window(*run.agglomerates, 1, 0.0, 0.0);
  const double n2 = model::mean_number_in_window(*run.agglomerates, 2, 0.0, 0.0);
  EXPECT_GT(n1, 1e6);
  EXPECT_NEAR(run.info.particle_count, n1 + 2.0 * n2, 1.0);
  fs::remove_all(dir);
}

TEST(SyntheticRun, TheSeedFixesTheFolder) {
  const auto a = scratch("a"), b = scratch("b"), c = scratch("c");
  write_synthetic_run(a, small_spec(11));
  write_synthetic_run(b, small_spec(11));
  write_synthetic_run(c, small_spec(12));
  for (const char* f : {"events.csv", "breakages.csv", "counts.csv", "breakage_by_size.csv", "pdf_collision.csv"})
    EXPECT_EQ(read(a / f), read(b / f)) << f;
  EXPECT_NE(read(a / "events.csv"), read(c / "events.csv"));
  for (const auto& d : {a, b, c}) fs::remove_all(d);
}

}  // namespace
}  // namespace agglo::validation
