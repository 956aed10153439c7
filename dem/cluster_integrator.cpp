#include "dem/cluster_integrator.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <utility>

#include "dem/agglomerate.hpp"

namespace agglo::dem {

void ClusterResult::prepare(const std::vector<std::uint32_t>& cluster_members,
                            const std::vector<std::size_t>& cluster_pairs, bool is_rigid) {
  members = cluster_members;
  pairs = cluster_pairs;
  const std::size_t n = members.size();
  for (auto* member_array : {&x, &v, &omega, &contact_force, &contact_torque, &fluid_force, &fluid_torque, &impulse})
    member_array->resize(n);
  last_hit.resize(n);
  events.clear();
  rigid = is_rigid;
}

FluidForceTerms mid_step_fluid_terms(const StepView& view, std::size_t i, const Vec3& x, const Vec3& v,
                                     const Vec3& omega, const Vec3& force) {
  const double dt = view.time_steps.particle;
  const Vec3 mid_position = x + (0.5 * dt) * half_kick(v, force, view.particles.mass[i], dt);
  return view.fluid_model.evaluate(FluidForceInput{v, omega, view.particles.radius[i], view.volume_fraction[i],
                                                   view.fluid.seen_by(i, mid_position)});
}

namespace {

// Working arrays of one thread, reused across clusters and steps: a run integrates thousands of
// small clusters (bonded doublets) per particle step, and allocating them each time cost ~8 % of
// the run. Every entry is written before it is read.
struct ClusterScratch {
  std::vector<std::size_t> pa, pb, start, incident, fill;
  std::vector<double> radius_sum, reach_gap, formed_before;
  std::vector<FluidForceTerms> terms;
  std::vector<Vec3> v_half, omega_half, pair_vector, pair_image;
  std::vector<PairForces> pair_force;
  std::vector<PairEvent> pair_event;
  std::vector<char> was_in_contact;
};

// One integration: the cluster, its result and this thread's scratch, with a step per function.
class ClusterIntegration {
 public:
  ClusterIntegration(const StepView& view, const std::vector<std::uint32_t>& members,
                     const std::vector<std::size_t>& pairs, ClusterResult& out, ThreadPool* pool, int substeps,
                     ClusterScratch& scratch)
      : view_(view), members_(members), pairs_(pairs), out_(out), pool_(pool), substeps_(substeps),
        fine_substeps_(view.time_steps.substeps()), settled_(substeps < fine_substeps_),
        fine_per_substep_(fine_substeps_ / substeps), dtc_(view.time_steps.particle / substeps),
        n_(members.size()), np_(pairs.size()), s_(scratch) {}

  bool run() {
    load_start();
    index_pairs();
    evaluate_fluid_terms();
    clear_pair_state();
    for (int k = 1; k <= substeps_; ++k) {
      const double t = k == substeps_ ? view_.time + view_.time_steps.particle : view_.time + k * dtc_;
      kick_and_drift();
      evaluate_pairs(t);
      kick_back(k);
      // A settled cluster (substeps < fine_substeps) gives up as soon as anything happens in it.
      if (settled_ && something_happened()) return false;
      record_events(t);
    }
    return true;
  }

 private:
  template <class Body>
  void loop(std::size_t count, const Body& body) {
    if (pool_) {
      pool_->parallel_for(count, body);
    } else {
      body(0, count);
    }
  }
  std::size_t local(std::uint32_t i) const {
    return static_cast<std::size_t>(std::lower_bound(members_.begin(), members_.end(), i) - members_.begin());
  }

