// `agglo dnsdem` — the coupled DNS-DEM calibration run (DESIGN.md §5-6, issue 5).
//   agglo dnsdem --config FILE --out DIR [--t-end T]     a new run
//   agglo dnsdem --restart DIR [--t-end T] [--threads N] [--dt-bonded DT] [--bond-settle-time T]
//                [--rigid-load-fraction F]     continue DIR from its latest checkpoint
// Writes the run folder of the pinned format (run.json, events.csv, breakages.csv, counts.csv,
// pdf_collision.csv, pdf_breakage.csv, agglomerates.csv, breakage_by_size.csv, flow_stats.csv,
// checkpoint/, log.txt). Every file is rewritten complete at every checkpoint and at the end.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <functional>
#include <iomanip>
#include <iostream>
#include <set>
#include <sstream>

#include "dem/dnsdem.hpp"
#include "dem/particle_snapshot.hpp"
#include "flow/field_io.hpp"
#include "dem/particles.hpp"
#include "model/csv.hpp"
#include "model/run_folder_format.hpp"
#include "tools/cli.hpp"
#include "tools/command_registry.hpp"
#include "tools/interrupt.hpp"
#include "tools/output.hpp"

namespace agglo::tools {
namespace {

using dem::DnsDemConfig;
using dem::DnsDemRun;

dem::TimeWindow parse_window(const CommandLine& cl, const std::string& option) {
  const std::string text = get<std::string>(cl, option);
  const auto colon = text.find(':');
  dem::TimeWindow w;
  const auto begin = colon == std::string::npos ? std::nullopt : model::parse_number(text.substr(0, colon));
  const auto end = colon == std::string::npos ? std::nullopt : model::parse_number(text.substr(colon + 1));
  if (!begin || !end) reject(option, text, "must be T0:T1 (two finite times separated by a colon)");
  w.begin = *begin;
  w.end = *end;
  if (!(w.begin >= 0.0 && w.end > w.begin)) reject(option, text, "must be T0:T1 with 0 <= T0 < T1");
  return w;
}

bool on_off(const CommandLine& cl, const std::string& option) {
  return require_one_of(cl, option, {"on", "off"}) == "on";
}

bool given(const CommandLine& cl, const std::string& option) {
  return cl.values.count(option) > 0 && !cl.values[option].defaulted();
}

std::vector<std::string> split_list(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    const auto b = item.find_first_not_of(" \t");
    const auto e = item.find_last_not_of(" \t");
    if (b != std::string::npos) out.push_back(item.substr(b, e - b + 1));
  }
  return out;
}

std::string join(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : ",") + x;
  return s;
}

