#pragma once
// O(N) neighbour search in the periodic box with cell lists.
//
// Cells are at least `cutoff` wide, so every pair closer than the cutoff sits in the same or in
// adjacent cells. The number of cells per side is capped near (4N)^(1/3) so that sparse systems do
// not pay for millions of empty cells (wider cells stay correct). With fewer than 3 cells per side
// the 27 neighbour offsets would visit a cell twice; the search then visits each distinct cell
// once, which for 1 cell per side is the brute-force double loop. Distances use the minimum
// image, which is unique only for cutoff <= L/2: larger cutoffs are rejected.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "dem/particles.hpp"
#include "dem/particles_parallel.hpp"
#include "dem/types.hpp"

namespace agglo::dem {

struct NeighborPair {
  std::uint32_t i;  // i < j
  std::uint32_t j;
  bool operator==(const NeighborPair&) const = default;
  bool operator<(const NeighborPair& o) const { return i != o.i ? i < o.i : j < o.j; }
};

class CellList {
 public:
  // Sorts the positions (inside [0, L)^3 or anywhere: they are wrapped) into cells at least
  // `cutoff` wide. Throws std::invalid_argument for cutoff <= 0 or cutoff > L/2, or more than
  // 2^32 - 1 particles.
  void build(const std::vector<Vec3>& positions, const PeriodicBox& box, double cutoff);

  double cutoff() const { return cutoff_; }
  int cells_per_side() const { return cells_per_side_; }

  // Every pair i < j with minimum-image distance below the cutoff for which
  // accept(i, j, d_ij, |d_ij|^2) is true, d_ij = minimum_image(x_j - x_i). Sorted by (i, j);
  // identical for any thread count. `accept` must be safe to call concurrently.
  template <class Accept>
  std::vector<NeighborPair> pairs_if(ThreadPool* pool, Accept&& accept) const;

  std::vector<NeighborPair> pairs(ThreadPool* pool = nullptr) const {
    return pairs_if(pool, [](std::size_t, std::size_t, const Vec3&, double) { return true; });
  }

 private:
  int cell_coordinate(double x) const;
  std::size_t cell_of(int a, int b, int c) const {
    return (static_cast<std::size_t>(a) * cells_per_side_ + b) * cells_per_side_ + c;
  }
  template <class Accept>
  void pairs_of(std::size_t i, Accept& accept, std::vector<NeighborPair>& out) const;

  const std::vector<Vec3>* positions_ = nullptr;
  PeriodicBox box_{};
  double cutoff_ = 0.0;
  int cells_per_side_ = 1;
  double cell_width_ = 0.0;
  std::vector<std::uint32_t> cell_start_;  // size cells + 1
  std::vector<std::uint32_t> sorted_;      // particle ids ordered by cell, ascending within a cell
  std::vector<std::uint32_t> cell_of_particle_;
  // Distinct neighbour-cell offsets per axis: {-1, 0, 1}, {0, 1} or {0}.
  std::vector<int> offsets_;
};

// Pairs i < j with centre distance < cutoff (cell lists) and the O(N^2) reference.
std::vector<NeighborPair> find_pairs_within(const std::vector<Vec3>& positions, const PeriodicBox& box, double cutoff,
                                            ThreadPool* pool = nullptr);
std::vector<NeighborPair> find_pairs_within_brute_force(const std::vector<Vec3>& positions, const PeriodicBox& box,
                                                        double cutoff);

// Pairs i < j of spheres whose surface gap |d| - r_i - r_j is below `margin` (any radius ratio:
// the cells are sized for the two largest radii). margin may be negative (overlap only).
std::vector<NeighborPair> find_close_pairs(const std::vector<Vec3>& positions, const std::vector<double>& radii,
                                           const PeriodicBox& box, double margin, ThreadPool* pool = nullptr);
std::vector<NeighborPair> find_close_pairs_brute_force(const std::vector<Vec3>& positions,
                                                       const std::vector<double>& radii, const PeriodicBox& box,
                                                       double margin);

// ---- implementation of the templates ----

template <class Accept>
void CellList::pairs_of(std::size_t i, Accept& accept, std::vector<NeighborPair>& out) const {
  const std::vector<Vec3>& x = *positions_;
  const double cutoff2 = cutoff_ * cutoff_;
  const std::uint32_t home = cell_of_particle_[i];
  const int n = cells_per_side_;
  const int a = static_cast<int>(home / (static_cast<std::size_t>(n) * n));
  const int b = static_cast<int>((home / n) % n);
  const int c = static_cast<int>(home % n);
  for (int da : offsets_)
    for (int db : offsets_)
      for (int dc : offsets_) {
        const std::size_t cell = cell_of((a + da + n) % n, (b + db + n) % n, (c + dc + n) % n);
        for (std::uint32_t k = cell_start_[cell]; k < cell_start_[cell + 1]; ++k) {
          const std::uint32_t j = sorted_[k];
          if (j <= i) continue;
          const Vec3 d = box_.minimum_image(x[j] - x[i]);
          const double d2 = d.squaredNorm();
          if (d2 < cutoff2 && accept(i, static_cast<std::size_t>(j), d, d2)) {
            out.push_back(NeighborPair{static_cast<std::uint32_t>(i), j});
          }
        }
      }
}

template <class Accept>
std::vector<NeighborPair> CellList::pairs_if(ThreadPool* pool, Accept&& accept) const {
  const std::size_t count = positions_ ? positions_->size() : 0;
  // Fixed chunks (independent of the thread count) so the work split never changes the output.
  constexpr std::size_t chunk = 2048;
  const std::size_t chunks = (count + chunk - 1) / chunk;
  std::vector<std::vector<NeighborPair>> found(chunks);
  auto work = [&](std::size_t begin, std::size_t end) {
    for (std::size_t q = begin; q < end; ++q) {
      auto& out = found[q];
      const std::size_t hi = std::min(count, (q + 1) * chunk);
      for (std::size_t i = q * chunk; i < hi; ++i) {
        const std::size_t first = out.size();
        pairs_of(i, accept, out);
        std::sort(out.begin() + static_cast<std::ptrdiff_t>(first), out.end());
      }
    }
  };
  if (pool) {
    pool->parallel_for(chunks, work);
  } else {
    work(0, chunks);
  }
  std::size_t total = 0;
  for (const auto& f : found) total += f.size();
  std::vector<NeighborPair> result;
  result.reserve(total);
  for (const auto& f : found) result.insert(result.end(), f.begin(), f.end());
  return result;
}

}  // namespace agglo::dem
