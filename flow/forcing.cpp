#include "flow/forcing.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace agglo::flow {

ForcingScheme parse_forcing_scheme(const std::string& keyword) {
  if (keyword == "none") return ForcingScheme::none;
  if (keyword == "constant-power") return ForcingScheme::constant_power;
  if (keyword == "constant-energy") return ForcingScheme::constant_energy;
  throw std::invalid_argument("forcing scheme = " + keyword +
                              " is not allowed: none, constant-power or constant-energy");
}

std::string to_string(ForcingScheme scheme) {
  switch (scheme) {
    case ForcingScheme::none: return "none";
    case ForcingScheme::constant_power: return "constant-power";
    case ForcingScheme::constant_energy: return "constant-energy";
  }
  return "none";
}

namespace {
void require(bool ok, const char* name, double value, const char* allowed) {
  if (ok) return;
  std::ostringstream m;
  m << name << " = " << value << " is not allowed: " << allowed;
  throw std::invalid_argument(m.str());
}
}  // namespace

void validate(const ForcingParameters& p) {
  if (p.scheme == ForcingScheme::none) return;
  require(std::isfinite(p.band_wavenumber) && p.band_wavenumber >= 1.0, "forcing band wavenumber k_f",
          p.band_wavenumber, "a finite number >= 1 (the band 0 < |k| <= k_f must hold modes)");
  if (p.scheme == ForcingScheme::constant_power)
    require(std::isfinite(p.power) && p.power > 0.0, "forcing power", p.power, "a finite number > 0");
  if (p.scheme == ForcingScheme::constant_energy) {
    require(std::isfinite(p.target_energy) && p.target_energy > 0.0, "forcing target energy", p.target_energy,
            "a finite number > 0");
    require(std::isfinite(p.relaxation_time) && p.relaxation_time > 0.0, "forcing relaxation time",
            p.relaxation_time, "a finite number > 0");
  }
}

double band_forcing_coefficient(double power, double band_energy) {
  if (!(band_energy > 0.0)) return 0.0;
  return power / (2.0 * band_energy);
}

double constant_energy_power(double dissipation, double body_force_power, double energy, double target_energy,
                             double relaxation_time) {
  return dissipation - body_force_power + (target_energy - energy) / relaxation_time;
}

double forcing_power(const ForcingParameters& p, double energy, double dissipation, double body_force_power) {
  switch (p.scheme) {
    case ForcingScheme::none: return 0.0;
    case ForcingScheme::constant_power: return p.power;
    case ForcingScheme::constant_energy:
      return constant_energy_power(dissipation, body_force_power, energy, p.target_energy, p.relaxation_time);
  }
  return 0.0;
}

}  // namespace agglo::flow
