// Assembly of a prediction: the kernel, p_S, Psi and breakage laws it builds from the inputs.
#include <gtest/gtest.h>

#include <cmath>

#include "model/breakage_fraction.hpp"
#include "model/prediction.hpp"
#include "model/turbulent_collision.hpp"

using namespace agglo::model;

namespace {
PredictionInputs paper_case(double st, double ad) {
  PredictionInputs in;
  in.max_size = 256;
  in.particles.radius = 0.01;
  in.particles.density = density_for_stokes(st, 0.01, in.flow);
  in.particles.surface_energy = surface_energy_for_adhesion(ad, 0.01, in.particles.density, in.flow);
  in.primary_number_density = 40000.0 / std::pow(2 * M_PI, 3);
  return in;
}
}  // namespace

// The singlet kernel is Gamma(1,1)/Gamma_0(St) times the Saffman-Turner kernel, here worked out
// independently: Gamma_0 = (8 pi eps/(15 nu))^(1/2) (2 r_p)^3, and the ratio at the St between two
// table entries from its law (linear in ln St).
TEST(Prediction, TurbulentKernelIsTheRatioTimesSaffmanTurner) {
  const auto table = paper_kernel_ratio_table();
  const FlowConditions flow;
  const double gamma0 = std::sqrt(8.0 * M_PI * flow.dissipation / (15.0 * flow.viscosity)) * 8e-6;
  for (double st : {2.0, std::sqrt(2.9 * 5.8), 8.0}) {
    const auto s = build_prediction(paper_case(st, 1.3));
    EXPECT_NEAR(s.stokes, st, 1e-9);
    EXPECT_NEAR(s.zero_inertia_kernel, gamma0, 1e-12 * gamma0);
    EXPECT_NEAR(s.singlet_kernel / s.zero_inertia_kernel, table(st), 1e-12);
    // Gamma(i,j) = Gamma(1,1) (R_i + R_j)^2/(2 r_p)^2 with R_g(2) = r_p (2/1.3)^(1/1.8).
    const double r2 = std::pow(2.0 / 1.3, 1.0 / 1.8);
    EXPECT_NEAR(s.singlet_doublet_ratio, (1 + r2) * (1 + r2) / 4.0, 1e-12);
    for (const auto& w : s.warnings) EXPECT_EQ(w.find("St ="), std::string::npos) << w;  // inside the kernel table
  }
  EXPECT_NEAR(build_prediction(paper_case(std::sqrt(2.9 * 5.8), 1.3)).singlet_kernel / gamma0, 0.5 * (table(2.9) + table(5.8)),
              1e-12);
}

TEST(Prediction, BreakageFractionIsTheIntegralOfTheTransferFunction) {
  const auto in = paper_case(5.8, 6.4);
  const auto s = build_prediction(in);
  const auto psi = TransferFunction::from_laws(6.4, SlopeLaw{}, OnsetVelocityLaw{});
  EXPECT_NEAR(s.breakage_fraction, breakage_fraction(RayleighImpactVelocity(s.mean_impact_velocity), psi).value, 1e-12);
  EXPECT_NEAR(s.problem.collision_breakage_fraction, s.breakage_fraction, 0.0);
  // Independent closed form (Rayleigh P_C, vbar_n = 0.936 u'): Psi = s sigma sqrt(pi/2) [erf(b) - erf(a)].
  const double sigma = 0.28 * std::sqrt(6.4 / 7.3) / std::sqrt(2.0);
  const double slope = -2.1 * std::log(6.4 / 13.0), v1 = 7.4e-4 * 6.4 * 6.4, v2 = v1 + 1.0 / slope;
  const double closed = slope * sigma * std::sqrt(M_PI / 2.0) *
                        (std::erf(v2 / (sigma * std::sqrt(2.0))) - std::erf(v1 / (sigma * std::sqrt(2.0))));
  EXPECT_NEAR(s.breakage_fraction, closed, 1e-10);
  EXPECT_NEAR(s.breakage_fraction, 0.3006, 5e-4);
  EXPECT_NEAR(*s.vc1, 7.4e-4 * 6.4 * 6.4, 1e-15);
  // Ad_n/Ad = 7.3/6.4 at St = 5.8 and p_S(7.3) = 0.4 (fig_nevent1 b).
  EXPECT_NEAR(s.impact_adhesion, 7.3, 1e-9);
  EXPECT_NEAR(s.sticking_probability, 0.4, 1e-9);
  // Stronger adhesion breaks less (fig_psi b).
  EXPECT_GT(build_prediction(paper_case(5.8, 1.3)).breakage_fraction, s.breakage_fraction);
  EXPECT_LT(build_prediction(paper_case(5.8, 12.0)).breakage_fraction, s.breakage_fraction);
}

