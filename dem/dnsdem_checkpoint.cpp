// Checkpoint files of the DNS-DEM run (HDF5 C API). One file checkpoint_<fluid step>.h5 holds
// everything the next fluid step reads:
//   /flow        the flow state of flow/field_io.hpp (u^, AB2 history, forcing work, clock, wisdom)
//   /dnsdem      attributes format = "agglo-dnsdem-checkpoint", version, fluid_step, time,
//                kolmogorov_time; datasets config (JSON text of DnsDemConfig: seeds included),
//                record (run record JSON text), pressure_impulse [3]
//   /dem         time, step, impulse_duration, flags (attributes); position, velocity,
//                angular_velocity, contact_force, contact_torque, fluid_force, fluid_torque,
//                fluid_impulse [N][3]; radius, density, mass, inertia, volume_fraction,
//                last_hit_time [N]
//   /dem/contacts   i, j, and every ContactHistory field, one entry per pair with a history
//                (radius_ratio may be absent in older files: read as 0)
//   /events      counters (attributes); collisions/*, breakages/* (every field of the logs);
//                undecided_key/event, open_key/event
//   /statistics  counts [R][7], agglomerates [R][3], flow [R][9], singlet sums, size window sums
//                (size_A, size_sum), breakage_trigger, breakage_hitter_size, breakage_target_size,
//                last_collision_of
// The only random numbers of a run are drawn at start-up (flow_seed, seed in the config), so the
// configuration is the complete random state. Values are stored bit-exactly (native doubles, NaN
// and infinities included). The file is sealed (flow/sealed_hdf5.hpp: a checksum of the whole file
// and the fingerprint of the configuration), written under a temporary name and renamed when
// complete; checkpoint/latest (text: the file name) is replaced atomically after it.
#include <hdf5.h>

#include <algorithm>
#include <cstring>
#include <fstream>
#include <regex>
#include <sstream>
#include <stdexcept>

#include "dem/dnsdem.hpp"
#include "flow/field_io.hpp"
#include "flow/atomic_file.hpp"
#include "flow/hdf5_handle.hpp"
#include "flow/sealed_hdf5.hpp"

