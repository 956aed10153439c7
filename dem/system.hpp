#pragma once
// dem::System: the DEM of the DNS-DEM (paper Sec. 2.2 and 2.4). Particles in the periodic box,
// fluid forces from a FluidField, pair interactions from PairInteraction (dem/contact.hpp),
// multiple time steps (dem/integrator.hpp), agglomerates (dem/agglomerate.hpp) and events
// (dem/events.hpp). Everything dimensionless (docs/design.md §2).
//
// Use:
//   System dem(parameters);
//   dem.add_particles(seed_monodisperse(...));
//   dem.set_fluid_field(field);               // after every flow step (every dt_F)
//   while (...) dem.advance();                 // one particle step dt_P
//   dem.mean_fluid_force() ...                 // two-way coupling: F^F_n averaged since the last reset
// Results are bit-identical for any thread count and after state() / restore().
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include "dem/agglomerate.hpp"
#include "dem/candidates.hpp"
#include "dem/cluster_integrator.hpp"
#include "dem/clusters.hpp"
#include "dem/contact.hpp"
#include "dem/events.hpp"
#include "dem/fluid_field.hpp"
#include "dem/fluid_force.hpp"
#include "dem/integrator.hpp"
#include "dem/neighbor.hpp"
#include "dem/pair_history.hpp"
#include "dem/particles.hpp"
#include "dem/particles_parallel.hpp"

namespace agglo::dem {

// How the flow seen by a particle is sampled between updates of the fluid field.
//   every-step: interpolate the grid at the particle's position at every particle step (and twice
//               per particle step for particles integrated with dt_C).
//   linearised: interpolate u, omega and their derivatives once per fluid update at each particle
//               and carry them along its path to first order, u(x) = u(x0) + (du/dx)(x - x0). Over
//               one fluid step a particle moves |v| dt_F ~ 1.5e-3 (3 % of the 128^3 grid spacing), so
//               the neglected term (1/2) d2u |x - x0|^2 ~ 2e-4 is below the cubic interpolation error
//               itself; it needs one gather per particle per dt_F instead of one per dt_P. Fields
//               that cannot linearise (FluidField::provides_linearisation) are sampled every step.
enum class FluidSampling { every_step, linearised };
FluidSampling parse_fluid_sampling(const std::string& keyword);  // "every-step" | "linearised"

struct SystemParameters {
  double box_length = 6.283185307179586;                        // L, box [0, L)^3
  TimeSteps time_steps;                                         // dt_P = 2.5e-4, dt_C = 6.25e-6
  FluidProperties fluid;                                        // nu = 0.001, rho_f = 1
  std::vector<std::string> fluid_forces = paper_fluid_force_laws();  // keywords of dem/fluid_force.hpp
  double volume_fraction_sampling_factor = 4.0;                 // sampling radius / r_p for phi (eq:di)
  ContactParameters contact;                                    // dem/contact.hpp
  EventOptions events;                                          // tau_C, collision window
  double neighbor_skin_factor = 2.0;                            // Verlet skin of the candidate list / r_max
  int threads = 1;                                              // force loops; results do not depend on it
  FluidSampling fluid_sampling = FluidSampling::every_step;     // dnsdem uses linearised
  // Settled clusters (TimeSteps::bonded > 0, dem/integrator.hpp): a contact counts as settled this
  // long after it formed, and a cluster only if none of its members was hit within it. 0.01 is
  // six periods of the bonded normal vibration of the paper's St 5.8 / Ad 6.4 particle (E = 1e7),
  // over which its damping (e0 = 0.55) takes the impact's vibration down by e^-7.
  double bond_settle_time = 0.01;
  // Rigid settled agglomerates (dem/rigid_cluster.hpp; 0 = off): a settled cluster whose
  // quasi-static bond loads all stay below this fraction of their limits (tensile F_C, sliding,
  // twisting, rolling: PairInteraction::bond_limits), and none of whose bonds is slipping, moves as
  // one rigid body over the particle step. Otherwise it is integrated with dt_B (or dt_C). In [0, 1).
  double rigid_load_fraction = 0.0;
  void validate() const;  // std::invalid_argument naming the bad field
};

// Whether the field handed to set_fluid_field differs from the one the current forces were computed with.
enum class FluidUpdate { changed, unchanged };

// The complete dynamic state (everything advance() reads), as plain data for checkpoints.
struct SystemState {
  double time = 0.0;
  std::uint64_t step = 0;
  Particles particles;
  std::vector<Vec3> contact_force, contact_torque;  // F^C, M^C at the current time
  std::vector<Vec3> fluid_force, fluid_torque;      // F^F, M^F at the current time
  std::vector<Vec3> fluid_impulse;                  // integral of F^F dt since the last reset
  double impulse_duration = 0.0;
  std::vector<double> volume_fraction;              // phi used by eq:di (updated with the fluid field)
  std::vector<double> last_hit_time;                // latest collision of each particle
  std::vector<PairHistoryRecord> contacts;          // sorted by (i, j)
  EventLogState events;
  bool fluid_forces_stale = true;
  bool contact_forces_valid = false;
  bool operator==(const SystemState& other) const;  // exact (bitwise values)
};

struct StepStatistics {
  std::size_t free_particles = 0;
  std::size_t cluster_particles = 0;  // advanced with dt_C
  std::size_t clusters = 0;
  std::size_t redo_passes = 0;        // cluster integrations repeated because clusters had to merge
  std::size_t neighbor_rebuilds = 0;  // candidate-list rebuilds in this step
  std::size_t candidate_pairs = 0;
  std::size_t near_pairs = 0;
  std::size_t settled_clusters = 0;  // advanced with dt_B (TimeSteps::bonded)
  std::size_t settled_particles = 0;  // their members
  std::size_t settled_redone = 0;    // settled clusters redone with dt_C because something happened
  std::size_t rigid_clusters = 0;    // settled clusters moved as rigid bodies (rigid_load_fraction)
  std::size_t rigid_particles = 0;   // their members
  // The deepest contact integrated in this step: overlap / smaller radius (infinite for a NaN
  // overlap) and its pair. Rigid clusters keep their overlaps and are not looked at.
  double largest_overlap_fraction = 0.0;
  std::uint32_t largest_overlap_i = 0, largest_overlap_j = 0;
};

class System {
 public:
  explicit System(const SystemParameters& parameters);

