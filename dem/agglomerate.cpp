#include "dem/agglomerate.hpp"

#include <cmath>
#include <numeric>
#include <stdexcept>

namespace agglo::dem {

void UnionFind::reset(std::size_t n) {
  parent_.resize(n);
  std::iota(parent_.begin(), parent_.end(), std::size_t{0});
  size_.assign(n, 1);
}

std::size_t UnionFind::find(std::size_t a) {
  while (parent_[a] != a) {
    parent_[a] = parent_[parent_[a]];  // path halving
    a = parent_[a];
  }
  return a;
}

bool UnionFind::unite(std::size_t a, std::size_t b) {
  a = find(a);
  b = find(b);
  if (a == b) return false;
  if (size_[a] < size_[b]) std::swap(a, b);
  parent_[b] = a;
  size_[a] += size_[b];
  return true;
}

std::map<std::uint32_t, std::size_t> Agglomerates::size_distribution() const {
  std::map<std::uint32_t, std::size_t> n;
  for (std::uint32_t a : size) ++n[a];
  return n;
}

Agglomerates find_agglomerates(const Particles& particles, const PeriodicBox& box, const std::vector<NeighborPair>& bonds) {
  const std::size_t n = particles.size();
  UnionFind sets(n);
  for (const auto& b : bonds) {
    if (b.i >= n || b.j >= n) throw std::invalid_argument("find_agglomerates: bond refers to a particle out of range");
    sets.unite(b.i, b.j);
  }
  Agglomerates out;
  out.label.assign(n, 0);
  std::vector<std::uint32_t> label_of_root(n, UINT32_MAX);
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t root = sets.find(i);
    if (label_of_root[root] == UINT32_MAX) {
      label_of_root[root] = static_cast<std::uint32_t>(out.size.size());
      out.size.push_back(0);
    }
    out.label[i] = label_of_root[root];
    ++out.size[out.label[i]];
  }
  // Unwrap every component through its bonds (breadth-first from its smallest particle).
  std::vector<std::uint32_t> degree_start(n + 1, 0);
  for (const auto& b : bonds) {
    ++degree_start[b.i + 1];
    ++degree_start[b.j + 1];
  }
  for (std::size_t i = 0; i < n; ++i) degree_start[i + 1] += degree_start[i];
  std::vector<std::uint32_t> neighbours(degree_start[n]);
  {
    std::vector<std::uint32_t> fill(degree_start.begin(), degree_start.end() - 1);
    for (const auto& b : bonds) {
      neighbours[fill[b.i]++] = b.j;
      neighbours[fill[b.j]++] = b.i;
    }
  }
  std::vector<Vec3> unwrapped(n);
  std::vector<char> seen(n, 0);
  const std::size_t k = out.size.size();
  std::vector<Vec3> first_moment(k, Vec3::Zero());
  std::vector<double> total_mass(k, 0.0);
  std::vector<std::size_t> queue;
  for (std::size_t start = 0; start < n; ++start) {
    if (seen[start]) continue;
    queue.assign(1, start);
    seen[start] = 1;
    unwrapped[start] = particles.position[start];
    for (std::size_t q = 0; q < queue.size(); ++q) {
      const std::size_t a = queue[q];
      const std::uint32_t c = out.label[a];
      first_moment[c] += particles.mass[a] * unwrapped[a];
      total_mass[c] += particles.mass[a];
      for (std::uint32_t e = degree_start[a]; e < degree_start[a + 1]; ++e) {
        const std::uint32_t b = neighbours[e];
        if (seen[b]) continue;
        seen[b] = 1;
        unwrapped[b] = unwrapped[a] + box.separation(particles.position[a], particles.position[b]);
        queue.push_back(b);
      }
    }
  }
  std::vector<Vec3> centre(k);
  for (std::size_t c = 0; c < k; ++c) centre[c] = first_moment[c] / total_mass[c];
  std::vector<double> second(k, 0.0), solid(k, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint32_t c = out.label[i];
    const double r2 = (unwrapped[i] - centre[c]).squaredNorm();
    second[c] += particles.mass[i] * r2;
    solid[c] += particles.mass[i] * (r2 + 0.6 * particles.radius[i] * particles.radius[i]);
  }
  out.centre_of_mass.resize(k);
  out.gyration_radius.resize(k);
  out.solid_gyration_radius.resize(k);
  for (std::size_t c = 0; c < k; ++c) {
    out.centre_of_mass[c] = box.wrap(centre[c]);
    out.gyration_radius[c] = std::sqrt(second[c] / total_mass[c]);
    out.solid_gyration_radius[c] = std::sqrt(solid[c] / total_mass[c]);
  }
  return out;
}

}  // namespace agglo::dem
