#include "dem/distributed_system.hpp"

#include "dem/agglomerate.hpp"
#include "flow/mpi_runtime.hpp"

#include <algorithm>
#include <chrono>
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

// The farthest apart two particles can form a near pair: 2 r + interaction gap.
double contact_range(const SystemParameters& p, double r) { return 2.0 * r + PairInteraction(p.contact).interaction_gap(r, r); }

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

DistributedSystem::DistributedSystem(const SystemParameters& parameters, const ParticleDomain& domain,
                                     double ghost_width, const SystemState& whole, bool update_view_every_step)
    : parameters_(parameters),
      domain_(domain),
      ghost_width_(ghost_width),
      width_(ghost_width),
      required_depth_(required_ghost_depth(parameters, largest_radius(whole))),
      contact_range_(contact_range(parameters, largest_radius(whole))),
      update_view_every_step_(update_view_every_step),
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
  pull_owned();
  field_ = std::move(field);
  if (update == FluidUpdate::changed) fluid_forces_stale_ = anchors_stale_ = true;
  view_valid_ = false;
}

bool DistributedSystem::uses_linearisation() const {
  return field_ && parameters_.fluid_sampling == FluidSampling::linearised && field_->provides_linearisation();
}

void DistributedSystem::linearise_owned() {
  if (!uses_linearisation() || !anchors_stale_) return;
  const auto start = std::chrono::steady_clock::now();
  for (ParticleRecord& r : owned_) r.anchor = field_->linearise(r.position);
  anchors_stale_ = false;
  linearise_seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

System::AdvanceTiming DistributedSystem::advance_timing() const {
  System::AdvanceTiming t = local_.advance_timing();
  t.transport += linearise_seconds_;
  return t;
}

DistributedSystem::View DistributedSystem::build_view() const {
  const std::vector<ParticleRecord> ghosts = domain_.ghosts(owned_, width_);
  const std::vector<ContactRecord> ghost_contacts = domain_.ghosts(contacts_, width_);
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

void DistributedSystem::update_view() {
  pull_owned();
  owned_ = domain_.migrate(owned_);
  contacts_ = domain_.migrate(contacts_);
  std::stable_sort(contacts_.begin(), contacts_.end(), [](const ContactRecord& x, const ContactRecord& y) {
    return x.id != y.id ? x.id < y.id : x.partner < y.partner;
  });
  linearise_owned();
  choose_width();
  view_ = build_view();
  local_.restore(view_.state);
  local_.set_fluid_field(field_, FluidUpdate::unchanged);
  if (uses_linearisation()) local_.set_fluid_anchors(view_.anchors);
  drift_ = 0.0;
  start_taint();
  view_valid_ = true;
  ++view_updates_;
}

void DistributedSystem::choose_width() {
  // The view must hold the widest group of a rank's own particles (candidate pairs and clusters,
  // joined: agglomerates with their neighbours), as measured at the last step, with room for two
  // contact ranges; within that and --ghost-width it grows by half when the last view ran out
  // before the field changed and shrinks by a tenth after kCalmUpdates views that did not.
  constexpr int kCalmUpdates = 4;
  if (update_view_every_step_) return;
  double w = width_;
  if (expired_) {
    w *= 1.5;
    calm_updates_ = 0;
  } else if (++calm_updates_ >= kCalmUpdates) {
    w *= 0.9;
    calm_updates_ = 0;
  }
  const double needed = required_depth_ + domain_.layout().max(own_reach_) + 4.0 * contact_range_;
  width_ = std::min(ghost_width_, std::max(w, needed));
  expired_ = false;
}

void DistributedSystem::pull_owned() const {
  if (!owned_behind_) return;
  const SystemState after = local_.state();
  owned_.clear();
  for (std::size_t k = 0; k < view_.id.size(); ++k)
    if (view_.owned[k]) {
      owned_.push_back(particle_record(after, k, view_.id[k]));
      owned_.back().anchor = view_.anchors[k];
      owned_.back().mark = view_.marks[k];
    }
  contacts_.clear();
  for (const PairHistoryRecord& c : after.contacts)
    if (view_.owned[c.i])
      contacts_.push_back(ContactRecord{view_.id[c.i], view_.id[c.j], after.particles.position[c.i], c.history});
  impulse_duration_ = after.impulse_duration;
  fluid_forces_stale_ = after.fluid_forces_stale;
  contact_forces_valid_ = after.contact_forces_valid;
  owned_behind_ = false;
}

double DistributedSystem::slab_distance(std::size_t k) const {
  return domain_.distance_to_slab(local_.particles().position[k][0], domain_.rank());
}

void DistributedSystem::start_taint() {
  // A particle within a neighbour range of the view's edge may have neighbours the rank cannot see.
  const double edge = width_ - required_depth_;
  taint_.assign(view_.id.size(), 0);
  for (std::size_t k = 0; k < taint_.size(); ++k) taint_[k] = slab_distance(k) > edge ? 1 : 0;
}

void DistributedSystem::spread_taint() {
  // A particle's step reads the other particles only through its cluster (the near pairs of the
  // step, dem/clusters.hpp): a cluster with a tainted member taints the others. The particles the
  // rank cannot see have come at most drift_ closer to the slab.
  std::vector<char> before = taint_;
  const double edge = width_ - required_depth_ - drift_;
  for (std::size_t k = 0; k < before.size(); ++k)
    if (slab_distance(k) > edge) before[k] = taint_[k] = 1;
  const Clusters& clusters = local_.clusters();
  for (std::size_t c = 0; c < clusters.count(); ++c) {
    const auto& members = clusters.members(c);
    if (std::none_of(members.begin(), members.end(), [&](std::uint32_t m) { return before[m] != 0; })) continue;
    for (std::uint32_t m : members) taint_[m] = 1;
  }
}

std::string DistributedSystem::tainted_owned_particle() const {
  for (std::size_t k = 0; k < taint_.size(); ++k) {
    if (!view_.owned[k] || !taint_[k]) continue;
    const Clusters& clusters = local_.clusters();
    const std::int64_t c = clusters.of(k);
    const std::size_t size = c < 0 ? 1 : clusters.members(static_cast<std::size_t>(c)).size();
    std::ostringstream msg;
    msg << "t = " << local_.time() << ": particle " << view_.id[k] << " of rank " << domain_.rank() << " (in a cluster of "
        << size << " particles) depends on particles farther from the rank's slab than the ghost width " << ghost_width_
        << " allows (" << ghost_width_ - required_depth_ << " beyond the slab; the view was " << width_ << " wide): an agglomerate spanning ranks is wider "
        << "than the ghost layer; raise the ghost width";
    return msg.str();
  }
  return "";
}

bool DistributedSystem::view_expires(double step_drift) {
  // Next step's clusters are joined by its near pairs: pairs now within the contact range
  // (2 r + interaction gap) plus both particles' next displacements — the candidate pairs that are,
  // or, after a rebuild of the list, new ones. The view holds while every group (such candidate
  // pairs and this step's clusters, joined) with a tainted member stays two such ranges beyond every
  // group with a particle of this rank; only a chain of new pairs through a third group within one
  // step could outrun that (and advance() would then refuse the step).
  const std::size_t n = taint_.size();
  const double reach = contact_range_ + 4.0 * step_drift;
  const std::vector<Vec3>& x = local_.particles().position;
  UnionFind groups(n);
  for (const Candidate& c : local_.candidates().pairs())
    if (local_.box().minimum_image(Vec3(x[c.j] - x[c.i])).squaredNorm() <= reach * reach) groups.unite(c.i, c.j);
  const Clusters& clusters = local_.clusters();
  for (std::size_t c = 0; c < clusters.count(); ++c) {
    const auto& members = clusters.members(c);
    for (std::uint32_t m : members) groups.unite(members.front(), m);
  }
  std::vector<char> tainted(n, 0), own(n, 0);
  for (std::size_t k = 0; k < n; ++k) {
    if (taint_[k]) tainted[groups.find(k)] = 1;
    if (view_.owned[k]) own[groups.find(k)] = 1;
  }
  double closest = width_ - required_depth_ - drift_ - step_drift;  // the unseen particles
  double own_reach = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t g = groups.find(k);
    const double d = slab_distance(k);
    if (tainted[g]) closest = std::min(closest, d);
    if (own[g]) own_reach = std::max(own_reach, d);
  }
  own_reach_ = own_reach;
  return closest < own_reach + 2.0 * reach;
}

void DistributedSystem::record_events(std::vector<RawContactEvent>& raw) {
  // This rank's: the events of pairs whose lower-id particle it owns, with ids for indices.
  std::vector<RawContactEvent> mine;
  for (RawContactEvent e : raw) {
    if (!view_.owned[e.i]) continue;
    e.i = static_cast<std::uint32_t>(view_.id[e.i]);
    e.j = static_cast<std::uint32_t>(view_.id[e.j]);
    if (e.hit_particle != no_particle) e.hit_particle = static_cast<std::uint32_t>(view_.id[e.hit_particle]);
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
  if (!view_valid_ || update_view_every_step_) update_view();
  std::vector<Vec3> before;
  for (std::size_t k = 0; k < view_.id.size(); ++k)
    if (view_.owned[k]) before.push_back(local_.particles().position[k]);
  std::vector<RawContactEvent> raw;
  std::string failure;
  double own_drift = 0.0;
  try {
    local_.set_raw_event_sink(&raw);
    local_.advance();
    local_.set_raw_event_sink(nullptr);
    for (std::size_t k = 0, o = 0; k < view_.id.size(); ++k)
      if (view_.owned[k]) own_drift = std::max(own_drift, local_.box().minimum_image(local_.particles().position[k] - before[o++]).norm());
  } catch (const std::runtime_error& e) {
    local_.set_raw_event_sink(nullptr);
    failure = e.what();
  }
  owned_behind_ = true;
  time_ = local_.time();
  step_ = local_.step();
  // Every particle's displacement is its owner's (exact) one: their largest bounds the unseen ones'.
  const double step_drift = domain_.layout().max(std::isfinite(own_drift) ? own_drift : 0.0);
  drift_ += step_drift;
  if (failure.empty()) {
    spread_taint();
    failure = tainted_owned_particle();
  }
  agree_on_failure(failure);
  const bool expires = domain_.layout().any(view_expires(step_drift));
  expired_ = expired_ || expires;
  view_valid_ = view_valid_ && !expires;
  note_deepest_contact();
  record_events(raw);
}

void DistributedSystem::note_deepest_contact() {
  const StepStatistics& last = local_.last_step();
  deepest_ = DeepestContact{};
  if (!(last.largest_overlap_fraction > 0.0) && !std::isnan(last.largest_overlap_fraction)) return;
  const std::uint32_t i = last.largest_overlap_i, j = last.largest_overlap_j;
  deepest_.overlap_fraction = last.largest_overlap_fraction;
  deepest_.i = view_.id[i];
  deepest_.j = view_.id[j];
  const ContactHistory* h = local_.history(i, j);
  deepest_.overlap = h != nullptr ? h->overlap : std::numeric_limits<double>::quiet_NaN();
  deepest_.smaller_radius = std::min(local_.particles().radius[i], local_.particles().radius[j]);
}

std::size_t DistributedSystem::owned_count() const {
  pull_owned();
  return owned_.size();
}

const std::vector<ParticleRecord>& DistributedSystem::owned() const {
  pull_owned();
  return owned_;
}

void DistributedSystem::reset_fluid_impulse() {
  pull_owned();
  for (ParticleRecord& r : owned_) r.fluid_impulse = Vec3::Zero();
  impulse_duration_ = 0.0;
  view_valid_ = false;
}

std::vector<Vec3> DistributedSystem::mean_fluid_force() const {
  pull_owned();
  std::vector<Vec3> f;
  f.reserve(owned_.size());
  for (const ParticleRecord& r : owned_) f.push_back(impulse_duration_ > 0.0 ? Vec3(r.fluid_impulse / impulse_duration_) : r.fluid_force);
  return f;
}

void DistributedSystem::mark_positions() {
  // In local_'s view (which pull_owned() copies into owned_ after a step) and in owned_ if current.
  if (local_.size() == view_.id.size())
    for (std::size_t k = 0; k < view_.id.size(); ++k)
      if (view_.owned[k]) view_.marks[k] = local_.particles().position[k];
  if (!owned_behind_)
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

std::size_t DistributedSystem::contact_count() const {
  pull_owned();
  std::size_t mine = 0;
  for (const ContactRecord& c : contacts_) mine += c.history.in_contact ? 1 : 0;
  return static_cast<std::size_t>(std::llround(domain_.layout().sum(static_cast<double>(mine))));
}

namespace {

std::vector<std::byte> pack(const std::vector<DistributedSystem::SharedPart>& parts) {
  std::vector<std::uint64_t> words;
  for (const DistributedSystem::SharedPart& p : parts) {
    words.push_back(p.owned);
    words.push_back(p.shared.size());
    words.insert(words.end(), p.shared.begin(), p.shared.end());
  }
  return bytes_of(words);
}

std::vector<DistributedSystem::SharedPart> unpack(const std::vector<std::byte>& bytes) {
  const std::vector<std::uint64_t> words = values_of<std::uint64_t>(bytes);
  std::vector<DistributedSystem::SharedPart> parts;
  for (std::size_t k = 0; k + 1 < words.size();) {
    DistributedSystem::SharedPart p;
    p.owned = words[k];
    const std::size_t n = static_cast<std::size_t>(words[k + 1]);
    p.shared.assign(words.begin() + static_cast<std::ptrdiff_t>(k + 2), words.begin() + static_cast<std::ptrdiff_t>(k + 2 + n));
    parts.push_back(std::move(p));
    k += 2 + n;
  }
  return parts;
}

// Dense indices for the ids of a union-find.
struct IdIndex {
  std::unordered_map<std::uint64_t, std::size_t> index;
  std::vector<std::uint64_t> id;
  std::size_t of(std::uint64_t i) {
    const auto [it, added] = index.emplace(i, id.size());
    if (added) id.push_back(i);
    return it->second;
  }
};

}  // namespace

DistributedSystem::LocalParts DistributedSystem::local_parts() const {
  // The ids of other ranks' particles that this rank's bonds name, gathered: the members by which
  // parts of agglomerates on different ranks join.
  pull_owned();
  std::vector<std::uint64_t> own_ids;
  own_ids.reserve(owned_.size());
  for (const ParticleRecord& r : owned_) own_ids.push_back(r.id);
  auto owns = [&](std::uint64_t i) { return std::binary_search(own_ids.begin(), own_ids.end(), i); };
  std::vector<std::uint64_t> named;
  for (const ContactRecord& c : contacts_)
    if (c.history.in_contact && !owns(c.partner)) named.push_back(c.partner);
  std::vector<std::uint64_t> shared = values_of<std::uint64_t>(domain_.layout().all_gather_bytes(bytes_of(named)));
  std::sort(shared.begin(), shared.end());
  shared.erase(std::unique(shared.begin(), shared.end()), shared.end());
  auto is_shared = [&](std::uint64_t i) { return std::binary_search(shared.begin(), shared.end(), i); };

  // This rank's bonds joined (its shared particles included, bonded here or not).
  IdIndex ids;
  std::vector<std::pair<std::size_t, std::size_t>> links;
  for (const ContactRecord& c : contacts_)
    if (c.history.in_contact) links.emplace_back(ids.of(c.id), ids.of(c.partner));
  for (std::uint64_t i : own_ids)
    if (is_shared(i)) ids.of(i);
  UnionFind sets(ids.id.size());
  for (const auto& [i, j] : links) sets.unite(i, j);
  std::vector<std::uint64_t> owned_members(ids.id.size(), 0);
  std::vector<std::vector<std::uint64_t>> shared_members(ids.id.size());
  std::uint64_t joined = 0;  // owned particles in some part
  for (std::size_t k = 0; k < ids.id.size(); ++k) {
    const std::size_t root = sets.find(k);
    if (owns(ids.id[k])) {
      ++owned_members[root];
      ++joined;
    }
    if (is_shared(ids.id[k])) shared_members[root].push_back(ids.id[k]);
  }
  LocalParts out;
  out.whole.assign(2, 0.0);
  out.whole[1] = static_cast<double>(own_ids.size() - joined);  // singlets
  for (std::size_t k = 0; k < ids.id.size(); ++k) {
    if (sets.find(k) != k) continue;
    if (!shared_members[k].empty()) {
      out.shared.push_back(SharedPart{owned_members[k], shared_members[k]});
      continue;
    }
    const std::size_t a = static_cast<std::size_t>(owned_members[k]);  // every member is this rank's
    if (out.whole.size() <= a) out.whole.resize(a + 1, 0.0);
    out.whole[a] += 1.0;
  }
  return out;
}

std::map<std::uint32_t, std::size_t> DistributedSystem::size_distribution() const {
  // A distributed union-find: each rank joins the bonds it keeps (those of its lower-id particles);
  // only the parts that other ranks' bonds reach are sent to every rank and joined there; every
  // other agglomerate is counted where it lies, and the counts are summed.
  const LocalParts mine = local_parts();
  const std::vector<SharedPart> parts = unpack(domain_.layout().all_gather_bytes(pack(mine.shared)));
  UnionFind joins(parts.size());
  std::unordered_map<std::uint64_t, std::size_t> part_of;
  for (std::size_t p = 0; p < parts.size(); ++p)
    for (std::uint64_t i : parts[p].shared) {
      const auto [it, added] = part_of.emplace(i, p);
      if (!added) joins.unite(it->second, p);
    }
  std::vector<std::uint64_t> size(parts.size(), 0);
  for (std::size_t p = 0; p < parts.size(); ++p) size[joins.find(p)] += parts[p].owned;
  std::vector<double> counts(static_cast<std::size_t>(domain_.layout().max(static_cast<double>(mine.whole.size()))), 0.0);
  std::copy(mine.whole.begin(), mine.whole.end(), counts.begin());
  domain_.layout().sum(counts);
  std::map<std::uint32_t, std::size_t> n;
  for (std::size_t a = 1; a < counts.size(); ++a)
    if (counts[a] > 0.0) n[static_cast<std::uint32_t>(a)] = static_cast<std::size_t>(std::llround(counts[a]));
  for (std::size_t p = 0; p < parts.size(); ++p)
    if (joins.find(p) == p) ++n[static_cast<std::uint32_t>(size[p])];
  return n;
}

void DistributedSystem::advance_to(double end_time) {
  const double dt = parameters_.time_steps.particle;
  while (time_ < end_time - 0.5 * dt) advance();
}

SystemState DistributedSystem::gathered_state() const {
  pull_owned();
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
