#pragma once
// Particle state of the DEM (paper Sec. 2.2, eq:eoma / eq:eomb) in a triply periodic box.
// Structure of arrays: one std::vector per quantity, index = particle id. All values dimensionless
// (docs/design.md §2): length L0 = 1 mm, velocity U0 = 10 m/s, time T0 = 1e-4 s, mass M0 = 1e-9 kg,
// density M0/L0^3 = 1 kg/m^3 (the fluid density is 1).
// Spheres: mass m = (4/3) pi r^3 rho_p, moment of inertia I = (2/5) m r^2.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "dem/types.hpp"

namespace agglo::dem {

// The periodic box [0, L)^3. Default L = 2 pi (the DNS domain).
class PeriodicBox {
 public:
  explicit PeriodicBox(double length = 6.283185307179586);  // throws std::invalid_argument if length <= 0
  double length() const { return length_; }
  double volume() const { return length_ * length_ * length_; }

  // The image of x inside [0, L)^3.
  Vec3 wrap(const Vec3& x) const;
  double wrap(double x) const;
  // The shortest periodic image of a separation vector: each component in [-L/2, L/2].
  Vec3 minimum_image(const Vec3& d) const;
  // d − minimum_image(d): the whole-box multiple removed from each component.
  Vec3 image_offset(const Vec3& d) const;
  // minimum_image(to - from).
  Vec3 separation(const Vec3& from, const Vec3& to) const { return minimum_image(to - from); }

 private:
  double length_;
  double inverse_length_;
};

double sphere_volume(double radius);
double sphere_mass(double radius, double density);
double sphere_moment_of_inertia(double radius, double density);  // (2/5) m r^2

struct Particles {
  std::vector<Vec3> position;          // inside [0, L)^3
  std::vector<Vec3> velocity;
  std::vector<Vec3> angular_velocity;  // rotation rate Omega
  std::vector<double> radius;
  std::vector<double> density;
  std::vector<double> mass;     // derived from radius and density
  std::vector<double> inertia;  // derived from radius and density

  std::size_t size() const { return position.size(); }
  // Appends a sphere; returns its index. Throws std::invalid_argument for radius <= 0 or
  // density <= 0 or non-finite state.
  std::size_t add(const Vec3& x, const Vec3& v, const Vec3& omega, double radius, double density);
  void reserve(std::size_t n);
  double max_radius() const;
  // Total linear momentum sum m v and angular momentum about the origin sum (I Omega + m x × v)
  // (the latter is meaningful only for particles that do not cross the box boundary).
  Vec3 linear_momentum() const;
  Vec3 angular_momentum() const;
  // Exact equality of every array (for restart tests).
  bool operator==(const Particles& other) const = default;
};

// N equal spheres placed uniformly at random without overlap: every surface gap is >= min_gap.
// Sequential random sequential addition with std::mt19937_64(seed): the result depends only on the
// arguments (not on threads). Throws std::invalid_argument for bad arguments and
// std::runtime_error naming N, the volume fraction reached and the attempts made if a particle
// cannot be placed in max_attempts_per_particle tries.
Particles seed_monodisperse(std::size_t count, double radius, double density, const PeriodicBox& box,
                            std::uint64_t seed, double min_gap = 0.0,
                            std::size_t max_attempts_per_particle = 100000);

}  // namespace agglo::dem