namespace agglo::dem {

namespace {
constexpr const char* kFormat = "agglo-dnsdem-checkpoint";
constexpr std::int64_t kVersion = 2;  // 2: breakages/hit_particle, statistics/breakage_target_size

using flow::hdf5::Handle;
using flow::hdf5::check;
using flow::hdf5::checked;
using flow::hdf5::QuietErrors;

template <class T>
hid_t native_type();
template <>
hid_t native_type<double>() { return H5T_NATIVE_DOUBLE; }
template <>
hid_t native_type<std::uint64_t>() { return H5T_NATIVE_UINT64; }
template <>
hid_t native_type<std::int64_t>() { return H5T_NATIVE_INT64; }
template <>
hid_t native_type<std::uint32_t>() { return H5T_NATIVE_UINT32; }
template <>
hid_t native_type<std::uint8_t>() { return H5T_NATIVE_UINT8; }
template <>
hid_t native_type<char>() { return H5T_NATIVE_CHAR; }

Handle group(hid_t parent, const char* name, bool create) {
  return Handle(checked(create ? H5Gcreate2(parent, name, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT)
                               : H5Gopen2(parent, name, H5P_DEFAULT),
                        std::string("group ") + name),
                H5Gclose);
}

template <class T>
void write_array(hid_t g, const char* name, const T* data, hsize_t rows, hsize_t columns = 1) {
  const hsize_t dims[2] = {rows, columns};
  Handle space(checked(H5Screate_simple(columns == 1 ? 1 : 2, dims, nullptr), "H5Screate_simple"), H5Sclose);
  Handle d(checked(H5Dcreate2(g, name, native_type<T>(), space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), name), H5Dclose);
  if (rows * columns > 0) check(H5Dwrite(d, native_type<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, data), name);
  d.close(std::string("closing ") + name);
}
template <class T>
void write_vector(hid_t g, const char* name, const std::vector<T>& v) {
  write_array(g, name, v.data(), v.size());
}
void write_vec3(hid_t g, const char* name, const std::vector<Vec3>& v) {
  static_assert(sizeof(Vec3) == 3 * sizeof(double));
  write_array(g, name, reinterpret_cast<const double*>(v.data()), v.size(), 3);
}
void write_text(hid_t g, const char* name, const std::string& s) { write_array(g, name, s.data(), s.size()); }

template <class T>
std::vector<T> read_vector(hid_t g, const char* name, std::size_t columns = 1) {
  Handle d(checked(H5Dopen2(g, name, H5P_DEFAULT), std::string("dataset ") + name), H5Dclose);
  Handle space(checked(H5Dget_space(d), "H5Dget_space"), H5Sclose);
  const hssize_t count = H5Sget_simple_extent_npoints(space);
  if (count < 0 || static_cast<std::size_t>(count) % columns != 0)
    throw std::runtime_error(std::string("checkpoint: dataset ") + name + " has a bad size");
  flow::hdf5::check_stored_type(d, native_type<T>(), std::string("checkpoint: dataset ") + name);
  flow::hdf5::check_fits_in_file(d, static_cast<std::size_t>(count), sizeof(T), name);
  std::vector<T> v(static_cast<std::size_t>(count));
  if (count > 0) check(H5Dread(d, native_type<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()), name);
  return v;
}
bool has_link(hid_t g, const char* name) { return H5Lexists(g, name, H5P_DEFAULT) > 0; }
std::vector<Vec3> read_vec3(hid_t g, const char* name) {
  const auto flat = read_vector<double>(g, name, 3);
  std::vector<Vec3> v(flat.size() / 3);
  for (std::size_t i = 0; i < v.size(); ++i) v[i] = Vec3(flat[3 * i], flat[3 * i + 1], flat[3 * i + 2]);
  return v;
}
std::string read_text(hid_t g, const char* name) {
  const auto c = read_vector<char>(g, name);
  return std::string(c.begin(), c.end());
}

template <class T>
void write_attribute(hid_t obj, const char* name, T v) {
  Handle space(checked(H5Screate(H5S_SCALAR), "H5Screate"), H5Sclose);
  Handle a(checked(H5Acreate2(obj, name, native_type<T>(), space, H5P_DEFAULT, H5P_DEFAULT), name), H5Aclose);
  check(H5Awrite(a, native_type<T>(), &v), name);
}
template <class T>
T read_attribute(hid_t obj, const char* name) {
  Handle a(checked(H5Aopen(obj, name, H5P_DEFAULT), std::string("attribute ") + name), H5Aclose);
  flow::hdf5::check_single_value(a, std::string("attribute ") + name);
  T v{};
  check(H5Aread(a, native_type<T>(), &v), name);
  return v;
}

template <class T, class F>
std::vector<T> column(std::size_t n, F&& f) {
  std::vector<T> v(n);
  for (std::size_t i = 0; i < n; ++i) v[i] = f(i);
  return v;
}

template <std::size_t C>
void write_rows(hid_t g, const char* name, const std::vector<std::array<double, C>>& rows) {
  write_array(g, name, rows.empty() ? nullptr : rows.front().data(), rows.size(), C);
}
template <std::size_t C>
std::vector<std::array<double, C>> read_rows(hid_t g, const char* name) {
  const auto flat = read_vector<double>(g, name, C);
  std::vector<std::array<double, C>> rows(flat.size() / C);
  for (std::size_t r = 0; r < rows.size(); ++r) std::copy_n(flat.begin() + r * C, C, rows[r].begin());
  return rows;
}

std::uint8_t flag(bool b) { return b ? 1 : 0; }

void write_dem(hid_t file, const SystemState& s) {
  Handle g = group(file, "dem", true);
  write_attribute<double>(g, "time", s.time);
  write_attribute<std::uint64_t>(g, "step", s.step);
  write_attribute<double>(g, "impulse_duration", s.impulse_duration);
  write_attribute<std::uint8_t>(g, "fluid_forces_stale", flag(s.fluid_forces_stale));
  write_attribute<std::uint8_t>(g, "contact_forces_valid", flag(s.contact_forces_valid));
  const Particles& p = s.particles;
  write_vec3(g, "position", p.position);
  write_vec3(g, "velocity", p.velocity);
  write_vec3(g, "angular_velocity", p.angular_velocity);
  write_vector(g, "radius", p.radius);
  write_vector(g, "density", p.density);
  write_vector(g, "mass", p.mass);
  write_vector(g, "inertia", p.inertia);
  write_vec3(g, "contact_force", s.contact_force);
  write_vec3(g, "contact_torque", s.contact_torque);
  write_vec3(g, "fluid_force", s.fluid_force);
  write_vec3(g, "fluid_torque", s.fluid_torque);
  write_vec3(g, "fluid_impulse", s.fluid_impulse);
  write_vector(g, "volume_fraction", s.volume_fraction);
  write_vector(g, "last_hit_time", s.last_hit_time);

  Handle c = group(g, "contacts", true);
  const auto& k = s.contacts;
  const std::size_t n = k.size();
  write_vector(c, "i", column<std::uint32_t>(n, [&](std::size_t q) { return k[q].i; }));
  write_vector(c, "j", column<std::uint32_t>(n, [&](std::size_t q) { return k[q].j; }));
  write_vector(c, "in_contact", column<std::uint8_t>(n, [&](std::size_t q) { return flag(k[q].history.in_contact); }));
  write_vector(c, "formed_at", column<double>(n, [&](std::size_t q) { return k[q].history.formed_at; }));
  write_vector(c, "impact_normal_velocity",
               column<double>(n, [&](std::size_t q) { return k[q].history.impact_normal_velocity; }));
  write_vector(c, "max_overlap", column<double>(n, [&](std::size_t q) { return k[q].history.max_overlap; }));
  write_vector(c, "overlap", column<double>(n, [&](std::size_t q) { return k[q].history.overlap; }));
  write_vector(c, "gap", column<double>(n, [&](std::size_t q) { return k[q].history.gap; }));
  write_vector(c, "radius_ratio", column<double>(n, [&](std::size_t q) { return k[q].history.radius_ratio; }));
  write_vec3(c, "sliding_spring", column<Vec3>(n, [&](std::size_t q) { return k[q].history.sliding_spring; }));
  write_vec3(c, "rolling_spring", column<Vec3>(n, [&](std::size_t q) { return k[q].history.rolling_spring; }));
  write_vector(c, "twisting_spring", column<double>(n, [&](std::size_t q) { return k[q].history.twisting_spring; }));
  write_vector(c, "sliding", column<std::uint8_t>(n, [&](std::size_t q) { return flag(k[q].history.sliding); }));
  write_vector(c, "rolling", column<std::uint8_t>(n, [&](std::size_t q) { return flag(k[q].history.rolling); }));
  write_vector(c, "twisting", column<std::uint8_t>(n, [&](std::size_t q) { return flag(k[q].history.twisting); }));
}

SystemState read_dem(hid_t file) {
  Handle g = group(file, "dem", false);
  SystemState s;
  s.time = read_attribute<double>(g, "time");
  s.step = read_attribute<std::uint64_t>(g, "step");
  s.impulse_duration = read_attribute<double>(g, "impulse_duration");
  s.fluid_forces_stale = read_attribute<std::uint8_t>(g, "fluid_forces_stale") != 0;
  s.contact_forces_valid = read_attribute<std::uint8_t>(g, "contact_forces_valid") != 0;
  Particles& p = s.particles;
  p.position = read_vec3(g, "position");
  p.velocity = read_vec3(g, "velocity");
  p.angular_velocity = read_vec3(g, "angular_velocity");
  p.radius = read_vector<double>(g, "radius");
  p.density = read_vector<double>(g, "density");
  p.mass = read_vector<double>(g, "mass");
  p.inertia = read_vector<double>(g, "inertia");
  s.contact_force = read_vec3(g, "contact_force");
  s.contact_torque = read_vec3(g, "contact_torque");
  s.fluid_force = read_vec3(g, "fluid_force");
  s.fluid_torque = read_vec3(g, "fluid_torque");
  s.fluid_impulse = read_vec3(g, "fluid_impulse");
  s.volume_fraction = read_vector<double>(g, "volume_fraction");
  s.last_hit_time = read_vector<double>(g, "last_hit_time");

  Handle c = group(g, "contacts", false);
  const auto i = read_vector<std::uint32_t>(c, "i");
  const auto j = read_vector<std::uint32_t>(c, "j");
  const auto in_contact = read_vector<std::uint8_t>(c, "in_contact");
  const auto formed_at = read_vector<double>(c, "formed_at");
  const auto vn = read_vector<double>(c, "impact_normal_velocity");
  const auto max_overlap = read_vector<double>(c, "max_overlap");
  const auto overlap = read_vector<double>(c, "overlap");
  const auto gap = read_vector<double>(c, "gap");
  // Absent in checkpoints written before the JKR inverse was warm-started: 0 = no start value.
  const auto radius_ratio =
      has_link(c, "radius_ratio") ? read_vector<double>(c, "radius_ratio") : std::vector<double>(i.size(), 0.0);
  const auto sliding_spring = read_vec3(c, "sliding_spring");
  const auto rolling_spring = read_vec3(c, "rolling_spring");
  const auto twisting_spring = read_vector<double>(c, "twisting_spring");
  const auto sliding = read_vector<std::uint8_t>(c, "sliding");
  const auto rolling = read_vector<std::uint8_t>(c, "rolling");
  const auto twisting = read_vector<std::uint8_t>(c, "twisting");
  const std::size_t n = i.size();
  for (const std::size_t size : {j.size(), in_contact.size(), formed_at.size(), vn.size(), max_overlap.size(),
                                 overlap.size(), gap.size(), radius_ratio.size(), sliding_spring.size(), rolling_spring.size(),
                                 twisting_spring.size(), sliding.size(), rolling.size(), twisting.size()}) {
    if (size != n) throw std::runtime_error("checkpoint: the contact arrays have different lengths");
  }
  s.contacts.resize(n);
  for (std::size_t q = 0; q < n; ++q) {
    PairHistoryRecord& r = s.contacts[q];
    r.i = i[q];
    r.j = j[q];
    r.history.in_contact = in_contact[q] != 0;
    r.history.formed_at = formed_at[q];
    r.history.impact_normal_velocity = vn[q];
    r.history.max_overlap = max_overlap[q];
    r.history.overlap = overlap[q];
    r.history.gap = gap[q];
    r.history.radius_ratio = radius_ratio[q];
    r.history.sliding_spring = sliding_spring[q];
    r.history.rolling_spring = rolling_spring[q];
    r.history.twisting_spring = twisting_spring[q];
    r.history.sliding = sliding[q] != 0;
    r.history.rolling = rolling[q] != 0;
    r.history.twisting = twisting[q] != 0;
  }
  return s;
}

void write_events(hid_t file, const EventLogState& e) {
  Handle g = group(file, "events", true);
  const EventCounters& n = e.counters;
  write_attribute<std::uint64_t>(g, "collisions", n.collisions);
  write_attribute<std::uint64_t>(g, "sticking", n.sticking);
  write_attribute<std::uint64_t>(g, "rebounds", n.rebounds);
  write_attribute<std::uint64_t>(g, "breakages", n.breakages);
  write_attribute<std::uint64_t>(g, "collision_breakages", n.collision_breakages);
  write_attribute<std::uint64_t>(g, "shear_breakages", n.shear_breakages);
  write_attribute<std::uint64_t>(g, "internal_contacts", n.internal_contacts);
  write_attribute<std::uint64_t>(g, "bond_ruptures", n.bond_ruptures);
  {
    Handle c = group(g, "collisions", true);
    const auto& v = e.collisions;
    const std::size_t m = v.size();
    write_vector(c, "time", column<double>(m, [&](std::size_t q) { return v[q].time; }));
    write_vector(c, "particle_i", column<std::uint32_t>(m, [&](std::size_t q) { return v[q].particle_i; }));
    write_vector(c, "particle_j", column<std::uint32_t>(m, [&](std::size_t q) { return v[q].particle_j; }));
    write_vector(c, "size_i", column<std::uint32_t>(m, [&](std::size_t q) { return v[q].size_i; }));
    write_vector(c, "size_j", column<std::uint32_t>(m, [&](std::size_t q) { return v[q].size_j; }));
    write_vector(c, "impact_normal_velocity", column<double>(m, [&](std::size_t q) { return v[q].impact_normal_velocity; }));
    write_vector(c, "outcome", column<std::uint8_t>(m, [&](std::size_t q) { return static_cast<std::uint8_t>(v[q].outcome); }));
    write_vector(c, "contact_duration", column<double>(m, [&](std::size_t q) { return v[q].contact_duration; }));
    write_vec3(c, "contact_point", column<Vec3>(m, [&](std::size_t q) { return v[q].contact_point; }));
    write_vector(c, "q", column<double>(m, [&](std::size_t q) { return v[q].q; }));
  }
  {
    Handle b = group(g, "breakages", true);
    const auto& v = e.breakages;
    const std::size_t m = v.size();
    write_vector(b, "time", column<double>(m, [&](std::size_t q) { return v[q].time; }));
    write_vector(b, "particle_i", column<std::uint32_t>(m, [&](std::size_t q) { return v[q].particle_i; }));
    write_vector(b, "particle_j", column<std::uint32_t>(m, [&](std::size_t q) { return v[q].particle_j; }));
    write_vector(b, "bond_formed_at", column<double>(m, [&](std::size_t q) { return v[q].bond_formed_at; }));
    write_vector(b, "size_before", column<std::uint32_t>(m, [&](std::size_t q) { return v[q].size_before; }));
    write_vector(b, "fragment_i", column<std::uint32_t>(m, [&](std::size_t q) { return v[q].fragment_i; }));
    write_vector(b, "fragment_j", column<std::uint32_t>(m, [&](std::size_t q) { return v[q].fragment_j; }));
    write_vector(b, "mechanism", column<std::uint8_t>(m, [&](std::size_t q) { return static_cast<std::uint8_t>(v[q].mechanism); }));
    write_vector(b, "last_hit_time", column<double>(m, [&](std::size_t q) { return v[q].last_hit_time; }));
    write_vector(b, "hit_particle", column<std::uint32_t>(m, [&](std::size_t q) { return v[q].hit_particle; }));
    write_vec3(b, "contact_point", column<Vec3>(m, [&](std::size_t q) { return v[q].contact_point; }));
    write_vector(b, "q", column<double>(m, [&](std::size_t q) { return v[q].q; }));
  }
  auto pending = [&](const char* key, const char* event, const std::vector<PendingContact>& v) {
    write_vector(g, key, column<std::uint64_t>(v.size(), [&](std::size_t q) { return v[q].key; }));
    write_vector(g, event, column<std::uint64_t>(v.size(), [&](std::size_t q) { return v[q].event; }));
  };
  pending("undecided_key", "undecided_event", e.undecided);
  pending("open_key", "open_event", e.open);
}

EventLogState read_events(hid_t file) {
  Handle g = group(file, "events", false);
  EventLogState e;
  EventCounters& n = e.counters;
  n.collisions = read_attribute<std::uint64_t>(g, "collisions");
  n.sticking = read_attribute<std::uint64_t>(g, "sticking");
  n.rebounds = read_attribute<std::uint64_t>(g, "rebounds");
  n.breakages = read_attribute<std::uint64_t>(g, "breakages");
  n.collision_breakages = read_attribute<std::uint64_t>(g, "collision_breakages");
  n.shear_breakages = read_attribute<std::uint64_t>(g, "shear_breakages");
  n.internal_contacts = read_attribute<std::uint64_t>(g, "internal_contacts");
  n.bond_ruptures = read_attribute<std::uint64_t>(g, "bond_ruptures");
  {
    Handle c = group(g, "collisions", false);
    const auto time = read_vector<double>(c, "time");
    const auto pi = read_vector<std::uint32_t>(c, "particle_i");
    const auto pj = read_vector<std::uint32_t>(c, "particle_j");
    const auto si = read_vector<std::uint32_t>(c, "size_i");
    const auto sj = read_vector<std::uint32_t>(c, "size_j");
    const auto vn = read_vector<double>(c, "impact_normal_velocity");
    const auto outcome = read_vector<std::uint8_t>(c, "outcome");
    const auto duration = read_vector<double>(c, "contact_duration");
    const auto point = read_vec3(c, "contact_point");
    const auto q = read_vector<double>(c, "q");
    const std::size_t m = time.size();
    for (const std::size_t size : {pi.size(), pj.size(), si.size(), sj.size(), vn.size(), outcome.size(),
                                   duration.size(), point.size(), q.size()}) {
      if (size != m) throw std::runtime_error("checkpoint: the collision arrays have different lengths");
    }
    e.collisions.resize(m);
    for (std::size_t k = 0; k < m; ++k) {
      CollisionEvent& x = e.collisions[k];
      x.time = time[k];
      x.particle_i = pi[k];
      x.particle_j = pj[k];
      x.size_i = si[k];
      x.size_j = sj[k];
      x.impact_normal_velocity = vn[k];
      x.outcome = static_cast<ContactOutcome>(outcome[k]);
      x.contact_duration = duration[k];
      x.contact_point = point[k];
      x.q = q[k];
    }
  }
  {
    Handle b = group(g, "breakages", false);
    const auto time = read_vector<double>(b, "time");
    const auto pi = read_vector<std::uint32_t>(b, "particle_i");
    const auto pj = read_vector<std::uint32_t>(b, "particle_j");
    const auto formed = read_vector<double>(b, "bond_formed_at");
    const auto before = read_vector<std::uint32_t>(b, "size_before");
    const auto fi = read_vector<std::uint32_t>(b, "fragment_i");
    const auto fj = read_vector<std::uint32_t>(b, "fragment_j");
    const auto mechanism = read_vector<std::uint8_t>(b, "mechanism");
    const auto hit = read_vector<double>(b, "last_hit_time");
    const auto hit_particle = read_vector<std::uint32_t>(b, "hit_particle");
    const auto point = read_vec3(b, "contact_point");
    const auto q = read_vector<double>(b, "q");
    const std::size_t m = time.size();
    for (const std::size_t size : {pi.size(), pj.size(), formed.size(), before.size(), fi.size(), fj.size(),
                                   mechanism.size(), hit.size(), hit_particle.size(), point.size(), q.size()}) {
      if (size != m) throw std::runtime_error("checkpoint: the breakage arrays have different lengths");
    }
    e.breakages.resize(m);
    for (std::size_t k = 0; k < m; ++k) {
      BreakageEvent& x = e.breakages[k];
      x.time = time[k];
      x.particle_i = pi[k];
      x.particle_j = pj[k];
      x.bond_formed_at = formed[k];
      x.size_before = before[k];
      x.fragment_i = fi[k];
      x.fragment_j = fj[k];
      x.mechanism = static_cast<BreakageMechanism>(mechanism[k]);
      x.last_hit_time = hit[k];
      x.hit_particle = hit_particle[k];
      x.contact_point = point[k];
      x.q = q[k];
    }
  }
  auto pending = [&](const char* key, const char* event) {
    const auto keys = read_vector<std::uint64_t>(g, key);
    const auto events = read_vector<std::uint64_t>(g, event);
    if (keys.size() != events.size()) throw std::runtime_error("checkpoint: pending-contact arrays differ in length");
    std::vector<PendingContact> v(keys.size());
    for (std::size_t k = 0; k < v.size(); ++k) v[k] = PendingContact{keys[k], events[k]};
    return v;
  };
  e.undecided = pending("undecided_key", "undecided_event");
  e.open = pending("open_key", "open_event");
  return e;
}

void write_statistics(hid_t file, const DnsDemStatistics& s) {
  Handle g = group(file, "statistics", true);
  write_rows(g, "counts", s.counts);
  write_rows(g, "agglomerates", s.agglomerates);
  write_rows(g, "flow", s.flow);
  write_attribute<double>(g, "singlet_sum", s.singlet_sum);
  write_attribute<double>(g, "singlet_square_sum", s.singlet_square_sum);
  write_attribute<std::uint64_t>(g, "singlet_samples", s.singlet_samples);
  write_attribute<std::uint64_t>(g, "size_samples", s.size_samples);
  std::vector<std::uint32_t> sizes;
  std::vector<double> sums;
  for (const auto& [a, sum] : s.size_sum) {
    sizes.push_back(a);
    sums.push_back(sum);
  }
  write_vector(g, "size_A", sizes);
  write_vector(g, "size_sum", sums);
  write_vector(g, "breakage_trigger", s.breakage_trigger);
  write_vector(g, "breakage_hitter_size", s.breakage_hitter_size);
  write_vector(g, "breakage_target_size", s.breakage_target_size);
  write_vector(g, "last_collision_of", s.last_collision_of);
}

DnsDemStatistics read_statistics(hid_t file) {
  Handle g = group(file, "statistics", false);
  DnsDemStatistics s;
  s.counts = read_rows<7>(g, "counts");
  s.agglomerates = read_rows<3>(g, "agglomerates");
  s.flow = read_rows<9>(g, "flow");
  s.singlet_sum = read_attribute<double>(g, "singlet_sum");
  s.singlet_square_sum = read_attribute<double>(g, "singlet_square_sum");
  s.singlet_samples = read_attribute<std::uint64_t>(g, "singlet_samples");
  s.size_samples = read_attribute<std::uint64_t>(g, "size_samples");
  const auto sizes = read_vector<std::uint32_t>(g, "size_A");
  const auto sums = read_vector<double>(g, "size_sum");
  if (sizes.size() != sums.size()) throw std::runtime_error("checkpoint: size-window arrays differ in length");
  for (std::size_t k = 0; k < sizes.size(); ++k) s.size_sum[sizes[k]] = sums[k];
  s.breakage_trigger = read_vector<std::int64_t>(g, "breakage_trigger");
  s.breakage_hitter_size = read_vector<std::int64_t>(g, "breakage_hitter_size");
  s.breakage_target_size = read_vector<std::int64_t>(g, "breakage_target_size");
  s.last_collision_of = read_vector<std::int64_t>(g, "last_collision_of");
  return s;
}

std::string checkpoint_name(std::int64_t step) { return "checkpoint_" + std::to_string(step) + ".h5"; }

// The checkpoint files of `folder`, oldest first.
std::vector<std::pair<std::int64_t, std::filesystem::path>> checkpoint_files(const std::filesystem::path& folder) {
  std::vector<std::pair<std::int64_t, std::filesystem::path>> files;
  const std::regex pattern("checkpoint_([0-9]{1,18})\\.h5");
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(folder, ec)) {
    std::smatch m;
    const std::string name = e.path().filename().string();
    if (std::regex_match(name, m, pattern)) files.emplace_back(std::stoll(m[1].str()), e.path());
  }
  std::sort(files.begin(), files.end());
  return files;
}
}  // namespace

