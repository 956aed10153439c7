#include "dem/clusters.hpp"

#include <algorithm>
#include <cmath>

#include "dem/agglomerate.hpp"
#include "dem/integrator.hpp"

namespace agglo::dem {

void classify_near_pairs(const CandidateList& candidates, const Particles& particles, const PeriodicBox& box,
                         const std::vector<Vec3>& displacement, double settled_before, ThreadPool& pool,
                         std::vector<char>& near) {
  near.assign(candidates.size(), near_class::far);
  pool.parallel_for(candidates.size(), [&](std::size_t begin, std::size_t end) {
    for (std::size_t p = begin; p < end; ++p) {
      const Candidate& c = candidates[p];
      const ContactHistory* h = candidates.history(p);
      if (h != nullptr && h->in_contact) {
        near[p] = h->formed_at <= settled_before && h->overlap >= 0.0 ? near_class::settled_bond : near_class::near;
        continue;
      }
      const Vec3 d0 = box.separation(particles.position[c.i], particles.position[c.j]);
      const double gap = minimum_gap_along_segments(d0, displacement[c.j] - displacement[c.i],
                                                    particles.radius[c.i] + particles.radius[c.j]);
      near[p] = gap < c.interaction_gap ? near_class::near : (h != nullptr ? near_class::stale : near_class::far);
    }
  });
}

std::size_t Clusters::build(std::size_t n, const CandidateList& candidates, const std::vector<char>& near,
                            const ParticlePairs& merges) {
  // Flags and a dense slot table instead of sorting: `involved` comes out sorted by particle index.
  std::size_t near_pairs = 0;
  std::vector<std::uint32_t> slot_of(n, 0);
  std::vector<char> is_involved(n, 0);
  for (std::size_t p = 0; p < candidates.size(); ++p) {
    if (!near[p]) continue;
    is_involved[candidates[p].i] = 1;
    is_involved[candidates[p].j] = 1;
    ++near_pairs;
  }
  for (const auto& [a, b] : merges) {
    is_involved[a] = 1;
    is_involved[b] = 1;
  }
  std::vector<std::uint32_t> involved;
  for (std::size_t i = 0; i < n; ++i) {
    if (!is_involved[i]) continue;
    slot_of[i] = static_cast<std::uint32_t>(involved.size());
    involved.push_back(static_cast<std::uint32_t>(i));
  }
  UnionFind sets(involved.size());
  for (std::size_t p = 0; p < candidates.size(); ++p) {
    if (near[p]) sets.unite(slot_of[candidates[p].i], slot_of[candidates[p].j]);
  }
  for (const auto& [a, b] : merges) sets.unite(slot_of[a], slot_of[b]);
  cluster_of_.assign(n, -1);
  std::size_t cluster_count = 0;
  std::vector<std::int64_t> cluster_of_root(involved.size(), -1);
  for (std::size_t s = 0; s < involved.size(); ++s) {
    const std::size_t root = sets.find(s);
    if (cluster_of_root[root] < 0) {
      cluster_of_root[root] = static_cast<std::int64_t>(cluster_count);
      if (members_.size() <= cluster_count) members_.emplace_back();
      members_[cluster_count].clear();
      ++cluster_count;
    }
    cluster_of_[involved[s]] = cluster_of_root[root];
    members_[static_cast<std::size_t>(cluster_of_root[root])].push_back(involved[s]);
  }
  members_.resize(cluster_count);
  if (pairs_.size() < cluster_count) pairs_.resize(cluster_count);
  for (std::size_t c = 0; c < cluster_count; ++c) pairs_[c].clear();
  for (std::size_t p = 0; p < candidates.size(); ++p) {
    const auto ci = cluster_of_[candidates[p].i];
    if (ci >= 0 && ci == cluster_of_[candidates[p].j]) pairs_[static_cast<std::size_t>(ci)].push_back(p);
  }
  return near_pairs;
}

std::vector<char> Clusters::settled(const CandidateList& candidates, const std::vector<char>& near,
                                    const ParticlePairs& merges, const std::vector<double>& last_hit_time,
                                    double settled_before) const {
  std::vector<char> settled(count(), 1);
  for (std::size_t p = 0; p < candidates.size(); ++p) {
    if (near[p] == near_class::near) settled[static_cast<std::size_t>(cluster_of_[candidates[p].i])] = 0;
  }
  for (const auto& [a, b] : merges) settled[static_cast<std::size_t>(cluster_of_[a])] = 0;
  for (std::size_t c = 0; c < count(); ++c) {
    for (const std::uint32_t i : members_[c]) {
      if (last_hit_time[i] > settled_before) {
        settled[c] = 0;
        break;
      }
    }
  }
  return settled;
}

void ClusterMotion::reset(std::size_t particles) {
  left.store(false);
  excursion.assign(particles, 0.0);
  slot_in_result.assign(particles, 0);
}

void ClusterMotion::note(const ClusterResult& r, const Particles& particles, const PeriodicBox& box,
                         const CandidateList& candidates) {
  const std::size_t m = r.members.size();
  for (std::size_t a = 0; a < m; ++a) {
    const std::uint32_t i = r.members[a];
    // |x_k - ref| <= |x_0 - ref| + |x_k - x_0| (the trajectory is unwrapped from x_0): the exact
    // periodic distances are only needed for a member that the bound does not clear.
    const Vec3& x0 = particles.position[i];
    slot_in_result[i] = static_cast<std::uint32_t>(a);
    if (r.rigid) {
      // A straight segment: its farthest point from any reference is an end point.
      excursion[i] = (r.x[a] - x0).norm();
      if (candidates.outside(box, i, r.x[a])) left.store(true, std::memory_order_relaxed);
      continue;
    }
    double farthest = 0.0;
    for (std::size_t k = a; k < r.trajectory.size(); k += m)
      farthest = std::max(farthest, (r.trajectory[k] - x0).squaredNorm());
    excursion[i] = std::sqrt(farthest);
    if (box.separation(candidates.reference_position(i), x0).norm() + excursion[i] <= 0.5 * candidates.skin()) continue;
    for (std::size_t k = a; k < r.trajectory.size(); k += m) {
      if (candidates.outside(box, i, r.trajectory[k])) {
        left.store(true, std::memory_order_relaxed);
        break;
      }
    }
  }
}

bool free_particle_leaves(const Clusters& clusters, const Particles& particles, const PeriodicBox& box,
                          const CandidateList& candidates, const std::vector<Vec3>& displacement, ThreadPool& pool) {
  std::atomic<bool> left{false};
  pool.parallel_for(particles.size(), [&](std::size_t begin, std::size_t end) {
    for (std::size_t i = begin; i < end && !left.load(std::memory_order_relaxed); ++i) {
      if (clusters.of(i) < 0 && candidates.outside(box, i, Vec3(particles.position[i] + displacement[i])))
        left.store(true, std::memory_order_relaxed);
    }
  });
  return left.load();
}

bool find_conflicts(const CandidateList& candidates, const Particles& particles, const PeriodicBox& box,
                    const Clusters& clusters, const std::vector<ClusterResult>& results, const ClusterMotion& motion,
                    const std::vector<Vec3>& displacement, int substeps, ThreadPool& pool, ParticlePairs& merges) {
  auto position_at = [&](std::uint32_t i, int k) -> Vec3 {
    const auto c = clusters.of(i);
    if (c < 0) return particles.position[i] + (static_cast<double>(k) / substeps) * displacement[i];
    const ClusterResult& r = results[static_cast<std::size_t>(c)];
    if (r.rigid) {
      const Vec3& x0 = particles.position[i];
      return Vec3(x0 + (static_cast<double>(k) / substeps) * (r.x[motion.slot_in_result[i]] - x0));
    }
    return r.trajectory[static_cast<std::size_t>(k - 1) * r.members.size() + motion.slot_in_result[i]];
  };
  auto farthest_excursion = [&](std::uint32_t i) {
    return clusters.of(i) < 0 ? displacement[i].norm() : motion.excursion[i];  // free: straight segment
  };
  std::vector<char> conflict(candidates.size(), 0);
  pool.parallel_for(candidates.size(), [&](std::size_t begin, std::size_t end) {
    for (std::size_t p = begin; p < end; ++p) {
      const Candidate& c = candidates[p];
      if (clusters.of(c.i) == clusters.of(c.j) || (clusters.of(c.i) < 0 && clusters.of(c.j) < 0)) continue;
      const double radius_sum = particles.radius[c.i] + particles.radius[c.j];
      // |d_k| >= |d_0| - |x_i,k - x_i,0| - |x_j,k - x_j,0|: most pairs are cleared without the sub-steps.
      if (box.separation(particles.position[c.i], particles.position[c.j]).norm() - radius_sum -
              farthest_excursion(c.i) - farthest_excursion(c.j) >=
          c.interaction_gap)
        continue;
      for (int k = 1; k <= substeps; ++k) {
        if (box.separation(position_at(c.i, k), position_at(c.j, k)).norm() - radius_sum < c.interaction_gap) {
          conflict[p] = 1;
          break;
        }
      }
    }
  });
  bool any_conflict = false;
  for (std::size_t p = 0; p < candidates.size(); ++p) {
    if (conflict[p]) {
      merges.emplace_back(candidates[p].i, candidates[p].j);
      any_conflict = true;
    }
  }
  return any_conflict;
}

}  // namespace agglo::dem
