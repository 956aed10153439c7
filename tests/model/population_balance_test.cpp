// Population-balance solver against independent numbers:
// * FFT aggregation gain = direct O(N^2) sum = brute-force sum over Gamma(i,j), every kernel;
// * the integrator against closed-form solutions (model/exact_solutions.hpp: Smoluchowski 1916,
//   Golovin 1963, McLeod 1962, random scission of Montroll & Simha 1940 / Ziff & McGrady 1985,
//   Blatz & Tobolsky 1945), at tolerances an O(h) error would fail by orders of magnitude;
// * M1 + lost mass conserved to round-off with aggregation, truncation and breakage together;
// * stiff breakage (rates 1e6 times the aggregation rate): bounded, positive, right steady state;
// * the ARK4(3)6L[2]SA tableau satisfies its order conditions (catches a mistyped coefficient).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <string>

#include "model/exact_solutions.hpp"
#include "model/population_balance.hpp"

namespace agglo::model {
namespace {

std::vector<double> random_radii(std::size_t max_size, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.8, 1.2);
  std::vector<double> r(max_size + 1, 0.0);
  for (std::size_t k = 1; k <= max_size; ++k) r[k] = 0.01 * u(rng) * std::pow(static_cast<double>(k), 1.0 / 1.8);
  return r;
}

std::vector<double> random_population(std::size_t max_size, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.1, 1.0);
  std::vector<double> n(max_size + 1, 0.0);
  for (std::size_t k = 1; k <= max_size; ++k) n[k] = u(rng);
  return n;
}

// Every kernel of the registry, and sums, with O(1) rates at sizes ~1..N: random radii, but for
// sedimentation (whose settling velocity must be monotone in size) the fractal law 0.01 k^(1/1.8).
SeparableKernel kernel_by_name(const std::string& name, std::size_t max_size) {
  KernelParameters p;
  p.max_size = max_size;
  p.scale = 0.7;
  p.turbulent_prefactor = 3.0;
  if (name.find("sedimentation") != std::string::npos) {
    p.radius = [](std::size_t k) { return 0.01 * std::pow(static_cast<double>(k), 1.0 / 1.8); };
  } else {
    p.radii = random_radii(max_size, 9);
  }
  p.physics.thermal_energy = 1e-4;  // brownian: 2 kT/(3 mu) (2 + ...) ~ 1e-3
  p.physics.dynamic_viscosity = 0.1;
  p.physics.kinematic_viscosity = 0.1;
  p.physics.dissipation = 10.0;     // saffman-turner: 13 (2 R)^3 ~ 1e-5 .. 1e-1
  p.physics.shear_rate = 10.0;
  p.physics.gravity = 1e3;          // sedimentation: pi (2 R)^2 |dv| with v ~ 2e-2 k^0.44
  p.physics.primary_radius = 0.01;
  p.physics.particle_density = 100.0;
  p.physics.fluid_density = 1.0;
  return make_kernel(name, p);
}

// The registry's kernels and two sums (one with the ordered part).
std::vector<std::string> kernels_under_test() {
  auto names = kernel_keywords();
  names.push_back("brownian+turbulent");
  names.push_back("sedimentation+saffman-turner");
  return names;
}

std::vector<double> radii_of_compact_spheres(std::size_t max_size, double primary_radius) {
  std::vector<double> r(max_size + 1, 0.0);
  for (std::size_t k = 1; k <= max_size; ++k) r[k] = primary_radius * std::cbrt(static_cast<double>(k));
  return r;
}

PopulationBalanceProblem aggregation_only(SeparableKernel kernel, double sticking = 1.0) {
  PopulationBalanceProblem p;
  p.kernel = std::move(kernel);
  p.sticking_probability = sticking;
  return p;
}

std::vector<double> linear_rates(std::size_t max_size, double s) {
  std::vector<double> f(max_size + 1, 0.0);
  for (std::size_t k = 2; k <= max_size; ++k) f[k] = s * static_cast<double>(k - 1);
  return f;
}

double max_abs(const std::vector<double>& v) {
  double m = 0.0;
  for (double x : v) m = std::max(m, std::abs(x));
  return m;
}

// Norm used for FFT vs direct: max_k |g_fft - g_direct| / max_k |g_direct|.
TEST(AggregationGain, FftEqualsDirectSumForEveryKernel) {
  for (std::size_t max_size : {1000u, 4099u}) {
    for (const std::string& name : kernels_under_test()) {
      PopulationBalanceSolver solver(aggregation_only(kernel_by_name(name, max_size), 0.8), FftPlanning::estimate);
      const auto n = random_population(max_size, 17);
      std::vector<double> fft(max_size + 1), direct(max_size + 1);
      const double lost_fft = solver.aggregation_gain(n, fft, AggregationMethod::fft);
      const double lost_direct = solver.aggregation_gain(n, direct, AggregationMethod::direct);
      const double scale = max_abs(direct);
      double diff = 0.0;
      for (std::size_t k = 0; k <= max_size; ++k) diff = std::max(diff, std::abs(fft[k] - direct[k]));
      EXPECT_LT(diff / scale, 1e-12) << name << " N=" << max_size;
      EXPECT_NEAR(lost_fft, lost_direct, 1e-11 * std::abs(lost_direct)) << name;
      EXPECT_GT(lost_direct, 0.0);
    }
  }
}

