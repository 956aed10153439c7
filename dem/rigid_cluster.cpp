#include "dem/rigid_cluster.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <Eigen/LU>

namespace agglo::dem {

namespace {
Mat3 cross_matrix(const Vec3& s) {
  Mat3 m;
  m << 0.0, -s.z(), s.y(), s.z(), 0.0, -s.x(), -s.y(), s.x(), 0.0;
  return m;  // m v = s × v
}

// Σ w (r² 1 − r rᵀ) added to `out`.
void add_second_moment(Mat3& out, const Vec3& r, double w) {
  out.diagonal().array() += w * r.squaredNorm();
  out.noalias() -= w * (r * r.transpose());
}

// Mass, momentum, angular momentum and inertia about the centre of mass (the members' offsets are
// taken from it), and the external force and its moment.
struct BodyTotals {
  double mass = 0.0;
  Vec3 momentum = Vec3::Zero(), angular_momentum = Vec3::Zero(), force = Vec3::Zero(), torque = Vec3::Zero();
  Mat3 inertia = Mat3::Zero();
};
BodyTotals totals_of(std::span<const RigidMember> members) {
  BodyTotals t;
  for (const RigidMember& m : members) {
    t.mass += m.mass;
    t.momentum += m.mass * m.velocity;
    t.angular_momentum += m.mass * m.offset.cross(m.velocity) + m.inertia * m.angular_velocity;
    t.force += m.force;
    t.torque += m.offset.cross(m.force) + m.torque;
    t.inertia.diagonal().array() += m.inertia;
    add_second_moment(t.inertia, m.offset, m.mass);
  }
  return t;
}
}  // namespace

Mat3 rigid_inertia(std::span<const Vec3> offsets, std::span<const double> masses, std::span<const double> inertias) {
  Mat3 j = Mat3::Zero();
  for (std::size_t a = 0; a < offsets.size(); ++a) {
    j.diagonal().array() += inertias[a];
    add_second_moment(j, offsets[a], masses[a]);
  }
  return j;
}

Mat3 rotation_of(const Vec3& rotation_vector) {
  const double angle = rotation_vector.norm();
  if (angle == 0.0) return Mat3::Identity();
  return Eigen::AngleAxisd(angle, rotation_vector / angle).toRotationMatrix();
}

RigidStepResult rigid_step(std::span<const RigidMember> members, std::span<const FluidForceTerms> terms, double dt) {
  const std::size_t n = members.size();
  if (n == 0 || terms.size() != n) throw std::invalid_argument("rigid_step: one fluid-force term per member is needed");
  const double h = 0.5 * dt;
  const BodyTotals start = totals_of(members);
  const double mass = start.mass;
  const Vec3 momentum_half = start.momentum + h * start.force;
  const Vec3 angular_momentum_half = start.angular_momentum + h * start.torque;
  // Ω_h from the inertia at mid-step: turn by half the step with the start inertia, then use the
  // turned inverse R J⁻¹ Rᵀ (J is 3×3 and positive definite: its closed-form inverse is the cheapest).
  const Mat3 inverse_inertia = start.inertia.inverse();
  const Mat3 half_rotation = rotation_of(h * (inverse_inertia * angular_momentum_half));
  const Vec3 omega_half =
      half_rotation * (inverse_inertia * (half_rotation.transpose() * angular_momentum_half));
  RigidStepResult out;
  out.displacement = (dt / mass) * momentum_half;
  out.rotation = rotation_of(dt * omega_half);
  // Implicit second half-kick with the drag linear in (V_1, Ω_1).
  Mat3 inertia_end = Mat3::Zero(), k = Mat3::Zero();
  Vec3 s = Vec3::Zero(), explicit_force = Vec3::Zero(), explicit_torque = Vec3::Zero();
  double drag_sum = 0.0, rotation_drag_sum = 0.0;
  for (std::size_t a = 0; a < n; ++a) {
    const RigidMember& m = members[a];
    const FluidForceTerms& f = terms[a];
    const Vec3 r = out.rotation * m.offset;
    inertia_end.diagonal().array() += m.inertia;
    add_second_moment(inertia_end, r, m.mass);
    add_second_moment(k, r, f.drag_coefficient);
    s += f.drag_coefficient * r;
    drag_sum += f.drag_coefficient;
    rotation_drag_sum += f.rotation_coefficient;
    const Vec3 pushing = f.force + f.drag_coefficient * f.drag_velocity;
    explicit_force += pushing;
    explicit_torque += r.cross(pushing) + f.torque + f.rotation_coefficient * f.rotation_target;
  }
  // [[a 1, −C], [C, D]] (C = h [S]×, a = M + hB; symmetric since Cᵀ = −C, positive definite as
  // the kinetic energy plus the drag dissipation): eliminate V_1 = (b_1 + C Ω_1)/a, leaving
  // (D + C C / a) Ω_1 = b_2 − C b_1 / a.
  const Mat3 coupling = h * cross_matrix(s);
  const double a = mass + h * drag_sum;
  Mat3 d = inertia_end + h * k;
  d.diagonal().array() += h * rotation_drag_sum;
  const Vec3 b1 = momentum_half + h * explicit_force;
  const Vec3 b2 = angular_momentum_half + h * explicit_torque;
  const Mat3 schur = d + (coupling * coupling) / a;
  out.angular_velocity = schur.inverse() * (b2 - coupling * b1 / a);
  out.velocity = (b1 + coupling * out.angular_velocity) / a;
  return out;
}

std::vector<BondLoad> tree_bond_loads(std::span<const RigidMember> members,
                                      std::span<const std::pair<std::uint32_t, std::uint32_t>> bonds,
                                      std::span<const Vec3> contact_points) {
  std::vector<BondLoad> loads;
  BondLoadScratch scratch;
  tree_bond_loads(members, bonds, contact_points, loads, scratch);
  return loads;
}

void tree_bond_loads(std::span<const RigidMember> members,
                     std::span<const std::pair<std::uint32_t, std::uint32_t>> bonds,
                     std::span<const Vec3> contact_points, std::vector<BondLoad>& loads, BondLoadScratch& scratch) {
  const std::size_t n = members.size();
  loads.assign(bonds.size(), BondLoad{});
  if (n == 0) return;
  const BodyTotals body = totals_of(members);
  const Mat3 inverse_inertia = body.inertia.inverse();
  const Vec3 acceleration = body.force / body.mass;
  const Vec3 omega = inverse_inertia * body.angular_momentum;
  const Vec3 angular_acceleration = inverse_inertia * (body.torque - omega.cross(body.angular_momentum));  // Euler
  // Bond force and torque each member needs, and its moment about the centre of mass.
  auto& need_force = scratch.need_force;
  auto& need_moment = scratch.need_moment;
  need_force.resize(n);
  need_moment.resize(n);
  for (std::size_t a = 0; a < n; ++a) {
    const RigidMember& m = members[a];
    const Vec3& r = m.offset;
    need_force[a] = m.mass * (acceleration + angular_acceleration.cross(r) + omega.cross(omega.cross(r))) - m.force;
    need_moment[a] = r.cross(need_force[a]) + m.inertia * angular_acceleration - m.torque;
  }
  // Breadth-first spanning tree from member 0 (CSR adjacency), then subtree sums leaves first.
  auto& start = scratch.start;
  auto& adjacent = scratch.adjacent;
  auto& fill = scratch.fill;
  start.assign(n + 1, 0);
  adjacent.resize(2 * bonds.size());
  for (const auto& [a, b] : bonds) {
    ++start[a + 1];
    ++start[b + 1];
  }
  for (std::size_t a = 0; a < n; ++a) start[a + 1] += start[a];
  fill.assign(start.begin(), start.end() - 1);
  for (std::size_t b = 0; b < bonds.size(); ++b) {
    adjacent[fill[bonds[b].first]++] = b;
    adjacent[fill[bonds[b].second]++] = b;
  }
  constexpr std::size_t none = static_cast<std::size_t>(-1);
  auto& order = scratch.order;
  auto& parent_bond = scratch.parent_bond;
  auto& seen = scratch.seen;
  order.clear();
  parent_bond.assign(n, none);
  seen.assign(n, 0);
  order.push_back(0);
  seen[0] = 1;
  for (std::size_t q = 0; q < order.size(); ++q) {
    const std::size_t a = order[q];
    for (std::size_t e = start[a]; e < start[a + 1]; ++e) {
      const std::size_t b = adjacent[e];
      const std::size_t other = bonds[b].first == a ? bonds[b].second : bonds[b].first;
      if (seen[other]) continue;
      seen[other] = 1;
      parent_bond[other] = b;
      order.push_back(other);
    }
  }
  if (order.size() != n) throw std::invalid_argument("tree_bond_loads: the bonds do not connect every member");
  for (std::size_t q = order.size(); q-- > 1;) {
    const std::size_t child = order[q];
    const std::size_t b = parent_bond[child];
    const std::size_t parent = bonds[b].first == child ? bonds[b].second : bonds[b].first;
    BondLoad& load = loads[b];
    load.in_tree = true;
    load.force_on_child = need_force[child];
    load.moment_on_child = need_moment[child] - contact_points[b].cross(need_force[child]);
    load.normal = (members[child].offset - members[parent].offset).normalized();
    need_force[parent] += need_force[child];
    need_moment[parent] += need_moment[child];
  }
}

// ---------------------------------------------------------------------------------------------
// A settled cluster of the DEM step as one rigid body.

namespace {

// Working arrays of one thread, reused across clusters and steps.
struct RigidScratch {
  std::vector<Vec3> contact_point;
  std::vector<RigidMember> body;
  std::vector<FluidForceTerms> terms;
  std::vector<std::pair<std::uint32_t, std::uint32_t>> bonds;
  std::vector<std::size_t> bond_pair;
  std::vector<BondLoad> loads;
  BondLoadScratch load_scratch;
  std::vector<Vec3> shift, bond_force, bond_torque;
};

class RigidClusterIntegration {
 public:
  RigidClusterIntegration(const StepView& view, const std::vector<std::uint32_t>& members,
                          const std::vector<std::size_t>& pairs, ClusterResult& out, RigidScratch& scratch)
      : view_(view), members_(members), pairs_(pairs), out_(out), n_(members.size()), s_(scratch) {}

