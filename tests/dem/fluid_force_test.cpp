// Fluid forces on a particle: the formulas against independent numbers, and the dynamics they
// produce (drag and torque relaxation) against the analytic solutions.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "dem/fluid_force.hpp"
#include "dem/system.hpp"

namespace agglo::dem {
namespace {

constexpr double pi = std::numbers::pi;

TEST(DiFelice, ExponentAndFactor) {
  // zeta = 3.7 - 0.65 exp(-(1.5 - ln Re)^2 / 2): its minimum 3.05 at Re = e^1.5.
  EXPECT_NEAR(di_felice_exponent(std::exp(1.5)), 3.05, 1e-14);
  EXPECT_NEAR(di_felice_exponent(1.0), 3.7 - 0.65 * std::exp(-1.125), 1e-14);
  EXPECT_NEAR(di_felice_exponent(100.0), 3.7 - 0.65 * std::exp(-0.5 * std::pow(1.5 - std::log(100.0), 2)), 1e-14);
  EXPECT_NEAR(di_felice_exponent(1e-3), 3.7, 1e-6);  // Stokes limit
  EXPECT_EQ(di_felice_exponent(0.0), 3.7);
  EXPECT_EQ(di_felice_factor(0.0, 1.0), 1.0);
  EXPECT_NEAR(di_felice_factor(1e-9, 0.5), 1.0, 1e-8);
  EXPECT_NEAR(di_felice_factor(0.1, 1.0), std::pow(0.9, 1.0 - (3.7 - 0.65 * std::exp(-1.125))), 1e-14);
  EXPECT_GT(di_felice_factor(0.3, 0.1), 2.0);  // crowding raises the drag: 0.7^-2.7 = 2.62
  EXPECT_THROW(di_felice_factor(1.0, 1.0), std::invalid_argument);
  EXPECT_THROW(di_felice_factor(-0.1, 1.0), std::invalid_argument);
}

TEST(FluidForceFormulas, StokesDragAndTorque) {
  const double mu = 0.001, d = 0.02;
  const Vec3 f = stokes_drag_force(mu, d, Vec3(1, 0, 0), Vec3(0, 2, 0));
  EXPECT_NEAR(f.x(), -3 * pi * mu * d, 1e-16);
  EXPECT_NEAR(f.y(), 6 * pi * mu * d, 1e-16);
  const Vec3 m = drag_torque(mu, d, Vec3(0, 0, 3), Vec3(0, 0, 2));
  EXPECT_NEAR(m.z(), -pi * mu * d * d * d * 2.0, 1e-20);
}

TEST(FluidForceFormulas, SaffmanLiftPushesALaggingParticleToTheFasterFluid) {
  // Simple shear u = G y e_x (vorticity -G e_z); at y > 0 a particle at rest lags the fluid.
  const double G = 3.0, nu = 0.001, rho = 1.0, a = 0.01;
  const SimpleShearFlow shear(G);
  const FluidSample s = shear.sample(Vec3(0, 0.2, 0));
  const Vec3 lag = saffman_lift_force(rho, nu, 2 * a, Vec3::Zero(), s.velocity, s.vorticity);
  EXPECT_GT(lag.y(), 0.0);
  EXPECT_NEAR(lag.x(), 0.0, 1e-18);
  // Saffman (1965): 6.46 mu a^2 |u - v| (G / nu)^(1/2).
  EXPECT_NEAR(lag.y(), 6.46 * rho * nu * a * a * 0.6 * std::sqrt(G / nu), 1e-3 * lag.y());
  // A particle leading the fluid is pushed to the slower side.
  const Vec3 lead = saffman_lift_force(rho, nu, 2 * a, Vec3(1.0, 0, 0), s.velocity, s.vorticity);
  EXPECT_LT(lead.y(), 0.0);
  EXPECT_EQ(saffman_lift_force(rho, nu, 2 * a, Vec3(1, 0, 0), Vec3::Zero(), Vec3::Zero()), Vec3::Zero());
  // Mei's correction: 1 in the Saffman limit, below 1 at finite Re_p.
  EXPECT_NEAR(mei_saffman_correction(1e-9, 1.0), 1.0, 1e-6);
  EXPECT_LT(mei_saffman_correction(5.0, 1.0), 1.0);
  EXPECT_NEAR(mei_saffman_correction(50.0, 10.0), 0.0524 * std::sqrt(0.5 * 10.0 / 50.0 * 50.0), 1e-14);
}

TEST(FluidForceFormulas, MagnusLiftFollowsSpinCrossRelativeVelocity) {
  const double rho = 1.0, a = 0.01;
  // Backspin (Omega = +e_z for motion along +x) lifts along +y; topspin pushes down.
  const Vec3 back = magnus_lift_force(rho, 2 * a, Vec3(2, 0, 0), Vec3::Zero(), Vec3(0, 0, 5), Vec3::Zero());
  EXPECT_NEAR(back.y(), pi * a * a * a * rho * 5 * 2, 1e-18);  // Rubinow & Keller: pi a^3 rho Omega V
  EXPECT_NEAR(back.x(), 0.0, 1e-20);
  const Vec3 top = magnus_lift_force(rho, 2 * a, Vec3(2, 0, 0), Vec3::Zero(), Vec3(0, 0, -5), Vec3::Zero());
  EXPECT_LT(top.y(), 0.0);
  // Direction (Omega - omega/2) × (v - u) in general; no lift when co-rotating with the fluid.
  const Vec3 omega_p(1, 2, 3), v(0.3, -0.1, 0.2), u(-0.2, 0.4, 0.1), w(0.4, -0.6, 1.0);
  const Vec3 f = magnus_lift_force(rho, 2 * a, v, u, omega_p, w);
  const Vec3 dir = (omega_p - 0.5 * w).cross(v - u);
  EXPECT_NEAR(f.normalized().dot(dir.normalized()), 1.0, 1e-12);
  EXPECT_NEAR(magnus_lift_force(rho, 2 * a, v, u, 0.5 * w, w).norm(), 0.0, 1e-20);
}

TEST(FluidForceModel, RegistryAndComposition) {
  const FluidProperties fluid;
  EXPECT_THROW(make_fluid_force_law("no-such-law", fluid), std::invalid_argument);
  EXPECT_THROW(FluidForceModel({"stokes-drag", "di-felice-drag"}, fluid), std::invalid_argument);
  EXPECT_THROW(FluidForceModel({"magnus-lift", "magnus-lift"}, fluid), std::invalid_argument);
  for (const auto& k : fluid_force_law_keywords()) EXPECT_EQ(make_fluid_force_law(k, fluid)->keyword(), k);
  const FluidForceModel model(paper_fluid_force_laws(), fluid);
  FluidForceInput in{Vec3(0.1, 0, 0), Vec3(0, 0, 1), 0.01, 0.05, SimpleShearFlow(2.0).sample(Vec3(0, 0.1, 0))};
  const FluidForceTerms t = model.evaluate(in);
  const double d = 0.02, re = d * (in.velocity - in.fluid.velocity).norm() / fluid.viscosity;
  const Vec3 expected = stokes_drag_force(fluid.viscosity, d, in.velocity, in.fluid.velocity, di_felice_factor(0.05, re)) +
                        saffman_lift_force(1.0, fluid.viscosity, d, in.velocity, in.fluid.velocity, in.fluid.vorticity) +
                        magnus_lift_force(1.0, d, in.velocity, in.fluid.velocity, in.angular_velocity, in.fluid.vorticity);
  EXPECT_NEAR((t.total_force(in.velocity) - expected).norm(), 0.0, 1e-15);
  EXPECT_NEAR((t.total_torque(in.angular_velocity) -
               drag_torque(fluid.viscosity, d, in.angular_velocity, in.fluid.vorticity)).norm(), 0.0, 1e-18);
}

TEST(VolumeFraction, IsolatedDoubletAndLens) {
  const PeriodicBox box(1.0);
  Particles p;
  const double r = 0.01;
  p.add(Vec3(0.5, 0.5, 0.5), Vec3::Zero(), Vec3::Zero(), r, 50);
  p.add(Vec3(0.5 + 2 * r, 0.5, 0.5), Vec3::Zero(), Vec3::Zero(), r, 50);
  p.add(Vec3(0.1, 0.1, 0.1), Vec3::Zero(), Vec3::Zero(), r, 50);
  const auto phi = local_volume_fraction(p, box, 4.0);
  EXPECT_NEAR(phi[0], 1.0 / 63.0, 1e-14);  // the partner lies wholly inside the sampling sphere
  EXPECT_NEAR(phi[1], 1.0 / 63.0, 1e-14);
  EXPECT_EQ(phi[2], 0.0);
  // The lens volume is continuous at both ends of the partial-overlap range.
  EXPECT_NEAR(sphere_intersection_volume(4 * r, r, 3 * r * (1 + 1e-12)), sphere_volume(r), 1e-12 * sphere_volume(r));
  EXPECT_NEAR(sphere_intersection_volume(4 * r, r, 5 * r * (1 - 1e-9)), 0.0, 1e-12 * sphere_volume(r));
  // Two equal spheres a radius apart share 5/16 of their volume.
  EXPECT_NEAR(sphere_intersection_volume(1.0, 1.0, 1.0), 5.0 / 16.0 * sphere_volume(1.0), 1e-14);
}

TEST(FluidField, AnalyticFieldsAndQ) {
  const SolidBodyRotation rot(Vec3(0, 0, 2), Vec3::Zero());
  const FluidSample s = rot.sample(Vec3(1, 0, 0));
  EXPECT_NEAR((s.velocity - Vec3(0, 2, 0)).norm(), 0.0, 1e-15);
  EXPECT_NEAR((s.vorticity - Vec3(0, 0, 4)).norm(), 0.0, 1e-15);
  EXPECT_NEAR(q_criterion(s.velocity_gradient), 4.0, 1e-14);  // Q = |Omega|^2 for rotation
  EXPECT_NEAR(q_criterion(SimpleShearFlow(3.0).sample(Vec3::Zero()).velocity_gradient), 0.0, 1e-14);
  const FluidSample sh = SimpleShearFlow(3.0).sample(Vec3(0, 2, 0));
  EXPECT_NEAR((sh.vorticity - Vec3(0, 0, -3)).norm(), 0.0, 1e-15);
  // Taylor-Green: the gradient is the derivative of the velocity (central difference).
  const TaylorGreenFlow tg(0.5, 2.0);
  const Vec3 x(0.3, 1.1, 2.0);
  const double h = 1e-6;
  const FluidSample t = tg.sample(x);
  for (int b = 0; b < 3; ++b) {
    Vec3 e = Vec3::Zero();
    e[b] = h;
    const Vec3 du = (tg.sample(x + e).velocity - tg.sample(x - e).velocity) / (2 * h);
    for (int a = 0; a < 3; ++a) EXPECT_NEAR(t.velocity_gradient(a, b), du[a], 1e-8);
  }
  EXPECT_NEAR(t.velocity_gradient.trace(), 0.0, 1e-14);
}

SystemParameters fluid_only(const std::vector<std::string>& laws) {
  SystemParameters p;
  p.fluid_forces = laws;
  return p;
}

TEST(FluidDynamics, DragRelaxesToTheFluidVelocityWithTauP) {
  SystemParameters params = fluid_only({"stokes-drag"});
  System dem(params);
  const double r = 0.01, rho = 20.0, mu = params.fluid.dynamic_viscosity();
  const Vec3 u(0.3, -0.1, 0.2);
  dem.add_particle(Vec3(1, 1, 1), Vec3::Zero(), Vec3::Zero(), r, rho);
  dem.set_fluid_field(std::make_shared<UniformFlow>(u));
  const double tau_p = 2 * rho * r * r / (9 * mu);
  for (const double t_end : {0.25 * tau_p, tau_p, 2.0 * tau_p}) {
    dem.advance_to(t_end);
    const Vec3 exact = u * (1.0 - std::exp(-dem.time() / tau_p));
    EXPECT_NEAR((dem.particles().velocity[0] - exact).norm(), 0.0, 1e-7 * u.norm()) << "t = " << dem.time();
  }
  // Position: x0 + u (t - tau_p (1 - e^{-t/tau_p})).
  const double t = dem.time();
  const Vec3 x = PeriodicBox().wrap(Vec3(1, 1, 1) + u * (t - tau_p * (1 - std::exp(-t / tau_p))));
  EXPECT_NEAR((dem.particles().position[0] - x).norm(), 0.0, 1e-7);  // O(dt^2) trajectory error
  // The impulse the fluid gave equals the momentum gained (exactly, for the two-way coupling).
  const Vec3 impulse = dem.fluid_impulse()[0];
  EXPECT_NEAR((impulse - dem.particles().mass[0] * dem.particles().velocity[0]).norm(), 0.0,
              1e-12 * impulse.norm());
}

TEST(FluidDynamics, DragTorqueRelaxesToHalfTheVorticity) {
  SystemParameters params = fluid_only({"stokes-drag", "drag-torque"});
  System dem(params);
  const double r = 0.01, rho = 50.0, mu = params.fluid.dynamic_viscosity();
  const Vec3 centre(2, 2, 2), rotation(0, 0, 0.8);  // vorticity 2 × rotation
  dem.add_particle(centre, Vec3::Zero(), Vec3::Zero(), r, rho);
  dem.set_fluid_field(std::make_shared<SolidBodyRotation>(rotation, centre));
  const double tau_r = rho * r * r / (15 * mu);  // I / (pi mu d^3)
  dem.advance_to(tau_r);
  const Vec3 exact = rotation * (1 - std::exp(-dem.time() / tau_r));
  EXPECT_NEAR((dem.particles().angular_velocity[0] - exact).norm(), 0.0, 1e-7 * rotation.norm());
  EXPECT_NEAR((dem.particles().position[0] - centre).norm(), 0.0, 1e-14);  // u = 0 on the axis
}

TEST(FluidDynamics, ImplicitDragIsStableForTinyResponseTimes) {
  // tau_p = 4.4e-5 < dt_P / 5: an explicit Euler kick would blow up, the trapezoidal one relaxes.
  System dem(fluid_only({"stokes-drag"}));
  dem.add_particle(Vec3(1, 1, 1), Vec3(1, 0, 0), Vec3::Zero(), 1e-4, 20.0);
  dem.set_fluid_field(std::make_shared<UniformFlow>(Vec3(0, 0.2, 0)));
  dem.advance_to(0.05);
  EXPECT_NEAR((dem.particles().velocity[0] - Vec3(0, 0.2, 0)).norm(), 0.0, 1e-6);
}

}  // namespace
}  // namespace agglo::dem