std::string DnsDemConfig::fingerprint() const {
  nlohmann::json j = to_json();
  for (const auto& key : flow::restart_stored_keys(options())) j.erase(key);
  return flow::configuration_fingerprint(j);
}

const std::vector<std::string>& DnsDemConfig::restart_options() {
  static const std::vector<std::string> names = flow::restart_options(options());
  return names;
}

std::filesystem::path DnsDemRun::write_checkpoint(const std::filesystem::path& folder, const std::string& record) const {
  // On several ranks (collective): every rank writes its slab of the flow; rank 0 the rest, from the
  // particles gathered there by id, so the file is a serial run's and any rank count restarts it.
  const flow::SlabDecomposition& ranks = layout();
  ranks.on_root([&] { std::filesystem::create_directories(folder); });
  const auto final_path = folder / checkpoint_name(fluid_step_);
  const SystemState state = ranks_ ? ranks_->gathered_state() : dem_->state();
  const flow::FlowState flow_state = flow_->state();
  flow::write_sealed_hdf5(
      final_path, config_.fingerprint(), ranks, [&](hid_t file) { flow::write_flow_group(file, flow_state); },
      [&](hid_t file) {
        {
          Handle g = group(file, "dnsdem", true);
          write_attribute<std::int64_t>(g, "version", kVersion);
          write_attribute<std::int64_t>(g, "fluid_step", fluid_step_);
          write_attribute<double>(g, "time", time());
          write_attribute<double>(g, "kolmogorov_time", kolmogorov_time_);
          write_text(g, "format", kFormat);
          write_text(g, "config", config_.to_json().dump());
          write_text(g, "record", record);
          write_array(g, "pressure_impulse", pressure_impulse_.data(), 3);
          const double timing[6] = {timing_.flow,       timing_.particles, timing_.coupling,
                                    timing_.statistics, timing_.output,    timing_.transport};
          write_array(g, "timing", timing, 6);
        }
        write_dem(file, state);
        write_events(file, state.events);
        write_statistics(file, stats_);
      });
  ranks.on_root([&] {
    flow::write_text_atomically(folder / "latest", final_path.filename().string() + "\n");
    // Keep the newest keep_checkpoints files.
    const auto files = checkpoint_files(folder);
    for (std::size_t k = 0; k + static_cast<std::size_t>(config_.keep_checkpoints) < files.size(); ++k) {
      std::error_code ec;
      std::filesystem::remove(files[k].second, ec);
    }
  });
  return final_path;
}

