#include "dem/particle_domain.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include "flow/interpolation.hpp"

namespace agglo::dem {

ParticleDomain::ParticleDomain(const flow::SlabDecomposition& layout, double box_length)
    : layout_(layout), length_(box_length), plane_width_(box_length / layout.n()) {
  if (!(box_length > 0.0) || !std::isfinite(box_length)) {
    std::ostringstream m;
    m << "ParticleDomain: box length " << box_length << " is not allowed: finite and > 0";
    throw std::invalid_argument(m.str());
  }
}

int ParticleDomain::owner_of(double x) const {
  return layout_.owner_of_x_plane(flow::grid_coordinate(x, layout_.n(), length_).cell);
}

double ParticleDomain::distance_to_slab(double x, int r) const {
  const double lower = static_cast<double>(r * layout_.x_count()) * plane_width_;
  const double upper = lower + static_cast<double>(layout_.x_count()) * plane_width_;
  double folded = std::fmod(x, length_);
  if (folded < 0.0) folded += length_;
  if (folded >= lower && folded < upper) return 0.0;
  // Outside: the gap to the lower edge going up, or to the upper edge going down, whichever is shorter.
  double up = lower - folded, down = folded - upper;
  if (up < 0.0) up += length_;
  if (down < 0.0) down += length_;
  return std::min(up, down);
}

void ParticleDomain::check_width(double width) {
  if (!(width >= 0.0) || !std::isfinite(width)) {
    std::ostringstream m;
    m << "ParticleDomain: ghost width " << width << " is not allowed: finite and >= 0";
    throw std::invalid_argument(m.str());
  }
}

void ParticleDomain::throw_not_owned(std::uint64_t id) const {
  std::ostringstream m;
  m << "ParticleDomain::ghosts: particle " << id << " is not rank " << rank() << "'s (migrate() first)";
  throw std::logic_error(m.str());
}

void ParticleDomain::ghost_ranks(double x, double width, std::vector<int>& out) const {
  check_width(width);
  out.clear();
  const int p = ranks();
  if (p == 1) return;
  const int owner = owner_of(x);
  if (2.0 * width >= length_) {
    for (int r = 0; r < p; ++r)
      if (r != owner) out.push_back(r);
    return;
  }
  // Candidates: the ranks whose slabs meet [x − width, x + width], one plane wider on each side
  // (counted on the unfolded line, so a range that wraps round the box is walked once); each is
  // kept only if its slab is within the width exactly.
  const double scale = layout_.n() / length_;
  const double folded = flow::grid_coordinate(x, layout_.n(), length_).s / scale;
  const long lowest = static_cast<long>(std::floor((folded - width) * scale)) - 1;
  const long highest = static_cast<long>(std::floor((folded + width) * scale)) + 1;
  const long planes = layout_.x_count();
  auto slab_of = [planes](long plane) { return plane >= 0 ? plane / planes : -((-plane + planes - 1) / planes); };
  const long first = slab_of(lowest), last = std::min(slab_of(highest), first + p - 1);
  for (long q = first; q <= last; ++q) {
    const int r = static_cast<int>(((q % p) + p) % p);
    if (r != owner && distance_to_slab(x, r) <= width) out.push_back(r);
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
}

}  // namespace agglo::dem
