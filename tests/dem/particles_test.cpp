// Particle state, periodic box and random seeding without overlap.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <stdexcept>

#include "dem/particles.hpp"

namespace agglo::dem {
namespace {

TEST(PeriodicBox, WrapsIntoTheBoxAndTakesTheMinimumImage) {
  const PeriodicBox box(2.0);
  EXPECT_DOUBLE_EQ(box.wrap(2.5), 0.5);
  EXPECT_DOUBLE_EQ(box.wrap(-0.5), 1.5);
  EXPECT_DOUBLE_EQ(box.wrap(4.0), 0.0);
  EXPECT_LT(box.wrap(-1e-18), 2.0);  // never returns L itself
  const Vec3 d = box.separation(Vec3(0.1, 1.9, 1.0), Vec3(1.9, 0.1, 1.2));
  EXPECT_NEAR(d.x(), -0.2, 1e-15);
  EXPECT_NEAR(d.y(), 0.2, 1e-15);
  EXPECT_NEAR(d.z(), 0.2, 1e-15);
  EXPECT_THROW(PeriodicBox(0.0), std::invalid_argument);
  EXPECT_NEAR(PeriodicBox().length(), 2.0 * std::numbers::pi, 1e-15);
}

TEST(Particles, MassAndMomentOfInertiaOfSpheres) {
  Particles p;
  p.add(Vec3(1, 1, 1), Vec3(1, 0, 0), Vec3::Zero(), 0.01, 50.0);
  EXPECT_NEAR(p.mass[0], 4.0 / 3.0 * std::numbers::pi * 1e-6 * 50.0, 1e-18);
  EXPECT_NEAR(p.inertia[0], 0.4 * p.mass[0] * 1e-4, 1e-22);
  EXPECT_NEAR(p.linear_momentum().x(), p.mass[0], 1e-18);
  EXPECT_THROW(p.add(Vec3::Zero(), Vec3::Zero(), Vec3::Zero(), -0.01, 50.0), std::invalid_argument);
  EXPECT_THROW(p.add(Vec3::Zero(), Vec3::Zero(), Vec3::Zero(), 0.01, 0.0), std::invalid_argument);
}

TEST(Seeding, PlacesParticlesWithoutOverlapReproducibly) {
  const PeriodicBox box(1.0);
  const double r = 0.02;
  const Particles a = seed_monodisperse(3000, r, 50.0, box, 42, 0.001);  // volume fraction 0.1
  ASSERT_EQ(a.size(), 3000u);
  double closest = 1e9;
  for (std::size_t i = 0; i < a.size(); ++i) {
    for (std::size_t j = i + 1; j < a.size(); ++j) {
      closest = std::min(closest, box.separation(a.position[i], a.position[j]).norm());
    }
    for (int k = 0; k < 3; ++k) {
      EXPECT_GE(a.position[i][k], 0.0);
      EXPECT_LT(a.position[i][k], 1.0);
    }
  }
  EXPECT_GE(closest, 2.0 * r + 0.001);
  const Particles b = seed_monodisperse(3000, r, 50.0, box, 42, 0.001);
  EXPECT_TRUE(a == b);
  const Particles c = seed_monodisperse(3000, r, 50.0, box, 43, 0.001);
  EXPECT_FALSE(a.position == c.position);
}

TEST(Seeding, RefusesWhatCannotBePlaced) {
  const PeriodicBox box(0.5);
  // 0.7 volume fraction is above random close packing: random addition must fail.
  const double r = 0.02;
  const auto n = static_cast<std::size_t>(0.7 * box.volume() / sphere_volume(r));
  try {
    seed_monodisperse(n, r, 50.0, box, 1, 0.0, 200);
    FAIL() << "expected std::runtime_error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("cannot seed"), std::string::npos);
  }
  EXPECT_THROW(seed_monodisperse(10, 0.3, 50.0, box, 1), std::invalid_argument);
}

}  // namespace
}  // namespace agglo::dem
