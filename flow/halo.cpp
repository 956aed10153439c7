#include "flow/halo.hpp"

#include <algorithm>
#include <sstream>
#include <stdexcept>

#ifdef AGGLO_HAVE_MPI
#include <mpi.h>
#endif

namespace agglo::flow {

SlabHalo::SlabHalo(const SlabDecomposition& layout, int points)
    : layout_(layout), points_(points), below_(points / 2 - 1), above_(points / 2) {
  if (points != 4 && points != 6) {
    std::ostringstream m;
    m << "halo stencil points = " << points << " is not allowed: 4 or 6 nodes per direction (the stencils of "
      << "flow/interpolation.hpp)";
    throw std::invalid_argument(m.str());
  }
  const int count = layout_.x_count();
  for (int m = 1; m <= below_; ++m) {
    const int q = (m + count - 1) / count;
    ghosts_.push_back({below_ - m, -q, q * count - m});
  }
  for (int m = 0; m < above_; ++m) {
    const int q = 1 + m / count;
    ghosts_.push_back({below_ + count + m, q, count + m - q * count});
  }
}

std::size_t SlabHalo::size() const {
  const std::size_t n = static_cast<std::size_t>(layout_.n());
  return static_cast<std::size_t>(planes()) * n * n;
}

bool SlabHalo::owns(const PeriodicInterpolator::Stencil& s) const {
  const int cell = s.index[0][points_ / 2 - 1];
  return cell >= layout_.x_start() && cell < layout_.x_start() + layout_.x_count();
}

PeriodicInterpolator::Stencil SlabHalo::localise(const PeriodicInterpolator::Stencil& s) const {
  if (!owns(s)) {
    std::ostringstream m;
    m << "SlabHalo::localise: the point of cell plane " << s.index[0][points_ / 2 - 1] << " is not in the slab ["
      << layout_.x_start() << ", " << layout_.x_start() + layout_.x_count() << ") of rank " << layout_.rank();
    throw std::invalid_argument(m.str());
  }
  // Plane m of the stencil is the cell plane + (m − (p/2 − 1)), unwrapped: halo plane
  // (cell − x_start) + below + m − (p/2 − 1) = (cell − x_start) + m, since below = p/2 − 1.
  PeriodicInterpolator::Stencil local = s;
  const int offset = s.index[0][points_ / 2 - 1] - layout_.x_start();
  for (int m = 0; m < points_; ++m) local.index[0][m] = offset + m;
  return local;
}

void SlabHalo::copy_owned(const double* slab, double* halo) const {
  const int n = layout_.n();
  for (int il = 0; il < layout_.x_count(); ++il) {
    const int i = layout_.x_start() + il;
    for (int j = 0; j < n; ++j) {
      const double* from = slab + layout_.real_index(i, j, 0);
      std::copy(from, from + n, halo + index(i, j, 0));
    }
  }
}

void SlabHalo::fill(const double* slab, double* halo) const {
  copy_owned(slab, halo);
  const std::size_t plane = static_cast<std::size_t>(layout_.n()) * layout_.n();
  // Every rank's ghost g is received from rank + shift; this rank sends its plane owner_plane to
  // the rank − shift, whose ghost g it is.
  for (const Ghost& g : ghosts_)
    shift_plane(halo + static_cast<std::size_t>(below_ + g.owner_plane) * plane, -g.shift,
                halo + static_cast<std::size_t>(g.slot) * plane);
}

void SlabHalo::accumulate(const double* halo, double* slab) const {
  const int n = layout_.n();
  const std::size_t plane = static_cast<std::size_t>(n) * n;
  auto add_plane = [&](const double* values, int local_plane) {
    const int i = layout_.x_start() + local_plane;
    for (int j = 0; j < n; ++j) {
      const double* from = values + static_cast<std::size_t>(j) * n;
      double* to = slab + layout_.real_index(i, j, 0);
      for (int k = 0; k < n; ++k) to[k] += from[k];
    }
  };
  for (int il = 0; il < layout_.x_count(); ++il) add_plane(halo + static_cast<std::size_t>(below_ + il) * plane, il);
  std::vector<double> received(plane);
  for (const Ghost& g : ghosts_) {
    shift_plane(halo + static_cast<std::size_t>(g.slot) * plane, g.shift, received.data());
    add_plane(received.data(), g.owner_plane);
  }
}

void SlabHalo::shift_plane(const double* send, int to_shift, double* receive) const {
  const std::size_t plane = static_cast<std::size_t>(layout_.n()) * layout_.n();
  const int ranks = layout_.ranks();
  const int to = ((layout_.rank() + to_shift) % ranks + ranks) % ranks;
  const int from = ((layout_.rank() - to_shift) % ranks + ranks) % ranks;
  if (!layout_.distributed() || to == layout_.rank()) {
    // One rank, or a shift by a multiple of the rank count: the plane is this rank's own.
    std::copy(send, send + plane, receive);
    return;
  }
#ifdef AGGLO_HAVE_MPI
  MPI_Comm comm = *static_cast<MPI_Comm*>(layout_.mpi_comm());
  MPI_Sendrecv(send, static_cast<int>(plane), MPI_DOUBLE, to, 0, receive, static_cast<int>(plane), MPI_DOUBLE, from,
               0, comm, MPI_STATUS_IGNORE);
#else
  (void)from;
  throw std::logic_error("SlabHalo: several ranks in a build without MPI");
#endif
}

}  // namespace agglo::flow
