// Check families of `agglo validate` on small inputs: a missing input makes a check "not run"
// (never passed), and the DNS-DEM run checks on synthetic run folders (validation/checks/
// synthetic_run.hpp): drawn from the paper's laws they pass, drawn from a law a plausible margin off
// (a factor 2 in a rate or a parameter) they fail.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>
#include <tuple>
#include <vector>

#include "model/calibration.hpp"
#include "model/fitting_calibration.hpp"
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

// ---- tolerances of the DNS-DEM run checks ---------------------------------------------------

fs::path scratch(const std::string& name) {
  const auto dir = fs::temp_directory_path() / ("agglo_family_checks_" + name + "_" + std::to_string(getpid()));
  fs::remove_all(dir);
  return dir;
}

const ValidationCheck* check_named(const CheckTable& t, const std::string& prefix) {
  for (const auto& c : t.checks())
    if (c.name.rfind(prefix, 0) == 0) return &c;
  return nullptr;
}

model::RunFolder synthetic(const fs::path& dir, SyntheticRunSpec spec) {
  write_synthetic_run(dir, spec);
  return model::read_run_folder(dir.string());
}

// Psi from the paper's Ad laws against a run drawn from them passes within 3 sqrt(2) sigma_binomial
// + the rounding allowance; against a run whose psi has half the paper's slope coefficient a (a
// factor 2 in a parameter of eq_slopad_fitting) it fails, while the run's own psi fit still agrees
// with its own data.
TEST(RunChecks, PsiOfThePapersLawsFailsARunDrawnFromAnotherLaw) {
  SyntheticRunSpec spec;
  spec.adhesion = 6.4;
  spec.singlet_doublet_collisions = 20000;
  spec.seed = 11;
  const auto right = scratch("psi_right"), wrong = scratch("psi_wrong");
  CheckTable ok;
  check_runs(ok, {synthetic(right, spec)}, {});
  const auto* paper_ok = check_named(ok, "Psi = int P_C psi (the paper's Ad laws)");
  ASSERT_NE(paper_ok, nullptr);
  EXPECT_TRUE(paper_ok->pass) << paper_ok->measured << " vs " << paper_ok->reference << " +- " << paper_ok->tolerance;
  EXPECT_NE(paper_ok->source.find("binomial"), std::string::npos);
  const auto* own_ok = check_named(ok, "Psi = int P_C psi (run's own psi fit)");
  ASSERT_NE(own_ok, nullptr);
  EXPECT_TRUE(own_ok->pass) << own_ok->measured << " vs " << own_ok->reference << " +- " << own_ok->tolerance;

  spec.truth.slope.coefficient = 0.5 * model::paper::slope_coefficient;
  CheckTable bad;
  check_runs(bad, {synthetic(wrong, spec)}, {});
  const auto* paper_bad = check_named(bad, "Psi = int P_C psi (the paper's Ad laws)");
  ASSERT_NE(paper_bad, nullptr);
  EXPECT_FALSE(paper_bad->pass) << paper_bad->measured << " vs " << paper_bad->reference << " +- " << paper_bad->tolerance;
  const auto* own_bad = check_named(bad, "Psi = int P_C psi (run's own psi fit)");
  ASSERT_NE(own_bad, nullptr);
  EXPECT_TRUE(own_bad->pass) << own_bad->measured << " vs " << own_bad->reference << " +- " << own_bad->tolerance;
  fs::remove_all(right);
  fs::remove_all(wrong);
}

const NotRunCheck* inapplicable_named(const CheckTable& t, const std::string& prefix) {
  for (const auto& c : t.inapplicable())
    if (c.name.rfind(prefix, 0) == 0) return &c;
  return nullptr;
}

