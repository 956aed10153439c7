#include "dem/system.hpp"

#include "dem/rigid_cluster.hpp"


#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <numeric>
#include <sstream>
#include <stdexcept>

namespace agglo::dem {

namespace {
[[noreturn]] void reject(const std::string& name, double value, const std::string& allowed) {
  std::ostringstream m;
  m << name << " = " << value << " is not allowed: " << allowed;
  throw std::invalid_argument(m.str());
}

bool uses_volume_fraction(const std::vector<std::string>& laws) {
  return std::find(laws.begin(), laws.end(), "di-felice-drag") != laws.end();
}

template <class T>
bool bitwise_equal(const std::vector<T>& a, const std::vector<T>& b) {
  return a == b;
}

// Clusters above this size use the thread pool inside their own loops; smaller clusters run
// concurrently, one per thread.
constexpr std::size_t kLargeCluster = 512;
}  // namespace

FluidSampling parse_fluid_sampling(const std::string& keyword) {
  if (keyword == "every-step") return FluidSampling::every_step;
  if (keyword == "linearised") return FluidSampling::linearised;
  throw std::invalid_argument("fluid sampling = " + keyword + " is not allowed: every-step or linearised");
}

void SystemParameters::validate() const {
  PeriodicBox check(box_length);
  time_steps.validate();
  fluid.validate();
  contact.validate();
  events.validate();
  if (!(volume_fraction_sampling_factor > 1.0)) {
    reject("volume fraction sampling factor", volume_fraction_sampling_factor, "must be > 1");
  }
  if (!(neighbor_skin_factor > 0.0)) reject("neighbour skin factor", neighbor_skin_factor, "must be > 0");
  if (threads < 1) reject("threads", threads, "must be >= 1");
  if (!(bond_settle_time >= 0.0) || !std::isfinite(bond_settle_time))
    reject("bond settle time", bond_settle_time, "must be a finite number >= 0");
  if (!(rigid_load_fraction >= 0.0 && rigid_load_fraction < 1.0))
    reject("rigid load fraction", rigid_load_fraction, "must lie in [0, 1) (0 = no rigid agglomerates)");
  if (std::abs(contact.fluid_viscosity - fluid.dynamic_viscosity()) > 1e-12 * fluid.dynamic_viscosity()) {
    std::ostringstream m;
    m << "contact fluid viscosity = " << contact.fluid_viscosity
      << " is not allowed: must equal the fluid's dynamic viscosity " << fluid.dynamic_viscosity();
    throw std::invalid_argument(m.str());
  }
  FluidForceModel model(fluid_forces, fluid);
}

bool same_history(const ContactHistory& a, const ContactHistory& b) {
  return a.in_contact == b.in_contact && a.formed_at == b.formed_at &&
         a.impact_normal_velocity == b.impact_normal_velocity && a.max_overlap == b.max_overlap &&
         a.overlap == b.overlap && a.gap == b.gap && a.radius_ratio == b.radius_ratio &&
         a.sliding_spring == b.sliding_spring && a.rolling_spring == b.rolling_spring && a.twisting_spring == b.twisting_spring && a.sliding == b.sliding &&
         a.rolling == b.rolling && a.twisting == b.twisting;
}

bool SystemState::operator==(const SystemState& o) const {
  if (!(time == o.time && step == o.step && particles == o.particles && contact_force == o.contact_force &&
        contact_torque == o.contact_torque && fluid_force == o.fluid_force && fluid_torque == o.fluid_torque &&
        fluid_impulse == o.fluid_impulse && impulse_duration == o.impulse_duration &&
        volume_fraction == o.volume_fraction && last_hit_time == o.last_hit_time && events == o.events &&
        fluid_forces_stale == o.fluid_forces_stale && contact_forces_valid == o.contact_forces_valid &&
        contacts.size() == o.contacts.size())) {
    return false;
  }
  for (std::size_t k = 0; k < contacts.size(); ++k) {
    if (contacts[k].i != o.contacts[k].i || contacts[k].j != o.contacts[k].j ||
        !same_history(contacts[k].history, o.contacts[k].history)) {
      return false;
    }
  }
  return true;
}

double equilibrium_centre_distance(const PairInteraction& pair, double ri, double rj) {
  const PairScales s = pair.scales(ri, rj);
  const double overlap = 2.0 / 3.0 * std::cbrt(6.0) * s.critical_overlap;
  return ri + rj + s.min_gap - overlap;
}

// ---------------------------------------------------------------------------------------------

System::System(const SystemParameters& parameters)
    : parameters_((parameters.validate(), parameters)),
      box_(parameters.box_length),
      pair_(parameters.contact),
      fluid_model_(parameters.fluid_forces, parameters.fluid),
      events_(parameters.events),
      pool_(std::make_unique<ThreadPool>(parameters.threads)),
      uses_volume_fraction_(uses_volume_fraction(parameters.fluid_forces)) {}

std::size_t System::add_particle(const Vec3& x, const Vec3& v, const Vec3& omega, double radius, double density) {
  const std::size_t i = particles_.add(box_.wrap(x), v, omega, radius, density);
  contact_force_.push_back(Vec3::Zero());
  contact_torque_.push_back(Vec3::Zero());
  fluid_force_.push_back(Vec3::Zero());
  fluid_torque_.push_back(Vec3::Zero());
  fluid_impulse_.push_back(Vec3::Zero());
  volume_fraction_.push_back(0.0);
  last_hit_time_.push_back(-std::numeric_limits<double>::infinity());
  fluid_forces_stale_ = true;
  anchors_valid_ = false;
  contact_forces_valid_ = false;
  candidates_valid_ = false;
  agglomerates_valid_ = false;
  return i;
}

void System::add_particles(const Particles& p) {
  for (std::size_t i = 0; i < p.size(); ++i) {
    add_particle(p.position[i], p.velocity[i], p.angular_velocity[i], p.radius[i], p.density[i]);
  }
}

void System::add_bond(std::size_t i, std::size_t j, double formed_at) {
  if (i == j || i >= size() || j >= size()) {
    throw std::invalid_argument("add_bond: particles " + std::to_string(i) + " and " + std::to_string(j) +
                                " are not two distinct existing particles");
  }
  if (i > j) std::swap(i, j);
  const Vec3 d = box_.separation(particles_.position[i], particles_.position[j]);
  const double gap = d.norm() - particles_.radius[i] - particles_.radius[j];
  const PairScales s = pair_.scales(particles_.radius[i], particles_.radius[j]);
  if (gap > s.min_gap) {
    std::ostringstream m;
    m << "add_bond: the surface gap of particles " << i << " and " << j << " is " << gap
      << ", above the contact gap h_min = " << s.min_gap;
    throw std::invalid_argument(m.str());
  }
  ContactHistory h;
  h.in_contact = true;
  h.formed_at = formed_at;
  h.gap = gap;
  h.overlap = s.min_gap - gap;
  h.max_overlap = h.overlap;
  histories_[key(i, j)] = h;
  contact_forces_valid_ = false;
  candidates_valid_ = false;
  agglomerates_valid_ = false;
}

void System::set_fluid_field(std::shared_ptr<const FluidField> field, FluidUpdate update) {
  field_ = std::move(field);
  if (update == FluidUpdate::changed) {
    fluid_forces_stale_ = true;
    anchors_valid_ = false;
  }
}

bool System::uses_linearisation() const {
  return field_ && parameters_.fluid_sampling == FluidSampling::linearised && field_->provides_linearisation();
}

void System::ensure_anchors() {
  if (!uses_linearisation()) {
    anchors_valid_ = false;
    return;
  }
  if (anchors_valid_ && fluid_anchor_.size() == size()) return;
  fluid_anchor_.resize(size());
  pool_->parallel_for(size(), [&](std::size_t begin, std::size_t end) {
    // Each linearisation gathers 64 scattered grid nodes: the next particles' are requested ahead.
    constexpr std::size_t ahead = 2;
    for (std::size_t i = begin; i < std::min(end, begin + ahead); ++i) field_->prefetch(particles_.position[i]);
    for (std::size_t i = begin; i < end; ++i) {
      if (i + ahead < end) field_->prefetch(particles_.position[i + ahead]);
      fluid_anchor_[i] = field_->linearise(particles_.position[i]);
    }
  });
  anchors_valid_ = true;
}

FluidSample System::fluid_seen_by(std::size_t i, const Vec3& x) const {
  if (!anchors_valid_) return sample_fluid(x);
  const FluidLinearisation& anchor = fluid_anchor_[i];
  return anchor.at(box_.minimum_image(Vec3(x - anchor.origin)));
}

FluidSample System::sample_fluid(const Vec3& x) const {
  if (!field_) return FluidSample{};
  return field_->sample(box_.wrap(x));
}

FluidForceInput System::fluid_input(std::size_t i, const Vec3& x, const Vec3& v, const Vec3& omega) const {
  return FluidForceInput{v, omega, particles_.radius[i], volume_fraction_[i], fluid_seen_by(i, x)};
}

void System::refresh_fluid_forces() {
  ensure_anchors();
  if (!fluid_forces_stale_) return;
  if (uses_volume_fraction_) {
    volume_fraction_ = local_volume_fraction(particles_, box_, parameters_.volume_fraction_sampling_factor, pool_.get());
  }
  pool_->parallel_for(size(), [&](std::size_t begin, std::size_t end) {
    for (std::size_t i = begin; i < end; ++i) {
      const FluidForceTerms t = fluid_model_.evaluate(
          fluid_input(i, particles_.position[i], particles_.velocity[i], particles_.angular_velocity[i]));
      fluid_force_[i] = t.total_force(particles_.velocity[i]);
      fluid_torque_[i] = t.total_torque(particles_.angular_velocity[i]);
    }
  });
  fluid_forces_stale_ = false;
}

void System::initialise_contact_forces() {
  // Forces at the current state without advancing any history (dt = 0 on copies).
  std::fill(contact_force_.begin(), contact_force_.end(), Vec3::Zero());
  std::fill(contact_torque_.begin(), contact_torque_.end(), Vec3::Zero());
  std::vector<std::uint64_t> keys;
  for (const auto& [k, h] : histories_) keys.push_back(k);
  std::sort(keys.begin(), keys.end());
  for (std::uint64_t k : keys) {
    const std::size_t i = k >> 32, j = k & 0xffffffffu;
    ContactHistory copy = histories_.at(k);
    BodyKinematics a{particles_.position[i], particles_.velocity[i], particles_.angular_velocity[i],
                     particles_.radius[i], particles_.mass[i]};
    BodyKinematics b{particles_.position[j], particles_.velocity[j], particles_.angular_velocity[j],
                     particles_.radius[j], particles_.mass[j]};
    PairForces f;
    pair_.evaluate(a, b, box_.separation(a.position, b.position), copy, time_, 0.0, f);
    contact_force_[i] += f.force_on_i;
    contact_force_[j] -= f.force_on_i;
    contact_torque_[i] += f.torque_on_i;
    contact_torque_[j] += f.torque_on_j;
  }
  contact_forces_valid_ = true;
}

void System::rebuild_candidates(double skin) {
  skin_ = skin;
  const double r_max = particles_.max_radius();
  // interaction_gap grows with both radii (h_max ∝ R, delta_C ∝ R^(1/3)), so r_max bounds it.
  const double widest = 2.0 * r_max + pair_.interaction_gap(r_max, r_max) + skin_;
  if (widest > 0.5 * box_.length()) {
    std::ostringstream m;
    m << "the DEM neighbour range " << widest << " (2 r_max + interaction gap + skin) exceeds half the box length "
      << 0.5 * box_.length() << ": the box is too small for these particles";
    throw std::invalid_argument(m.str());
  }
  CellList cells;
  cells.build(particles_.position, box_, widest);
  const auto& r = particles_.radius;
  const auto pairs = cells.pairs_if(pool_.get(), [&](std::size_t i, std::size_t j, const Vec3&, double d2) {
    const double reach = r[i] + r[j] + pair_.interaction_gap(r[i], r[j]) + skin_;
    return d2 < reach * reach;
  });
  candidates_.resize(pairs.size());
  for (std::size_t p = 0; p < pairs.size(); ++p) {
    candidates_[p] = Candidate{pairs[p].i, pairs[p].j, pair_.interaction_gap(r[pairs[p].i], r[pairs[p].j])};
  }
  // Pairs with a history must stay visible whatever the skin (they are within range by construction).
  // Each candidate's history is looked up here once; advance() keeps the pointers current as
  // histories appear and go (the map's elements do not move when it rehashes).
  candidate_history_.resize(candidates_.size());
  pool_->parallel_for(candidates_.size(), [&](std::size_t begin, std::size_t end) {
    for (std::size_t p = begin; p < end; ++p) {
      const auto it = histories_.find(key(candidates_[p].i, candidates_[p].j));
      candidate_history_[p] = it != histories_.end() ? &it->second : nullptr;
    }
  });
  reference_position_ = particles_.position;
  candidates_valid_ = true;
  ++last_step_.neighbor_rebuilds;
}

void System::ensure_candidates(const std::vector<Vec3>& displacement) {
  // The longest step and the farthest reach from the reference positions, as maxima over fixed
  // blocks (exact, so independent of the thread count).
  const std::size_t n = size();
  constexpr std::size_t kBlock = 2048;
  const std::size_t blocks = (n + kBlock - 1) / kBlock;
  std::vector<double> block_step(blocks, 0.0), block_reach(blocks, 0.0);
  const bool check_reach = candidates_valid_;
  pool_->parallel_for(blocks, [&](std::size_t begin, std::size_t end) {
    for (std::size_t b = begin; b < end; ++b) {
      double step = 0.0, reach = 0.0;
      for (std::size_t i = b * kBlock; i < std::min(n, (b + 1) * kBlock); ++i) {
        const double d = displacement[i].norm();
        step = std::max(step, d);
        if (check_reach) reach = std::max(reach, box_.separation(reference_position_[i], particles_.position[i]).norm() + d);
      }
      block_step[b] = step;
      block_reach[b] = reach;
    }
  }, 2);
  const double largest_step = blocks == 0 ? 0.0 : *std::max_element(block_step.begin(), block_step.end());
  const double wanted_skin = std::max(parameters_.neighbor_skin_factor * particles_.max_radius(), 4.0 * largest_step);
  if (!candidates_valid_ || skin_ < 2.0 * largest_step) {
    rebuild_candidates(wanted_skin);
    return;
  }
  const double worst = blocks == 0 ? 0.0 : *std::max_element(block_reach.begin(), block_reach.end());
  if (worst > 0.5 * skin_) rebuild_candidates(wanted_skin);
}

// ---------------------------------------------------------------------------------------------

struct System::ClusterResult {
  std::vector<std::uint32_t> members;  // sorted
  std::vector<std::size_t> pairs;      // indices into candidates_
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
               bool is_rigid) {
    members = cluster_members;
    pairs = cluster_pairs;
    const std::size_t n = members.size();
    for (auto* member_array : {&x, &v, &omega, &contact_force, &contact_torque, &fluid_force, &fluid_torque, &impulse})
      member_array->resize(n);
    last_hit.resize(n);
    events.clear();
    rigid = is_rigid;
  }
};

