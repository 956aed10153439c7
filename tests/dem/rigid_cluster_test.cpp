// dem/rigid_cluster: the rigid-body step of a settled agglomerate against analytic motions, and the
// quasi-static bond loads against statics done by hand and against Newton's laws member by member.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include <Eigen/Eigenvalues>

#include "dem/rigid_cluster.hpp"

namespace agglo::dem {
namespace {

constexpr double kPi = 3.141592653589793;

RigidMember sphere(const Vec3& offset, double mass, double radius) {
  RigidMember m;
  m.offset = offset;
  m.mass = mass;
  m.inertia = 0.4 * mass * radius * radius;
  return m;
}

// Members of a rigid motion (V, Ω) at their offsets.
void set_rigid_velocities(std::vector<RigidMember>& body, const Vec3& v, const Vec3& omega) {
  for (RigidMember& m : body) {
    m.velocity = v + omega.cross(m.offset);
    m.angular_velocity = omega;
  }
}

// Advances the body (offsets from its centre of mass, which stays at the origin of the offsets).
RigidStepResult advance(std::vector<RigidMember>& body, const std::vector<FluidForceTerms>& terms, double dt) {
  const RigidStepResult r = rigid_step(body, terms, dt);
  for (std::size_t a = 0; a < body.size(); ++a) {
    body[a].offset = r.rotation * body[a].offset;
    body[a].force = terms[a].total_force(r.velocity + r.angular_velocity.cross(body[a].offset));
    body[a].torque = terms[a].total_torque(r.angular_velocity);
  }
  set_rigid_velocities(body, r.velocity, r.angular_velocity);
  return r;
}

Vec3 angular_momentum(const std::vector<RigidMember>& body) {
  Vec3 l = Vec3::Zero();
  for (const RigidMember& m : body) l += m.mass * m.offset.cross(m.velocity) + m.inertia * m.angular_velocity;
  return l;
}

// An asymmetric body: three unequal spheres in a triangle, centred on their centre of mass.
std::vector<RigidMember> triangle() {
  std::vector<RigidMember> body = {sphere(Vec3(0, 0, 0), 1.0, 0.01), sphere(Vec3(0.02, 0, 0), 2.0, 0.01),
                                   sphere(Vec3(0.006, 0.018, 0.004), 0.5, 0.008)};
  Vec3 centre = Vec3::Zero();
  double mass = 0.0;
  for (const RigidMember& m : body) {
    centre += m.mass * m.offset;
    mass += m.mass;
  }
  for (RigidMember& m : body) m.offset -= centre / mass;
  return body;
}

TEST(RigidStep, DoubletSpinningAboutAPrincipalAxisTurnsAtItsAngularVelocity) {
  // No forces: Ω stays constant and the axis turns by Ω t exactly (rotation about a principal axis).
  std::vector<RigidMember> body = {sphere(Vec3(-0.01, 0, 0), 1.0, 0.01), sphere(Vec3(0.01, 0, 0), 1.0, 0.01)};
  const double spin = 40.0;
  set_rigid_velocities(body, Vec3(0.3, 0, 0), Vec3(0, 0, spin));
  const std::vector<FluidForceTerms> none(2);
  const double dt = 2.5e-4;
  const int steps = 400;
  Vec3 travelled = Vec3::Zero();
  for (int k = 0; k < steps; ++k) travelled += advance(body, none, dt).displacement;
  const double angle = spin * steps * dt;  // 4 rad
  EXPECT_NEAR((body[1].offset - Vec3(0.01 * std::cos(angle), 0.01 * std::sin(angle), 0)).norm(), 0.0, 1e-14);
  EXPECT_NEAR((travelled - Vec3(0.3 * steps * dt, 0, 0)).norm(), 0.0, 1e-14);
  EXPECT_NEAR((body[0].angular_velocity - Vec3(0, 0, spin)).norm(), 0.0, 1e-10);
}

TEST(RigidStep, TorqueFreeAsymmetricBodyConservesAngularMomentumAndEnergy) {
  // Free rotation of an asymmetric top (it precesses and nutates): L exactly, the kinetic energy
  // to second order in the rotation per step.
  std::vector<RigidMember> body = triangle();
  set_rigid_velocities(body, Vec3::Zero(), Vec3(30.0, -20.0, 45.0));
  const Vec3 l0 = angular_momentum(body);
  auto energy = [&] {
    double e = 0.0;
    for (const RigidMember& m : body) e += 0.5 * m.mass * m.velocity.squaredNorm() + 0.5 * m.inertia * m.angular_velocity.squaredNorm();
    return e;
  };
  const double e0 = energy();
  const std::vector<FluidForceTerms> none(body.size());
  for (int k = 0; k < 4000; ++k) advance(body, none, 2.5e-4);  // 1 time unit, ~10 turns
  EXPECT_NEAR((angular_momentum(body) - l0).norm(), 0.0, 1e-12 * l0.norm());
  EXPECT_NEAR(energy(), e0, 1e-4 * e0);
  // The motion is not trivial: the angular velocity has moved away from its start.
  EXPECT_GT((body[0].angular_velocity - Vec3(30.0, -20.0, 45.0)).norm(), 1.0);
}

TEST(RigidStep, DragRelaxesTheBodyToTheFluidVelocityAsTheTrapezoidalRule) {
  // Members with drag beta_a = c m_a towards a uniform u (so the drag has no moment about the
  // centre of mass): dV/dt = c (u - V); the implicit step is the trapezoidal rule
  // V_n+1 = [(1 - hc) V_n + 2hc u] / (1 + hc), and V -> u (1 - e^{-ct}).
  std::vector<RigidMember> body = triangle();
  const Vec3 u(0.2, -0.1, 0.05);
  std::vector<FluidForceTerms> terms(body.size());
  double drag = 0.0, mass = 0.0;
  for (std::size_t a = 0; a < body.size(); ++a) {
    terms[a].drag_coefficient = 4.0 * body[a].mass;
    terms[a].drag_velocity = u;
    drag += terms[a].drag_coefficient;
    mass += body[a].mass;
    body[a].force = terms[a].total_force(Vec3::Zero());
  }
  const double dt = 2.5e-4, k = drag / mass, h = 0.5 * dt;
  Vec3 expected = Vec3::Zero();
  double t = 0.0;
  for (int n = 0; n < 2000; ++n) {
    const RigidStepResult r = advance(body, terms, dt);
    expected = ((1.0 - h * k) * expected + 2.0 * h * k * u) / (1.0 + h * k);
    t += dt;
    ASSERT_NEAR((r.velocity - expected).norm(), 0.0, 1e-13) << n;
  }
  EXPECT_NEAR((expected - u * (1.0 - std::exp(-k * t))).norm(), 0.0, 1e-6 * u.norm());
}

TEST(RigidStep, BodyInARotatingFluidSpinsUpToTheFluidRotation) {
  // Solid-body rotation u = W × x (vorticity 2W): the body comes to rest in the rotating frame,
  // Ω → W and V → 0, through the coupled drag terms (S, K of the implicit system: equal drag on
  // unequal masses, so S = Σ β r ≠ 0) and the drag torque. W lies along the principal axis of the
  // largest moment (about another axis a steady rotation needs the gyroscopic torque W × (J W)
  // from the drag, and Ω settles off W). The terms are held over the step with the drag target at
  // the mid-step position, as System does, while the drag acts on the end velocity: Ω then settles
  // a little behind W, by an amount that must shrink as dt does (measured: 2.6e-5 W at dt = 2.5e-4).
  std::vector<RigidMember> start = triangle();
  std::vector<double> masses, inertias;
  std::vector<Vec3> offsets;
  for (const RigidMember& m : start) {
    masses.push_back(m.mass);
    inertias.push_back(m.inertia);
    offsets.push_back(m.offset);
  }
  const Eigen::SelfAdjointEigenSolver<Mat3> principal(rigid_inertia(offsets, masses, inertias));
  const Vec3 w = 5.0 * principal.eigenvectors().col(2);
  auto lag_after = [&](double dt) {
    std::vector<RigidMember> body = start;
    std::vector<FluidForceTerms> terms(body.size());
    auto fluid_terms = [&] {
      const Mat3 half_turn = rotation_of(0.5 * dt * body[0].angular_velocity);
      for (std::size_t a = 0; a < body.size(); ++a) {
        terms[a] = FluidForceTerms{};
        terms[a].drag_coefficient = 5.0;
        terms[a].drag_velocity = w.cross(Vec3(half_turn * body[a].offset));
        terms[a].rotation_coefficient = 5.0 * 4.0 * body[a].inertia / body[a].mass;
        terms[a].rotation_target = w;
      }
    };
    fluid_terms();
    for (std::size_t a = 0; a < body.size(); ++a) {
      body[a].force = terms[a].total_force(Vec3::Zero());  // at rest
      body[a].torque = terms[a].total_torque(Vec3::Zero());
    }
    RigidStepResult r;
    const int steps = static_cast<int>(std::lround(5.0 / dt));  // 5 time units: > 20 relaxation times
    for (int n = 0; n < steps; ++n) {
      fluid_terms();
      r = advance(body, terms, dt);
    }
    EXPECT_LT(r.velocity.norm(), 1e-3 * w.norm() * 0.01) << dt;  // against W r ~ 0.05 (measured 1e-5)
    return (r.angular_velocity - w).norm() / w.norm();
  };
  const double coarse = lag_after(2.5e-4), fine = lag_after(1.25e-4);
  EXPECT_LT(coarse, 1e-4);
  EXPECT_LT(fine, 0.6 * coarse);  // at least first order towards Ω = W
}

TEST(TreeBondLoads, PulledApartDoubletCarriesTheForceAsTension) {
  // Equal and opposite forces F along the axis, nothing moving: the bond pulls each side back with F.
  std::vector<RigidMember> body = {sphere(Vec3(-0.01, 0, 0), 1.0, 0.01), sphere(Vec3(0.01, 0, 0), 1.0, 0.01)};
  const double f = 3e-4;
  body[0].force = Vec3(-f, 0, 0);
  body[1].force = Vec3(f, 0, 0);
  const std::vector<std::pair<std::uint32_t, std::uint32_t>> bonds = {{0, 1}};
  const std::vector<Vec3> contact = {Vec3::Zero()};
  const std::vector<BondLoad> loads = tree_bond_loads(body, bonds, contact);
  ASSERT_TRUE(loads[0].in_tree);
  EXPECT_NEAR(loads[0].force_on_child.dot(loads[0].normal), -f, 1e-15);  // tension
  EXPECT_NEAR((loads[0].force_on_child - loads[0].force_on_child.dot(loads[0].normal) * loads[0].normal).norm(), 0.0, 1e-18);
  EXPECT_NEAR(loads[0].moment_on_child.norm(), 0.0, 1e-18);
}

TEST(TreeBondLoads, SpinningDoubletNeedsTheCentripetalForceAndAShearedOneARollingMoment) {
  std::vector<RigidMember> body = {sphere(Vec3(-0.01, 0, 0), 2.0, 0.01), sphere(Vec3(0.01, 0, 0), 2.0, 0.01)};
  const double spin = 50.0;
  set_rigid_velocities(body, Vec3::Zero(), Vec3(0, 0, spin));
  const std::vector<std::pair<std::uint32_t, std::uint32_t>> bonds = {{0, 1}};
  const std::vector<Vec3> contact = {Vec3::Zero()};
  std::vector<BondLoad> loads = tree_bond_loads(body, bonds, contact);
  EXPECT_NEAR(loads[0].force_on_child.dot(loads[0].normal), -2.0 * spin * spin * 0.01, 1e-12);  // m Ω² r, inwards
  // Opposite transverse forces ±F e_y (a couple 2 F r): the body spins up with α = 2Fr / J, and the
  // bond carries onto member 1 the shear F − m α r and the moment about the contact point.
  body = {sphere(Vec3(-0.01, 0, 0), 2.0, 0.01), sphere(Vec3(0.01, 0, 0), 2.0, 0.01)};
  const double f = 1e-3, r = 0.01;
  body[0].force = Vec3(0, -f, 0);
  body[1].force = Vec3(0, f, 0);
  const double j = 2.0 * (2.0 * r * r + 0.4 * 2.0 * r * r);
  const double alpha = 2.0 * f * r / j;
  loads = tree_bond_loads(body, bonds, contact);
  const double sign = loads[0].normal.x();  // +1 if member 1 is the child
  const double shear = 2.0 * alpha * r - f;  // m α r − F on member 1
  EXPECT_NEAR(loads[0].force_on_child.y(), sign * shear, 1e-15);
  // Moment on member 1 about the contact point: r × G + I α − 0 with G = (0, shear) at x = r.
  EXPECT_NEAR(loads[0].moment_on_child.z(), sign * (r * shear) + 0.4 * 2.0 * r * r * alpha, 1e-17);
}

TEST(TreeBondLoads, EveryMemberOfARandomTreeObeysNewtonsLaws) {
  // A random branched agglomerate, random forces, torques and rotation: the external force plus the
  // bond forces on each member (+load from its parent bond, −load of each child bond) must equal
  // m a of the rigid motion, and likewise for the moments about the member's centre.
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const std::size_t n = 12;
  const double radius = 0.01;
  std::vector<RigidMember> body;
  std::vector<std::pair<std::uint32_t, std::uint32_t>> bonds;
  body.push_back(sphere(Vec3::Zero(), 1.0, radius));
  for (std::size_t a = 1; a < n; ++a) {
    const auto parent = static_cast<std::uint32_t>(rng() % a);
    const Vec3 direction = Vec3(u(rng), u(rng), u(rng)).normalized();
    body.push_back(sphere(body[parent].offset + 2.0 * radius * direction, 1.0 + 0.5 * u(rng), radius));
    bonds.emplace_back(parent, static_cast<std::uint32_t>(a));
  }
  double mass = 0.0;
  Vec3 centre = Vec3::Zero();
  for (const RigidMember& m : body) {
    mass += m.mass;
    centre += m.mass * m.offset;
  }
  for (RigidMember& m : body) m.offset -= centre / mass;
  set_rigid_velocities(body, Vec3(0.1, 0, 0), Vec3(u(rng), u(rng), u(rng)) * 20.0);
  for (RigidMember& m : body) {
    m.force = Vec3(u(rng), u(rng), u(rng)) * 1e-3;
    m.torque = Vec3(u(rng), u(rng), u(rng)) * 1e-5;
  }
  std::vector<Vec3> contact;
  for (const auto& [a, b] : bonds) contact.push_back(0.5 * (body[a].offset + body[b].offset));
  const std::vector<BondLoad> loads = tree_bond_loads(body, bonds, contact);
  // The rigid kinematics, computed independently here.
  Mat3 j = Mat3::Zero();
  Vec3 force = Vec3::Zero(), torque = Vec3::Zero(), l = Vec3::Zero();
  for (const RigidMember& m : body) {
    j += m.inertia * Mat3::Identity() + m.mass * (m.offset.squaredNorm() * Mat3::Identity() - m.offset * m.offset.transpose());
    force += m.force;
    torque += m.offset.cross(m.force) + m.torque;
    l += m.mass * m.offset.cross(m.velocity) + m.inertia * m.angular_velocity;
  }
  const Vec3 omega = j.partialPivLu().solve(l);
  const Vec3 alpha = j.partialPivLu().solve(Vec3(torque - omega.cross(l)));
  const Vec3 acceleration = force / mass;
  std::vector<Vec3> net_force(n), net_moment(n);
  for (std::size_t a = 0; a < n; ++a) {
    net_force[a] = body[a].force;
    net_moment[a] = body[a].torque;
  }
  for (std::size_t b = 0; b < bonds.size(); ++b) {
    ASSERT_TRUE(loads[b].in_tree);
    // Which end is the child: the normal points from the parent to it.
    const auto [p, c] = bonds[b];
    const bool c_is_child = loads[b].normal.dot(body[c].offset - body[p].offset) > 0.0;
    const std::uint32_t child = c_is_child ? c : p, parent = c_is_child ? p : c;
    const Vec3& f = loads[b].force_on_child;
    // The moment about the contact point, moved to each centre: M_x = M_c + (c - x) × F.
    net_force[child] += f;
    net_moment[child] += loads[b].moment_on_child + (contact[b] - body[child].offset).cross(f);
    net_force[parent] -= f;
    net_moment[parent] -= loads[b].moment_on_child + (contact[b] - body[parent].offset).cross(f);
  }
  for (std::size_t a = 0; a < n; ++a) {
    const Vec3& r = body[a].offset;
    const Vec3 ma = body[a].mass * (acceleration + alpha.cross(r) + omega.cross(omega.cross(r)));
    // Rounding only: |m a| reaches ~10 here (Ω² r), the moments ~1e-5.
    EXPECT_NEAR((net_force[a] - ma).norm(), 0.0, 1e-13) << a;
    EXPECT_NEAR((net_moment[a] - body[a].inertia * alpha).norm(), 0.0, 1e-15) << a;
  }
}

TEST(TreeBondLoads, ALoopClosingBondCarriesNothingInTheEstimate) {
  std::vector<RigidMember> body = {sphere(Vec3(0, 0, 0), 1, 0.01), sphere(Vec3(0.02, 0, 0), 1, 0.01),
                                   sphere(Vec3(0.01, 0.0173205, 0), 1, 0.01)};
  const std::vector<std::pair<std::uint32_t, std::uint32_t>> bonds = {{0, 1}, {1, 2}, {0, 2}};
  const std::vector<Vec3> contact = {Vec3(0.01, 0, 0), Vec3(0.015, 0.0087, 0), Vec3(0.005, 0.0087, 0)};
  const std::vector<BondLoad> loads = tree_bond_loads(body, bonds, contact);
  int in_tree = 0;
  for (const BondLoad& l : loads) in_tree += l.in_tree;
  EXPECT_EQ(in_tree, 2);
  EXPECT_THROW(tree_bond_loads(body, std::vector<std::pair<std::uint32_t, std::uint32_t>>{{0, 1}}, contact),
               std::invalid_argument);  // member 2 not connected
}

TEST(RotationOf, IsTheRotationAboutTheVectorByItsLength) {
  const Mat3 r = rotation_of(Vec3(0, 0, 0.5 * kPi));
  EXPECT_NEAR((r * Vec3(1, 0, 0) - Vec3(0, 1, 0)).norm(), 0.0, 1e-15);
  EXPECT_EQ(rotation_of(Vec3::Zero()), Mat3::Identity());
}

}  // namespace
}  // namespace agglo::dem
