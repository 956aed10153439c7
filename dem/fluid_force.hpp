#pragma once
// Fluid force and torque on one particle (paper Sec. 2.2, F^F_i and M^F_i in eq:eoma / eq:eomb).
// Each law is a pure function plus a thin class; a registry maps keywords to the classes.
// Dimensionless units (docs/design.md §2); mu = rho_f nu is the dynamic viscosity, d = 2 r the diameter,
// v, Omega the particle velocity and rotation rate, u, omega the fluid velocity and vorticity at the
// particle centre.
//
//  keyword          law
//  stokes-drag      F = -3 pi mu d (v - u)                           (Stokes drag, f = 1)
//  di-felice-drag   F = -3 pi mu d (v - u) f, f = (1 - phi)^(1 - zeta),                 eq:di
//                   zeta = 3.7 - 0.65 exp[-(1.5 - ln Re_p)^2 / 2], Re_p = d |v - u| / nu
//                   (Di Felice 1994). Re_p -> 0 gives zeta -> 3.7; phi = local solid fraction.
//  drag-torque      M = -pi mu d^3 (Omega - omega/2)                 (paper Sec. 2.2; Stokes rotlet)
//  saffman-lift     F = 1.615 d^2 (rho_f mu)^(1/2) |omega|^(-1/2) [(u - v) × omega]
//                   (Saffman 1965, 1968 corrigendum; the vector form of Crowe, Sommerfeld & Tsuji,
//                   "Multiphase flows with droplets and particles", eq. 4.124; = 6.46 mu a^2 |u-v|
//                   (G/nu)^(1/2) in simple shear G). A particle lagging the flow is pushed towards
//                   the side where the fluid is faster.
//  saffman-mei-lift saffman-lift × C(Re_p, beta) (Mei 1992): beta = Re_G / (2 Re_p),
//                   Re_G = |omega| d^2 / nu, C = (1 - 0.3314 beta^(1/2)) exp(-Re_p/10) + 0.3314
//                   beta^(1/2) for Re_p <= 40, C = 0.0524 (beta Re_p)^(1/2) above.
//  magnus-lift      F = (pi/8) d^3 rho_f (Omega - omega/2) × (v - u)
//                   (Rubinow & Keller 1961, F = pi a^3 rho_f Omega × V for a sphere spinning at Omega
//                   and moving at V through fluid at rest; the rotation is taken relative to the
//                   local fluid rotation omega/2 as in Crowe et al. eq. 4.131). Backspin lifts.
//
// The integrator treats drag and drag torque implicitly (they are linear in v and Omega once f is
// fixed), so the result of a law is split into a linear part and an explicit part (FluidForceTerms).
#include <memory>
#include <string>
#include <vector>

#include "dem/fluid_field.hpp"
#include "dem/particles.hpp"
#include "dem/particles_parallel.hpp"
#include "dem/types.hpp"

namespace agglo::dem {

struct FluidProperties {
  double viscosity = 0.001;  // kinematic viscosity nu (paper Table 1)
  double density = 1.0;      // rho_f (the density scale)
  double dynamic_viscosity() const { return viscosity * density; }
  void validate() const;  // std::invalid_argument naming the field
};

// ---- the formulas ----
double particle_reynolds_number(double diameter, const Vec3& slip_velocity, double kinematic_viscosity);
double di_felice_exponent(double particle_reynolds_number);                  // zeta of eq:di
double di_felice_factor(double volume_fraction, double particle_reynolds_number);  // f of eq:di; 0 <= phi < 1
// Drag coefficient beta of F = beta (u - v): 3 pi mu d f.
double stokes_drag_coefficient(double dynamic_viscosity, double diameter, double correction = 1.0);
Vec3 stokes_drag_force(double dynamic_viscosity, double diameter, const Vec3& v, const Vec3& u,
                       double correction = 1.0);
// Rotational drag coefficient of M = beta_r (omega/2 - Omega): pi mu d^3.
double rotational_drag_coefficient(double dynamic_viscosity, double diameter);
Vec3 drag_torque(double dynamic_viscosity, double diameter, const Vec3& angular_velocity, const Vec3& vorticity);
Vec3 saffman_lift_force(double fluid_density, double kinematic_viscosity, double diameter, const Vec3& v,
                        const Vec3& u, const Vec3& vorticity);
double mei_saffman_correction(double particle_reynolds_number, double shear_reynolds_number);
Vec3 magnus_lift_force(double fluid_density, double diameter, const Vec3& v, const Vec3& u,
                       const Vec3& angular_velocity, const Vec3& vorticity);

// F^F(v) = force + drag_coefficient (drag_velocity - v),
// M^F(Omega) = torque + rotation_coefficient (rotation_target - Omega).
struct FluidForceTerms {
  double drag_coefficient = 0.0;
  Vec3 drag_velocity = Vec3::Zero();
  double rotation_coefficient = 0.0;
  Vec3 rotation_target = Vec3::Zero();
  Vec3 force = Vec3::Zero();   // explicit part (lift)
  Vec3 torque = Vec3::Zero();  // explicit part
  Vec3 total_force(const Vec3& v) const { return force + drag_coefficient * (drag_velocity - v); }
  Vec3 total_torque(const Vec3& omega) const { return torque + rotation_coefficient * (rotation_target - omega); }
  // Adds beta (target - v) with weighted averaging of the targets (several linear laws compose).
  void add_drag(double beta, const Vec3& target);
  void add_rotational_drag(double beta, const Vec3& target);
};

struct FluidForceInput {
  Vec3 velocity;          // v
  Vec3 angular_velocity;  // Omega
  double radius;
  double volume_fraction;  // phi around the particle (for eq:di)
  FluidSample fluid;
};

class FluidForceLaw {
 public:
  virtual ~FluidForceLaw() = default;
  virtual std::string keyword() const = 0;
  virtual void add(const FluidForceInput& in, FluidForceTerms& terms) const = 0;
};

class StokesDrag final : public FluidForceLaw {
 public:
  explicit StokesDrag(const FluidProperties& fluid) : fluid_(fluid) { fluid.validate(); }
  std::string keyword() const override { return "stokes-drag"; }
  void add(const FluidForceInput& in, FluidForceTerms& terms) const override;

