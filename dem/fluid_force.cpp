#include "dem/fluid_force.hpp"
#include "flow/reject.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <map>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include "dem/neighbor.hpp"

namespace agglo::dem {

namespace {
constexpr double pi = std::numbers::pi;

}  // namespace

void FluidProperties::validate() const {
  if (!(viscosity > 0.0) || !std::isfinite(viscosity)) flow::reject_value("fluid viscosity", viscosity, "must be > 0");
  if (!(density > 0.0) || !std::isfinite(density)) flow::reject_value("fluid density", density, "must be > 0");
}

double particle_reynolds_number(double diameter, const Vec3& slip_velocity, double kinematic_viscosity) {
  return diameter * slip_velocity.norm() / kinematic_viscosity;
}

double di_felice_exponent(double re_p) {
  // ln Re_p -> -inf as Re_p -> 0: the Gaussian term vanishes and zeta -> 3.7 (its Stokes limit).
  if (!(re_p > 1e-300)) return 3.7;
  const double s = 1.5 - std::log(re_p);
  return 3.7 - 0.65 * std::exp(-0.5 * s * s);
}

double di_felice_factor(double phi, double re_p) {
  if (!(phi >= 0.0) || !(phi < 1.0)) flow::reject_value("local volume fraction", phi, "must be in [0, 1)");
  if (phi == 0.0) return 1.0;
  return std::pow(1.0 - phi, 1.0 - di_felice_exponent(re_p));
}

double stokes_drag_coefficient(double mu, double d, double correction) { return 3.0 * pi * mu * d * correction; }

Vec3 stokes_drag_force(double mu, double d, const Vec3& v, const Vec3& u, double correction) {
  return stokes_drag_coefficient(mu, d, correction) * (u - v);
}

double rotational_drag_coefficient(double mu, double d) { return pi * mu * d * d * d; }

Vec3 drag_torque(double mu, double d, const Vec3& omega_p, const Vec3& vorticity) {
  return rotational_drag_coefficient(mu, d) * (0.5 * vorticity - omega_p);
}

Vec3 saffman_lift_force(double rho_f, double nu, double d, const Vec3& v, const Vec3& u, const Vec3& vorticity) {
  const double w = vorticity.norm();
  if (w == 0.0) return Vec3::Zero();
  const double mu = rho_f * nu;
  return 1.615 * d * d * std::sqrt(rho_f * mu / w) * (u - v).cross(vorticity);
}

double mei_saffman_correction(double re_p, double re_shear) {
  if (!(re_p > 0.0)) return 1.0;  // the Saffman limit
  const double beta = 0.5 * re_shear / re_p;
  const double c = 0.3314 * std::sqrt(beta);
  if (re_p <= 40.0) return std::exp(-0.1 * re_p) - c * std::expm1(-0.1 * re_p);
  return 0.0524 * std::sqrt(beta * re_p);
}

Vec3 magnus_lift_force(double rho_f, double d, const Vec3& v, const Vec3& u, const Vec3& omega_p,
                       const Vec3& vorticity) {
  return pi / 8.0 * d * d * d * rho_f * (omega_p - 0.5 * vorticity).cross(v - u);
}

void FluidForceTerms::add_drag(double beta, const Vec3& target) {
  if (drag_coefficient == 0.0) {  // the usual case: one drag law
    drag_coefficient = beta;
    drag_velocity = target;
    return;
  }
  const double total = drag_coefficient + beta;
  if (total > 0.0) drag_velocity = (drag_coefficient * drag_velocity + beta * target) / total;
  drag_coefficient = total;
}

void FluidForceTerms::add_rotational_drag(double beta, const Vec3& target) {
  if (rotation_coefficient == 0.0) {
    rotation_coefficient = beta;
    rotation_target = target;
    return;
  }
  const double total = rotation_coefficient + beta;
  if (total > 0.0) rotation_target = (rotation_coefficient * rotation_target + beta * target) / total;
  rotation_coefficient = total;
}

void StokesDrag::add(const FluidForceInput& in, FluidForceTerms& terms) const {
  terms.add_drag(stokes_drag_coefficient(fluid_.dynamic_viscosity(), 2.0 * in.radius), in.fluid.velocity);
}

void DiFeliceDrag::add(const FluidForceInput& in, FluidForceTerms& terms) const {
  const double d = 2.0 * in.radius;
  const double re_p = particle_reynolds_number(d, in.velocity - in.fluid.velocity, fluid_.viscosity);
  const double f = di_felice_factor(in.volume_fraction, re_p);
  terms.add_drag(stokes_drag_coefficient(fluid_.dynamic_viscosity(), d, f), in.fluid.velocity);
}

void DragTorque::add(const FluidForceInput& in, FluidForceTerms& terms) const {
  terms.add_rotational_drag(rotational_drag_coefficient(fluid_.dynamic_viscosity(), 2.0 * in.radius),
                            0.5 * in.fluid.vorticity);
}

void SaffmanLift::add(const FluidForceInput& in, FluidForceTerms& terms) const {
  const double d = 2.0 * in.radius;
  Vec3 f = saffman_lift_force(fluid_.density, fluid_.viscosity, d, in.velocity, in.fluid.velocity, in.fluid.vorticity);
  if (mei_) {
    const double re_p = particle_reynolds_number(d, in.velocity - in.fluid.velocity, fluid_.viscosity);
    const double re_g = in.fluid.vorticity.norm() * d * d / fluid_.viscosity;
    f *= mei_saffman_correction(re_p, re_g);
  }
  terms.force += f;
}

void MagnusLift::add(const FluidForceInput& in, FluidForceTerms& terms) const {
  terms.force += magnus_lift_force(fluid_.density, 2.0 * in.radius, in.velocity, in.fluid.velocity,
                                   in.angular_velocity, in.fluid.vorticity);
}

namespace {
using Factory = std::function<std::unique_ptr<FluidForceLaw>(const FluidProperties&)>;
const std::map<std::string, Factory>& registry() {
  static const std::map<std::string, Factory> table = {
      {"stokes-drag", [](const FluidProperties& f) { return std::make_unique<StokesDrag>(f); }},
      {"di-felice-drag", [](const FluidProperties& f) { return std::make_unique<DiFeliceDrag>(f); }},
      {"drag-torque", [](const FluidProperties& f) { return std::make_unique<DragTorque>(f); }},
      {"saffman-lift", [](const FluidProperties& f) { return std::make_unique<SaffmanLift>(f, false); }},
      {"saffman-mei-lift", [](const FluidProperties& f) { return std::make_unique<SaffmanLift>(f, true); }},
      {"magnus-lift", [](const FluidProperties& f) { return std::make_unique<MagnusLift>(f); }},
  };
  return table;
}
bool is_drag(const std::string& k) { return k == "stokes-drag" || k == "di-felice-drag"; }
bool is_saffman(const std::string& k) { return k == "saffman-lift" || k == "saffman-mei-lift"; }
}  // namespace

std::vector<std::string> fluid_force_law_keywords() {
  std::vector<std::string> keys;
  for (const auto& [k, f] : registry()) keys.push_back(k);
  return keys;
}

std::vector<std::string> paper_fluid_force_laws() {
  return {"di-felice-drag", "drag-torque", "saffman-lift", "magnus-lift"};
}

std::unique_ptr<FluidForceLaw> make_fluid_force_law(const std::string& keyword, const FluidProperties& fluid) {
  const auto it = registry().find(keyword);
  if (it == registry().end()) {
    std::ostringstream m;
    m << "fluid force law '" << keyword << "' is not known: use one of";
    for (const auto& k : fluid_force_law_keywords()) m << ' ' << k;
    throw std::invalid_argument(m.str());
  }
  return it->second(fluid);
}

FluidForceModel::FluidForceModel(const std::vector<std::string>& keywords, const FluidProperties& fluid)
    : keywords_(keywords), fluid_(fluid) {
  fluid.validate();
  int drags = 0, saffmans = 0;
  for (std::size_t a = 0; a < keywords.size(); ++a) {
    for (std::size_t b = 0; b < a; ++b) {
      if (keywords[a] == keywords[b]) throw std::invalid_argument("fluid force law '" + keywords[a] + "' is given twice");
    }
    drags += is_drag(keywords[a]);
    saffmans += is_saffman(keywords[a]);
    laws_.push_back(make_fluid_force_law(keywords[a], fluid));
  }
  if (drags > 1) throw std::invalid_argument("fluid force laws: choose one of stokes-drag and di-felice-drag");
  if (saffmans > 1) throw std::invalid_argument("fluid force laws: choose one of saffman-lift and saffman-mei-lift");
}

FluidForceTerms FluidForceModel::evaluate(const FluidForceInput& in) const {
  FluidForceTerms terms;
  for (const auto& law : laws_) law->add(in, terms);
  return terms;
}

double sphere_intersection_volume(double R, double r, double d) {
  if (R < r) std::swap(R, r);
  if (d >= R + r) return 0.0;
  if (d <= R - r) return sphere_volume(r);
  const double s = R + r - d;
  return pi * s * s * (d * d + 2.0 * d * r - 3.0 * r * r + 2.0 * d * R + 6.0 * r * R - 3.0 * R * R) / (12.0 * d);
}

std::vector<double> local_volume_fraction(const Particles& particles, const PeriodicBox& box, double sampling_factor,
                                          ThreadPool* pool) {
  if (!(sampling_factor > 1.0)) flow::reject_value("volume fraction sampling radius factor", sampling_factor, "must be > 1");
  const std::size_t n = particles.size();
  std::vector<double> phi(n, 0.0);
  if (n < 2) return phi;
  const double r_max = particles.max_radius();
  const double cutoff = std::min(0.5 * box.length(), (sampling_factor + 1.0) * r_max);
  CellList cells;
  cells.build(particles.position, box, cutoff);
  const auto pairs = cells.pairs(pool);
  // The per-pair contributions go into slots; the per-particle sums run in a fixed order.
  std::vector<double> to_i(pairs.size()), to_j(pairs.size());
  auto contributions = [&](std::size_t begin, std::size_t end) {
    for (std::size_t p = begin; p < end; ++p) {
      const auto [i, j] = pairs[p];
      const double d = box.separation(particles.position[i], particles.position[j]).norm();
      to_i[p] = sphere_intersection_volume(sampling_factor * particles.radius[i], particles.radius[j], d);
      to_j[p] = sphere_intersection_volume(sampling_factor * particles.radius[j], particles.radius[i], d);
    }
  };
  if (pool) {
    pool->parallel_for(pairs.size(), contributions);
  } else {
    contributions(0, pairs.size());
  }
  for (std::size_t p = 0; p < pairs.size(); ++p) {
    phi[pairs[p].i] += to_i[p];
    phi[pairs[p].j] += to_j[p];
  }
  for (std::size_t i = 0; i < n; ++i) {
    const double r = particles.radius[i];
    const double fluid_volume = sphere_volume(sampling_factor * r) - sphere_volume(r);
    phi[i] = std::min(phi[i] / fluid_volume, 0.99);
  }
  return phi;
}

}  // namespace agglo::dem
