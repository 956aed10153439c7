#pragma once
// The grid of the MPI tests (tests/flow/mpi/): n^3 points on the given ranks, FFTW's estimate
// planner (plans in milliseconds, the tests compare results, not speed).
#include "flow/spectral_grid.hpp"

namespace agglo::flow {

inline GridOptions grid_of(int n, Ranks ranks) {
  GridOptions g;
  g.n = n;
  g.planner = FftwPlanner::estimate;
  g.ranks = ranks;
  return g;
}

}  // namespace agglo::flow