  // The members' start state and the pairs' tables (local indices, radii, periodic image, history).
  void load_start() {
    const Particles& p = view_.particles;
    out_.prepare(members_, pairs_, false);
    std::fill(out_.impulse.begin(), out_.impulse.end(), Vec3::Zero());
    out_.trajectory.resize(n_ * static_cast<std::size_t>(fine_substeps_));
    for (std::size_t a = 0; a < n_; ++a) {
      const std::uint32_t i = members_[a];
      out_.x[a] = p.position[i];
      out_.v[a] = p.velocity[i];
      out_.omega[a] = p.angular_velocity[i];
      out_.contact_force[a] = view_.contact_force[i];
      out_.contact_torque[a] = view_.contact_torque[i];
      out_.fluid_force[a] = view_.fluid_force[i];
      out_.fluid_torque[a] = view_.fluid_torque[i];
      out_.last_hit[a] = view_.last_hit_time[i];
    }
    s_.pa.assign(np_, 0);
    s_.pair_image.assign(np_, Vec3::Zero());
    s_.pb.assign(np_, 0);
    s_.radius_sum.assign(np_, 0.0);
    s_.reach_gap.assign(np_, 0.0);
    out_.history.assign(np_, ContactHistory{});
    out_.has_history.assign(np_, 0);
    for (std::size_t q = 0; q < np_; ++q) {
      const Candidate& c = view_.candidates[pairs_[q]];
      s_.pa[q] = local(c.i);
      s_.pb[q] = local(c.j);
      s_.radius_sum[q] = p.radius[c.i] + p.radius[c.j];
      s_.reach_gap[q] = c.interaction_gap;
      // The periodic image of a pair cannot change within one particle step (its members stay far
      // closer than half a box): minimum_image(d) = d − image, with the image taken once.
      s_.pair_image[q] = view_.box.image_offset(out_.x[s_.pb[q]] - out_.x[s_.pa[q]]);
      if (const ContactHistory* h = view_.candidates.history(pairs_[q])) {
        out_.history[q] = *h;
        out_.has_history[q] = 1;
      }
    }
  }

  // Pairs of each member in pair order, for a deterministic force sum.
  void index_pairs() {
    auto& start = s_.start;
    auto& incident = s_.incident;
    start.assign(n_ + 1, 0);
    incident.assign(2 * np_, 0);
    for (std::size_t q = 0; q < np_; ++q) {
      ++start[s_.pa[q] + 1];
      ++start[s_.pb[q] + 1];
    }
    for (std::size_t a = 0; a < n_; ++a) start[a + 1] += start[a];
    auto& fill = s_.fill;
    fill.assign(start.begin(), start.end() - 1);
    for (std::size_t q = 0; q < np_; ++q) {
      incident[fill[s_.pa[q]]++] = q;
      incident[fill[s_.pb[q]]++] = q;
    }
  }

  // Fluid forces of cluster members are updated at the particle time step (the paper's
  // multiple-time-step scheme: dt_C resolves the contact, dt_P the fluid forces). The force laws are
  // evaluated once per particle step, with the fluid seen at the member's predicted mid-step
  // position and its start velocity, and their coefficients (drag beta and its target velocity,
  // lift, torques) are held over the sub-steps: the midpoint rule keeps the field variation along
  // the path second order, as interpolating between start and end evaluations did at twice the
  // cost. The drag stays implicit in the sub-step velocity, so only the Re_p and slip dependence of
  // the coefficients lags, by at most dt_P << tau_p. Evaluating the laws twice per sub-step
  // instead (80 per dt_P) made bonded particles the dearest part of a run.
  void evaluate_fluid_terms() {
    auto& terms = s_.terms;
    terms.assign(n_, FluidForceTerms{});
    loop(n_, [&](std::size_t begin, std::size_t end) {
      for (std::size_t a = begin; a < end; ++a) {
        terms[a] = mid_step_fluid_terms(view_, members_[a], out_.x[a], out_.v[a], out_.omega[a],
                                        out_.contact_force[a] + out_.fluid_force[a]);
      }
    });
  }

  void clear_pair_state() {
    s_.v_half.assign(n_, Vec3::Zero());
    s_.omega_half.assign(n_, Vec3::Zero());
    s_.pair_force.assign(np_, PairForces{});
    s_.pair_event.assign(np_, PairEvent::none);
    s_.was_in_contact.assign(np_, 0);
    s_.formed_before.assign(np_, 0.0);
    s_.pair_vector.assign(np_, Vec3::Zero());
  }