TEST(AggregationGain, DirectSumEqualsBruteForceOverKernelPairs) {
  const std::size_t max_size = 150;
  for (const std::string& name : kernels_under_test()) {
    const SeparableKernel kernel = kernel_by_name(name, max_size);
    PopulationBalanceSolver solver(aggregation_only(kernel, 0.6), FftPlanning::estimate);
    const auto n = random_population(max_size, 23);
    std::vector<double> gain(max_size + 1);
    const double lost = solver.aggregation_gain(n, gain, AggregationMethod::direct);
    double lost_brute = 0.0;
    for (std::size_t k = 1; k <= max_size; ++k) {
      double g = 0.0;
      for (std::size_t i = 1; i < k; ++i) g += 0.5 * 0.6 * kernel(i, k - i) * n[i] * n[k - i];
      EXPECT_NEAR(gain[k], g, 1e-13 * std::max(g, 1e-300)) << name << " k=" << k;
    }
    for (std::size_t i = 1; i <= max_size; ++i) {
      for (std::size_t j = 1; j <= max_size; ++j) {
        if (i + j > max_size) lost_brute += 0.5 * static_cast<double>(i + j) * 0.6 * kernel(i, j) * n[i] * n[j];
      }
    }
    EXPECT_NEAR(lost, lost_brute, 1e-12 * lost_brute) << name;
  }
}

TEST(RightHandSide, RatesAddUpAndBreakageRateHasBothParts) {
  const std::size_t max_size = 300;
  PopulationBalanceProblem p = aggregation_only(kernel_by_name("turbulent", max_size), 0.4);
  p.fixed_breakage_rate = linear_rates(max_size, 0.01);
  p.collision_breakage_fraction = 0.2;
  p.fragments = make_fragment_distribution("halves");
  PopulationBalanceSolver solver(p, FftPlanning::estimate);
  const auto n = random_population(max_size, 5);
  const PopulationRates r = solver.rates(n);
  std::vector<double> dndt(max_size + 1);
  const double lost = solver.rhs(n, dndt);
  EXPECT_DOUBLE_EQ(lost, r.lost_mass_rate);
  EXPECT_EQ(r.breakage_rate[1], 0.0);
  for (std::size_t k = 1; k <= max_size; ++k) {
    const double sum = r.aggregation_gain[k] - r.aggregation_loss[k] - r.breakage_loss[k] + r.breakage_gain[k];
    EXPECT_NEAR(sum, dndt[k], 1e-12 * max_abs(dndt));
    if (k >= 2) {
      double lambda = 0.0;
      for (std::size_t j = 1; j <= max_size; ++j) lambda += p.kernel(k, j) * n[j];
      EXPECT_NEAR(r.breakage_rate[k], 0.01 * static_cast<double>(k - 1) + 0.2 * lambda, 1e-12 * lambda);
    }
  }
  const auto f = solver.breakage_rate(n);
  for (std::size_t k = 0; k <= max_size; ++k) EXPECT_DOUBLE_EQ(f[k], r.breakage_rate[k]);
}

TEST(Moments, OfAKnownVector) {
  const std::vector<double> n = {0.0, 3.0, 2.0, 1.0};
  const Moments m = compute_moments(n);
  EXPECT_DOUBLE_EQ(m.m0, 6.0);
  EXPECT_DOUBLE_EQ(m.m1, 10.0);
  EXPECT_DOUBLE_EQ(m.m2, 20.0);
  EXPECT_DOUBLE_EQ(m.mean_size, 10.0 / 6.0);
  EXPECT_DOUBLE_EQ(m.mass_mean_size, 2.0);
}

// Largest relative error over sizes where the exact n_k exceeds `floor` times its maximum (below
// that the absolute tolerance, ~1e-13 of the peak, decides the accuracy; see max_absolute_error).
double max_relative_error(const std::vector<double>& numeric, const std::function<double(std::size_t)>& exact,
                          double floor = 1e-4) {
  double peak = 0.0;
  for (std::size_t k = 1; k < numeric.size(); ++k) peak = std::max(peak, exact(k));
  double worst = 0.0;
  for (std::size_t k = 1; k < numeric.size(); ++k) {
    const double e = exact(k);
    if (e > floor * peak) worst = std::max(worst, std::abs(numeric[k] - e) / e);
  }
  return worst;
}

// max_k |n_k - exact_k| / max_k exact_k over all sizes.
double max_absolute_error(const std::vector<double>& numeric, const std::function<double(std::size_t)>& exact) {
  double peak = 0.0, worst = 0.0;
  for (std::size_t k = 1; k < numeric.size(); ++k) {
    peak = std::max(peak, exact(k));
    worst = std::max(worst, std::abs(numeric[k] - exact(k)));
  }
  return worst / peak;
}

TEST(ExactComparison, ConstantKernelMatchesSmoluchowski) {
  const std::size_t max_size = 1024;
  const double kscale = 1.0, n0 = 1.0;
  PopulationBalanceSolver solver(aggregation_only(make_constant_kernel(kscale, max_size)), FftPlanning::estimate);
  PopulationState state{0.0, monodisperse_distribution(max_size, n0), 0.0};
  IntegratorOptions options;
  options.rtol = 1e-9;
  std::vector<double> errors, absolute;
  const std::vector<double> times = {0.5, 2.0, 10.0};  // tau = 0.25, 1, 5
  const auto stats = solver.integrate(state, 10.0, options, times, [&](const PopulationState& s) {
    auto exact = [&](std::size_t k) { return constant_kernel_solution(k, s.time, kscale, n0); };
    errors.push_back(max_relative_error(s.n, exact));
    absolute.push_back(max_absolute_error(s.n, exact));
  });
  ASSERT_EQ(errors.size(), 3u);
  for (double e : errors) EXPECT_LT(e, 2e-7);
  for (double e : absolute) EXPECT_LT(e, 5e-9);
  EXPECT_TRUE(stats.completed);
  EXPECT_LT(stats.mass_error, 1e-13);
  EXPECT_NEAR(compute_moments(state.n).m0, constant_kernel_number_density(10.0, kscale, n0), 1e-9);
  EXPECT_LT(stats.accepted_steps, 400u);
}

