// Assembly of a prediction (model/prediction.hpp) against independent numbers: Saffman & Turner's
// published kernel constant, the initial balance of a monodisperse start, the constant-kernel
// Smoluchowski solution, conservation of primary particles, the closed form of Psi for a Rayleigh
// P_C, eq_fbr_vs_adn and eq_fbr_vs_A written out, and published (Ad, Ad_n) pairs.
#include <gtest/gtest.h>

#include <cmath>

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

// Independent numbers: Saffman & Turner's published zero-inertia kernel 1.294 (2 r_p)^3
// (epsilon/nu)^(1/2) times the paper's measured Gamma(1,1)/Gamma_0 = 11.1 at St = 5.8 (Sec. 3.2),
// given as an input, and the balance of a monodisperse start: at t = 0 only singlets collide,
// (1/2) Gamma(1,1) n0^2 collisions per volume and time, each sticking with p_S removes two singlets
// and makes one doublet: dn(1)/dt = -p_S Gamma(1,1) n0^2, dn(2)/dt = +p_S Gamma(1,1) n0^2 / 2.
// A singlet meets a doublet at Gamma(1,2) = Gamma(1,1) (1 + R_g(2)/r_p)^2/4 (eq_gamma with R_ij =
// R_g(i) + R_g(j)), R_g(2) = r_p (2/1.3)^(1/1.8) (D_f = 1.8, k_f = 1.3).
TEST(Prediction, InitialRatesOfAMonodisperseStart) {
  auto in = paper_case(5.8, 6.4);
  in.kernel_ratio = 11.1;
  in.sticking_probability = 0.3;
  const auto s = build_prediction(in);
  const FlowConditions flow;
  const double gamma11 = 11.1 * 1.294 * 8e-6 * std::sqrt(flow.dissipation / flow.viscosity);
  EXPECT_NEAR(s.singlet_kernel / gamma11, 1.0, 5e-4);
  const double r2 = std::pow(2.0 / 1.3, 1.0 / 1.8);
  EXPECT_NEAR(s.singlet_doublet_ratio, (1 + r2) * (1 + r2) / 4.0, 1e-12);
  PopulationBalanceSolver solver(s.problem, FftPlanning::estimate);
  const double n0 = in.primary_number_density;
  const auto r = solver.rates(monodisperse_distribution(in.max_size, n0));
  EXPECT_NEAR(r.collision_rate / (0.5 * gamma11 * n0 * n0), 1.0, 5e-4);
  EXPECT_NEAR(r.dndt[1] / (-0.3 * gamma11 * n0 * n0), 1.0, 5e-4);
  EXPECT_NEAR(r.dndt[2] / (0.15 * gamma11 * n0 * n0), 1.0, 5e-4);
  for (std::size_t k = 3; k < r.dndt.size(); ++k) EXPECT_EQ(r.dndt[k], 0.0) << k;
}

// Independent number: the constant-kernel solution of Smoluchowski (1916), written out here: with
// kernel K, sticking probability p, no breakage and n_k(0) = n0 delta_k1, tau = p K n0 t/2 gives
// N(t) = n0/(1 + tau) and n_k(t) = n0 tau^(k-1)/(1 + tau)^(k+1). The prediction assembled with the
// constant kernel and integrated must follow it; the mass sum_k k n_k stays n0.
// Gamma(1,1) at another r_p and the same St (fig_rpnpscaling: the approach velocity of inertial
// particles does not depend on their size, so Gamma(1,1) ∝ r_p^2, the collision area): halving r_p
// (rho_p x 4 keeps St) quarters Gamma(1,1). With --kernel-ratio given at that r_p, the ratio is
// taken as it is, and Gamma(1,1) follows Gamma_0 ∝ r_p^3 (Saffman & Turner).
// (model/turbulent_collision.hpp: the ratio goes with u' tau_eta / r_p, beta = 2.)
TEST(Prediction, SingletKernelScalesAsTheCollisionAreaAtFixedStokes) {
  const auto in = paper_case(5.8, 6.4);
  auto half = in;
  half.particles.radius = 0.005;
  half.particles.density = 4.0 * in.particles.density;
  const auto a = build_prediction(in), b = build_prediction(half);
  EXPECT_NEAR(b.stokes, a.stokes, 1e-12 * a.stokes);
  EXPECT_NEAR(b.singlet_kernel / a.singlet_kernel, 0.25, 1e-12);
  EXPECT_NEAR(b.kernel_ratio / a.kernel_ratio, 2.0, 1e-12);
  EXPECT_DOUBLE_EQ(a.kernel_radius_factor, 1.0);
  auto given = in, given_half = half;
  given.kernel_ratio = given_half.kernel_ratio = 11.1;
  EXPECT_NEAR(build_prediction(given_half).singlet_kernel / build_prediction(given).singlet_kernel, 0.125, 1e-12);
  EXPECT_EQ(build_prediction(given_half).kernel_radius_factor, 1.0);
  // The approach velocity scales with u': twice u' at the same tau_eta (and St) doubles
  // Gamma(1,1), which Gamma_0 does not see, so the ratio doubles too.
  auto faster = in;
  faster.flow.u_rms = 2.0 * in.flow.u_rms;
  const auto f = build_prediction(faster);
  EXPECT_NEAR(f.stokes, a.stokes, 1e-12 * a.stokes);
  EXPECT_NEAR(f.singlet_kernel / a.singlet_kernel, 2.0, 1e-12);
}