  bool run() {
    if (!collect_bonds()) return false;
    load_body();
    if (!loads_within_limits()) return false;
    // Fluid force laws once per step at the predicted mid-step position, as for every cluster member.
    const Particles& p = view_.particles;
    s_.terms.resize(n_);
    for (std::size_t a = 0; a < n_; ++a) {
      const std::uint32_t i = members_[a];
      s_.terms[a] = mid_step_fluid_terms(view_, i, p.position[i], s_.body[a].velocity, s_.body[a].angular_velocity,
                                         view_.contact_force[i] + view_.fluid_force[i]);
    }
    const RigidStepResult step = rigid_step(s_.body, s_.terms, view_.time_steps.particle);
    out_.prepare(members_, pairs_, true);
    out_.trajectory.clear();
    place_tree_bonds(step.rotation);
    move_members(step);
    turn_loop_bonds(step.rotation);
    return true;
  }

 private:
  std::uint32_t local(std::uint32_t i) const {
    return static_cast<std::uint32_t>(std::lower_bound(members_.begin(), members_.end(), i) - members_.begin());
  }
  double radius(std::size_t a) const { return view_.particles.radius[members_[a]]; }
  double min_gap(double ri, double rj) const {
    return view_.pair.parameters().lubrication_min_gap_factor * 2.0 * ri * rj / (ri + rj);
  }