TEST(ExactComparison, AdditiveKernelMatchesGolovin) {
  const std::size_t max_size = 2048;
  const double kscale = 1.0, n0 = 1.0, t_end = 1.0;  // T = 0.63
  PopulationBalanceSolver solver(aggregation_only(make_additive_kernel(kscale, max_size)), FftPlanning::estimate);
  PopulationState state{0.0, monodisperse_distribution(max_size, n0), 0.0};
  IntegratorOptions options;
  options.rtol = 1e-9;
  const auto stats = solver.integrate(state, t_end, options);
  auto exact = [&](std::size_t k) { return additive_kernel_solution(k, t_end, kscale, n0); };
  EXPECT_LT(max_relative_error(state.n, exact), 2e-7);
  EXPECT_LT(max_absolute_error(state.n, exact), 1e-9);
  const Moments m = compute_moments(state.n);
  EXPECT_NEAR(m.m0, additive_kernel_number_density(t_end, kscale, n0), 1e-9);
  EXPECT_NEAR(m.m2, additive_kernel_second_moment(t_end, kscale, n0), 1e-7 * m.m2);
  EXPECT_LT(stats.mass_error, 1e-13);
}

TEST(ExactComparison, ProductKernelMatchesMcLeodBeforeGelation) {
  const std::size_t max_size = 2048;
  const double kscale = 1.0, n0 = 1.0, t_end = 0.6;
  PopulationBalanceSolver solver(aggregation_only(make_product_kernel(kscale, max_size)), FftPlanning::estimate);
  PopulationState state{0.0, monodisperse_distribution(max_size, n0), 0.0};
  IntegratorOptions options;
  options.rtol = 1e-9;
  const auto stats = solver.integrate(state, t_end, options);
  auto exact = [&](std::size_t k) { return product_kernel_solution(k, t_end, kscale, n0); };
  EXPECT_LT(max_relative_error(state.n, exact), 2e-7);
  EXPECT_LT(max_absolute_error(state.n, exact), 1e-9);
  EXPECT_NEAR(compute_moments(state.n).m2, product_kernel_second_moment(t_end, kscale, n0), 1e-7);
  EXPECT_LT(stats.mass_error, 1e-13);
}

TEST(ExactComparison, LinearUniformBreakageMatchesRandomScission) {
  const std::size_t length = 400;
  const double s = 1.0, n0 = 1.0;
  PopulationBalanceProblem p = aggregation_only(make_constant_kernel(1.0, length), 0.0);  // no aggregation
  p.fixed_breakage_rate = linear_rates(length, s);
  p.fragments = make_fragment_distribution("uniform");
  PopulationBalanceSolver solver(p, FftPlanning::estimate);
  std::vector<double> n(length + 1, 0.0);
  n[length] = n0;
  PopulationState state{0.0, n, 0.0};
  IntegratorOptions options;
  options.rtol = 1e-9;
  std::vector<double> errors;
  const auto stats = solver.integrate(state, 2.0, options, {0.01, 0.1, 2.0}, [&](const PopulationState& st) {
    errors.push_back(
        max_relative_error(st.n, [&](std::size_t k) { return random_scission_solution(k, st.time, s, length, n0); }, 1e-6));
  });
  ASSERT_EQ(errors.size(), 3u);
  for (double e : errors) EXPECT_LT(e, 1e-6);
  EXPECT_LT(stats.mass_error, 1e-13);
  EXPECT_EQ(stats.negativity_rejections, 0u);
}

TEST(ExactComparison, LinearBinaryBreakageNumberDensityForEveryBinaryFragmentation) {
  const std::size_t max_size = 128;
  const double s = 0.5;
  for (const char* name : {"uniform", "halves", "erosion"}) {
    PopulationBalanceProblem p = aggregation_only(make_constant_kernel(1.0, max_size), 0.0);
    p.fixed_breakage_rate = linear_rates(max_size, s);
    p.fragments = make_fragment_distribution(name);
    PopulationBalanceSolver solver(p, FftPlanning::estimate);
    PopulationState state{0.0, random_population(max_size, 3), 0.0};
    const Moments start = compute_moments(state.n);
    IntegratorOptions options;
    options.rtol = 1e-10;
    const auto stats = solver.integrate(state, 3.0, options);
    EXPECT_NEAR(compute_moments(state.n).m0, binary_linear_breakage_number_density(3.0, s, start.m0, start.m1),
                1e-9 * start.m1)
        << name;
    EXPECT_LT(stats.mass_error, 1e-13) << name;
  }
}

TEST(ExactComparison, ConstantAggregationWithLinearBreakageFollowsRiccatiAndReachesBlatzTobolsky) {
  const std::size_t max_size = 256;
  const double kscale = 1.0, s = 0.5, n0 = 1.0;  // x = 0.38: the tail beyond N is ~1e-100
  PopulationBalanceProblem p = aggregation_only(make_constant_kernel(kscale, max_size));
  p.fixed_breakage_rate = linear_rates(max_size, s);
  p.fragments = make_fragment_distribution("uniform");
  PopulationBalanceSolver solver(p, FftPlanning::estimate);
  PopulationState state{0.0, monodisperse_distribution(max_size, n0), 0.0};
  IntegratorOptions options;
  options.rtol = 1e-9;
  std::vector<double> m0_errors;
  const auto stats = solver.integrate(state, 60.0, options, {0.3, 1.0, 3.0}, [&](const PopulationState& st) {
    m0_errors.push_back(std::abs(compute_moments(st.n).m0 - constant_linear_number_density(st.time, kscale, s, n0, n0)));
  });
  ASSERT_EQ(m0_errors.size(), 3u);
  for (double e : m0_errors) EXPECT_LT(e, 1e-8);
  auto exact = [&](std::size_t k) { return reversible_polymerization_equilibrium(k, kscale, s, n0); };
  EXPECT_LT(max_relative_error(state.n, exact), 1e-7);
  EXPECT_LT(max_absolute_error(state.n, exact), 1e-10);
  EXPECT_LT(stats.mass_error, 1e-13);
  // At equilibrium the step grows to the size of the interval: implicit breakage is not limiting.
  EXPECT_GT(stats.largest_step, 5.0);
}

