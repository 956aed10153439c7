#pragma once
// dem::DistributedSystem: the DEM (dem/system.hpp) with its particles spread over MPI ranks by the
// flow's x slabs (dem/particle_domain.hpp; docs/mpi.md, "Particles on ranks").
//
// Each rank owns the particles of its slab. Its System (dem/system.hpp) holds its particles and
// copies (ghosts) of the other ranks' particles within `ghost_width` of its slab, ordered by id so
// that it visits pairs in the serial order, and is kept from step to step:
//   1. at a view update — the first step after the field changes, and any step the view would no
//      longer be exact for — every particle that left its slab goes to its new owner with its pair
//      histories, the owners linearise the field at their particles, and each rank receives the
//      ghosts and the pair histories of ghosts' pairs (a history travels with its lower-id
//      particle) and restores its System from them;
//   2. at every particle step each rank advances its whole System: its own particles, and the
//      ghosts, redundantly. A cluster spanning ranks is integrated on each of them from the same
//      inputs. A ghost near the outer edge of the view misses the particles beyond it, so its state
//      is not the serial one; that error spreads inward by at most one candidate pair, or one
//      whole cluster, per step. Each rank follows it exactly: it marks "tainted" the ghosts within
//      reach of what it cannot see (the edge of the view, moved in by the largest displacement of
//      any particle since the update), and after each step every particle that shares a candidate
//      pair with a tainted one, and every member of a cluster with such a particle. Its own
//      particles must stay untainted — they are then the serial run's — so the ranks update the
//      view before the step after which a tainted group (a connected set of candidate pairs and
//      clusters) could come within two contact ranges of a group holding the rank's particles;
//   3. the raw contact events of the pairs whose lower-id particle a rank owns are gathered on the
//      root, where one EventRecorder decides sticking, rebound and breakage for the whole run as a
//      serial run's recorder does.
// Between updates a rank keeps the particles it owned at the last one, even when they drift out of
// its slab (they move less than a neighbour range in a fluid step). Each update takes a view as
// wide as the rank's widest group of own particles needs, within `ghost_width` (choose_width()).
// The result is the serial one as long as no particle of a rank is tainted: advance() checks it and
// throws std::runtime_error naming the ghost width if one is — a cluster with a member of the rank
// reaching farther than `ghost_width − required_ghost_depth()` from its slab (an agglomerate
// spanning ranks wider than the ghost layer), or, exceptionally, a chain of new contacts joining a
// tainted group to the rank's particles within one step.
//
// Fluid sampling. With FluidSampling::linearised and a field that linearises, each rank
// linearises the field at its own particles only, when the field changes, and the linearisations
// travel with the particles and their ghosts: a rank needs the field only where its slab's
// particles are (its halo, for a DNS on slabs). Otherwise every rank samples the field at its
// particles and ghosts at every step, so the field must be one every rank can sample anywhere
// (analytic fields).
// With `update_view_every_step`, the view is updated at every particle step (the reference form of
// the decomposition, for tests and comparison; docs/mpi.md).
// Collective: every rank calls every member but the accessors. A failure of one rank's step (a
// particle that is not finite, a cluster wider than the view) is raised on every rank, with the
// first failing rank's message, so that no rank waits in a collective for one that gave up.
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "dem/events.hpp"
#include "dem/fluid_field.hpp"
#include "dem/particle_domain.hpp"
#include "dem/system.hpp"