TEST(Prediction, ConstantKernelFollowsSmoluchowski) {
  auto in = paper_case(5.8, 6.4);
  in.kernel = "constant";
  in.kernel_scale = 0.01;
  in.sticking_probability = 0.5;
  in.breakage = "none";
  const auto s = build_prediction(in);
  PopulationBalanceSolver solver(s.problem, FftPlanning::estimate);
  const double n0 = in.primary_number_density;
  PopulationState state{0.0, monodisperse_distribution(in.max_size, n0), 0.0};
  IntegratorOptions io;
  io.rtol = 1e-9;
  const std::vector<double> times{1.0, 2.5, 5.0};
  std::size_t seen = 0;
  solver.integrate(state, times.back(), io, times, [&](const PopulationState& st) {
    const double tau = 0.5 * 0.5 * 0.01 * n0 * st.time;
    const auto m = compute_moments(st.n);
    EXPECT_NEAR(m.m0 / (n0 / (1.0 + tau)), 1.0, 1e-6) << st.time;
    EXPECT_NEAR((m.m1 + st.lost_mass) / n0, 1.0, 1e-10) << st.time;
    for (std::size_t k : {1u, 2u, 5u, 20u}) {
      const double exact = n0 * std::pow(tau, static_cast<double>(k) - 1.0) / std::pow(1.0 + tau, static_cast<double>(k) + 1.0);
      EXPECT_NEAR(st.n[k] / exact, 1.0, 1e-5) << st.time << " k=" << k;
    }
    ++seen;
  });
  EXPECT_EQ(seen, times.size());
}

// Conservation law: with the turbulent kernel and collision breakage the primary particles are
// conserved, sum_k k n_k + the mass that left through the largest size = n0, at every output time.
TEST(Prediction, TurbulentPredictionConservesPrimaryParticles) {
  auto in = paper_case(5.8, 1.3);
  in.max_size = 64;  // small: what grows beyond it is counted as lost
  const auto s = build_prediction(in);
  ASSERT_GT(s.breakage_fraction, 0.0);
  PopulationBalanceSolver solver(s.problem, FftPlanning::estimate);
  const double n0 = in.primary_number_density;
  PopulationState state{0.0, monodisperse_distribution(in.max_size, n0), 0.0};
  IntegratorOptions io;
  io.rtol = 1e-8;
  const std::vector<double> times{10.0, 100.0, 400.0};
  solver.integrate(state, times.back(), io, times, [&](const PopulationState& st) {
    const auto m = compute_moments(st.n);
    EXPECT_NEAR((m.m1 + st.lost_mass) / n0, 1.0, 1e-10) << st.time;
    EXPECT_LE(m.m0, m.m1 * (1 + 1e-12)) << st.time;  // every agglomerate holds at least one primary particle
  });
}

TEST(Prediction, BreakageFractionIsTheIntegralOfTheTransferFunction) {
  const auto in = paper_case(5.8, 6.4);
  const auto s = build_prediction(in);
  EXPECT_NEAR(s.problem.collision_breakage_fraction, s.breakage_fraction, 0.0);
  // Independent closed form (Rayleigh P_C, vbar_n = 0.936 u'): Psi = s sigma sqrt(pi/2) [erf(b) - erf(a)].
  const double sigma = 0.28 * std::sqrt(6.4 / 7.3) / std::sqrt(2.0);
  const double slope = -2.1 * std::log(6.4 / 13.0), v1 = 7.4e-4 * 6.4 * 6.4, v2 = v1 + 1.0 / slope;
  const double closed = slope * sigma * std::sqrt(M_PI / 2.0) *
                        (std::erf(v2 / (sigma * std::sqrt(2.0))) - std::erf(v1 / (sigma * std::sqrt(2.0))));
  EXPECT_NEAR(s.breakage_fraction, closed, 1e-10);
  EXPECT_NEAR(s.breakage_fraction, 0.3006, 5e-4);
  EXPECT_NEAR(*s.vc1, 7.4e-4 * 6.4 * 6.4, 1e-15);
  // Published pairs the vbar_n table was not built from (it uses Ad = 6.4 -> Ad_n = 7.3): fig_nevent1 a,
  // St = 5.8, Ad = 0.64 has Ad_n = 0.73, where N_S is "nearly zero" (p_S < 0.05, Sec. 3.1).
  const auto weak = build_prediction(paper_case(5.8, 0.64));
  EXPECT_NEAR(weak.impact_adhesion, 0.73, 0.005);
  EXPECT_LT(weak.sticking_probability, 0.05);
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