TEST(StiffBreakage, LinearBreakageAMillionTimesFasterThanAggregation) {
  const std::size_t max_size = 512;
  const double kscale = 1.0, s = 1e6;
  PopulationBalanceProblem p = aggregation_only(make_constant_kernel(kscale, max_size));
  p.fixed_breakage_rate = linear_rates(max_size, s);  // up to 5e8 at k = N
  p.fragments = make_fragment_distribution("uniform");
  PopulationBalanceSolver solver(p, FftPlanning::estimate);
  // A broad start with M1 = 1, so the aggregation rate K M0 is O(1) and breakage is 1e6 faster;
  // it breaks down within ~1e-6 and then sits at the Blatz-Tobolsky equilibrium.
  PopulationState state{0.0, random_population(max_size, 8), 0.0};
  const double m1_start = compute_moments(state.n).m1;
  for (double& v : state.n) v /= m1_start;
  const double m1 = compute_moments(state.n).m1;
  IntegratorOptions options;
  options.rtol = 1e-7;
  const auto stats = solver.integrate(state, 20.0, options);
  EXPECT_TRUE(stats.completed);
  EXPECT_LT(stats.accepted_steps + stats.rejected_steps, 3000u);
  EXPECT_GE(stats.most_negative, -stats.atol);
  EXPECT_LT(stats.mass_error, 1e-13);
  for (std::size_t k = 1; k <= 3; ++k) {
    const double exact = reversible_polymerization_equilibrium(k, kscale, s, m1);
    EXPECT_NEAR(state.n[k], exact, 1e-6 * exact + stats.atol) << "k=" << k;
  }
  for (std::size_t k = 1; k <= max_size; ++k) EXPECT_TRUE(std::isfinite(state.n[k]));
}

TEST(StiffBreakage, CollisionInducedBreakageWithRareSticking) {
  // p_S = 1e-6, Psi = 1: clusters break a million times faster than they form. To first order in
  // p_S the doublet balance 1/2 p_S K n1^2 = (p_S + Psi) K M0 n2 gives the steady state.
  const std::size_t max_size = 256;
  const double ps = 1e-6;
  PopulationBalanceProblem p = aggregation_only(make_constant_kernel(1.0, max_size), ps);
  p.collision_breakage_fraction = 1.0;
  p.fragments = make_fragment_distribution("uniform");
  PopulationBalanceSolver solver(p, FftPlanning::estimate);
  PopulationState state{0.0, random_population(max_size, 4), 0.0};
  IntegratorOptions options;
  options.rtol = 1e-8;
  const auto stats = solver.integrate(state, 200.0, options);
  EXPECT_TRUE(stats.completed);
  EXPECT_LT(stats.mass_error, 1e-13);
  const Moments m = compute_moments(state.n);
  const double n2_expected = 0.5 * ps * state.n[1] * state.n[1] / ((ps + 1.0) * m.m0);
  EXPECT_NEAR(state.n[2], n2_expected, 1e-4 * n2_expected);
  EXPECT_NEAR(state.n[1], m.m1, 1e-5 * m.m1);
}

TEST(Conservation, MassPlusLostMassWithTruncationAggregationAndBreakage) {
  const std::size_t max_size = 200;
  for (const std::string& fragments : fragment_keywords()) {
    for (AggregationMethod method : {AggregationMethod::fft, AggregationMethod::direct}) {
      PopulationBalanceProblem p = aggregation_only(make_turbulent_kernel(40.0, random_radii(max_size, 2)), 0.9);
      p.fixed_breakage_rate = linear_rates(max_size, 1e-4);
      p.collision_breakage_fraction = 0.05;
      p.fragments = make_fragment_distribution(fragments);
      PopulationBalanceSolver solver(p, FftPlanning::estimate);
      PopulationState state{0.0, monodisperse_distribution(max_size, 50.0), 0.0};
      IntegratorOptions options;
      options.rtol = 1e-6;
      options.aggregation = method;
      const auto stats = solver.integrate(state, 40.0, options);
      EXPECT_LT(stats.max_mass_error, 2e-14) << fragments;
      // The test means something only if mass really leaves through the truncation.
      EXPECT_GT(state.lost_mass, 0.01 * stats.initial_mass) << fragments;
      EXPECT_GT(compute_moments(state.n).m1, 0.01 * stats.initial_mass) << fragments;
    }
  }
}

