// GoogleTest's main inside one MPI job (the tests of tests/flow/mpi run by ctest under mpiexec):
// every rank runs every test, the root alone prints, and the job fails if any rank failed.
#include <gtest/gtest.h>
#include <mpi.h>

#include "flow/mpi_runtime.hpp"

int main(int argc, char** argv) {
  agglo::flow::mpi::Session session(argc, argv);
  ::testing::InitGoogleTest(&argc, argv);
  if (!agglo::flow::mpi::is_root()) {
    auto& listeners = ::testing::UnitTest::GetInstance()->listeners();
    delete listeners.Release(listeners.default_result_printer());  // one report, the root's
  }
  const int failed = RUN_ALL_TESTS();
  int any = failed;
  if (agglo::flow::mpi::active()) MPI_Allreduce(&failed, &any, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
  return any;
}
