#pragma once
// Pseudospectral DNS of incompressible Navier-Stokes in the periodic box [0, 2π)³ (paper Sec. 2.1,
// eq:fcont and eq:fmom):
//     ∂u/∂t = u×ω − ∇(p + ½|u|²) + ν∇²u + f_F + f_P,      ∇·u = 0,      ω = ∇×u,
// in Fourier space, with P(k) = I − kk/k² the exact projection onto divergence-free fields:
//     dû/dt = −νk² û + G(û),      G = P(k)·[ (u×ω)^ + f̂_P ] + f̂_F.
// Rotational form: 6 inverse transforms (u and ω) and 3 forward (u×ω + f_P) per step; the body force
// f_P is added in physical space before the forward transform, so it costs no transform.
// Dealiasing: 2/3 rule, cubic or spherical (spectral_grid.hpp); û, G and f̂_P are truncated alike.
// Time stepping: the viscous term exactly by the integrating factor E = exp(−νk²Δt), G by
//     AB2      û^{n+1} = E [ û^n + Δt (3/2 G^n − 1/2 E G^{n−1}) ],
// started (first step, after set_velocity_hat(), and after a change of Δt) by the second-order
// integrating-factor Heun step (IF-RK2)
//     û* = E (û^n + Δt G^n),      û^{n+1} = E û^n + Δt/2 (E G^n + G(û*)),
// so the scheme is second order from the first step on. A single Fourier mode (G ≡ 0) therefore
// decays as exp(−νk²t) to round-off.
// The k = 0 mode is held at zero: the box has no mean flow (a uniform body force is balanced by a
// mean pressure gradient).
// Units: dimensionless (docs/design.md §2); u in U0, t in T0, ν in L0·U0, f in U0/T0.
#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "flow/forcing.hpp"
#include "flow/interpolation.hpp"
#include "flow/spectral_grid.hpp"

namespace agglo::flow {

struct SolverParameters {
  double viscosity = 0.001;  // ν (L0·U0)
  double dt = 0.005;         // Δt (T0)
};

// The flow at a point, as the particles see it.
struct FlowSample {
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();
  Eigen::Vector3d vorticity = Eigen::Vector3d::Zero();
  Eigen::Matrix3d velocity_gradient = Eigen::Matrix3d::Zero();  // A_ab = ∂u_a/∂x_b
  bool has_gradient = false;
};

// Everything a restart needs to continue bit-identically (see field_io.hpp for the file format).
struct FlowState {
  int n = 0;
  Dealiasing dealiasing = Dealiasing::cubic;
  SolverParameters parameters;
  ForcingParameters forcing;
  std::int64_t step = 0;          // steps taken since the start of the run
  std::int64_t step_origin = 0;   // time() = time_origin + (step − step_origin)·Δt
  double time_origin = 0.0;
  bool has_history = false;       // G^{n−1} present (else the next step is the IF-RK2 start)
  double forcing_work = 0.0;      // ∫ P_F dt since the start (for the energy-budget ε)
  double body_force_work = 0.0;   // ∫ P_body dt
  double previous_forcing_power = 0.0;
  double previous_body_force_power = 0.0;
  SpectralVector velocity_hat;    // û, the one-rank layout of spectral_grid.hpp (the whole grid)
  SpectralVector history;         // G^{n−1} (empty arrays when !has_history)
  // Absent: both arrays are the whole grid. Present and distributed: they are this rank's slab of
  // the state, in the local layout of slab_decomposition.hpp — what NavierStokesSolver::state()
  // returns on several ranks and read_flow_state(..., Ranks::world) reads (docs/mpi.md). restore()
  // takes either; a slab must be of its own decomposition.
  std::optional<SlabDecomposition> slab;
  std::uint64_t seed = 0;         // of the initial condition (informational)
  std::string initial_condition;  // informational
  std::string fftw_wisdom;        // plans of the run that wrote it, so a restart makes the same plans
};

class NavierStokesSolver {
 public:
  // Throws std::invalid_argument naming the parameter (grid, viscosity, dt, forcing).
  NavierStokesSolver(const GridOptions& grid, const SolverParameters& parameters,
                     const ForcingParameters& forcing = {});
  // A solver continuing `state`; grid.n and grid.dealiasing are taken from the state, the
  // thread count and planner from `grid` (the state's FFTW wisdom is imported first).
  static std::unique_ptr<NavierStokesSolver> from_state(const FlowState& state, GridOptions grid);

  const SpectralGrid& grid() const { return grid_; }
  int n() const { return grid_.n(); }
  double dx() const { return grid_.dx(); }
  double viscosity() const { return parameters_.viscosity; }
  double dt() const { return parameters_.dt; }
  double time() const { return time_origin_ + static_cast<double>(step_ - step_origin_) * parameters_.dt; }
  std::int64_t step_count() const { return step_; }
  const ForcingParameters& forcing() const { return forcing_; }
  void set_forcing(const ForcingParameters& forcing);  // validated; takes effect at the next step
  // Changes Δt from now on; the next step is an IF-RK2 start.
  void set_time_step(double dt);
  // Sets the clock without touching the state (e.g. a run that starts at t0).
  void set_time(double t);