TEST(Integrator, ExtrapolatedImexEulerMatchesSmoluchowskiAndConserves) {
  const std::size_t max_size = 1024;
  PopulationBalanceProblem p = aggregation_only(make_constant_kernel(1.0, max_size));
  PopulationBalanceSolver solver(p, FftPlanning::estimate);
  PopulationState state{0.0, monodisperse_distribution(max_size, 1.0), 0.0};
  IntegratorOptions options;
  options.rtol = 1e-9;
  options.scheme = TimeScheme::imex_euler_extrapolation;
  options.extrapolation_order = 6;
  const auto stats = solver.integrate(state, 4.0, options);
  auto exact = [](std::size_t k) { return constant_kernel_solution(k, 4.0, 1.0, 1.0); };
  EXPECT_LT(max_relative_error(state.n, exact), 1e-6);
  EXPECT_LT(stats.max_mass_error, 1e-12);

  // Stiff reversible polymerisation: the same Blatz-Tobolsky equilibrium as the ARK scheme.
  PopulationBalanceProblem q = aggregation_only(make_constant_kernel(1.0, 128));
  q.fixed_breakage_rate = linear_rates(128, 1e4);
  q.fragments = make_fragment_distribution("uniform");
  PopulationBalanceSolver stiff(q, FftPlanning::estimate);
  PopulationState s2{0.0, monodisperse_distribution(128, 1.0), 0.0};
  options.rtol = 1e-8;
  const auto st2 = stiff.integrate(s2, 10.0, options);
  EXPECT_TRUE(st2.completed);
  for (std::size_t k = 1; k <= 2; ++k) {
    const double e = reversible_polymerization_equilibrium(k, 1.0, 1e4, 1.0);
    EXPECT_NEAR(s2.n[k], e, 1e-6 * e + st2.atol) << k;
  }
  EXPECT_LT(st2.max_mass_error, 1e-12);
}

TEST(Integrator, ExplicitGslPathAgreesWithImexOnANonStiffProblem) {
  const std::size_t max_size = 100;
  PopulationBalanceProblem p = aggregation_only(make_turbulent_kernel(2.0, random_radii(max_size, 6)), 0.7);
  p.collision_breakage_fraction = 0.3;
  p.fixed_breakage_rate = linear_rates(max_size, 0.002);
  p.fragments = make_fragment_distribution("erosion");
  PopulationBalanceSolver solver(p, FftPlanning::estimate);
  PopulationState imex{0.0, monodisperse_distribution(max_size, 30.0), 0.0};
  PopulationState rk8{imex};
  IntegratorOptions options;
  options.rtol = 1e-10;
  const auto a = solver.integrate(imex, 5.0, options);
  options.scheme = TimeScheme::explicit_rk8pd;
  const auto b = solver.integrate(rk8, 5.0, options);
  EXPECT_TRUE(a.completed && b.completed);
  double scale = max_abs(imex.n), diff = 0.0;
  for (std::size_t k = 1; k <= max_size; ++k) diff = std::max(diff, std::abs(imex.n[k] - rk8.n[k]));
  EXPECT_LT(diff / scale, 1e-8);
  EXPECT_NEAR(imex.lost_mass, rk8.lost_mass, 1e-8 * a.initial_mass);
  EXPECT_GT(b.rhs_evaluations, 0u);
  EXPECT_GE(solver.occupied_bound(), occupied_size(rk8.n));  // what output callbacks may rely on
}

TEST(Integrator, ErrorFallsWithToleranceFasterThanFirstOrder) {
  // Constant kernel, tau = 2: error at rtol 1e-4 vs 1e-8. A 4th-order method with error control
  // gains ~4 decades; the check asks for 3.
  const std::size_t max_size = 512;
  auto run = [&](double rtol) {
    PopulationBalanceSolver solver(aggregation_only(make_constant_kernel(1.0, max_size)), FftPlanning::estimate);
    PopulationState state{0.0, monodisperse_distribution(max_size, 1.0), 0.0};
    IntegratorOptions options;
    options.rtol = rtol;
    const auto stats = solver.integrate(state, 4.0, options);
    return std::make_pair(max_relative_error(state.n, [](std::size_t k) { return constant_kernel_solution(k, 4.0, 1.0, 1.0); }),
                          stats.accepted_steps);
  };
  const auto coarse = run(1e-4), fine = run(1e-8);
  EXPECT_LT(fine.first, 1e-3 * coarse.first);
  EXPECT_LT(fine.first, 1e-6);
  // Steps grow like rtol^(-1/4): 1e4 in tolerance, ~10x in steps (not 1e4x as for first order).
  EXPECT_LT(fine.second, 30 * coarse.second);
}

TEST(Integrator, OutputTimesProgressStopAndExactRestart) {
  const std::size_t max_size = 256;
  PopulationBalanceProblem p = aggregation_only(make_additive_kernel(0.5, max_size));
  p.fixed_breakage_rate = linear_rates(max_size, 0.05);
  p.fragments = make_fragment_distribution("halves");
  PopulationBalanceSolver solver(p, FftPlanning::estimate);
  IntegratorOptions options;
  options.rtol = 1e-8;

  PopulationState full{0.0, monodisperse_distribution(max_size, 1.0), 0.0};
  std::vector<double> seen;
  solver.integrate(full, 3.0, options, {3.0, 0.0, 1.5, 1.0, 7.0}, [&](const PopulationState& s) { seen.push_back(s.time); });
  ASSERT_EQ(seen.size(), 4u);  // 7.0 lies outside [0, 3]
  EXPECT_EQ(seen[0], 0.0);
  EXPECT_EQ(seen[1], 1.0);
  EXPECT_EQ(seen[2], 1.5);
  EXPECT_EQ(seen[3], 3.0);

  PopulationState part{0.0, monodisperse_distribution(max_size, 1.0), 0.0};
  std::size_t calls = 0;
  const auto stopped = solver.integrate(part, 3.0, options, {}, {}, [&](const IntegrationProgress& pr) {
    ++calls;
    return pr.time < 1.2;
  });
  EXPECT_TRUE(stopped.stopped_by_callback);
  EXPECT_FALSE(stopped.completed);
  EXPECT_GE(part.time, 1.2);
  EXPECT_LT(part.time, 3.0);
  EXPECT_EQ(calls, stopped.accepted_steps);
  const auto resumed = solver.integrate(part, 3.0, options);
  EXPECT_TRUE(resumed.completed);
  double diff = 0.0;
  for (std::size_t k = 1; k <= max_size; ++k) diff = std::max(diff, std::abs(full.n[k] - part.n[k]));
  EXPECT_LT(diff, 1e-7 * max_abs(full.n));
}

