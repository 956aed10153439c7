#pragma once
// dem::DistributedSystem: the DEM (dem/system.hpp) with its particles spread over MPI ranks by the
// flow's x slabs (dem/particle_domain.hpp; docs/mpi.md, "Particles on ranks").
//
// Each rank owns the particles of its slab and, at every particle step:
//   1. receives copies (ghosts) of the other ranks' particles within `ghost_width` of its slab, and
//      the pair histories of ghosts' pairs (a history travels with its lower-id particle);
//   2. runs one step of a serial dem::System on its particles and ghosts, ordered by id, so that it
//      visits pairs in the serial order; a cluster spanning ranks is integrated on each of them
//      from the same inputs;
//   3. keeps its own particles' new states and the histories of the pairs whose lower-id particle
//      it owns, and the raw contact events of those pairs;
//   4. gathers the raw events of every rank on the root, where one EventRecorder decides sticking,
//      rebound and breakage for the whole run as a serial run's recorder does;
//   5. sends every particle that left its slab, with its histories, to its new owner.
// The result is the serial one as long as every cluster with a member of a rank lies inside the
// rank's view, `ghost_width − required_ghost_depth()` from its slab: advance() checks it and throws
// std::runtime_error naming the width if a cluster reaches further (an agglomerate spanning ranks
// wider than the ghost layer).
//
// Fluid sampling. With FluidSampling::linearised and a field that linearises, each rank
// linearises the field at its own particles only, when the field changes, and the linearisations
// travel with the particles and their ghosts: a rank needs the field only where its slab's
// particles are (its halo, for a DNS on slabs). Otherwise every rank samples the field at its
// particles and ghosts at every step, so the field must be one every rank can sample anywhere
// (analytic fields).
// This is the reference implementation of the decomposition: it rebuilds the rank's System (its
// candidate list included) at every step (docs/mpi.md).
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

// A pair in contact, by particle ids (i < j).
struct BondIds {
  std::uint64_t i = 0, j = 0;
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
                    const SystemState& whole);

  // As System::set_fluid_field; the field must be the same on every rank.
  void set_fluid_field(std::shared_ptr<const FluidField> field, FluidUpdate update = FluidUpdate::changed);
  void advance();
  void advance_to(double end_time);

  double time() const { return time_; }
  std::uint64_t step() const { return step_; }
  std::size_t owned_count() const { return owned_.size(); }
  // The rank's local System's (of every step so far) and its threads.
  const System::AdvanceTiming& advance_timing() const { return local_.advance_timing(); }
  ThreadPool* thread_pool() const { return local_.thread_pool(); }
  // The whole run's events on the root (empty on the other ranks); the caller may annotate them.
  const EventRecorder& events() const { return recorder_; }
  EventRecorder& events() { return recorder_; }
  // Every particle and contact, by id, on every rank (collective); events: the root's recorder.
  SystemState gathered_state() const;

  // This rank's particles, sorted by id.
  const std::vector<ParticleRecord>& owned() const { return owned_; }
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
  // Collective: the pairs in contact (bonds) of the whole system, and N(A) of its agglomerates
  // (the union-find of dem/agglomerate.hpp over the bonds gathered on every rank).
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

 private:
  struct View;
  View build_view() const;
  void check_view(const View& view) const;
  void keep_owned(const View& view);
  void record_events(const View& view, std::vector<RawContactEvent>& raw);
  bool uses_linearisation() const;
  void linearise_owned();
  // Throws on every rank if `local_failure` (this rank's message, "" if none) is not empty on some rank.
  void agree_on_failure(const std::string& local_failure) const;
  void note_deepest_contact(const View& view);
  std::vector<BondIds> gathered_bonds() const;  // every rank's bonds (ids)

  SystemParameters parameters_;
  ParticleDomain domain_;
  double ghost_width_;
  double required_depth_;
  System local_;
  std::shared_ptr<const FluidField> field_;
  EventRecorder recorder_;  // the root's
  double time_ = 0.0;
  std::uint64_t step_ = 0;
  double impulse_duration_ = 0.0;
  bool fluid_forces_stale_ = true;
  bool anchors_stale_ = true;
  bool contact_forces_valid_ = false;
  std::vector<ParticleRecord> owned_;   // sorted by id
  std::vector<ContactRecord> contacts_;  // whose lower-id particle is owned, sorted by id
  std::size_t particle_count_ = 0;
  DeepestContact deepest_;
};

}  // namespace agglo::dem