 private:
  FluidProperties fluid_;
};

class DiFeliceDrag final : public FluidForceLaw {
 public:
  explicit DiFeliceDrag(const FluidProperties& fluid) : fluid_(fluid) { fluid.validate(); }
  std::string keyword() const override { return "di-felice-drag"; }
  void add(const FluidForceInput& in, FluidForceTerms& terms) const override;

 private:
  FluidProperties fluid_;
};

class DragTorque final : public FluidForceLaw {
 public:
  explicit DragTorque(const FluidProperties& fluid) : fluid_(fluid) { fluid.validate(); }
  std::string keyword() const override { return "drag-torque"; }
  void add(const FluidForceInput& in, FluidForceTerms& terms) const override;

 private:
  FluidProperties fluid_;
};

class SaffmanLift final : public FluidForceLaw {
 public:
  SaffmanLift(const FluidProperties& fluid, bool mei_correction) : fluid_(fluid), mei_(mei_correction) {
    fluid.validate();
  }
  std::string keyword() const override { return mei_ ? "saffman-mei-lift" : "saffman-lift"; }
  void add(const FluidForceInput& in, FluidForceTerms& terms) const override;

 private:
  FluidProperties fluid_;
  bool mei_;
};

class MagnusLift final : public FluidForceLaw {
 public:
  explicit MagnusLift(const FluidProperties& fluid) : fluid_(fluid) { fluid.validate(); }
  std::string keyword() const override { return "magnus-lift"; }
  void add(const FluidForceInput& in, FluidForceTerms& terms) const override;

 private:
  FluidProperties fluid_;
};

// Registry: keyword -> law. Throws std::invalid_argument listing the known keywords.
std::unique_ptr<FluidForceLaw> make_fluid_force_law(const std::string& keyword, const FluidProperties& fluid);
std::vector<std::string> fluid_force_law_keywords();
// The paper's set: di-felice-drag, drag-torque, saffman-lift, magnus-lift.
std::vector<std::string> paper_fluid_force_laws();

// A set of laws evaluated together. At most one drag law; no keyword twice.
class FluidForceModel {
 public:
  FluidForceModel(const std::vector<std::string>& keywords, const FluidProperties& fluid);
  FluidForceTerms evaluate(const FluidForceInput& in) const;
  const std::vector<std::string>& keywords() const { return keywords_; }
  const FluidProperties& fluid() const { return fluid_; }

 private:
  std::vector<std::string> keywords_;
  FluidProperties fluid_;
  std::vector<std::shared_ptr<const FluidForceLaw>> laws_;
};

// ---- local solid volume fraction phi for eq:di ----
// Volume of the intersection of two spheres of radii R and r with centres d apart (exact lens).
double sphere_intersection_volume(double big_radius, double small_radius, double distance);

// phi_i = sum_{j != i} V(S_i ∩ B_j) / (|S_i| - |B_i|): the fraction of the fluid-accessible part of
// a sampling sphere S_i (radius sampling_factor × r_i, centred on particle i) that other particles
// B_j occupy. An isolated particle has phi = 0, hence exactly the Stokes drag; phi grows smoothly
// as neighbours approach. Default factor 4 (a particle in a touching doublet gets phi = 1/63).
// The volume of particle i itself is excluded because Di Felice's f describes the crowding by the
// other particles. Cell lists, O(N); identical for any thread count. sampling_factor must be > 1.
std::vector<double> local_volume_fraction(const Particles& particles, const PeriodicBox& box,
                                          double sampling_factor = 4.0, ThreadPool* pool = nullptr);

}  // namespace agglo::dem
