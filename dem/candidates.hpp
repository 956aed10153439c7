#pragma once
// The candidate pairs of a DEM step (a Verlet list over the cell list of dem/neighbor.hpp): every
// pair whose surfaces may come within PairInteraction::interaction_gap while no particle has moved
// more than half the skin from its reference position, each with a pointer to its pair history
// (dem/pair_history.hpp; nullptr = none). A cache that never changes results: not checkpointed.
#include <cstdint>
#include <vector>

#include "dem/contact.hpp"
#include "dem/neighbor.hpp"
#include "dem/pair_history.hpp"
#include "dem/particles.hpp"
#include "dem/particles_parallel.hpp"

namespace agglo::dem {

struct Candidate {
  std::uint32_t i, j;
  double interaction_gap;  // PairInteraction::interaction_gap(r_i, r_j)
};

class CandidateList {
 public:
  // Rebuilds the list with this skin and looks up each candidate's history once. Throws
  // std::invalid_argument if the neighbour range exceeds half the box.
  void rebuild(const Particles& particles, const PeriodicBox& box, const PairInteraction& pair,
               PairHistories& histories, double skin, ThreadPool& pool);
  // Rebuilds if the list is invalid or the coming free step (displacement) may leave it: a skin
  // below twice the longest step, or a particle farther than half the skin from its reference.
  // The new skin is max(skin_factor · r_max, 4 × the longest step). Returns whether it rebuilt.
  bool ensure(const Particles& particles, const PeriodicBox& box, const PairInteraction& pair,
              PairHistories& histories, const std::vector<Vec3>& displacement, double skin_factor,
              ThreadPool& pool);
  void invalidate();  // forgets everything (the history pointers too)
  bool valid() const { return valid_; }

  std::size_t size() const { return pairs_.size(); }
  const std::vector<Candidate>& pairs() const { return pairs_; }
  const Candidate& operator[](std::size_t p) const { return pairs_[p]; }
  // Candidate p's history; kept current by whoever inserts or erases histories (set_history).
  ContactHistory* history(std::size_t p) const { return history_[p]; }
  const std::vector<ContactHistory*>& histories() const { return history_; }
  void set_history(std::size_t p, ContactHistory* h) { history_[p] = h; }

  double skin() const { return skin_; }
  // Whether a particle at x (particle i) has left the region the list covers.
  bool outside(const PeriodicBox& box, std::size_t i, const Vec3& x) const {
    return box.separation(reference_position_[i], x).norm() > 0.5 * skin_;
  }
  const Vec3& reference_position(std::size_t i) const { return reference_position_[i]; }

 private:
  std::vector<Candidate> pairs_;
  std::vector<ContactHistory*> history_;
  std::vector<Vec3> reference_position_;
  double skin_ = 0.0;
  bool valid_ = false;
};

}  // namespace agglo::dem
