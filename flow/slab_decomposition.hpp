#pragma once
// The one owner of how the N³ grid is split over MPI ranks (FFTW-MPI slab decomposition, FFTW 3
// manual §6.5 and §6.4.3 "transposed distributions"), and of every collective the flow solver needs.
//
// P ranks, N divisible by P, each rank holding N/P planes:
//   physical  x planes i ∈ [x_start, x_start + x_count), point (i, j, k) at local index
//             ((i − x_start)·N + j)·row + k; row = N on one rank (the serial layout of
//             spectral_grid.hpp), row = 2(N/2 + 1) on several (FFTW-MPI pads every real row);
//             the entries k ≥ N of a padded row are not grid values.
//   spectral  one rank: (kx index i, ky index j, kz) at (i·N + j)·(N/2 + 1) + kz, as in serial;
//             several: transposed (FFTW_MPI_TRANSPOSED_OUT), y planes j ∈ [y_start, y_start + y_count)
//             at ((j − y_start)·N + i)·(N/2 + 1) + kz — the forward transform then needs one global
//             transpose instead of two, and the inverse takes the same layout back.
// A spectral row is the run of N/2 + 1 kz values of one (i, j); rows are visited in storage order
// (for_each_row), which on one rank is the serial loop order i, j — so sums over modes are
// bit-identical to the serial program's.
//
// Collectives (sum, max, any) combine the ranks' partial values in rank order after an
// all-gather, so every rank holds the same, reproducible result; on one rank they return the
// value itself. Ranks::one never communicates, whatever the job's size.
#include <cstddef>
#include <exception>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include "flow/mpi_runtime.hpp"  // RootFailed

namespace agglo::flow {

enum class Ranks { one, world };  // this process alone, or every rank of MPI_COMM_WORLD

class SlabDecomposition {
 public:
  // Throws std::invalid_argument naming the rank count and what is allowed when P > N or N is not
  // divisible by P.
  SlabDecomposition(int n, Ranks ranks);

  int n() const { return n_; }
  int ranks() const { return ranks_; }
  int rank() const { return rank_; }
  bool root() const { return rank_ == 0; }
  bool distributed() const { return ranks_ > 1; }  // several ranks: padded, transposed layouts
  Ranks communicator() const { return communicator_; }
  // The MPI communicator as FFTW wants it (an MPI_Comm); only when distributed() and MPI is built.
  void* mpi_comm() const;

  int half() const { return n_ / 2 + 1; }
  int x_start() const { return x_start_; }
  int x_count() const { return x_count_; }
  int y_start() const { return y_start_; }
  int y_count() const { return y_count_; }
  int real_row() const { return distributed() ? 2 * half() : n_; }
  int owner_of_x_plane(int i) const { return i / x_count_; }
  int owner_of_y_plane(int j) const { return j / y_count_; }

  std::size_t real_size() const;      // local physical array (padded rows)
  std::size_t spectral_size() const;  // local spectral array

  // Local index of physical point (i, j, k), i a global x plane of this rank.
  std::size_t real_index(int i, int j, int k) const {
    return (static_cast<std::size_t>(i - x_start_) * n_ + j) * real_row() + k;
  }
  bool owns_mode(int, int j) const { return !distributed() || (j >= y_start_ && j < y_start_ + y_count_); }
  // Local index of mode (i, j, kz) (global FFT indices; owns_mode(i, j) must hold).
  std::size_t spectral_index(int i, int j, int kz) const {
    if (!distributed()) return (static_cast<std::size_t>(i) * n_ + j) * half() + kz;
    return (static_cast<std::size_t>(j - y_start_) * n_ + i) * half() + kz;
  }
  // f(i, j, row) for every local spectral row in storage order; row = spectral_index(i, j, 0).
  template <class F>
  void for_each_row(F&& f) const {
    if (!distributed()) {
      for (int i = 0; i < n_; ++i)
        for (int j = 0; j < n_; ++j) f(i, j, (static_cast<std::size_t>(i) * n_ + j) * half());
      return;
    }
    for (int jl = 0; jl < y_count_; ++jl)
      for (int i = 0; i < n_; ++i) f(i, y_start_ + jl, (static_cast<std::size_t>(jl) * n_ + i) * half());
  }
  // f(offset) for every local physical row: the N grid values at [offset, offset + N).
  template <class F>
  void for_each_real_row(F&& f) const {
    const std::size_t rows = static_cast<std::size_t>(x_count_) * n_;
    for (std::size_t r = 0; r < rows; ++r) f(r * real_row());
  }

  // ---- collectives (every rank calls them; identity on one rank) -----------------------------
  double sum(double local) const;
  double max(double local) const;
  void sum(std::vector<double>& values) const;  // element-wise, in place
  bool any(bool local) const;
  void broadcast(std::string& text) const;      // root's text to every rank
  // Every rank's `part` (all of one size), concatenated in rank order, on every rank.
  std::vector<double> all_gather(const std::vector<double>& part) const;
  // Every rank's `part` (sizes may differ), concatenated in rank order, on every rank.
  std::vector<std::byte> all_gather_bytes(const std::vector<std::byte>& part) const;
  // All-to-all of byte messages: outgoing[r] goes to rank r (outgoing.size() == ranks(), the
  // entry of this rank itself included); returns incoming[r], what rank r sent to this one. One
  // MPI_Alltoall of the sizes and one MPI_Alltoallv of the bytes. Throws std::invalid_argument for
  // a wrong outgoing.size() and std::length_error for a message of 2 GiB or more.
  std::vector<std::vector<std::byte>> exchange(std::vector<std::vector<std::byte>> outgoing) const;

  // This rank's part of a whole spectral array in the serial layout (i, j, kz), present on this
  // rank; `components` interleaved doubles per mode (2 for a complex array). Files are read slab by
  // slab instead (flow/slab_hdf5.hpp).
  void take_spectral(const double* whole, double* local, int components) const;

  // Runs `action` on the root alone (writing a file, claiming a folder) and tells every rank whether
  // it failed: the root rethrows its exception, every other rank throws RootFailed with the root's
  // message — std::invalid_argument's kind if `is_usage` says the root's error was a refused input —
  // so no rank waits for one that has given up.
  void on_root(const std::function<void()>& action,
               const std::function<bool(const std::exception&)>& is_usage = {}) const;

 private:
  void check_exchange_size(std::size_t messages) const;

  int n_;
  Ranks communicator_;
  int ranks_ = 1;
  int rank_ = 0;
  int x_start_ = 0, x_count_ = 0, y_start_ = 0, y_count_ = 0;
};

// The rank counts an N³ grid allows, for messages ("1, 2, 3, 4, 6, 8, 12, 24").
std::string allowed_rank_counts(int n);

}  // namespace agglo::flow
