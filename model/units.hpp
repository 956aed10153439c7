#pragma once
// Scales and dimensionless groups of the paper (Sec. 2.1, Table 1; docs/design.md §2).
//
// Every quantity inside agglo is dimensionless with
//   L0 = 1e-3 m, U0 = 10 m/s, T0 = L0/U0 = 1e-4 s, M0 = rho_f L0^3 = 1e-9 kg (rho_f = 1 kg/m^3).
// Derived: density scale M0/L0^3 = 1 kg/m^3, viscosity (kinematic) L0 U0 = 1e-2 m^2/s,
// dynamic viscosity M0/(L0 T0) = 1e-2 Pa s, surface energy M0/T0^2 = 0.1 J/m^2,
// dissipation U0^3/L0 = 1e6 m^2/s^3, number density 1/L0^3 = 1e9 m^-3, rate 1/T0 = 1e4 1/s,
// energy M0 L0^2/T0^2 = 1e-7 J, acceleration L0/T0^2 = 1e5 m/s^2 (g = 9.81 m/s^2 is 9.81e-5).
// The fluid density rho_f is 1 kg/m^3 by default (the mass scale's reference), so the dynamic
// viscosity mu = rho_f nu equals nu; FlowConditions::fluid_density changes it.
#include <string>

#include "model/paper_constants.hpp"

namespace agglo::model {

namespace scales {
inline constexpr double length = 1e-3;              // m
inline constexpr double velocity = 10.0;            // m/s
inline constexpr double time = length / velocity;   // s
inline constexpr double mass = 1e-9;                // kg
inline constexpr double density = mass / (length * length * length);           // kg/m^3
inline constexpr double kinematic_viscosity = length * velocity;                // m^2/s
inline constexpr double surface_energy = mass / (time * time);                   // J/m^2
inline constexpr double dissipation = velocity * velocity * velocity / length;  // m^2/s^3
inline constexpr double number_density = 1.0 / (length * length * length);      // 1/m^3
inline constexpr double energy = mass * length * length / (time * time);         // J
inline constexpr double acceleration = length / (time * time);                  // m/s^2
}  // namespace scales

inline constexpr double boltzmann_constant = 1.380649e-23;  // k_B, J/K (exact, SI 2019)
inline constexpr double standard_gravity = 9.80665;         // g_n, m/s^2

// Carrier-flow conditions, dimensionless. Defaults: the paper's stationary flow (Table 1).
struct FlowConditions {
  double viscosity = paper::viscosity;      // nu (rho_f = 1, so also mu)
  double dissipation = paper::dissipation;  // epsilon
  double u_rms = paper::u_rms;              // u', rms of one velocity component
  double fluid_density = 1.0;   // rho_f (kg/m^3 in both unit systems)
  void validate() const;        // std::invalid_argument naming the field
};

// Dynamic viscosity mu = rho_f nu.
double dynamic_viscosity(const FlowConditions& flow);

// Kolmogorov time tau_k = (nu/epsilon)^(1/2).
double kolmogorov_time(const FlowConditions& flow);
// Kolmogorov length eta = (nu^3/epsilon)^(1/4).
double kolmogorov_length(const FlowConditions& flow);
// Taylor-scale Reynolds number Re_lambda = u'^2 (15/(nu epsilon))^(1/2) (isotropic relation).
double taylor_reynolds_number(const FlowConditions& flow);
// Mean shear rate G = (epsilon/nu)^(1/2) = 1/tau_k (used in eq_fbr_vs_A and eq_fbr_sh).
double mean_shear_rate(const FlowConditions& flow);

// Primary-particle properties, dimensionless.
struct ParticleProperties {
  double radius = paper::reference_radius;  // r_p
  double density = 80.9;         // rho_p
  double surface_energy = 0.41;  // gamma
  void validate() const;
};

// Particle response time tau_p = 2 rho_p r_p^2 / (9 mu), mu = rho_f nu (paper Sec. 2.3).
double particle_response_time(double radius, double density, double dynamic_viscosity);
// St = tau_p / tau_k.
double stokes_number(const ParticleProperties& p, const FlowConditions& flow);
// Ad = gamma / (rho_p u'^2 r_p) (paper Sec. 2.3).
double adhesion_number(const ParticleProperties& p, const FlowConditions& flow);
// Ad_n = gamma / (rho_p vbar_n^2 r_p), vbar_n = sqrt(<v_n^2>) over collisions (eq_adn).
double impact_adhesion_number(const ParticleProperties& p, double mean_impact_velocity);
// Ad_sh = gamma / (r_p mu G_eff) (eq_fbr_ratio), the adhesion-to-shear-stress ratio.
double shear_adhesion_number(const ParticleProperties& p, double viscosity, double effective_shear_rate);

// Inverse relations: the density that gives Stokes number St, and the surface energy that gives
// adhesion number Ad, at a given radius and flow.
double density_for_stokes(double stokes, double radius, const FlowConditions& flow);
double surface_energy_for_adhesion(double adhesion, double radius, double density, const FlowConditions& flow);

}  // namespace agglo::model