std::filesystem::path DnsDemRun::latest_checkpoint(const std::filesystem::path& folder) {
  const auto pointer = folder / "latest";
  const std::string run = "--restart = " + folder.parent_path().string();
  std::ifstream in(pointer);
  std::string name;
  if (!(in >> name)) throw std::invalid_argument(run + ": no checkpoint (missing " + pointer.string() + ")");
  // The pointer names a file of this folder, never a path (it may not lead outside the run folder).
  if (!std::regex_match(name, std::regex("checkpoint_[0-9]{1,18}\\.h5")))
    throw std::invalid_argument(run + ": " + pointer.string() + " names '" + name +
                                "', not a checkpoint file of this folder (checkpoint_<step>.h5)");
  const auto path = folder / name;
  if (!std::filesystem::is_regular_file(path))
    throw std::invalid_argument(run + ": the latest checkpoint " + path.string() + " is missing");
  return path;
}

std::string DnsDemRun::checkpoint_fingerprint(const std::filesystem::path& checkpoint) {
  flow::FileSeal seal;
  Handle file = flow::open_verified(checkpoint, &seal);
  if (seal.sealed) return seal.fingerprint;
  // Written before checkpoints were sealed: the fingerprint of the configuration it holds.
  QuietErrors quiet;
  Handle g = group(file, "dnsdem", false);
  return DnsDemConfig::from_json(nlohmann::json::parse(read_text(g, "config"))).fingerprint();
}