  void kick_and_drift() {
    const Particles& p = view_.particles;
    loop(n_, [&](std::size_t begin, std::size_t end) {
      for (std::size_t a = begin; a < end; ++a) {
        const std::uint32_t i = members_[a];
        s_.v_half[a] = half_kick(out_.v[a], out_.contact_force[a] + out_.fluid_force[a], p.mass[i], dtc_);
        s_.omega_half[a] =
            half_kick(out_.omega[a], out_.contact_torque[a] + out_.fluid_torque[a], p.inertia[i], dtc_);
        out_.x[a] += dtc_ * s_.v_half[a];
      }
    });
  }

  // The pair law of every pair in range or with a history at the drifted positions.
  void evaluate_pairs(double t) {
    const Particles& p = view_.particles;
    loop(np_, [&](std::size_t begin, std::size_t end) {
      for (std::size_t q = begin; q < end; ++q) {
        ContactHistory& h = out_.history[q];
        s_.was_in_contact[q] = out_.has_history[q] && h.in_contact;
        s_.formed_before[q] = h.formed_at;
        s_.pair_event[q] = PairEvent::none;
        s_.pair_force[q] = PairForces{};
        const std::size_t a = s_.pa[q], b = s_.pb[q];
        const Vec3 d = out_.x[b] - out_.x[a] - s_.pair_image[q];
        s_.pair_vector[q] = d;
        const double gap = d.norm() - s_.radius_sum[q];
        if (!out_.has_history[q] && gap >= s_.reach_gap[q]) continue;
        if (!out_.has_history[q]) {
          h = ContactHistory{};
          out_.has_history[q] = 1;
        }
        const std::uint32_t i = members_[a], j = members_[b];
        const BodyKinematics bi{out_.x[a], s_.v_half[a], s_.omega_half[a], p.radius[i], p.mass[i]};
        const BodyKinematics bj{out_.x[b], s_.v_half[b], s_.omega_half[b], p.radius[j], p.mass[j]};
        s_.pair_event[q] = view_.pair.evaluate(bi, bj, d, h, t, dtc_, s_.pair_force[q]);
        if (!h.in_contact && gap > s_.reach_gap[q]) out_.has_history[q] = 0;
      }
    });
  }

  // Contact force sums, the implicit second half-kick and the sub-step's trajectory entries.
  void kick_back(int k) {
    const Particles& p = view_.particles;
    loop(n_, [&](std::size_t begin, std::size_t end) {
      for (std::size_t a = begin; a < end; ++a) {
        Vec3 f = Vec3::Zero(), m = Vec3::Zero();
        for (std::size_t e = s_.start[a]; e < s_.start[a + 1]; ++e) {
          const std::size_t q = s_.incident[e];
          if (s_.pa[q] == a) {
            f += s_.pair_force[q].force_on_i;
            m += s_.pair_force[q].torque_on_i;
          } else {
            f -= s_.pair_force[q].force_on_i;
            m += s_.pair_force[q].torque_on_j;
          }
        }
        const std::uint32_t i = members_[a];
        const FluidForceTerms& fluid = s_.terms[a];
        out_.v[a] = implicit_half_kick(s_.v_half[a], f + fluid.force, fluid.drag_coefficient, fluid.drag_velocity,
                                       p.mass[i], dtc_);
        out_.omega[a] = implicit_half_kick(s_.omega_half[a], m + fluid.torque, fluid.rotation_coefficient,
                                           fluid.rotation_target, p.inertia[i], dtc_);
        const Vec3 fluid_force = fluid.total_force(out_.v[a]);
        out_.impulse[a] += (0.5 * dtc_) * (out_.fluid_force[a] + fluid_force);
        out_.fluid_force[a] = fluid_force;
        out_.fluid_torque[a] = fluid.total_torque(out_.omega[a]);
        out_.contact_force[a] = f;
        out_.contact_torque[a] = m;
        store_trajectory(k, a);
      }
    });
  }

