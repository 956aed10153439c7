#include "dem/dnsdem.hpp"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <ostream>
#include <sstream>
#include <stdexcept>

#include "flow/field_io.hpp"
#include "flow/initial_conditions.hpp"
#include "flow/statistics.hpp"
#include "model/units.hpp"

namespace agglo::dem {

namespace {
template <class T>
[[noreturn]] void reject(const std::string& option, const T& value, const std::string& allowed) {
  std::ostringstream m;
  m << "--" << option << " = " << value << " is not allowed: " << allowed;
  throw std::invalid_argument(m.str());
}

void require_positive(const std::string& option, double v) {
  if (!(v > 0.0) || !std::isfinite(v)) reject(option, v, "must be a finite number > 0");
}
void require_non_negative(const std::string& option, double v) {
  if (!(v >= 0.0) || !std::isfinite(v)) reject(option, v, "must be a finite number >= 0");
}

// n = a / b when a is an integer multiple of b to within 1e-9 relative; -1 otherwise.
std::int64_t integer_ratio(double a, double b) {
  const double r = a / b;
  const double n = std::round(r);
  if (n < 1.0 || std::abs(r - n) > 1e-9 * std::max(1.0, n)) return -1;
  return static_cast<std::int64_t>(n);
}

std::string window_text(const TimeWindow& w) {
  std::ostringstream m;
  m << w.begin << ":" << w.end;
  return m.str();
}

double nan_to(double v, double replacement) { return std::isnan(v) ? replacement : v; }
}  // namespace

// ---------------------------------------------------------------------------------------------
// configuration

void DnsDemConfig::resolve() {
  model::FlowConditions reference{viscosity, reference_dissipation, reference_u_rms};
  reference.validate();
  if (!std::isnan(stokes)) density = model::density_for_stokes(stokes, radius, reference);
  if (!std::isnan(adhesion)) surface_energy = model::surface_energy_for_adhesion(adhesion, radius, density, reference);
}

void DnsDemConfig::validate() const {
  if (grid < 8 || grid % 2 != 0) reject("grid", grid, "must be an even number >= 8");
  require_positive("viscosity", viscosity);
  if (dealiasing != "cubic" && dealiasing != "spherical") reject("dealiasing", dealiasing, "must be cubic|spherical");
  if (forcing != "auto" && forcing != "none" && forcing != "constant-power" && forcing != "constant-energy")
    reject("forcing", forcing, "must be auto|none|constant-power|constant-energy");
  require_positive("forcing-band", forcing_band);
  require_non_negative("forcing-power", forcing_power);
  require_positive("target-energy", target_energy);
  require_positive("forcing-relaxation", forcing_relaxation);
  require_non_negative("spin-up", spin_up);
  require_positive("initial-energy", initial_energy);
  require_positive("peak-wavenumber", peak_wavenumber);
  if (particles < 1) reject("particles", particles, "must be >= 1");
  if (particles > 0xffffffffULL) reject("particles", particles, "must be below 2^32");
  require_positive("radius", radius);
  require_positive("density", density);
  require_non_negative("surface-energy", surface_energy);
  if (!std::isnan(stokes)) require_positive("stokes", stokes);
  if (!std::isnan(adhesion)) require_non_negative("adhesion", adhesion);
  require_positive("reference-dissipation", reference_dissipation);
  require_positive("reference-u-rms", reference_u_rms);
  if (initial_velocity != "fluid" && initial_velocity != "rest")
    reject("initial-velocity", initial_velocity, "must be fluid|rest");
  require_positive("young", young);
  if (!(poisson >= 0.0 && poisson < 0.5)) reject("poisson", poisson, "must lie in [0, 0.5)");
  if (!(restitution > 0.0 && restitution <= 1.0)) reject("restitution", restitution, "must lie in (0, 1]");
  require_non_negative("friction", friction);
  require_non_negative("rolling-angle", rolling_angle);
  try {
    FluidForceModel check(fluid_forces, FluidProperties{viscosity, 1.0});
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("--fluid-forces: ") + e.what());
  }
  if (!(volume_fraction_sampling > 1.0)) reject("volume-fraction-sampling", volume_fraction_sampling, "must be > 1");
  require_positive("dt-fluid", dt_fluid);
  require_positive("dt-particle", dt_particle);
  require_positive("dt-collision", dt_collision);
  if (integer_ratio(dt_fluid, dt_particle) < 1) {
    std::ostringstream a;
    a << "must be an integer multiple of --dt-particle = " << dt_particle;
    reject("dt-fluid", dt_fluid, a.str());
  }
  if (integer_ratio(dt_particle, dt_collision) < 1) {
    std::ostringstream a;
    a << "--dt-particle = " << dt_particle << " must be an integer multiple of it";
    reject("dt-collision", dt_collision, a.str());
  }
  if (dt_bonded != 0.0) {
    if (!(dt_bonded >= dt_collision) || integer_ratio(dt_bonded, dt_collision) < 1 ||
        integer_ratio(dt_particle, dt_bonded) < 1) {
      std::ostringstream a;
      a << "must be 0 (off: --dt-collision everywhere) or an integer multiple of --dt-collision = " << dt_collision
        << " that divides --dt-particle = " << dt_particle;
      reject("dt-bonded", dt_bonded, a.str());
    }
  }
  require_non_negative("bond-settle-time", bond_settle_time);
  if (!(rigid_load_fraction >= 0.0 && rigid_load_fraction < 1.0))
    reject("rigid-load-fraction", rigid_load_fraction, "must lie in [0, 1) (0 = no rigid agglomerates)");
  require_positive("tau-c", tau_c);
  require_non_negative("collision-window", collision_window);
  require_positive("max-impact-speed", max_impact_speed);
  require_positive("steps-per-contact", steps_per_contact);
  if (!(max_overlap > 0.0 && max_overlap <= 1.0)) reject("max-overlap", max_overlap, "must lie in (0, 1] (a fraction of r_p)");
  if (interpolation != 4 && interpolation != 6) reject("interpolation", interpolation, "must be 4 or 6");
  try {
    parse_fluid_sampling(fluid_sampling);
  } catch (const std::invalid_argument&) {
    reject("fluid-sampling", fluid_sampling, "must be every-step or linearised");
  }
  require_positive("t-end", t_end);
  if (integer_ratio(output_interval, dt_fluid) < 1) {
    std::ostringstream a;
    a << "must be a positive multiple of --dt-fluid = " << dt_fluid;
    reject("output-interval", output_interval, a.str());
  }
  if (snapshot_interval != 0.0 && integer_ratio(snapshot_interval, dt_fluid) < 1) {
    std::ostringstream a;
    a << "must be 0 (no snapshots) or a positive multiple of --dt-fluid = " << dt_fluid;
    reject("snapshot-interval", snapshot_interval, a.str());
  }
  if (integer_ratio(checkpoint_interval, dt_fluid) < 1) {
    std::ostringstream a;
    a << "must be a positive multiple of --dt-fluid = " << dt_fluid;
    reject("checkpoint-interval", checkpoint_interval, a.str());
  }
  if (keep_checkpoints < 1) reject("keep-checkpoints", keep_checkpoints, "must be >= 1");
  if (!(pdf_window.begin >= 0.0 && pdf_window.end > pdf_window.begin))
    reject("pdf-window", window_text(pdf_window), "must be T0:T1 with 0 <= T0 < T1");
  if (!(size_window.begin >= 0.0 && size_window.end > size_window.begin))
    reject("size-window", window_text(size_window), "must be T0:T1 with 0 <= T0 < T1");
  if (pdf_bins < 1) reject("pdf-bins", pdf_bins, "must be >= 1");
  require_non_negative("pdf-max-velocity", pdf_max_velocity);
  if (threads < 1) reject("threads", threads, "must be >= 1");
}

