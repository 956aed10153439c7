#include "model/breakage_registry.hpp"

#include <algorithm>
#include <array>
#include <sstream>
#include <stdexcept>

#include "model/breakage_fraction.hpp"
#include "model/breakage_laws.hpp"
#include "model/impact_velocity.hpp"
#include "model/prediction.hpp"
#include "model/transfer_function.hpp"

namespace agglo::model {
namespace {

const auto number = number_text;

void no_breakage(const PredictionInputs&, const ImpactVelocityDistribution&, PredictionSetup& s) {
  s.breakage_fraction_source = "breakage off";
}

// Psi = int P_C psi (eq_Psi) with psi from eq_psi_fitting at this Ad, or the given Psi.
void collision_breakage(const PredictionInputs& in, const ImpactVelocityDistribution& pc, PredictionSetup& s) {
  if (in.breakage_fraction) {
    if (!(*in.breakage_fraction >= 0.0 && *in.breakage_fraction <= 1.0))
      throw std::invalid_argument("breakage fraction = " + number(*in.breakage_fraction) +
                                  " is not allowed: must lie in [0, 1]");
    s.breakage_fraction_source = "given";
    s.breakage_fraction = *in.breakage_fraction;
  } else {
    const auto& cal = in.calibration;
    const auto psi = TransferFunction::from_laws(s.adhesion, cal.slope, cal.onset);  // domain_error for Ad >= 13
    s.vc1 = psi.vc1();
    s.vc2 = psi.vc2();
    s.breakage_fraction_source = "int P_C psi dv_n (eq_Psi, eq_psi_fitting), P_C: " + s.impact_velocity_model;
    if (const auto* table = dynamic_cast<const TabulatedImpactVelocity*>(&pc)) s.breakage_fraction = breakage_fraction(*table, psi);
    else s.breakage_fraction = breakage_fraction(pc, psi).value;
  }
  s.problem.collision_breakage_fraction = s.breakage_fraction;
}

// Doublets: eq_fbr_vs_adn as a breakage fraction of their collisions (keeps its n(1) scaling);
// larger agglomerates: eq_fbr_vs_A.
void empirical_breakage(const PredictionInputs& in, const ImpactVelocityDistribution&, PredictionSetup& s) {
  const auto& cal = in.calibration;
  const std::size_t n_max = in.max_size;
  const double psi2 = empirical_doublet_breakage_fraction(cal.doublet_breakage, s.impact_adhesion, in.particles.radius,
                                                          s.kolmogorov_time, s.problem.kernel(1, 2));
  s.breakage_fraction = std::min(1.0, psi2);
  if (psi2 > 1.0) s.warnings.push_back("eq_fbr_vs_adn implies more doublet breakages than collisions (Psi_2 = " + number(psi2) + "): capped at 1");
  s.breakage_fraction_source = "eq_fbr_vs_adn (doublets) and eq_fbr_vs_A (A >= 3)";
  s.problem.collision_breakage_fraction_by_size.assign(n_max + 1, 0.0);
  s.problem.collision_breakage_fraction_by_size[2] = s.breakage_fraction;
  for (std::size_t k = 3; k <= n_max; ++k)
    fixed_breakage_rates(s, n_max)[k] = cal.size_breakage.rate(k, s.impact_adhesion, s.shear_rate);
}

void linear_breakage(const PredictionInputs& in, const ImpactVelocityDistribution&, PredictionSetup& s) {
  if (!(in.breakage_scale >= 0.0)) throw std::invalid_argument("breakage scale = " + number(in.breakage_scale) + " is not allowed: must be >= 0");
  for (std::size_t k = 2; k <= in.max_size; ++k) fixed_breakage_rates(s, in.max_size)[k] = linear_breakage_rate(k, in.breakage_scale);
  s.breakage_fraction_source = "linear law s (k - 1)";
}

constexpr std::array<BreakageLawEntry, 4> registry{{
    {"none", no_breakage},
    {"collision", collision_breakage},
    {"empirical", empirical_breakage},
    {"linear", linear_breakage},
}};

}  // namespace

std::span<const BreakageLawEntry> breakage_law_registry() { return registry; }

std::vector<std::string> breakage_law_keywords() {
  std::vector<std::string> names;
  for (const auto& entry : registry) names.emplace_back(entry.keyword);
  return names;
}

void apply_breakage_law(const PredictionInputs& inputs, const ImpactVelocityDistribution& impact_velocity,
                        PredictionSetup& setup) {
  for (const auto& entry : registry) {
    if (entry.keyword == inputs.breakage) {
      entry.apply(inputs, impact_velocity, setup);
      return;
    }
  }
  std::string allowed;
  for (const auto& entry : registry) {
    if (!allowed.empty()) allowed += '|';
    allowed += entry.keyword;
  }
  throw std::invalid_argument("breakage = " + inputs.breakage + " is not allowed: must be one of " + allowed);
}

std::vector<double>& fixed_breakage_rates(PredictionSetup& setup, std::size_t max_size) {
  if (setup.problem.fixed_breakage_rate.empty()) setup.problem.fixed_breakage_rate.assign(max_size + 1, 0.0);
  return setup.problem.fixed_breakage_rate;
}

}  // namespace agglo::model
