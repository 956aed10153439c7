// Separable kernels: the expansion reproduces the closed-form kernel at every pair, the O(N)
// collision frequency equals the O(N^2) sum, the standard kernels have their textbook values and
// limits, sums are sums, and bad parameters are rejected by name.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>
#include <string>

#include "model/kernel.hpp"
#include "model/turbulent_collision.hpp"
#include "model/units.hpp"

namespace agglo::model {
namespace {

std::vector<double> random_radii(std::size_t max_size, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.5, 3.0);
  std::vector<double> r(max_size + 1, 0.0);
  for (std::size_t k = 1; k <= max_size; ++k) r[k] = u(rng) * std::pow(static_cast<double>(k), 1.0 / 1.8);
  return r;
}

// O(1) physical inputs so that every kernel's terms are of similar size.
KernelPhysics test_physics() {
  KernelPhysics p;
  p.thermal_energy = 0.6;
  p.dynamic_viscosity = 0.9;
  p.kinematic_viscosity = 0.8;
  p.dissipation = 1.1;
  p.shear_rate = 0.7;
  p.gravity = 2.0;
  p.primary_radius = 0.5;
  p.particle_density = 5.0;
  p.fluid_density = 1.0;
  return p;
}

// Random radii for every kernel but sedimentation, whose settling velocity must be monotone:
// there the fractal law R(k) = 0.5 k^(1/1.8).
KernelParameters test_parameters(const std::string& name, std::size_t n, unsigned seed) {
  KernelParameters p;
  p.max_size = n;
  p.scale = 1.7;
  p.turbulent_prefactor = 1.3;
  p.physics = test_physics();
  if (name.find("sedimentation") != std::string::npos) {
    p.radius = [](std::size_t k) { return 0.5 * std::pow(static_cast<double>(k), 1.0 / 1.8); };
  } else {
    p.radii = random_radii(n, seed);
  }
  return p;
}

TEST(TurbulentKernel, SeparableExpansionEqualsTwoPiRSquaredFormulaAtEveryPair) {
  const std::size_t n = 60;
  const auto radii = random_radii(n, 3);
  const double prefactor = 2.0 * M_PI * 0.37 * 1.9;  // 2 pi <|w_r|> g
  const SeparableKernel kernel = make_turbulent_kernel(prefactor, radii);
  EXPECT_EQ(kernel.max_size(), n);
  EXPECT_EQ(kernel.basis_count(), 3u);
  for (std::size_t i = 1; i <= n; ++i) {
    for (std::size_t j = 1; j <= n; ++j) {
      const double r = radii[i] + radii[j];
      const double expected = prefactor * r * r;
      EXPECT_NEAR(kernel(i, j), expected, 1e-14 * expected) << i << "," << j;
      EXPECT_DOUBLE_EQ(turbulent_kernel_value(prefactor, radii[i], radii[j]), expected);
    }
  }
}

TEST(TurbulentKernel, FunctionConstructorMatchesFractalRadii) {
  // R_g(1) = r_p, R_g(i) = r_p (i/k_f)^(1/D_f): the lead's law, here only as an input.
  const double rp = 0.01, kf = 1.3, df = 1.8;
  auto radius = [&](std::size_t i) { return i == 1 ? rp : rp * std::pow(static_cast<double>(i) / kf, 1.0 / df); };
  const SeparableKernel kernel = make_turbulent_kernel(5.0, 40, radius);
  EXPECT_NEAR(kernel(1, 1), 5.0 * 4.0 * rp * rp, 1e-18);
  const double r2 = radius(2), r7 = radius(7);
  EXPECT_NEAR(kernel(2, 7), 5.0 * (r2 + r7) * (r2 + r7), 1e-15);
}

TEST(VerificationKernels, ConstantAdditiveProductValues) {
  const std::size_t n = 30;
  const SeparableKernel c = make_constant_kernel(2.5, n);
  const SeparableKernel a = make_additive_kernel(0.5, n);
  const SeparableKernel p = make_product_kernel(0.25, n);
  for (std::size_t i = 1; i <= n; ++i) {
    for (std::size_t j = 1; j <= n; ++j) {
      EXPECT_DOUBLE_EQ(c(i, j), 2.5);
      EXPECT_DOUBLE_EQ(a(i, j), 0.5 * static_cast<double>(i + j));
      EXPECT_DOUBLE_EQ(p(i, j), 0.25 * static_cast<double>(i * j));
    }
  }
}

TEST(SeparableKernel, CollisionFrequencyEqualsDirectSum) {
  const std::size_t n = 200;
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<double> dens(n + 1, 0.0);
  for (std::size_t k = 1; k <= n; ++k) dens[k] = u(rng) * std::exp(-0.02 * static_cast<double>(k));
  auto names = kernel_keywords();
  names.push_back("brownian+turbulent");
  names.push_back("sedimentation+shear+constant");
  for (const std::string& name : names) {
    const SeparableKernel kernel = make_kernel(name, test_parameters(name, n, 5));
    std::vector<double> lambda(n + 1);
    kernel.collision_frequency(dens, lambda);
    EXPECT_EQ(lambda[0], 0.0);
    for (std::size_t k = 1; k <= n; ++k) {
      double direct = 0.0;
      for (std::size_t j = 1; j <= n; ++j) direct += kernel(k, j) * dens[j];
      EXPECT_NEAR(lambda[k], direct, 1e-13 * direct) << name << " k=" << k;
    }
  }
}

TEST(SeparableKernel, ScaledMultipliesEveryEntry) {
  const SeparableKernel k = make_additive_kernel(1.0, 10).scaled(0.3);
  EXPECT_DOUBLE_EQ(k(3, 4), 0.3 * 7.0);
}

TEST(KernelRegistry, KnowsTheEightKeywordsAndRejectsOthersByName) {
  const auto names = kernel_keywords();
  ASSERT_EQ(names.size(), 8u);
  for (const char* expected :
       {"turbulent", "brownian", "shear", "saffman-turner", "sedimentation", "constant", "additive", "product"}) {
    EXPECT_NE(std::find(names.begin(), names.end(), expected), names.end()) << expected;
  }
  for (const char* bad : {"bogus", "brownian+bogus", "brownian+brownian", "brownian+", ""}) {
    try {
      (void)make_kernel(bad, test_parameters("brownian", 10, 1));
      FAIL() << "accepted: " << bad;
    } catch (const std::invalid_argument& e) {
      const std::string message = e.what();
      EXPECT_TRUE(message.find("allowed are") != std::string::npos || message.find("appears twice") != std::string::npos)
          << bad << ": " << message;
    }
  }
  KernelParameters p = test_parameters("turbulent", 10, 1);
  p.radii.assign(5, 1.0);
  EXPECT_THROW((void)make_kernel("turbulent", p), std::invalid_argument);
  p.radii.clear();  // neither a table nor a function
  EXPECT_THROW((void)make_kernel("shear", p), std::invalid_argument);
  EXPECT_NO_THROW((void)make_kernel("constant", p));  // size-independent kernels need no radii
}

TEST(StandardKernels, SeparableExpansionsEqualTheirFormulasAtEveryPair) {
  const std::size_t n = 50;
  const KernelPhysics ph = test_physics();
  const auto radii = random_radii(n, 8);
  const SeparableKernel brownian = make_brownian_kernel(ph.thermal_energy, ph.dynamic_viscosity, radii);
  const SeparableKernel shear = make_shear_kernel(ph.shear_rate, radii);
  const SeparableKernel st = make_saffman_turner_kernel(ph.dissipation, ph.kinematic_viscosity, radii);
  std::vector<double> v(n + 1, 0.0);  // any monotone velocities
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> step(0.0, 0.3);
  for (std::size_t k = 1; k <= n; ++k) v[k] = v[k - 1] + step(rng);
  const SeparableKernel sedimentation = make_sedimentation_kernel(radii, v);
  EXPECT_TRUE(sedimentation.has_ordered_part());
  EXPECT_FALSE(brownian.has_ordered_part());
  for (std::size_t i = 1; i <= n; ++i) {
    for (std::size_t j = 1; j <= n; ++j) {
      const double ri = radii[i], rj = radii[j];
      const double b = 2.0 * ph.thermal_energy / (3.0 * ph.dynamic_viscosity) * (1.0 / ri + 1.0 / rj) * (ri + rj);
      const double g = 4.0 / 3.0 * ph.shear_rate * std::pow(ri + rj, 3);
      const double s = std::sqrt(8.0 * M_PI * ph.dissipation / (15.0 * ph.kinematic_viscosity)) * std::pow(ri + rj, 3);
      const double d = M_PI * (ri + rj) * (ri + rj) * std::abs(v[i] - v[j]);
      EXPECT_NEAR(brownian(i, j), b, 1e-13 * b) << i << "," << j;
      EXPECT_NEAR(shear(i, j), g, 1e-13 * g) << i << "," << j;
      EXPECT_NEAR(st(i, j), s, 1e-13 * s) << i << "," << j;
      // The expansion of the ordered part cancels where v_i ~ v_j: absolute, on the kernel's scale.
      EXPECT_NEAR(sedimentation(i, j), d, 1e-13 * M_PI * std::pow(ri + rj, 2) * v[n]) << i << "," << j;
      EXPECT_DOUBLE_EQ(brownian_kernel_value(ph.thermal_energy, ph.dynamic_viscosity, ri, rj), b);
      EXPECT_DOUBLE_EQ(shear_kernel_value(ph.shear_rate, ri, rj), g);
      EXPECT_NEAR(saffman_turner_kernel_value(ph.dissipation, ph.kinematic_viscosity, ri, rj), s, 1e-15 * s);
      EXPECT_DOUBLE_EQ(sedimentation_kernel_value(ri, rj, v[i], v[j]), d);
    }
  }
}

TEST(StandardKernels, BrownianEqualSizesIsTheConstantKernelEightKTOverThreeMu) {
  // Air at 300 K: 8 k_B T / (3 mu) = 8 * 1.380649e-23 * 300 / (3 * 1.8e-5) = 6.13622e-16 m^3/s
  // (by hand), for any size as long as both partners have the same radius.
  for (double r : {1e-8, 1e-6, 3e-5}) {
    const SeparableKernel k = make_brownian_kernel(boltzmann_constant * 300.0, 1.8e-5, std::vector<double>(11, r));
    EXPECT_NEAR(k(3, 7), 6.13622e-16, 1e-5 * 6.13622e-16) << r;
  }
  // Unequal sizes collide faster: (1/R_i + 1/R_j)(R_i + R_j) >= 4, = 4.5 for R_j = 2 R_i.
  const SeparableKernel k = make_brownian_kernel(1.0, 1.0, {0.0, 1.0, 2.0});
  EXPECT_NEAR(k(1, 2) / k(1, 1), 4.5 / 4.0, 1e-15);
}

TEST(StandardKernels, SaffmanTurnerHasTheirPrefactorAndIsThePapersZeroInertiaKernel) {
  // Saffman & Turner 1956: N = 1.294 (r1 + r2)^3 (eps/nu)^(1/2) n1 n2, 1.294 = (8 pi/15)^(1/2).
  const double eps = 0.0105, nu = 0.001, r = 0.01;
  const SeparableKernel k = make_saffman_turner_kernel(eps, nu, {0.0, r, 2 * r});
  EXPECT_NEAR(k(1, 2) / (std::pow(3 * r, 3) * std::sqrt(eps / nu)), 1.294, 5e-4);
  FlowConditions flow;
  flow.dissipation = eps;
  flow.viscosity = nu;
  EXPECT_NEAR(k(1, 1), zero_inertia_kernel(r, flow), 1e-14 * k(1, 1));
}

TEST(StandardKernels, StokesSettlingVelocityOfATenMicronSphere) {
  // d = 10 um, rho_p = 1000 kg/m^3 in air (mu = 1.81e-5 Pa s), g = 9.81, buoyancy neglected:
  // v = rho_p d^2 g / (18 mu) = 1000 * 1e-10 * 9.81 / (18 * 1.81e-5) = 3.0110e-3 m/s (by hand;
  // Hinds, Aerosol Technology, lists 3.06e-3 m/s with the slip correction 1.016).
  const double v = stokes_settling_velocity(1.0, 5e-6, 5e-6, 1000.0, 0.0, 9.81, 1.81e-5);
  EXPECT_NEAR(v, 3.0110e-3, 1e-6);
  // k compact primaries (R = r_p k^(1/3)) settle like one sphere of that radius.
  const double r8 = 5e-6 * 2.0;
  EXPECT_NEAR(stokes_settling_velocity(8.0, 5e-6, r8, 1000.0, 0.0, 9.81, 1.81e-5),
              stokes_settling_velocity(1.0, r8, r8, 1000.0, 0.0, 9.81, 1.81e-5), 1e-15);
  // Buoyancy: a particle as dense as the fluid does not settle.
  EXPECT_EQ(stokes_settling_velocity(3.0, 1e-6, 2e-6, 1.2, 1.2, 9.81, 1.8e-5), 0.0);
}

TEST(StandardKernels, RegistrySedimentationUsesStokesVelocitiesAndRejectsNonMonotoneOnes) {
  const std::size_t n = 30;
  KernelParameters p = test_parameters("sedimentation", n, 1);
  const SeparableKernel k = make_kernel("sedimentation", p);
  const KernelPhysics& ph = p.physics;
  auto v = [&](std::size_t i) {
    return stokes_settling_velocity(static_cast<double>(i), ph.primary_radius, p.radius(i), ph.particle_density, ph.fluid_density,
                                    ph.gravity, ph.dynamic_viscosity);
  };
  for (std::size_t i : {1u, 2u, 7u, 30u}) {
    for (std::size_t j : {1u, 5u, 29u}) {
      const double expected = sedimentation_kernel_value(p.radius(i), p.radius(j), v(i), v(j));
      EXPECT_NEAR(k(i, j), expected, 1e-12 * (expected + 1.0)) << i << "," << j;
    }
  }
  EXPECT_EQ(k(4, 4), 0.0);
  // R(1) = 0.1, R(k) = k^(1/2) for k >= 2: v(k) ~ k/R(k) = 10, 1.4, 1.7, ..., 5.5 is not monotone.
  p.radius = [](std::size_t i) { return i == 1 ? 0.1 : std::sqrt(static_cast<double>(i)); };
  try {
    const SeparableKernel bad = make_kernel("sedimentation", p);
    (void)bad(n, 1);  // the velocities are checked as they are computed
    FAIL() << "a non-monotone settling velocity was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("not monotone"), std::string::npos) << e.what();
  }
  std::vector<double> radii(4, 1.0), velocities = {0.0, 1.0, 3.0, 2.0};
  EXPECT_THROW((void)make_sedimentation_kernel(radii, velocities), std::invalid_argument);
}

TEST(KernelSums, EqualTheSumOfTheirPartsAndShareBasisTables) {
  const std::size_t n = 40;
  const KernelParameters p = test_parameters("brownian+turbulent+saffman-turner", n, 3);
  const SeparableKernel sum = make_kernel("brownian+turbulent+saffman-turner", p);
  const SeparableKernel b = make_kernel("brownian", p), t = make_kernel("turbulent", p), s = make_kernel("saffman-turner", p);
  EXPECT_EQ(sum.name(), "brownian+turbulent+saffman-turner");
  // {1, R, 1/R} + {1, R, R^2} + {1, R, R^2, R^3}: five distinct tables, not ten.
  EXPECT_EQ(sum.basis_count(), 5u);
  for (std::size_t i = 1; i <= n; i += 3) {
    for (std::size_t j = 1; j <= n; j += 4) {
      const double expected = b(i, j) + t(i, j) + s(i, j);
      EXPECT_NEAR(sum(i, j), expected, 1e-13 * expected) << i << "," << j;
    }
  }
  const std::vector<std::string> parts = parse_kernel_expression("shear+constant");
  ASSERT_EQ(parts.size(), 2u);
  EXPECT_EQ(parts[0], "shear");
  EXPECT_EQ(parts[1], "constant");
}

TEST(SizeTables, KernelTablesAreComputedOnlyAsFarAsTheyAreUsed) {
  // A kernel for a million sizes whose radii come from a function costs nothing until used.
  auto calls = std::make_shared<std::size_t>(0);
  KernelParameters p;
  p.max_size = 1'000'000;
  p.turbulent_prefactor = 1.0;
  p.radius = [calls](std::size_t i) {
    ++*calls;
    return std::pow(static_cast<double>(i), 1.0 / 1.8);
  };
  const SeparableKernel k = make_kernel("turbulent", p);
  EXPECT_LT(*calls, 2000u);
  EXPECT_NEAR(k(3, 5), std::pow(std::pow(3.0, 1 / 1.8) + std::pow(5.0, 1 / 1.8), 2), 1e-12);
  EXPECT_LT(k.basis_table(1)->computed(), 5000u);
  EXPECT_LT(*calls, 5000u);
  (void)k.basis(1, 100000);
  EXPECT_GE(k.basis_table(1)->computed(), 100001u);
  EXPECT_LT(k.basis_table(1)->computed(), 300000u);
  // The eager form evaluates every radius at once (the function may refer to locals).
  std::size_t eager = 0;
  (void)make_turbulent_kernel(1.0, 5000, [&](std::size_t i) {
    ++eager;
    return static_cast<double>(i);
  });
  EXPECT_EQ(eager, 5000u);
}

TEST(SeparableKernel, CollisionFrequencyOverTheOccupiedSizesAndTailWeights) {
  // n occupied up to 60 of N = 200: lambda up to 150 from O(150) work equals the full sum, and
  // beyond the occupied sizes lambda_k = sum_m w_m phi_m(k) with w = (C + D) mu.
  const std::size_t n = 200, support = 60, up_to = 150;
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(0.1, 1.0);
  std::vector<double> dens(n + 1, 0.0);
  for (std::size_t k = 1; k <= support; ++k) dens[k] = u(rng);
  for (const std::string name : {"turbulent", "sedimentation", "brownian+sedimentation"}) {
    const SeparableKernel kernel = make_kernel(name, test_parameters(name, n, 6));
    std::vector<double> lambda(n + 1, -1.0);
    kernel.collision_frequency(dens, lambda, support, up_to);
    const std::vector<double> w = kernel.tail_weights(kernel.basis_moments(dens, support));
    for (std::size_t k = 1; k <= n; ++k) {
      double direct = 0.0;
      for (std::size_t j = 1; j <= n; ++j) direct += kernel(k, j) * dens[j];
      if (k <= up_to) {
        EXPECT_NEAR(lambda[k], direct, 1e-12 * direct) << name << " k=" << k;
      } else {
        EXPECT_EQ(lambda[k], -1.0) << "touched above up_to";
      }
      if (k > support) {
        double tail = 0.0;
        for (std::size_t m = 0; m < kernel.basis_count(); ++m) tail += w[m] * kernel.basis(m, k)[k];
        EXPECT_NEAR(tail, direct, 1e-12 * direct) << name << " k=" << k;
      }
    }
  }
}

TEST(KernelValidation, BadParametersNameThemselves) {
  try {
    (void)make_constant_kernel(-1.0, 10);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("kernel scale K"), std::string::npos);
  }
  std::vector<double> radii(11, 1.0);
  radii[4] = -0.1;
  try {
    (void)make_turbulent_kernel(1.0, radii);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("R_g(4)"), std::string::npos);
  }
  EXPECT_THROW((void)make_turbulent_kernel(0.0, std::vector<double>(11, 1.0)), std::invalid_argument);
  EXPECT_THROW((void)make_product_kernel(1.0, 0), std::invalid_argument);
  // Asymmetric coefficient matrix.
  std::vector<double> one(6, 1.0), two(6, 2.0);
  EXPECT_THROW(SeparableKernel("bad", {one, two}, {0.0, 1.0, 2.0, 0.0}), std::invalid_argument);
  EXPECT_THROW(SeparableKernel("bad", {one, std::vector<double>(5, 1.0)}, {0.0, 1.0, 1.0, 0.0}), std::invalid_argument);
}

}  // namespace
}  // namespace agglo::model
