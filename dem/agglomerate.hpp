#pragma once
// Agglomerates = connected components of the bond graph. A bond is every pair that is currently in
// contact (ContactHistory::in_contact, i.e. formed at h < h_min and not yet stretched beyond
// -delta_C), whatever its age: a fresh contact already holds the two bodies together, and whether
// it counts as a sticking collision (age >= tau_C) is an event-classification question (events.hpp),
// not a connectivity question. Components come from union-find, O(N alpha(N)).
#include <cstddef>
#include <cstdint>
#include <map>
#include <vector>

#include "dem/neighbor.hpp"
#include "dem/particles.hpp"

namespace agglo::dem {

class UnionFind {
 public:
  explicit UnionFind(std::size_t n = 0) { reset(n); }
  void reset(std::size_t n);
  std::size_t find(std::size_t a);
  // Returns true if a and b were in different sets.
  bool unite(std::size_t a, std::size_t b);
  std::size_t size_of(std::size_t a) { return size_[find(a)]; }
  std::size_t elements() const { return parent_.size(); }

 private:
  std::vector<std::size_t> parent_;
  std::vector<std::size_t> size_;
};

struct Agglomerates {
  // label[i]: agglomerate of particle i; agglomerates are numbered 0.. in the order of their
  // smallest particle id (so the numbering depends only on the bond graph).
  std::vector<std::uint32_t> label;
  std::vector<std::uint32_t> size;       // number of primary particles A
  std::vector<Vec3> centre_of_mass;      // inside [0, L)^3
  std::vector<double> gyration_radius;   // of the centres (point masses): sqrt(sum m |x - x_cm|^2 / sum m)
  std::vector<double> solid_gyration_radius;  // of solid spheres: adds (3/5) r^2 per sphere; = sqrt(3/5) r for a singlet

  std::size_t count() const { return size.size(); }
  // N(A): number of agglomerates of each size.
  std::map<std::uint32_t, std::size_t> size_distribution() const;
};

// Builds the agglomerates from the bonds (pairs i < j in contact). Positions are unwrapped through
// the bonds (each bond joins the minimum images), so agglomerates that straddle the periodic boundary
// get the right centre and gyration radius. Throws std::invalid_argument for a bond index out of range.
Agglomerates find_agglomerates(const Particles& particles, const PeriodicBox& box, const std::vector<NeighborPair>& bonds);

}  // namespace agglo::dem