// A run with too few singlet-doublet breakages for its own psi fit (here 300 collisions at Ad 11,
// drawn from the paper's laws): that check is "not applicable", never passed; the paper's psi law
// still judges the point, and eq_col_bdl2, whose breakage count cancels, is made from the sparse
// count and still fails a Gamma(1,1) a factor 2 off.
TEST(RunChecks, TooFewBreakagesForTheRunsOwnPsiFitLeaveTheLawChecks) {
  SyntheticRunSpec spec;
  spec.adhesion = 11.0;
  spec.singlet_doublet_collisions = 300;
  spec.seed = 41;
  const auto dir = scratch("sparse_psi");
  const auto run = synthetic(dir, spec);
  CheckTable table;
  check_runs(table, {run}, {});
  EXPECT_EQ(check_named(table, "Psi = int P_C psi (run's own psi fit)"), nullptr);
  const auto* own = inapplicable_named(table, "Psi = int P_C psi (run's own psi fit)");
  ASSERT_NE(own, nullptr);
  EXPECT_NE(own->reason.find("singlet-doublet breakages"), std::string::npos) << own->reason;
  EXPECT_EQ(table.summary_json()["not_applicable"][0]["reason"].get<std::string>().rfind("not applicable: ", 0), 0u);
  const auto* paper = check_named(table, "Psi = int P_C psi (the paper's Ad laws)");
  ASSERT_NE(paper, nullptr);
  EXPECT_TRUE(paper->pass) << paper->measured << " vs " << paper->reference << " +- " << paper->tolerance;
  EXPECT_GT(paper->reference, 0.0);
  EXPECT_LT(paper->reference, 20.0 / 300.0);
  // The synthetic f_br(2) follows eq_fbr_vs_adn, not eq_col_bdl2: Gamma(1,1) is scaled so that the
  // model meets the measured rate, then doubled.
  const std::string name = "f_br(2) = n(1) S_12 Psi Gamma(1,1) (eq_col_bdl2)";
  const auto* c = check_named(table, name);
  ASSERT_NE(c, nullptr);
  EXPECT_NE(c->name.find("below the fits' --min-breakages"), std::string::npos) << c->name;
  const double to_reference = c->reference / c->measured;
  for (auto [factor, pass] : {std::pair{1.0, true}, std::pair{2.0, false}}) {
    auto scaled = run;
    scaled.info.gamma11_measured *= to_reference * factor;
    CheckTable t;
    check_runs(t, {scaled}, {});
    const auto* s = check_named(t, name);
    ASSERT_NE(s, nullptr);
    EXPECT_EQ(s->pass, pass) << factor << ": " << s->measured << " vs " << s->reference << " +- " << s->tolerance;
  }
  fs::remove_all(dir);
}

// At Ad >= Ad_0 the psi law's slope a ln(Ad_0/Ad) is 0: the laws predict Psi = 0. Against the
// paper's Ad_0 = 13, a run at Ad 20 whose psi nearly vanishes (drawn with Ad_0 = 20.1, 500
// collisions) passes within one event's worth of sigma; a run at Ad 20 that still breaks (drawn
// with Ad_0 = 60) fails. The population balance there is made without collision breakage.
TEST(RunChecks, BeyondAd0ThePsiLawsPredictNoBreakage) {
  for (const auto& [ad0, collisions, pass] : {std::tuple{20.1, std::size_t{500}, true}, std::tuple{60.0, std::size_t{2000}, false}}) {
    SyntheticRunSpec spec;
    spec.adhesion = 20.0;
    spec.truth.slope.reference_adhesion = ad0;
    spec.singlet_doublet_collisions = collisions;
    spec.seed = 43;
    const auto dir = scratch("beyond_ad0");
    CheckTable table;
    check_runs(table, {synthetic(dir, spec)}, {});
    const auto* paper = check_named(table, "Psi = int P_C psi (the paper's Ad laws)");
    ASSERT_NE(paper, nullptr);
    EXPECT_NE(paper->name.find("[Ad >= Ad_0 = 13: the law's slope is 0, no collision breakage]"), std::string::npos)
        << paper->name;
    EXPECT_EQ(paper->measured, 0.0);
    EXPECT_GE(paper->tolerance, 3.0 * std::sqrt(2.0) / static_cast<double>(collisions) * 0.999);
    EXPECT_EQ(paper->pass, pass) << ad0 << ": " << paper->measured << " vs " << paper->reference << " +- " << paper->tolerance;
    // The population balance is made as agglo predict --breakage none (it refuses collision breakage there).
    const ValidationCheck* pbe = nullptr;
    for (const auto& c : table.checks())
      if (c.name.rfind("N(1) at t = ", 0) == 0 && c.name.find("population balance vs DNS-DEM") != std::string::npos) pbe = &c;
    ASSERT_NE(pbe, nullptr);
    EXPECT_NE(pbe->source.find("--breakage none: Ad >= Ad_0 = 13"), std::string::npos) << pbe->source;
    fs::remove_all(dir);
  }
}

