// dem::DistributedSystem on one rank (dem/distributed_system.hpp): the step rebuilt from the
// particle and contact records is the serial System's bit for bit, and the records keep every
// per-particle quantity of a SystemState. In the serial build too (and so under the sanitizers);
// the runs on several ranks are tested under mpirun (tests/dem/mpi/distributed_system_test.cpp).
#include <gtest/gtest.h>

#include <memory>
#include <random>

#include "dem/distributed_system.hpp"

namespace agglo::dem {
namespace {

constexpr double kLength = 0.3;

SystemParameters gas(FluidSampling sampling) {
  SystemParameters p;
  p.box_length = kLength;
  p.contact.surface_energy = 0.3;
  p.fluid_sampling = sampling;
  return p;
}

SystemState start() {
  System dem(gas(FluidSampling::every_step));
  Particles seeds = seed_monodisperse(400, 0.01, 50.0, dem.box(), 2024, 0.0005);
  std::mt19937_64 rng(5);
  std::normal_distribution<double> g(0.0, 0.3);
  for (std::size_t i = 0; i < seeds.size(); ++i) seeds.velocity[i] = Vec3(g(rng), g(rng), g(rng));
  dem.add_particles(seeds);
  return dem.state();
}

TEST(DistributedSystem, OneRankIsTheSerialSystemBitForBit) {
  const flow::SlabDecomposition layout(6, flow::Ranks::one);
  const ParticleDomain domain(layout, kLength);
  const auto field = std::make_shared<TaylorGreenFlow>(0.3, 2 * 3.141592653589793 / kLength);
  const SystemState initial = start();
  System serial(gas(FluidSampling::every_step));
  serial.restore(initial);
  serial.set_fluid_field(field);
  DistributedSystem one(gas(FluidSampling::every_step), domain, 0.1, initial);
  one.set_fluid_field(field);
  for (int k = 0; k < 80; ++k) {
    serial.advance();
    one.advance();
  }
  const SystemState want = serial.state(), got = one.gathered_state();
  ASSERT_GT(want.events.counters.collisions, 5u);
  EXPECT_EQ(got.events.counters, want.events.counters);
  EXPECT_TRUE(got.particles == want.particles);
  EXPECT_TRUE(got.fluid_force == want.fluid_force);
  EXPECT_TRUE(got.volume_fraction == want.volume_fraction);
  ASSERT_EQ(got.contacts.size(), want.contacts.size());
  for (std::size_t c = 0; c < want.contacts.size(); ++c)
    EXPECT_TRUE(same_history(got.contacts[c].history, want.contacts[c].history));
}

TEST(DistributedSystem, RecordsCarryEveryPerParticleQuantity) {
  SystemState s = start();
  for (std::size_t k = 0; k < s.particles.size(); ++k) {
    s.contact_force[k] = Vec3(1.0 * k, 2, 3);
    s.fluid_impulse[k] = Vec3(4, 5.0 * k, 6);
    s.volume_fraction[k] = 0.001 * k;
    s.last_hit_time[k] = -1.0 * k;
  }
  SystemState copy;
  for (std::size_t k = 0; k < s.particles.size(); ++k) append_particle(copy, particle_record(s, k, k));
  EXPECT_TRUE(copy.particles == s.particles);
  EXPECT_TRUE(copy.contact_force == s.contact_force);
  EXPECT_TRUE(copy.contact_torque == s.contact_torque);
  EXPECT_TRUE(copy.fluid_force == s.fluid_force);
  EXPECT_TRUE(copy.fluid_torque == s.fluid_torque);
  EXPECT_TRUE(copy.fluid_impulse == s.fluid_impulse);
  EXPECT_TRUE(copy.volume_fraction == s.volume_fraction);
  EXPECT_TRUE(copy.last_hit_time == s.last_hit_time);
}

}  // namespace
}  // namespace agglo::dem
