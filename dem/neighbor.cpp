#include "dem/neighbor.hpp"

#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace agglo::dem {

int CellList::cell_coordinate(double x) const {
  const int k = static_cast<int>(box_.wrap(x) / cell_width_);
  return std::clamp(k, 0, cells_per_side_ - 1);
}

void CellList::build(const std::vector<Vec3>& positions, const PeriodicBox& box, double cutoff) {
  if (!(cutoff > 0.0) || cutoff > 0.5 * box.length()) {
    std::ostringstream m;
    m << "neighbour cutoff = " << cutoff << " is not allowed: must be > 0 and <= half the box length ("
      << 0.5 * box.length() << ")";
    throw std::invalid_argument(m.str());
  }
  if (positions.size() >= std::numeric_limits<std::uint32_t>::max()) {
    throw std::invalid_argument("neighbour search: too many particles for 32-bit ids");
  }
  positions_ = &positions;
  box_ = box;
  cutoff_ = cutoff;
  const double by_cutoff = std::floor(box.length() / cutoff);
  const double by_count = std::max(1.0, std::ceil(std::cbrt(4.0 * static_cast<double>(positions.size()))));
  cells_per_side_ = static_cast<int>(std::max(1.0, std::min({by_cutoff, by_count, 1024.0})));
  cell_width_ = box.length() / cells_per_side_;
  if (cells_per_side_ >= 3) {
    offsets_ = {-1, 0, 1};
  } else if (cells_per_side_ == 2) {
    offsets_ = {0, 1};
  } else {
    offsets_ = {0};
  }
  const std::size_t cells = static_cast<std::size_t>(cells_per_side_) * cells_per_side_ * cells_per_side_;
  cell_start_.assign(cells + 1, 0);
  cell_of_particle_.resize(positions.size());
  for (std::size_t i = 0; i < positions.size(); ++i) {
    const Vec3& x = positions[i];
    const auto cell = static_cast<std::uint32_t>(
        cell_of(cell_coordinate(x.x()), cell_coordinate(x.y()), cell_coordinate(x.z())));
    cell_of_particle_[i] = cell;
    ++cell_start_[cell + 1];
  }
  for (std::size_t c = 0; c < cells; ++c) cell_start_[c + 1] += cell_start_[c];
  sorted_.resize(positions.size());
  std::vector<std::uint32_t> fill(cell_start_.begin(), cell_start_.end() - 1);
  for (std::size_t i = 0; i < positions.size(); ++i) sorted_[fill[cell_of_particle_[i]]++] = static_cast<std::uint32_t>(i);
}

std::vector<NeighborPair> find_pairs_within(const std::vector<Vec3>& positions, const PeriodicBox& box, double cutoff,
                                            ThreadPool* pool) {
  CellList cells;
  cells.build(positions, box, cutoff);
  return cells.pairs(pool);
}

std::vector<NeighborPair> find_pairs_within_brute_force(const std::vector<Vec3>& positions, const PeriodicBox& box,
                                                        double cutoff) {
  std::vector<NeighborPair> out;
  const double c2 = cutoff * cutoff;
  for (std::size_t i = 0; i < positions.size(); ++i)
    for (std::size_t j = i + 1; j < positions.size(); ++j)
      if (box.separation(positions[i], positions[j]).squaredNorm() < c2) {
        out.push_back(NeighborPair{static_cast<std::uint32_t>(i), static_cast<std::uint32_t>(j)});
      }
  return out;
}

namespace {
double two_largest_radii(const std::vector<double>& radii) {
  double first = 0.0, second = 0.0;
  for (double r : radii) {
    if (r > first) {
      second = first;
      first = r;
    } else if (r > second) {
      second = r;
    }
  }
  return first + second;
}
}  // namespace

std::vector<NeighborPair> find_close_pairs(const std::vector<Vec3>& positions, const std::vector<double>& radii,
                                           const PeriodicBox& box, double margin, ThreadPool* pool) {
  if (radii.size() != positions.size()) throw std::invalid_argument("find_close_pairs: radii and positions differ in size");
  if (positions.size() < 2) return {};
  const double cutoff = two_largest_radii(radii) + margin;
  if (cutoff <= 0.0) return {};
  CellList cells;
  cells.build(positions, box, cutoff);
  return cells.pairs_if(pool, [&](std::size_t i, std::size_t j, const Vec3&, double d2) {
    const double reach = radii[i] + radii[j] + margin;
    return reach > 0.0 && d2 < reach * reach;
  });
}

std::vector<NeighborPair> find_close_pairs_brute_force(const std::vector<Vec3>& positions,
                                                       const std::vector<double>& radii, const PeriodicBox& box,
                                                       double margin) {
  std::vector<NeighborPair> out;
  for (std::size_t i = 0; i < positions.size(); ++i)
    for (std::size_t j = i + 1; j < positions.size(); ++j) {
      const double gap = box.separation(positions[i], positions[j]).norm() - radii[i] - radii[j];
      if (gap < margin) out.push_back(NeighborPair{static_cast<std::uint32_t>(i), static_cast<std::uint32_t>(j)});
    }
  return out;
}

}  // namespace agglo::dem
