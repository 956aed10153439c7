#pragma once
// Collision, sticking, rebound and breakage events (paper Sec. 2.4, criteria (a)-(c)).
//
//  * Collision: a contact forms (PairEvent::collision, h reaches h_min) between two bodies that
//    were different agglomerates just before. Recorded with the normal impact velocity v_n and the
//    sizes A_i, A_j of both bodies before the collision. A contact that forms between two members
//    of the same agglomerate (a loop closing) is counted apart as an internal contact, not as a
//    collision, and is not a hit.
//  * Rebound: the contact of a collision breaks after a contact duration tau < tau_C.
//    Sticking: the contact of a collision lasts tau_C (ages compared with a relative tolerance of 1e-9) (decided at t_formed + tau_C, or at the break
//    if the contact breaks later than that). So N_C = N_S + N_R + (collisions still undecided).
//  * Breakage: a bond whose age is >= tau_C breaks and the two particles are no longer connected
//    (checked on the bond graph right after the break). Several bonds breaking in the same
//    collision step that split off the same fragment count once.
//    Collision-induced if a particle of the broken agglomerate was hit (took part in a collision)
//    after the broken bond formed and no longer than `collision_window` before the breakage;
//    shear-induced otherwise. Default window: tau_C (= 0.005, the longest a rebound contact can
//    last, i.e. the time scale of one impact).
//  * The agglomerate that broke (paper Sec. 3.3-3.4: "a collision-induced breakage of an
//    agglomerate hit by another body"): for a collision-induced breakage, the body the broken bond
//    belonged to when it was hit — its component in the graph of the contacts that formed before
//    the latest hit, so that a hitter still attached to it is not part of it. `hit_particle` is a
//    particle of that body taken by the latest hit; the trigger collision of that particle gives
//    the target's and the hitter's sizes at the hit (dem/dnsdem.cpp). For a shear-induced
//    breakage, the target is the whole body at the break (`size_before`).
//  Q at the contact point: a slot the system fills when the fluid field provides the gradient
//  (unnormalised Q = (|R|^2 - |S|^2)/2; NaN otherwise).
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "dem/types.hpp"