// eq_col_bdl2 is linear in the run's measured Gamma(1,1): scaled so that the model lies 1.5 sigma
// above the measured f_br(2) it passes; a factor 2 fails (sigma = model sqrt(1/N_C(1,2) + (sigma_G/G)^2)).
TEST(RunChecks, DoubletBreakageRateAFactorTwoOffFails) {
  SyntheticRunSpec spec;
  spec.singlet_doublet_collisions = 4000;
  spec.seed = 12;
  const auto dir = scratch("col_bdl2");
  auto run = synthetic(dir, spec);
  const std::string name = "f_br(2) = n(1) S_12 Psi Gamma(1,1) (eq_col_bdl2)";
  CheckTable first;
  check_runs(first, {run}, {});
  const auto* c = check_named(first, name);
  ASSERT_NE(c, nullptr);
  const double rel = c->tolerance / (3.0 * c->measured);  // the relative sigma of the model
  EXPECT_GT(rel, 1.0 / std::sqrt(4000.0) * 0.99);         // at least the singlet-doublet collisions' Poisson sigma
  EXPECT_LT(rel, 0.05);
  const double to_reference = c->reference / c->measured;
  for (auto [factor, pass] : {std::pair{1.0 + 1.5 * rel, true}, std::pair{2.0, false}, std::pair{0.5, false}}) {
    auto scaled = run;
    scaled.info.gamma11_measured *= to_reference * factor;
    CheckTable table;
    check_runs(table, {scaled}, {});
    const auto* s = check_named(table, name);
    ASSERT_NE(s, nullptr);
    EXPECT_NEAR(s->measured / s->reference, factor, 1e-9);
    EXPECT_EQ(s->pass, pass) << factor << ": " << s->measured << " vs " << s->reference << " +- " << s->tolerance;
  }
  fs::remove_all(dir);
}

// eq_col_bdl2 takes S_12 out of sample: alone, a run is checked with the paper's collision spheres
// (1.2886); beside a run whose collision counts give S_12 = 2.0, with that S_12 (so its model
// f_br(2) grows by 2.0/1.2886), never with its own (which would make the check an identity).
TEST(RunChecks, DoubletBreakageRateTakesTheOtherRunsSingletDoubletRatio) {
  SyntheticRunSpec spec;
  spec.singlet_doublet_collisions = 4000;
  spec.seed = 31;
  const auto dir_a = scratch("s12_a"), dir_b = scratch("s12_b");
  const auto a = synthetic(dir_a, spec);
  spec.truth.collision_radius.fractal_prefactor = model::prefactor_for_singlet_doublet_ratio(2.0, 1.8);
  spec.seed = 32;
  const auto b = synthetic(dir_b, spec);
  const std::string name = "f_br(2) = n(1) S_12 Psi Gamma(1,1) (eq_col_bdl2)";  // the first: run a's
  CheckTable alone, beside;
  check_runs(alone, {a}, {});
  check_runs(beside, {a, b}, {});
  const auto* c1 = check_named(alone, name);
  const auto* c2 = check_named(beside, name);
  ASSERT_NE(c1, nullptr);
  ASSERT_NE(c2, nullptr);
  EXPECT_NEAR(c2->measured / c1->measured, 2.0 / model::singlet_doublet_ratio(1.8, 1.3), 1e-3);
  EXPECT_NE(c1->source.find("paper's collision spheres"), std::string::npos) << c1->source;
  EXPECT_NE(c2->source.find("measured at the 1 other run"), std::string::npos) << c2->source;
  EXPECT_GT(c2->tolerance / c2->measured, c1->tolerance / c1->measured);  // S_12's own sigma enters
  fs::remove_all(dir_a);
  fs::remove_all(dir_b);
}