  // ---- set-up ----
  std::size_t add_particle(const Vec3& x, const Vec3& v, const Vec3& omega, double radius, double density);
  void add_particles(const Particles& particles);
  // Declares i and j bonded (in contact) since `formed_at`, e.g. a doublet placed at
  // equilibrium_centre_distance. Throws std::invalid_argument if the surface gap exceeds h_min.
  void add_bond(std::size_t i, std::size_t j, double formed_at);
  // The fluid seen by the particles. Call after every flow step with FluidUpdate::changed; after a
  // restore, re-attach the same field with FluidUpdate::unchanged. nullptr = fluid at rest.
  // The field must be safe to sample concurrently (const calls).
  void set_fluid_field(std::shared_ptr<const FluidField> field, FluidUpdate update = FluidUpdate::changed);

  // Hands the raw contact events of every later step (in the order the system would record them)
  // to *sink instead of recording them: events() then stays as it is and decides nothing. For a
  // system that is one rank's part of a distributed run, whose events one recorder keeps for all
  // ranks (dem/distributed_system.hpp). nullptr = record them here (the default).
  void set_raw_event_sink(std::vector<RawContactEvent>* sink) { raw_event_sink_ = sink; }

  // Each particle's linearisation of the current field (FluidSampling::linearised), computed
  // elsewhere — by the rank that owns the particle in a distributed run — in place of the system's
  // own at the next step. Valid until the field changes or the state is restored. Throws
  // std::invalid_argument unless there is one per particle.
  void set_fluid_anchors(std::vector<FluidLinearisation> anchors);
  bool uses_linearisation() const;  // the field is sampled through per-particle linearisations

  // Start-up check of TimeSteps::bonded (if set) for the lightest particle:
  // PairInteraction::check_bonded_time_step (throws std::invalid_argument naming "bonded time step").
  void check_bonded_time_step() const;

  // ---- time stepping ----
  void advance();                   // one particle step dt_P
  void advance_to(double end_time);  // whole steps while time() < end_time - dt_P/2

  // ---- access ----
  const SystemParameters& parameters() const { return parameters_; }
  const PairInteraction& pair_interaction() const { return pair_; }
  const PeriodicBox& box() const { return box_; }
  double time() const { return time_; }
  std::uint64_t step() const { return step_; }
  const Particles& particles() const { return particles_; }
  std::size_t size() const { return particles_.size(); }
  const std::vector<Vec3>& fluid_force() const { return fluid_force_; }    // F^F_n now
  const std::vector<Vec3>& fluid_torque() const { return fluid_torque_; }  // M^F_n now
  const std::vector<Vec3>& contact_force() const { return contact_force_; }
  const std::vector<double>& volume_fraction() const { return volume_fraction_; }
  // The fluid force on each particle averaged over the time since reset_fluid_impulse(): exactly the
  // impulse the integrator applied (sum of dt/2 (F^F_start + F^F_end) over all (sub-)steps) divided
  // by that time. The coupling spreads -mean_fluid_force() onto the grid once per flow step.
  std::vector<Vec3> mean_fluid_force() const;
  const std::vector<Vec3>& fluid_impulse() const { return fluid_impulse_; }
  double impulse_duration() const { return impulse_duration_; }
  void reset_fluid_impulse();
  std::size_t contact_count() const;  // pairs in contact (bonds)
  std::vector<NeighborPair> bonds() const;  // sorted
  const ContactHistory* history(std::size_t i, std::size_t j) const;  // nullptr if none
  const Agglomerates& agglomerates() const;  // up to date with the bonds
  const EventRecorder& events() const { return events_; }
  EventRecorder& events() { return events_; }
  const StepStatistics& last_step() const { return last_step_; }
  const Clusters& clusters() const { return clusters_; }  // of the last step
  // The candidate pairs the last step used (dem/candidates.hpp): every pair that may have interacted.
  const CandidateList& candidates() const { return candidates_; }
  // Wall seconds spent in advance() since construction: transport = fluid sampling and the fluid
  // force laws of free particles (incl. the per-fluid-step linearisation); contacts = the rest
  // (candidate lists, near-pair detection, dt_C sub-steps of clusters, commit, events).
  // Work counters alongside: particle steps of cluster members, of those in settled clusters
  // (TimeSteps::bonded), settled clusters redone with dt_C, and particle steps of members of rigid
  // clusters (SystemParameters::rigid_load_fraction, counted among the settled ones).
  struct AdvanceTiming {
    double transport = 0.0;
    double contacts = 0.0;
    std::uint64_t cluster_particle_steps = 0;
    std::uint64_t settled_particle_steps = 0;
    std::uint64_t settled_redone = 0;
    std::uint64_t rigid_particle_steps = 0;
  };
  const AdvanceTiming& advance_timing() const { return advance_timing_; }
  // The pool of the force loops, for the coupling's grid loops (idle between advance() calls).
  ThreadPool* thread_pool() const { return pool_.get(); }
  double linear_momentum_norm() const;
  // Throws std::runtime_error naming the particles and the time if a state is not finite or a
  // contact integrated in the last step has blown up (overlap above half the smaller radius).
  void check_sanity() const;