int DnsDemConfig::particle_steps_per_fluid_step() const {
  return static_cast<int>(integer_ratio(dt_fluid, dt_particle));
}

std::int64_t DnsDemConfig::fluid_steps(double interval) const {
  return static_cast<std::int64_t>(std::llround(interval / dt_fluid));
}

nlohmann::json DnsDemConfig::to_json() const {
  auto number_or_null = [](double v) { return std::isnan(v) ? nlohmann::json(nullptr) : nlohmann::json(v); };
  return {{"grid", grid},
          {"viscosity", viscosity},
          {"dealiasing", dealiasing},
          {"forcing", forcing},
          {"forcing_band", forcing_band},
          {"forcing_power", forcing_power},
          {"target_energy", target_energy},
          {"forcing_relaxation", forcing_relaxation},
          {"flow_field", flow_field},
          {"spin_up", spin_up},
          {"initial_energy", initial_energy},
          {"peak_wavenumber", peak_wavenumber},
          {"flow_seed", flow_seed},
          {"particles", particles},
          {"radius", radius},
          {"density", density},
          {"surface_energy", surface_energy},
          {"stokes", number_or_null(stokes)},
          {"adhesion", number_or_null(adhesion)},
          {"reference_dissipation", reference_dissipation},
          {"reference_u_rms", reference_u_rms},
          {"initial_velocity", initial_velocity},
          {"seed", seed},
          {"young", young},
          {"poisson", poisson},
          {"restitution", restitution},
          {"friction", friction},
          {"rolling_angle", rolling_angle},
          {"lubrication", lubrication},
          {"fluid_forces", fluid_forces},
          {"volume_fraction_sampling", volume_fraction_sampling},
          {"dt_fluid", dt_fluid},
          {"dt_particle", dt_particle},
          {"dt_collision", dt_collision},
          {"dt_bonded", dt_bonded},
          {"bond_settle_time", bond_settle_time},
          {"rigid_load_fraction", rigid_load_fraction},
          {"tau_c", tau_c},
          {"collision_window", collision_window},
          {"max_impact_speed", max_impact_speed},
          {"steps_per_contact", steps_per_contact},
          {"max_overlap", max_overlap},
          {"two_way", two_way},
          {"interpolation", interpolation},
          {"fluid_sampling", fluid_sampling},
          {"t_end", t_end},
          {"output_interval", output_interval},
          {"checkpoint_interval", checkpoint_interval},
          {"snapshot_interval", snapshot_interval},
          {"keep_checkpoints", keep_checkpoints},
          {"pdf_window", {pdf_window.begin, pdf_window.end}},
          {"size_window", {size_window.begin, size_window.end}},
          {"pdf_bins", pdf_bins},
          {"pdf_max_velocity", pdf_max_velocity},
          {"threads", threads}};
}