namespace agglo::dem {

struct EventOptions {
  double critical_contact_time = 0.005;  // tau_C (paper Sec. 2.4)
  double collision_window = 0.005;       // how long a hit counts as the cause of a breakage
  void validate() const;                 // std::invalid_argument naming the field
};

// (Not CollisionOutcome: dem/collision_experiment.hpp owns that name for the two-body experiment.)
enum class ContactOutcome { pending, sticking, rebound };
enum class BreakageMechanism { collision, shear };
std::string to_string(ContactOutcome);
std::string to_string(BreakageMechanism);

inline constexpr std::uint32_t no_particle = std::numeric_limits<std::uint32_t>::max();

struct CollisionEvent {
  double time = 0.0;
  std::uint32_t particle_i = 0, particle_j = 0;
  std::uint32_t size_i = 1, size_j = 1;  // agglomerate sizes A before the collision
  double impact_normal_velocity = 0.0;   // v_n > 0
  ContactOutcome outcome = ContactOutcome::pending;
  double contact_duration = std::numeric_limits<double>::quiet_NaN();  // NaN while the contact lasts
  Vec3 contact_point = Vec3::Zero();
  double q = std::numeric_limits<double>::quiet_NaN();
  bool operator==(const CollisionEvent&) const;
};

struct BreakageEvent {
  double time = 0.0;
  std::uint32_t particle_i = 0, particle_j = 0;  // the broken bond
  double bond_formed_at = 0.0;
  std::uint32_t size_before = 0;                  // A of the body holding the bond right before the break
                                                  // (the target plus a hitter still attached to it)
  std::uint32_t fragment_i = 0, fragment_j = 0;   // sizes of the two fragments
  BreakageMechanism mechanism = BreakageMechanism::shear;
  double last_hit_time = -std::numeric_limits<double>::infinity();  // latest hit of the agglomerate
  std::uint32_t hit_particle = no_particle;        // a particle of the target taken by its latest hit
  Vec3 contact_point = Vec3::Zero();
  double q = std::numeric_limits<double>::quiet_NaN();
  bool operator==(const BreakageEvent&) const;
};

// What the integrator reports from one collision step, with the bond-graph facts it alone knows.
struct RawContactEvent {
  enum class Kind { formed, broken } kind = Kind::formed;
  double time = 0.0;
  std::uint32_t i = 0, j = 0;  // i < j
  Vec3 contact_point = Vec3::Zero();
  // formed:
  double impact_normal_velocity = 0.0;
  bool internal = false;  // i and j already in the same agglomerate
  std::uint32_t size_i = 1, size_j = 1;
  // broken:
  double formed_at = 0.0;
  bool splits = false;  // i and j disconnected after the break (and not already counted this step)
  std::uint32_t size_before = 0, fragment_i = 0, fragment_j = 0;
  double last_hit_time = -std::numeric_limits<double>::infinity();  // latest hit of the agglomerate
  std::uint32_t hit_particle = no_particle;  // a particle of the target taken by the latest hit (above)
};

struct EventCounters {
  std::uint64_t collisions = 0;            // N_C
  std::uint64_t sticking = 0;              // N_S
  std::uint64_t rebounds = 0;              // N_R
  std::uint64_t breakages = 0;             // N_B
  std::uint64_t collision_breakages = 0;   // N_B_collision
  std::uint64_t shear_breakages = 0;       // N_B_shear
  std::uint64_t internal_contacts = 0;     // contacts formed inside one agglomerate
  std::uint64_t bond_ruptures = 0;         // every bond that broke (with or without fragmentation)
  bool operator==(const EventCounters&) const = default;
};

struct PendingContact {
  std::uint64_t key = 0;       // (i << 32) | j
  std::uint64_t event = 0;     // index into the collision log
  bool operator==(const PendingContact&) const = default;
};

// Plain state of the recorder (checkpointed with the system).
struct EventLogState {
  EventCounters counters;
  std::vector<CollisionEvent> collisions;
  std::vector<BreakageEvent> breakages;
  std::vector<PendingContact> undecided;   // collisions whose outcome is pending
  std::vector<PendingContact> open;        // collisions whose contact still lasts (sorted by key)
  bool operator==(const EventLogState&) const = default;
};

// The trigger collision of a breakage (index into the collision log, or -1) and the sizes, just
// before that collision, of the agglomerate that broke and of the body that hit it. The trigger is
// the latest collision, up to the break, of b.hit_particle (a particle of the target): its side of
// the collision is the target as it was hit, the other side the hitter. Shear-induced breakages (and
// a collision-induced one whose trigger is not in the log) have no trigger and no hitter (-1), and
// the body at the break as their target. `latest_collision` is a hint: the latest collision of
// b.hit_particle if the caller keeps it (else -1: the log is searched back to the bond's formation).
struct BreakageAttribution {
  std::int64_t trigger = -1;
  std::uint32_t target_size = 0;
  std::int64_t hitter_size = -1;
};
BreakageAttribution attribute_breakage(const BreakageEvent& b, const std::vector<CollisionEvent>& collisions,
                                       std::int64_t latest_collision = -1);

class EventRecorder {
 public:
  explicit EventRecorder(const EventOptions& options = {});
  const EventOptions& options() const { return options_; }

  // Events of one step in time order. Returns the indices of the new collision and breakage log
  // entries through the optional out-vectors (for filling Q).
  void record(const RawContactEvent& e, std::vector<std::size_t>* new_collisions = nullptr,
              std::vector<std::size_t>* new_breakages = nullptr);
  // Decides sticking for every pending collision whose contact has lasted tau_C by time t.
  void decide(double time);

  const EventCounters& counters() const { return state_.counters; }
  const std::vector<CollisionEvent>& collisions() const { return state_.collisions; }
  const std::vector<BreakageEvent>& breakages() const { return state_.breakages; }
  std::vector<CollisionEvent>& collisions() { return state_.collisions; }
  std::vector<BreakageEvent>& breakages() { return state_.breakages; }
  std::size_t undecided() const { return state_.undecided.size(); }

  const EventLogState& state() const { return state_; }
  void restore(const EventLogState& state) { state_ = state; }
  // The consistency rules: N_C = N_S + N_R + undecided, N_B = N_B_collision + N_B_shear,
  // breakages <= bond ruptures, sizes positive. Returns an empty string or what is wrong.
  std::string check_consistency() const;

 private:
  EventOptions options_;
  EventLogState state_;
};

}  // namespace agglo::dem
