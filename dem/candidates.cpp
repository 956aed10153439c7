#include "dem/candidates.hpp"

#include <algorithm>
#include <sstream>
#include <stdexcept>

namespace agglo::dem {

void CandidateList::rebuild(const Particles& particles, const PeriodicBox& box, const PairInteraction& pair,
                            PairHistories& histories, double skin, ThreadPool& pool) {
  skin_ = skin;
  const double r_max = particles.max_radius();
  // interaction_gap grows with both radii (h_max ∝ R, delta_C ∝ R^(1/3)), so r_max bounds it.
  const double widest = 2.0 * r_max + pair.interaction_gap(r_max, r_max) + skin_;
  if (widest > 0.5 * box.length()) {
    std::ostringstream m;
    m << "the DEM neighbour range " << widest << " (2 r_max + interaction gap + skin) exceeds half the box length "
      << 0.5 * box.length() << ": the box is too small for these particles";
    throw std::invalid_argument(m.str());
  }
  CellList cells;
  cells.build(particles.position, box, widest);
  const auto& r = particles.radius;
  const auto found = cells.pairs_if(&pool, [&](std::size_t i, std::size_t j, const Vec3&, double d2) {
    const double reach = r[i] + r[j] + pair.interaction_gap(r[i], r[j]) + skin_;
    return d2 < reach * reach;
  });
  pairs_.resize(found.size());
  for (std::size_t p = 0; p < found.size(); ++p) {
    pairs_[p] = Candidate{found[p].i, found[p].j, pair.interaction_gap(r[found[p].i], r[found[p].j])};
  }
  // Pairs with a history must stay visible whatever the skin (they are within range by construction).
  // Each candidate's history is looked up here once; the step keeps the pointers current as
  // histories appear and go (the map's elements do not move when it rehashes).
  history_.resize(pairs_.size());
  pool.parallel_for(pairs_.size(), [&](std::size_t begin, std::size_t end) {
    for (std::size_t p = begin; p < end; ++p) {
      history_[p] = histories.find(pairs_[p].i, pairs_[p].j);
    }
  });
  reference_position_ = particles.position;
  valid_ = true;
}

bool CandidateList::ensure(const Particles& particles, const PeriodicBox& box, const PairInteraction& pair,
                           PairHistories& histories, const std::vector<Vec3>& displacement,
                           double skin_factor, ThreadPool& pool) {
  // The longest step and the farthest reach from the reference positions, as maxima over fixed
  // blocks (exact, so independent of the thread count).
  const std::size_t n = particles.size();
  constexpr std::size_t kBlock = 2048;
  const std::size_t blocks = (n + kBlock - 1) / kBlock;
  std::vector<double> block_step(blocks, 0.0), block_reach(blocks, 0.0);
  const bool check_reach = valid_;
  pool.parallel_for(blocks, [&](std::size_t begin, std::size_t end) {
    for (std::size_t b = begin; b < end; ++b) {
      double step = 0.0, reach = 0.0;
      for (std::size_t i = b * kBlock; i < std::min(n, (b + 1) * kBlock); ++i) {
        const double d = displacement[i].norm();
        step = std::max(step, d);
        if (check_reach) reach = std::max(reach, box.separation(reference_position_[i], particles.position[i]).norm() + d);
      }
      block_step[b] = step;
      block_reach[b] = reach;
    }
  }, 2);
  const double largest_step = blocks == 0 ? 0.0 : *std::max_element(block_step.begin(), block_step.end());
  const double wanted_skin = std::max(skin_factor * particles.max_radius(), 4.0 * largest_step);
  if (!valid_ || skin_ < 2.0 * largest_step) {
    rebuild(particles, box, pair, histories, wanted_skin, pool);
    return true;
  }
  const double worst = blocks == 0 ? 0.0 : *std::max_element(block_reach.begin(), block_reach.end());
  if (worst > 0.5 * skin_) {
    rebuild(particles, box, pair, histories, wanted_skin, pool);
    return true;
  }
  return false;
}

void CandidateList::invalidate() {
  pairs_.clear();
  history_.clear();
  reference_position_.clear();
  valid_ = false;
}

}  // namespace agglo::dem