// fig_rpnpscaling: runs drawn from eq_fbr_vs_adn at fixed St and Ad have f_br(2) ∝ r_p^3 n(1) (its
// normalisation r_p^3 n(1)/tau_k): the n(1) exponent 1 (runs at r_p = 0.01 with N = 20 000 and
// 10 000) passes, the r_p exponent (three radii at N = 20 000) comes out 3 and fails against the
// paper's 2 (3 sigma of the fit, no floor).
TEST(RunChecks, ScalingExponentsAgainstTheirFitSigma) {
  std::vector<model::RunFolder> runs;
  std::vector<fs::path> dirs;
  int i = 0;
  for (auto [radius, density, count] : {std::tuple{0.0075, 80.6, 2e4}, std::tuple{0.01, 80.6, 2e4}, std::tuple{0.0125, 80.6, 2e4},
                                        std::tuple{0.01, 40.3, 1e4}}) {
    SyntheticRunSpec spec;
    spec.radius = radius;
    spec.singlet_density = density;
    spec.particle_count = count;
    spec.singlet_doublet_collisions = 4000;
    spec.seed = 20 + static_cast<unsigned>(i);
    dirs.push_back(scratch("scaling" + std::to_string(i++)));
    runs.push_back(synthetic(dirs.back(), spec));
  }
  model::CalibrationOptions options;
  CheckTable table;
  check_runs(table, runs, options);
  const auto* rp = check_named(table, "exponent of f_br(2) vs r_p");
  ASSERT_NE(rp, nullptr);
  EXPECT_NEAR(rp->measured, 3.0, 0.2);
  EXPECT_LT(rp->tolerance, 0.6);
  EXPECT_FALSE(rp->pass);
  const auto* n1 = check_named(table, "exponent of f_br(2) vs n(1)");
  ASSERT_NE(n1, nullptr);
  EXPECT_TRUE(n1->pass) << n1->measured << " +- " << n1->tolerance;

  // The same runs all at different N: no two share N, so no r_p scaling; the n(1) one remains.
  for (std::size_t k = 0; k < 3; ++k) runs[k].info.particle_count = 2e4 + 1000.0 * static_cast<double>(k);
  CheckTable unpaired;
  check_runs(unpaired, runs, options);
  EXPECT_EQ(check_named(unpaired, "exponent of f_br(2) vs r_p"), nullptr);
  EXPECT_NE(check_named(unpaired, "exponent of f_br(2) vs n(1)"), nullptr);
  for (const auto& d : dirs) fs::remove_all(d);
}

// Gamma(1,1) ∝ r_p^beta: runs at three radii, one St, Ad and N, whose Gamma(1,1)/Gamma_0 follow
// beta = 2 (the paper's) or 2.5; calibrate fits beta into collision_kernel_radius, and the check
// against the paper's 2 passes the first and fails the second (sigma from N_C(1,1) = 20 000 per run).
TEST(RunChecks, KernelRadiusExponentIsFittedAndJudgedAgainstThePapers) {
  for (const double beta : {2.0, 2.5}) {
    std::vector<model::RunFolder> runs;
    std::vector<fs::path> dirs;
    int i = 0;
    for (const double radius : {0.0075, 0.01, 0.0125}) {
      SyntheticRunSpec spec;
      spec.radius = radius;
      spec.particle_count = 2e4;
      spec.truth.kernel_radius.exponent = beta;
      spec.seed = 50 + static_cast<unsigned>(i);
      dirs.push_back(scratch("kernel_radius" + std::to_string(i++)));
      runs.push_back(synthetic(dirs.back(), spec));
    }
    CheckTable table;
    check_runs(table, runs, {});
    const auto* c = check_named(table, "exponent beta of Gamma(1,1)");
    ASSERT_NE(c, nullptr);
    EXPECT_NEAR(c->measured, beta, 1e-6);
    EXPECT_GT(c->tolerance, 0.0);
    EXPECT_LT(c->tolerance, 0.2);
    EXPECT_EQ(c->pass, beta == 2.0) << c->measured << " +- " << c->tolerance;
    const auto rep = model::calibrate_runs(runs, {}, "test");
    ASSERT_TRUE(rep.calibration.contains("collision_kernel_radius"));
    EXPECT_NEAR(rep.calibration["collision_kernel_radius"]["radius_exponent"].get<double>(), beta, 1e-6);
    const auto cal = model::Calibration::from_json(rep.calibration, "fitted");
    EXPECT_NEAR(cal.kernel_radius.reference_sweep, model::KernelRadiusScaling::paper_sweep_length(), 1e-9);
    EXPECT_NEAR(cal.kernel_radius.factor(0.005, cal.kernel_radius.reference_sweep), std::pow(0.5, beta - 3.0), 1e-6);
    for (const auto& d : dirs) fs::remove_all(d);
  }
}