  // The bonds (pairs with a history; a far pair inside the agglomerate stays far). False if one is
  // out of contact or slipping.
  bool collect_bonds() {
    const std::size_t np = pairs_.size();
    out_.history.assign(np, ContactHistory{});
    out_.has_history.assign(np, 0);
    s_.bonds.clear();
    s_.bond_pair.clear();
    for (std::size_t q = 0; q < np; ++q) {
      const Candidate& c = view_.candidates[pairs_[q]];
      const ContactHistory* found = view_.candidates.history(pairs_[q]);
      if (found == nullptr) continue;
      const ContactHistory& h = *found;
      if (!h.in_contact || h.sliding || h.rolling || h.twisting) return false;
      out_.history[q] = h;
      out_.has_history[q] = 1;
      s_.bonds.emplace_back(local(c.i), local(c.j));
      s_.bond_pair.push_back(q);
    }
    return true;
  }

  // Offsets unwrapped around the first member (an agglomerate spans far less than half a box), then
  // taken from the centre of mass; the bonds' contact points relative to it.
  void load_body() {
    const Particles& p = view_.particles;
    auto& body = s_.body;
    body.resize(n_);
    const Vec3& origin = p.position[members_[0]];
    total_mass_ = 0.0;
    Vec3 centre = Vec3::Zero();
    for (std::size_t a = 0; a < n_; ++a) {
      const std::uint32_t i = members_[a];
      body[a] = RigidMember{view_.box.separation(origin, p.position[i]), p.velocity[i], p.angular_velocity[i],
                            p.mass[i], p.inertia[i], view_.fluid_force[i], view_.fluid_torque[i]};
      total_mass_ += body[a].mass;
      centre += body[a].mass * body[a].offset;
    }
    centre /= total_mass_;
    for (RigidMember& m : body) m.offset -= centre;
    s_.contact_point.resize(s_.bonds.size());
    for (std::size_t b = 0; b < s_.bonds.size(); ++b) {
      const auto [a, c] = s_.bonds[b];
      const double ra = radius(a), rc = radius(c);
      s_.contact_point[b] = body[a].offset + (ra / (ra + rc)) * (body[c].offset - body[a].offset);
    }
  }

