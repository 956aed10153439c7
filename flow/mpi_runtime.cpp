#include "flow/mpi_runtime.hpp"

#include <cstdlib>
#include <stdexcept>

#ifdef AGGLO_HAVE_MPI
#include <mpi.h>
#endif

namespace agglo::flow::mpi {

namespace {
bool launched_by_mpi() {
  for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK"})
    if (std::getenv(name) != nullptr) return true;
  return false;
}
bool g_session = false;
}  // namespace

#ifdef AGGLO_HAVE_MPI
bool built() { return true; }

Session::Session(int& argc, char**& argv) {
  if (g_session) throw std::runtime_error("mpi::Session: one per process");
  g_session = true;
  if (!launched_by_mpi()) return;
  int provided = 0;
  MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided);
  if (provided < MPI_THREAD_FUNNELED) {
    MPI_Finalize();
    throw std::runtime_error("the MPI library does not provide MPI_THREAD_FUNNELED");
  }
}

Session::~Session() {
  if (active()) MPI_Finalize();
}

bool active() {
  int initialised = 0;
  int finalised = 0;
  MPI_Initialized(&initialised);
  MPI_Finalized(&finalised);
  return initialised != 0 && finalised == 0;
}

int world_size() {
  if (!active()) return 1;
  int size = 1;
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  return size;
}

int world_rank() {
  if (!active()) return 0;
  int rank = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  return rank;
}

void abort_job(int code) {
  if (world_size() > 1) MPI_Abort(MPI_COMM_WORLD, code);
}
#else
bool built() { return false; }
Session::Session(int&, char**&) {
  if (g_session) throw std::runtime_error("mpi::Session: one per process");
  g_session = true;
  (void)launched_by_mpi;
}
Session::~Session() = default;
bool active() { return false; }
int world_size() { return 1; }
int world_rank() { return 0; }
void abort_job(int) {}
#endif

}  // namespace agglo::flow::mpi