// psi(v_n) without lubrication against its twin with it (fig_transformation a): a run drawn from
// the same laws passes, one whose psi has half the slope coefficient a (a factor 2 in
// eq_slopad_fitting) fails, and either is left out of the fits (the fitted Gamma table is its twin's).
TEST(RunChecks, PsiWithoutLubricationAgainstItsTwinWithIt) {
  SyntheticRunSpec spec;
  spec.adhesion = 6.4;
  spec.singlet_doublet_collisions = 20000;
  spec.particle_count = 20000;  // as configured, the same N for the twins
  spec.seed = 31;
  const auto with = scratch("lub_on"), same = scratch("lub_off_same"), other = scratch("lub_off_other");
  const model::RunFolder on = synthetic(with, spec);
  spec.lubrication = false;
  spec.seed = 32;
  const model::RunFolder off_same = synthetic(same, spec);
  spec.truth.slope.coefficient = 0.5 * model::paper::slope_coefficient;
  const model::RunFolder off_other = synthetic(other, spec);
  for (const auto* off : {&off_same, &off_other}) {
    CheckTable table;
    const auto out = check_runs(table, {on, *off}, {});
    const auto* slope = check_named(table, "psi(v_n) without lubrication vs with it: (v_C2 - v_C1)^-1");
    const auto* vc1 = check_named(table, "psi(v_n) without lubrication vs with it: v_C1");
    ASSERT_NE(slope, nullptr);
    ASSERT_NE(vc1, nullptr);
    EXPECT_GT(slope->tolerance, 0.0);
    if (off == &off_same) {
      EXPECT_TRUE(slope->pass) << slope->measured << " vs " << slope->reference << " +- " << slope->tolerance;
      EXPECT_TRUE(vc1->pass) << vc1->measured << " vs " << vc1->reference << " +- " << vc1->tolerance;
    } else {
      EXPECT_FALSE(slope->pass) << slope->measured << " vs " << slope->reference << " +- " << slope->tolerance;
    }
    ASSERT_EQ(out.calibration["runs_left_out"].size(), 1u);
    EXPECT_EQ(out.calibration["runs_left_out"][0]["run"].get<std::string>(), off->path);
  }
  CheckTable alone;
  check_runs(alone, {on}, {});
  EXPECT_EQ(check_named(alone, "psi(v_n) without lubrication vs with it:"), nullptr);
  for (const auto& d : {with, same, other}) fs::remove_all(d);
}

// The population balance against the run's census: the prediction does not read the census, so
// setting the run's N(1) at the last sample to the prediction + half the tolerance passes, and to
// half the prediction (a factor 2) fails; the tolerance is 3 sqrt(sigma_pred^2 + N(1)) with
// sigma_pred > 0 propagated from the run's p_S, Psi and Gamma(1,1)/Gamma_0.
TEST(RunChecks, PopulationBalanceAgainstACensusAFactorTwoOffFails) {
  SyntheticRunSpec spec;
  spec.singlet_doublet_collisions = 4000;
  spec.seed = 13;
  const auto dir = scratch("prediction");
  const auto run = synthetic(dir, spec);
  const std::string name = "N(1) at t = ";
  CheckTable first;
  check_runs(first, {run}, {});
  const auto* c = check_named(first, name);
  ASSERT_NE(c, nullptr);
  const double model = c->measured, t_last = run.agglomerates->back().t;
  EXPECT_GT(c->tolerance, 3.0 * std::sqrt(c->reference) * 1.0001);  // the prediction's own sigma is in it
  for (auto [census, pass] : {std::pair{model + 0.5 * c->tolerance, true}, std::pair{0.5 * model, false}}) {
    auto edited = run;
    for (auto& row : *edited.agglomerates)
      if (row.t == t_last && row.size == 1) row.number = census;
    CheckTable table;
    check_runs(table, {edited}, {});
    const auto* e = check_named(table, name);
    ASSERT_NE(e, nullptr);
    EXPECT_NEAR(e->measured, model, 1e-9 * model);
    EXPECT_EQ(e->reference, census);
    EXPECT_EQ(e->pass, pass) << e->measured << " vs " << e->reference << " +- " << e->tolerance;
  }
  fs::remove_all(dir);
}