std::filesystem::path DnsDemRun::restart_checkpoint(const std::filesystem::path& folder,
                                                    const std::string& expected_fingerprint) {
  const auto latest = latest_checkpoint(folder);
  // Empty: usable; else what is wrong with it.
  auto problem = [&](const std::filesystem::path& checkpoint) -> std::string {
    try {
      const std::string fingerprint = checkpoint_fingerprint(checkpoint);
      if (!expected_fingerprint.empty() && fingerprint != expected_fingerprint)
        return checkpoint.string() + " belongs to another configuration (fingerprint " + fingerprint +
               ", the run's run.json has " + expected_fingerprint + ")";
      return {};
    } catch (const std::exception& e) {
      return std::string(e.what());
    }
  };
  const std::string wrong = problem(latest);
  if (wrong.empty()) return latest;
  std::string alternative = "; no older intact checkpoint of this run is in " + folder.string();
  const auto files = checkpoint_files(folder);
  for (auto it = files.rbegin(); it != files.rend(); ++it) {
    if (it->second.filename() == latest.filename() || !problem(it->second).empty()) continue;
    alternative = "; the older checkpoint " + it->second.string() + " is intact: to continue from it, write '" +
                  it->second.filename().string() + "' into " + (folder / "latest").string();
    break;
  }
  throw std::invalid_argument("--restart = " + folder.parent_path().string() + ": " + wrong + alternative);
}

