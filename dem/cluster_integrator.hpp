#pragma once
// The integration of one cluster over a particle step dt_P (dem/integrator.hpp, "multiple time
// steps"): its members advance together with dt_C (or dt_B when settled), their contacts and pair
// events resolved at every sub-step, their fluid force laws evaluated once per particle step. It
// reads the state at the start of the step through a StepView and writes only its ClusterResult,
// so clusters are integrated concurrently; System commits the results (dem/system.cpp).
// Rigid settled clusters take integrate_rigid_cluster (dem/rigid_cluster.hpp) instead.
#include <cstdint>
#include <vector>

#include "dem/candidates.hpp"
#include "dem/contact.hpp"
#include "dem/events.hpp"
#include "dem/fluid_field.hpp"
#include "dem/fluid_force.hpp"
#include "dem/integrator.hpp"
#include "dem/neighbor.hpp"
#include "dem/particles.hpp"
#include "dem/particles_parallel.hpp"

namespace agglo::dem {

// The flow seen by particles: from their per-fluid-step linearisation when `anchors` is set
// (SystemParameters::fluid_sampling), else sampled from the field (none = fluid at rest).
struct FluidView {
  const FluidField* field = nullptr;
  const std::vector<FluidLinearisation>* anchors = nullptr;
  const PeriodicBox* box = nullptr;
  FluidSample sample(const Vec3& x) const { return field ? field->sample(box->wrap(x)) : FluidSample{}; }
  // The flow seen by particle i at x.
  FluidSample seen_by(std::size_t i, const Vec3& x) const {
    if (anchors == nullptr) return sample(x);
    const FluidLinearisation& anchor = (*anchors)[i];
    return anchor.at(box->minimum_image(Vec3(x - anchor.origin)));
  }
};

// What the integration of a cluster reads: the system at the start of the particle step.
struct StepView {
  const Particles& particles;
  const std::vector<Vec3>& contact_force;
  const std::vector<Vec3>& contact_torque;
  const std::vector<Vec3>& fluid_force;
  const std::vector<Vec3>& fluid_torque;
  const std::vector<double>& volume_fraction;
  const std::vector<double>& last_hit_time;
  const CandidateList& candidates;
  const PeriodicBox& box;
  const PairInteraction& pair;
  const FluidForceModel& fluid_model;
  FluidView fluid;
  const TimeSteps& time_steps;
  double time;                 // at the start of the step
  double rigid_load_fraction;  // SystemParameters::rigid_load_fraction
};

// One cluster's state at the end of the step, committed by System.
struct ClusterResult {
  std::vector<std::uint32_t> members;  // sorted
  std::vector<std::size_t> pairs;      // indices into the candidate list
  std::vector<Vec3> x, v, omega, contact_force, contact_torque, fluid_force, fluid_torque, impulse;
  std::vector<Vec3> trajectory;  // substep k (1..n) of member a at [(k-1) n_members + a], unwrapped
  std::vector<double> last_hit;
  std::vector<ContactHistory> history;
  std::vector<char> has_history;
  std::vector<RawContactEvent> events;
  // A rigid cluster stores no sub-step trajectory: its members move on straight segments from their
  // start to x (the chord of an arc turned by |Ω| dt_P ~ 1e-3 rad).
  bool rigid = false;
  // Takes the cluster's members and pairs, sizes the per-member arrays, clears the events.
  void prepare(const std::vector<std::uint32_t>& cluster_members, const std::vector<std::size_t>& cluster_pairs,
               bool is_rigid);
};

// The fluid force laws of member i, evaluated once per particle step at its predicted mid-step
// position x + dt_P/2 · (v + dt_P/(2m) force) with the start velocities (midpoint rule).
FluidForceTerms mid_step_fluid_terms(const StepView& view, std::size_t i, const Vec3& x, const Vec3& v,
                                     const Vec3& omega, const Vec3& force);

// Advances one cluster over dt_P in `substeps` steps (pool: threads inside the cluster's loops, or
// nullptr). With fewer than dt_P/dt_C (a settled cluster) it returns false as soon as a pair event
// happens or a non-contact pair comes within range (the caller then redoes it with dt_C);
// otherwise true.
bool integrate_cluster(const StepView& view, const std::vector<std::uint32_t>& members,
                       const std::vector<std::size_t>& pairs, ClusterResult& out, ThreadPool* pool, int substeps);

// Requests the state of a cluster's members and pairs from memory ahead of its integration.
void prefetch_cluster(const StepView& view, const std::vector<std::uint32_t>& members,
                      const std::vector<std::size_t>& pairs);

}  // namespace agglo::dem