po::options_description make_options() {
  const DnsDemConfig d;
  po::options_description run("Run");
  run.add_options()
      ("out", po::value<std::string>(), "output folder of a new run")
      ("restart", po::value<std::string>(), "continue the run in this folder from its latest checkpoint")
      ("t-end", po::value<double>()->default_value(d.t_end), "simulated end time (T0 = 1e-4 s)")
      ("output-interval", po::value<double>()->default_value(d.output_interval),
       "interval of the counts/agglomerates/flow_stats rows (multiple of --dt-fluid)")
      ("checkpoint-interval", po::value<double>()->default_value(d.checkpoint_interval),
       "interval of checkpoints and file rewrites (multiple of --dt-fluid)")
      ("keep-checkpoints", po::value<int>()->default_value(d.keep_checkpoints), "checkpoint files kept")
      ("snapshot-interval", po::value<double>()->default_value(d.snapshot_interval),
       "interval of the ParaView snapshots in OUT/snapshots: particles, agglomerates and bonds, and the "
       "flow (HDF5 + XDMF; series.xdmf opens them all as one time series); multiple of --dt-fluid, 0: none")
      ("pdf-window", po::value<std::string>()->default_value("15:25"), "T0:T1 of the v_n PDFs and Gamma(1,1)")
      ("size-window", po::value<std::string>()->default_value("30:40"), "T0:T1 of N_mean(A) and f_br(A)")
      ("pdf-bins", po::value<int>()->default_value(d.pdf_bins), "number of v_n bins")
      ("pdf-max-velocity", po::value<double>()->default_value(0.0),
       "upper edge of the v_n bins (U0 = 10 m/s); 0: the largest v_n in the window")
      ("threads", po::value<int>()->default_value(d.threads), "threads (FFTW and DEM force loops)")
      ("progress-interval", po::value<double>()->default_value(10.0), "seconds of wall time between progress lines")
      ("quiet", po::bool_switch(), "no progress lines on stdout (the log file still gets them)");
  add_overwrite_option(run);
  po::options_description flow("Flow (DNS)");
  flow.add_options()
      ("flow-field", po::value<std::string>()->default_value(""),
       "flow-state file written by `agglo flow` to start from (grid, viscosity and forcing are taken from it); "
       "empty: spin up a random field")
      ("grid", po::value<int>()->default_value(d.grid), "grid points per direction N")
      ("viscosity", po::value<double>()->default_value(d.viscosity), "kinematic viscosity nu (L0 U0 = 1e-2 m^2/s)")
      ("dealiasing", po::value<std::string>()->default_value(d.dealiasing), "cubic|spherical 2/3 rule")
      ("forcing", po::value<std::string>()->default_value("auto"),
       "auto|none|constant-power|constant-energy (auto: the field file's, else constant-energy)")
      ("forcing-band", po::value<double>()->default_value(d.forcing_band), "forced band 0 < |k| <= k_f (1/L0)")
      ("forcing-power", po::value<double>()->default_value(d.forcing_power), "P0 of constant-power (U0^3/L0)")
      ("target-energy", po::value<double>()->default_value(d.target_energy), "E* of constant-energy (U0^2)")
      ("forcing-relaxation", po::value<double>()->default_value(d.forcing_relaxation), "tau_r of constant-energy (T0)")
      ("spin-up", po::value<double>()->default_value(d.spin_up), "spin-up time of a random start before seeding (T0)")
      ("initial-energy", po::value<double>()->default_value(d.initial_energy), "E0 of the random start (U0^2)")
      ("peak-wavenumber", po::value<double>()->default_value(d.peak_wavenumber), "k_p of the random start (1/L0)")
      ("flow-seed", po::value<unsigned long long>()->default_value(d.flow_seed), "seed of the random start");
  po::options_description particles("Particles");
  particles.add_options()
      ("particles", po::value<unsigned long long>()->default_value(d.particles), "number of primary particles N")
      ("radius", po::value<double>()->default_value(d.radius), "radius r_p (L0 = 1 mm)")
      ("density", po::value<double>()->default_value(d.density), "density rho_p (1 kg/m^3); or --stokes")
      ("surface-energy", po::value<double>()->default_value(d.surface_energy),
       "surface energy gamma (0.1 J/m^2); or --adhesion")
      ("stokes", po::value<double>(), "St = tau_p/tau_k: sets --density at --radius (reference flow)")
      ("adhesion", po::value<double>(), "Ad = gamma/(rho_p u'^2 r_p): sets --surface-energy (reference flow)")
      ("reference-dissipation", po::value<double>()->default_value(d.reference_dissipation),
       "epsilon used to turn St into rho_p (paper Table 1)")
      ("reference-u-rms", po::value<double>()->default_value(d.reference_u_rms),
       "u' used to turn Ad into gamma (paper Table 1)")
      ("initial-velocity", po::value<std::string>()->default_value(d.initial_velocity),
       "fluid (v = u(x), Omega = omega/2) | rest")
      ("seed", po::value<unsigned long long>()->default_value(d.seed), "seed of the particle positions");
  po::options_description contact("Contact (dem/contact.hpp defaults)");
  contact.add_options()
      ("young", po::value<double>()->default_value(d.young), "Young's modulus E (100 Pa)")
      ("poisson", po::value<double>()->default_value(d.poisson), "Poisson ratio")
      ("restitution", po::value<double>()->default_value(d.restitution), "restitution e0 of a non-adhesive impact")
      ("friction", po::value<double>()->default_value(d.friction), "sliding friction coefficient mu_S")
      ("rolling-angle", po::value<double>()->default_value(d.rolling_angle), "critical rolling angle theta_crit (rad)")
      ("lubrication", po::value<std::string>()->default_value("on"), "on|off squeeze-film force eq:lubrication")
      ("fluid-forces", po::value<std::string>()->default_value(join(d.fluid_forces)),
       "comma list of fluid force laws (dem/fluid_force.hpp)")
      ("volume-fraction-sampling", po::value<double>()->default_value(d.volume_fraction_sampling),
       "sampling radius / r_p of the local volume fraction (eq:di)");
  po::options_description steps("Time steps");
  steps.add_options()
      ("dt-fluid", po::value<double>()->default_value(d.dt_fluid), "fluid time step dt_F (T0)")
      ("dt-particle", po::value<double>()->default_value(d.dt_particle), "particle time step dt_P (T0)")
      ("dt-collision", po::value<double>()->default_value(d.dt_collision), "collision time step dt_C (T0)")
      ("dt-bonded", po::value<double>()->default_value(d.dt_bonded),
       "time step dt_B of settled agglomerates (T0): a multiple of dt_C dividing dt_P, resolving the bonded "
       "vibration with >= 30 steps per period; 0 = dt_C everywhere (the paper's scheme)")
      ("bond-settle-time", po::value<double>()->default_value(d.bond_settle_time),
       "age (T0) after which a contact counts as settled for --dt-bonded and --rigid-load-fraction")
      ("rigid-load-fraction", po::value<double>()->default_value(d.rigid_load_fraction),
       "settled agglomerates whose quasi-static bond loads stay below this fraction of every bond limit move "
       "as rigid bodies over dt_P (0 = off; in [0, 1))")
      ("tau-c", po::value<double>()->default_value(d.tau_c), "critical contact time tau_C: rebound below (T0)")
      ("collision-window", po::value<double>()->default_value(d.collision_window),
       "a hit this recent makes a breakage collision-induced (T0)")
      ("max-impact-speed", po::value<double>()->default_value(d.max_impact_speed),
       "impact speed dt_C must resolve (start-up check, U0)")
      ("steps-per-contact", po::value<double>()->default_value(d.steps_per_contact), "dt_C steps per contact required")
      ("max-overlap", po::value<double>()->default_value(d.max_overlap),
       "a contact overlap above this fraction of r_p stops the run (blown-up contact)");
  po::options_description coupling("Coupling");
  coupling.add_options()
      ("two-way", po::value<std::string>()->default_value("on"), "on|off particle back-reaction (delta_twoway)")
      ("interpolation", po::value<int>()->default_value(d.interpolation), "Lagrange points per direction: 4|6")
      ("fluid-sampling", po::value<std::string>()->default_value(d.fluid_sampling),
       "flow seen by the particles between fluid steps: linearised (interpolate u, omega and their slopes "
       "once per fluid step, carry them along the path) | every-step (interpolate at every particle step)");
  po::options_description all;
  all.add(run).add(flow).add(particles).add(contact).add(steps).add(coupling);
  return all;
}

