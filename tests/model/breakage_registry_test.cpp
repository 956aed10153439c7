// The breakage-law registry of the prediction set-up (model/breakage_registry.hpp): every keyword
// gives the rates of its formula, and an unknown one is refused with the registry's list.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "model/breakage_registry.hpp"
#include "model/prediction.hpp"
#include "model/turbulent_collision.hpp"

using namespace agglo::model;

namespace {
PredictionInputs paper_case() {
  PredictionInputs in;
  in.max_size = 64;
  in.particles.radius = 0.01;
  in.particles.density = density_for_stokes(5.8, 0.01, in.flow);
  in.particles.surface_energy = surface_energy_for_adhesion(6.4, 0.01, in.particles.density, in.flow);
  in.primary_number_density = 40000.0 / std::pow(2 * M_PI, 3);
  return in;
}

// f_br(k) of the assembled problem for a population of singlets and doublets.
std::vector<double> rates_of(const PredictionSetup& s, std::size_t max_size) {
  PopulationBalanceSolver solver(s.problem, FftPlanning::estimate);
  std::vector<double> n(max_size + 1, 0.0);
  n[1] = 150.0;
  n[2] = 20.0;
  return solver.breakage_rate(n);
}
}  // namespace

TEST(BreakageRegistry, ListsTheKeywordsInTheirDocumentedOrder) {
  EXPECT_EQ(breakage_law_keywords(), (std::vector<std::string>{"none", "collision", "empirical", "linear"}));
  for (const auto& entry : breakage_law_registry()) EXPECT_NE(entry.apply, nullptr) << entry.keyword;
}

TEST(BreakageRegistry, EveryLawGivesTheRatesOfItsFormula) {
  auto in = paper_case();
  // none: nothing breaks.
  in.breakage = "none";
  for (double f : rates_of(build_prediction(in), in.max_size)) EXPECT_EQ(f, 0.0);
  // linear: f_br(k) = s (k - 1), s = 0.3 (no other contribution).
  in.breakage = "linear";
  in.breakage_scale = 0.3;
  const auto linear = rates_of(build_prediction(in), in.max_size);
  EXPECT_EQ(linear[1], 0.0);
  for (std::size_t k = 2; k <= in.max_size; ++k) EXPECT_NEAR(linear[k], 0.3 * static_cast<double>(k - 1), 1e-15) << k;
  // collision: f_br(k) = Psi lambda_k, lambda_k = Gamma(k,1) n_1 + Gamma(k,2) n_2.
  in.breakage = "collision";
  const auto s = build_prediction(in);
  const auto collision = rates_of(s, in.max_size);
  ASSERT_GT(s.breakage_fraction, 0.0);
  for (std::size_t k : {2u, 5u, 64u}) {
    const double lambda = s.problem.kernel(k, 1) * 150.0 + s.problem.kernel(k, 2) * 20.0;
    EXPECT_NEAR(collision[k], s.breakage_fraction * lambda, 1e-12 * collision[k]) << k;
  }
  // empirical: f_br(A >= 3) = G zeta(Ad_n) A with the paper's zeta = 0.012 Ad_n^-0.81.
  in.breakage = "empirical";
  const auto e = build_prediction(in);
  const auto empirical = rates_of(e, in.max_size);
  const double zeta = 0.012 * std::pow(e.impact_adhesion, -0.81);
  EXPECT_NEAR(empirical[7], e.shear_rate * zeta * 7.0, 1e-12 * empirical[7]);
}

TEST(BreakageRegistry, AnUnknownKeywordIsRefusedWithTheList) {
  auto in = paper_case();
  in.breakage = "sometimes";
  try {
    (void)build_prediction(in);
    FAIL() << "accepted --breakage sometimes";
  } catch (const std::invalid_argument& error) {
    EXPECT_EQ(std::string(error.what()), "breakage = sometimes is not allowed: must be one of none|collision|empirical|linear");
  }
}