std::string DnsDemRun::stored_record(const std::filesystem::path& checkpoint) {
  Handle file = flow::open_verified(checkpoint);
  QuietErrors quiet;
  Handle g = group(file, "dnsdem", false);
  return read_text(g, "record");
}

std::unique_ptr<DnsDemRun> DnsDemRun::restore(const std::filesystem::path& checkpoint, std::optional<double> t_end,
                                              std::optional<int> threads, const Log& log) {
  return restore(checkpoint, RestartChanges{t_end, threads, std::nullopt, std::nullopt, std::nullopt, std::nullopt}, log);
}

std::unique_ptr<DnsDemRun> DnsDemRun::restore(const std::filesystem::path& checkpoint, const RestartChanges& changes,
                                              const Log& log) {
  return restore(
      checkpoint,
      [&changes](DnsDemConfig& c) {
        const auto& [t_end, threads, dt_bonded, bond_settle_time, rigid_load_fraction, snapshot_interval] = changes;
        if (t_end) c.t_end = *t_end;
        if (threads) c.threads = *threads;
        if (dt_bonded) c.dt_bonded = *dt_bonded;
        if (bond_settle_time) c.bond_settle_time = *bond_settle_time;
        if (rigid_load_fraction) c.rigid_load_fraction = *rigid_load_fraction;
        if (snapshot_interval) c.snapshot_interval = *snapshot_interval;
      },
      log);
}

