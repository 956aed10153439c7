#pragma once
// Rigid settled agglomerates (optional, SystemParameters::rigid_load_fraction > 0; not in the
// paper): the motion of an agglomerate whose bonds carry loads far below their limits, as one rigid
// body over a particle step, and the quasi-static bond loads that decide whether it may be one.
// Dimensionless units (docs/design.md §2).
//
// Why it is allowed: a settled agglomerate (System, "settled clusters") vibrates in its bonds with
// periods ~ 30 dt_B ≈ 1e-3 (PairInteraction::recommended_bonded_time_step), two to three orders of
// magnitude below the times on which its loads change (the particle response time tau_p and the
// Kolmogorov time). Its bonds therefore follow the load quasi-statically: their deformation stays
// at the δ_C scale (≈ 1e-5 r_p) while the members move together. Integrating those vibrations
// with dt_B resolves nothing but noise the contact damping removes; as long as no bond is near a
// limit (rupture, sliding, twisting, rolling) the agglomerate moves as a rigid body to O(δ_C / r_p).
//
// Rigid step (rigid_step): velocity Verlet of the body with the drag implicit, as
// dem/integrator.hpp does for one sphere. With h = dt/2, P, L the momentum and the angular momentum
// about the centre of mass X, r_a = x_a − X, J = Σ [(I_a + m_a r_a²) 1 − m_a r_a r_aᵀ]:
//     P_h = P_0 + h Σ F_a,0          L_h = L_0 + h Σ (r_a × F_a,0 + M_a,0)
//     X_1 = X_0 + dt P_h / M          r_a,1 = R r_a,0,  R = exp(dt Ω_h), Ω_h = J_h⁻¹ L_h
// (J_h the inertia rotated by half the step), then the fluid forces of the members, linear in the
// member velocity v_a = V + Ω × r_a with coefficients held over the step (dem/fluid_force.hpp:
// F_a = F_L + β (u − v_a), M_a = M_L + β_r (w − Ω)), are implicit in (V_1, Ω_1):
//     [ M + hB        −h [S]× ] [V_1]   [ P_h + h Σ (F_L + β u)                         ]
//     [ h [S]×     J_1 + hK + hB_r ] [Ω_1] = [ L_h + h Σ (r × (F_L + β u) + M_L + β_r w) ]
// with B = Σβ, B_r = Σβ_r, S = Σ β r, K = Σ β (r² 1 − r rᵀ), [S]× v = S × v (the matrix is
// symmetric positive definite). Σ of the member fluid impulses is then exactly P_1 − P_0.
//
// Bond loads (tree_bond_loads): in the rigid motion (acceleration A, angular acceleration α,
// angular velocity Ω) member a needs the bond force G_a = m_a (A + α × r_a + Ω × (Ω × r_a)) − F_a
// and the bond torque H_a = I_a α − M_a. Over a spanning tree of the bonds (breadth first from
// member 0) the bond between a member p and its child c carries, onto the child's subtree S,
//     force  Σ_S G_a,   moment about the contact point c_b  Σ_S (r_a × G_a + H_a) − c_b × Σ_S G_a,
// which is exact for a tree (statically determinate) and, for an agglomerate with loops, puts the
// whole load of each loop on its tree bonds (an upper estimate when the loop shares it).
#include <cstdint>
#include <span>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "dem/cluster_integrator.hpp"
#include "dem/fluid_force.hpp"
#include "dem/types.hpp"

namespace agglo::dem {

using Mat3 = Eigen::Matrix3d;

struct RigidMember {
  Vec3 offset = Vec3::Zero();  // x_a − X at the start of the step (unwrapped)
  Vec3 velocity = Vec3::Zero();
  Vec3 angular_velocity = Vec3::Zero();
  double mass = 0.0;
  double inertia = 0.0;  // moment of inertia of the sphere (2/5 m r²)
  Vec3 force = Vec3::Zero();   // external (fluid) force at the start of the step
  Vec3 torque = Vec3::Zero();  // external (fluid) torque at the start
};

// Inertia tensor about the origin of spheres at `offsets` (from the centre of mass).
Mat3 rigid_inertia(std::span<const Vec3> offsets, std::span<const double> masses, std::span<const double> inertias);

// Rotation matrix exp([θ]×) of the rotation vector θ (Rodrigues).
Mat3 rotation_of(const Vec3& rotation_vector);

struct RigidStepResult {
  Vec3 displacement = Vec3::Zero();  // of the centre of mass
  Mat3 rotation = Mat3::Identity();  // r_a,1 = R r_a,0
  Vec3 velocity = Vec3::Zero();      // V_1
  Vec3 angular_velocity = Vec3::Zero();  // Ω_1
};

// One step dt of the body (see the header comment). members[a].offset must be taken from the centre
// of mass; `terms` are the members' fluid force terms held over the step.
RigidStepResult rigid_step(std::span<const RigidMember> members, std::span<const FluidForceTerms> terms, double dt);

struct BondLoad {
  Vec3 force_on_child = Vec3::Zero();   // what the bond must exert on the child's side
  Vec3 moment_on_child = Vec3::Zero();  // about the contact point
  Vec3 normal = Vec3::Zero();           // unit vector from the parent member to the child member
  bool in_tree = false;                 // false: a loop-closing bond, carrying no load in the estimate
};

// Quasi-static loads of the bonds (pairs of member indices, all members connected) of a rigidly
// moving agglomerate: see the header comment. contact_points[b] relative to the same origin as the
// offsets (the centre of mass). Returns one load per bond.
std::vector<BondLoad> tree_bond_loads(std::span<const RigidMember> members,
                                      std::span<const std::pair<std::uint32_t, std::uint32_t>> bonds,
                                      std::span<const Vec3> contact_points);

// The same into `loads`, with working arrays that a caller stepping thousands of agglomerates per
// particle step keeps between calls.
struct BondLoadScratch {
  std::vector<Vec3> need_force, need_moment;
  std::vector<std::size_t> start, adjacent, fill, order, parent_bond;
  std::vector<char> seen;
};
void tree_bond_loads(std::span<const RigidMember> members,
                     std::span<const std::pair<std::uint32_t, std::uint32_t>> bonds,
                     std::span<const Vec3> contact_points, std::vector<BondLoad>& loads, BondLoadScratch& scratch);

// Moves a settled cluster (dem/cluster_integrator.hpp) as one rigid body over dt_P: the rigid
// step above, then each tree bond set to the overlap and springs that carry its quasi-static load
// (PairInteraction::static_overlap, set_static_springs). Returns false, leaving `out` to be
// rewritten, if a bond is slipping or a load exceeds view.rigid_load_fraction of its limit
// (PairInteraction::bond_limits).
bool integrate_rigid_cluster(const StepView& view, const std::vector<std::uint32_t>& members,
                             const std::vector<std::size_t>& pairs, ClusterResult& out);

}  // namespace agglo::dem
