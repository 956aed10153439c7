#include "model/units.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace agglo::model {

namespace {
void require_positive(const char* what, double value) {
  if (!(value > 0.0) || !std::isfinite(value)) {
    std::ostringstream m;
    m << what << " = " << value << " is not allowed: must be a finite number > 0";
    throw std::invalid_argument(m.str());
  }
}
}  // namespace

void FlowConditions::validate() const {
  require_positive("viscosity", viscosity);
  require_positive("dissipation", dissipation);
  require_positive("u_rms", u_rms);
  require_positive("fluid_density", fluid_density);
}

double dynamic_viscosity(const FlowConditions& f) { return f.fluid_density * f.viscosity; }

void ParticleProperties::validate() const {
  require_positive("radius", radius);
  require_positive("density", density);
  if (!(surface_energy >= 0.0) || !std::isfinite(surface_energy)) {
    std::ostringstream m;
    m << "surface_energy = " << surface_energy << " is not allowed: must be a finite number >= 0";
    throw std::invalid_argument(m.str());
  }
}

double kolmogorov_time(const FlowConditions& f) { return std::sqrt(f.viscosity / f.dissipation); }
double kolmogorov_length(const FlowConditions& f) { return std::pow(f.viscosity * f.viscosity * f.viscosity / f.dissipation, 0.25); }
double taylor_reynolds_number(const FlowConditions& f) { return f.u_rms * f.u_rms * std::sqrt(15.0 / (f.viscosity * f.dissipation)); }
double mean_shear_rate(const FlowConditions& f) { return std::sqrt(f.dissipation / f.viscosity); }

double particle_response_time(double radius, double density, double dynamic_viscosity) {
  return 2.0 * density * radius * radius / (9.0 * dynamic_viscosity);
}

double stokes_number(const ParticleProperties& p, const FlowConditions& f) {
  return particle_response_time(p.radius, p.density, dynamic_viscosity(f)) / kolmogorov_time(f);
}

double adhesion_number(const ParticleProperties& p, const FlowConditions& f) {
  return p.surface_energy / (p.density * f.u_rms * f.u_rms * p.radius);
}

double impact_adhesion_number(const ParticleProperties& p, double v) {
  require_positive("mean impact velocity", v);
  return p.surface_energy / (p.density * v * v * p.radius);
}

double shear_adhesion_number(const ParticleProperties& p, double viscosity, double g) {
  require_positive("effective shear rate", g);
  return p.surface_energy / (p.radius * viscosity * g);
}

double density_for_stokes(double stokes, double radius, const FlowConditions& f) {
  require_positive("stokes", stokes);
  require_positive("radius", radius);
  return 9.0 * dynamic_viscosity(f) * stokes * kolmogorov_time(f) / (2.0 * radius * radius);
}

double surface_energy_for_adhesion(double adhesion, double radius, double density, const FlowConditions& f) {
  if (!(adhesion >= 0.0) || !std::isfinite(adhesion)) {
    std::ostringstream m;
    m << "adhesion = " << adhesion << " is not allowed: must be a finite number >= 0";
    throw std::invalid_argument(m.str());
  }
  return adhesion * density * f.u_rms * f.u_rms * radius;
}

}  // namespace agglo::model