DnsDemConfig DnsDemConfig::from_json(const nlohmann::json& j) {
  DnsDemConfig c;
  auto number = [](const nlohmann::json& v) {
    return v.is_null() ? std::numeric_limits<double>::quiet_NaN() : v.get<double>();
  };
  c.grid = j.at("grid").get<int>();
  c.viscosity = j.at("viscosity").get<double>();
  c.dealiasing = j.at("dealiasing").get<std::string>();
  c.forcing = j.at("forcing").get<std::string>();
  c.forcing_band = j.at("forcing_band").get<double>();
  c.forcing_power = j.at("forcing_power").get<double>();
  c.target_energy = j.at("target_energy").get<double>();
  c.forcing_relaxation = j.at("forcing_relaxation").get<double>();
  c.flow_field = j.at("flow_field").get<std::string>();
  c.spin_up = j.at("spin_up").get<double>();
  c.initial_energy = j.at("initial_energy").get<double>();
  c.peak_wavenumber = j.at("peak_wavenumber").get<double>();
  c.flow_seed = j.at("flow_seed").get<std::uint64_t>();
  c.particles = j.at("particles").get<std::uint64_t>();
  c.radius = j.at("radius").get<double>();
  c.density = j.at("density").get<double>();
  c.surface_energy = j.at("surface_energy").get<double>();
  c.stokes = number(j.at("stokes"));
  c.adhesion = number(j.at("adhesion"));
  c.reference_dissipation = j.at("reference_dissipation").get<double>();
  c.reference_u_rms = j.at("reference_u_rms").get<double>();
  c.initial_velocity = j.at("initial_velocity").get<std::string>();
  c.seed = j.at("seed").get<std::uint64_t>();
  c.young = j.at("young").get<double>();
  c.poisson = j.at("poisson").get<double>();
  c.restitution = j.at("restitution").get<double>();
  c.friction = j.at("friction").get<double>();
  c.rolling_angle = j.at("rolling_angle").get<double>();
  c.lubrication = j.at("lubrication").get<bool>();
  c.fluid_forces = j.at("fluid_forces").get<std::vector<std::string>>();
  c.volume_fraction_sampling = j.at("volume_fraction_sampling").get<double>();
  c.dt_fluid = j.at("dt_fluid").get<double>();
  c.dt_particle = j.at("dt_particle").get<double>();
  c.dt_collision = j.at("dt_collision").get<double>();
  // Checkpoints written before settled clusters existed used dt_C everywhere.
  c.dt_bonded = j.value("dt_bonded", 0.0);
  c.bond_settle_time = j.value("bond_settle_time", 0.01);
  c.rigid_load_fraction = j.value("rigid_load_fraction", 0.0);
  c.tau_c = j.at("tau_c").get<double>();
  c.collision_window = j.at("collision_window").get<double>();
  c.max_impact_speed = j.at("max_impact_speed").get<double>();
  c.steps_per_contact = j.at("steps_per_contact").get<double>();
  c.max_overlap = j.at("max_overlap").get<double>();
  c.two_way = j.at("two_way").get<bool>();
  c.interpolation = j.at("interpolation").get<int>();
  // Checkpoints written before the option existed sampled the flow at every particle step.
  c.fluid_sampling = j.value("fluid_sampling", std::string("every-step"));
  c.t_end = j.at("t_end").get<double>();
  c.output_interval = j.at("output_interval").get<double>();
  c.checkpoint_interval = j.at("checkpoint_interval").get<double>();
  c.snapshot_interval = j.value("snapshot_interval", 0.0);  // absent before the option existed
  c.keep_checkpoints = j.at("keep_checkpoints").get<int>();
  c.pdf_window = {j.at("pdf_window").at(0).get<double>(), j.at("pdf_window").at(1).get<double>()};
  c.size_window = {j.at("size_window").at(0).get<double>(), j.at("size_window").at(1).get<double>()};
  c.pdf_bins = j.at("pdf_bins").get<int>();
  c.pdf_max_velocity = j.at("pdf_max_velocity").get<double>();
  c.threads = j.at("threads").get<int>();
  return c;
}

void check_startup(const DnsDemConfig& c, const PairInteraction& pair) {
  const double dx = flow::SpectralGrid::length() / c.grid;
  // Point-particle coupling: the particle must sit well inside one grid cell (its diameter below
  // the grid spacing), otherwise interpolating the undisturbed flow at its centre is meaningless.
  if (!(2.0 * c.radius < dx)) {
    std::ostringstream a;
    a << "point-particle coupling needs 2 r_p < dx = 2 pi / " << c.grid << " = " << dx
      << " (use a smaller --radius or a coarser --grid)";
    reject("radius", c.radius, a.str());
  }
  const double mass = sphere_mass(c.radius, c.density);
  try {
    pair.check_collision_time_step(c.dt_collision, c.radius, c.radius, mass, mass, c.max_impact_speed,
                                   c.steps_per_contact);
  } catch (const std::invalid_argument& e) {
    std::ostringstream a;
    a << "the contact is not resolved at impact speeds up to --max-impact-speed = " << c.max_impact_speed << " ("
      << e.what() << "); recommended --dt-collision <= "
      << pair.recommended_collision_time_step(c.radius, c.radius, mass, mass, c.max_impact_speed, c.steps_per_contact);
    reject("dt-collision", c.dt_collision, a.str());
  }
  if (c.dt_bonded != 0.0) {
    const double inertia = sphere_moment_of_inertia(c.radius, c.density);
    try {
      pair.check_bonded_time_step(c.dt_bonded, c.radius, c.radius, mass, mass, inertia, inertia);
    } catch (const std::invalid_argument& e) {
      std::ostringstream a;
      a << "does not resolve the vibration of a bonded pair (" << e.what()
        << "); use a multiple of --dt-collision below that, or 0";
      reject("dt-bonded", c.dt_bonded, a.str());
    }
  }
}

// ---------------------------------------------------------------------------------------------
// set-up

ContactParameters contact_parameters(const DnsDemConfig& c) {
  ContactParameters p;
  p.young_modulus = c.young;
  p.poisson_ratio = c.poisson;
  p.surface_energy = c.surface_energy;
  p.restitution = c.restitution;
  p.friction_coefficient = c.friction;
  p.critical_rolling_angle = c.rolling_angle;
  p.lubrication = c.lubrication;
  p.fluid_viscosity = c.viscosity;  // mu = rho_f nu, rho_f = 1
  return p;
}

void check_seeding(const DnsDemConfig& c, const PairInteraction& pair) {
  // Random sequential addition of equal spheres jams at a volume fraction of about 0.38 (Widom
  // 1966; Talbot & Schaaf); well before that the rejection sampling takes forever. Refuse early.
  const double gap = pair.interaction_gap(c.radius, c.radius);
  const double exclusion_radius = c.radius + 0.5 * gap;
  const double fraction = static_cast<double>(c.particles) * sphere_volume(exclusion_radius) /
                          std::pow(flow::SpectralGrid::length(), 3);
  if (fraction > 0.3) {
    std::ostringstream a;
    a << "the seeds cannot be placed without overlap: their exclusion volume fraction " << fraction
      << " exceeds 0.3 (random sequential addition jams near 0.38)";
    reject("particles", c.particles, a.str());
  }
}

void DnsDemRun::log(const std::string& message) const {
  if (log_) log_(message);
}

void DnsDemRun::build(const Log& log) {
  log_ = log;
  SystemParameters sp;
  sp.box_length = flow::SpectralGrid::length();
  sp.time_steps = TimeSteps{config_.dt_particle, config_.dt_collision, config_.dt_bonded};
  sp.bond_settle_time = config_.bond_settle_time;
  sp.rigid_load_fraction = config_.rigid_load_fraction;
  sp.fluid = FluidProperties{config_.viscosity, 1.0};
  sp.fluid_forces = config_.fluid_forces;
  sp.volume_fraction_sampling_factor = config_.volume_fraction_sampling;
  sp.contact = contact_parameters(config_);
  sp.events.critical_contact_time = config_.tau_c;
  sp.events.collision_window = config_.collision_window;
  sp.threads = config_.threads;
  sp.fluid_sampling = parse_fluid_sampling(config_.fluid_sampling);
  dem_ = std::make_unique<System>(sp);
  check_startup(config_, dem_->pair_interaction());
  field_ = std::make_shared<DnsFluidField>(config_.grid, flow::SpectralGrid::length(), config_.interpolation);
}

