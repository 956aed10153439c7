#include "dem/particles.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>

namespace agglo::dem {

PeriodicBox::PeriodicBox(double length) : length_(length), inverse_length_(1.0 / length) {
  if (!(length > 0.0) || !std::isfinite(length)) {
    std::ostringstream m;
    m << "box length = " << length << " is not allowed: must be a finite positive number";
    throw std::invalid_argument(m.str());
  }
}

double PeriodicBox::wrap(double x) const {
  double w = x - length_ * std::floor(x * inverse_length_);
  // floor can leave w == L for x slightly below a multiple of L.
  if (w >= length_) w -= length_;
  if (w < 0.0) w = 0.0;
  return w;
}

Vec3 PeriodicBox::wrap(const Vec3& x) const { return Vec3(wrap(x.x()), wrap(x.y()), wrap(x.z())); }

Vec3 PeriodicBox::minimum_image(const Vec3& d) const {
  Vec3 r;
  for (int k = 0; k < 3; ++k) r[k] = d[k] - length_ * std::nearbyint(d[k] * inverse_length_);
  return r;
}

Vec3 PeriodicBox::image_offset(const Vec3& d) const {
  Vec3 r;
  for (int k = 0; k < 3; ++k) r[k] = length_ * std::nearbyint(d[k] * inverse_length_);
  return r;
}

double sphere_volume(double radius) { return 4.0 / 3.0 * std::numbers::pi * radius * radius * radius; }
double sphere_mass(double radius, double density) { return sphere_volume(radius) * density; }
double sphere_moment_of_inertia(double radius, double density) {
  return 0.4 * sphere_mass(radius, density) * radius * radius;
}

std::size_t Particles::add(const Vec3& x, const Vec3& v, const Vec3& omega, double r, double rho) {
  if (!(r > 0.0) || !std::isfinite(r)) {
    std::ostringstream m;
    m << "particle radius = " << r << " is not allowed: must be a finite positive number";
    throw std::invalid_argument(m.str());
  }
  if (!(rho > 0.0) || !std::isfinite(rho)) {
    std::ostringstream m;
    m << "particle density = " << rho << " is not allowed: must be a finite positive number";
    throw std::invalid_argument(m.str());
  }
  if (!x.allFinite() || !v.allFinite() || !omega.allFinite()) {
    throw std::invalid_argument("particle position, velocity and angular velocity must be finite");
  }
  position.push_back(x);
  velocity.push_back(v);
  angular_velocity.push_back(omega);
  radius.push_back(r);
  density.push_back(rho);
  mass.push_back(sphere_mass(r, rho));
  inertia.push_back(sphere_moment_of_inertia(r, rho));
  return position.size() - 1;
}

void Particles::reserve(std::size_t n) {
  position.reserve(n);
  velocity.reserve(n);
  angular_velocity.reserve(n);
  radius.reserve(n);
  density.reserve(n);
  mass.reserve(n);
  inertia.reserve(n);
}

double Particles::max_radius() const {
  return radius.empty() ? 0.0 : *std::max_element(radius.begin(), radius.end());
}

Vec3 Particles::linear_momentum() const {
  Vec3 p = Vec3::Zero();
  for (std::size_t i = 0; i < size(); ++i) p += mass[i] * velocity[i];
  return p;
}

Vec3 Particles::angular_momentum() const {
  Vec3 l = Vec3::Zero();
  for (std::size_t i = 0; i < size(); ++i) {
    l += inertia[i] * angular_velocity[i] + mass[i] * position[i].cross(velocity[i]);
  }
  return l;
}

Particles seed_monodisperse(std::size_t count, double radius, double density, const PeriodicBox& box,
                            std::uint64_t seed, double min_gap, std::size_t max_attempts_per_particle) {
  if (!(min_gap >= 0.0)) {
    std::ostringstream m;
    m << "minimum seeding gap = " << min_gap << " is not allowed: must be >= 0";
    throw std::invalid_argument(m.str());
  }
  if (max_attempts_per_particle == 0) throw std::invalid_argument("max_attempts_per_particle must be >= 1");
  const double exclusion = 2.0 * radius + min_gap;  // centre distance that must not be undercut
  if (!(radius > 0.0) || exclusion >= 0.5 * box.length()) {
    std::ostringstream m;
    m << "particle radius = " << radius << " is not allowed: must be > 0 and 2 r + gap below half the box length "
      << box.length();
    throw std::invalid_argument(m.str());
  }
  Particles particles;
  particles.reserve(count);
  // A uniform grid of cells at least `exclusion` wide holding the already placed particles.
  const double L = box.length();
  const long cells_per_side = std::clamp<long>(static_cast<long>(L / exclusion), 1,
                                               std::max<long>(1, static_cast<long>(std::cbrt(2.0 * count)) + 1));
  const double cell = L / static_cast<double>(cells_per_side);
  std::vector<std::vector<std::size_t>> cells(static_cast<std::size_t>(cells_per_side * cells_per_side * cells_per_side));
  auto cell_index = [&](long a, long b, long c) {
    auto m = [&](long q) { return ((q % cells_per_side) + cells_per_side) % cells_per_side; };
    return static_cast<std::size_t>((m(a) * cells_per_side + m(b)) * cells_per_side + m(c));
  };
  const long reach = cells_per_side < 3 ? 0 : 1;  // < 3 cells per side: one loop covers everything
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uniform(0.0, L);
  const double exclusion2 = exclusion * exclusion;
  for (std::size_t n = 0; n < count; ++n) {
    bool placed = false;
    for (std::size_t attempt = 0; attempt < max_attempts_per_particle && !placed; ++attempt) {
      Vec3 x;
      x.x() = uniform(rng);
      x.y() = uniform(rng);
      x.z() = uniform(rng);
      x = box.wrap(x);
      const long a = std::min(cells_per_side - 1, static_cast<long>(x.x() / cell));
      const long b = std::min(cells_per_side - 1, static_cast<long>(x.y() / cell));
      const long c = std::min(cells_per_side - 1, static_cast<long>(x.z() / cell));
      bool free = true;
      if (reach == 0) {
        for (std::size_t j = 0; j < particles.size() && free; ++j) {
          free = box.separation(x, particles.position[j]).squaredNorm() >= exclusion2;
        }
      } else {
        for (long da = -1; da <= 1 && free; ++da)
          for (long db = -1; db <= 1 && free; ++db)
            for (long dc = -1; dc <= 1 && free; ++dc)
              for (std::size_t j : cells[cell_index(a + da, b + db, c + dc)]) {
                if (box.separation(x, particles.position[j]).squaredNorm() < exclusion2) {
                  free = false;
                  break;
                }
              }
      }
      if (free) {
        cells[cell_index(a, b, c)].push_back(particles.add(x, Vec3::Zero(), Vec3::Zero(), radius, density));
        placed = true;
      }
    }
    if (!placed) {
      std::ostringstream m;
      m << "cannot seed " << count << " particles of radius " << radius << " without overlap in a box of length "
        << L << ": particle " << n << " found no free place in " << max_attempts_per_particle
        << " attempts (volume fraction reached " << static_cast<double>(n) * sphere_volume(radius) / box.volume()
        << ")";
      throw std::runtime_error(m.str());
    }
  }
  return particles;
}

}  // namespace agglo::dem
