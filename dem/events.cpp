#include "dem/events.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "model/run_folder_format.hpp"

namespace agglo::dem {

namespace {
std::uint64_t key_of(std::uint32_t i, std::uint32_t j) { return (static_cast<std::uint64_t>(i) << 32) | j; }
bool same_double(double a, double b) { return a == b || (std::isnan(a) && std::isnan(b)); }
// Times are sums of time steps: a contact formed at t and tested at t + tau_C must count as having
// lasted tau_C despite rounding.
bool lasted(double duration, double tau) { return duration >= tau * (1.0 - 1e-9); }
}  // namespace

void EventOptions::validate() const {
  if (!(critical_contact_time > 0.0) || !std::isfinite(critical_contact_time)) {
    std::ostringstream m;
    m << "critical contact time tau_C = " << critical_contact_time << " is not allowed: must be > 0";
    throw std::invalid_argument(m.str());
  }
  if (!(collision_window >= 0.0) || !std::isfinite(collision_window)) {
    std::ostringstream m;
    m << "collision window = " << collision_window << " is not allowed: must be >= 0";
    throw std::invalid_argument(m.str());
  }
}

std::string to_string(ContactOutcome o) {
  switch (o) {
    case ContactOutcome::pending: return "pending";
    case ContactOutcome::sticking: return "sticking";
    case ContactOutcome::rebound: return "rebound";
  }
  return "?";
}

// The values of the mechanism column of breakages.csv (model/run_folder_format.hpp).
std::string to_string(BreakageMechanism m) {
  using model::run_folder_format::BreakagesCsv;
  return std::string(m == BreakageMechanism::collision ? BreakagesCsv::collision : BreakagesCsv::shear);
}

bool CollisionEvent::operator==(const CollisionEvent& o) const {
  return time == o.time && particle_i == o.particle_i && particle_j == o.particle_j && size_i == o.size_i &&
         size_j == o.size_j && impact_normal_velocity == o.impact_normal_velocity && outcome == o.outcome &&
         same_double(contact_duration, o.contact_duration) && contact_point == o.contact_point && same_double(q, o.q);
}

bool BreakageEvent::operator==(const BreakageEvent& o) const {
  return time == o.time && particle_i == o.particle_i && particle_j == o.particle_j &&
         bond_formed_at == o.bond_formed_at && size_before == o.size_before && fragment_i == o.fragment_i &&
         fragment_j == o.fragment_j && mechanism == o.mechanism && last_hit_time == o.last_hit_time &&
         hit_particle == o.hit_particle && contact_point == o.contact_point && same_double(q, o.q);
}

BreakageAttribution attribute_breakage(const BreakageEvent& b, const std::vector<CollisionEvent>& collisions,
                                       std::int64_t latest_collision) {
  BreakageAttribution a;
  a.target_size = b.size_before;
  if (b.mechanism != BreakageMechanism::collision || b.hit_particle == no_particle) return a;
  const std::uint32_t h = b.hit_particle;
  // A hit of h's agglomerate after the bond formed; the bond's own forming contact is no hit (h
  // may have been a singlet then).
  auto is_hit = [&](std::size_t c) {
    const CollisionEvent& e = collisions[c];
    const bool own = (e.particle_i == b.particle_i && e.particle_j == b.particle_j) ||
                     (e.particle_i == b.particle_j && e.particle_j == b.particle_i);
    return (e.particle_i == h || e.particle_j == h) && !own && e.time >= b.bond_formed_at && e.time <= b.time;
  };
  std::int64_t trigger = -1;
  if (latest_collision >= 0 && static_cast<std::size_t>(latest_collision) < collisions.size() &&
      is_hit(static_cast<std::size_t>(latest_collision))) {
    trigger = latest_collision;
  } else {
    // No hint, or h was hit again after the break within the same step: search back.
    for (std::size_t c = collisions.size(); c-- > 0;) {
      if (collisions[c].time < b.bond_formed_at) break;
      if (is_hit(c)) {
        trigger = static_cast<std::int64_t>(c);
        break;
      }
    }
  }
  if (trigger < 0) return a;
  const CollisionEvent& c = collisions[static_cast<std::size_t>(trigger)];
  const bool target_is_i = c.particle_i == h;
  a.trigger = trigger;
  a.target_size = target_is_i ? c.size_i : c.size_j;
  a.hitter_size = target_is_i ? c.size_j : c.size_i;
  return a;
}

EventRecorder::EventRecorder(const EventOptions& options) : options_(options) { options.validate(); }

void EventRecorder::record(const RawContactEvent& e, std::vector<std::size_t>* new_collisions,
                           std::vector<std::size_t>* new_breakages) {
  const std::uint64_t key = key_of(e.i, e.j);
  auto open_at = [&](std::uint64_t k) {
    return std::lower_bound(state_.open.begin(), state_.open.end(), k,
                            [](const PendingContact& p, std::uint64_t v) { return p.key < v; });
  };
  if (e.kind == RawContactEvent::Kind::formed) {
    if (e.internal) {
      ++state_.counters.internal_contacts;
      return;
    }
    CollisionEvent c;
    c.time = e.time;
    c.particle_i = e.i;
    c.particle_j = e.j;
    c.size_i = e.size_i;
    c.size_j = e.size_j;
    c.impact_normal_velocity = e.impact_normal_velocity;
    c.contact_point = e.contact_point;
    const std::uint64_t index = state_.collisions.size();
    state_.collisions.push_back(c);
    ++state_.counters.collisions;
    state_.undecided.push_back(PendingContact{key, index});
    auto it = open_at(key);
    if (it != state_.open.end() && it->key == key) {
      it->event = index;  // cannot happen for a consistent history; keep the newest
    } else {
      state_.open.insert(it, PendingContact{key, index});
    }
    if (new_collisions) new_collisions->push_back(index);
    return;
  }
  // A contact broke.
  ++state_.counters.bond_ruptures;
  const double duration = e.time - e.formed_at;
  auto it = open_at(key);
  if (it != state_.open.end() && it->key == key) {
    CollisionEvent& c = state_.collisions[it->event];
    c.contact_duration = duration;
    if (c.outcome == ContactOutcome::pending) {
      c.outcome = lasted(duration, options_.critical_contact_time) ? ContactOutcome::sticking : ContactOutcome::rebound;
      ++(c.outcome == ContactOutcome::rebound ? state_.counters.rebounds : state_.counters.sticking);
      const std::uint64_t index = it->event;
      std::erase_if(state_.undecided, [&](const PendingContact& p) { return p.event == index; });
    }
    state_.open.erase(it);
  }
  if (e.splits && lasted(duration, options_.critical_contact_time)) {
    BreakageEvent b;
    b.time = e.time;
    b.particle_i = e.i;
    b.particle_j = e.j;
    b.bond_formed_at = e.formed_at;
    b.size_before = e.size_before;
    b.fragment_i = e.fragment_i;
    b.fragment_j = e.fragment_j;
    b.last_hit_time = e.last_hit_time;
    b.contact_point = e.contact_point;
    const bool hit = e.last_hit_time > e.formed_at && e.last_hit_time >= e.time - options_.collision_window;
    b.mechanism = hit ? BreakageMechanism::collision : BreakageMechanism::shear;
    b.hit_particle = hit ? e.hit_particle : no_particle;
    ++state_.counters.breakages;
    ++(hit ? state_.counters.collision_breakages : state_.counters.shear_breakages);
    if (new_breakages) new_breakages->push_back(state_.breakages.size());
    state_.breakages.push_back(b);
  }
}

void EventRecorder::decide(double time) {
  std::erase_if(state_.undecided, [&](const PendingContact& p) {
    CollisionEvent& c = state_.collisions[p.event];
    if (!lasted(time - c.time, options_.critical_contact_time)) return false;
    c.outcome = ContactOutcome::sticking;
    ++state_.counters.sticking;
    return true;
  });
}

std::string EventRecorder::check_consistency() const {
  const EventCounters& n = state_.counters;
  std::ostringstream m;
  if (n.collisions != n.sticking + n.rebounds + state_.undecided.size()) {
    m << "N_C = " << n.collisions << " differs from N_S + N_R + undecided = " << n.sticking << " + " << n.rebounds
      << " + " << state_.undecided.size() << "; ";
  }
  if (n.breakages != n.collision_breakages + n.shear_breakages) m << "N_B differs from N_B_collision + N_B_shear; ";
  if (n.breakages > n.bond_ruptures) m << "more breakages than broken bonds; ";
  if (n.collisions != state_.collisions.size()) m << "collision log length differs from N_C; ";
  if (n.breakages != state_.breakages.size()) m << "breakage log length differs from N_B; ";
  for (const auto& b : state_.breakages) {
    if (!lasted(b.time - b.bond_formed_at, options_.critical_contact_time) || b.fragment_i == 0 || b.fragment_j == 0 ||
        b.fragment_i + b.fragment_j > b.size_before) {
      m << "breakage at t = " << b.time << " of bond " << b.particle_i << "-" << b.particle_j
        << " is inconsistent (bond age " << b.time - b.bond_formed_at << ", fragments " << b.fragment_i << " + "
        << b.fragment_j << " of " << b.size_before << "); ";
      break;
    }
  }
  return m.str();
}

}  // namespace agglo::dem
