// `agglo collide`: two-/three-body collision experiment with the DEM contact model (docs/design.md §5;
// dem/collision_experiment.hpp): a sphere hits a sphere or a bonded doublet, head-on or with an
// impact parameter, with or without lubrication; prints outcome, restitution coefficient, contact
// duration and maximum overlap, or sweeps impact speeds (sweep.csv) and prints the critical
// sticking velocity. Inputs in the paper's dimensionless units or SI (--units si, converted with
// L0 = 1 mm, U0 = 10 m/s, T0 = 1e-4 s, M0 = 1e-9 kg).
#include <cmath>
#include <iomanip>
#include <iostream>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "dem/collision_experiment.hpp"
#include "model/units.hpp"
#include "tools/cli.hpp"
#include "tools/command_registry.hpp"
#include "tools/interrupt.hpp"
#include "tools/output.hpp"

namespace agglo::tools {
namespace {

namespace scales = agglo::model::scales;

// Factors that turn a value in the input unit system into the dimensionless one.
struct Units {
  bool si = false;
  double length = 1, density = 1, stress = 1, surface_energy = 1, velocity = 1, time = 1, viscosity = 1, mass = 1;
  static Units make(const std::string& name) {
    Units u;
    if (name == "si") {
      u.si = true;
      u.length = 1.0 / scales::length;
      u.density = 1.0 / scales::density;
      u.stress = scales::length * scales::time * scales::time / scales::mass;  // 1 / (100 Pa)
      u.surface_energy = 1.0 / scales::surface_energy;
      u.velocity = 1.0 / scales::velocity;
      u.time = 1.0 / scales::time;
      u.viscosity = scales::length * scales::time / scales::mass;  // 1 / (0.01 Pa s)
      u.mass = 1.0 / scales::mass;
    }
    return u;
  }
  const char* speed_unit() const { return si ? "m/s" : "U0"; }
  const char* time_unit() const { return si ? "s" : "T0"; }
  const char* length_unit() const { return si ? "m" : "L0"; }
};

po::options_description collide_options() {
  po::options_description material("Particles and material (units: dimensionless | --units si)");
  material.add_options()
      ("radius", po::value<double>()->default_value(0.01), "radius r_p of every sphere [L0 | m]")
      ("density", po::value<double>()->default_value(100.0), "particle density rho_p [M0/L0^3 = kg/m^3 in both]")
      ("young", po::value<double>()->default_value(dem::kDefaultYoungModulus),
       "Young's modulus E [M0/(L0 T0^2) = 100 Pa | Pa] (default 1e6 = 100 MPa: resolved by dt_C = 6.25e-6)")
      ("poisson", po::value<double>()->default_value(dem::kDefaultPoissonRatio), "Poisson ratio sigma, in [0, 0.5)")
      ("surface-energy", po::value<double>()->default_value(1.0), "surface energy gamma [M0/T0^2 = 0.1 J/m^2 | J/m^2]")
      ("restitution", po::value<double>()->default_value(0.3), "restitution coefficient e0 of a non-adhesive impact, in (0, 1]")
      ("friction", po::value<double>()->default_value(0.3), "sliding friction coefficient mu_S (eqcrit_a)")
      ("rolling-angle", po::value<double>()->default_value(0.01), "critical rolling angle theta_crit [rad] (eqcrit_c)")
      ("lubrication", po::value<std::string>()->default_value("on"), "squeeze-film lubrication eq:lubrication: on|off")
      ("viscosity", po::value<double>(),
       "dynamic fluid viscosity mu [M0/(L0 T0) = 0.01 Pa s | Pa s] (default 0.001 = 1e-5 Pa s, the paper's)");
  po::options_description experiment("Experiment");
  experiment.add_options()
      ("speed", po::value<double>(), "relative normal approach speed of the two bodies [U0 | m/s]")
      ("sweep", po::value<std::string>(), "VMIN:VMAX:COUNT: sweep COUNT speeds, write sweep.csv, print the critical sticking velocity")
      ("impact-parameter", po::value<double>()->default_value(0.0), "b/(r_1 + r_2) in [0, 1): 0 = head-on")
      ("target", po::value<std::string>()->default_value("sphere"), "target: sphere|doublet (two bonded spheres at equilibrium)")
      ("doublet-axis", po::value<std::string>()->default_value("along"), "doublet axis: along|across the approach direction")
      ("dt", po::value<double>(), "collision time step dt_C [T0 | s] (default 6.25e-6 T0)")
      ("sticking-time", po::value<double>(), "tau_C: a contact lasting this long sticks [T0 | s] (default 0.005 T0)")
      ("tolerance", po::value<double>()->default_value(1e-3), "relative width of the bisected critical sticking velocity")
      ("max-overlap", po::value<double>()->default_value(0.1),
       "a contact whose overlap exceeds this fraction of r_p is not resolved: the run is refused (exit 2)")
      ("units", po::value<std::string>()->default_value("dimensionless"), "units of inputs and outputs: dimensionless|si")
      ("out", po::value<std::string>()->default_value("collide-out"), "output folder (run.json, sweep.csv)");
  add_overwrite_option(experiment);
  po::options_description all;
  all.add(material).add(experiment);
  return all;
}

struct Sweep {
  double min_speed = 0, max_speed = 0;
  int count = 0;
};

Sweep parse_sweep(const std::string& text) {
  Sweep s;
  std::istringstream in(text);
  char c1 = 0, c2 = 0;
  std::string rest;
  if (!(in >> s.min_speed >> c1 >> s.max_speed >> c2 >> s.count) || c1 != ':' || c2 != ':' || (in >> rest))
    reject("sweep", text, "must be VMIN:VMAX:COUNT, e.g. 0.05:1:20");
  if (!(s.min_speed > 0.0) || !std::isfinite(s.min_speed)) reject("sweep", text, "VMIN must be a finite number > 0");
  if (!(s.max_speed > s.min_speed) || !std::isfinite(s.max_speed)) reject("sweep", text, "VMAX must be finite and > VMIN");
  if (s.count < 2 || s.count > 100000) reject("sweep", text, "COUNT must be a whole number in [2, 100000]");
  return s;
}

nlohmann::json result_json(const dem::CollisionResult& r, double speed_in, const Units& u) {
  return {{"speed", speed_in},
          {"outcome", dem::to_string(r.outcome)},
          {"restitution", r.restitution},
          {"contact_duration", r.contact_duration / u.time},
          {"max_overlap", r.max_overlap / u.length},
          {"impact_normal_velocity_at_h_min", r.impact_normal_velocity / u.velocity},
          {"doublet_broken", r.doublet_broken},
          {"steps", r.steps}};
}

// Start-up check: dt_C must resolve the fastest contact with setup.steps_per_contact steps (Hertz or
// JKR contact time, PairInteraction::recommended_collision_time_step); the message blames --dt when
// the user gave it, else the material and speed options that made the contact that short.
void check_resolution(const CommandLine& cl, const dem::CollisionSetup& setup, const Units& u, double largest_speed) {
  const dem::PairInteraction pair(setup.contact);
  const double m = 4.0 / 3.0 * std::numbers::pi * std::pow(setup.radius, 3) * setup.density;
  if (!(m > 0.0) || !std::isfinite(m)) {
    std::ostringstream allowed;
    allowed << "with --density " << get<double>(cl, "density") << " the sphere mass 4/3 pi r^3 rho_p is " << m / u.mass
            << ": it must be a finite number > 0";
    reject("radius", get<double>(cl, "radius"), allowed.str());
  }
  const double relative = largest_speed / std::sqrt(1.0 - setup.impact_parameter * setup.impact_parameter);
  const double largest_dt =
      pair.recommended_collision_time_step(setup.radius, setup.radius, m, m, relative, setup.steps_per_contact);
  // The JKR pull-off distance must stay a small deformation, or no step resolves the contact.
  const double pull_off = pair.scales(setup.radius, setup.radius).critical_overlap;
  if (!(largest_dt > 0.0) || !std::isfinite(largest_dt) || !(pull_off <= setup.max_overlap * setup.radius)) {
    std::ostringstream allowed;
    allowed << "with --radius " << setup.radius / u.length << ", --surface-energy " << get<double>(cl, "surface-energy")
            << " and speed " << largest_speed / u.velocity << " the contact time is " << largest_dt * setup.steps_per_contact / u.time
            << " " << u.time_unit() << " and the JKR pull-off distance " << pull_off / setup.radius
            << " r_p: the contact law is out of its range (give the modulus of a real material)";
    reject("young", get<double>(cl, "young"), allowed.str());
  }
  // A step must not carry the projectile through the target: the contact would be missed.
  if (!(relative * setup.time_step < 2.0 * setup.radius)) {
    std::ostringstream allowed;
    allowed << "one step of dt = " << setup.time_step / u.time << " " << u.time_unit() << " moves the projectile "
            << relative * setup.time_step / u.length << " " << u.length_unit() << ", more than a sphere diameter";
    if (has(cl, "speed")) reject("speed", get<double>(cl, "speed"), allowed.str() + ": give a smaller --speed or --dt");
    reject("sweep", get<std::string>(cl, "sweep"), allowed.str() + ": give a smaller VMAX or --dt");
  }
  if (setup.time_step <= largest_dt) return;
  std::ostringstream allowed;
  allowed << "the contact at speed " << largest_speed / u.velocity << " " << u.speed_unit() << " lasts about "
          << largest_dt * setup.steps_per_contact / u.time << " " << u.time_unit() << ", and " << setup.steps_per_contact
          << " steps per contact need --dt <= " << largest_dt / u.time;
  if (has(cl, "dt")) reject("dt", setup.time_step / u.time, allowed.str() + " (or a smaller --young or speed)");
  const std::string option = !cl.values["young"].defaulted() ? "young" : has(cl, "speed") ? "speed" : "sweep";
  allowed << " (the default --dt is " << setup.time_step / u.time << "): give a smaller --dt";
  if (option == "sweep") reject(option, get<std::string>(cl, "sweep"), allowed.str() + " or --sweep VMAX");
  reject(option, get<double>(cl, option), allowed.str() + " or --" + option);
}

// Wall-clock-free bound: one collision takes at most setup.max_steps steps (dem::collision_budget).
void check_step_budget(const CommandLine& cl, const dem::CollisionSetup& setup, const Units& u, double slowest_speed) {
  dem::CollisionSetup slowest = setup;
  slowest.normal_impact_speed = slowest_speed;
  const dem::CollisionBudget b = dem::collision_budget(slowest);
  if (b.steps <= setup.max_steps) return;
  std::ostringstream allowed;
  allowed << "a collision may take " << b.steps << " steps of dt = " << setup.time_step / u.time << " " << u.time_unit()
          << " (the approach through 1.5 interaction ranges, " << 1.5 * b.interaction_range / u.length << " " << u.length_unit()
          << ", at speed " << slowest_speed / u.velocity << " " << u.speed_unit()
          << ", then up to 5 sticking times in contact); at most " << setup.max_steps << " are allowed";
  const bool approach = 4.0 * b.approach_time > 5.0 * setup.sticking_time;
  if (approach && has(cl, "speed")) reject("speed", get<double>(cl, "speed"), allowed.str() + ": give a larger --speed or --dt");
  if (approach) reject("sweep", get<std::string>(cl, "sweep"), allowed.str() + ": give a larger VMIN or --dt");
  if (has(cl, "sticking-time") && !has(cl, "dt"))
    reject("sticking-time", get<double>(cl, "sticking-time"), allowed.str() + ": give a shorter --sticking-time or a larger --dt");
  reject("dt", setup.time_step / u.time, allowed.str() + ": give a larger --dt");
}

// Runs the experiment; a contact law that leaves the double range on the way (a nan position, an
// infinite force: the library refuses it with std::invalid_argument) is reported with the inputs.
template <class Run>
auto guarded_run(const CommandLine& cl, Run&& run) {
  try {
    return run();
  } catch (const std::invalid_argument& e) {
    throw UsageError("the collision diverged (" + std::string(e.what()) + "): the inputs " +
                     given_values(cl, {"radius", "density", "young", "poisson", "surface-energy", "restitution",
                                       "friction", "rolling-angle", "viscosity", "speed", "sweep", "impact-parameter",
                                       "dt", "sticking-time"}) +
                     " are outside the range the contact laws and dt resolve");
  }
}

// The contact of every collision run must have been resolved (dem::contact_resolution); refuses the
// run naming the speed otherwise.
void check_contact(const dem::CollisionSetup& setup, const dem::CollisionResult& r, double speed, const Units& u) {
  const std::string why = dem::contact_resolution(setup, r);
  if (why.empty()) return;
  std::ostringstream m;
  m << "the collision at speed " << speed / u.velocity << " " << u.speed_unit() << " is not resolved: " << why
    << " (use a smaller --dt or speed, a larger --young, or raise --max-overlap); no results were written";
  throw UsageError(m.str());
}

// The experiment's set-up from the options, in the paper's units (everything but the speeds).
dem::CollisionSetup setup_from(const CommandLine& cl, const Units& u) {
  dem::CollisionSetup setup;
  setup.radius = require_positive(cl, "radius") * u.length;
  setup.density = require_positive(cl, "density") * u.density;
  setup.contact.young_modulus = require_positive(cl, "young") * u.stress;
  const double poisson = get<double>(cl, "poisson");
  if (!(poisson >= 0.0 && poisson < 0.5)) reject("poisson", poisson, "must lie in [0, 0.5)");
  setup.contact.poisson_ratio = poisson;
  setup.contact.surface_energy = require_non_negative(cl, "surface-energy") * u.surface_energy;
  const double e0 = get<double>(cl, "restitution");
  if (!(e0 > 0.0 && e0 <= 1.0)) reject("restitution", e0, "must lie in (0, 1]");
  setup.contact.restitution = e0;
  setup.contact.friction_coefficient = require_non_negative(cl, "friction");
  setup.contact.critical_rolling_angle = require_non_negative(cl, "rolling-angle");
  setup.contact.lubrication = require_one_of(cl, "lubrication", {"on", "off"}) == "on";
  if (has(cl, "viscosity")) setup.contact.fluid_viscosity = require_non_negative(cl, "viscosity") * u.viscosity;
  const double b = get<double>(cl, "impact-parameter");
  if (!(b >= 0.0 && b < 1.0)) reject("impact-parameter", b, "must lie in [0, 1) (a fraction of r_1 + r_2)");
  setup.impact_parameter = b;
  setup.target = require_one_of(cl, "target", {"sphere", "doublet"}) == "doublet" ? dem::CollisionTarget::doublet
                                                                                 : dem::CollisionTarget::sphere;
  setup.doublet_axis =
      require_one_of(cl, "doublet-axis", {"along", "across"}) == "across" ? dem::DoubletAxis::across : dem::DoubletAxis::along;
  if (has(cl, "dt")) setup.time_step = require_positive(cl, "dt") * u.time;
  if (has(cl, "sticking-time")) setup.sticking_time = require_positive(cl, "sticking-time") * u.time;
  setup.max_overlap = require_in_range(cl, "max-overlap", 1e-6, 1.0);
  return setup;
}

// The run record of the experiment (the results are added to it).
nlohmann::json collide_record(const CommandLine& cl, const std::string& units_name, const dem::CollisionSetup& setup) {
  nlohmann::json record = run_record("collide", cl, std::nullopt);
  record["units"] = {{"system", units_name},
                     {"scales", {{"L0_m", scales::length}, {"U0_m_per_s", scales::velocity}, {"T0_s", scales::time},
                                 {"M0_kg", scales::mass}}}};
  record["dimensionless_inputs"] = {{"radius", setup.radius},
                                    {"density", setup.density},
                                    {"young_modulus", setup.contact.young_modulus},
                                    {"surface_energy", setup.contact.surface_energy},
                                    {"fluid_viscosity", setup.contact.fluid_viscosity},
                                    {"time_step", setup.time_step},
                                    {"sticking_time", setup.sticking_time}};
  return record;
}

// One collision at `speed`: run.json and the result on stdout.
int single_collision(const CommandLine& cl, dem::CollisionSetup& setup, const Units& u, double largest_speed,
                     nlohmann::json& record, const std::filesystem::path& out_dir) {
  const char* speed_unit = u.speed_unit();
  const char* time_unit = u.time_unit();
  const char* length_unit = u.length_unit();
  setup.normal_impact_speed = largest_speed;
  const dem::CollisionResult r = guarded_run(cl, [&] { return dem::run_collision(setup); });
  record["interrupted"] = r.interrupted;
  if (r.interrupted) {
    record["result"] = nullptr;
    write_json_atomically(out_dir / "run.json", record);
    std::cout << "agglo collide: interrupted (SIGINT/SIGTERM) after " << r.steps << " steps; no result\n";
    return 130;
  }
  check_contact(setup, r, largest_speed, u);
  record["result"] = result_json(r, largest_speed / u.velocity, u);
  write_json_atomically(out_dir / "run.json", record);
  std::cout << "outcome                  " << dem::to_string(r.outcome) << "\n"
            << "restitution coefficient  " << r.restitution << "\n"
            << "contact duration         " << r.contact_duration / u.time << " " << time_unit << "\n"
            << "maximum overlap          " << r.max_overlap / u.length << " " << length_unit << "\n"
            << "normal speed at h_min    " << r.impact_normal_velocity / u.velocity << " " << speed_unit << "\n";
  if (setup.target == dem::CollisionTarget::doublet)
    std::cout << "doublet                  " << (r.doublet_broken ? "broken" : "intact") << "\n";
  return 0;
}


// A sweep of speeds with the bisection of the sticking velocity: sweep.csv, run.json and a table.
int speed_sweep(const CommandLine& cl, const dem::CollisionSetup& setup, const Units& u, const Sweep& sweep,
                double tolerance, nlohmann::json& record, const std::filesystem::path& out_dir) {
  const char* speed_unit = u.speed_unit();
  const char* time_unit = u.time_unit();
  const dem::SweepResult result = guarded_run(cl, [&] {
    return dem::sweep_impact_speeds(setup, sweep.min_speed * u.velocity, sweep.max_speed * u.velocity, sweep.count,
                                    tolerance);
  });
  for (const auto& p : result.points) check_contact(setup, p.result, p.speed, u);
  write_file_atomically(out_dir / "sweep.csv", [&](std::ostream& out) {
    out << "speed,outcome,restitution,contact_duration\n";
    for (const auto& p : result.points)
      out << p.speed / u.velocity << "," << dem::to_string(p.result.outcome) << "," << p.result.restitution << ","
          << p.result.contact_duration / u.time << "\n";
  });
  nlohmann::json points = nlohmann::json::array();
  for (const auto& p : result.points) points.push_back(result_json(p.result, p.speed / u.velocity, u));
  record["sweep"] = points;
  record["interrupted"] = result.interrupted;
  record["critical_sticking_velocity"] =
      result.critical_sticking_velocity ? nlohmann::json(*result.critical_sticking_velocity / u.velocity) : nlohmann::json(nullptr);
  write_json_atomically(out_dir / "run.json", record);
  std::cout << "speed [" << speed_unit << "]  outcome  restitution  contact duration [" << time_unit << "]\n";
  for (const auto& p : result.points)
    std::cout << std::setw(12) << p.speed / u.velocity << "  " << std::setw(10) << dem::to_string(p.result.outcome) << "  "
              << std::setw(11) << p.result.restitution << "  " << p.result.contact_duration / u.time << "\n";
  if (result.interrupted) {
    std::cout << "agglo collide: interrupted (SIGINT/SIGTERM) after " << result.points.size() << " of " << sweep.count
              << " speeds; run.json and sweep.csv hold those\n";
    return 130;
  }
  if (result.critical_sticking_velocity)
    std::cout << "critical sticking velocity " << *result.critical_sticking_velocity / u.velocity << " " << speed_unit
              << " (bisected to a relative width " << tolerance << ")\n";
  else
    std::cout << "critical sticking velocity: no transition from sticking to not sticking in the swept range\n";
  return 0;
}

int run_collide(const std::vector<std::string>& args) {
  const auto parsed = parse_command_line("collide", "(--speed V | --sweep VMIN:VMAX:COUNT) [options]", args, collide_options());
  if (!parsed) return 0;
  const CommandLine& cl = *parsed;

  const std::string units_name = require_one_of(cl, "units", {"dimensionless", "si"});
  const Units u = Units::make(units_name);
  dem::CollisionSetup setup = setup_from(cl, u);
  const double tolerance = get<double>(cl, "tolerance");
  if (!(tolerance > 0.0 && tolerance < 0.5)) reject("tolerance", tolerance, "must lie in (0, 0.5)");
  if (setup.target == dem::CollisionTarget::doublet && !(setup.contact.surface_energy > 0.0))
    reject("surface-energy", get<double>(cl, "surface-energy"), "must be > 0 for --target doublet (nothing would hold it)");

  const bool sweeping = has(cl, "sweep");
  if (sweeping == has(cl, "speed")) throw UsageError("give exactly one of --speed V or --sweep VMIN:VMAX:COUNT");
  Sweep sweep;
  double largest_speed = 0.0;
  if (sweeping) {
    sweep = parse_sweep(get<std::string>(cl, "sweep"));
    largest_speed = sweep.max_speed * u.velocity;
  } else {
    largest_speed = require_positive(cl, "speed") * u.velocity;
  }

  check_resolution(cl, setup, u, largest_speed);
  // The slowest collision bounds the steps: the approach through the interaction range takes longest.
  check_step_budget(cl, setup, u, sweeping ? sweep.min_speed * u.velocity : largest_speed);
  install_interrupt_handlers();
  setup.stop = [] { return stop_requested(); };

  const OutputFolder output(get<std::string>(cl, "out"), {.command = "collide", .entries = {"run.json", "sweep.csv"}, .overwrite = overwrite_given(cl)});
  nlohmann::json record = collide_record(cl, units_name, setup);
  if (u.si)
    std::cout << "SI inputs converted with L0 = 1e-3 m, U0 = 10 m/s, T0 = 1e-4 s, M0 = 1e-9 kg"
              << " (stress 100 Pa, surface energy 0.1 J/m^2, viscosity 0.01 Pa s per unit)\n";
  std::cout << std::setprecision(6);
  if (!sweeping) return single_collision(cl, setup, u, largest_speed, record, output.path());
  return speed_sweep(cl, setup, u, sweep, tolerance, record, output.path());
}

}  // namespace

AGGLO_COMMAND(collide, "two-body collision experiment with the DEM contact model (outcome, restitution, sticking velocity)",
              run_collide);

}  // namespace agglo::tools