  bool loads_within_limits() {
    tree_bond_loads(s_.body, s_.bonds, s_.contact_point, s_.loads, s_.load_scratch);
    const double fraction = view_.rigid_load_fraction;
    for (std::size_t b = 0; b < s_.bonds.size(); ++b) {
      const BondLoad& load = s_.loads[b];
      if (!load.in_tree) continue;
      const BondLimits limits =
          view_.pair.bond_limits(radius(s_.bonds[b].first), radius(s_.bonds[b].second),
                                 out_.history[s_.bond_pair[b]].radius_ratio);
      const Vec3& normal = load.normal;
      const double normal_force = load.force_on_child.dot(normal);  // < 0: pulls the child back, tension
      const double twist = load.moment_on_child.dot(normal);
      // Written so that a non-finite load (a NaN force) refuses the rigid step: the elastic path then
      // reports the state through check_sanity.
      if (!(-normal_force <= fraction * limits.tensile) ||
          !((load.force_on_child - normal_force * normal).norm() <= fraction * limits.sliding) ||
          !(std::abs(twist) <= fraction * limits.twisting) ||
          !((load.moment_on_child - twist * normal).norm() <= fraction * limits.rolling))
        return false;
    }
    return true;
  }

  // The bonds follow their load quasi-statically: their vibrations are what the rigid step leaves
  // out, their deformation is not. Each tree bond is set to the overlap and springs that carry its
  // load of this step (turned with the body); the child's side of it moves along the bond by the
  // change of overlap (breadth-first, so a parent is placed before its children; δ_C ~ 1e-5 r_p).
  // The members' contact forces are the bond forces of these loads.
  void place_tree_bonds(const Mat3& rotation) {
    auto& shift = s_.shift;
    auto& bond_force = s_.bond_force;
    auto& bond_torque = s_.bond_torque;
    shift.assign(n_, Vec3::Zero());
    bond_force.assign(n_, Vec3::Zero());
    bond_torque.assign(n_, Vec3::Zero());
    const auto& order = s_.load_scratch.order;
    const auto& parent_bond = s_.load_scratch.parent_bond;
    for (std::size_t q = 1; q < order.size(); ++q) {
      const std::size_t child = order[q];
      const std::size_t b = parent_bond[child];
      const auto [a, c] = s_.bonds[b];  // a = the pair's i (the smaller index)
      const std::size_t parent = a == child ? c : a;
      const BondLoad& load = s_.loads[b];
      const double ri = radius(a), rj = radius(c);
      ContactHistory& h = out_.history[s_.bond_pair[b]];
      const double gap0 = min_gap(ri, rj);
      double ratio = 0.0;
      const double overlap = view_.pair.static_overlap(ri, rj, load.force_on_child.dot(load.normal), ratio);
      const Vec3 normal = rotation * load.normal;  // parent to child, at the end of the step
      const double distance = (s_.body[child].offset - s_.body[parent].offset).norm();
      shift[child] = shift[parent] + (ri + rj + gap0 - overlap - distance) * normal;
      h.overlap = overlap;
      h.gap = gap0 - overlap;
      h.radius_ratio = ratio;
      h.max_overlap = std::max(h.max_overlap, overlap);
      const Vec3 force = rotation * load.force_on_child, couple = rotation * load.moment_on_child;
      const Vec3 n_ij = a == child ? Vec3(-normal) : normal;
      const double on_i = a == child ? 1.0 : -1.0;
      view_.pair.set_static_springs(ri, rj, n_ij, on_i * force, on_i * couple, h);
      // The bond's force acts at the contact point, at distance r / (r_i + r_j) of the centre distance.
      const double centre_distance = ri + rj + gap0 - overlap;
      const double child_arm = (a == child ? ri : rj) / (ri + rj) * centre_distance;
      const double parent_arm = centre_distance - child_arm;
      bond_force[child] += force;
      bond_torque[child] += couple + (-child_arm * normal).cross(force);
      bond_force[parent] -= force;
      bond_torque[parent] -= couple + (parent_arm * normal).cross(force);
    }
    // The stretch moves no centre of mass.
    Vec3 mean_shift = Vec3::Zero();
    for (std::size_t a = 0; a < n_; ++a) mean_shift += s_.body[a].mass * shift[a];
    mean_shift /= total_mass_;
    for (std::size_t a = 0; a < n_; ++a) shift[a] -= mean_shift;
  }