  void store_trajectory(int k, std::size_t a) {
    if (!settled_) {
      out_.trajectory[static_cast<std::size_t>(k - 1) * n_ + a] = out_.x[a];
      return;
    }
    // The overlap checks against outside particles look at every dt_C sub-step: positions in
    // between are interpolated along the dt_B step.
    const std::size_t last = static_cast<std::size_t>(k) * fine_per_substep_;
    const std::size_t first = last - fine_per_substep_;
    const Vec3 previous = first == 0 ? view_.particles.position[members_[a]] : out_.trajectory[(first - 1) * n_ + a];
    for (std::size_t q = first + 1; q < last; ++q) {
      const double w = static_cast<double>(q - first) / fine_per_substep_;
      out_.trajectory[(q - 1) * n_ + a] = previous + w * (out_.x[a] - previous);
    }
    out_.trajectory[(last - 1) * n_ + a] = out_.x[a];
  }

  // For a settled cluster: an event, a pair out of contact in range, or a bond stretched to δ < 0.
  bool something_happened() const {
    for (std::size_t q = 0; q < np_; ++q) {
      if (s_.pair_event[q] != PairEvent::none ||
          (out_.has_history[q] && (!out_.history[q].in_contact || out_.history[q].overlap < 0.0)))
        return true;
    }
    return false;
  }

  Vec3 contact_point(std::size_t q) const {
    const double ri = view_.particles.radius[members_[s_.pa[q]]];
    return view_.box.wrap(Vec3(out_.x[s_.pa[q]] + s_.pair_vector[q] * (ri / s_.radius_sum[q])));
  }

  void record_events(double t) {
    bool any_event = false;
    for (std::size_t q = 0; q < np_ && !any_event; ++q) any_event = s_.pair_event[q] != PairEvent::none;
    if (!any_event) return;
    // The bond graph of the cluster before and after this sub-step. Every agglomerate lies inside
    // one cluster (its bonds are near pairs), so these are the true agglomerates.
    UnionFind before(n_), after(n_);
    for (std::size_t q = 0; q < np_; ++q) {
      if (s_.was_in_contact[q]) before.unite(s_.pa[q], s_.pb[q]);
      if (out_.has_history[q] && out_.history[q].in_contact) after.unite(s_.pa[q], s_.pb[q]);
    }
    record_collisions(t, before);
    bool any_break = false;
    for (std::size_t q = 0; q < np_ && !any_break; ++q) any_break = s_.pair_event[q] == PairEvent::contact_broken;
    if (any_break) record_breakages(t, before, after);
  }

  void record_collisions(double t, UnionFind& before) {
    std::vector<std::size_t> hit;
    for (std::size_t q = 0; q < np_; ++q) {
      if (s_.pair_event[q] != PairEvent::collision) continue;
      RawContactEvent e;
      e.kind = RawContactEvent::Kind::formed;
      e.time = t;
      e.i = members_[s_.pa[q]];
      e.j = members_[s_.pb[q]];
      e.contact_point = contact_point(q);
      e.impact_normal_velocity = out_.history[q].impact_normal_velocity;
      e.internal = before.find(s_.pa[q]) == before.find(s_.pb[q]);
      e.size_i = static_cast<std::uint32_t>(before.size_of(s_.pa[q]));
      e.size_j = static_cast<std::uint32_t>(before.size_of(s_.pb[q]));
      out_.events.push_back(e);
      if (!e.internal) {
        hit.push_back(s_.pa[q]);
        hit.push_back(s_.pb[q]);
      }
    }
    for (std::size_t a : hit) out_.last_hit[a] = t;
  }

