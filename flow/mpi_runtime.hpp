#pragma once
// The MPI environment of one agglo process (`mpirun -np P agglo flow ...`, docs/mpi.md).
//
// MPI is started only in a process that an MPI launcher started (mpirun/mpiexec of OpenMPI, or a
// PMI/PMIx launcher such as srun): it sets OMPI_COMM_WORLD_SIZE, PMI_SIZE or PMIX_RANK. A program
// started alone never touches MPI, so with MPI built, a serial run and every test that makes a
// solver in-process behave exactly as in a build without MPI. Thread level: MPI_THREAD_FUNNELED —
// only the main thread calls MPI; FFTW's and the DEM's worker threads never do.
// Without AGGLO_HAVE_MPI every function reports one rank, rank 0.
#include <exception>
#include <functional>
#include <stdexcept>
#include <string>

namespace agglo::flow {

// The error another rank receives for a failure of the root's on_root() action (the root reports it).
class RootFailed : public std::runtime_error {
 public:
  RootFailed(const std::string& message, bool usage) : std::runtime_error(message), usage_(usage) {}
  bool usage() const { return usage_; }  // the root refused an input (exit status 2)

 private:
  bool usage_;
};

}  // namespace agglo::flow

namespace agglo::flow::mpi {

// Whether this build has MPI (AGGLO_MPI).
bool built();

// MPI_Init_thread in the constructor and MPI_Finalize in the destructor, when launched by an MPI
// launcher; otherwise nothing. One per process (main()); throws std::runtime_error for a second.
class Session {
 public:
  Session(int& argc, char**& argv);
  ~Session();
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;
};

bool active();       // MPI is initialised and not finalised
int world_size();    // ranks of MPI_COMM_WORLD (1 when not active)
int world_rank();    // this rank (0 when not active)
inline bool is_root() { return world_rank() == 0; }

// Collectives over MPI_COMM_WORLD for what precedes a decomposition (a file read before its grid
// is known); on one rank they return the value itself. `from`: the rank whose value every rank
// receives.
void broadcast(std::string& text, int from = 0);
void broadcast(int& value, int from = 0);
int min_over_ranks(int value);
// The message of the lowest rank whose `local` message is not empty, on every rank; empty if every
// rank's is. So that a failure one rank saw in a collective step is reported, and acted on, by all.
std::string first_error(const std::string& local);
// Runs `action` on rank 0 alone (writing a file, claiming a folder) and tells every rank of
// MPI_COMM_WORLD whether it failed: rank 0 rethrows its exception, every other rank throws
// RootFailed with rank 0's message — std::invalid_argument's kind if `is_usage` says rank 0's error
// was a refused input — so no rank waits for one that has given up. One rank: action().
void on_root(const std::function<void()>& action, const std::function<bool(const std::exception&)>& is_usage = {});
// The MPI_COMM_WORLD handle, as an MPI_Comm* (only when active()).
void* world_comm();

// Ends every rank of the job with `code` (MPI_Abort) when more than one rank runs; otherwise
// returns. For an error only this rank saw, which would leave the others waiting for it.
void abort_job(int code);

}  // namespace agglo::flow::mpi