TEST(Prediction, EmpiricalDoubletLawReproducesEqFbrVsAdn) {
  auto in = paper_case(5.8, 6.4);
  in.breakage = "empirical";
  const auto s = build_prediction(in);
  PopulationBalanceSolver solver(s.problem, FftPlanning::estimate);
  const double n1 = 150.0;
  auto n = monodisperse_distribution(in.max_size, n1);
  const auto f = solver.breakage_rate(n);
  // Early stage (singlets only): f_br(2) = 86 exp(-0.12 Ad_n) r_p^3 n(1)/tau_k exactly.
  EXPECT_NEAR(f[2], 86.0 * std::exp(-0.12 * s.impact_adhesion) * 1e-6 * n1 / s.kolmogorov_time, 1e-12 * f[2]);
  // Larger sizes: f_br(A)/G = zeta A with zeta = 0.012 Ad_n^-0.81.
  const double zeta = 0.012 * std::pow(s.impact_adhesion, -0.81);
  EXPECT_NEAR(f[10] / s.shear_rate, zeta * 10.0, 1e-12);
  EXPECT_NEAR(f[40] - f[30], 10 * zeta * s.shear_rate, 1e-12);
}

TEST(Prediction, ShearBreakageAndMechanismRatio) {
  auto in = paper_case(5.8, 6.4);
  in.shear_breakage = true;
  const auto s = build_prediction(in);
  // The paper: for its conditions f_sh/f_co << 1 (Sec. 4).
  ASSERT_TRUE(s.mechanism_ratio_log10.has_value());
  EXPECT_LT(*s.mechanism_ratio_log10, -3.0);
  EXPECT_GT(s.shear_bond_number, 1.5);
  EXPECT_EQ(s.shear_alpha, 1.8);
  EXPECT_NEAR(s.problem.fixed_breakage_rate[2], s.shear_breakage_rate, 0.0);
}

TEST(Prediction, OutsideTheFitRangeSaysSo) {
  EXPECT_THROW(build_prediction(paper_case(5.8, 13.0)), std::domain_error);
  auto in = paper_case(5.8, 20.0);
  in.breakage_fraction = 0.05;
  EXPECT_NO_THROW(build_prediction(in));
  in.breakage = "none";
  in.breakage_fraction.reset();
  EXPECT_NO_THROW(build_prediction(in));
  auto low = paper_case(0.5, 1.0);
  EXPECT_FALSE(build_prediction(low).warnings.empty());
}

TEST(Prediction, RejectsBadInputsNamingThem) {
  auto in = paper_case(5.8, 6.4);
  in.particles.radius = -1;
  EXPECT_THROW(build_prediction(in), std::invalid_argument);
  in = paper_case(5.8, 6.4);
  in.breakage = "sometimes";
  try {
    build_prediction(in);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("breakage"), std::string::npos);
  }
  in = paper_case(5.8, 6.4);
  in.sticking_probability = 1.5;
  EXPECT_THROW(build_prediction(in), std::invalid_argument);
}
