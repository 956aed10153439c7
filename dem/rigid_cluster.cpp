#include "dem/rigid_cluster.hpp"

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

}  // namespace agglo::dem
