#pragma once
// Assembly of a population-balance prediction from flow, particle and model inputs: derives the
// dimensionless groups, the collision kernel, the sticking probability, the breakage fraction and
// the breakage-rate laws, and returns the PopulationBalanceProblem that the solver integrates.
// Used by `agglo predict` and by `agglo validate`. All quantities dimensionless (docs/design.md §2).
#include <optional>
#include <string>
#include <vector>

#include "model/calibration.hpp"
#include "model/population_balance.hpp"
#include "model/units.hpp"

namespace agglo::model {

struct PredictionInputs {
  FlowConditions flow;
  ParticleProperties particles;
  std::size_t max_size = 1024;

  // A kernel keyword or a sum "a+b" of them (model/kernel.hpp): turbulent | brownian | shear |
  // saffman-turner | sedimentation | constant | additive | product.
  std::string kernel = "turbulent";
  double kernel_scale = 1.0;         // K of the verification kernels (L0^3/T0)
  // The collision radius R(i) = r_p (i/k_f)^(1/D_f) of the size-dependent kernels: the
  // calibration's (CollisionRadiusLaw, model/turbulent_collision.hpp) unless given here.
  std::optional<double> fractal_dimension;  // D_f
  std::optional<double> fractal_prefactor;  // k_f
  // Inputs of the standard kernels (dimensionless; the flow's nu, epsilon, rho_f and the
  // particles' r_p, rho_p are used too).
  double temperature = 300.0;                  // T (K) of the brownian kernel
  std::optional<double> shear_rate;            // G of the shear kernel (1/T0); unset: (epsilon/nu)^(1/2)
  double gravity = standard_gravity / scales::acceleration;  // g of the sedimentation kernel (L0/T0^2)

  // Collision statistics. Unset: from the calibration's tables at the particles' St.
  std::optional<double> mean_impact_velocity;  // vbar_n (U0)
  std::optional<double> kernel_ratio;          // Gamma(1,1)/Gamma_0
  std::string impact_velocity_model = "rayleigh";  // shape of P_C(v_n): rayleigh | gamma2 | exponential
  std::string impact_velocity_file;                // a histogram instead (v_lo,v_hi,pdf|count)

  std::optional<double> sticking_probability;  // overrides p_S(Ad_n)
  std::optional<double> breakage_fraction;     // overrides Psi = int P_C psi

  std::string breakage = "collision";  // none | collision | empirical | linear
  double breakage_scale = 0.0;         // s of the linear law (1/T0)
  bool shear_breakage = false;         // add eq_fbr_sh to every size >= 2
  std::optional<double> effective_shear_rate;  // G_eff of eq_fbr_sh; unset: 1/tau_k
  double shear_prefactor = 1.0;                // k_f of eq_fbr_sh
  std::string fragments = "uniform";           // uniform | halves | erosion | monomers

  // Total primary-particle number density (1/L0^3), used for the volume fraction in the
  // mechanism ratio eq_fbr_ratio (the initial distribution's M1).
  double primary_number_density = 0.0;

  Calibration calibration = Calibration::paper();
};

struct PredictionSetup {
  PopulationBalanceProblem problem;

  double stokes = 0, adhesion = 0, impact_adhesion = 0, shear_adhesion = 0;
  double kolmogorov_time = 0, shear_rate = 0;
  double mean_impact_velocity = 0;             // vbar_n used for Ad_n (U0)
  double kernel_ratio = 0;                     // Gamma(1,1)/Gamma_0 at the particles' r_p
  double kernel_radius_factor = 1;             // (r_p/r_p,0)^(beta - 3) applied to the table (1: --kernel-ratio given)
  double zero_inertia_kernel = 0;              // Gamma_0(1,1)
  double singlet_kernel = 0;                   // Gamma(1,1) of the kernel in use
  CollisionRadiusLaw collision_radius;         // R(i) of the kernel, as used
  double singlet_doublet_ratio = 0;            // S_12 = Gamma(1,2)/Gamma(1,1)
  double sticking_probability = 0;
  std::string sticking_source;
  double breakage_fraction = 0;                // Psi
  std::string breakage_fraction_source;
  std::optional<double> vc1, vc2;              // transfer-function breakpoints when Psi came from them
  std::string impact_velocity_model;
  double volume_fraction = 0;                  // phi = M1 (4/3) pi r_p^3
  double shear_bond_number = 0;                // N of eq_fbr_sh
  double shear_breakage_rate = 0;              // f_sh (1/T0)
  double shear_alpha = 0;
  std::optional<double> mechanism_ratio_log10;  // log10 f_sh/f_co (eq_fbr_ratio); unset without particles
  std::vector<std::string> warnings;           // inputs outside the calibrated range, etc.
};

// Throws std::invalid_argument (bad input, naming it) or std::domain_error (outside the range
// where a fitted law means anything, saying which and what to do).
PredictionSetup build_prediction(const PredictionInputs& inputs);

// Whether the kernel expression (e.g. "brownian+turbulent") contains `keyword`.
bool kernel_includes(const std::string& expression, const std::string& keyword);

// The empirical doublet law eq_fbr_vs_adn written as the breakage fraction of singlet-doublet
// collisions: f_br(2) = Psi_2 Gamma(1,2) n(1)  =>  Psi_2 = 86 e^{-0.12 Ad_n} r_p^3 / (tau_k Gamma(1,2)).
double empirical_doublet_breakage_fraction(const DoubletBreakageLaw& law, double impact_adhesion, double radius,
                                           double kolmogorov_time, double singlet_doublet_kernel);

// A number as the messages of the prediction set-up print it (operator<< precision).
std::string number_text(double x);

}  // namespace agglo::model
