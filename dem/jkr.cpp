#include "dem/jkr.hpp"
#include "flow/reject.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>
#include <stdexcept>

namespace agglo::dem {

namespace {
constexpr double kSixToMinusTwoThirds = 0.30285343213869;  // 6^{-2/3}: â at Δ = −1

}  // namespace

JkrScales jkr_scales(double reduced_radius, double effective_young, double surface_energy) {
  if (!(reduced_radius > 0.0) || !std::isfinite(reduced_radius))
    flow::reject_value("reduced radius", reduced_radius, "must be a finite number > 0");
  if (!(effective_young > 0.0) || !std::isfinite(effective_young))
    flow::reject_value("effective Young's modulus", effective_young, "must be a finite number > 0");
  if (!(surface_energy >= 0.0) || !std::isfinite(surface_energy))
    flow::reject_value("surface energy", surface_energy, "must be a finite number >= 0");
  JkrScales s;
  s.reduced_radius = reduced_radius;
  s.effective_young = effective_young;
  s.surface_energy = surface_energy;
  if (surface_energy > 0.0) {
    s.pull_off_force = 3.0 * std::numbers::pi * surface_energy * reduced_radius;
    s.equilibrium_radius =
        std::cbrt(9.0 * std::numbers::pi * surface_energy * reduced_radius * reduced_radius / effective_young);
    s.critical_overlap = s.equilibrium_radius * s.equilibrium_radius / (2.0 * kCubeRootSix * reduced_radius);
  }
  return s;
}

double jkr_overlap_ratio(double a) { return kCubeRootSix * (2.0 * a * a - (4.0 / 3.0) * std::sqrt(a)); }

double jkr_overlap_ratio_derivative(double a) {
  return kCubeRootSix * (4.0 * a - (2.0 / 3.0) / std::sqrt(a));
}

double jkr_contact_radius_ratio_closed_form(double delta) {
  if (!(delta >= -1.0)) flow::reject_value("JKR overlap ratio delta/delta_C", delta, "the JKR branch needs delta/delta_C >= -1");
  const double d3 = delta * delta * delta;
  const double s = std::sqrt(1.0 + d3);
  const double k = std::cbrt(2.0 + d3 + 2.0 * s);
  const double k2 = delta * delta / k;
  const double k3 = std::sqrt(delta + k2 + k);
  const double inner = std::max(0.0, 2.0 * delta - k2 - k + 4.0 / k3);
  return kSixToMinusTwoThirds * (k3 + std::sqrt(inner));
}

double jkr_contact_radius_ratio_newton(double delta) {
  if (!(delta >= -1.0)) flow::reject_value("JKR overlap ratio delta/delta_C", delta, "the JKR branch needs delta/delta_C >= -1");
  // Δ(â) is increasing for â > 6^{-2/3} (where dΔ/dâ = 0 and Δ = −1), convex there: Newton from
  // the right converges monotonically. Start right of the root.
  const double a_min = kSixToMinusTwoThirds;
  double a = std::max(1.0, std::sqrt(std::max(delta, 0.0) / (2.0 * kCubeRootSix)) + 1.0);
  for (int iteration = 0; iteration < 200; ++iteration) {
    const double f = jkr_overlap_ratio(a) - delta;
    const double step = f / jkr_overlap_ratio_derivative(a);
    a = std::max(a - step, a_min);
    if (std::abs(step) <= 1e-15 * a) break;
  }
  return a;
}

double jkr_contact_radius_ratio(double delta) {
  double a = jkr_contact_radius_ratio_closed_form(delta);
  const double a_min = kSixToMinusTwoThirds;
  // The closed form loses digits to cancellation for Δ ≫ 1 and near Δ = −1; two Newton steps on
  // eq:delta_a restore full precision (the derivative vanishes only at â = 6^{-2/3}).
  for (int polish = 0; polish < 2; ++polish) {
    const double slope = jkr_overlap_ratio_derivative(a);
    if (!(slope > 1e-8)) break;
    a = std::max(a - (jkr_overlap_ratio(a) - delta) / slope, a_min);
  }
  return a;
}

namespace {
// Newton on g(s) = 2s⁴ − (4/3)s − Δ/6^{1/3} from s = start_root; returns the root s = â^{1/2}, or 0
// when the iteration has not converged in a few steps (then the caller takes the closed form).
double radius_ratio_root_by_newton(double delta, double start_root) {
  // g' = 8s³ − 4/3 vanishes at s_min = 6^{-1/3} (Δ = −1); g is convex for s > 0.
  constexpr double s_min = 0.55032120814910446;
  const double target = delta / kCubeRootSix;
  double s = std::max(start_root, s_min);
  for (int iteration = 0; iteration < 6; ++iteration) {
    const double s3 = s * s * s;
    const double slope = 8.0 * s3 - 4.0 / 3.0;
    if (!(slope > 1e-3)) return 0.0;  // too close to the double root at Δ = −1
    const double step = (2.0 * s3 * s - (4.0 / 3.0) * s - target) / slope;
    s = std::max(s - step, s_min);
    // The error left after this step is ≈ (g''/2g') step² = 12 s² step² / g'.
    if (12.0 * s * s * step * step <= 1e-17 * s * slope) return s;
  }
  return 0.0;
}
}  // namespace

double jkr_contact_radius_ratio_from(double delta, double start_ratio) {
  if (!(start_ratio > 0.0) || !(delta >= -1.0)) return jkr_contact_radius_ratio(delta);
  const double s = radius_ratio_root_by_newton(delta, std::sqrt(start_ratio));
  return s > 0.0 ? s * s : jkr_contact_radius_ratio(delta);
}

double jkr_force_ratio(double a) { return 4.0 * (a * a * a - a * std::sqrt(a)); }

NormalElasticState jkr_elastic_state(const JkrScales& s, double overlap) {
  NormalElasticState state;
  if (!s.adhesive()) {
    if (overlap <= 0.0) return state;
    state.contact_radius = std::sqrt(s.reduced_radius * overlap);
    state.force = (4.0 / 3.0) * s.effective_young * state.contact_radius * state.contact_radius *
                  state.contact_radius / s.reduced_radius;
    state.stiffness = (4.0 / 3.0) * s.effective_young * state.contact_radius;
    return state;
  }
  state.radius_ratio = jkr_contact_radius_ratio(overlap / s.critical_overlap);
  state.radius_ratio_root = std::sqrt(state.radius_ratio);
  state.contact_radius = state.radius_ratio * s.equilibrium_radius;
  state.force = s.pull_off_force * jkr_force_ratio(state.radius_ratio);
  state.stiffness = (4.0 / 3.0) * s.effective_young * state.contact_radius;
  return state;
}

NormalElasticState jkr_elastic_state(const JkrScales& s, double overlap, double start_ratio) {
  if (!s.adhesive() || !(start_ratio > 0.0)) return jkr_elastic_state(s, overlap);
  const double delta = overlap / s.critical_overlap;
  if (!(delta >= -1.0)) return jkr_elastic_state(s, overlap);  // throws the closed form's message
  const double root = radius_ratio_root_by_newton(delta, std::sqrt(start_ratio));
  if (!(root > 0.0)) return jkr_elastic_state(s, overlap);
  NormalElasticState state;
  const double a = root * root;
  state.radius_ratio = a;
  state.radius_ratio_root = root;
  state.contact_radius = a * s.equilibrium_radius;
  state.force = 4.0 * s.pull_off_force * (a * a * a - a * root);  // jkr_force_ratio with â^{1/2} known
  state.stiffness = (4.0 / 3.0) * s.effective_young * state.contact_radius;
  return state;
}

double jkr_equilibrium_overlap(const JkrScales& s) { return (2.0 / 3.0) * kCubeRootSix * s.critical_overlap; }

double jkr_equilibrium_stiffness(const JkrScales& s) {
  if (!s.adhesive()) return 0.0;
  // dF/dâ = 4F_C(3â² − 1.5â^{1/2}) = 6F_C and dδ/dâ = δ_C 6^{1/3} (4 − 2/3) at â = 1.
  return 6.0 * s.pull_off_force / (s.critical_overlap * kCubeRootSix * (10.0 / 3.0));
}

double jkr_static_overlap(const JkrScales& s, double normal_force, double& radius_ratio) {
  if (!s.adhesive()) flow::reject_value("static_overlap: surface energy", s.surface_energy, "must be > 0 (a bond)");
  const double f = normal_force / s.pull_off_force;
  if (!(f >= -1.0)) flow::reject_value("static normal force / F_C", f, "must be >= -1 (beyond the pull-off force no bond holds)");
  const double y = 0.5 * (1.0 + std::sqrt(1.0 + f));  // â^{3/2}
  radius_ratio = std::cbrt(y * y);
  return s.critical_overlap * jkr_overlap_ratio(radius_ratio);
}

double hertz_contact_duration(double effective_mass, double reduced_radius, double effective_young,
                              double impact_speed) {
  // T = 2 δ*/V ∫₀¹ dx/√(1 − x^{5/2}) with δ* = (15 m* V² / (16 E R^{1/2}))^{2/5};
  // ∫₀¹ (1 − x^p)^{-1/2} dx = Γ(1 + 1/p) Γ(1/2) / Γ(1/p + 1/2) = 1.4716 for p = 5/2.
  const double integral = std::tgamma(1.4) * std::sqrt(std::numbers::pi) / std::tgamma(0.9);
  const double max_overlap = std::pow(15.0 * effective_mass * impact_speed * impact_speed /
                                          (16.0 * effective_young * std::sqrt(reduced_radius)),
                                      0.4);
  return 2.0 * integral * max_overlap / impact_speed;
}

}  // namespace agglo::dem