std::unique_ptr<DnsDemRun> DnsDemRun::start(DnsDemConfig config, const Log& log) {
  config.resolve();
  config.validate();
  {
    // Settings that cannot work are refused before any flow is computed.
    const PairInteraction pair(contact_parameters(config));
    if (config.flow_field.empty()) check_startup(config, pair);
    check_seeding(config, pair);
  }
  std::unique_ptr<DnsDemRun> run(new DnsDemRun());
  flow::GridOptions grid;
  grid.threads = config.threads;
  flow::ForcingParameters forcing;
  auto configured_forcing = [&]() {
    flow::ForcingParameters f;
    f.scheme = flow::parse_forcing_scheme(config.forcing);
    f.band_wavenumber = config.forcing_band;
    f.power = config.forcing_power;
    f.target_energy = config.target_energy;
    f.relaxation_time = config.forcing_relaxation;
    return f;
  };
  if (!config.flow_field.empty()) {
    if (!std::filesystem::is_regular_file(config.flow_field)) reject("flow-field", config.flow_field, "no such file");
    flow::FlowState state;
    try {
      state = flow::read_flow_state(config.flow_field);
    } catch (const std::exception& e) {
      reject("flow-field", config.flow_field, std::string("not a readable flow-state file (") + e.what() + ")");
    }
    config.grid = state.n;
    config.viscosity = state.parameters.viscosity;
    config.dealiasing = flow::to_string(state.dealiasing);
    if (config.forcing == "auto") {
      config.forcing = flow::to_string(state.forcing.scheme);
      config.forcing_band = state.forcing.band_wavenumber;
      config.forcing_power = state.forcing.power;
      config.target_energy = state.forcing.target_energy;
      config.forcing_relaxation = state.forcing.relaxation_time;
    }
    config.resolve();
    config.validate();
    run->config_ = config;
    run->flow_ = flow::NavierStokesSolver::from_state(state, grid);
    run->flow_->set_forcing(configured_forcing());
    if (state.parameters.dt != config.dt_fluid) run->flow_->set_time_step(config.dt_fluid);
    std::ostringstream m;
    m << "flow: " << config.flow_field << " (" << state.n << "^3, nu = " << state.parameters.viscosity
      << ", t = " << run->flow_->time() << ", E = " << run->flow_->energy() << ")";
    if (log) log(m.str());
  } else {
    if (config.forcing == "auto") config.forcing = "constant-energy";
    config.validate();
    run->config_ = config;
    grid.n = config.grid;
    grid.dealiasing = flow::parse_dealiasing(config.dealiasing);
    run->flow_ = std::make_unique<flow::NavierStokesSolver>(grid, flow::SolverParameters{config.viscosity, config.dt_fluid},
                                                            configured_forcing());
    flow::set_random_field(*run->flow_, flow::RandomFieldParameters{config.initial_energy, config.peak_wavenumber,
                                                                    config.flow_seed});
    run->flow_->seed = config.flow_seed;
    run->flow_->initial_condition = "random";
    const std::int64_t steps = config.fluid_steps(config.spin_up);
    for (std::int64_t s = 0; s < steps; ++s) {
      run->flow_->step();
      if (!std::isfinite(run->flow_->energy())) {
        std::ostringstream m;
        m << "the spin-up flow blew up at t = " << run->flow_->time() << " (reduce --dt-fluid or raise --viscosity)";
        throw DnsDemFailure(m.str());
      }
      if (log && (s + 1) % std::max<std::int64_t>(1, steps / 10) == 0) {
        std::ostringstream m;
        m << "spin-up: t = " << run->flow_->time() << " of " << config.spin_up << ", E = " << run->flow_->energy()
          << ", epsilon = " << run->flow_->dissipation();
        log(m.str());
      }
    }
  }
  run->flow_->set_time(0.0);
  run->build(log);

  // Seeds: no two surfaces closer than the interaction range, so no pair starts inside lubrication.
  const PeriodicBox box(flow::SpectralGrid::length());
  const double gap = run->dem_->pair_interaction().interaction_gap(config.radius, config.radius);
  Particles seeds;
  try {
    seeds = seed_monodisperse(static_cast<std::size_t>(config.particles), config.radius, config.density, box,
                              config.seed, gap);
  } catch (const std::runtime_error& e) {
    reject("particles", config.particles, std::string("the particles cannot be placed without overlap: ") + e.what());
  }
  run->field_->update(*run->flow_);
  if (config.initial_velocity == "fluid") {
    for (std::size_t i = 0; i < seeds.size(); ++i) {
      const FluidSample s = run->field_->sample(seeds.position[i]);
      seeds.velocity[i] = s.velocity;
      seeds.angular_velocity[i] = 0.5 * s.vorticity;
    }
  }
  run->dem_->add_particles(seeds);
  run->stats_.last_collision_of.assign(seeds.size(), -1);
  run->kolmogorov_time_ = std::sqrt(config.viscosity / run->flow_->dissipation());
  run->sample_output_rows();
  {
    std::ostringstream m;
    m << "particles: " << seeds.size() << " spheres, r_p = " << config.radius << ", rho_p = " << config.density
      << ", gamma = " << config.surface_energy << ", volume fraction "
      << seeds.size() * sphere_volume(config.radius) / box.volume();
    run->log(m.str());
  }
  return run;
}

// ---------------------------------------------------------------------------------------------
// stepping

double DnsDemRun::time() const { return static_cast<double>(fluid_step_) * config_.dt_fluid; }

Vec3 DnsDemRun::fluid_momentum() const {
  const double volume = std::pow(flow::SpectralGrid::length(), 3);
  return volume * fluid_mean_velocity(flow_->velocity_hat());
}

