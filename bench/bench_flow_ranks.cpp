// Strong scaling of one flow step on MPI ranks (a plain program, not a test):
//   mpirun -np P build/bench/bench_flow_ranks [N] [steps] [threads]
// prints, per rank count, the wall time and the CPU time of one AB2 step of the N³ solver (the
// slowest rank's), and the communication share: the time of one global transpose of the
// spectral field (FFTW-MPI's own transpose plan, the one inside every r2c/c2r of the slab
// decomposition), times the 9 transforms of a step, over the step's time. CPU time is the
// figure to read on a shared machine (wall time there includes waiting for the CPU).
#include <time.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>

#include "flow/initial_conditions.hpp"
#include "flow/mpi_runtime.hpp"
#include "flow/navier_stokes.hpp"

#ifdef AGGLO_HAVE_MPI
#include <fftw3-mpi.h>
#include <mpi.h>
#endif

namespace fl = agglo::flow;

namespace {
double cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}
double wall_seconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// Seconds (wall, CPU) of one global transpose of an N × N × (N/2 + 1) complex array, the slowest
// rank's; 0 on one rank (no transpose).
std::pair<double, double> transpose_seconds(const fl::SlabDecomposition& layout, int repeats) {
#ifdef AGGLO_HAVE_MPI
  if (!layout.distributed()) return {0.0, 0.0};
  const MPI_Comm comm = *static_cast<MPI_Comm*>(layout.mpi_comm());
  const ptrdiff_t n = layout.n();
  const ptrdiff_t block = 2 * layout.half();  // doubles per (i, j)
  double* data = fftw_alloc_real(layout.spectral_size() * 2);
  std::fill(data, data + layout.spectral_size() * 2, 1.0);
  fftw_plan plan = fftw_mpi_plan_many_transpose(n, n, block, FFTW_MPI_DEFAULT_BLOCK, FFTW_MPI_DEFAULT_BLOCK, data,
                                                data, comm, FFTW_ESTIMATE);
  MPI_Barrier(comm);
  const double w0 = wall_seconds(), c0 = cpu_seconds();
  for (int r = 0; r < repeats; ++r) fftw_execute(plan);
  double times[2] = {(wall_seconds() - w0) / repeats, (cpu_seconds() - c0) / repeats};
  MPI_Allreduce(MPI_IN_PLACE, times, 2, MPI_DOUBLE, MPI_MAX, comm);
  fftw_destroy_plan(plan);
  fftw_free(data);
  return {times[0], times[1]};
#else
  (void)layout;
  (void)repeats;
  return {0.0, 0.0};
#endif
}
}  // namespace

int main(int argc, char** argv) {
  fl::mpi::Session session(argc, argv);
  const int n = argc > 1 ? std::atoi(argv[1]) : 128;
  const int steps = argc > 2 ? std::atoi(argv[2]) : 5;
  const int threads = argc > 3 ? std::atoi(argv[3]) : 1;
  fl::GridOptions grid;
  grid.n = n;
  grid.threads = threads;
  grid.planner = fl::FftwPlanner::estimate;
  grid.ranks = fl::Ranks::world;
  fl::ForcingParameters forcing;
  forcing.scheme = fl::ForcingScheme::constant_energy;
  fl::NavierStokesSolver solver(grid, {0.001, 0.005}, forcing);
  fl::set_random_field(solver, {});
  solver.advance(2);  // the IF-RK2 start and one AB2 step: the timed steps are AB2 steps
  const fl::SlabDecomposition& layout = solver.grid().layout();
  const double w0 = wall_seconds(), c0 = cpu_seconds();
  solver.advance(steps);
  const double wall = layout.max((wall_seconds() - w0) / steps);
  const double cpu = layout.max((cpu_seconds() - c0) / steps);
  const auto [transpose_wall, transpose_cpu] = transpose_seconds(layout, 2 * steps);
  if (layout.root())
    std::printf("N = %d, %d rank(s) x %d thread(s): step %.3f s wall, %.3f s CPU per rank; transposes (9 per step) "
                "%.3f s wall, %.3f s CPU = %.0f %% of the step's CPU time\n",
                n, layout.ranks(), threads, wall, cpu, 9 * transpose_wall, 9 * transpose_cpu,
                cpu > 0 ? 100.0 * 9 * transpose_cpu / cpu : 0.0);
  return 0;
}