TEST(Integrator, LargestSizeClassesRunAtOneHundredThousand) {
  const std::size_t max_size = 100000;
  PopulationBalanceProblem p = aggregation_only(make_turbulent_kernel(1.0, max_size, [](std::size_t k) {
    return 0.01 * std::pow(static_cast<double>(k), 1.0 / 1.8);
  }), 0.5);
  p.collision_breakage_fraction = 0.1;
  p.fragments = make_fragment_distribution("uniform");
  PopulationBalanceSolver solver(p, FftPlanning::estimate);
  PopulationState state{0.0, monodisperse_distribution(max_size, 1e4), 0.0};
  IntegratorOptions options;
  options.rtol = 1e-6;
  const auto stats = solver.integrate(state, 0.05, options);
  EXPECT_TRUE(stats.completed);
  EXPECT_LT(stats.max_mass_error, 1e-13);
  EXPECT_EQ(stats.rejected_steps, 0u);
  // The step is set by the physics (collision time 1/lambda_1 ~ 0.25), not by the loss rate of the
  // largest sizes (~3.5e5 here): a few tens of steps, not thousands.
  EXPECT_LT(stats.accepted_steps, 60u);
  EXPECT_GT(compute_moments(state.n).mean_size, 1.002);
  // Sizes far beyond the distribution stay exactly empty (no FFT noise seeded there).
  EXPECT_EQ(state.n[max_size], 0.0);
}

// ---- The standard kernels against independent numbers ----

TEST(StandardKernels, EqualRadiiGiveTheConstantKernelExactSolution) {
  // With every radius equal to R the Brownian, laminar-shear and Saffman-Turner kernels are the
  // constants 8 k_B T/(3 mu), (4/3) G (2R)^3 and (8 pi/15)^(1/2) (eps/nu)^(1/2) (2R)^3: each run
  // must follow Smoluchowski's n_k(t) (whole FFT path, four basis vectors, time integration).
  const std::size_t max_size = 512;
  const double radius = 0.3, n0 = 2.0;
  const std::vector<double> radii(max_size + 1, radius);
  const double kt = 0.09, mu = 0.2, g = 0.5, eps = 0.8, nu = 0.1;
  const std::vector<std::pair<SeparableKernel, double>> cases = {
      {make_brownian_kernel(kt, mu, radii), 8.0 * kt / (3.0 * mu)},
      {make_shear_kernel(g, radii), 4.0 / 3.0 * g * std::pow(2.0 * radius, 3)},
      {make_saffman_turner_kernel(eps, nu, radii), std::sqrt(8.0 * M_PI / 15.0 * eps / nu) * std::pow(2.0 * radius, 3)},
  };
  for (const auto& [kernel, k0] : cases) {
    PopulationBalanceSolver solver(aggregation_only(kernel), FftPlanning::estimate);
    PopulationState state{0.0, {0.0, n0}, 0.0};
    IntegratorOptions options;
    options.rtol = 1e-9;
    const double t_end = 4.0 / (k0 * n0);  // tau = K n0 t/2 = 2
    const auto stats = solver.integrate(state, t_end, options);
    state.n.resize(max_size + 1, 0.0);  // compare every size, also those the solver never reached
    auto exact = [&](std::size_t k) { return constant_kernel_solution(k, t_end, k0, n0); };
    EXPECT_LT(max_relative_error(state.n, exact), 2e-7) << kernel.name();
    EXPECT_NEAR(compute_moments(state.n).m0, constant_kernel_number_density(t_end, k0, n0), 1e-8 * n0) << kernel.name();
    EXPECT_LT(stats.mass_error, 1e-13) << kernel.name();
  }
}

TEST(StandardKernels, BrownianSelfPreservingDistributionHasTheKnownGeometricStandardDeviation) {
  // Continuum Brownian coagulation of compact spheres (R ~ k^(1/3)) forgets its monodisperse start
  // and approaches the self-preserving size distribution, whose geometric standard deviation of
  // the radius is sigma_g = 1.44-1.45 (Friedlander & Wang 1966, J. Colloid Interface Sci. 22, 126;
  // sectional solutions: 1.445, Vemury & Pratsinis 1995, J. Aerosol Sci. 26, 175). (The lognormal
  // moment method gives 1.32, Lee 1983: an approximation, not the discrete equation's answer.)
  const std::size_t max_size = 1 << 15;
  std::vector<double> radii(max_size + 1, 0.0);
  for (std::size_t k = 1; k <= max_size; ++k) radii[k] = std::cbrt(static_cast<double>(k));
  PopulationBalanceSolver solver(aggregation_only(make_brownian_kernel(1.5, 1.0, radii)), FftPlanning::estimate);
  PopulationState state{0.0, {0.0, 1.0}, 0.0};
  IntegratorOptions options;
  options.rtol = 1e-6;
  std::vector<double> sigma, mean;
  solver.integrate(state, 64.0, options, {32.0, 64.0}, [&](const PopulationState& s) {
    double m0 = 0.0, m1 = 0.0, l1 = 0.0, l2 = 0.0;
    for (std::size_t k = 1; k < s.n.size(); ++k) {
      const double lr = std::log(radii[k]);
      m0 += s.n[k];
      m1 += static_cast<double>(k) * s.n[k];
      l1 += s.n[k] * lr;
      l2 += s.n[k] * lr * lr;
    }
    l1 /= m0;
    sigma.push_back(std::exp(std::sqrt(l2 / m0 - l1 * l1)));
    mean.push_back(m1 / m0);
  });
  ASSERT_EQ(sigma.size(), 2u);
  EXPECT_GT(mean[1], 100.0);  // far from the monodisperse start
  EXPECT_NEAR(sigma[1], 1.445, 0.005);
  EXPECT_NEAR(sigma[0], sigma[1], 3e-3);  // self-preserving: no longer changing
  EXPECT_LT(state.lost_mass, 1e-12);      // the tail never reached N
}