  // ---- checkpoint ----
  SystemState state() const;
  void restore(const SystemState& state);  // throws std::invalid_argument if sizes do not match

 private:
  // The stages of advance(), in order.
  void refresh_fluid_forces();
  void initialise_contact_forces();
  std::vector<Vec3> free_displacements() const;  // dt_P v_h of every particle's free step
  void ensure_candidates(const std::vector<Vec3>& displacement);
  void rebuild_candidates(double skin);
  // Near pairs, clusters and their integration, repeated with merged clusters until no cluster
  // member comes within range of a particle outside its cluster.
  void integrate_clusters(const std::vector<Vec3>& displacement);
  void forget_stale_histories(std::vector<char>& near);
  // Integrates every cluster (large ones with the pool inside, small ones concurrently); returns
  // per cluster whether it moved rigidly and whether a settled attempt was redone with dt_C.
  void integrate_each_cluster(const StepView& view, const std::vector<char>& settled, std::vector<char>& rigid,
                              std::vector<char>& redone, ClusterMotion& motion);
  void count_settled(const std::vector<char>& settled, const std::vector<char>& rigid, const std::vector<char>& redone);
  void advance_free(const std::vector<Vec3>& displacement);
  void commit_clusters();
  // Creates and erases the histories that appeared or went (serially, in cluster order); returns
  // the clusters' raw events.
  std::vector<RawContactEvent> commit_histories();
  void record_events(std::vector<RawContactEvent>& raw);

  StepView view() const;  // the read-only state a cluster integration reads
  FluidView fluid_view() const;
  void ensure_anchors();
  void fill_q(CollisionEvent& e) const;
  void fill_q(BreakageEvent& e) const;

  SystemParameters parameters_;
  PeriodicBox box_;
  PairInteraction pair_;
  FluidForceModel fluid_model_;
  EventRecorder events_;
  std::vector<RawContactEvent>* raw_event_sink_ = nullptr;
  std::unique_ptr<ThreadPool> pool_;
  std::shared_ptr<const FluidField> field_;

  double time_ = 0.0;
  std::uint64_t step_ = 0;
  Particles particles_;
  std::vector<Vec3> contact_force_, contact_torque_, fluid_force_, fluid_torque_;
  std::vector<Vec3> fluid_impulse_;
  double impulse_duration_ = 0.0;
  std::vector<double> volume_fraction_;
  std::vector<double> last_hit_time_;
  PairHistories histories_;
  bool fluid_forces_stale_ = true;
  // Per-particle linearisation of the current fluid field (FluidSampling::linearised). Recomputed
  // at every fluid update, at the positions of that moment, so not checkpointed.
  std::vector<FluidLinearisation> fluid_anchor_;
  bool anchors_valid_ = false;
  bool contact_forces_valid_ = false;
  bool uses_volume_fraction_ = false;

  CandidateList candidates_;  // a cache that never changes results, so it is not checkpointed
  // Kept between steps so that their capacities survive (thousands of small clusters per step).
  Clusters clusters_;
  std::vector<ClusterResult> cluster_results_;

  mutable Agglomerates agglomerates_;
  mutable bool agglomerates_valid_ = false;
  StepStatistics last_step_;
  AdvanceTiming advance_timing_;
};

// Q (dem/fluid_field.hpp q_criterion, unnormalised) of the field at an event point; NaN without a
// field or when the field does not provide the velocity gradient.
double q_at(const FluidField* field, const Vec3& point);

// Centre distance of two bonded spheres at rest: zero elastic normal force
// (PairInteraction::equilibrium_overlap) measured from the minimum gap h_min (dem/contact.hpp conventions).
double equilibrium_centre_distance(const PairInteraction& pair, double ri, double rj);

}  // namespace agglo::dem
