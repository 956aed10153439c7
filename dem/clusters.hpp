#pragma once
// The clusters of a DEM step (dem/integrator.hpp, "multiple time steps"): the near pairs among the
// candidates, the clusters they connect (union-find), which clusters are settled, how far the
// integrated members moved, and the conflicts (a cluster member coming within range of a particle
// outside its cluster at a sub-step) that make System merge clusters and redo the step.
#include <atomic>
#include <cstdint>
#include <utility>
#include <vector>

#include "dem/candidates.hpp"
#include "dem/cluster_integrator.hpp"
#include "dem/particles.hpp"
#include "dem/particles_parallel.hpp"

namespace agglo::dem {

// Classes of candidate pairs (classify_near_pairs).
namespace near_class {
inline constexpr char far = 0;
inline constexpr char near = 1;
// Far, with a left-over history (out of range, not in contact) to forget.
inline constexpr char stale = 2;
// Near: a contact formed before the settle time and not stretched (may belong to a settled cluster).
inline constexpr char settled_bond = 3;
}  // namespace near_class

using ParticlePairs = std::vector<std::pair<std::uint32_t, std::uint32_t>>;

// Near pairs: in contact, or within interaction range somewhere along the free step
// (displacement). A contact counts as settled if formed at or before settled_before and not
// stretched into the tensile branch (δ < 0) that ends in rupture at δ = −δ_C, where the JKR force
// changes ever faster with δ.
void classify_near_pairs(const CandidateList& candidates, const Particles& particles, const PeriodicBox& box,
                         const std::vector<Vec3>& displacement, double settled_before, ThreadPool& pool,
                         std::vector<char>& near);

class Clusters {
 public:
  // Union-find over the particles of near pairs and of the merged pairs only (few in a dilute
  // suspension). Clusters are numbered by their smallest particle. Returns the number of near pairs.
  std::size_t build(std::size_t particles, const CandidateList& candidates, const std::vector<char>& near,
                    const ParticlePairs& merges);
  std::size_t count() const { return members_.size(); }
  const std::vector<std::uint32_t>& members(std::size_t c) const { return members_[c]; }
  const std::vector<std::size_t>& pairs(std::size_t c) const { return pairs_[c]; }  // candidate indices
  std::int64_t of(std::size_t i) const { return cluster_of_[i]; }  // -1: a free particle
  // Settled clusters (TimeSteps::bonded, rigid agglomerates): every near pair a settled contact, no
  // member hit after settled_before, no outside particle merged in.
  std::vector<char> settled(const CandidateList& candidates, const std::vector<char>& near, const ParticlePairs& merges,
                            const std::vector<double>& last_hit_time, double settled_before) const;

 private:
  std::vector<std::int64_t> cluster_of_;
  // Member and pair lists keep their capacity between steps (thousands of small clusters per step).
  std::vector<std::vector<std::uint32_t>> members_;
  std::vector<std::vector<std::size_t>> pairs_;
};

// For each member of an integrated cluster (noted while its result is in cache): how far it gets
// from its start over the step (bounds the conflict search), its slot in its result, and whether it
// left the region the candidate list covers.
struct ClusterMotion {
  std::vector<double> excursion;
  std::vector<std::uint32_t> slot_in_result;
  std::atomic<bool> left{false};
  void reset(std::size_t particles);
  void note(const ClusterResult& result, const Particles& particles, const PeriodicBox& box,
            const CandidateList& candidates);
};

// Whether a free particle leaves the region the candidate list covers over its free step.
bool free_particle_leaves(const Clusters& clusters, const Particles& particles, const PeriodicBox& box,
                          const CandidateList& candidates, const std::vector<Vec3>& displacement, ThreadPool& pool);

// The candidate pairs across clusters (or between a cluster and a free particle) that come within
// interaction range at a sub-step, appended to `merges`. Returns whether there was any.
bool find_conflicts(const CandidateList& candidates, const Particles& particles, const PeriodicBox& box,
                    const Clusters& clusters, const std::vector<ClusterResult>& results, const ClusterMotion& motion,
                    const std::vector<Vec3>& displacement, int substeps, ThreadPool& pool, ParticlePairs& merges);

}  // namespace agglo::dem