void DnsDemRun::annotate_new_events(std::size_t first_collision, std::size_t first_breakage) {
  EventRecorder& ev = dem_->events();
  auto& collisions = ev.collisions();
  auto& breakages = ev.breakages();
  for (std::size_t k = first_collision; k < collisions.size(); ++k) {
    CollisionEvent& c = collisions[k];
    c.q = normalised_q(evaluate_spectral(flow_->grid(), flow_->velocity_hat(), c.contact_point).velocity_gradient,
                       kolmogorov_time_);
    stats_.last_collision_of[c.particle_i] = static_cast<std::int64_t>(k);
    stats_.last_collision_of[c.particle_j] = static_cast<std::int64_t>(k);
  }
  if (first_breakage == breakages.size()) return;
  for (std::size_t k = first_breakage; k < breakages.size(); ++k) {
    BreakageEvent& b = breakages[k];
    b.q = normalised_q(evaluate_spectral(flow_->grid(), flow_->velocity_hat(), b.contact_point).velocity_gradient,
                       kolmogorov_time_);
    const std::int64_t hint = b.hit_particle == no_particle ? -1 : stats_.last_collision_of[b.hit_particle];
    const BreakageAttribution a = attribute_breakage(b, collisions, hint);
    stats_.breakage_target_size.push_back(a.target_size);
    stats_.breakage_hitter_size.push_back(a.hitter_size);
    stats_.breakage_trigger.push_back(a.trigger);
  }
}

void DnsDemRun::check_contacts() const {
  // The contacts integrated in the last step (the others kept their overlaps since they were).
  const StepStatistics& last = dem_->last_step();
  if (!(last.largest_overlap_fraction > config_.max_overlap)) return;
  const NeighborPair b{last.largest_overlap_i, last.largest_overlap_j};
  const ContactHistory* h = dem_->history(b.i, b.j);
  const double r = std::min(dem_->particles().radius[b.i], dem_->particles().radius[b.j]);
  std::ostringstream m;
  m << "contact between particles " << b.i << " and " << b.j << " blew up at t = " << dem_->time()
    << ": overlap " << h->overlap << " exceeds --max-overlap * r_p = " << config_.max_overlap * r
    << " (is --dt-collision too large for these impacts?)";
  throw DnsDemFailure(m.str());
}

void DnsDemRun::step() {
  using clock = std::chrono::steady_clock;
  auto seconds = [](clock::time_point a, clock::time_point b) { return std::chrono::duration<double>(b - a).count(); };
  const auto t0 = clock::now();
  field_->update(*flow_, dem_->thread_pool());
  dem_->set_fluid_field(field_, FluidUpdate::changed);
  dem_->reset_fluid_impulse();
  kolmogorov_time_ = std::sqrt(config_.viscosity / flow_->dissipation());
  const auto t1 = clock::now();
  timing_.coupling += seconds(t0, t1);

  const int substeps = config_.particle_steps_per_fluid_step();
  const int middle = std::max(1, substeps / 2);
  std::vector<Vec3> middle_positions;
  double annotate_seconds = 0.0;
  const double transport_before = dem_->advance_timing().transport;
  for (int s = 0; s < substeps; ++s) {
    const std::size_t c0 = dem_->events().collisions().size();
    const std::size_t b0 = dem_->events().breakages().size();
    try {
      dem_->advance();
    } catch (const std::runtime_error& e) {
      throw DnsDemFailure(e.what());
    }
    const auto a0 = clock::now();
    annotate_new_events(c0, b0);
    check_contacts();
    annotate_seconds += seconds(a0, clock::now());
    if (s + 1 == middle) middle_positions = dem_->particles().position;
  }
  const auto t2 = clock::now();
  timing_.particles += seconds(t1, t2) - annotate_seconds;
  timing_.transport += dem_->advance_timing().transport - transport_before;
  timing_.statistics += annotate_seconds;

  if (config_.two_way) {
    const std::vector<Vec3> force = dem_->mean_fluid_force();
    std::array<double*, 3> body{};
    for (int c = 0; c < 3; ++c) {
      flow::RealArray& f = flow_->body_force(c);
      std::fill(f.begin(), f.end(), 0.0);
      body[c] = f.data();
    }
    spread_particle_forces(middle_positions, force, config_.grid, flow::SpectralGrid::length(), 1.0, body,
                           dem_->thread_pool());
    // The mean pressure gradient cancels the k = 0 part of f_P: its impulse on the fluid this step.
    const double cell = std::pow(flow_->dx(), 3);
    for (int c = 0; c < 3; ++c) {
      double total = 0.0;
      for (double v : flow_->body_force(c)) total += v;
      pressure_impulse_[c] -= total * cell * config_.dt_fluid;
    }
  }
  const auto t3 = clock::now();
  timing_.coupling += seconds(t2, t3);

  flow_->step();
  flow_->update_physical_fields();
  const double energy = flow_->energy();
  const auto t4 = clock::now();
  timing_.flow += seconds(t3, t4);
  ++fluid_step_;
  if (!std::isfinite(energy)) {
    std::ostringstream m;
    m << "the flow field is not finite at t = " << time() << " (fluid step " << fluid_step_
      << "; reduce --dt-fluid or check the particle back-reaction)";
    throw DnsDemFailure(m.str());
  }
  sample_statistics();
  if (fluid_step_ % config_.fluid_steps(config_.output_interval) == 0) sample_output_rows();
  timing_.statistics += seconds(t4, clock::now());
}

void DnsDemRun::sample_statistics() {
  const double t = time();
  const bool in_pdf = t > config_.pdf_window.begin && t <= config_.pdf_window.end + 0.5 * config_.dt_fluid;
  const bool in_size = t > config_.size_window.begin && t <= config_.size_window.end + 0.5 * config_.dt_fluid;
  if (!in_pdf && !in_size) return;
  const auto distribution = dem_->agglomerates().size_distribution();
  if (in_pdf) {
    const auto it = distribution.find(1);
    const double singlets = it == distribution.end() ? 0.0 : static_cast<double>(it->second);
    stats_.singlet_sum += singlets;
    stats_.singlet_square_sum += singlets * singlets;
    ++stats_.singlet_samples;
  }
  if (in_size) {
    for (const auto& [a, n] : distribution) stats_.size_sum[a] += static_cast<double>(n);
    ++stats_.size_samples;
  }
}