namespace agglo::dem {

// One particle's entries of a SystemState, by id (plain data, sent as bytes).
struct ParticleRecord {
  std::uint64_t id = 0;
  Vec3 position = Vec3::Zero(), velocity = Vec3::Zero(), angular_velocity = Vec3::Zero();
  double radius = 0.0, density = 0.0, mass = 0.0, inertia = 0.0;
  Vec3 contact_force = Vec3::Zero(), contact_torque = Vec3::Zero();
  Vec3 fluid_force = Vec3::Zero(), fluid_torque = Vec3::Zero(), fluid_impulse = Vec3::Zero();
  double volume_fraction = 0.0;
  double last_hit_time = 0.0;
  // The particle's linearisation of the current field (FluidSampling::linearised), computed by its
  // owner at the field's update and carried with it, so that its ghosts see the owner's values.
  FluidLinearisation anchor;
  // The position mark_positions() last recorded (the coupling's middle of a fluid step), carried
  // with the particle to its later owners.
  Vec3 mark = Vec3::Zero();
};
ParticleRecord particle_record(const SystemState& state, std::size_t k, std::uint64_t id);
void append_particle(SystemState& state, const ParticleRecord& r);

// A pair history with the ids of its pair (id < partner), placed at its lower-id particle.
struct ContactRecord {
  std::uint64_t id = 0;       // the lower id
  std::uint64_t partner = 0;  // the higher id
  Vec3 position = Vec3::Zero();  // of particle `id`: routes the record with it
  ContactHistory history;
};

// The depth into the ghost layer a rank's clusters may reach: the neighbour range of the largest
// particle (2 r + interaction gap + twice the Verlet skin) plus the volume-fraction sampling
// radius (r + sampling factor · r).
double required_ghost_depth(const SystemParameters& parameters, double largest_radius);

class DistributedSystem {
 public:
  // `whole`: every particle's state, particle k with id k, and every contact (events empty), the
  // same on every rank; each rank keeps its own. Throws std::invalid_argument naming the ghost
  // width unless it exceeds required_ghost_depth() of the largest particle.
  DistributedSystem(const SystemParameters& parameters, const ParticleDomain& domain, double ghost_width,
                    const SystemState& whole, bool update_view_every_step = false);

  // As System::set_fluid_field; the field must be the same on every rank.
  void set_fluid_field(std::shared_ptr<const FluidField> field, FluidUpdate update = FluidUpdate::changed);
  void advance();
  void advance_to(double end_time);

  double time() const { return time_; }
  std::uint64_t step() const { return step_; }
  std::size_t owned_count() const;
  // View updates (step 1 above) so far, and the particles (own and ghosts) of the rank's System.
  std::uint64_t view_updates() const { return view_updates_; }
  std::size_t local_count() const { return view_.id.size(); }
  // The width of the current view: within the constructor's ghost width, as wide as the rank's
  // widest agglomerate needs (choose_width(), docs/mpi.md).
  double view_width() const { return width_; }
  // The rank's local System's (of every step so far; transport includes the owners' linearisations
  // at view updates) and its threads.
  System::AdvanceTiming advance_timing() const;
  ThreadPool* thread_pool() const { return local_.thread_pool(); }
  // The whole run's events on the root (empty on the other ranks); the caller may annotate them.
  const EventRecorder& events() const { return recorder_; }
  EventRecorder& events() { return recorder_; }
  // Every particle and contact, by id, on every rank (collective); events: the root's recorder.
  SystemState gathered_state() const;

  // This rank's particles (those it owned at the last view update), sorted by id.
  const std::vector<ParticleRecord>& owned() const;
  // As System::reset_fluid_impulse and System::mean_fluid_force, for this rank's particles (in the
  // order of owned()).
  void reset_fluid_impulse();
  std::vector<Vec3> mean_fluid_force() const;
  // Records every particle's position as its mark. Then, collectively, forces_at_marks() gives each
  // rank the particles whose mark lies in its slab — the ones it owned when marking — with their
  // marks and mean fluid forces, by id, from whichever rank owns them now (one all-to-all).
  void mark_positions();
  struct MarkedForces {
    std::vector<Vec3> positions, forces;
  };
  MarkedForces forces_at_marks() const;
  // Collective: the pairs in contact (bonds) of the whole system, and N(A) of its agglomerates, on
  // every rank: a distributed union-find — each rank joins its own bonds, and only the parts of
  // agglomerates that other ranks' bonds reach are sent to every rank (O(parts on slab boundaries)).
  std::size_t contact_count() const;
  std::map<std::uint32_t, std::size_t> size_distribution() const;
  std::size_t size() const { return particle_count_; }  // of the whole system
  // The deepest contact this rank integrated in the last step (System::last_step(), ids for the
  // pair) and its overlap.
  struct DeepestContact {
    double overlap_fraction = 0.0;  // overlap / smaller radius
    std::uint64_t i = 0, j = 0;
    double overlap = 0.0;
    double smaller_radius = 0.0;
  };
  DeepestContact deepest_contact() const { return deepest_; }