  void move_members(const RigidStepResult& step) {
    const Particles& p = view_.particles;
    const double dt = view_.time_steps.particle;
    for (std::size_t a = 0; a < n_; ++a) {
      const std::uint32_t i = members_[a];
      const Vec3 offset = step.rotation * s_.body[a].offset;
      // Unwrapped from the member's own start.
      out_.x[a] = p.position[i] + step.displacement + (offset - s_.body[a].offset) + s_.shift[a];
      out_.v[a] = step.velocity + step.angular_velocity.cross(offset);
      out_.omega[a] = step.angular_velocity;
      out_.fluid_force[a] = s_.terms[a].total_force(out_.v[a]);
      out_.fluid_torque[a] = s_.terms[a].total_torque(out_.omega[a]);
      out_.impulse[a] = (0.5 * dt) * (view_.fluid_force[i] + out_.fluid_force[a]);
      out_.contact_force[a] = s_.bond_force[a];
      out_.contact_torque[a] = s_.bond_torque[a];
      out_.last_hit[a] = view_.last_hit_time[i];
    }
  }

  // A loop-closing bond, which the estimate gives no load, keeps its springs (turned) and takes its
  // overlap from the geometry.
  void turn_loop_bonds(const Mat3& rotation) {
    for (std::size_t b = 0; b < s_.bonds.size(); ++b) {
      if (s_.loads[b].in_tree) continue;
      ContactHistory& h = out_.history[s_.bond_pair[b]];
      const auto [a, c] = s_.bonds[b];
      const double ri = radius(a), rj = radius(c);
      h.sliding_spring = rotation * h.sliding_spring;
      h.rolling_spring = rotation * h.rolling_spring;
      const Vec3 d = rotation * (s_.body[c].offset - s_.body[a].offset) + s_.shift[c] - s_.shift[a];
      h.gap = d.norm() - ri - rj;
      h.overlap = min_gap(ri, rj) - h.gap;
    }
  }

  const StepView& view_;
  const std::vector<std::uint32_t>& members_;
  const std::vector<std::size_t>& pairs_;
  ClusterResult& out_;
  const std::size_t n_;
  RigidScratch& s_;
  double total_mass_ = 0.0;
};

}  // namespace

bool integrate_rigid_cluster(const StepView& view, const std::vector<std::uint32_t>& members,
                             const std::vector<std::size_t>& pairs, ClusterResult& out) {
  thread_local RigidScratch scratch;
  return RigidClusterIntegration(view, members, pairs, out, scratch).run();
}

}  // namespace agglo::dem
