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

void broadcast(std::string& text, int from) {
  if (world_size() == 1) return;
  unsigned long long size = text.size();
  MPI_Bcast(&size, 1, MPI_UNSIGNED_LONG_LONG, from, MPI_COMM_WORLD);
  text.resize(size);
  if (size > 0) MPI_Bcast(text.data(), static_cast<int>(size), MPI_CHAR, from, MPI_COMM_WORLD);
}

void broadcast(int& value, int from) {
  if (world_size() > 1) MPI_Bcast(&value, 1, MPI_INT, from, MPI_COMM_WORLD);
}

int min_over_ranks(int value) {
  if (world_size() == 1) return value;
  int out = value;
  MPI_Allreduce(&value, &out, 1, MPI_INT, MPI_MIN, MPI_COMM_WORLD);
  return out;
}

std::string first_error(const std::string& local) {
  const int ranks = world_size();
  const int first = min_over_ranks(local.empty() ? ranks : world_rank());
  if (first == ranks) return {};
  std::string message = local;
  broadcast(message, first);
  return message;
}

void* world_comm() {
  static MPI_Comm world = MPI_COMM_WORLD;
  return &world;
}

void on_root(const std::function<void()>& action, const std::function<bool(const std::exception&)>& is_usage) {
  if (world_size() == 1) {
    action();
    return;
  }
  std::exception_ptr error;
  int code = 0;  // 0 done, 1 failed, 2 refused an input
  std::string message;
  if (is_root()) {
    try {
      action();
    } catch (const std::exception& e) {
      error = std::current_exception();
      code = (is_usage && is_usage(e)) || dynamic_cast<const std::invalid_argument*>(&e) != nullptr ? 2 : 1;
      message = e.what();
    } catch (...) {
      error = std::current_exception();
      code = 1;
      message = "unknown error";
    }
  }
  broadcast(code);
  if (code == 0) return;
  if (is_root()) std::rethrow_exception(error);
  broadcast(message);
  throw RootFailed(message, code == 2);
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
void broadcast(std::string&, int) {}
void broadcast(int&, int) {}
int min_over_ranks(int value) { return value; }
std::string first_error(const std::string& local) { return local; }
void* world_comm() { return nullptr; }
void on_root(const std::function<void()>& action, const std::function<bool(const std::exception&)>&) { action(); }
#endif

}  // namespace agglo::flow::mpi
