#include "model/prediction.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include "model/breakage_registry.hpp"
#include "model/fragment.hpp"
#include "model/impact_velocity.hpp"
#include "model/kernel.hpp"
#include "model/turbulent_collision.hpp"

namespace agglo::model {

std::string number_text(double x) {
  std::ostringstream s;
  s << x;
  return s.str();
}

namespace {
const auto number = number_text;

void require_probability(const char* what, double p) {
  if (!(p >= 0.0 && p <= 1.0)) throw std::invalid_argument(std::string(what) + " = " + number(p) + " is not allowed: must lie in [0, 1]");
}
TabulatedImpactVelocity read_histogram(const std::string& path, const std::string& klass) {
  try {
    return TabulatedImpactVelocity::read_csv(path, klass);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("--impact-pdf-file: ") + e.what());
  }
}
}  // namespace

bool kernel_includes(const std::string& expression, const std::string& keyword) {
  const auto names = parse_kernel_expression(expression);
  return std::find(names.begin(), names.end(), keyword) != names.end();
}

double empirical_doublet_breakage_fraction(const DoubletBreakageLaw& law, double adn, double radius, double tau_k,
                                           double gamma12) {
  return law.normalised(adn) * radius * radius * radius / (tau_k * gamma12);
}

namespace {

void validate_inputs(const PredictionInputs& in) {
  in.flow.validate();
  in.particles.validate();
  if (in.max_size < 2) throw std::invalid_argument("max_size = " + std::to_string(in.max_size) + " is not allowed: must be >= 2");
}

// The calibration's collision radius with the inputs' overrides.
CollisionRadiusLaw collision_radius_law(const PredictionInputs& in) {
  CollisionRadiusLaw law = in.calibration.collision_radius;
  if (in.fractal_dimension) law.fractal_dimension = *in.fractal_dimension;
  if (in.fractal_prefactor) law.fractal_prefactor = *in.fractal_prefactor;
  law.validate();
  return law;
}

// tau_k, G, St and Ad of the flow and the particles.
void derive_flow_groups(const PredictionInputs& in, PredictionSetup& s) {
  s.kolmogorov_time = kolmogorov_time(in.flow);
  s.shear_rate = mean_shear_rate(in.flow);
  s.stokes = stokes_number(in.particles, in.flow);
  s.adhesion = adhesion_number(in.particles, in.flow);
}

// Gamma(1,1)/Gamma_0, vbar_n and the impact-velocity PDF P_C (a measured histogram fixes vbar_n
// too), and Ad_n.
std::unique_ptr<ImpactVelocityDistribution> derive_collision_statistics(const PredictionInputs& in, PredictionSetup& s) {
  const auto& cal = in.calibration;
  if (!cal.kernel_ratio.covers(s.stokes))
    s.warnings.push_back("St = " + number(s.stokes) + " is outside the calibrated range [" + number(cal.kernel_ratio.stokes().front()) +
                         ", " + number(cal.kernel_ratio.stokes().back()) + "] of Gamma(1,1)/Gamma_0 and vbar_n: extrapolated");
  // The table is at its r_p,0 and flow; elsewhere Gamma(1,1) ∝ r_p^beta (fig_rpnpscaling), in
  // u' tau_eta / r_p (model/turbulent_collision.hpp).
  s.kernel_radius_factor =
      in.kernel_ratio ? 1.0 : cal.kernel_radius.factor(in.particles.radius, in.flow.u_rms * s.kolmogorov_time);
  s.kernel_ratio = in.kernel_ratio.value_or(cal.kernel_ratio(s.stokes) * s.kernel_radius_factor);
  if (!(s.kernel_ratio > 0.0)) throw std::invalid_argument("kernel ratio Gamma(1,1)/Gamma_0 = " + number(s.kernel_ratio) + " must be > 0");
  s.mean_impact_velocity = in.mean_impact_velocity.value_or(cal.mean_impact_velocity(s.stokes) * in.flow.u_rms);

  std::unique_ptr<ImpactVelocityDistribution> pc;
  if (!in.impact_velocity_file.empty()) {
    // P_C of singlet-doublet collisions enters Psi; vbar_n of Ad_n is over all collisions (eq_adn).
    auto table = std::make_unique<TabulatedImpactVelocity>(read_histogram(in.impact_velocity_file, "singlet-doublet"));
    if (!in.mean_impact_velocity) {
      try {
        s.mean_impact_velocity = read_histogram(in.impact_velocity_file, "all").rms();
      } catch (const std::invalid_argument&) {
        s.mean_impact_velocity = table->rms();
        s.warnings.push_back("--impact-pdf-file has no class 'all': vbar_n taken from its singlet-doublet collisions");
      }
    }
    pc = std::move(table);
    s.impact_velocity_model = "tabulated:" + in.impact_velocity_file;
  } else {
    pc = make_impact_velocity_distribution(in.impact_velocity_model, s.mean_impact_velocity);
    s.impact_velocity_model = in.impact_velocity_model;
  }
  s.impact_adhesion = impact_adhesion_number(in.particles, s.mean_impact_velocity);
  return pc;
}

// Collision kernel: Gamma(i,j) = 2 pi <|w_r|> g (R_i + R_j)^2, a standard kernel, a verification
// kernel, or a sum of them; every size-dependent one with the fractal radii R_g(i).
void build_kernel(const PredictionInputs& in, PredictionSetup& s) {
  const auto& p = in.particles;
  const std::size_t n_max = in.max_size;
  s.zero_inertia_kernel = zero_inertia_kernel(p.radius, in.flow);
  KernelParameters kp;
  kp.max_size = n_max;
  s.collision_radius = collision_radius_law(in);
  kp.radius = [r = p.radius, law = s.collision_radius](std::size_t i) {
    return law.radius(i, r);
  };  // computed on first use: the cost follows the occupied sizes
  if (kernel_includes(in.kernel, "turbulent")) kp.turbulent_prefactor = s.kernel_ratio * s.zero_inertia_kernel / (4.0 * p.radius * p.radius);
  for (const char* verification : {"constant", "additive", "product"}) {
    if (kernel_includes(in.kernel, verification) && !(in.kernel_scale > 0.0))
      throw std::invalid_argument("kernel scale = " + number(in.kernel_scale) + " is not allowed: must be > 0");
  }
  kp.scale = in.kernel_scale;
  kp.physics.thermal_energy = boltzmann_constant * in.temperature / scales::energy;
  kp.physics.dynamic_viscosity = dynamic_viscosity(in.flow);
  kp.physics.kinematic_viscosity = in.flow.viscosity;
  kp.physics.dissipation = in.flow.dissipation;
  kp.physics.shear_rate = in.shear_rate.value_or(s.shear_rate);
  kp.physics.gravity = in.gravity;
  kp.physics.primary_radius = p.radius;
  kp.physics.particle_density = p.density;
  kp.physics.fluid_density = in.flow.fluid_density;
  s.problem.kernel = make_kernel(in.kernel, kp);
  // Settling velocities are checked to be monotone as they are computed (on first use): compute
  // the first block here, so that a fractal law that makes them non-monotone fails at start-up.
  if (kernel_includes(in.kernel, "sedimentation")) (void)s.problem.kernel(std::min<std::size_t>(3, n_max), 1);
  s.singlet_kernel = s.problem.kernel(1, 1);
  // S_12 = Gamma(1,2)/Gamma(1,1); undefined (NaN, null in summary.json) for kernels that vanish at
  // equal sizes (differential sedimentation alone).
  s.singlet_doublet_ratio = s.singlet_kernel > 0.0 ? s.problem.kernel(1, 2) / s.singlet_kernel : std::nan("");
}

// Sticking probability p_S(Ad_n), or the given one.
void choose_sticking_probability(const PredictionInputs& in, PredictionSetup& s) {
  if (in.sticking_probability) {
    require_probability("sticking probability", *in.sticking_probability);
    s.sticking_probability = *in.sticking_probability;
    s.sticking_source = "given";
  } else {
    s.sticking_probability = in.calibration.sticking(s.impact_adhesion);
    s.sticking_source = "p_S(Ad_n), " + in.calibration.source;
  }
  s.problem.sticking_probability = s.sticking_probability;
}

// Shear-induced breakage (eq_fbr_sh), added to every size >= 2 when asked for, and the mechanism
// ratio (eq_fbr_ratio).
void add_shear_breakage(const PredictionInputs& in, PredictionSetup& s) {
  const auto& p = in.particles;
  const double g_eff = in.effective_shear_rate.value_or(s.shear_rate);
  if (!(g_eff > 0.0)) throw std::invalid_argument("effective shear rate = " + number(g_eff) + " is not allowed: must be > 0");
  ShearBreakageLaw shear;
  shear.prefactor = in.shear_prefactor;
  s.shear_bond_number = shear_bond_number(p.surface_energy, p.radius, dynamic_viscosity(in.flow), g_eff);
  s.shear_alpha = shear.alpha(s.shear_bond_number);
  s.shear_breakage_rate = shear.rate(s.shear_bond_number, s.kolmogorov_time);
  s.shear_adhesion = shear_adhesion_number(p, dynamic_viscosity(in.flow), g_eff);
  s.volume_fraction = in.primary_number_density * 4.0 / 3.0 * std::numbers::pi * p.radius * p.radius * p.radius;
  if (s.volume_fraction > 0.0)
    s.mechanism_ratio_log10 = log10_shear_to_collision_breakage_ratio(s.volume_fraction, s.shear_alpha, s.shear_adhesion,
                                                                      s.impact_adhesion, in.calibration.doublet_breakage.exponent);
  if (in.shear_breakage)
    for (std::size_t k = 2; k <= in.max_size; ++k) fixed_breakage_rates(s, in.max_size)[k] += s.shear_breakage_rate;
}

// Where the calibrated laws stop meaning anything, say so.
void warn_outside_calibration(const PredictionInputs& in, PredictionSetup& s) {
  const auto& p = in.particles;
  const auto& cal = in.calibration;
  const double radius_over_eta = p.radius / kolmogorov_length(in.flow);
  if (radius_over_eta > 1.0)
    s.warnings.push_back("r_p/eta = " + number(radius_over_eta) + " > 1: the kernel and breakage laws hold for particles smaller "
                         "than or comparable to the Kolmogorov length (paper Sec. 3.3)");
  if (!in.sticking_probability) {
    const auto& anchors = cal.sticking.anchors();
    if (s.impact_adhesion < anchors.front().first || s.impact_adhesion > anchors.back().first)
      s.warnings.push_back("Ad_n = " + number(s.impact_adhesion) + " is outside the anchors [" + number(anchors.front().first) + ", " +
                           number(anchors.back().first) + "] of p_S(Ad_n): extrapolated");
  }
  if (s.sticking_probability + s.breakage_fraction > 1.0)
    s.warnings.push_back("p_S + Psi = " + number(s.sticking_probability + s.breakage_fraction) +
                         " > 1: more than every collision would stick or break");
  if (in.breakage == "empirical" && in.primary_number_density > 0.0) {
    constexpr double paper_density = 40000.0 / (8.0 * std::numbers::pi * std::numbers::pi * std::numbers::pi);
    const double ratio = in.primary_number_density / paper_density;
    if (ratio > 1.5 || ratio < 1.0 / 1.5)
      s.warnings.push_back("--breakage empirical: eq_fbr_vs_A was measured at about 161 primary particles per L0^3, this run has " +
                           number(in.primary_number_density) + "; the doublet law scales with n(1), the size law does not");
  }
}

}  // namespace

PredictionSetup build_prediction(const PredictionInputs& in) {
  validate_inputs(in);
  PredictionSetup s;
  derive_flow_groups(in, s);
  const std::unique_ptr<ImpactVelocityDistribution> pc = derive_collision_statistics(in, s);
  build_kernel(in, s);
  choose_sticking_probability(in, s);
  apply_breakage_law(in, *pc, s);  // model/breakage_registry.hpp
  add_shear_breakage(in, s);
  warn_outside_calibration(in, s);

  s.problem.fragments = make_fragment_distribution(in.fragments);
  const bool any_fixed = std::any_of(s.problem.fixed_breakage_rate.begin(), s.problem.fixed_breakage_rate.end(),
                                     [](double f) { return f > 0.0; });
  if (!any_fixed) s.problem.fixed_breakage_rate.clear();  // all zero: the same as none, and O(1) for the solver
  return s;
}

}  // namespace agglo::model