void DnsDemRun::sample_output_rows() {
  const double t = time();
  const EventCounters& n = dem_->events().counters();
  stats_.counts.push_back({t, static_cast<double>(n.collisions), static_cast<double>(n.sticking),
                           static_cast<double>(n.rebounds), static_cast<double>(n.breakages),
                           static_cast<double>(n.collision_breakages), static_cast<double>(n.shear_breakages)});
  for (const auto& [a, count] : dem_->agglomerates().size_distribution()) {
    if (count > 0) stats_.agglomerates.push_back({t, static_cast<double>(a), static_cast<double>(count)});
  }
  const flow::FlowStatistics f = flow::compute_statistics(*flow_, false);
  stats_.flow.push_back({t, f.energy, f.dissipation, f.u_rms, f.re_lambda, f.kolmogorov_length, f.kolmogorov_time,
                         f.eddy_turnover_time, f.kmax_eta});
}

DnsDemRun::Outcome DnsDemRun::run(const Hooks& hooks) {
  const std::int64_t checkpoint_every = config_.fluid_steps(config_.checkpoint_interval);
  while (!finished()) {
    step();
    if (hooks.on_progress) hooks.on_progress(*this);
    if (hooks.on_snapshot && config_.snapshot_interval > 0.0 &&
        fluid_step_ % config_.fluid_steps(config_.snapshot_interval) == 0) {
      const auto a = std::chrono::steady_clock::now();
      hooks.on_snapshot(*this);
      timing_.output += std::chrono::duration<double>(std::chrono::steady_clock::now() - a).count();
    }
    const bool stop = hooks.stop && hooks.stop();
    if ((fluid_step_ % checkpoint_every == 0 || stop || finished()) && hooks.on_checkpoint) {
      const auto a = std::chrono::steady_clock::now();
      hooks.on_checkpoint(*this);
      timing_.output += std::chrono::duration<double>(std::chrono::steady_clock::now() - a).count();
    }
    if (stop && !finished()) return Outcome::stopped;
  }
  return Outcome::completed;
}

// ---------------------------------------------------------------------------------------------
// outputs

namespace {
std::string outcome_text(ContactOutcome o) {
  switch (o) {
    case ContactOutcome::sticking: return "stick";
    case ContactOutcome::rebound: return "rebound";
    case ContactOutcome::pending: return "pending";
  }
  return "pending";
}
}  // namespace

void DnsDemRun::write_events_csv(std::ostream& out) const {
  out << std::setprecision(10);
  out << "t,id_i,id_j,size_i,size_j,v_n,outcome,contact_duration,Q\n";
  const double now = dem_->time();
  for (const CollisionEvent& c : dem_->events().collisions()) {
    double duration = -1.0;
    if (c.outcome == ContactOutcome::rebound) duration = c.contact_duration;
    if (c.outcome == ContactOutcome::sticking) duration = nan_to(c.contact_duration, now - c.time);
    out << c.time << ',' << c.particle_i << ',' << c.particle_j << ',' << c.size_i << ',' << c.size_j << ','
        << c.impact_normal_velocity << ',' << outcome_text(c.outcome) << ',' << duration << ',' << c.q << '\n';
  }
}

void DnsDemRun::write_breakages_csv(std::ostream& out) const {
  out << std::setprecision(10);
  out << "t,id_i,id_j,size_target,size_before,size_fragment_1,size_fragment_2,mechanism,v_n_trigger,size_hitter,bond_age,Q\n";
  const auto& collisions = dem_->events().collisions();
  const auto& breakages = dem_->events().breakages();
  for (std::size_t k = 0; k < breakages.size(); ++k) {
    const BreakageEvent& b = breakages[k];
    const std::int64_t trigger = k < stats_.breakage_trigger.size() ? stats_.breakage_trigger[k] : -1;
    double v = -1.0;
    const std::int64_t hitter = k < stats_.breakage_hitter_size.size() ? stats_.breakage_hitter_size[k] : -1;
    if (trigger >= 0) v = collisions[static_cast<std::size_t>(trigger)].impact_normal_velocity;
    out << b.time << ',' << b.particle_i << ',' << b.particle_j << ',' << target_size(k) << ',' << b.size_before << ','
        << b.fragment_i << ','
        << b.fragment_j << ',' << to_string(b.mechanism) << ',' << v << ',' << hitter << ','
        << b.time - b.bond_formed_at << ',' << b.q << '\n';
  }
}

void DnsDemRun::write_counts_csv(std::ostream& out) const {
  out << std::setprecision(10);
  out << "t,N_C,N_S,N_R,N_B,N_B_collision,N_B_shear\n";
  for (const auto& r : stats_.counts) {
    out << r[0];
    for (int c = 1; c < 7; ++c) out << ',' << static_cast<std::uint64_t>(r[c]);
    out << '\n';
  }
}

std::uint32_t DnsDemRun::target_size(std::size_t k) const {
  const std::int64_t a = k < stats_.breakage_target_size.size() ? stats_.breakage_target_size[k] : -1;
  return a > 0 ? static_cast<std::uint32_t>(a) : dem_->events().breakages()[k].size_before;
}

bool DnsDemRun::is_singlet_doublet_breakage(std::size_t k) const {
  const std::int64_t trigger = stats_.breakage_trigger[k];
  if (trigger < 0) return false;
  const BreakageEvent& b = dem_->events().breakages()[k];
  const CollisionEvent& c = dem_->events().collisions()[static_cast<std::size_t>(trigger)];
  // A doublet hit by a singlet, and the doublet's own bond broke (not the new contact).
  return target_size(k) == 2 && stats_.breakage_hitter_size[k] == 1 && b.bond_formed_at < c.time;
}

DnsDemRun::PdfBins DnsDemRun::pdf_bins() const {
  double vmax = config_.pdf_max_velocity;
  if (vmax <= 0.0) {
    for (const CollisionEvent& c : dem_->events().collisions()) {
      if (config_.pdf_window.contains(c.time)) vmax = std::max(vmax, c.impact_normal_velocity);
    }
  }
  if (!(vmax > 0.0)) return {};
  return {vmax * (1.0 + 1e-9) / config_.pdf_bins, config_.pdf_bins};
}

