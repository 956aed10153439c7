#pragma once
// dem::ParticleDomain: which MPI rank owns a particle of the DNS-DEM, and the two exchanges of the
// DEM's spatial domain decomposition (docs/mpi.md, "DNS-DEM on ranks"):
//   migrate()  every record goes to the rank that owns its particle;
//   ghosts()   copies of the records within `width` (in x) of another rank's slab go to that rank.
//
// Ownership follows the flow's x slabs (flow/slab_decomposition.hpp): the particle at x belongs to
// the rank whose slab holds its cell plane ⌊x·N/L⌋ (flow::grid_coordinate, the rule of the
// interpolation stencil and of the two-way delta), so that rank's halo (flow/halo.hpp) holds every
// grid node its fluid sampling and its back-reaction touch.
//
// Ghosts. A rank's ghosts are the particles of other ranks whose x lies within `width` of its slab
// [x_start·Δx, (x_start + x_count)·Δx), measured periodically (Δx = L/N). Only x is decomposed, so
// a ghost is a plain copy: its y and z need no image, and the DEM's minimum-image separations
// (dem/particles.hpp PeriodicBox) hold for ghosts as for owned particles as long as the box is
// wider than twice the interaction range. A slab thinner than the width takes ghosts from further
// ranks; from a width of half the box every particle is a ghost on every other rank. The width a
// step needs is the interaction range (contact, lubrication, candidate skin) — the fluid stencil
// needs none, since the owner samples and spreads through its halo.
//
// Order. Both exchanges return records sorted by id, so a rank's particles keep the relative order
// of the serial run's and loops over them visit pairs in the serial order.
//
// Records: plain data sent as bytes — standard-layout and trivially destructible, whose copy is a
// copy of its bytes (numbers, flags, std::array, fixed-size Eigen vectors; no pointers) — with an
// `id` (a particle's unique id) and a `position` whose position[0] is the particle's x (inside
// [0, L) or any periodic image).
// Collective: every rank calls migrate() and ghosts() (one all-to-all each); on one rank they only
// sort. Threads never call them.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <type_traits>
#include <vector>

#include "dem/types.hpp"
#include "flow/slab_decomposition.hpp"

namespace agglo::dem {

class ParticleDomain {
 public:
  // Throws std::invalid_argument unless box_length > 0.
  ParticleDomain(const flow::SlabDecomposition& layout, double box_length);

  const flow::SlabDecomposition& layout() const { return layout_; }
  double box_length() const { return length_; }
  int ranks() const { return layout_.ranks(); }
  int rank() const { return layout_.rank(); }

  // Only the decomposed coordinate x[0] matters.
  int owner_of(double x) const;
  int owner_of(const Vec3& x) const { return owner_of(x[0]); }
  bool owns(double x) const { return owner_of(x) == rank(); }
  bool owns(const Vec3& x) const { return owns(x[0]); }
  // The ranks other than x's owner whose slab lies within `width` of x (periodically), ascending.
  // Throws std::invalid_argument naming the ghost width unless it is finite and >= 0.
  void ghost_ranks(double x, double width, std::vector<int>& out) const;
  void ghost_ranks(const Vec3& x, double width, std::vector<int>& out) const { ghost_ranks(x[0], width, out); }
  // Periodic distance in x from x to the slab of rank r (0 inside it).
  double distance_to_slab(double x, int r) const;

  // Every rank's records, each sent to the rank that owns it; returns this rank's, sorted by id.
  template <class Record>
  std::vector<Record> migrate(const std::vector<Record>& records) const;
  // Copies of this rank's `owned` records (as migrate() returned them; std::logic_error for a
  // record of another rank) for every rank whose slab lies within `width` of them; returns the
  // records of other ranks within `width` of this rank's slab, sorted by id.
  template <class Record>
  std::vector<Record> ghosts(const std::vector<Record>& owned, double width) const;

 private:
  using Messages = std::vector<std::vector<std::byte>>;
  static void check_width(double width);
  [[noreturn]] void throw_not_owned(std::uint64_t id) const;  // std::logic_error
  template <class Record>
  static void append(std::vector<std::byte>& message, const Record& r);
  template <class Record>
  static std::vector<Record> sorted_records(const Messages& incoming);

  flow::SlabDecomposition layout_;
  double length_;
  double plane_width_;  // Δx = L/N
};

// ---- templates ----------------------------------------------------------------------------------

template <class Record>
void ParticleDomain::append(std::vector<std::byte>& message, const Record& r) {
  static_assert(std::is_standard_layout_v<Record> && std::is_trivially_destructible_v<Record>,
                "ParticleDomain records are plain data sent as bytes");
  const std::size_t at = message.size();
  message.resize(at + sizeof(Record));
  std::memcpy(message.data() + at, &r, sizeof(Record));
}

template <class Record>
std::vector<Record> ParticleDomain::sorted_records(const Messages& incoming) {
  std::vector<Record> out;
  for (const auto& message : incoming) {
    const std::size_t count = message.size() / sizeof(Record);
    const std::size_t at = out.size();
    out.resize(at + count);
    if (count > 0) std::memcpy(static_cast<void*>(out.data() + at), message.data(), count * sizeof(Record));
  }
  std::sort(out.begin(), out.end(), [](const Record& a, const Record& b) { return a.id < b.id; });
  return out;
}

template <class Record>
std::vector<Record> ParticleDomain::migrate(const std::vector<Record>& records) const {
  Messages outgoing(static_cast<std::size_t>(ranks()));
  for (const Record& r : records) append(outgoing[static_cast<std::size_t>(owner_of(r.position[0]))], r);
  return sorted_records<Record>(layout_.exchange(std::move(outgoing)));
}

template <class Record>
std::vector<Record> ParticleDomain::ghosts(const std::vector<Record>& owned, double width) const {
  check_width(width);
  Messages outgoing(static_cast<std::size_t>(ranks()));
  std::vector<int> to;
  for (const Record& r : owned) {
    if (!owns(r.position[0])) throw_not_owned(r.id);
    ghost_ranks(r.position[0], width, to);
    for (int q : to) append(outgoing[static_cast<std::size_t>(q)], r);
  }
  return sorted_records<Record>(layout_.exchange(std::move(outgoing)));
}

}  // namespace agglo::dem
