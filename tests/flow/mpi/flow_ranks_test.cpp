// The flow solver on MPI ranks against the same solver on one rank (run by ctest under
// `mpirun --oversubscribe -np P`, P = 1, 2, 3; label mpi). Every rank also runs the one-rank
// solver of the same case in-process (Ranks::one), the independent reference: the slab
// decomposition changes only the order of the sums over modes (partial sums per rank, combined
// in rank order), so the two agree to round-off, and on one rank bit for bit.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "flow/initial_conditions.hpp"
#include "flow/mpi_runtime.hpp"
#include "flow/navier_stokes.hpp"
#include "flow/statistics.hpp"
#include "grid_of.hpp"

namespace agglo::flow {
namespace {

// The job's rank count (MPI starts in main(), after static initialisation).
int job_ranks() { return mpi::world_size(); }

double relative(double a, double b) { return std::abs(a - b) / std::max(std::abs(b), 1e-300); }

TEST(FlowOnRanks, TaylorGreenEnergyAndDissipationFollowTheSerialRun) {
  const SolverParameters p{1.0 / 400.0, 0.01};
  NavierStokesSolver serial(grid_of(24, Ranks::one), p);
  NavierStokesSolver ranks(grid_of(24, Ranks::world), p);
  set_taylor_green(serial, 1.0);
  set_taylor_green(ranks, 1.0);
  double worst_e = 0.0, worst_d = 0.0;
  for (int step = 0; step < 200; ++step) {
    serial.step();
    ranks.step();
    worst_e = std::max(worst_e, relative(ranks.energy(), serial.energy()));
    worst_d = std::max(worst_d, relative(ranks.dissipation(), serial.dissipation()));
  }
  EXPECT_LE(worst_e, 1e-12) << job_ranks() << " ranks";
  EXPECT_LE(worst_d, 1e-12) << job_ranks() << " ranks";
  if (job_ranks() == 1) {  // one rank is the serial program itself
    EXPECT_EQ(ranks.energy(), serial.energy());
    EXPECT_EQ(ranks.dissipation(), serial.dissipation());
  }
  // The case itself: E decays from V0²/8 as the vortex dissipates.
  EXPECT_LT(serial.energy(), 0.125);
  EXPECT_GT(serial.energy(), 0.05);
}

TEST(FlowOnRanks, ForcedTurbulenceStatisticsMatchTheSerialRun) {
  const SolverParameters p{0.01, 0.01};
  ForcingParameters forcing;
  forcing.scheme = ForcingScheme::constant_energy;
  forcing.band_wavenumber = 2.5;
  forcing.target_energy = 0.1176;
  NavierStokesSolver serial(grid_of(24, Ranks::one), p, forcing);
  NavierStokesSolver ranks(grid_of(24, Ranks::world), p, forcing);
  const RandomFieldParameters random{0.1176, 2.0, 7};
  set_random_field(serial, random);
  set_random_field(ranks, random);
  EXPECT_LE(relative(ranks.energy(), serial.energy()), 1e-13) << "the random field depends on the rank count";
  serial.advance(100);
  ranks.advance(100);
  const FlowStatistics a = compute_statistics(ranks, true);
  const FlowStatistics b = compute_statistics(serial, true);
  for (const auto& [name, x, y] : {std::tuple{"E", a.energy, b.energy},
                                   {"epsilon", a.dissipation, b.dissipation},
                                   {"Re_lambda", a.re_lambda, b.re_lambda},
                                   {"L", a.integral_length, b.integral_length},
                                   {"S_der", a.derivative_skewness, b.derivative_skewness},
                                   {"Q_rms", a.q_rms, b.q_rms},
                                   {"forcing work", ranks.forcing_work(), serial.forcing_work()}})
    EXPECT_LE(relative(x, y), 1e-10) << name << " on " << job_ranks() << " ranks: " << x << " vs " << y;
  ASSERT_EQ(a.spectrum.size(), b.spectrum.size());
  for (std::size_t k = 1; k < 12; ++k) EXPECT_LE(relative(a.spectrum[k], b.spectrum[k]), 1e-10) << "E(k), k = " << k;
  EXPECT_LE(ranks.max_divergence(), 1e-12);
  ranks.update_physical_fields();
  serial.update_physical_fields();
  EXPECT_LE(relative(cfl_number(ranks), cfl_number(serial)), 1e-10);
}

TEST(FlowOnRanks, StateOfTheSlabsRestoresAcrossRankCounts) {
  const SolverParameters p{0.01, 0.01};
  ForcingParameters forcing;
  forcing.scheme = ForcingScheme::constant_power;
  forcing.band_wavenumber = 2.5;
  forcing.power = 0.01;
  NavierStokesSolver serial(grid_of(24, Ranks::one), p, forcing);
  set_random_field(serial, {0.1176, 2.0, 3});
  serial.advance(10);
  // The serial state continued on the ranks; the ranks' state is each rank's slab.
  NavierStokesSolver ranks(grid_of(24, Ranks::world), p, forcing);
  ranks.restore(serial.state());
  serial.advance(10);
  ranks.advance(10);
  const FlowState slabs = ranks.state();
  EXPECT_EQ(slabs.step, serial.step_count());
  EXPECT_TRUE(slabs.has_history);
  const SlabDecomposition& layout = ranks.grid().layout();
  ASSERT_EQ(slabs.slab.has_value(), layout.distributed());
  ASSERT_EQ(slabs.velocity_hat[0].size(), layout.spectral_size());  // the slab, not the whole grid
  // Each rank's modes against the serial run's same modes.
  const FlowState reference = serial.state();
  double diff = 0.0, scale = 0.0;
  for (int c = 0; c < 3; ++c)
    layout.for_each_row([&](int i, int j, std::size_t row) {
      for (int kz = 0; kz < layout.half(); ++kz) {
        const Complex w = reference.velocity_hat[c][(static_cast<std::size_t>(i) * 24 + j) * layout.half() + kz];
        diff = std::max(diff, std::abs(slabs.velocity_hat[c][row + kz] - w));
        scale = std::max(scale, std::abs(w));
      }
    });
  EXPECT_LE(diff, 1e-12 * scale);
  if (job_ranks() == 1) {
    EXPECT_EQ(diff, 0.0);
  }
  // The slabs restore a solver of the same ranks bit for bit.
  NavierStokesSolver again(grid_of(24, Ranks::world), p, forcing);
  again.restore(slabs);
  again.advance(5);
  ranks.advance(5);
  EXPECT_EQ(again.energy(), ranks.energy());
}

}  // namespace
}  // namespace agglo::flow