  void record_breakages(double t, UnionFind& before, UnionFind& after) {
    std::vector<double> latest_hit(n_, -std::numeric_limits<double>::infinity());
    for (std::size_t a = 0; a < n_; ++a) {
      const std::size_t root = before.find(a);
      latest_hit[root] = std::max(latest_hit[root], out_.last_hit[a]);
    }
    // The bodies as they were at their latest hit (events.hpp, the agglomerate that broke): the
    // contacts that formed before it. A hitter still attached to its target is not part of it.
    UnionFind at_hit(n_);
    for (std::size_t q = 0; q < np_; ++q) {
      if (s_.was_in_contact[q] && s_.formed_before[q] < latest_hit[before.find(s_.pa[q])])
        at_hit.unite(s_.pa[q], s_.pb[q]);
    }
    // The member of a broken bond's target that was hit last (the first of several).
    auto hit_member = [&](std::size_t a) {
      const std::size_t target = at_hit.find(a);
      std::size_t best = n_;
      for (std::size_t m = 0; m < n_; ++m) {
        if (at_hit.find(m) != target) continue;
        if (best == n_ || out_.last_hit[m] > out_.last_hit[best]) best = m;
      }
      return best < n_ && std::isfinite(out_.last_hit[best]) ? members_[best] : no_particle;
    };
    std::vector<std::pair<std::size_t, std::size_t>> split_counted;
    for (std::size_t q = 0; q < np_; ++q) {
      if (s_.pair_event[q] != PairEvent::contact_broken) continue;
      RawContactEvent e;
      e.kind = RawContactEvent::Kind::broken;
      e.time = t;
      e.i = members_[s_.pa[q]];
      e.j = members_[s_.pb[q]];
      e.contact_point = contact_point(q);
      e.formed_at = s_.formed_before[q];
      const std::size_t ra = after.find(s_.pa[q]), rb = after.find(s_.pb[q]);
      if (ra != rb) {
        const std::pair<std::size_t, std::size_t> split(std::min(ra, rb), std::max(ra, rb));
        if (std::find(split_counted.begin(), split_counted.end(), split) == split_counted.end()) {
          e.splits = true;
          split_counted.push_back(split);
        }
      }
      e.size_before = static_cast<std::uint32_t>(before.size_of(s_.pa[q]));
      e.fragment_i = static_cast<std::uint32_t>(after.size_of(s_.pa[q]));
      e.fragment_j = static_cast<std::uint32_t>(after.size_of(s_.pb[q]));
      e.last_hit_time = latest_hit[before.find(s_.pa[q])];
      if (e.splits) e.hit_particle = hit_member(s_.pa[q]);
      out_.events.push_back(e);
    }
  }

  const StepView& view_;
  const std::vector<std::uint32_t>& members_;
  const std::vector<std::size_t>& pairs_;
  ClusterResult& out_;
  ThreadPool* pool_;
  const int substeps_, fine_substeps_;
  const bool settled_;
  const int fine_per_substep_;
  const double dtc_;
  const std::size_t n_, np_;
  ClusterScratch& s_;
};

}  // namespace

bool integrate_cluster(const StepView& view, const std::vector<std::uint32_t>& members,
                       const std::vector<std::size_t>& pairs, ClusterResult& out, ThreadPool* pool, int substeps) {
  thread_local ClusterScratch scratch;
  return ClusterIntegration(view, members, pairs, out, pool, substeps, scratch).run();
}

void prefetch_cluster(const StepView& view, const std::vector<std::uint32_t>& members,
                      const std::vector<std::size_t>& pairs) {
  // The members of a cluster are scattered over the particle arrays (and their linearisations and
  // histories over the heap): a small cluster's step waits on memory more than it computes, so the
  // next cluster's state is requested while this one is integrated.
  const Particles& p = view.particles;
  for (const std::uint32_t i : members) {
    __builtin_prefetch(&p.position[i]);
    __builtin_prefetch(&p.velocity[i]);
    __builtin_prefetch(&p.angular_velocity[i]);
    __builtin_prefetch(&p.radius[i]);
    __builtin_prefetch(&p.mass[i]);
    __builtin_prefetch(&p.inertia[i]);
    __builtin_prefetch(&view.fluid_force[i]);
    __builtin_prefetch(&view.fluid_torque[i]);
    __builtin_prefetch(&view.contact_force[i]);
    __builtin_prefetch(&view.contact_torque[i]);
    __builtin_prefetch(&view.volume_fraction[i]);
    __builtin_prefetch(&view.last_hit_time[i]);
    if (view.fluid.anchors != nullptr) {
      const char* anchor = reinterpret_cast<const char*>(&(*view.fluid.anchors)[i]);
      for (std::size_t line = 0; line < sizeof(FluidLinearisation); line += 64) __builtin_prefetch(anchor + line);
    }
  }
  for (const std::size_t q : pairs) {
    __builtin_prefetch(&view.candidates[q]);
    if (const ContactHistory* h = view.candidates.history(q)) __builtin_prefetch(h);
  }
}

}  // namespace agglo::dem