std::unique_ptr<DnsDemRun> DnsDemRun::restore(const std::filesystem::path& checkpoint, const ConfigChange& change,
                                              const Log& log, flow::Ranks ranks) {
  std::unique_ptr<DnsDemRun> run(new DnsDemRun());
  {
    // On several ranks every rank reads the particles and its own slab of the flow.
    Handle file = flow::open_verified(checkpoint, nullptr, ranks);
    QuietErrors quiet;
    Handle g = group(file, "dnsdem", false);
    if (read_text(g, "format") != kFormat || read_attribute<std::int64_t>(g, "version") != kVersion)
      throw std::runtime_error(checkpoint.string() + " is not an agglo dnsdem checkpoint of version " +
                               std::to_string(kVersion) + " (written by another agglo version or not a checkpoint)");
    run->config_ = DnsDemConfig::from_json(nlohmann::json::parse(read_text(g, "config")));
    run->fluid_step_ = read_attribute<std::int64_t>(g, "fluid_step");
    run->kolmogorov_time_ = read_attribute<double>(g, "kolmogorov_time");
    const auto impulse = read_vector<double>(g, "pressure_impulse");
    run->pressure_impulse_ = Vec3(impulse.at(0), impulse.at(1), impulse.at(2));
    const auto timing = read_vector<double>(g, "timing");
    // Checkpoints before the transport split hold five entries.
    run->timing_ = DnsDemTiming{timing.at(0), timing.at(1), timing.at(2), timing.at(3), timing.at(4),
                                timing.size() > 5 ? timing[5] : 0.0};
    if (change) change(run->config_);
    run->config_.validate();
    const SystemState state = [&] {
      SystemState s = read_dem(file);
      s.events = read_events(file);
      return s;
    }();
    run->stats_ = read_statistics(file);
    flow::GridOptions grid;
    grid.threads = run->config_.threads;
    grid.ranks = ranks;
    const flow::FlowState flow_state = flow::read_flow_group(file, checkpoint, ranks);
    if (flow_state.n != run->config_.grid)
      throw std::runtime_error(checkpoint.string() + ": the flow state's grid does not match the configuration");
    run->flow_ = flow::NavierStokesSolver::from_state(flow_state, grid);
    run->build(log);
    run->distribute(state);
  }
  const std::size_t breakages = run->layout().root() ? run->events().breakages().size() : run->stats_.breakage_trigger.size();
  if (run->stats_.last_collision_of.size() != run->particle_count() || run->stats_.breakage_trigger.size() != breakages ||
      run->stats_.breakage_hitter_size.size() != breakages || run->stats_.breakage_target_size.size() != breakages)
    throw std::runtime_error(checkpoint.string() + ": the statistics do not match the particle state");
  std::ostringstream m;
  m << "restart from " << checkpoint.string() << " at t = " << run->time() << " (fluid step " << run->fluid_step_
    << "), t_end = " << run->config_.t_end;
  run->log(m.str());
  return run;
}

}  // namespace agglo::dem