namespace {
void write_histogram(std::ostream& out, const std::string& name, const std::vector<double>& values, double width,
                     int bins) {
  std::vector<std::uint64_t> count(static_cast<std::size_t>(bins), 0);
  std::uint64_t total = 0;
  for (double v : values) {
    const long b = static_cast<long>(std::floor(v / width));
    if (b >= 0 && b < bins) {
      ++count[static_cast<std::size_t>(b)];
      ++total;
    }
  }
  for (int b = 0; b < bins; ++b) {
    const double pdf = total > 0 ? static_cast<double>(count[b]) / (static_cast<double>(total) * width) : 0.0;
    out << name << ',' << b * width << ',' << (b + 1) * width << ',' << count[b] << ',' << pdf << '\n';
  }
}
}  // namespace

void DnsDemRun::write_pdf_collision_csv(std::ostream& out) const {
  out << std::setprecision(10);
  out << "class,v_lo,v_hi,count,pdf\n";
  const PdfBins bins = pdf_bins();
  if (bins.bins == 0) return;
  std::vector<double> all, ss, sd;
  for (const CollisionEvent& c : dem_->events().collisions()) {
    if (!config_.pdf_window.contains(c.time)) continue;
    all.push_back(c.impact_normal_velocity);
    if (c.size_i == 1 && c.size_j == 1) ss.push_back(c.impact_normal_velocity);
    if (std::min(c.size_i, c.size_j) == 1 && std::max(c.size_i, c.size_j) == 2) sd.push_back(c.impact_normal_velocity);
  }
  write_histogram(out, "all", all, bins.width, bins.bins);
  write_histogram(out, "singlet-singlet", ss, bins.width, bins.bins);
  write_histogram(out, "singlet-doublet", sd, bins.width, bins.bins);
}

void DnsDemRun::write_pdf_breakage_csv(std::ostream& out) const {
  out << std::setprecision(10);
  out << "class,v_lo,v_hi,count,pdf\n";
  const PdfBins bins = pdf_bins();
  if (bins.bins == 0) return;
  std::vector<double> sd, all;
  const auto& breakages = dem_->events().breakages();
  for (std::size_t k = 0; k < breakages.size(); ++k) {
    if (!config_.pdf_window.contains(breakages[k].time) || stats_.breakage_trigger[k] < 0) continue;
    const double v = dem_->events().collisions()[static_cast<std::size_t>(stats_.breakage_trigger[k])].impact_normal_velocity;
    all.push_back(v);
    if (is_singlet_doublet_breakage(k)) sd.push_back(v);
  }
  write_histogram(out, "singlet-doublet", sd, bins.width, bins.bins);
  write_histogram(out, "all", all, bins.width, bins.bins);
}

void DnsDemRun::write_agglomerates_csv(std::ostream& out) const {
  out << std::setprecision(10);
  out << "t,A,N\n";
  for (const auto& r : stats_.agglomerates)
    out << r[0] << ',' << static_cast<std::uint64_t>(r[1]) << ',' << static_cast<std::uint64_t>(r[2]) << '\n';
}

void DnsDemRun::write_breakage_by_size_csv(std::ostream& out) const {
  out << std::setprecision(10);
  out << "A,N_mean,N_breakages,N_breakages_collision,f_br\n";
  const double covered = std::min(time(), config_.size_window.end) - config_.size_window.begin;
  if (!(covered > 0.0) || stats_.size_samples == 0) return;
  std::map<std::uint32_t, std::pair<std::uint64_t, std::uint64_t>> broken;
  const auto& breakages = dem_->events().breakages();
  for (std::size_t k = 0; k < breakages.size(); ++k) {
    const BreakageEvent& b = breakages[k];
    if (!config_.size_window.contains(b.time)) continue;
    auto& e = broken[target_size(k)];  // the agglomerate that broke, as the census counts it
    ++e.first;
    if (b.mechanism == BreakageMechanism::collision) ++e.second;
  }
  for (const auto& [a, sum] : stats_.size_sum) {
    const double mean = sum / static_cast<double>(stats_.size_samples);
    if (!(mean > 0.0)) continue;
    const auto it = broken.find(a);
    const std::uint64_t nb = it == broken.end() ? 0 : it->second.first;
    const std::uint64_t nbc = it == broken.end() ? 0 : it->second.second;
    out << a << ',' << mean << ',' << nb << ',' << nbc << ',' << static_cast<double>(nb) / (mean * covered) << '\n';
  }
}

void DnsDemRun::write_flow_stats_csv(std::ostream& out) const {
  out << std::setprecision(10);
  out << "t,E,epsilon,u_rms,Re_lambda,eta,tau_k,T_e,kmax_eta\n";
  for (const auto& r : stats_.flow) {
    out << r[0];
    for (int c = 1; c < 9; ++c) out << ',' << r[c];
    out << '\n';
  }
}

