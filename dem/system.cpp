#include "dem/system.hpp"
#include "flow/reject.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "dem/rigid_cluster.hpp"

namespace agglo::dem {

namespace {

bool uses_volume_fraction(const std::vector<std::string>& laws) {
  return std::find(laws.begin(), laws.end(), "di-felice-drag") != laws.end();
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
    flow::reject_value("volume fraction sampling factor", volume_fraction_sampling_factor, "must be > 1");
  }
  if (!(neighbor_skin_factor > 0.0)) flow::reject_value("neighbour skin factor", neighbor_skin_factor, "must be > 0");
  if (threads < 1) flow::reject_value("threads", threads, "must be >= 1");
  if (!(bond_settle_time >= 0.0) || !std::isfinite(bond_settle_time))
    flow::reject_value("bond settle time", bond_settle_time, "must be a finite number >= 0");
  if (!(rigid_load_fraction >= 0.0 && rigid_load_fraction < 1.0))
    flow::reject_value("rigid load fraction", rigid_load_fraction, "must lie in [0, 1) (0 = no rigid agglomerates)");
  if (std::abs(contact.fluid_viscosity - fluid.dynamic_viscosity()) > 1e-12 * fluid.dynamic_viscosity()) {
    std::ostringstream m;
    m << "contact fluid viscosity = " << contact.fluid_viscosity
      << " is not allowed: must equal the fluid's dynamic viscosity " << fluid.dynamic_viscosity();
    throw std::invalid_argument(m.str());
  }
  FluidForceModel model(fluid_forces, fluid);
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
  return ri + rj + pair.scales(ri, rj).min_gap - pair.equilibrium_overlap(ri, rj);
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
  candidates_.invalidate();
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
  histories_.assign(i, j, h);
  contact_forces_valid_ = false;
  candidates_.invalidate();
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

void System::set_fluid_anchors(std::vector<FluidLinearisation> anchors) {
  if (anchors.size() != size()) {
    std::ostringstream m;
    m << "DEM: " << anchors.size() << " fluid linearisations for " << size() << " particles";
    throw std::invalid_argument(m.str());
  }
  fluid_anchor_ = std::move(anchors);
  anchors_valid_ = true;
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

FluidView System::fluid_view() const {
  return FluidView{field_.get(), anchors_valid_ ? &fluid_anchor_ : nullptr, &box_};
}

StepView System::view() const {
  return StepView{particles_,   contact_force_, contact_torque_, fluid_force_, fluid_torque_,
                  volume_fraction_, last_hit_time_, candidates_,   box_,         pair_,
                  fluid_model_, fluid_view(),   parameters_.time_steps, time_, parameters_.rigid_load_fraction};
}

void System::refresh_fluid_forces() {
  ensure_anchors();
  if (!fluid_forces_stale_) return;
  if (uses_volume_fraction_) {
    volume_fraction_ = local_volume_fraction(particles_, box_, parameters_.volume_fraction_sampling_factor, pool_.get());
  }
  const FluidView fluid = fluid_view();
  pool_->parallel_for(size(), [&](std::size_t begin, std::size_t end) {
    for (std::size_t i = begin; i < end; ++i) {
      const FluidForceTerms t =
          fluid_model_.evaluate(FluidForceInput{particles_.velocity[i], particles_.angular_velocity[i], particles_.radius[i],
                                                volume_fraction_[i], fluid.seen_by(i, particles_.position[i])});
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
  for (PairHistoryRecord& record : histories_.records()) {
    const std::size_t i = record.i, j = record.j;
    ContactHistory& copy = record.history;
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
  candidates_.rebuild(particles_, box_, pair_, histories_, skin, *pool_);
  ++last_step_.neighbor_rebuilds;
}

void System::ensure_candidates(const std::vector<Vec3>& displacement) {
  if (candidates_.ensure(particles_, box_, pair_, histories_, displacement, parameters_.neighbor_skin_factor, *pool_))
    ++last_step_.neighbor_rebuilds;
}
void System::advance_free(const std::vector<Vec3>& displacement) {
  const double dt = parameters_.time_steps.particle;
  std::vector<std::uint32_t> free;
  free.reserve(size());
  for (std::size_t i = 0; i < size(); ++i) {
    if (clusters_.of(i) < 0) free.push_back(static_cast<std::uint32_t>(i));
  }
  last_step_.free_particles = free.size();
  const FluidView fluid_seen = fluid_view();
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
      for (std::size_t q = begin; q < end; ++q) fluid[q - begin] = fluid_seen.seen_by(free[q], x_new[q - begin]);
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
  using clock = std::chrono::steady_clock;
  last_step_ = StepStatistics{};
  const double dt = parameters_.time_steps.particle;
  if (size() == 0) {
    time_ += dt;
    ++step_;
    impulse_duration_ += dt;
    if (raw_event_sink_ == nullptr) events_.decide(time_);
    return;
  }
  const auto start = clock::now();
  refresh_fluid_forces();
  const auto refreshed = clock::now();
  if (!contact_forces_valid_) initialise_contact_forces();
  const std::vector<Vec3> displacement = free_displacements();
  ensure_candidates(displacement);
  integrate_clusters(displacement);
  const auto free_start = clock::now();
  advance_free(displacement);
  const auto free_end = clock::now();
  last_step_.candidate_pairs = candidates_.size();
  commit_clusters();
  std::vector<RawContactEvent> raw = commit_histories();
  time_ += dt;
  ++step_;
  impulse_duration_ += dt;
  agglomerates_valid_ = false;
  record_events(raw);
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

std::vector<Vec3> System::free_displacements() const {
  const double dt = parameters_.time_steps.particle;
  std::vector<Vec3> displacement(size());
  pool_->parallel_for(size(), [&](std::size_t begin, std::size_t end) {
    for (std::size_t i = begin; i < end; ++i) {
      displacement[i] =
          dt * half_kick(particles_.velocity[i], contact_force_[i] + fluid_force_[i], particles_.mass[i], dt);
    }
  });
  return displacement;
}

void System::integrate_clusters(const std::vector<Vec3>& displacement) {
  const bool use_settled = parameters_.time_steps.bonded_substeps() < parameters_.time_steps.substeps() ||
                           parameters_.rigid_load_fraction > 0.0;
  const double settled_before =
      use_settled ? time_ - parameters_.bond_settle_time : -std::numeric_limits<double>::infinity();
  ParticlePairs merges;  // pairs found to interact across clusters
  std::vector<char> near;
  for (;;) {
    classify_near_pairs(candidates_, particles_, box_, displacement, settled_before, *pool_, near);
    forget_stale_histories(near);
    last_step_.near_pairs += clusters_.build(size(), candidates_, near, merges);
    const std::vector<char> settled =
        use_settled ? clusters_.settled(candidates_, near, merges, last_hit_time_, settled_before)
                    : std::vector<char>(clusters_.count(), 0);
    std::vector<char> rigid, redone;
    ClusterMotion motion;
    integrate_each_cluster(view(), settled, rigid, redone, motion);
    count_settled(settled, rigid, redone);
    // Did any particle leave the region the candidate list covers? The cluster members were checked
    // as they were integrated (ClusterMotion::note); now the free particles.
    if (motion.left.load() ||
        free_particle_leaves(clusters_, particles_, box_, candidates_, displacement, *pool_)) {
      rebuild_candidates(2.0 * candidates_.skin());
      continue;
    }
    if (!find_conflicts(candidates_, particles_, box_, clusters_, cluster_results_, motion, displacement,
                        parameters_.time_steps.substeps(), *pool_, merges))
      break;
    ++last_step_.redo_passes;
  }
}

void System::forget_stale_histories(std::vector<char>& near) {
  for (std::size_t p = 0; p < candidates_.size(); ++p) {
    if (near[p] == near_class::stale) {
      histories_.erase(candidates_[p].i, candidates_[p].j);
      candidates_.set_history(p, nullptr);
      near[p] = near_class::far;
    }
  }
}

void System::integrate_each_cluster(const StepView& view, const std::vector<char>& settled, std::vector<char>& rigid,
                                    std::vector<char>& redone, ClusterMotion& motion) {
  // Clusters above this size use the thread pool inside their own loops; smaller clusters run
  // concurrently, one per thread.
  constexpr std::size_t kLargeCluster = 512;
  const int substeps = parameters_.time_steps.substeps();
  const int bonded_substeps = parameters_.time_steps.bonded_substeps();
  const bool use_bonded_step = bonded_substeps < substeps;
  const bool use_rigid = parameters_.rigid_load_fraction > 0.0;
  const std::size_t count = clusters_.count();
  motion.reset(size());
  redone.assign(count, 0);
  rigid.assign(count, 0);
  cluster_results_.resize(count);  // slots keep their capacity; the integrators rewrite every field
  auto integrate = [&](std::size_t c, ThreadPool* pool) {
    const auto& members = clusters_.members(c);
    const auto& pairs = clusters_.pairs(c);
    ClusterResult& result = cluster_results_[c];
    if (settled[c] && use_rigid && integrate_rigid_cluster(view, members, pairs, result)) {
      rigid[c] = 1;
    } else if (!(settled[c] && use_bonded_step &&
                 integrate_cluster(view, members, pairs, result, pool, bonded_substeps))) {
      redone[c] = settled[c] && use_bonded_step;
      integrate_cluster(view, members, pairs, result, pool, substeps);
    }
    motion.note(result, particles_, box_, candidates_);
  };
  std::vector<std::size_t> small;
  for (std::size_t c = 0; c < count; ++c) {
    if (clusters_.members(c).size() >= kLargeCluster) {
      integrate(c, pool_.get());
    } else {
      small.push_back(c);
    }
  }
  // Clusters of one to hundreds of members: handed out in small chunks as threads become free.
  pool_->parallel_for_dynamic(small.size(), [&](std::size_t begin, std::size_t end) {
    for (std::size_t q = begin; q < end; ++q) {
      if (q + 1 < end) prefetch_cluster(view, clusters_.members(small[q + 1]), clusters_.pairs(small[q + 1]));
      integrate(small[q], nullptr);
    }
  }, 32);
}

void System::count_settled(const std::vector<char>& settled, const std::vector<char>& rigid,
                           const std::vector<char>& redone) {
  const bool use_bonded_step = parameters_.time_steps.bonded_substeps() < parameters_.time_steps.substeps();
  last_step_.clusters = clusters_.count();
  last_step_.settled_clusters = 0;
  last_step_.settled_redone = 0;
  last_step_.settled_particles = 0;
  last_step_.rigid_clusters = 0;
  last_step_.rigid_particles = 0;
  for (std::size_t c = 0; c < clusters_.count(); ++c) {
    // Settled: moved rigidly or with dt_B (a settled cluster whose rigid step was refused and that
    // has no dt_B went with dt_C).
    const bool coarse = rigid[c] || (settled[c] && use_bonded_step && !redone[c]);
    const std::size_t members = clusters_.members(c).size();
    last_step_.settled_clusters += coarse;
    last_step_.settled_particles += coarse ? members : 0;
    last_step_.settled_redone += redone[c];
    last_step_.rigid_clusters += rigid[c];
    last_step_.rigid_particles += rigid[c] ? members : 0;
  }
}

void System::commit_clusters() {
  // Members and existing histories in parallel (every particle and pair belongs to one cluster).
  pool_->parallel_for(cluster_results_.size(), [&](std::size_t begin, std::size_t end) {
    for (std::size_t c = begin; c < end; ++c) {
      const ClusterResult& r = cluster_results_[c];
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
        ContactHistory* existing = candidates_.history(r.pairs[p]);
        if (existing != nullptr && r.has_history[p]) *existing = r.history[p];
      }
    }
  }, 16);
}

std::vector<RawContactEvent> System::commit_histories() {
  std::vector<RawContactEvent> raw;
  for (const ClusterResult& r : cluster_results_) {
    last_step_.cluster_particles += r.members.size();
    for (std::size_t p = 0; p < r.pairs.size(); ++p) {
      const Candidate& c = candidates_[r.pairs[p]];
      if (!r.rigid && r.has_history[p] && r.history[p].in_contact) {
        double fraction = r.history[p].overlap / std::min(particles_.radius[c.i], particles_.radius[c.j]);
        if (std::isnan(fraction)) fraction = std::numeric_limits<double>::infinity();
        if (fraction > last_step_.largest_overlap_fraction) {
          last_step_.largest_overlap_fraction = fraction;
          last_step_.largest_overlap_i = c.i;
          last_step_.largest_overlap_j = c.j;
        }
      }
      const bool existing = candidates_.history(r.pairs[p]) != nullptr;
      if (existing == static_cast<bool>(r.has_history[p])) continue;
      if (r.has_history[p]) {
        candidates_.set_history(r.pairs[p], &histories_.assign(c.i, c.j, r.history[p]));
      } else {
        histories_.erase(c.i, c.j);
        candidates_.set_history(r.pairs[p], nullptr);
      }
    }
    raw.insert(raw.end(), r.events.begin(), r.events.end());
  }
  return raw;
}

void System::record_events(std::vector<RawContactEvent>& raw) {
  std::stable_sort(raw.begin(), raw.end(), [](const RawContactEvent& a, const RawContactEvent& b) {
    if (a.time != b.time) return a.time < b.time;
    return a.kind < b.kind;  // collisions of a sub-step before its breaks, as integrate_cluster saw them
  });
  if (raw_event_sink_ != nullptr) {
    raw_event_sink_->insert(raw_event_sink_->end(), raw.begin(), raw.end());
    return;
  }
  std::vector<std::size_t> new_collisions, new_breakages;
  for (const auto& e : raw) events_.record(e, &new_collisions, &new_breakages);
  for (std::size_t k : new_collisions) fill_q(events_.collisions()[k]);
  for (std::size_t k : new_breakages) fill_q(events_.breakages()[k]);
  events_.decide(time_);
}

void System::check_bonded_time_step() const {
  const double dt = parameters_.time_steps.bonded;
  if (size() == 0 || dt == 0.0) return;
  const auto k = static_cast<std::size_t>(std::min_element(particles_.mass.begin(), particles_.mass.end()) -
                                          particles_.mass.begin());
  const double r = particles_.radius[k], m = particles_.mass[k], inertia = particles_.inertia[k];
  pair_.check_bonded_time_step(dt, r, r, m, m, inertia, inertia);
}

void System::advance_to(double end_time) {
  const double dt = parameters_.time_steps.particle;
  while (time_ < end_time - 0.5 * dt) advance();
}

double q_at(const FluidField* field, const Vec3& point) {
  if (field == nullptr || !field->provides_gradient()) return std::numeric_limits<double>::quiet_NaN();
  return q_criterion(field->sample(point).velocity_gradient);
}

void System::fill_q(CollisionEvent& e) const { e.q = q_at(field_.get(), e.contact_point); }

void System::fill_q(BreakageEvent& e) const { e.q = q_at(field_.get(), e.contact_point); }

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

std::size_t System::contact_count() const { return histories_.contact_count(); }

std::vector<NeighborPair> System::bonds() const { return histories_.bonds(); }

const ContactHistory* System::history(std::size_t i, std::size_t j) const {
  if (i > j) std::swap(i, j);
  return histories_.find(i, j);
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
  s.contacts = histories_.records();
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
  candidates_.invalidate();  // pointed into the old histories; rebuilt at the next step
  histories_.restore(s.contacts);
  events_.restore(s.events);
  fluid_forces_stale_ = s.fluid_forces_stale;
  anchors_valid_ = false;
  contact_forces_valid_ = s.contact_forces_valid;
  agglomerates_valid_ = false;
}

}  // namespace agglo::dem
