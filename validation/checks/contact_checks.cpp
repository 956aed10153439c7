#include "validation/checks/contact_checks.hpp"

#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "dem/collision_experiment.hpp"
#include "dem/jkr.hpp"

namespace agglo::validation {

void check_contact_model(CheckTable& table, bool full) {
  const char* group = "contact";
  const std::string src = "dem/collision_experiment.hpp";
  for (double e0 : {0.3, 0.9}) {  // non-adhesive head-on impact recovers e0
    dem::CollisionSetup setup;
    setup.contact.surface_energy = 0.0;
    setup.contact.lubrication = false;
    setup.contact.restitution = e0;
    setup.normal_impact_speed = 0.1;
    const auto r = dem::run_collision(setup);
    table.add(group, "restitution of a non-adhesive head-on impact, e0 = " + std::to_string(e0).substr(0, 3), r.restitution,
              e0, 0.01 * e0, src + "; docs/design.md §3 (alpha(e0) damping; 1 % tolerance)");
  }
  // Elastic adhesive limit: v_c = sqrt(2 W / m*) with W the JKR pull-off work (from delta = 0).
  dem::CollisionSetup setup;
  setup.contact.lubrication = false;
  setup.contact.surface_energy = 1.0;
  setup.contact.restitution = 1.0;
  const double m = 4.0 / 3.0 * std::numbers::pi * std::pow(setup.radius, 3) * setup.density;
  const dem::PairInteraction pair(setup.contact);
  const auto s = dem::jkr_scales(0.5 * setup.radius, pair.effective_young_modulus(), setup.contact.surface_energy);
  auto antiderivative = [](double a) { return 4.0 / 3.0 * std::pow(a, 3.5) - a * a / 3.0 - 0.8 * std::pow(a, 5.0); };
  const double lo = std::pow(6.0, -2.0 / 3.0), hi = std::pow(2.0 / 3.0, 2.0 / 3.0);
  const double work = s.pull_off_force * s.critical_overlap * dem::kCubeRootSix * 4.0 * (antiderivative(hi) - antiderivative(lo));
  const double analytic = std::sqrt(2.0 * work / (0.5 * m));
  const auto sweep = dem::sweep_impact_speeds(setup, 0.5 * analytic, 2.0 * analytic, full ? 12 : 6, 2e-4);
  if (sweep.critical_sticking_velocity) {
    table.add(group, "critical sticking velocity, elastic JKR limit (e0 = 1)", *sweep.critical_sticking_velocity, analytic,
              0.01 * analytic, "JKR energy balance v_c = sqrt(2 W_pull-off / m*) (Johnson, Kendall & Roberts 1971); 1 %");
  } else {
    table.add(group, "critical sticking velocity, elastic JKR limit (e0 = 1)", NAN, analytic, 0.01 * analytic,
              "no sticking threshold found in [0.5, 2] x analytic");
  }
  // v_c ∝ gamma^(5/6) at fixed e0 (dimensional analysis of the damped JKR impact).
  setup.contact.restitution = 0.5;
  std::vector<double> lg, lv;
  for (double gamma : {0.5, 2.0, 8.0}) {
    setup.contact.surface_energy = gamma;
    const auto sc = dem::jkr_scales(0.5 * setup.radius, pair.effective_young_modulus(), gamma);
    const double guess = std::sqrt(2.0 * sc.pull_off_force * sc.critical_overlap / (0.5 * m));
    const auto sw = dem::sweep_impact_speeds(setup, 0.2 * guess, 5.0 * guess, full ? 12 : 8, 2e-4);
    if (!sw.critical_sticking_velocity) continue;
    lg.push_back(std::log(gamma));
    lv.push_back(std::log(*sw.critical_sticking_velocity));
  }
  if (lg.size() == 3) {
    const double slope = (lv[2] - lv[0]) / (lg[2] - lg[0]);
    table.add(group, "critical sticking velocity exponent d ln v_c / d ln gamma (e0 = 0.5)", slope, 5.0 / 6.0, 0.02,
              "v_c ∝ gamma^(5/6) r^(-5/6) E^(-1/3) rho^(-1/2) (Thornton & Ning 1998; Marshall 2009)");
  } else {
    table.not_run(group, "critical sticking velocity exponent", "no sticking threshold found for every gamma", src);
  }
}

}  // namespace agglo::validation