  // ---- state -------------------------------------------------------------------------------------
  const SpectralVector& velocity_hat() const { return velocity_hat_; }
  // Replaces the state: truncates (2/3 rule), projects onto divergence-free fields, zeroes k = 0,
  // and clears the AB2 history.
  void set_velocity_hat(SpectralVector velocity_hat);
  void set_velocity(const RealVector& velocity);  // the same from grid values
  FlowState state() const;               // several ranks: each rank's slab (see FlowState), collective
  void restore(const FlowState& state);  // grid size and dealiasing must match
  std::uint64_t seed = 0;                // of the initial condition, carried into state()
  std::string initial_condition;         // "random", "taylor-green", a file name…

  // ---- physical fields at the current time ---------------------------------------------------
  // u and ω on the grid (6 inverse transforms, skipped when already current). step() reuses them,
  // so sampling them for the particles before a step costs nothing extra.
  void update_physical_fields();
  const RealArray& velocity(int component) const;   // throws std::logic_error when stale
  const RealArray& vorticity(int component) const;
  // A_ab = ∂u_a/∂x_b on the grid by spectral differentiation (9 inverse transforms, when stale).
  void update_velocity_gradient();
  const RealArray& velocity_gradient(int a, int b) const;

  // Samples u, ω (and ∇u if with_gradient) at the points by periodic Lagrange interpolation of
  // the grid fields (interpolation.hpp; `points` per direction: 4 or 6). Updates fields as needed.
  void sample(const std::vector<Eigen::Vector3d>& positions, std::vector<FlowSample>& out, bool with_gradient,
              int points = 4);

  // ---- body force f_P (paper eq:fmom, delta_twoway), per unit fluid mass on the grid nodes ------
  // The array the coupling fills before each step; calling it enables the body force. Its values
  // persist until changed; clear_body_force() zeroes and disables it.
  RealArray& body_force(int component);
  void clear_body_force();
  bool body_force_enabled() const { return body_force_enabled_; }

  // ---- time stepping -----------------------------------------------------------------------------
  void step();
  void advance(int steps) {
    for (int s = 0; s < steps; ++s) step();
  }

  // ---- diagnostics of the current state ----------------------------------------------------------
  double energy() const;       // E = ½⟨|u|²⟩ = ½ Σ |û|²
  double dissipation() const;  // ε = 2ν Σ k² ½|û|² (exact for the truncated system)
  double max_divergence() const;  // max |k·û| / max |k||û|, relative to round-off
  double forcing_work() const { return forcing_work_; }        // ∫ P_F dt so far
  double body_force_work() const { return body_force_work_; }  // ∫ P_body dt so far
  double last_forcing_power() const { return previous_forcing_power_; }
  double last_body_force_power() const { return previous_body_force_power_; }

 private:
  struct RhsDiagnostics {
    double forcing_power = 0.0;
    double body_force_power = 0.0;
  };
  void compute_exponentials();
  void compute_forced_modes();
  void clean(SpectralVector& v) const;  // truncate, project, zero the mean
  void make_kz0_plane_hermitian(SpectralVector& v) const;
  // u, ω of `state` into u_, omega_; returns E and ε of `state`.
  void synthesize(const SpectralVector& state, double& energy, double& dissipation);
  // u×ω (+ f_P) into nonlinear_, 3 forward transforms into nonlinear_hat_; returns ⟨u·f_P⟩.
  double nonlinear_term();
  double band_energy(const SpectralVector& state) const;
  // α of the band forcing for a state with the given E, ε and body-force power.
  double forcing_coefficient(const SpectralVector& state, double energy, double dissipation, double body_power,
                             double& power) const;
  void step_ab2();
  void step_rk2_start();

  SpectralGrid grid_;
  SolverParameters parameters_;
  ForcingParameters forcing_;
  SpectralVector velocity_hat_;
  SpectralVector history_;
  bool has_history_ = false;
  std::int64_t step_ = 0;
  std::int64_t step_origin_ = 0;
  double time_origin_ = 0.0;
  double forcing_work_ = 0.0;
  double body_force_work_ = 0.0;
  double previous_forcing_power_ = 0.0;
  double previous_body_force_power_ = 0.0;

  std::array<SpectralArray, 6> scratch_;
  SpectralVector nonlinear_hat_;
  RealVector u_;
  RealVector omega_;
  RealVector nonlinear_;
  RealVector body_force_;
  bool body_force_enabled_ = false;
  bool physical_current_ = false;
  double current_energy_ = 0.0;
  double current_dissipation_ = 0.0;
  std::array<RealArray, 9> gradient_;
  bool gradient_current_ = false;

  std::vector<double> decay_xy_;  // exp(−ν k² Δt) factors per axis index (x and y share)
  std::vector<double> decay_z_;
  std::vector<double> wavenumber_xy_;
  std::vector<std::uint8_t> keep_xy_;  // cubic truncation per axis
  std::vector<std::uint8_t> keep_z_;
  std::vector<std::size_t> forced_modes_;  // spectral indices with 0 < |k| ≤ k_f
  std::vector<double> forced_weights_;      // their Hermitian weights
};

// Time-step limit diagnostics: CFL number max|u|·Δt/Δx over the grid (needs current fields).
double cfl_number(const NavierStokesSolver& solver);

}  // namespace agglo::flow
