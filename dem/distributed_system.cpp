#include "dem/distributed_system.hpp"

#include "dem/agglomerate.hpp"
#include "flow/mpi_runtime.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <sstream>
#include <stdexcept>
#include <unordered_map>

namespace agglo::dem {

ParticleRecord particle_record(const SystemState& s, std::size_t k, std::uint64_t id) {
  ParticleRecord r;
  r.id = id;
  r.position = s.particles.position[k];
  r.velocity = s.particles.velocity[k];
  r.angular_velocity = s.particles.angular_velocity[k];
  r.radius = s.particles.radius[k];
  r.density = s.particles.density[k];
  r.mass = s.particles.mass[k];
  r.inertia = s.particles.inertia[k];
  r.contact_force = s.contact_force[k];
  r.contact_torque = s.contact_torque[k];
  r.fluid_force = s.fluid_force[k];
  r.fluid_torque = s.fluid_torque[k];
  r.fluid_impulse = s.fluid_impulse[k];
  r.volume_fraction = s.volume_fraction[k];
  r.last_hit_time = s.last_hit_time[k];
  return r;
}

void append_particle(SystemState& s, const ParticleRecord& r) {
  s.particles.position.push_back(r.position);
  s.particles.velocity.push_back(r.velocity);
  s.particles.angular_velocity.push_back(r.angular_velocity);
  s.particles.radius.push_back(r.radius);
  s.particles.density.push_back(r.density);
  s.particles.mass.push_back(r.mass);
  s.particles.inertia.push_back(r.inertia);
  s.contact_force.push_back(r.contact_force);
  s.contact_torque.push_back(r.contact_torque);
  s.fluid_force.push_back(r.fluid_force);
  s.fluid_torque.push_back(r.fluid_torque);
  s.fluid_impulse.push_back(r.fluid_impulse);
  s.volume_fraction.push_back(r.volume_fraction);
  s.last_hit_time.push_back(r.last_hit_time);
}

double required_ghost_depth(const SystemParameters& p, double r) {
  const PairInteraction pair(p.contact);
  const double skin = p.neighbor_skin_factor * r;
  return std::max(2.0 * r + pair.interaction_gap(r, r) + 2.0 * skin, (1.0 + p.volume_fraction_sampling_factor) * r);
}

namespace {

template <class T>
std::vector<std::byte> bytes_of(const std::vector<T>& values) {
  std::vector<std::byte> b(values.size() * sizeof(T));
  if (!b.empty()) std::memcpy(b.data(), static_cast<const void*>(values.data()), b.size());
  return b;
}

template <class T>
std::vector<T> values_of(const std::vector<std::byte>& b) {
  std::vector<T> values(b.size() / sizeof(T));
  if (!values.empty()) std::memcpy(static_cast<void*>(values.data()), b.data(), values.size() * sizeof(T));
  return values;
}

double largest_radius(const SystemState& s) {
  double r = 0.0;
  for (double x : s.particles.radius) r = std::max(r, x);
  return r;
}

}  // namespace

// The rank's particles and ghosts as one serial system state, ordered by id.
struct DistributedSystem::View {
  SystemState state;
  std::vector<FluidLinearisation> anchors;
  std::vector<Vec3> marks;
  std::vector<std::uint64_t> id;  // of each local particle
  std::vector<char> owned;        // whether this rank owns it
};

DistributedSystem::DistributedSystem(const SystemParameters& parameters, const ParticleDomain& domain,
                                     double ghost_width, const SystemState& whole)
    : parameters_(parameters),
      domain_(domain),
      ghost_width_(ghost_width),
      required_depth_(required_ghost_depth(parameters, largest_radius(whole))),
      local_(parameters),
      recorder_(parameters.events) {
  if (!(ghost_width > required_depth_) || !std::isfinite(ghost_width)) {
    std::ostringstream m;
    m << "ghost width " << ghost_width << " is not allowed: it must exceed the depth a cluster may reach into the "
      << "ghost layer, " << required_depth_ << " (2 r + interaction gap + 2 skins, or (1 + phi sampling factor) r)";
    throw std::invalid_argument(m.str());
  }
  particle_count_ = whole.particles.size();
  time_ = whole.time;
  step_ = whole.step;
  impulse_duration_ = whole.impulse_duration;
  fluid_forces_stale_ = whole.fluid_forces_stale;
  contact_forces_valid_ = whole.contact_forces_valid;
  for (std::size_t k = 0; k < whole.particles.size(); ++k) {
    if (domain_.owns(whole.particles.position[k])) owned_.push_back(particle_record(whole, k, k));
  }
  for (const PairHistoryRecord& c : whole.contacts) {
    const Vec3& x = whole.particles.position[c.i];
    if (domain_.owns(x)) contacts_.push_back(ContactRecord{c.i, c.j, x, c.history});
  }
  if (domain_.layout().root()) recorder_.restore(whole.events);
}

void DistributedSystem::set_fluid_field(std::shared_ptr<const FluidField> field, FluidUpdate update) {
  field_ = std::move(field);
  if (update == FluidUpdate::changed) fluid_forces_stale_ = anchors_stale_ = true;
}

bool DistributedSystem::uses_linearisation() const {
  return field_ && parameters_.fluid_sampling == FluidSampling::linearised && field_->provides_linearisation();
}

void DistributedSystem::linearise_owned() {
  if (!uses_linearisation() || !anchors_stale_) return;
  for (ParticleRecord& r : owned_) r.anchor = field_->linearise(r.position);
  anchors_stale_ = false;
}

DistributedSystem::View DistributedSystem::build_view() const {
  const std::vector<ParticleRecord> ghosts = domain_.ghosts(owned_, ghost_width_);
  const std::vector<ContactRecord> ghost_contacts = domain_.ghosts(contacts_, ghost_width_);
  View v;
  v.state.time = time_;
  v.state.step = step_;
  v.state.impulse_duration = impulse_duration_;
  v.state.fluid_forces_stale = fluid_forces_stale_;
  v.state.contact_forces_valid = contact_forces_valid_;
  // Owned and ghost records merged by id.
  std::size_t a = 0, b = 0;
  while (a < owned_.size() || b < ghosts.size()) {
    const bool take_owned = b == ghosts.size() || (a < owned_.size() && owned_[a].id < ghosts[b].id);
    const ParticleRecord& r = take_owned ? owned_[a++] : ghosts[b++];
    append_particle(v.state, r);
    v.anchors.push_back(r.anchor);
    v.marks.push_back(r.mark);
    v.id.push_back(r.id);
    v.owned.push_back(take_owned ? 1 : 0);
  }
  std::unordered_map<std::uint64_t, std::uint32_t> local;
  local.reserve(v.id.size());
  for (std::size_t k = 0; k < v.id.size(); ++k) local.emplace(v.id[k], static_cast<std::uint32_t>(k));
  auto add_contact = [&](const ContactRecord& c) {
    const auto i = local.find(c.id), j = local.find(c.partner);
    if (i != local.end() && j != local.end()) v.state.contacts.push_back(PairHistoryRecord{i->second, j->second, c.history});
  };
  for (const ContactRecord& c : contacts_) add_contact(c);
  for (const ContactRecord& c : ghost_contacts) add_contact(c);
  std::sort(v.state.contacts.begin(), v.state.contacts.end(),
            [](const PairHistoryRecord& x, const PairHistoryRecord& y) { return x.i != y.i ? x.i < y.i : x.j < y.j; });
  return v;
}

void DistributedSystem::check_view(const View& view) const {
  const Clusters& clusters = local_.clusters();
  const double reach = ghost_width_ - required_depth_;
  const Particles& p = local_.particles();
  for (std::size_t c = 0; c < clusters.count(); ++c) {
    const auto& members = clusters.members(c);
    if (std::none_of(members.begin(), members.end(), [&](std::uint32_t m) { return view.owned[m] != 0; })) continue;
    for (std::uint32_t m : members) {
      if (domain_.distance_to_slab(p.position[m][0], domain_.rank()) > reach) {
        std::ostringstream msg;
        msg << "t = " << time_ << ": a cluster of " << members.size() << " particles (particle " << view.id[m]
            << ") reaches farther from rank " << domain_.rank() << "'s slab than the ghost width " << ghost_width_
            << " allows (" << reach << " beyond the slab): an agglomerate spanning ranks is wider than the ghost "
            << "layer; raise the ghost width";
        throw std::runtime_error(msg.str());
      }
    }
  }
}

void DistributedSystem::keep_owned(const View& view) {
  const SystemState after = local_.state();
  owned_.clear();
  for (std::size_t k = 0; k < view.id.size(); ++k)
    if (view.owned[k]) {
      owned_.push_back(particle_record(after, k, view.id[k]));
      owned_.back().anchor = view.anchors[k];
      owned_.back().mark = view.marks[k];
    }
  contacts_.clear();
  for (const PairHistoryRecord& c : after.contacts)
    if (view.owned[c.i])
      contacts_.push_back(ContactRecord{view.id[c.i], view.id[c.j], after.particles.position[c.i], c.history});
  time_ = after.time;
  step_ = after.step;
  impulse_duration_ = after.impulse_duration;
  fluid_forces_stale_ = after.fluid_forces_stale;
  contact_forces_valid_ = after.contact_forces_valid;
  owned_ = domain_.migrate(owned_);
  contacts_ = domain_.migrate(contacts_);
  std::stable_sort(contacts_.begin(), contacts_.end(), [](const ContactRecord& x, const ContactRecord& y) {
    return x.id != y.id ? x.id < y.id : x.partner < y.partner;
  });
}

void DistributedSystem::record_events(const View& view, std::vector<RawContactEvent>& raw) {
  // This rank's: the events of pairs whose lower-id particle it owns, with ids for indices.
  std::vector<RawContactEvent> mine;
  for (RawContactEvent e : raw) {
    if (!view.owned[e.i]) continue;
    e.i = static_cast<std::uint32_t>(view.id[e.i]);
    e.j = static_cast<std::uint32_t>(view.id[e.j]);
    if (e.hit_particle != no_particle) e.hit_particle = static_cast<std::uint32_t>(view.id[e.hit_particle]);
    mine.push_back(e);
  }
  std::vector<RawContactEvent> all = values_of<RawContactEvent>(domain_.layout().all_gather_bytes(bytes_of(mine)));
  if (!domain_.layout().root()) return;
  // The serial order: by time, collisions of a sub-step before its breaks; then by pair.
  std::sort(all.begin(), all.end(), [](const RawContactEvent& x, const RawContactEvent& y) {
    if (x.time != y.time) return x.time < y.time;
    if (x.kind != y.kind) return x.kind < y.kind;
    return x.i != y.i ? x.i < y.i : x.j < y.j;
  });
  std::vector<std::size_t> new_collisions, new_breakages;
  for (const RawContactEvent& e : all) recorder_.record(e, &new_collisions, &new_breakages);
  for (std::size_t k : new_collisions) recorder_.collisions()[k].q = q_at(field_.get(), recorder_.collisions()[k].contact_point);
  for (std::size_t k : new_breakages) recorder_.breakages()[k].q = q_at(field_.get(), recorder_.breakages()[k].contact_point);
  recorder_.decide(time_);
}

void DistributedSystem::agree_on_failure(const std::string& local_failure) const {
  // A distributed layout spans MPI_COMM_WORLD: the lowest failing rank's message, on every rank.
  const std::string first = domain_.layout().distributed() ? flow::mpi::first_error(local_failure) : local_failure;
  if (!first.empty()) throw std::runtime_error(first);
}

void DistributedSystem::advance() {
  std::vector<RawContactEvent> raw;
  View view;
  std::string failure;
  try {
    linearise_owned();
    view = build_view();
    local_.restore(view.state);
    local_.set_fluid_field(field_, FluidUpdate::unchanged);
    if (uses_linearisation()) local_.set_fluid_anchors(view.anchors);
    local_.set_raw_event_sink(&raw);
    local_.advance();
    local_.set_raw_event_sink(nullptr);
    check_view(view);
  } catch (const std::runtime_error& e) {
    local_.set_raw_event_sink(nullptr);
    failure = e.what();
  }
  agree_on_failure(failure);
  note_deepest_contact(view);
  keep_owned(view);
  record_events(view, raw);
}

void DistributedSystem::note_deepest_contact(const View& view) {
  const StepStatistics& last = local_.last_step();
  deepest_ = DeepestContact{};
  if (!(last.largest_overlap_fraction > 0.0) && !std::isnan(last.largest_overlap_fraction)) return;
  const std::uint32_t i = last.largest_overlap_i, j = last.largest_overlap_j;
  deepest_.overlap_fraction = last.largest_overlap_fraction;
  deepest_.i = view.id[i];
  deepest_.j = view.id[j];
  const ContactHistory* h = local_.history(i, j);
  deepest_.overlap = h != nullptr ? h->overlap : std::numeric_limits<double>::quiet_NaN();
  deepest_.smaller_radius = std::min(local_.particles().radius[i], local_.particles().radius[j]);
}

void DistributedSystem::reset_fluid_impulse() {
  for (ParticleRecord& r : owned_) r.fluid_impulse = Vec3::Zero();
  impulse_duration_ = 0.0;
}

std::vector<Vec3> DistributedSystem::mean_fluid_force() const {
  std::vector<Vec3> f;
  f.reserve(owned_.size());
  for (const ParticleRecord& r : owned_) f.push_back(impulse_duration_ > 0.0 ? Vec3(r.fluid_impulse / impulse_duration_) : r.fluid_force);
  return f;
}

void DistributedSystem::mark_positions() {
  for (ParticleRecord& r : owned_) r.mark = r.position;
}

DistributedSystem::MarkedForces DistributedSystem::forces_at_marks() const {
  struct Marked {  // routed by its mark (ParticleDomain::migrate reads position[0])
    std::uint64_t id;
    Vec3 position;
    Vec3 force;
  };
  const std::vector<Vec3> forces = mean_fluid_force();
  std::vector<Marked> mine(owned_.size());
  for (std::size_t k = 0; k < owned_.size(); ++k) mine[k] = Marked{owned_[k].id, owned_[k].mark, forces[k]};
  MarkedForces out;
  for (const Marked& m : domain_.migrate(mine)) {
    out.positions.push_back(m.position);
    out.forces.push_back(m.force);
  }
  return out;
}

std::vector<BondIds> DistributedSystem::gathered_bonds() const {
  std::vector<BondIds> mine;
  for (const ContactRecord& c : contacts_)
    if (c.history.in_contact) mine.push_back(BondIds{c.id, c.partner});
  return values_of<BondIds>(domain_.layout().all_gather_bytes(bytes_of(mine)));
}

std::size_t DistributedSystem::contact_count() const {
  std::size_t mine = 0;
  for (const ContactRecord& c : contacts_) mine += c.history.in_contact ? 1 : 0;
  return static_cast<std::size_t>(std::llround(domain_.layout().sum(static_cast<double>(mine))));
}

std::map<std::uint32_t, std::size_t> DistributedSystem::size_distribution() const {
  UnionFind sets(particle_count_);
  for (const BondIds& b : gathered_bonds()) sets.unite(b.i, b.j);
  std::map<std::uint32_t, std::size_t> n;
  for (std::size_t k = 0; k < particle_count_; ++k)
    if (sets.find(k) == k) ++n[static_cast<std::uint32_t>(sets.size_of(k))];
  return n;
}

void DistributedSystem::advance_to(double end_time) {
  const double dt = parameters_.time_steps.particle;
  while (time_ < end_time - 0.5 * dt) advance();
}

SystemState DistributedSystem::gathered_state() const {
  std::vector<ParticleRecord> particles = values_of<ParticleRecord>(domain_.layout().all_gather_bytes(bytes_of(owned_)));
  std::sort(particles.begin(), particles.end(), [](const auto& x, const auto& y) { return x.id < y.id; });
  std::vector<ContactRecord> contacts = values_of<ContactRecord>(domain_.layout().all_gather_bytes(bytes_of(contacts_)));
  SystemState s;
  s.time = time_;
  s.step = step_;
  s.impulse_duration = impulse_duration_;
  s.fluid_forces_stale = fluid_forces_stale_;
  s.contact_forces_valid = contact_forces_valid_;
  for (const ParticleRecord& r : particles) append_particle(s, r);
  for (const ContactRecord& c : contacts)
    s.contacts.push_back(PairHistoryRecord{static_cast<std::uint32_t>(c.id), static_cast<std::uint32_t>(c.partner), c.history});
  std::sort(s.contacts.begin(), s.contacts.end(),
            [](const PairHistoryRecord& x, const PairHistoryRecord& y) { return x.i != y.i ? x.i < y.i : x.j < y.j; });
  s.events = recorder_.state();
  return s;
}

}  // namespace agglo::dem
