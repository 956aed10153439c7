#include "flow/spectral_grid.hpp"

#include "flow/atomic_file.hpp"
#include "flow/thread_pool.hpp"

#include <fftw3.h>

#include <cstdio>
#include <filesystem>
#include <memory>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <unistd.h>

#ifdef AGGLO_HAVE_MPI
#include <fftw3-mpi.h>
#include <mpi.h>
#endif

namespace agglo::flow {

namespace {
// The FFTW planner is not thread safe and fftw_init_threads must run once per process.
std::mutex& planner_mutex() {
  static std::mutex m;
  return m;
}

// FFTW's parallel loops run on agglo's ThreadPool (fftw_threads_set_callback, FFTW >= 3.3.9), not
// on FFTW's own threads: those are started lazily inside the first transform, and FFTW waits
// forever for one the system refused (a process-count or memory limit), ignoring SIGTERM. The pool
// is started — or refused with a message naming the thread count — when a grid is made, before any
// work. It grows to the largest thread count of any grid. A transform's jobs are independent, so
// the results are those of FFTW's own threads, bit for bit.
std::unique_ptr<ThreadPool>& fft_pool() {
  static std::unique_ptr<ThreadPool> pool;
  return pool;
}
std::mutex& fft_pool_mutex() {
  static std::mutex m;
  return m;
}

void run_fftw_jobs(void* (*work)(char*), char* jobdata, std::size_t elsize, int njobs, void*) {
  const auto serial = [&] {
    for (int j = 0; j < njobs; ++j) work(jobdata + static_cast<std::size_t>(j) * elsize);
  };
  // A nested loop (FFTW calling back from inside one of its jobs) or a second thread running a
  // transform at the same time runs its jobs serially rather than waiting for the busy pool.
  std::unique_lock<std::mutex> lock(fft_pool_mutex(), std::try_to_lock);
  if (!lock.owns_lock() || !fft_pool() || fft_pool()->threads() == 1 || njobs < 2) {
    serial();
    return;
  }
  fft_pool()->parallel_for(
      static_cast<std::size_t>(njobs),
      [&](std::size_t begin, std::size_t end) {
        for (std::size_t j = begin; j < end; ++j) work(jobdata + j * elsize);
      },
      /*serial_below=*/2);
}

// Called with planner_mutex() held.
void ensure_fftw_threads(int threads) {
  static const bool initialised = [] {
    if (fftw_init_threads() == 0) throw std::runtime_error("fftw_init_threads failed");
    fftw_threads_set_callback(run_fftw_jobs, nullptr);
    return true;
  }();
  (void)initialised;
  std::lock_guard<std::mutex> lock(fft_pool_mutex());
  auto& pool = fft_pool();
  if (!pool || pool->threads() < threads) {
    pool.reset();  // its threads are joined before the larger pool starts its own
    pool = std::make_unique<ThreadPool>(threads);  // throws std::runtime_error naming the count
  }
}

unsigned planner_flag(FftwPlanner p) {
  switch (p) {
    case FftwPlanner::estimate: return FFTW_ESTIMATE;
    case FftwPlanner::measure: return FFTW_MEASURE;
    case FftwPlanner::patient: return FFTW_PATIENT;
  }
  return FFTW_ESTIMATE;
}
}  // namespace

Dealiasing parse_dealiasing(const std::string& name) {
  if (name == "cubic") return Dealiasing::cubic;
  if (name == "spherical") return Dealiasing::spherical;
  throw std::invalid_argument("dealiasing = " + name + " is not allowed: cubic or spherical");
}

std::string to_string(Dealiasing d) { return d == Dealiasing::cubic ? "cubic" : "spherical"; }

FftwPlanner parse_fftw_planner(const std::string& name) {
  if (name == "estimate") return FftwPlanner::estimate;
  if (name == "measure") return FftwPlanner::measure;
  if (name == "patient") return FftwPlanner::patient;
  throw std::invalid_argument("FFTW planner = " + name + " is not allowed: estimate, measure or patient");
}

std::string to_string(FftwPlanner p) {
  switch (p) {
    case FftwPlanner::estimate: return "estimate";
    case FftwPlanner::measure: return "measure";
    case FftwPlanner::patient: return "patient";
  }
  return "estimate";
}

namespace {
int checked_grid_size(int n) {
  if (n < 8 || n % 2 != 0 || n > 4096) {
    std::ostringstream m;
    m << "grid size N = " << n << " is not allowed: an even number of points per direction, 8 to 4096";
    throw std::invalid_argument(m.str());
  }
  return n;
}
}  // namespace

void SpectralGrid::make_plans(RealArray& real, SpectralArray& spectral, unsigned flags) {
  auto* c = reinterpret_cast<fftw_complex*>(spectral.data());
  if (!layout_.distributed()) {
    forward_plan_ = fftw_plan_dft_r2c_3d(n_, n_, n_, real.data(), c, flags);
    inverse_plan_ = fftw_plan_dft_c2r_3d(n_, n_, n_, c, real.data(), flags);
    return;
  }
#ifdef AGGLO_HAVE_MPI
  static const bool mpi_initialised = [] {
    fftw_mpi_init();  // after fftw_init_threads (ensure_fftw_threads), as FFTW requires
    return true;
  }();
  (void)mpi_initialised;
  const MPI_Comm comm = *static_cast<MPI_Comm*>(layout_.mpi_comm());
  ptrdiff_t n0 = 0, start0 = 0, n1 = 0, start1 = 0;
  const ptrdiff_t alloc = fftw_mpi_local_size_3d_transposed(n_, n_, n_ / 2 + 1, comm, &n0, &start0, &n1, &start1);
  if (n0 != layout_.x_count() || start0 != layout_.x_start() || n1 != layout_.y_count() ||
      start1 != layout_.y_start() || static_cast<std::size_t>(alloc) > spectral_size_)
    throw std::logic_error("FFTW-MPI distributes the grid differently from flow/slab_decomposition.hpp");
  forward_plan_ = fftw_mpi_plan_dft_r2c_3d(n_, n_, n_, real.data(), c, comm, flags | FFTW_MPI_TRANSPOSED_OUT);
  inverse_plan_ = fftw_mpi_plan_dft_c2r_3d(n_, n_, n_, c, real.data(), comm, flags | FFTW_MPI_TRANSPOSED_IN);
#else
  throw std::logic_error("a distributed grid in a build without MPI");
#endif
}

SpectralGrid::SpectralGrid(const GridOptions& options)
    : n_(checked_grid_size(options.n)),
      layout_(n_, options.ranks),
      threads_(options.threads),
      dealiasing_(options.dealiasing),
      planner_(options.planner) {
  if (threads_ < 1 || threads_ > kMaxThreads) {
    std::ostringstream m;
    m << "threads = " << threads_ << " is not allowed: 1 to " << kMaxThreads;
    throw std::invalid_argument(m.str());
  }
  real_size_ = layout_.real_size();
  spectral_size_ = layout_.spectral_size();

  RealArray real = make_real();
  SpectralArray spectral = make_spectral();
  std::lock_guard<std::mutex> lock(planner_mutex());
  ensure_fftw_threads(threads_);
  if (!options.wisdom.empty()) fftw_import_wisdom_from_string(options.wisdom.c_str());
  if (!options.wisdom_file.empty() && std::filesystem::is_regular_file(options.wisdom_file))
    fftw_import_wisdom_from_filename(options.wisdom_file.c_str());
  fftw_plan_with_nthreads(threads_);
  make_plans(real, spectral, planner_flag(planner_));
  if (forward_plan_ == nullptr || inverse_plan_ == nullptr)
    throw std::runtime_error("FFTW could not make the plans for N = " + std::to_string(n_));
#ifdef AGGLO_HAVE_MPI
  if (layout_.distributed()) fftw_mpi_gather_wisdom(*static_cast<MPI_Comm*>(layout_.mpi_comm()));
#endif
  if (!options.wisdom_file.empty() && layout_.root()) {
    // Complete or absent (flow/atomic_file.hpp). The file is a cache: failing to update it is not an error.
    TemporaryPath temporary(options.wisdom_file);
    if (fftw_export_wisdom_to_filename(temporary.path().c_str()) != 0) {
      try {
        temporary.commit();
      } catch (const FileWriteError&) {
      }
    }
  }
}

SpectralGrid::~SpectralGrid() {
  std::lock_guard<std::mutex> lock(planner_mutex());
  if (forward_plan_ != nullptr) fftw_destroy_plan(forward_plan_);
  if (inverse_plan_ != nullptr) fftw_destroy_plan(inverse_plan_);
}

void SpectralGrid::inverse(SpectralArray& spectral, RealArray& physical) const {
#ifdef AGGLO_HAVE_MPI
  if (layout_.distributed()) {
    fftw_mpi_execute_dft_c2r(inverse_plan_, reinterpret_cast<fftw_complex*>(spectral.data()), physical.data());
    return;
  }
#endif
  fftw_execute_dft_c2r(inverse_plan_, reinterpret_cast<fftw_complex*>(spectral.data()), physical.data());
}

void SpectralGrid::forward(RealArray& physical, SpectralArray& spectral) const {
#ifdef AGGLO_HAVE_MPI
  if (layout_.distributed()) {
    fftw_mpi_execute_dft_r2c(forward_plan_, physical.data(), reinterpret_cast<fftw_complex*>(spectral.data()));
    return;
  }
#endif
  fftw_execute_dft_r2c(forward_plan_, physical.data(), reinterpret_cast<fftw_complex*>(spectral.data()));
}

std::string SpectralGrid::wisdom_text() {
  std::lock_guard<std::mutex> lock(planner_mutex());
  char* text = fftw_export_wisdom_to_string();
  if (text == nullptr) return {};
  std::string result(text);
  std::free(text);
  return result;
}

}  // namespace agglo::flow
