#pragma once
// The MPI environment of one agglo process (`mpirun -np P agglo flow ...`, docs/mpi.md).
//
// MPI is started only in a process that an MPI launcher started (mpirun/mpiexec of OpenMPI, or a
// PMI/PMIx launcher such as srun): it sets OMPI_COMM_WORLD_SIZE, PMI_SIZE or PMIX_RANK. A program
// started alone never touches MPI, so with MPI built, a serial run and every test that makes a
// solver in-process behave exactly as in a build without MPI. Thread level: MPI_THREAD_FUNNELED —
// only the main thread calls MPI; FFTW's and the DEM's worker threads never do.
// Without AGGLO_HAVE_MPI every function reports one rank, rank 0.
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

// Ends every rank of the job with `code` (MPI_Abort) when more than one rank runs; otherwise
// returns. For an error only this rank saw, which would leave the others waiting for it.
void abort_job(int code);

}  // namespace agglo::flow::mpi