  // A part of an agglomerate on one rank that other ranks' bonds also reach: its members the rank
  // owns (counted there) and its members other ranks' bonds name (the ids joining it to their parts).
  struct SharedPart {
    std::uint64_t owned = 0;
    std::vector<std::uint64_t> shared;
  };

 private:
  // The rank's particles and ghosts as one serial system state, ordered by id.
  struct View {
    SystemState state;
    std::vector<FluidLinearisation> anchors;
    std::vector<Vec3> marks;
    std::vector<std::uint64_t> id;  // of each local particle
    std::vector<char> owned;        // whether this rank owns it
  };
  View build_view() const;
  void update_view();
  void pull_owned() const;  // owned_, contacts_ and the step's flags from local_, if behind it
  void record_events(std::vector<RawContactEvent>& raw);
  bool uses_linearisation() const;
  void linearise_owned();
  // Throws on every rank if `local_failure` (this rank's message, "" if none) is not empty on some rank.
  void agree_on_failure(const std::string& local_failure) const;
  void note_deepest_contact();
  // size_distribution()'s first stage (collective): the counts of the agglomerates wholly on this
  // rank (whole[A]) and the parts it shares with other ranks.
  struct LocalParts {
    std::vector<double> whole;
    std::vector<SharedPart> shared;
  };
  LocalParts local_parts() const;
  // The taint of step 2 (header comment): its start at a view update, its spread after a step, a
  // tainted particle of this rank (the message, "" if none), and whether the next step could taint one.
  double slab_distance(std::size_t k) const;
  void start_taint();
  void spread_taint();
  std::string tainted_owned_particle() const;
  bool view_expires(double step_drift);  // also notes own_reach_
  void choose_width();  // collective

  SystemParameters parameters_;
  ParticleDomain domain_;
  double ghost_width_;  // the widest view
  double width_;        // of the current view (choose_width())
  double required_depth_;
  double contact_range_;  // 2 r + interaction gap of the largest particles
  bool update_view_every_step_;
  System local_;
  View view_;
  std::shared_ptr<const FluidField> field_;
  EventRecorder recorder_;  // the root's
  double time_ = 0.0;
  std::uint64_t step_ = 0;
  bool anchors_stale_ = true;
  bool view_valid_ = false;   // local_ holds the view of the current state
  // Set by each step: owned_, contacts_ and the flags below are behind local_ until pull_owned().
  mutable bool owned_behind_ = false;
  mutable double impulse_duration_ = 0.0;
  mutable bool fluid_forces_stale_ = true;
  mutable bool contact_forces_valid_ = false;
  mutable std::vector<ParticleRecord> owned_;   // sorted by id
  mutable std::vector<ContactRecord> contacts_;  // whose lower-id particle is owned, sorted by id
  std::vector<char> taint_;  // per local particle
  double drift_ = 0.0;       // the largest displacement of any particle since the view update
  double own_reach_ = 0.0;   // the farthest beyond the slab a group of the rank's particles reached at the last step
  bool expired_ = false;     // a view ran out before the field changed, since the last update
  int calm_updates_ = 0;
  std::uint64_t view_updates_ = 0;
  double linearise_seconds_ = 0.0;
  std::size_t particle_count_ = 0;
  DeepestContact deepest_;
};

}  // namespace agglo::dem
