#pragma once
// Ghost (halo) planes of a physical field distributed in x slabs (flow/slab_decomposition.hpp), the
// ground of the fluid–particle coupling on several MPI ranks: interpolation of grid fields at the
// points of this rank's slab (fill(), then PeriodicInterpolator::apply) and its transpose, spreading
// point forces onto the grid (PeriodicInterpolator::spread, then accumulate()).
//
// Width. A tensor-product stencil of p nodes per direction (flow/interpolation.hpp) around a point
// of cell c = ⌊x/Δx⌋ touches the x planes c − (p/2 − 1) … c + p/2: p = 4 (cubic Lagrange, and the
// 27-cell two-way delta of dem/coupling.hpp) the planes c − 1 … c + 2, p = 6 (quintic) c − 2 … c + 3.
// A rank owns the points whose cell lies in its slab [x_start, x_start + x_count), so it needs
//   below = p/2 − 1 planes under its slab and above = p/2 over it.
// Layout. The halo array holds the global x planes x_start − below … x_start + x_count + above − 1
// (ghost planes are periodic images of their owners' planes) in unpadded rows:
//   plane i at ((i − x_start + below)·N + j)·N + k,
// the serial layout of a thinner box, so apply() and spread() run on it unchanged once localise()
// has made the stencil's x indices local.
// Exchange. The ghost plane m below the slab (m = 1 … below) belongs to the rank q = ⌈m/x_count⌉
// below this one (periodic), its local plane q·x_count − m; the ghost plane m above (m = 0 …
// above − 1) to the rank q = 1 + ⌊m/x_count⌋ above, its local plane x_count + m − q·x_count. Every
// rank sends and receives the same shifts (one MPI_Sendrecv of N² values per ghost plane), so a slab
// thinner than the halo (x_count < above) takes its planes from further ranks, and on one rank every
// ghost plane is an image of one of its own.
//   fill()        the owned planes copied from the slab; each ghost plane received from its owner;
//   accumulate()  the transpose: the owned planes added into the slab, then each ghost plane sent
//                 to its owner and added into that plane, in a fixed order (below m = 1 …, then
//                 above m = 0 …), so the result is reproducible; it differs from spreading onto the
//                 whole grid in point order by the order of the additions only (round-off).
// Both are collective on several ranks (every rank calls them); threads never call MPI.
#include <cstddef>
#include <vector>

#include "flow/interpolation.hpp"
#include "flow/slab_decomposition.hpp"

namespace agglo::flow {

class SlabHalo {
 public:
  // The halo a stencil of `points` nodes per direction needs (4 or 6). Throws
  // std::invalid_argument naming `points` otherwise.
  SlabHalo(const SlabDecomposition& layout, int points);

  const SlabDecomposition& layout() const { return layout_; }
  int points() const { return points_; }
  int below() const { return below_; }
  int above() const { return above_; }
  int planes() const { return below_ + layout_.x_count() + above_; }
  std::size_t size() const;  // of a halo array: planes()·N²
  std::vector<double> make() const { return std::vector<double>(size(), 0.0); }
  // Halo index of (i, j, k), i a global plane in [x_start − below, x_start + x_count + above).
  std::size_t index(int i, int j, int k) const {
    const std::size_t n = static_cast<std::size_t>(layout_.n());
    return (static_cast<std::size_t>(i - layout_.x_start() + below_) * n + j) * n + k;
  }

  // Whether the point of this stencil (from PeriodicInterpolator::stencil, or any stencil with its
  // node layout) is this rank's: its cell plane index[0][p/2 − 1] lies in the slab. Every point of
  // the box is exactly one rank's.
  bool owns(const PeriodicInterpolator::Stencil& s) const;
  // The stencil with its x indices made halo-local, for apply()/spread() on halo arrays. Throws
  // std::invalid_argument unless owns(s).
  PeriodicInterpolator::Stencil localise(const PeriodicInterpolator::Stencil& s) const;

  // halo ← the slab's planes and their ghosts (slab in the layout's real_index() layout).
  void fill(const double* slab, double* halo) const;
  // slab += the halo's owned planes and every rank's ghost planes of them.
  void accumulate(const double* halo, double* slab) const;

 private:
  struct Ghost {
    int slot;         // halo plane (0 … planes() − 1)
    int shift;        // owner rank − this rank
    int owner_plane;  // the owner's local plane (0 … x_count − 1)
  };
  void copy_owned(const double* slab, double* halo) const;
  // Sends `send` (N² values) to rank + to_shift and receives N² values from rank − to_shift.
  void shift_plane(const double* send, int to_shift, double* receive) const;

  SlabDecomposition layout_;
  int points_;
  int below_;
  int above_;
  std::vector<Ghost> ghosts_;
};

}  // namespace agglo::flow