TEST(StandardKernels, ShearKernelInitialRateIsSmoluchowskisOrthokineticRate) {
  // Monodisperse spheres of radius r in laminar shear G: dN/dt = -(4/pi) G phi N at t = 0,
  // phi = N (4/3) pi r^3 the volume fraction (Smoluchowski 1917; e.g. Elimelech et al., Particle
  // Deposition and Aggregation, 1995, eq. 6.23).
  const std::size_t max_size = 64;
  const double r = 0.02, g = 3.0, n0 = 50.0;
  PopulationBalanceSolver solver(aggregation_only(make_shear_kernel(g, radii_of_compact_spheres(max_size, r))));
  std::vector<double> n = monodisperse_distribution(max_size, n0), dndt(max_size + 1);
  solver.rhs(n, dndt);
  double dm0 = 0.0;
  for (double x : dndt) dm0 += x;
  const double phi = n0 * 4.0 / 3.0 * M_PI * r * r * r;
  EXPECT_NEAR(dm0, -4.0 / M_PI * g * phi * n0, 1e-12 * std::abs(dm0));
}

TEST(StandardKernels, DifferentialSedimentationOfTwoSizesFormsOnlyTheirSum) {
  // Sizes 1 and 8 only. Equal sizes settle alike and never meet: the only gain is at size 9, at
  // the rate pi (R_1 + R_8)^2 |v_1 - v_8| n_1 n_8 with Stokes velocities (numbers by hand below).
  const std::size_t max_size = 40;
  KernelParameters p;
  p.max_size = max_size;
  p.radius = [](std::size_t k) { return 1e-5 * std::cbrt(static_cast<double>(k)); };  // compact: R_8 = 2e-5 m
  p.physics.gravity = 9.81;
  p.physics.dynamic_viscosity = 1.8e-5;
  p.physics.primary_radius = 1e-5;
  p.physics.particle_density = 2000.0;
  p.physics.fluid_density = 1.2;
  // v_1 = (2/9)(1998.8)(9.81)(1e-10)/1.8e-5 = 0.0242077 m/s; v_8 = 4 v_1 (R^2 scaling);
  // Gamma(1,8) = pi (3e-5)^2 (3 v_1) = 2.0533688e-10 m^3/s.
  const double gamma18 = 2.0533688e-10;
  const SeparableKernel kernel = make_kernel("sedimentation", p);
  EXPECT_NEAR(kernel(1, 8), gamma18, 1e-7 * gamma18);
  EXPECT_EQ(kernel(8, 8), 0.0);
  PopulationBalanceSolver solver(aggregation_only(kernel));
  std::vector<double> n(max_size + 1, 0.0), fft(max_size + 1), direct(max_size + 1);
  n[1] = 3e9;
  n[8] = 1e9;
  solver.rhs(n, fft, AggregationMethod::fft);
  solver.rhs(n, direct, AggregationMethod::direct);
  const double rate = kernel(1, 8) * n[1] * n[8];
  for (std::size_t k = 1; k <= max_size; ++k) {
    const double expected = k == 9 ? rate : (k == 1 || k == 8 ? -rate : 0.0);
    EXPECT_NEAR(fft[k], expected, 1e-9 * rate) << k;
    EXPECT_NEAR(direct[k], expected, 1e-9 * rate) << k;
  }
}

// ---- Cost follows the occupied sizes ----

TEST(OccupiedSizes, ResultsDoNotDependOnTheLargestTrackedSizeAndTheStateGrowsOnlyAsNeeded) {
  // The default prediction's kernel and breakage, N = 1024 vs N = 2^20: the distribution occupies
  // ~100 sizes, so both runs must agree to round-off, and a state that starts as {0, n0} must
  // stay short (the solver lengthens it as sizes fill, never to N+1).
  auto problem = [](std::size_t max_size) {
    KernelParameters kp;  // radii computed on first use, as `agglo predict` does
    kp.max_size = max_size;
    kp.turbulent_prefactor = 0.9;
    kp.radius = [](std::size_t k) { return k == 1 ? 0.01 : 0.01 * std::pow(static_cast<double>(k) / 1.3, 1.0 / 1.8); };
    PopulationBalanceProblem p = aggregation_only(make_kernel("turbulent", kp), 0.4);
    p.collision_breakage_fraction = 0.2;
    p.fragments = make_fragment_distribution("uniform");
    return p;
  };
  const double n0 = 161.0, t_end = 40.0;
  PopulationBalanceSolver small(problem(1024)), large(problem(1 << 20));
  PopulationState a{0.0, monodisperse_distribution(1024, n0), 0.0};
  PopulationState b{0.0, {0.0, n0}, 0.0};
  const auto sa = small.integrate(a, t_end);
  const auto sb = large.integrate(b, t_end);
  EXPECT_EQ(sa.accepted_steps, sb.accepted_steps);
  ASSERT_LT(b.n.size(), 1024u);
  EXPECT_GE(b.n.size(), occupied_size(a.n) + 1);
  EXPECT_LE(occupied_size(b.n), large.occupied_bound());
  EXPECT_GT(occupied_size(a.n), 40u);  // the distribution did grow
  const double scale = max_abs(a.n);
  for (std::size_t k = 1; k <= 1024; ++k) {
    const double nb = k < b.n.size() ? b.n[k] : 0.0;
    EXPECT_NEAR(a.n[k], nb, 1e-12 * scale) << k;
  }
  EXPECT_LT(sb.max_mass_error, 1e-13);
}