// Snapshot of the current state into FOLDER: particles_<step>.{h5,xdmf} (dem/particle_snapshot.hpp),
// flow_<step>.{h5,xdmf} (flow/field_io.hpp) and series.xdmf over every snapshot in the folder (so
// a restarted run's series continues the earlier one).
void write_snapshots(const std::filesystem::path& folder, DnsDemRun& run) {
  std::filesystem::create_directories(folder);
  const std::string step = std::to_string(run.fluid_step());
  dem::write_particle_snapshot(folder / ("particles_" + step), run.dem());
  flow::write_snapshot(folder / ("flow_" + step), run.flow());
  std::vector<std::pair<std::int64_t, dem::SnapshotSeriesEntry>> entries;
  for (const auto& e : std::filesystem::directory_iterator(folder)) {
    const std::string name = e.path().filename().string();
    if (name.rfind("particles_", 0) != 0 || e.path().extension() != ".xdmf") continue;
    const std::string digits = name.substr(10, name.size() - 10 - 5);
    if (digits.empty() || digits.find_first_not_of("0123456789") != std::string::npos) continue;
    const std::int64_t k = std::stoll(digits);
    dem::SnapshotSeriesEntry s;
    s.time = static_cast<double>(k) * run.config().dt_fluid;
    s.particles = name;
    if (std::filesystem::exists(folder / ("flow_" + digits + ".xdmf"))) s.flow = "flow_" + digits + ".xdmf";
    entries.emplace_back(k, s);
  }
  std::sort(entries.begin(), entries.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<dem::SnapshotSeriesEntry> series;
  for (const auto& [k, s] : entries) series.push_back(s);
  dem::write_snapshot_series(folder / "series.xdmf", series);
}

// Settings whose derived quantities would leave the double or integer range, refused with the
// options the user typed (the remaining checks are DnsDemConfig::validate and the start-up checks).
void check_ranges(const DnsDemConfig& c) {
  // Times as step counts (DnsDemConfig::fluid_steps rounds them to 64-bit integers).
  if (c.dt_fluid > 0.0) {
    for (const auto& [option, time] : {std::pair{"t-end", c.t_end}, {"spin-up", c.spin_up},
                                       {"output-interval", c.output_interval},
                                       {"checkpoint-interval", c.checkpoint_interval},
                                       {"snapshot-interval", c.snapshot_interval}})
      if (time > 0.0) steps_in(option, time, "dt-fluid", c.dt_fluid);
  }
  if (c.dt_collision > 0.0) {
    if (c.t_end > 0.0) steps_in("t-end", c.t_end, "dt-collision", c.dt_collision);
    if (c.dt_fluid > 0.0) steps_in("dt-fluid", c.dt_fluid, "dt-collision", c.dt_collision);
  }
  // St and Ad become rho_p and gamma through the reference flow (model/units.hpp).
  for (const auto& [option, value] : {std::pair{"radius", c.radius}, {"viscosity", c.viscosity},
                                      {"reference-dissipation", c.reference_dissipation},
                                      {"reference-u-rms", c.reference_u_rms}})
    if (!(value > 0.0)) reject(option, value, "must be a finite number > 0");
  if (!std::isnan(c.stokes) && !(c.stokes > 0.0)) reject("stokes", c.stokes, "must be a finite number > 0");
  if (!std::isnan(c.adhesion) && !(c.adhesion >= 0.0)) reject("adhesion", c.adhesion, "must be a finite number >= 0");
  DnsDemConfig resolved = c;
  resolved.resolve();
  std::ostringstream inputs;
  inputs << "--radius " << c.radius << ", --viscosity " << c.viscosity << " and --reference-dissipation "
         << c.reference_dissipation;
  if (!std::isnan(c.stokes) && !(std::isfinite(resolved.density) && resolved.density > 0.0)) {
    std::ostringstream m;
    m << "--stokes " << c.stokes << " with " << inputs.str() << " gives a particle density rho_p = " << resolved.density
      << " (9 nu St tau_k / (2 r_p^2)), which must be finite and > 0";
    throw UsageError(m.str());
  }
  if (!std::isnan(c.adhesion) && !std::isfinite(resolved.surface_energy)) {
    std::ostringstream m;
    m << "--adhesion " << c.adhesion << " with --reference-u-rms " << c.reference_u_rms << ", --radius " << c.radius
      << " and the particle density " << resolved.density << " gives a surface energy gamma = " << resolved.surface_energy
      << " (Ad rho_p u'^2 r_p), which must be finite";
    throw UsageError(m.str());
  }
  // The contact time at --max-impact-speed must be a positive number for dt_C to resolve it.
  try {
    const dem::PairInteraction pair(dem::contact_parameters(resolved));
    const double mass = dem::sphere_mass(resolved.radius, resolved.density);
    const double largest_dt = pair.recommended_collision_time_step(resolved.radius, resolved.radius, mass, mass,
                                                                   resolved.max_impact_speed, resolved.steps_per_contact);
    if (!(largest_dt > 0.0) || !std::isfinite(largest_dt)) {
      std::ostringstream m;
      m << "--young " << c.young << " with --radius " << c.radius << ", particle density " << resolved.density
        << " and --max-impact-speed " << c.max_impact_speed << " gives a contact time of "
        << largest_dt * resolved.steps_per_contact << " that no --dt-collision resolves (the contact law leaves the "
        << "double range): use a Young's modulus of a real material";
      throw UsageError(m.str());
    }
  } catch (const std::invalid_argument&) {
    // bad contact parameters: validate() names them
  }
}

DnsDemConfig config_from(const CommandLine& cl) {
  DnsDemConfig c;
  c.t_end = get<double>(cl, "t-end");
  c.output_interval = get<double>(cl, "output-interval");
  c.checkpoint_interval = get<double>(cl, "checkpoint-interval");
  c.snapshot_interval = get<double>(cl, "snapshot-interval");
  c.keep_checkpoints = get<int>(cl, "keep-checkpoints");
  c.pdf_window = parse_window(cl, "pdf-window");
  c.size_window = parse_window(cl, "size-window");
  c.pdf_bins = get<int>(cl, "pdf-bins");
  c.pdf_max_velocity = get<double>(cl, "pdf-max-velocity");
  c.threads = get<int>(cl, "threads");
  c.flow_field = get<std::string>(cl, "flow-field");
  c.grid = get<int>(cl, "grid");
  c.viscosity = get<double>(cl, "viscosity");
  c.dealiasing = get<std::string>(cl, "dealiasing");
  c.forcing = get<std::string>(cl, "forcing");
  c.forcing_band = get<double>(cl, "forcing-band");
  c.forcing_power = get<double>(cl, "forcing-power");
  c.target_energy = get<double>(cl, "target-energy");
  c.forcing_relaxation = get<double>(cl, "forcing-relaxation");
  c.spin_up = get<double>(cl, "spin-up");
  c.initial_energy = get<double>(cl, "initial-energy");
  c.peak_wavenumber = get<double>(cl, "peak-wavenumber");
  c.flow_seed = get<unsigned long long>(cl, "flow-seed");
  c.particles = get<unsigned long long>(cl, "particles");
  c.radius = get<double>(cl, "radius");
  c.density = get<double>(cl, "density");
  c.surface_energy = get<double>(cl, "surface-energy");
  if (has(cl, "stokes")) {
    if (given(cl, "density")) throw UsageError("--stokes and --density both given: give one of them");
    c.stokes = get<double>(cl, "stokes");
  }
  if (has(cl, "adhesion")) {
    if (given(cl, "surface-energy")) throw UsageError("--adhesion and --surface-energy both given: give one of them");
    c.adhesion = get<double>(cl, "adhesion");
  }
  c.reference_dissipation = get<double>(cl, "reference-dissipation");
  c.reference_u_rms = get<double>(cl, "reference-u-rms");
  c.initial_velocity = get<std::string>(cl, "initial-velocity");
  c.seed = get<unsigned long long>(cl, "seed");
  c.young = get<double>(cl, "young");
  c.poisson = get<double>(cl, "poisson");
  c.restitution = get<double>(cl, "restitution");
  c.friction = get<double>(cl, "friction");
  c.rolling_angle = get<double>(cl, "rolling-angle");
  c.lubrication = on_off(cl, "lubrication");
  c.fluid_forces = split_list(get<std::string>(cl, "fluid-forces"));
  c.volume_fraction_sampling = get<double>(cl, "volume-fraction-sampling");
  c.dt_fluid = get<double>(cl, "dt-fluid");
  c.dt_particle = get<double>(cl, "dt-particle");
  c.dt_collision = get<double>(cl, "dt-collision");
  c.dt_bonded = get<double>(cl, "dt-bonded");
  c.bond_settle_time = get<double>(cl, "bond-settle-time");
  c.rigid_load_fraction = get<double>(cl, "rigid-load-fraction");
  c.tau_c = get<double>(cl, "tau-c");
  c.collision_window = get<double>(cl, "collision-window");
  c.max_impact_speed = get<double>(cl, "max-impact-speed");
  c.steps_per_contact = get<double>(cl, "steps-per-contact");
  c.max_overlap = get<double>(cl, "max-overlap");
  c.two_way = on_off(cl, "two-way");
  c.interpolation = get<int>(cl, "interpolation");
  c.fluid_sampling = get<std::string>(cl, "fluid-sampling");
  check_ranges(c);
  return c;
}

std::string clock_text(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "--:--:--";
  const long s = std::lround(seconds);
  std::ostringstream o;
  o << std::setfill('0') << std::setw(2) << s / 3600 << ':' << std::setw(2) << (s / 60) % 60 << ':' << std::setw(2)
    << s % 60;
  return o.str();
}

// The run folder (DESIGN.md §6): its files and the log.
class RunFolder {
 public:
  RunFolder(std::filesystem::path dir, bool quiet)
      : dir_(std::move(dir)), log_(dir_ / model::run_folder_format::log_txt, quiet ? nullptr : &std::cout) {}
  void log(const std::string& line, bool echo = true) { log_.line(line, echo); }
  // The files of the folder, each with the table it holds.
  using Writer = void (DnsDemRun::*)(std::ostream&) const;
  static const std::vector<std::pair<std::string, Writer>>& tables() {
    namespace format = model::run_folder_format;
    static const std::vector<std::pair<std::string, Writer>> t{
        {std::string(format::EventsCsv::file), &DnsDemRun::write_events_csv},
        {std::string(format::BreakagesCsv::file), &DnsDemRun::write_breakages_csv},
        {std::string(format::CountsCsv::file), &DnsDemRun::write_counts_csv},
        {std::string(format::PdfCollisionCsv::file), &DnsDemRun::write_pdf_collision_csv},
        {std::string(format::PdfBreakageCsv::file), &DnsDemRun::write_pdf_breakage_csv},
        {std::string(format::AgglomeratesCsv::file), &DnsDemRun::write_agglomerates_csv},
        {std::string(format::BreakageBySizeCsv::file), &DnsDemRun::write_breakage_by_size_csv},
        {std::string(format::FlowStatsCsv::file), &DnsDemRun::write_flow_stats_csv}};
    return t;
  }
  static std::vector<std::string> entries() {
    namespace format = model::run_folder_format;
    std::vector<std::string> e{std::string(format::run_json), std::string(format::log_txt),
                               std::string(format::checkpoint)};
    for (const auto& [name, writer] : tables()) e.push_back(name);
    return e;
  }
  void write_files(const DnsDemRun& run, const nlohmann::json& record, const nlohmann::json& extra = {}) {
    for (const auto& [name, writer] : tables())
      write_file_atomically(dir_ / name, [&](std::ostream& o) { (run.*writer)(o); });
    write_run_json(run, record, extra);
  }
  void write_run_json(const DnsDemRun& run, const nlohmann::json& record, const nlohmann::json& extra) {
    nlohmann::json j = record;
    const nlohmann::json summary = run.summary();
    for (const auto& [k, v] : summary.items()) j[k] = v;
    for (const auto& [k, v] : extra.items()) j[k] = v;
    write_json_atomically(dir_ / model::run_folder_format::run_json, j);
  }
  const std::filesystem::path& dir() const { return dir_; }

 private:
  std::filesystem::path dir_;
  RunLog log_;
};

// Runs `f`; a failure that is not a rejection (a failed write, a blown-up run) is recorded in the
// log, with `context()`, before it goes on to main().
template <class F>
auto logging_failures(RunFolder& folder, const std::function<std::string()>& context, F&& f) {
  try {
    return f();
  } catch (const UsageError&) {
    throw;
  } catch (const std::invalid_argument&) {
    throw;
  } catch (const std::exception& e) {
    folder.log(std::string("FAILED: ") + e.what() + context());
    throw;
  }
}

int run_dnsdem(const std::vector<std::string>& args) {
  const auto options = make_options();
  const auto parsed = parse_command_line(
      "dnsdem", "--config FILE --out DIR [--t-end T] | --restart DIR [--t-end T] [--threads N] [--dt-bonded DT] [--rigid-load-fraction F]", args, options);
  if (!parsed) return 0;
  const CommandLine& cl = *parsed;
  const bool quiet = get<bool>(cl, "quiet");
  const double progress_interval = require_positive(cl, "progress-interval");
  install_interrupt_handlers();

  std::unique_ptr<DnsDemRun> run;
  nlohmann::json record;
  std::unique_ptr<OutputFolder> output;
  std::unique_ptr<RunFolder> folder;
  if (has(cl, "restart")) {
    if (has(cl, "out")) throw UsageError("--restart and --out both given: a restart continues in its own folder");
    const std::filesystem::path dir = get<std::string>(cl, "restart");
    if (!std::filesystem::is_directory(dir)) reject("restart", dir.string(), "no such run folder");
    if (const auto kind = run_kind(dir); !kind.empty() && kind != "dnsdem")
      reject("restart", dir.string(), "holds an agglo " + kind + " run, not a dnsdem run");
    output = std::make_unique<OutputFolder>(dir.string(), OutputClaim{.command = "dnsdem", .continuing = true}, "restart");
    const auto checkpoint = DnsDemRun::restart_checkpoint(dir / "checkpoint", recorded_fingerprint(dir));
    record = nlohmann::json::parse(DnsDemRun::stored_record(checkpoint));
    std::set<std::string> may_change{"restart", "quiet", "progress-interval"};
    for (const auto& option : DnsDemConfig::restart_options()) may_change.insert(option);
    check_restart_options(cl, record["configuration"]["options"], may_change);
    folder = std::make_unique<RunFolder>(dir, quiet);
    std::optional<double> t_end;
    if (given(cl, "t-end")) t_end = require_positive(cl, "t-end");
    DnsDemRun::RestartChanges changes;
    changes.t_end = t_end;
    if (given(cl, "threads")) changes.threads = get<int>(cl, "threads");
    if (given(cl, "dt-bonded")) changes.dt_bonded = get<double>(cl, "dt-bonded");
    if (given(cl, "bond-settle-time")) changes.bond_settle_time = get<double>(cl, "bond-settle-time");
    if (given(cl, "rigid-load-fraction")) changes.rigid_load_fraction = get<double>(cl, "rigid-load-fraction");
    if (given(cl, "snapshot-interval")) changes.snapshot_interval = get<double>(cl, "snapshot-interval");
    run = logging_failures(*folder, [] { return std::string(); }, [&] {
      return DnsDemRun::restore(checkpoint, changes, [&](const std::string& s) { folder->log(s); });
    });
    if (t_end) steps_in("t-end", *t_end, "dt-fluid (of the run)", run->config().dt_fluid);
    record["restarts"].push_back({{"started_utc", utc_now()}, {"arguments", cl.arguments},
                                  {"checkpoint", checkpoint.filename().string()}});
  } else {
    if (!has(cl, "out")) throw UsageError("--out is required (or --restart DIR to continue a run)");
    DnsDemConfig config = config_from(cl);
    {  // the checks of the options themselves, before the folder is taken (start() repeats them)
      DnsDemConfig checked = config;
      checked.resolve();
      checked.validate();
    }
    const std::string out = get<std::string>(cl, "out");
    const OutputClaim claim{.command = "dnsdem",
                            .entries = RunFolder::entries(),
                            .overwrite = overwrite_given(cl),
                            .hint = "continue it with agglo dnsdem --restart " + out};
    output = std::make_unique<OutputFolder>(out, claim);
    folder = std::make_unique<RunFolder>(output->path(), quiet);
    folder->log("agglo dnsdem: new run in " + output->path().string());
    run = logging_failures(*folder, [] { return std::string(); }, [&] {
      return DnsDemRun::start(config, [&](const std::string& s) { folder->log(s); });
    });
    if (!config.flow_field.empty()) {
      if (given(cl, "grid") && run->config().grid != config.grid)
        reject("grid", config.grid, "differs from the grid of --flow-field (" + std::to_string(run->config().grid) + ")");
      if (given(cl, "viscosity") && run->config().viscosity != config.viscosity)
        reject("viscosity", config.viscosity, "differs from the viscosity of --flow-field");
    }
    record = run_record("dnsdem", cl, config.seed);
  }
  record["fingerprint"] = run->config().fingerprint();
  const std::filesystem::path checkpoints = folder->dir() / "checkpoint";

  using clock = std::chrono::steady_clock;
  const auto wall_start = clock::now();
  auto last_progress = wall_start;
  const double t_start = run->time();
  const std::uint64_t steps_start = run->dem().step();
  auto progress_line = [&](const DnsDemRun& r) {
    const double wall = std::chrono::duration<double>(clock::now() - wall_start).count();
    const double simulated = r.time() - t_start;
    const double rate = wall > 0 ? simulated / wall : 0.0;
    const auto& n = r.dem().events().counters();
    std::ostringstream m;
    m << std::fixed << std::setprecision(3) << "t = " << r.time() << " / " << r.config().t_end << " | N_C " << n.collisions
      << " N_S " << n.sticking << " N_R " << n.rebounds << " N_B " << n.breakages << " | bonds " << r.dem().contact_count()
      << " | " << std::setprecision(1) << (wall > 0 ? static_cast<double>(r.dem().step() - steps_start) / wall : 0.0)
      << " particle steps/s | ETA " << clock_text(rate > 0 ? (r.config().t_end - r.time()) / rate : NAN);
    return m.str();
  };

  DnsDemRun::Hooks hooks;
  hooks.stop = [] { return stop_requested(); };
  hooks.on_progress = [&](const DnsDemRun& r) {
    if (std::chrono::duration<double>(clock::now() - last_progress).count() < progress_interval) return;
    last_progress = clock::now();
    folder->log(progress_line(r));
  };
  std::filesystem::path last_checkpoint;
  hooks.on_checkpoint = [&](DnsDemRun& r) {
    last_checkpoint = r.write_checkpoint(checkpoints, record.dump());
    folder->write_files(r, record, {{"last_checkpoint", last_checkpoint.filename().string()}});
  };
  hooks.on_snapshot = [&](DnsDemRun& r) { write_snapshots(folder->dir() / "snapshots", r); };
  auto last_good = [&] {
    return "; the last good checkpoint is " + (last_checkpoint.empty() ? std::string("none") : last_checkpoint.string());
  };
  DnsDemRun::Outcome outcome;
  try {
    outcome = logging_failures(*folder, last_good, [&] {
      // The start itself is a checkpoint (and a snapshot), so that a failure in the first interval
      // still leaves one.
      if (!has(cl, "restart")) {
        hooks.on_checkpoint(*run);
        if (run->config().snapshot_interval > 0.0) hooks.on_snapshot(*run);
      }
      return run->run(hooks);
    });
  } catch (const dem::DnsDemFailure& e) {
    const std::string where = last_checkpoint.empty() ? std::string("none") : last_checkpoint.string();
    folder->write_run_json(*run, record, {{"error", e.what()}, {"last_checkpoint", where}, {"completed", false}});
    // A new run names the physical inputs it was given: an extreme one is the likely cause.
    const std::string inputs =
        has(cl, "restart") ? std::string()
                           : "; inputs given: " + given_values(cl, {"flow-field", "grid", "viscosity", "forcing",
                                                                    "forcing-band", "forcing-power", "target-energy",
                                                                    "forcing-relaxation", "initial-energy",
                                                                    "peak-wavenumber", "dt-fluid", "dt-particle",
                                                                    "dt-collision", "young", "radius", "density",
                                                                    "stokes", "surface-energy", "adhesion"});
    throw std::runtime_error(std::string(e.what()) + " (last good checkpoint: " + where + inputs + ")");
  }
  folder->log(progress_line(*run));
  const auto& t = run->timing();
  {
    std::ostringstream m;
    m << "wall seconds: flow " << t.flow << ", particles " << t.particles << " (transport " << t.transport
      << ", contacts " << t.particles - t.transport << "), coupling " << t.coupling << ", statistics "
      << t.statistics << ", output " << t.output;
    folder->log(m.str());
  }
  if (outcome == DnsDemRun::Outcome::stopped) {
    folder->log("interrupted at t = " + std::to_string(run->time()) + ": checkpoint " + last_checkpoint.string() +
                " written; continue with: agglo dnsdem --restart " + folder->dir().string());
    return 0;
  }
  const auto s = run->summary();
  std::ostringstream m;
  m << "completed t = " << run->time() << ": N_C " << s["totals"]["N_C"] << ", N_S " << s["totals"]["N_S"] << ", N_R "
    << s["totals"]["N_R"] << ", N_B " << s["totals"]["N_B"] << ", Ad_n " << s["derived"]["impact_adhesion"]
    << ", Gamma(1,1)/Gamma_0 " << s["derived"]["gamma11_over_gamma0"];
  folder->log(m.str());
  return 0;
}

}  // namespace

AGGLO_COMMAND(dnsdem, "coupled DNS-DEM run: events, impact-velocity PDFs, breakage rates", run_dnsdem);

}  // namespace agglo::tools