struct System::ClusterScratch {
  std::vector<std::size_t> pa, pb, start, incident, fill;
  std::vector<double> radius_sum, reach_gap, formed_before;
  std::vector<FluidForceTerms> terms;
  std::vector<Vec3> v_half, omega_half, pair_vector, pair_image;
  std::vector<PairForces> pair_force;
  std::vector<PairEvent> pair_event;
  std::vector<char> was_in_contact;
};

bool System::integrate_cluster(const std::vector<std::uint32_t>& members, const std::vector<std::size_t>& pairs,
                               ClusterResult& out, ThreadPool* pool, int substeps) const {
  const std::size_t n = members.size();
  const std::size_t np = pairs.size();
  const int fine_substeps = parameters_.time_steps.substeps();
  // A settled cluster (substeps < fine_substeps) gives up as soon as anything happens in it.
  const bool settled = substeps < fine_substeps;
  const int fine_per_substep = fine_substeps / substeps;
  const double dtc = parameters_.time_steps.particle / substeps;
  auto run = [&](std::size_t count, const std::function<void(std::size_t, std::size_t)>& body) {
    if (pool) {
      pool->parallel_for(count, body);
    } else {
      body(0, count);
    }
  };
  out.prepare(members, pairs, false);
  std::fill(out.impulse.begin(), out.impulse.end(), Vec3::Zero());
  out.trajectory.resize(n * static_cast<std::size_t>(fine_substeps));
  for (std::size_t a = 0; a < n; ++a) {
    const std::uint32_t i = members[a];
    out.x[a] = particles_.position[i];
    out.v[a] = particles_.velocity[i];
    out.omega[a] = particles_.angular_velocity[i];
    out.contact_force[a] = contact_force_[i];
    out.contact_torque[a] = contact_torque_[i];
    out.fluid_force[a] = fluid_force_[i];
    out.fluid_torque[a] = fluid_torque_[i];
    out.last_hit[a] = last_hit_time_[i];
  }
  auto local = [&](std::uint32_t i) {
    return static_cast<std::size_t>(std::lower_bound(members.begin(), members.end(), i) - members.begin());
  };
  // Working arrays of this thread, reused across clusters and steps: a run integrates thousands of
  // small clusters (bonded doublets) per particle step, and allocating them each time cost ~8 % of
  // the run. Every entry is written before it is read.
  thread_local ClusterScratch scratch;
  auto& pa = scratch.pa;
  auto& pb = scratch.pb;
  auto& radius_sum = scratch.radius_sum;
  auto& reach_gap = scratch.reach_gap;
  auto& pair_image = scratch.pair_image;
  pa.assign(np, 0);
  pair_image.assign(np, Vec3::Zero());
  pb.assign(np, 0);
  radius_sum.assign(np, 0.0);
  reach_gap.assign(np, 0.0);
  out.history.assign(np, ContactHistory{});
  out.has_history.assign(np, 0);
  for (std::size_t p = 0; p < np; ++p) {
    const Candidate& c = candidates_[pairs[p]];
    pa[p] = local(c.i);
    pb[p] = local(c.j);
    radius_sum[p] = particles_.radius[c.i] + particles_.radius[c.j];
    reach_gap[p] = c.interaction_gap;
    // The periodic image of a pair cannot change within one particle step (its members stay far
    // closer than half a box): minimum_image(d) = d − image, with the image taken once.
    pair_image[p] = box_.image_offset(out.x[pb[p]] - out.x[pa[p]]);
    if (const ContactHistory* h = candidate_history_[pairs[p]]) {
      out.history[p] = *h;
      out.has_history[p] = 1;
    }
  }
  // Pairs of each member in pair order, for a deterministic force sum.
  auto& start = scratch.start;
  auto& incident = scratch.incident;
  start.assign(n + 1, 0);
  incident.assign(2 * np, 0);
  for (std::size_t p = 0; p < np; ++p) {
    ++start[pa[p] + 1];
    ++start[pb[p] + 1];
  }
  for (std::size_t a = 0; a < n; ++a) start[a + 1] += start[a];
  {
    auto& fill = scratch.fill;
    fill.assign(start.begin(), start.end() - 1);
    for (std::size_t p = 0; p < np; ++p) {
      incident[fill[pa[p]]++] = p;
      incident[fill[pb[p]]++] = p;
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
  auto& terms = scratch.terms;
  terms.assign(n, FluidForceTerms{});
  run(n, [&](std::size_t begin, std::size_t end) {
    for (std::size_t a = begin; a < end; ++a) {
      terms[a] = mid_step_fluid_terms(members[a], out.x[a], out.v[a], out.omega[a], out.contact_force[a] + out.fluid_force[a]);
    }
  });
  auto& v_half = scratch.v_half;
  auto& omega_half = scratch.omega_half;
  auto& pair_force = scratch.pair_force;
  auto& pair_event = scratch.pair_event;
  auto& was_in_contact = scratch.was_in_contact;
  auto& formed_before = scratch.formed_before;
  auto& pair_vector = scratch.pair_vector;
  v_half.assign(n, Vec3::Zero());
  omega_half.assign(n, Vec3::Zero());
  pair_force.assign(np, PairForces{});
  pair_event.assign(np, PairEvent::none);
  was_in_contact.assign(np, 0);
  formed_before.assign(np, 0.0);
  pair_vector.assign(np, Vec3::Zero());
  for (int k = 1; k <= substeps; ++k) {
    const double t = k == substeps ? time_ + parameters_.time_steps.particle : time_ + k * dtc;
    run(n, [&](std::size_t begin, std::size_t end) {
      for (std::size_t a = begin; a < end; ++a) {
        const std::uint32_t i = members[a];
        v_half[a] = half_kick(out.v[a], out.contact_force[a] + out.fluid_force[a], particles_.mass[i], dtc);
        omega_half[a] = half_kick(out.omega[a], out.contact_torque[a] + out.fluid_torque[a], particles_.inertia[i], dtc);
        out.x[a] += dtc * v_half[a];
      }
    });
    run(np, [&](std::size_t begin, std::size_t end) {
      for (std::size_t p = begin; p < end; ++p) {
        ContactHistory& h = out.history[p];
        was_in_contact[p] = out.has_history[p] && h.in_contact;
        formed_before[p] = h.formed_at;
        pair_event[p] = PairEvent::none;
        pair_force[p] = PairForces{};
        const std::size_t a = pa[p], b = pb[p];
        const Vec3 d = out.x[b] - out.x[a] - pair_image[p];
        pair_vector[p] = d;
        const double gap = d.norm() - radius_sum[p];
        if (!out.has_history[p] && gap >= reach_gap[p]) continue;
        if (!out.has_history[p]) {
          h = ContactHistory{};
          out.has_history[p] = 1;
        }
        const std::uint32_t i = members[a], j = members[b];
        const BodyKinematics bi{out.x[a], v_half[a], omega_half[a], particles_.radius[i], particles_.mass[i]};
        const BodyKinematics bj{out.x[b], v_half[b], omega_half[b], particles_.radius[j], particles_.mass[j]};
        pair_event[p] = pair_.evaluate(bi, bj, d, h, t, dtc, pair_force[p]);
        if (!h.in_contact && gap > reach_gap[p]) out.has_history[p] = 0;
      }
    });
    run(n, [&](std::size_t begin, std::size_t end) {
      for (std::size_t a = begin; a < end; ++a) {
        Vec3 f = Vec3::Zero(), m = Vec3::Zero();
        for (std::size_t e = start[a]; e < start[a + 1]; ++e) {
          const std::size_t p = incident[e];
          if (pa[p] == a) {
            f += pair_force[p].force_on_i;
            m += pair_force[p].torque_on_i;
          } else {
            f -= pair_force[p].force_on_i;
            m += pair_force[p].torque_on_j;
          }
        }
        const std::uint32_t i = members[a];
        const FluidForceTerms& fluid = terms[a];
        out.v[a] = implicit_half_kick(v_half[a], f + fluid.force, fluid.drag_coefficient, fluid.drag_velocity,
                                      particles_.mass[i], dtc);
        out.omega[a] = implicit_half_kick(omega_half[a], m + fluid.torque, fluid.rotation_coefficient,
                                          fluid.rotation_target, particles_.inertia[i], dtc);
        const Vec3 fluid_force = fluid.total_force(out.v[a]);
        out.impulse[a] += (0.5 * dtc) * (out.fluid_force[a] + fluid_force);
        out.fluid_force[a] = fluid_force;
        out.fluid_torque[a] = fluid.total_torque(out.omega[a]);
        out.contact_force[a] = f;
        out.contact_torque[a] = m;
        if (!settled) {
          out.trajectory[static_cast<std::size_t>(k - 1) * n + a] = out.x[a];
        } else {
          // The overlap checks against outside particles look at every dt_C sub-step: positions in
          // between are interpolated along the dt_B step.
          const std::size_t last = static_cast<std::size_t>(k) * fine_per_substep;
          const std::size_t first = last - fine_per_substep;
          const Vec3 previous = first == 0 ? particles_.position[i] : out.trajectory[(first - 1) * n + a];
          for (std::size_t q = first + 1; q < last; ++q) {
            const double w = static_cast<double>(q - first) / fine_per_substep;
            out.trajectory[(q - 1) * n + a] = previous + w * (out.x[a] - previous);
          }
          out.trajectory[(last - 1) * n + a] = out.x[a];
        }
      }
    });
    if (settled) {
      for (std::size_t p = 0; p < np; ++p) {
        if (pair_event[p] != PairEvent::none ||
            (out.has_history[p] && (!out.history[p].in_contact || out.history[p].overlap < 0.0)))
          return false;
      }
    }
    bool any_event = false;
    for (std::size_t p = 0; p < np && !any_event; ++p) any_event = pair_event[p] != PairEvent::none;
    if (!any_event) continue;
    // The bond graph of the cluster before and after this sub-step. Every agglomerate lies inside
    // one cluster (its bonds are near pairs), so these are the true agglomerates.
    UnionFind before(n), after(n);
    for (std::size_t p = 0; p < np; ++p) {
      if (was_in_contact[p]) before.unite(pa[p], pb[p]);
      if (out.has_history[p] && out.history[p].in_contact) after.unite(pa[p], pb[p]);
    }
    auto contact_point = [&](std::size_t p) {
      const double ri = particles_.radius[members[pa[p]]];
      return box_.wrap(Vec3(out.x[pa[p]] + pair_vector[p] * (ri / radius_sum[p])));
    };
    std::vector<std::size_t> hit;
    for (std::size_t p = 0; p < np; ++p) {
      if (pair_event[p] != PairEvent::collision) continue;
      RawContactEvent e;
      e.kind = RawContactEvent::Kind::formed;
      e.time = t;
      e.i = members[pa[p]];
      e.j = members[pb[p]];
      e.contact_point = contact_point(p);
      e.impact_normal_velocity = out.history[p].impact_normal_velocity;
      e.internal = before.find(pa[p]) == before.find(pb[p]);
      e.size_i = static_cast<std::uint32_t>(before.size_of(pa[p]));
      e.size_j = static_cast<std::uint32_t>(before.size_of(pb[p]));
      out.events.push_back(e);
      if (!e.internal) {
        hit.push_back(pa[p]);
        hit.push_back(pb[p]);
      }
    }
    for (std::size_t a : hit) out.last_hit[a] = t;
    bool any_break = false;
    for (std::size_t p = 0; p < np && !any_break; ++p) any_break = pair_event[p] == PairEvent::contact_broken;
    if (!any_break) continue;
    std::vector<double> latest_hit(n, -std::numeric_limits<double>::infinity());
    for (std::size_t a = 0; a < n; ++a) {
      const std::size_t root = before.find(a);
      latest_hit[root] = std::max(latest_hit[root], out.last_hit[a]);
    }
    // The bodies as they were at their latest hit (events.hpp, the agglomerate that broke): the
    // contacts that formed before it. A hitter still attached to its target is not part of it.
    UnionFind at_hit(n);
    for (std::size_t p = 0; p < np; ++p) {
      if (was_in_contact[p] && formed_before[p] < latest_hit[before.find(pa[p])]) at_hit.unite(pa[p], pb[p]);
    }
    // The member of a broken bond's target that was hit last (the first of several).
    auto hit_member = [&](std::size_t a) {
      const std::size_t target = at_hit.find(a);
      std::size_t best = n;
      for (std::size_t m = 0; m < n; ++m) {
        if (at_hit.find(m) != target) continue;
        if (best == n || out.last_hit[m] > out.last_hit[best]) best = m;
      }
      return best < n && std::isfinite(out.last_hit[best]) ? members[best] : no_particle;
    };
    std::vector<std::pair<std::size_t, std::size_t>> split_counted;
    for (std::size_t p = 0; p < np; ++p) {
      if (pair_event[p] != PairEvent::contact_broken) continue;
      RawContactEvent e;
      e.kind = RawContactEvent::Kind::broken;
      e.time = t;
      e.i = members[pa[p]];
      e.j = members[pb[p]];
      e.contact_point = contact_point(p);
      e.formed_at = formed_before[p];
      const std::size_t ra = after.find(pa[p]), rb = after.find(pb[p]);
      if (ra != rb) {
        const std::pair<std::size_t, std::size_t> split(std::min(ra, rb), std::max(ra, rb));
        if (std::find(split_counted.begin(), split_counted.end(), split) == split_counted.end()) {
          e.splits = true;
          split_counted.push_back(split);
        }
      }
      e.size_before = static_cast<std::uint32_t>(before.size_of(pa[p]));
      e.fragment_i = static_cast<std::uint32_t>(after.size_of(pa[p]));
      e.fragment_j = static_cast<std::uint32_t>(after.size_of(pb[p]));
      e.last_hit_time = latest_hit[before.find(pa[p])];
      if (e.splits) e.hit_particle = hit_member(pa[p]);
      out.events.push_back(e);
    }
  }
  return true;
}

void System::prefetch_cluster(const std::vector<std::uint32_t>& members, const std::vector<std::size_t>& pairs) const {
  // The members of a cluster are scattered over the particle arrays (and their linearisations and
  // histories over the heap): a small cluster's step waits on memory more than it computes, so the
  // next cluster's state is requested while this one is integrated.
  for (const std::uint32_t i : members) {
    __builtin_prefetch(&particles_.position[i]);
    __builtin_prefetch(&particles_.velocity[i]);
    __builtin_prefetch(&particles_.angular_velocity[i]);
    __builtin_prefetch(&particles_.radius[i]);
    __builtin_prefetch(&particles_.mass[i]);
    __builtin_prefetch(&particles_.inertia[i]);
    __builtin_prefetch(&fluid_force_[i]);
    __builtin_prefetch(&fluid_torque_[i]);
    __builtin_prefetch(&contact_force_[i]);
    __builtin_prefetch(&contact_torque_[i]);
    __builtin_prefetch(&volume_fraction_[i]);
    __builtin_prefetch(&last_hit_time_[i]);
    if (anchors_valid_) {
      const char* anchor = reinterpret_cast<const char*>(&fluid_anchor_[i]);
      for (std::size_t line = 0; line < sizeof(FluidLinearisation); line += 64) __builtin_prefetch(anchor + line);
    }
  }
  for (const std::size_t p : pairs) {
    __builtin_prefetch(&candidates_[p]);
    if (const ContactHistory* h = candidate_history_[p]) __builtin_prefetch(h);
  }
}

bool System::integrate_rigid_cluster(const std::vector<std::uint32_t>& members, const std::vector<std::size_t>& pairs,
                                     ClusterResult& out) const {
  const std::size_t n = members.size();
  const std::size_t np = pairs.size();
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
  thread_local RigidScratch scratch;
  auto local = [&](std::uint32_t i) {
    return static_cast<std::uint32_t>(std::lower_bound(members.begin(), members.end(), i) - members.begin());
  };
  out.history.assign(np, ContactHistory{});
  out.has_history.assign(np, 0);
  auto& bonds = scratch.bonds;
  auto& bond_pair = scratch.bond_pair;
  bonds.clear();
  bond_pair.clear();
  for (std::size_t p = 0; p < np; ++p) {
    const Candidate& c = candidates_[pairs[p]];
    const ContactHistory* found = candidate_history_[pairs[p]];
    if (found == nullptr) continue;  // a far pair inside the agglomerate: it stays far
    const ContactHistory& h = *found;
    if (!h.in_contact || h.sliding || h.rolling || h.twisting) return false;
    out.history[p] = h;
    out.has_history[p] = 1;
    bonds.emplace_back(local(c.i), local(c.j));
    bond_pair.push_back(p);
  }
  // Offsets unwrapped around the first member (an agglomerate spans far less than half a box), then
  // taken from the centre of mass.
  auto& body = scratch.body;
  body.resize(n);
  const Vec3& origin = particles_.position[members[0]];
  double total_mass = 0.0;
  Vec3 centre = Vec3::Zero();
  for (std::size_t a = 0; a < n; ++a) {
    const std::uint32_t i = members[a];
    body[a] = RigidMember{box_.separation(origin, particles_.position[i]), particles_.velocity[i],
                          particles_.angular_velocity[i], particles_.mass[i], particles_.inertia[i],
                          fluid_force_[i], fluid_torque_[i]};
    total_mass += body[a].mass;
    centre += body[a].mass * body[a].offset;
  }
  centre /= total_mass;
  for (RigidMember& m : body) m.offset -= centre;
  auto& contact_point = scratch.contact_point;
  contact_point.resize(bonds.size());
  for (std::size_t b = 0; b < bonds.size(); ++b) {
    const auto [a, c] = bonds[b];
    const double ra = particles_.radius[members[a]], rc = particles_.radius[members[c]];
    contact_point[b] = body[a].offset + (ra / (ra + rc)) * (body[c].offset - body[a].offset);
  }
  auto& loads = scratch.loads;
  tree_bond_loads(body, bonds, contact_point, loads, scratch.load_scratch);
  const double fraction = parameters_.rigid_load_fraction;
  for (std::size_t b = 0; b < bonds.size(); ++b) {
    const BondLoad& load = loads[b];
    if (!load.in_tree) continue;
    const BondLimits limits = pair_.bond_limits(particles_.radius[members[bonds[b].first]],
                                                particles_.radius[members[bonds[b].second]],
                                                out.history[bond_pair[b]].radius_ratio);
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
  // Fluid force laws once per step at the predicted mid-step position, as for every cluster member.
  const double dt = parameters_.time_steps.particle;
  auto& terms = scratch.terms;
  terms.resize(n);
  for (std::size_t a = 0; a < n; ++a) {
    const std::uint32_t i = members[a];
    terms[a] = mid_step_fluid_terms(i, particles_.position[i], body[a].velocity, body[a].angular_velocity,
                                    contact_force_[i] + fluid_force_[i]);
  }
  const RigidStepResult step = rigid_step(body, terms, dt);
  out.prepare(members, pairs, true);
  out.trajectory.clear();
  // The bonds follow their load quasi-statically: their vibrations are what the rigid step leaves
  // out, their deformation is not. Each tree bond is set to the overlap and springs that carry its
  // load of this step (turned with the body); the child's side of it moves along the bond by the
  // change of overlap (breadth-first, so a parent is placed before its children; δ_C ~ 1e-5 r_p).
  // The members' contact forces are the bond forces of these loads. A loop-closing bond, which the
  // estimate gives no load, keeps its springs (turned) and takes its overlap from the geometry.
  const Mat3& rotation = step.rotation;
  auto& shift = scratch.shift;
  auto& bond_force = scratch.bond_force;
  auto& bond_torque = scratch.bond_torque;
  shift.assign(n, Vec3::Zero());
  bond_force.assign(n, Vec3::Zero());
  bond_torque.assign(n, Vec3::Zero());
  const double min_gap_factor = pair_.parameters().lubrication_min_gap_factor;
  const auto& order = scratch.load_scratch.order;
  const auto& parent_bond = scratch.load_scratch.parent_bond;
  for (std::size_t q = 1; q < order.size(); ++q) {
    const std::size_t child = order[q];
    const std::size_t b = parent_bond[child];
    const auto [a, c] = bonds[b];  // a = the pair's i (the smaller index)
    const std::size_t parent = a == child ? c : a;
    const BondLoad& load = loads[b];
    const double ri = particles_.radius[members[a]], rj = particles_.radius[members[c]];
    ContactHistory& h = out.history[bond_pair[b]];
    const double min_gap = min_gap_factor * 2.0 * ri * rj / (ri + rj);
    double ratio = 0.0;
    const double overlap = pair_.static_overlap(ri, rj, load.force_on_child.dot(load.normal), ratio);
    const Vec3 normal = rotation * load.normal;  // parent to child, at the end of the step
    const double distance = (body[child].offset - body[parent].offset).norm();
    shift[child] = shift[parent] + (ri + rj + min_gap - overlap - distance) * normal;
    h.overlap = overlap;
    h.gap = min_gap - overlap;
    h.radius_ratio = ratio;
    h.max_overlap = std::max(h.max_overlap, overlap);
    const Vec3 force = rotation * load.force_on_child, couple = rotation * load.moment_on_child;
    const Vec3 n_ij = a == child ? Vec3(-normal) : normal;
    const double on_i = a == child ? 1.0 : -1.0;
    pair_.set_static_springs(ri, rj, n_ij, on_i * force, on_i * couple, h);
    // The bond's force acts at the contact point, at distance r / (r_i + r_j) of the centre distance.
    const double centre_distance = ri + rj + min_gap - overlap;
    const double child_arm = (a == child ? ri : rj) / (ri + rj) * centre_distance;
    const double parent_arm = centre_distance - child_arm;
    bond_force[child] += force;
    bond_torque[child] += couple + (-child_arm * normal).cross(force);
    bond_force[parent] -= force;
    bond_torque[parent] -= couple + (parent_arm * normal).cross(force);
  }
  {
    // The stretch moves no centre of mass.
    Vec3 mean_shift = Vec3::Zero();
    for (std::size_t a = 0; a < n; ++a) mean_shift += body[a].mass * shift[a];
    mean_shift /= total_mass;
    for (std::size_t a = 0; a < n; ++a) shift[a] -= mean_shift;
  }
  for (std::size_t a = 0; a < n; ++a) {
    const std::uint32_t i = members[a];
    const Vec3 offset = rotation * body[a].offset;
    // Unwrapped from the member's own start.
    out.x[a] = particles_.position[i] + step.displacement + (offset - body[a].offset) + shift[a];
    out.v[a] = step.velocity + step.angular_velocity.cross(offset);
    out.omega[a] = step.angular_velocity;
    out.fluid_force[a] = terms[a].total_force(out.v[a]);
    out.fluid_torque[a] = terms[a].total_torque(out.omega[a]);
    out.impulse[a] = (0.5 * dt) * (fluid_force_[i] + out.fluid_force[a]);
    out.contact_force[a] = bond_force[a];
    out.contact_torque[a] = bond_torque[a];
    out.last_hit[a] = last_hit_time_[i];
  }
  for (std::size_t b = 0; b < bonds.size(); ++b) {
    if (loads[b].in_tree) continue;
    ContactHistory& h = out.history[bond_pair[b]];
    const auto [a, c] = bonds[b];
    const double ri = particles_.radius[members[a]], rj = particles_.radius[members[c]];
    h.sliding_spring = rotation * h.sliding_spring;
    h.rolling_spring = rotation * h.rolling_spring;
    const Vec3 d = rotation * (body[c].offset - body[a].offset) + shift[c] - shift[a];
    h.gap = d.norm() - ri - rj;
    h.overlap = min_gap_factor * 2.0 * ri * rj / (ri + rj) - h.gap;
  }
  return true;
}

FluidForceTerms System::mid_step_fluid_terms(std::size_t i, const Vec3& x, const Vec3& v, const Vec3& omega,
                                             const Vec3& force) const {
  const double dt = parameters_.time_steps.particle;
  const Vec3 mid_position = x + (0.5 * dt) * half_kick(v, force, particles_.mass[i], dt);
  return fluid_model_.evaluate(FluidForceInput{v, omega, particles_.radius[i], volume_fraction_[i], fluid_seen_by(i, mid_position)});
}

void System::advance_free(const std::vector<std::uint32_t>& free, const std::vector<Vec3>& displacement) {
  const double dt = parameters_.time_steps.particle;
  pool_->parallel_for(free.size(), [&](std::size_t begin, std::size_t end) {
    std::vector<Vec3> x_new(end - begin), v_half(end - begin), omega_half(end - begin);
    for (std::size_t q = begin; q < end; ++q) {
      const std::uint32_t i = free[q];
      v_half[q - begin] = half_kick(particles_.velocity[i], contact_force_[i] + fluid_force_[i], particles_.mass[i], dt);
      omega_half[q - begin] = half_kick(particles_.angular_velocity[i], contact_torque_[i] + fluid_torque_[i],
                                        particles_.inertia[i], dt);
      x_new[q - begin] = box_.wrap(Vec3(particles_.position[i] + displacement[i]));
    }
    std::vector<FluidSample> fluid;
    if (anchors_valid_) {
      fluid.resize(x_new.size());
      for (std::size_t q = begin; q < end; ++q) fluid[q - begin] = fluid_seen_by(free[q], x_new[q - begin]);
    } else if (field_) {
      field_->sample(x_new, fluid);
    } else {
      fluid.assign(x_new.size(), FluidSample{});
    }
    for (std::size_t q = begin; q < end; ++q) {
      const std::uint32_t i = free[q];
      const std::size_t s = q - begin;
      FluidForceInput input{v_half[s], omega_half[s], particles_.radius[i], volume_fraction_[i], fluid[s]};
      Vec3 v, omega;
      const FluidForceTerms terms = second_half_kick(fluid_model_, input, Vec3::Zero(), Vec3::Zero(),
                                                     particles_.mass[i], particles_.inertia[i], dt, v, omega);
      const Vec3 fluid_force = terms.total_force(v);
      fluid_impulse_[i] += (0.5 * dt) * (fluid_force_[i] + fluid_force);
      particles_.position[i] = x_new[s];
      particles_.velocity[i] = v;
      particles_.angular_velocity[i] = omega;
      fluid_force_[i] = fluid_force;
      fluid_torque_[i] = terms.total_torque(omega);
      contact_force_[i] = Vec3::Zero();
      contact_torque_[i] = Vec3::Zero();
    }
  });
}

void System::advance() {
  last_step_ = StepStatistics{};
  const std::size_t n = size();
  const double dt = parameters_.time_steps.particle;
  const int substeps = parameters_.time_steps.substeps();
  if (n == 0) {
    time_ += dt;
    ++step_;
    impulse_duration_ += dt;
    events_.decide(time_);
    return;
  }
  using clock = std::chrono::steady_clock;
  const auto start = clock::now();
  refresh_fluid_forces();
  const auto refreshed = clock::now();
  if (!contact_forces_valid_) initialise_contact_forces();

  std::vector<Vec3> displacement(n);
  pool_->parallel_for(n, [&](std::size_t begin, std::size_t end) {
    for (std::size_t i = begin; i < end; ++i) {
      displacement[i] =
          dt * half_kick(particles_.velocity[i], contact_force_[i] + fluid_force_[i], particles_.mass[i], dt);
    }
  });
  ensure_candidates(displacement);

  std::vector<std::pair<std::uint32_t, std::uint32_t>> merges;  // pairs found to interact across clusters
  // Reused across steps (slot capacities survive). Accessed through a reference so that the pool's
  // lambdas see this thread's vector, not their own thread_local instance.
  thread_local std::vector<ClusterResult> cluster_results;
  std::vector<ClusterResult>& results = cluster_results;
  std::vector<std::int64_t> cluster_of(n, -1);
  const int bonded_substeps = parameters_.time_steps.bonded_substeps();
  const bool use_bonded_step = bonded_substeps < substeps;
  const bool use_rigid = parameters_.rigid_load_fraction > 0.0;
  const bool use_settled = use_bonded_step || use_rigid;
  const double settled_before =
      use_settled ? time_ - parameters_.bond_settle_time : -std::numeric_limits<double>::infinity();
  for (;;) {
    // Near pairs: in contact, or within interaction range somewhere along the free step.
    // 0: far, 1: near, 2: far with a left-over history (out of range, not in contact) to forget,
    // 3: near, a contact formed before settled_before and not stretched (may belong to a settled cluster).
    std::vector<char> near(candidates_.size(), 0);
    pool_->parallel_for(candidates_.size(), [&](std::size_t begin, std::size_t end) {
      for (std::size_t p = begin; p < end; ++p) {
        const Candidate& c = candidates_[p];
        const ContactHistory* h = candidate_history_[p];
        if (h != nullptr && h->in_contact) {
          // Settled: old enough, and not stretched into the tensile branch (δ < 0) that ends in rupture
          // at δ = −δ_C, where the JKR force changes ever faster with δ.
          near[p] = h->formed_at <= settled_before && h->overlap >= 0.0 ? 3 : 1;
          continue;
        }
        const Vec3 d0 = box_.separation(particles_.position[c.i], particles_.position[c.j]);
        const double gap = minimum_gap_along_segments(d0, displacement[c.j] - displacement[c.i],
                                                      particles_.radius[c.i] + particles_.radius[c.j]);
        near[p] = gap < c.interaction_gap ? 1 : (h != nullptr ? 2 : 0);
      }
    });
    for (std::size_t p = 0; p < candidates_.size(); ++p) {
      if (near[p] == 2) {
        histories_.erase(key(candidates_[p].i, candidates_[p].j));
        candidate_history_[p] = nullptr;
        near[p] = 0;
      }
    }
    // Union-find over the particles of near pairs only (few in a dilute suspension). Flags and a
    // dense slot table instead of sorting: `involved` comes out sorted by particle index.
    std::vector<std::uint32_t> slot_of(n, 0);
    std::vector<char> is_involved(n, 0);
    for (std::size_t p = 0; p < candidates_.size(); ++p) {
      if (!near[p]) continue;
      is_involved[candidates_[p].i] = 1;
      is_involved[candidates_[p].j] = 1;
      ++last_step_.near_pairs;
    }
    for (const auto& [a, b] : merges) {
      is_involved[a] = 1;
      is_involved[b] = 1;
    }
    std::vector<std::uint32_t> involved;
    for (std::size_t i = 0; i < n; ++i) {
      if (!is_involved[i]) continue;
      slot_of[i] = static_cast<std::uint32_t>(involved.size());
      involved.push_back(static_cast<std::uint32_t>(i));
    }
    UnionFind sets(involved.size());
    for (std::size_t p = 0; p < candidates_.size(); ++p) {
      if (near[p]) sets.unite(slot_of[candidates_[p].i], slot_of[candidates_[p].j]);
    }
    for (const auto& [a, b] : merges) sets.unite(slot_of[a], slot_of[b]);
    // Clusters numbered by their smallest particle; member and pair lists keep their capacity
    // between steps (thousands of small clusters per step).
    std::fill(cluster_of.begin(), cluster_of.end(), -1);
    thread_local std::vector<std::vector<std::uint32_t>> member_lists;
    thread_local std::vector<std::vector<std::size_t>> pair_lists;
    std::vector<std::vector<std::uint32_t>>& members = member_lists;
    std::vector<std::vector<std::size_t>>& cluster_pairs = pair_lists;
    std::size_t cluster_count = 0;
    std::vector<std::int64_t> cluster_of_root(involved.size(), -1);
    for (std::size_t s = 0; s < involved.size(); ++s) {
      const std::size_t root = sets.find(s);
      if (cluster_of_root[root] < 0) {
        cluster_of_root[root] = static_cast<std::int64_t>(cluster_count);
        if (members.size() <= cluster_count) members.emplace_back();
        members[cluster_count].clear();
        ++cluster_count;
      }
      cluster_of[involved[s]] = cluster_of_root[root];
      members[static_cast<std::size_t>(cluster_of_root[root])].push_back(involved[s]);
    }
    members.resize(cluster_count);
    if (cluster_pairs.size() < cluster_count) cluster_pairs.resize(cluster_count);
    for (std::size_t c = 0; c < cluster_count; ++c) cluster_pairs[c].clear();
    for (std::size_t p = 0; p < candidates_.size(); ++p) {
      const auto ci = cluster_of[candidates_[p].i];
      if (ci >= 0 && ci == cluster_of[candidates_[p].j]) cluster_pairs[static_cast<std::size_t>(ci)].push_back(p);
    }
    // Settled clusters (TimeSteps::bonded): every near pair a contact older than the settle time, no
    // member hit within it, no outside particle merged in.
    std::vector<char> settled(members.size(), use_settled ? 1 : 0);
    if (use_settled) {
      for (std::size_t p = 0; p < candidates_.size(); ++p) {
        if (near[p] == 1) settled[static_cast<std::size_t>(cluster_of[candidates_[p].i])] = 0;
      }
      for (const auto& [a, b] : merges) settled[static_cast<std::size_t>(cluster_of[a])] = 0;
      for (std::size_t c = 0; c < members.size(); ++c) {
        for (const std::uint32_t i : members[c]) {
          if (last_hit_time_[i] > settled_before) {
            settled[c] = 0;
            break;
          }
        }
      }
    }
    // For each member of an integrated cluster (while it is in cache): how far it gets from its start
    // over the step (bounds the conflict search below), its slot in its result, and whether it left
    // the region the candidate list covers.
    std::atomic<bool> left{false};
    std::vector<double> excursion(n, 0.0);
    std::vector<std::uint32_t> slot_in_result(n, 0);
    auto note_motion = [&](const ClusterResult& r) {
      const std::size_t m = r.members.size();
      for (std::size_t a = 0; a < m; ++a) {
        const std::uint32_t i = r.members[a];
        // |x_k - ref| <= |x_0 - ref| + |x_k - x_0| (the trajectory is unwrapped from x_0): the exact
        // periodic distances are only needed for a member that the bound does not clear.
        const Vec3& x0 = particles_.position[i];
        slot_in_result[i] = static_cast<std::uint32_t>(a);
        if (r.rigid) {
          // A straight segment: its farthest point from any reference is an end point.
          excursion[i] = (r.x[a] - x0).norm();
          if (box_.separation(reference_position_[i], r.x[a]).norm() > 0.5 * skin_)
            left.store(true, std::memory_order_relaxed);
          continue;
        }
        double farthest = 0.0;
        for (std::size_t k = a; k < r.trajectory.size(); k += m)
          farthest = std::max(farthest, (r.trajectory[k] - x0).squaredNorm());
        excursion[i] = std::sqrt(farthest);
        if (box_.separation(reference_position_[i], x0).norm() + excursion[i] <= 0.5 * skin_) continue;
        for (std::size_t k = a; k < r.trajectory.size(); k += m) {
          if (box_.separation(reference_position_[i], r.trajectory[k]).norm() > 0.5 * skin_) {
            left.store(true, std::memory_order_relaxed);
            break;
          }
        }
      }
    };
    std::vector<char> redone(members.size(), 0), rigid(members.size(), 0);
    auto integrate = [&](std::size_t c, ThreadPool* pool) {
      if (settled[c] && use_rigid && integrate_rigid_cluster(members[c], cluster_pairs[c], results[c])) {
        rigid[c] = 1;
      } else if (!(settled[c] && use_bonded_step &&
                   integrate_cluster(members[c], cluster_pairs[c], results[c], pool, bonded_substeps))) {
        redone[c] = settled[c] && use_bonded_step;
        integrate_cluster(members[c], cluster_pairs[c], results[c], pool, substeps);
      }
      note_motion(results[c]);
    };
    results.resize(members.size());  // slots keep their capacity; integrate_cluster rewrites every field
    std::vector<std::size_t> small;
    for (std::size_t c = 0; c < members.size(); ++c) {
      if (members[c].size() >= kLargeCluster) {
        integrate(c, pool_.get());
      } else {
        small.push_back(c);
      }
    }
    // Clusters of one to hundreds of members: handed out in small chunks as threads become free.
    pool_->parallel_for_dynamic(small.size(), [&](std::size_t begin, std::size_t end) {
      for (std::size_t q = begin; q < end; ++q) {
        if (q + 1 < end) prefetch_cluster(members[small[q + 1]], cluster_pairs[small[q + 1]]);
        integrate(small[q], nullptr);
      }
    }, 32);
    last_step_.clusters = members.size();
    last_step_.settled_clusters = 0;
    last_step_.settled_redone = 0;
    last_step_.settled_particles = 0;
    last_step_.rigid_clusters = 0;
    last_step_.rigid_particles = 0;
    for (std::size_t c = 0; c < members.size(); ++c) {
      // Settled: moved rigidly or with dt_B (a settled cluster whose rigid step was refused and that
      // has no dt_B went with dt_C).
      const bool coarse = rigid[c] || (settled[c] && use_bonded_step && !redone[c]);
      last_step_.settled_clusters += coarse;
      last_step_.settled_particles += coarse ? members[c].size() : 0;
      last_step_.settled_redone += redone[c];
      last_step_.rigid_clusters += rigid[c];
      last_step_.rigid_particles += rigid[c] ? members[c].size() : 0;
    }

    // Did any particle leave the region the candidate list covers? The cluster members were checked
    // as they were integrated (note_motion); now the free particles.
    pool_->parallel_for(n, [&](std::size_t begin, std::size_t end) {
      for (std::size_t i = begin; i < end && !left.load(std::memory_order_relaxed); ++i) {
        if (cluster_of[i] < 0 &&
            box_.separation(reference_position_[i], Vec3(particles_.position[i] + displacement[i])).norm() > 0.5 * skin_) {
          left.store(true, std::memory_order_relaxed);
        }
      }
    });
    const bool outside = left.load();
    if (outside) {
      rebuild_candidates(2.0 * skin_);
      continue;
    }
    // Does a cluster particle come within range of a particle outside its cluster at a sub-step?
    auto position_at = [&](std::uint32_t i, int k) -> Vec3 {
      const auto c = cluster_of[i];
      if (c < 0) return particles_.position[i] + (static_cast<double>(k) / substeps) * displacement[i];
      const ClusterResult& r = results[static_cast<std::size_t>(c)];
      if (r.rigid) {
        const Vec3& x0 = particles_.position[i];
        return Vec3(x0 + (static_cast<double>(k) / substeps) * (r.x[slot_in_result[i]] - x0));
      }
      return r.trajectory[static_cast<std::size_t>(k - 1) * r.members.size() + slot_in_result[i]];
    };
    auto farthest_excursion = [&](std::uint32_t i) {
      return cluster_of[i] < 0 ? displacement[i].norm() : excursion[i];  // free: straight segment
    };
    std::vector<char> conflict(candidates_.size(), 0);
    pool_->parallel_for(candidates_.size(), [&](std::size_t begin, std::size_t end) {
      for (std::size_t p = begin; p < end; ++p) {
        const Candidate& c = candidates_[p];
        if (cluster_of[c.i] == cluster_of[c.j] || (cluster_of[c.i] < 0 && cluster_of[c.j] < 0)) continue;
        const double radius_sum = particles_.radius[c.i] + particles_.radius[c.j];
        // |d_k| >= |d_0| - |x_i,k - x_i,0| - |x_j,k - x_j,0|: most pairs are cleared without the sub-steps.
        if (box_.separation(particles_.position[c.i], particles_.position[c.j]).norm() - radius_sum -
                farthest_excursion(c.i) - farthest_excursion(c.j) >=
            c.interaction_gap)
          continue;
        for (int k = 1; k <= substeps; ++k) {
          if (box_.separation(position_at(c.i, k), position_at(c.j, k)).norm() - radius_sum < c.interaction_gap) {
            conflict[p] = 1;
            break;
          }
        }
      }
    });
    bool any_conflict = false;
    for (std::size_t p = 0; p < candidates_.size(); ++p) {
      if (conflict[p]) {
        merges.emplace_back(candidates_[p].i, candidates_[p].j);
        any_conflict = true;
      }
    }
    if (!any_conflict) break;
    ++last_step_.redo_passes;
  }

  // Commit: free particles, then clusters.
  std::vector<std::uint32_t> free;
  free.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    if (cluster_of[i] < 0) free.push_back(static_cast<std::uint32_t>(i));
  }
  const auto free_start = clock::now();
  advance_free(free, displacement);
  const auto free_end = clock::now();
  last_step_.free_particles = free.size();
  last_step_.candidate_pairs = candidates_.size();
  // Members and existing histories in parallel (every particle and pair belongs to one cluster),
  // then the histories that appear or go, serially and in cluster order, as the map must be changed.
  pool_->parallel_for(results.size(), [&](std::size_t begin, std::size_t end) {
    for (std::size_t c = begin; c < end; ++c) {
      const ClusterResult& r = results[c];
      for (std::size_t a = 0; a < r.members.size(); ++a) {
        const std::uint32_t i = r.members[a];
        particles_.position[i] = box_.wrap(r.x[a]);
        particles_.velocity[i] = r.v[a];
        particles_.angular_velocity[i] = r.omega[a];
        contact_force_[i] = r.contact_force[a];
        contact_torque_[i] = r.contact_torque[a];
        fluid_force_[i] = r.fluid_force[a];
        fluid_torque_[i] = r.fluid_torque[a];
        fluid_impulse_[i] += r.impulse[a];
        last_hit_time_[i] = r.last_hit[a];
      }
      for (std::size_t p = 0; p < r.pairs.size(); ++p) {
        ContactHistory* existing = candidate_history_[r.pairs[p]];
        if (existing != nullptr && r.has_history[p]) *existing = r.history[p];
      }
    }
  }, 16);
  std::vector<RawContactEvent> raw;
  for (const ClusterResult& r : results) {
    last_step_.cluster_particles += r.members.size();
    for (std::size_t p = 0; p < r.pairs.size(); ++p) {
      if (!r.rigid && r.has_history[p] && r.history[p].in_contact) {
        const Candidate& c = candidates_[r.pairs[p]];
        double fraction = r.history[p].overlap / std::min(particles_.radius[c.i], particles_.radius[c.j]);
        if (std::isnan(fraction)) fraction = std::numeric_limits<double>::infinity();
        if (fraction > last_step_.largest_overlap_fraction) {
          last_step_.largest_overlap_fraction = fraction;
          last_step_.largest_overlap_i = c.i;
          last_step_.largest_overlap_j = c.j;
        }
      }
      const bool existing = candidate_history_[r.pairs[p]] != nullptr;
      if (existing == static_cast<bool>(r.has_history[p])) continue;
      const Candidate& c = candidates_[r.pairs[p]];
      if (r.has_history[p]) {
        ContactHistory& created = histories_[key(c.i, c.j)];
        created = r.history[p];
        candidate_history_[r.pairs[p]] = &created;
      } else {
        histories_.erase(key(c.i, c.j));
        candidate_history_[r.pairs[p]] = nullptr;
      }
    }
    raw.insert(raw.end(), r.events.begin(), r.events.end());
  }
  time_ += dt;
  ++step_;
  impulse_duration_ += dt;
  agglomerates_valid_ = false;
  std::stable_sort(raw.begin(), raw.end(), [](const RawContactEvent& a, const RawContactEvent& b) {
    if (a.time != b.time) return a.time < b.time;
    return a.kind < b.kind;  // collisions of a sub-step before its breaks, as integrate_cluster saw them
  });
  std::vector<std::size_t> new_collisions, new_breakages;
  for (const auto& e : raw) events_.record(e, &new_collisions, &new_breakages);
  for (std::size_t k : new_collisions) fill_q(events_.collisions()[k]);
  for (std::size_t k : new_breakages) fill_q(events_.breakages()[k]);
  events_.decide(time_);
  check_sanity();
  auto seconds = [](clock::time_point a, clock::time_point b) { return std::chrono::duration<double>(b - a).count(); };
  const double transport = seconds(start, refreshed) + seconds(free_start, free_end);
  advance_timing_.transport += transport;
  advance_timing_.contacts += seconds(start, clock::now()) - transport;
  advance_timing_.cluster_particle_steps += last_step_.cluster_particles;
  advance_timing_.settled_particle_steps += last_step_.settled_particles;
  advance_timing_.settled_redone += last_step_.settled_redone;
  advance_timing_.rigid_particle_steps += last_step_.rigid_particles;
}

void System::check_bonded_time_step() const {
  const double dt = parameters_.time_steps.bonded;
  if (size() == 0 || dt == 0.0) return;
  const auto smallest = std::min_element(particles_.mass.begin(), particles_.mass.end()) - particles_.mass.begin();
  const auto k = static_cast<std::size_t>(smallest);
  const double r = particles_.radius[k], m = particles_.mass[k], inertia = particles_.inertia[k];
  const double largest = pair_.recommended_bonded_time_step(r, r, m, m, inertia, inertia);
  if (dt > largest) {
    std::ostringstream message;
    message << "bonded time step = " << dt << " is not allowed: the bonded contact of radius " << r << " and mass " << m
            << " needs dt <= " << largest << " (30 steps per period of its fastest vibration mode)";
    throw std::invalid_argument(message.str());
  }
}

void System::check_collision_time_step(double max_impact_speed) const {
  if (size() == 0) return;
  const auto smallest = std::min_element(particles_.mass.begin(), particles_.mass.end()) - particles_.mass.begin();
  const double r = particles_.radius[static_cast<std::size_t>(smallest)];
  const double m = particles_.mass[static_cast<std::size_t>(smallest)];
  pair_.check_collision_time_step(parameters_.time_steps.collision, r, r, m, m, max_impact_speed);
}

void System::advance_to(double end_time) {
  const double dt = parameters_.time_steps.particle;
  while (time_ < end_time - 0.5 * dt) advance();
}

void System::fill_q(CollisionEvent& e) const {
  if (field_ && field_->provides_gradient()) e.q = q_criterion(field_->sample(e.contact_point).velocity_gradient);
}

void System::fill_q(BreakageEvent& e) const {
  if (field_ && field_->provides_gradient()) e.q = q_criterion(field_->sample(e.contact_point).velocity_gradient);
}

void System::check_sanity() const {
  for (std::size_t i = 0; i < size(); ++i) {
    if (!particles_.position[i].allFinite() || !particles_.velocity[i].allFinite() ||
        !particles_.angular_velocity[i].allFinite()) {
      std::ostringstream m;
      m << "DEM state of particle " << i << " is not finite at t = " << time_;
      throw std::runtime_error(m.str());
    }
  }
  // Only contacts integrated in this step can have changed (a rigid agglomerate keeps its overlaps).
  if (!(last_step_.largest_overlap_fraction < 0.5)) {
    const std::uint32_t i = last_step_.largest_overlap_i, j = last_step_.largest_overlap_j;
    std::ostringstream m;
    m << "contact between particles " << i << " and " << j << " blew up at t = " << time_ << ": overlap "
      << history(i, j)->overlap << " exceeds half the smaller radius (the collision time step is too large?)";
    throw std::runtime_error(m.str());
  }
}

std::vector<Vec3> System::mean_fluid_force() const {
  std::vector<Vec3> f(size(), Vec3::Zero());
  if (impulse_duration_ > 0.0) {
    for (std::size_t i = 0; i < size(); ++i) f[i] = fluid_impulse_[i] / impulse_duration_;
  } else {
    f = fluid_force_;
  }
  return f;
}

void System::reset_fluid_impulse() {
  std::fill(fluid_impulse_.begin(), fluid_impulse_.end(), Vec3::Zero());
  impulse_duration_ = 0.0;
}

std::size_t System::contact_count() const {
  std::size_t c = 0;
  for (const auto& [k, h] : histories_) c += h.in_contact;
  return c;
}

std::vector<NeighborPair> System::bonds() const {
  std::vector<NeighborPair> b;
  for (const auto& [k, h] : histories_) {
    if (h.in_contact) b.push_back(NeighborPair{static_cast<std::uint32_t>(k >> 32), static_cast<std::uint32_t>(k & 0xffffffffu)});
  }
  std::sort(b.begin(), b.end());
  return b;
}

const ContactHistory* System::history(std::size_t i, std::size_t j) const {
  if (i > j) std::swap(i, j);
  const auto it = histories_.find(key(i, j));
  return it == histories_.end() ? nullptr : &it->second;
}

const Agglomerates& System::agglomerates() const {
  if (!agglomerates_valid_) {
    agglomerates_ = find_agglomerates(particles_, box_, bonds());
    agglomerates_valid_ = true;
  }
  return agglomerates_;
}

double System::linear_momentum_norm() const { return particles_.linear_momentum().norm(); }

SystemState System::state() const {
  SystemState s;
  s.time = time_;
  s.step = step_;
  s.particles = particles_;
  s.contact_force = contact_force_;
  s.contact_torque = contact_torque_;
  s.fluid_force = fluid_force_;
  s.fluid_torque = fluid_torque_;
  s.fluid_impulse = fluid_impulse_;
  s.impulse_duration = impulse_duration_;
  s.volume_fraction = volume_fraction_;
  s.last_hit_time = last_hit_time_;
  for (const auto& [k, h] : histories_) {
    s.contacts.push_back(PairHistoryRecord{static_cast<std::uint32_t>(k >> 32), static_cast<std::uint32_t>(k & 0xffffffffu), h});
  }
  std::sort(s.contacts.begin(), s.contacts.end(), [](const PairHistoryRecord& a, const PairHistoryRecord& b) {
    return a.i != b.i ? a.i < b.i : a.j < b.j;
  });
  s.events = events_.state();
  s.fluid_forces_stale = fluid_forces_stale_;
  s.contact_forces_valid = contact_forces_valid_;
  return s;
}

void System::restore(const SystemState& s) {
  const std::size_t n = s.particles.size();
  auto check = [&](std::size_t got, const char* what) {
    if (got != n) {
      std::ostringstream m;
      m << "DEM state: " << what << " has " << got << " entries for " << n << " particles";
      throw std::invalid_argument(m.str());
    }
  };
  check(s.particles.velocity.size(), "velocity");
  check(s.particles.angular_velocity.size(), "angular velocity");
  check(s.particles.radius.size(), "radius");
  check(s.particles.density.size(), "density");
  check(s.particles.mass.size(), "mass");
  check(s.particles.inertia.size(), "inertia");
  check(s.contact_force.size(), "contact force");
  check(s.contact_torque.size(), "contact torque");
  check(s.fluid_force.size(), "fluid force");
  check(s.fluid_torque.size(), "fluid torque");
  check(s.fluid_impulse.size(), "fluid impulse");
  check(s.volume_fraction.size(), "volume fraction");
  check(s.last_hit_time.size(), "last hit time");
  for (const auto& c : s.contacts) {
    if (c.i >= c.j || c.j >= n) throw std::invalid_argument("DEM state: a contact refers to particles out of range");
  }
  time_ = s.time;
  step_ = s.step;
  particles_ = s.particles;
  contact_force_ = s.contact_force;
  contact_torque_ = s.contact_torque;
  fluid_force_ = s.fluid_force;
  fluid_torque_ = s.fluid_torque;
  fluid_impulse_ = s.fluid_impulse;
  impulse_duration_ = s.impulse_duration;
  volume_fraction_ = s.volume_fraction;
  last_hit_time_ = s.last_hit_time;
  histories_.clear();
  candidate_history_.clear();  // pointed into the old map; rebuilt with the candidates
  candidates_.clear();
  for (const auto& c : s.contacts) histories_[key(c.i, c.j)] = c.history;
  events_.restore(s.events);
  fluid_forces_stale_ = s.fluid_forces_stale;
  anchors_valid_ = false;
  contact_forces_valid_ = s.contact_forces_valid;
  candidates_valid_ = false;
  agglomerates_valid_ = false;
}

}  // namespace agglo::dem