TEST(Validation, BadProblemsAndOptionsAreRejectedByName) {
  auto expect_message = [](const std::function<void()>& f, const std::string& fragment) {
    try {
      f();
      FAIL() << "accepted: " << fragment;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    }
  };
  const std::size_t max_size = 10;
  expect_message([&] { PopulationBalanceSolver(aggregation_only(make_constant_kernel(1, max_size), 1.5)); }, "sticking_probability");
  expect_message([&] {
    auto p = aggregation_only(make_constant_kernel(1, max_size));
    p.collision_breakage_fraction = -0.1;
    PopulationBalanceSolver{p};
  }, "collision_breakage_fraction");
  expect_message([&] {
    auto p = aggregation_only(make_constant_kernel(1, max_size));
    p.fixed_breakage_rate.assign(5, 0.0);
    PopulationBalanceSolver{p};
  }, "fixed_breakage_rate size");
  expect_message([&] {
    auto p = aggregation_only(make_constant_kernel(1, max_size));
    p.fixed_breakage_rate.assign(max_size + 1, 1.0);
    p.fragments = make_fragment_distribution("uniform");
    PopulationBalanceSolver{p};
  }, "fixed_breakage_rate[0]");
  expect_message([&] {
    auto p = aggregation_only(make_constant_kernel(1, max_size));
    p.collision_breakage_fraction = 0.5;
    PopulationBalanceSolver{p};
  }, "fragments");
  expect_message([&] { PopulationBalanceSolver{PopulationBalanceProblem{}}; }, "kernel");
  PopulationBalanceSolver solver(aggregation_only(make_constant_kernel(1, max_size)));
  PopulationState state{0.0, monodisperse_distribution(max_size, 1.0), 0.0};
  IntegratorOptions options;
  options.rtol = 0.0;
  expect_message([&] { solver.integrate(state, 1.0, options); }, "rtol");
  expect_message([&] { solver.integrate(state, -1.0); }, "t_end");
  PopulationState wrong{0.0, std::vector<double>(max_size + 2, 0.0), 0.0};  // shorter is allowed, longer is not
  expect_message([&] { solver.integrate(wrong, 1.0); }, "PopulationState.n length");
  PopulationState none{0.0, {}, 0.0};
  expect_message([&] { solver.integrate(none, 1.0); }, "PopulationState.n length");
  PopulationState negative{0.0, monodisperse_distribution(max_size, 1.0), 0.0};
  negative.n[3] = -0.5;
  expect_message([&] { solver.integrate(negative, 1.0); }, "PopulationState.n[3]");
}

TEST(Tableau, Ark436SatisfiesOrderConditionsIncludingCoupling) {
  const AdditiveTableau& t = ark436l2sa_tableau();
  const std::size_t s = t.stages;
  const std::vector<std::vector<double>>* tables[2] = {&t.explicit_a, &t.implicit_a};
  for (int which = 0; which < 2; ++which) {
    const auto& a = *tables[which];
    for (std::size_t i = 0; i < s; ++i) {
      double row = 0.0;
      for (std::size_t j = 0; j < s; ++j) row += a[i][j];
      EXPECT_NEAR(row, t.c[i], 1e-15) << "row sum " << i;
    }
  }
  auto dot = [&](const std::vector<double>& w, const std::vector<double>& v) {
    double r = 0.0;
    for (std::size_t i = 0; i < s; ++i) r += w[i] * v[i];
    return r;
  };
  auto mul = [&](const std::vector<std::vector<double>>& a, const std::vector<double>& v) {
    std::vector<double> r(s, 0.0);
    for (std::size_t i = 0; i < s; ++i)
      for (std::size_t j = 0; j < s; ++j) r[i] += a[i][j] * v[j];
    return r;
  };
  auto pow_c = [&](int p) {
    std::vector<double> r(s);
    for (std::size_t i = 0; i < s; ++i) r[i] = std::pow(t.c[i], p);
    return r;
  };
  const std::vector<double> one(s, 1.0);
  for (const auto* weights : {&t.b, &t.b_hat}) {
    const auto& b = *weights;
    const bool main = weights == &t.b;
    EXPECT_NEAR(dot(b, one), 1.0, 1e-15);
    EXPECT_NEAR(dot(b, t.c), 0.5, 1e-15);
    EXPECT_NEAR(dot(b, pow_c(2)), 1.0 / 3.0, 1e-15);
    for (int x = 0; x < 2; ++x) EXPECT_NEAR(dot(b, mul(*tables[x], t.c)), 1.0 / 6.0, 1e-15);
    if (!main) continue;
    EXPECT_NEAR(dot(b, pow_c(3)), 0.25, 1e-15);
    for (int x = 0; x < 2; ++x) {
      std::vector<double> cac(s);
      const auto ac = mul(*tables[x], t.c);
      for (std::size_t i = 0; i < s; ++i) cac[i] = t.c[i] * ac[i];
      EXPECT_NEAR(dot(b, cac), 1.0 / 8.0, 1e-15);
      EXPECT_NEAR(dot(b, mul(*tables[x], pow_c(2))), 1.0 / 12.0, 1e-15);
      for (int y = 0; y < 2; ++y) EXPECT_NEAR(dot(b, mul(*tables[x], mul(*tables[y], t.c))), 1.0 / 24.0, 1e-15);
    }
  }
}

}  // namespace
}  // namespace agglo::model
