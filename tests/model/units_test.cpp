// Dimensionless groups against the paper's Table 1 and run parameters.
#include <gtest/gtest.h>

#include <cmath>

#include "model/units.hpp"

using namespace agglo::model;

TEST(Units, PaperFlowDerivedScalesMatchTable1) {
  const FlowConditions flow;  // nu = 0.001, eps = 0.0105, u' = 0.28
  EXPECT_NEAR(kolmogorov_time(flow), 0.31, 0.005);     // tau_k = 0.31
  EXPECT_NEAR(kolmogorov_length(flow), 0.0175, 2e-4);  // eta = 0.0175
  // Re_lambda = u'^2 sqrt(15/(nu eps)) = 93.7 against the reported 93.0 (rounding of u', eps).
  EXPECT_NEAR(taylor_reynolds_number(flow), 93.0, 1.0);
  EXPECT_DOUBLE_EQ(mean_shear_rate(flow), 1.0 / kolmogorov_time(flow));
}

TEST(Units, ScalesAreThePapers) {
  EXPECT_DOUBLE_EQ(scales::time, 1e-4);
  EXPECT_DOUBLE_EQ(scales::density, 1.0);
  // gamma = 0.01 ... 5 J/m^2 is 0.1 ... 50 in the paper's units (Table 1).
  EXPECT_NEAR(0.01 / scales::surface_energy, 0.1, 1e-15);
  EXPECT_NEAR(5.0 / scales::surface_energy, 50.0, 1e-12);
  // nu = 1e-5 m^2/s is 0.001; eps = 1.05e4 m^2/s^3 is 0.0105.
  EXPECT_NEAR(1e-5 / scales::kinematic_viscosity, 1e-3, 1e-18);
  EXPECT_NEAR(1.05e4 / scales::dissipation, 0.0105, 1e-15);
}

TEST(Units, StokesAndAdhesionNumbersRoundTrip) {
  const FlowConditions flow;
  for (double st : {1.4, 2.9, 5.8, 12.0}) {
    ParticleProperties p;
    p.radius = 0.01;
    p.density = density_for_stokes(st, p.radius, flow);
    EXPECT_NEAR(stokes_number(p, flow), st, 1e-12 * st);
    // St = 1.4 ... 12 at r_p = 0.01 needs rho_p of about 20 ... 170 (docs/design.md §2).
    EXPECT_GT(p.density, 19.0);
    EXPECT_LT(p.density, 170.0);
    for (double ad : {0.64, 1.3, 6.4, 12.0}) {
      p.surface_energy = surface_energy_for_adhesion(ad, p.radius, p.density, flow);
      EXPECT_NEAR(adhesion_number(p, flow), ad, 1e-12 * ad);
    }
  }
}

TEST(Units, ResponseTimeIsStokesDrag) {
  // tau_p = m/(6 pi mu r_p) with m = (4/3) pi r^3 rho_p.
  const double r = 0.0125, rho = 37.0, mu = 0.001;
  const double m = 4.0 / 3.0 * M_PI * r * r * r * rho;
  EXPECT_NEAR(particle_response_time(r, rho, mu), m / (6.0 * M_PI * mu * r), 1e-15);
}

TEST(Units, ImpactAdhesionNumberUsesRmsImpactVelocity) {
  ParticleProperties p{0.01, 80.0, 0.4};
  EXPECT_NEAR(impact_adhesion_number(p, 0.2), 0.4 / (80.0 * 0.04 * 0.01), 1e-12);
  EXPECT_THROW(impact_adhesion_number(p, 0.0), std::invalid_argument);
}

TEST(Units, ValidationNamesTheField) {
  ParticleProperties p{-0.01, 80.0, 0.4};
  try {
    p.validate();
    FAIL() << "negative radius accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("radius"), std::string::npos);
  }
  FlowConditions f;
  f.dissipation = 0.0;
  EXPECT_THROW(f.validate(), std::invalid_argument);
}
