#pragma once
// The carrier flow as the DEM sees it: velocity u, vorticity omega = curl u and (optionally) the
// velocity gradient A_ab = du_a/dx_b at a point. The DNS interpolator (issue 5) implements this
// interface; the analytic fields below implement it for tests. Dimensionless units (docs/design.md §2).
#include <Eigen/Core>

#include <memory>
#include <vector>

#include "dem/types.hpp"

namespace agglo::dem {

using Mat3 = Eigen::Matrix3d;

struct FluidSample {
  Vec3 velocity = Vec3::Zero();
  Vec3 vorticity = Vec3::Zero();
  Mat3 velocity_gradient = Mat3::Zero();  // A_ab = du_a/dx_b; valid only if has_gradient
  bool has_gradient = false;
};

// Q = (|R|^2 - |S|^2)/2 of the velocity gradient A (S, R its symmetric and antisymmetric parts,
// |.| the Frobenius norm). The paper normalises A by tau_k; this returns the unnormalised value.
double q_criterion(const Mat3& velocity_gradient);

// The sampled flow near a point, to first order: u(x0 + d) = u(x0) + (du/dx) d, omega likewise,
// with the derivatives of the field's own interpolant, so that at(0) is sample(x0) to round-off.
// Used to carry the interpolated flow along a particle's path over the dt_P steps of one fluid step
// (the grid field is frozen over dt_F; see SystemParameters::fluid_sampling).
struct FluidLinearisation {
  Vec3 origin = Vec3::Zero();
  FluidSample at_origin;
  Mat3 velocity_derivative = Mat3::Zero();   // du_a/dx_b of the interpolant [1/T0]
  Mat3 vorticity_derivative = Mat3::Zero();  // d omega_a/dx_b [1/(L0 T0)]
  FluidSample at(const Vec3& displacement) const;  // displacement = x - origin (minimum image) [L0]
};

class FluidField {
 public:
  virtual ~FluidField() = default;
  // The flow at one point (positions are inside [0, L)^3; periodic fields must accept any image).
  virtual FluidSample sample(const Vec3& x) const = 0;
  // The flow at many points; the default calls sample() per point. Implementations may batch
  // (e.g. one interpolation pass over the grid). out is resized to x.size().
  virtual void sample(const std::vector<Vec3>& x, std::vector<FluidSample>& out) const;
  // Whether sample() fills velocity_gradient.
  virtual bool provides_gradient() const { return false; }
  // Whether linearise() is implemented; the default throws std::logic_error.
  virtual bool provides_linearisation() const { return false; }
  virtual FluidLinearisation linearise(const Vec3& x) const;
  // A hint that x will be sampled or linearised soon (a grid field requests its stencil's cache
  // lines); the default does nothing.
  virtual void prefetch(const Vec3& /*x*/) const {}
};

// u = U everywhere.
class UniformFlow final : public FluidField {
 public:
  explicit UniformFlow(const Vec3& velocity = Vec3::Zero()) : velocity_(velocity) {}
  FluidSample sample(const Vec3& x) const override;
  bool provides_gradient() const override { return true; }

 private:
  Vec3 velocity_;
};

// Simple shear u = G (x·e_gradient - y0) e_flow, e_flow ⊥ e_gradient unit axes (0, 1, 2);
// vorticity omega = G e_gradient × e_flow (= -G e_z for flow along x, gradient along y).
class SimpleShearFlow final : public FluidField {
 public:
  // throws std::invalid_argument if the axes are equal or out of range
  SimpleShearFlow(double shear_rate, int flow_axis = 0, int gradient_axis = 1, double zero_velocity_plane = 0.0);
  FluidSample sample(const Vec3& x) const override;
  bool provides_gradient() const override { return true; }

 private:
  double shear_rate_;
  int flow_axis_;
  int gradient_axis_;
  double plane_;
};

// Solid-body rotation u = Omega_f × (x - centre); vorticity omega = 2 Omega_f.
class SolidBodyRotation final : public FluidField {
 public:
  SolidBodyRotation(const Vec3& rotation_rate, const Vec3& centre) : rotation_(rotation_rate), centre_(centre) {}
  FluidSample sample(const Vec3& x) const override;
  bool provides_gradient() const override { return true; }

 private:
  Vec3 rotation_;
  Vec3 centre_;
};

// A steady periodic cellular flow (Taylor-Green vortex cells, divergence free):
// u = U (sin kx cos ky cos kz, -cos kx sin ky cos kz, 0), used by benchmarks and the
// dt-independence tests because it is periodic in the 2 pi box for integer k.
class TaylorGreenFlow final : public FluidField {
 public:
  TaylorGreenFlow(double amplitude, double wavenumber) : amplitude_(amplitude), k_(wavenumber) {}
  FluidSample sample(const Vec3& x) const override;
  bool provides_gradient() const override { return true; }

 private:
  double amplitude_;
  double k_;
};

}  // namespace agglo::dem