nlohmann::json DnsDemRun::summary() const {
  using nlohmann::json;
  const double volume = std::pow(flow::SpectralGrid::length(), 3);
  const auto& contact = dem_->parameters().contact;
  json j;
  j["particles"] = {{"count", dem_->size()},
                    {"radius", config_.radius},
                    {"density", config_.density},
                    {"surface_energy", config_.surface_energy},
                    {"young_modulus", contact.young_modulus},
                    {"poisson_ratio", contact.poisson_ratio},
                    {"restitution", contact.restitution},
                    {"friction_coefficient", contact.friction_coefficient},
                    {"critical_rolling_angle", contact.critical_rolling_angle},
                    {"lubrication", contact.lubrication},
                    {"fluid_forces", config_.fluid_forces},
                    {"volume_fraction", static_cast<double>(dem_->size()) * sphere_volume(config_.radius) / volume}};
  j["flow"] = {{"grid", config_.grid},
               {"viscosity", config_.viscosity},
               {"box_length", flow::SpectralGrid::length()},
               {"dealiasing", config_.dealiasing},
               {"forcing", config_.forcing},
               {"two_way", config_.two_way},
               {"interpolation_points", config_.interpolation},
               {"fluid_sampling", config_.fluid_sampling}};
  j["time_steps"] = {{"fluid", config_.dt_fluid},
                     {"particle", config_.dt_particle},
                     {"collision", config_.dt_collision},
                     {"bonded", config_.dt_bonded},
                     {"bond_settle_time", config_.bond_settle_time},
                     {"rigid_load_fraction", config_.rigid_load_fraction},
                     {"tau_C", config_.tau_c}};
  j["windows"] = {{"pdf", {config_.pdf_window.begin, config_.pdf_window.end}},
                  {"size", {config_.size_window.begin, config_.size_window.end}}};

  // Flow statistics: means over the sampled rows (every output interval, t = 0 included).
  std::array<double, 9> mean{};
  for (const auto& r : stats_.flow)
    for (int c = 1; c < 9; ++c) mean[c] += r[c];
  const double rows = static_cast<double>(std::max<std::size_t>(1, stats_.flow.size()));
  for (double& m : mean) m /= rows;
  j["flow_statistics"] = {{"E", mean[1]},   {"epsilon", mean[2]}, {"u_rms", mean[3]},
                          {"Re_lambda", mean[4]}, {"eta", mean[5]}, {"tau_k", mean[6]},
                          {"T_e", mean[7]}, {"kmax_eta", mean[8]}, {"samples", stats_.flow.size()}};
  const double epsilon = mean[2];
  const double u_rms = mean[3];
  const double tau_k = std::sqrt(config_.viscosity / epsilon);
  const model::FlowConditions measured{config_.viscosity, epsilon, u_rms};
  const model::ParticleProperties particle{config_.radius, config_.density, config_.surface_energy};

  double vn2 = 0.0;
  std::uint64_t singlet_singlet = 0;
  const auto& collisions = dem_->events().collisions();
  for (const CollisionEvent& c : collisions) {
    vn2 += c.impact_normal_velocity * c.impact_normal_velocity;
    if (c.size_i == 1 && c.size_j == 1 && config_.pdf_window.contains(c.time)) ++singlet_singlet;
  }
  json derived;
  derived["stokes"] = model::stokes_number(particle, measured);
  derived["adhesion"] = model::adhesion_number(particle, measured);
  derived["stokes_nominal"] = std::isnan(config_.stokes) ? json(nullptr) : json(config_.stokes);
  derived["adhesion_nominal"] = std::isnan(config_.adhesion) ? json(nullptr) : json(config_.adhesion);
  if (!collisions.empty()) {
    const double vbar = std::sqrt(vn2 / static_cast<double>(collisions.size()));
    derived["mean_impact_velocity"] = vbar;
    derived["impact_adhesion"] = model::impact_adhesion_number(particle, vbar);
  } else {
    derived["mean_impact_velocity"] = nullptr;
    derived["impact_adhesion"] = nullptr;
  }
  derived["kolmogorov_time"] = tau_k;
  derived["shear_rate"] = 1.0 / tau_k;
  derived["u_rms"] = u_rms;
  derived["dissipation"] = epsilon;
  const double d = 2.0 * config_.radius;
  const double gamma0 = std::sqrt(8.0 * M_PI * epsilon / (15.0 * config_.viscosity)) * d * d * d;
  derived["gamma0_11"] = gamma0;
  const double covered = std::min(time(), config_.pdf_window.end) - config_.pdf_window.begin;
  if (covered > 0.0 && stats_.singlet_samples > 0 && stats_.singlet_square_sum > 0.0) {
    // Collisions of identical particles per unit volume and time = (1/2) Gamma(1,1) n(1)^2, so
    // Gamma(1,1) = 2 Ndot_C(1,1) / (<n(1)^2> V), with <n(1)^2> the time mean over the window.
    const double mean_square_density = stats_.singlet_square_sum / static_cast<double>(stats_.singlet_samples) /
                                       (volume * volume);
    const double rate = static_cast<double>(singlet_singlet) / covered;
    const double gamma11 = 2.0 * rate / (mean_square_density * volume);
    derived["gamma11_measured"] = gamma11;
    derived["gamma11_over_gamma0"] = gamma11 / gamma0;
    derived["singlet_density_mean_pdf_window"] = stats_.singlet_sum / static_cast<double>(stats_.singlet_samples) / volume;
    derived["singlet_singlet_collisions_pdf_window"] = singlet_singlet;
    derived["pdf_window_covered"] = covered;
  } else {
    derived["gamma11_measured"] = nullptr;
    derived["gamma11_over_gamma0"] = nullptr;
    derived["singlet_density_mean_pdf_window"] = nullptr;
    derived["singlet_singlet_collisions_pdf_window"] = singlet_singlet;
    derived["pdf_window_covered"] = std::max(0.0, covered);
  }
  derived["gamma11_convention"] =
      "collisions of identical particles per volume and time = Gamma(1,1) n(1)^2 / 2; "
      "Gamma(1,1) = 2 Ndot_C(1,1) / (<n(1)^2> V) over the pdf window";
  derived["volume"] = volume;
  derived["q_normalisation"] = "A = tau_k(t) grad u, tau_k(t) = (nu/epsilon(t))^(1/2) of the flow at the event's fluid step";
  j["derived"] = derived;

  const EventCounters& n = dem_->events().counters();
  j["totals"] = {{"N_C", n.collisions},
                 {"N_S", n.sticking},
                 {"N_R", n.rebounds},
                 {"N_B", n.breakages},
                 {"N_B_collision", n.collision_breakages},
                 {"N_B_shear", n.shear_breakages},
                 {"pending", dem_->events().undecided()},
                 {"internal_contacts", n.internal_contacts},
                 {"bond_ruptures", n.bond_ruptures},
                 {"bonds_now", dem_->contact_count()}};
  j["consistency"] = dem_->events().check_consistency();
  j["timing_seconds"] = {{"flow", timing_.flow},
                         {"particles", timing_.particles},
                         {"particle_transport", timing_.transport},
                         {"contacts", timing_.particles - timing_.transport},
                         {"coupling", timing_.coupling},
                         {"statistics", timing_.statistics},
                         {"output", timing_.output}};
  if (time() > 0.0) {
    const double total = timing_.flow + timing_.particles + timing_.coupling + timing_.statistics + timing_.output;
    j["timing_seconds_per_unit_time"] = {{"flow", timing_.flow / time()},
                                         {"particle_transport", timing_.transport / time()},
                                         {"contacts", (timing_.particles - timing_.transport) / time()},
                                         {"coupling", timing_.coupling / time()},
                                         {"statistics", timing_.statistics / time()},
                                         {"output", timing_.output / time()},
                                         {"total", total / time()}};
  }
  j["completed"] = finished();
  j["t"] = time();
  j["t_end"] = config_.t_end;
  return j;
}

}  // namespace agglo::dem
