#pragma once
// The momentum bookkeeping of a coupled run without forcing (dem/dnsdem.hpp), shared by the serial
// test (tests/dem/dnsdem_test.cpp) and the one on MPI ranks (tests/dem/mpi/dnsdem_ranks_test.cpp).
// The solver holds the fluid's k = 0 mode at zero (a mean pressure gradient balances the mean of the
// body force), so what holds is: fluid momentum = 0 exactly, and P_particles(t) - P_particles(0) =
// the impulse of that mean pressure gradient = -(integral of the spread body force) = the sum of the
// fluid impulses on the particles, i.e. fluid + particles + mean pressure gradient conserve momentum
// to round-off. Steps `run` to its t_end.
#include <gtest/gtest.h>

#include <algorithm>

#include "dem/dnsdem.hpp"

namespace agglo::dem::test {

inline void expect_momentum_bookkeeping(DnsDemRun& run) {
  const Vec3 p0 = run.particle_momentum();
  EXPECT_EQ(run.fluid_momentum(), Vec3::Zero());
  double exchanged = 0.0;
  while (!run.finished()) {
    run.step();
    EXPECT_EQ(run.fluid_momentum(), Vec3::Zero());
    exchanged = std::max(exchanged, run.mean_pressure_impulse().norm());
  }
  const Vec3 dp = run.particle_momentum() - p0;
  EXPECT_GT(exchanged, 1e-8);  // the particles started out of equilibrium: momentum was exchanged
  EXPECT_LT((dp - run.mean_pressure_impulse()).norm(), 1e-10 * exchanged + 1e-18) << dp.transpose();
}

}  // namespace agglo::dem::test