// The run's own psi fit against its N_B/N_C fails when psi does not have the paper's form: the
// breakage histogram of a run drawn from the paper's psi, clipped to psi <= 0.5 (half the energetic
// collisions' breakages missed, a plateau where eq_psi_fitting rises to 1), cannot be represented by
// the piecewise-linear fit, whose integral then misses the measured Psi by far more than the sigmas.
TEST(RunChecks, OwnPsiFitFailsAPsiThatLevelsOffAtOneHalf) {
  SyntheticRunSpec spec;
  spec.adhesion = 1.3;
  spec.singlet_doublet_collisions = 20000;
  spec.seed = 14;
  const auto dir = scratch("psi_plateau");
  auto run = synthetic(dir, spec);
  const std::string name = "Psi = int P_C psi (run's own psi fit)";
  CheckTable as_drawn;
  check_runs(as_drawn, {run}, {});
  ASSERT_NE(check_named(as_drawn, name), nullptr);
  EXPECT_TRUE(check_named(as_drawn, name)->pass);
  const auto* pc = run.collision_histogram("singlet-doublet");
  for (auto& h : run.breakage_pdf) {
    if (h.collision_class != "singlet-doublet") continue;
    double total = 0.0;
    for (std::size_t k = 0; k < h.count.size(); ++k) total += h.count[k] = std::min(h.count[k], std::floor(0.5 * pc->count[k]));
    for (std::size_t k = 0; k < h.count.size(); ++k) h.pdf[k] = h.count[k] / (total * (h.v_hi[k] - h.v_lo[k]));
  }
  CheckTable clipped;
  check_runs(clipped, {run}, {});
  const auto* c = check_named(clipped, name);
  ASSERT_NE(c, nullptr);
  EXPECT_FALSE(c->pass) << c->measured << " vs " << c->reference << " +- " << c->tolerance;
  fs::remove_all(dir);
}

// Psi from the calibrated Ad laws: runs drawn from the paper's laws at Ad = 0.64, 1.3, 2.6, 6.4 and
// 9.6 calibrate them, and each run's Psi passes against the calibrated laws' Psi within the laws'
// sigma (from the fits' covariances) and the binomial sigma. (A run that does not follow the laws
// is part of their fit, and the chi^2/dof
// inflation of the fit widens the tolerance with it: the failing side is covered by the paper's-laws
// check and the fitted constants.)
TEST(RunChecks, PsiOfTheCalibratedLawsPassesRunsThatFollowThem) {
  std::vector<model::RunFolder> runs;
  std::vector<fs::path> dirs;
  const double ad[] = {0.64, 1.3, 2.6, 6.4, 9.6};
  for (int i = 0; i < 5; ++i) {
    SyntheticRunSpec spec;
    spec.adhesion = ad[i];
    spec.singlet_doublet_collisions = 20000;
    spec.seed = 30 + static_cast<unsigned>(i);
    dirs.push_back(scratch("calibrated" + std::to_string(i)));
    runs.push_back(synthetic(dirs.back(), spec));
  }
  CheckTable table;
  check_runs(table, runs, {});
  std::size_t made = 0;
  for (const auto& c : table.checks()) {
    if (c.name.rfind("Psi = int P_C psi (calibrated Ad laws)", 0) != 0) continue;
    ++made;
    EXPECT_TRUE(c.pass) << c.name << ": " << c.measured << " vs " << c.reference << " +- " << c.tolerance;
  }
  EXPECT_EQ(made, 5u);
  for (const auto& d : dirs) fs::remove_all(d);
}

}  // namespace
}  // namespace agglo::validation
