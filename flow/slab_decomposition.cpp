#include "flow/slab_decomposition.hpp"

#include <algorithm>
#include <cstring>
#include <limits>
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

void SlabDecomposition::check_exchange_size(std::size_t messages) const {
  if (messages != static_cast<std::size_t>(ranks_))
    throw std::invalid_argument("SlabDecomposition::exchange: " + std::to_string(messages) + " messages for " +
                                std::to_string(ranks_) + " ranks: one per rank is needed");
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

void* SlabDecomposition::mpi_comm() const { return mpi::world_comm(); }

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

namespace {
int message_size(std::size_t bytes) {
  if (bytes >= static_cast<std::size_t>(std::numeric_limits<int>::max()))
    throw std::length_error("SlabDecomposition: a message of " + std::to_string(bytes) +
                            " bytes is too long for one MPI transfer (below 2 GiB)");
  return static_cast<int>(bytes);
}
}  // namespace

namespace {
// The offsets of messages of these sizes laid end to end; throws if the whole exceeds one transfer.
std::vector<int> offsets_of(const std::vector<int>& sizes) {
  std::vector<int> offsets(sizes.size());
  std::size_t total = 0;
  for (std::size_t r = 0; r < sizes.size(); ++r) {
    offsets[r] = message_size(total);
    total += static_cast<std::size_t>(sizes[r]);
  }
  message_size(total);
  return offsets;
}
}  // namespace

std::vector<std::byte> SlabDecomposition::all_gather_bytes(const std::vector<std::byte>& part) const {
  if (!distributed()) return part;
  const int size = message_size(part.size());
  std::vector<int> sizes(ranks_);
  MPI_Allgather(&size, 1, MPI_INT, sizes.data(), 1, MPI_INT, comm_of(*this));
  const std::vector<int> offsets = offsets_of(sizes);
  std::vector<std::byte> all(static_cast<std::size_t>(offsets.back()) + static_cast<std::size_t>(sizes.back()));
  MPI_Allgatherv(part.data(), size, MPI_BYTE, all.data(), sizes.data(), offsets.data(), MPI_BYTE, comm_of(*this));
  return all;
}

std::vector<std::vector<std::byte>> SlabDecomposition::exchange(std::vector<std::vector<std::byte>> outgoing) const {
  check_exchange_size(outgoing.size());
  if (!distributed()) return outgoing;
  std::vector<int> send_sizes(ranks_), receive_sizes(ranks_);
  std::vector<std::byte> send;
  for (int r = 0; r < ranks_; ++r) {
    send_sizes[r] = message_size(outgoing[r].size());
    send.insert(send.end(), outgoing[r].begin(), outgoing[r].end());
  }
  const std::vector<int> send_offsets = offsets_of(send_sizes);
  MPI_Alltoall(send_sizes.data(), 1, MPI_INT, receive_sizes.data(), 1, MPI_INT, comm_of(*this));
  const std::vector<int> receive_offsets = offsets_of(receive_sizes);
  std::vector<std::byte> received(static_cast<std::size_t>(receive_offsets.back()) +
                                  static_cast<std::size_t>(receive_sizes.back()));
  MPI_Alltoallv(send.data(), send_sizes.data(), send_offsets.data(), MPI_BYTE, received.data(), receive_sizes.data(),
                receive_offsets.data(), MPI_BYTE, comm_of(*this));
  std::vector<std::vector<std::byte>> incoming(ranks_);
  for (int r = 0; r < ranks_; ++r) {
    const auto first = received.begin() + receive_offsets[r];
    incoming[r].assign(first, first + receive_sizes[r]);
  }
  return incoming;
}

bool SlabDecomposition::any(bool local) const {
  if (!distributed()) return local;
  int in = local ? 1 : 0;
  int out = 0;
  MPI_Allreduce(&in, &out, 1, MPI_INT, MPI_MAX, comm_of(*this));
  return out != 0;
}

void SlabDecomposition::broadcast(std::string& text) const {
  if (distributed()) mpi::broadcast(text);
}

void SlabDecomposition::on_root(const std::function<void()>& action,
                                const std::function<bool(const std::exception&)>& is_usage) const {
  if (!distributed()) {
    action();
    return;
  }
  mpi::on_root(action, is_usage);  // a distributed layout spans MPI_COMM_WORLD
}
#else
void* SlabDecomposition::mpi_comm() const { return nullptr; }
double SlabDecomposition::sum(double local) const { return local; }
double SlabDecomposition::max(double local) const { return local; }
void SlabDecomposition::sum(std::vector<double>&) const {}
bool SlabDecomposition::any(bool local) const { return local; }
std::vector<double> SlabDecomposition::all_gather(const std::vector<double>& part) const { return part; }
std::vector<std::byte> SlabDecomposition::all_gather_bytes(const std::vector<std::byte>& part) const { return part; }
std::vector<std::vector<std::byte>> SlabDecomposition::exchange(std::vector<std::vector<std::byte>> outgoing) const {
  check_exchange_size(outgoing.size());
  return outgoing;
}
void SlabDecomposition::broadcast(std::string&) const {}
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
