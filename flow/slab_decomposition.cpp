#include "flow/slab_decomposition.hpp"

#include <algorithm>
#include <cstring>
#include <sstream>
#include <stdexcept>

#include "flow/mpi_runtime.hpp"

#ifdef AGGLO_HAVE_MPI
#include <mpi.h>
#endif

namespace agglo::flow {

std::string allowed_rank_counts(int n) {
  std::string list;
  for (int p = 1; p <= n; ++p)
    if (n % p == 0) list += (list.empty() ? "" : ", ") + std::to_string(p);
  return list;
}

SlabDecomposition::SlabDecomposition(int n, Ranks ranks) : n_(n), communicator_(ranks) {
  if (ranks == Ranks::world) {
    ranks_ = mpi::world_size();
    rank_ = mpi::world_rank();
  }
  if (ranks_ > n_ || n_ % ranks_ != 0) {
    std::ostringstream m;
    m << ranks_ << " MPI ranks are not allowed for the grid N = " << n_ << ": "
      << (ranks_ > n_ ? "more ranks than grid planes; " : "N is not divisible by the rank count; ")
      << "each rank holds N/P whole x planes of the field and N/P whole y planes of its transform, so P must "
      << "divide N (" << allowed_rank_counts(n_) << ")";
    throw std::invalid_argument(m.str());
  }
  x_count_ = y_count_ = n_ / ranks_;
  x_start_ = y_start_ = rank_ * x_count_;
}

std::size_t SlabDecomposition::real_size() const {
  return static_cast<std::size_t>(x_count_) * n_ * real_row();
}
std::size_t SlabDecomposition::spectral_size() const {
  return static_cast<std::size_t>(distributed() ? y_count_ : n_) * n_ * half();
}

#ifdef AGGLO_HAVE_MPI
namespace {
MPI_Comm comm_of(const SlabDecomposition& d) { return d.distributed() ? MPI_COMM_WORLD : MPI_COMM_SELF; }

std::vector<double> all_parts(const SlabDecomposition& d, const double* local, int count) {
  std::vector<double> all(static_cast<std::size_t>(count) * d.ranks());
  MPI_Allgather(local, count, MPI_DOUBLE, all.data(), count, MPI_DOUBLE, comm_of(d));
  return all;
}
}  // namespace

void* SlabDecomposition::mpi_comm() const {
  static MPI_Comm world = MPI_COMM_WORLD;
  return &world;
}

double SlabDecomposition::sum(double local) const {
  if (!distributed()) return local;
  const auto all = all_parts(*this, &local, 1);
  double s = 0.0;
  for (double v : all) s += v;
  return s;
}

double SlabDecomposition::max(double local) const {
  if (!distributed()) return local;
  const auto all = all_parts(*this, &local, 1);
  return *std::max_element(all.begin(), all.end());
}

void SlabDecomposition::sum(std::vector<double>& values) const {
  if (!distributed()) return;
  const int count = static_cast<int>(values.size());
  const auto all = all_parts(*this, values.data(), count);
  for (int k = 0; k < count; ++k) {
    double s = 0.0;
    for (int r = 0; r < ranks_; ++r) s += all[static_cast<std::size_t>(r) * count + k];
    values[k] = s;
  }
}

std::vector<double> SlabDecomposition::all_gather(const std::vector<double>& part) const {
  if (!distributed()) return part;
  return all_parts(*this, part.data(), static_cast<int>(part.size()));
}

bool SlabDecomposition::any(bool local) const {
  if (!distributed()) return local;
  int in = local ? 1 : 0;
  int out = 0;
  MPI_Allreduce(&in, &out, 1, MPI_INT, MPI_MAX, comm_of(*this));
  return out != 0;
}

void SlabDecomposition::broadcast(std::string& text) const {
  if (!distributed()) return;
  unsigned long long size = text.size();
  MPI_Bcast(&size, 1, MPI_UNSIGNED_LONG_LONG, 0, comm_of(*this));
  text.resize(size);
  if (size > 0) MPI_Bcast(text.data(), static_cast<int>(size), MPI_CHAR, 0, comm_of(*this));
}

std::vector<double> SlabDecomposition::gather_spectral(const double* local, int components) const {
  const std::size_t h = static_cast<std::size_t>(half());
  const std::size_t whole_size = static_cast<std::size_t>(n_) * n_ * h * components;
  if (!distributed()) return std::vector<double>(local, local + whole_size);
  const std::size_t part = static_cast<std::size_t>(y_count_) * n_ * h * components;
  std::vector<double> parts(root() ? part * ranks_ : 0);
  MPI_Gather(local, static_cast<int>(part), MPI_DOUBLE, parts.data(), static_cast<int>(part), MPI_DOUBLE, 0,
             comm_of(*this));
  if (!root()) return {};
  std::vector<double> whole(whole_size);
  const std::size_t run = h * components;  // one spectral row
  for (int r = 0; r < ranks_; ++r)
    for (int jl = 0; jl < y_count_; ++jl)
      for (int i = 0; i < n_; ++i) {
        const int j = r * y_count_ + jl;
        const double* from = parts.data() + r * part + (static_cast<std::size_t>(jl) * n_ + i) * run;
        std::copy(from, from + run, whole.data() + (static_cast<std::size_t>(i) * n_ + j) * run);
      }
  return whole;
}

std::vector<double> SlabDecomposition::gather_real(const double* local) const {
  const std::size_t plane = static_cast<std::size_t>(n_) * n_;
  if (!distributed()) return std::vector<double>(local, local + plane * n_);
  std::vector<double> packed(static_cast<std::size_t>(x_count_) * plane);
  std::size_t at = 0;
  for_each_real_row([&](std::size_t offset) {
    std::copy(local + offset, local + offset + n_, packed.data() + at);
    at += n_;
  });
  std::vector<double> whole(root() ? plane * n_ : 0);
  MPI_Gather(packed.data(), static_cast<int>(packed.size()), MPI_DOUBLE, whole.data(),
             static_cast<int>(packed.size()), MPI_DOUBLE, 0, comm_of(*this));
  return whole;
}

void SlabDecomposition::on_root(const std::function<void()>& action,
                                const std::function<bool(const std::exception&)>& is_usage) const {
  if (!distributed()) {
    action();
    return;
  }
  std::exception_ptr error;
  int code = 0;  // 0 done, 1 failed, 2 refused an input
  std::string message;
  if (root()) {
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
  MPI_Bcast(&code, 1, MPI_INT, 0, comm_of(*this));
  if (code == 0) return;
  if (root()) std::rethrow_exception(error);
  broadcast(message);
  throw RootFailed(message, code == 2);
}
#else
void* SlabDecomposition::mpi_comm() const { return nullptr; }
double SlabDecomposition::sum(double local) const { return local; }
double SlabDecomposition::max(double local) const { return local; }
void SlabDecomposition::sum(std::vector<double>&) const {}
bool SlabDecomposition::any(bool local) const { return local; }
std::vector<double> SlabDecomposition::all_gather(const std::vector<double>& part) const { return part; }
void SlabDecomposition::broadcast(std::string&) const {}
std::vector<double> SlabDecomposition::gather_spectral(const double* local, int components) const {
  return std::vector<double>(local, local + static_cast<std::size_t>(n_) * n_ * half() * components);
}
std::vector<double> SlabDecomposition::gather_real(const double* local) const {
  return std::vector<double>(local, local + static_cast<std::size_t>(n_) * n_ * n_);
}
void SlabDecomposition::on_root(const std::function<void()>& action,
                                const std::function<bool(const std::exception&)>&) const {
  action();
}
#endif

void SlabDecomposition::take_spectral(const double* whole, double* local, int components) const {
  const std::size_t run = static_cast<std::size_t>(half()) * components;
  for_each_row([&](int i, int j, std::size_t row) {
    const double* from = whole + (static_cast<std::size_t>(i) * n_ + j) * run;
    std::copy(from, from + run, local + row * components);
  });
}

}  // namespace agglo::flow
