#include "flow/navier_stokes.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace agglo::flow {

namespace {
void check_parameters(const SolverParameters& p) {
  if (!(std::isfinite(p.viscosity) && p.viscosity >= 0.0)) {
    std::ostringstream m;
    m << "viscosity = " << p.viscosity << " is not allowed: a finite number >= 0";
    throw std::invalid_argument(m.str());
  }
  if (!(std::isfinite(p.dt) && p.dt > 0.0)) {
    std::ostringstream m;
    m << "dt = " << p.dt << " is not allowed: a finite number > 0";
    throw std::invalid_argument(m.str());
  }
}

SpectralVector make_spectral_vector(const SpectralGrid& g) {
  return {g.make_spectral(), g.make_spectral(), g.make_spectral()};
}
RealVector make_real_vector(const SpectralGrid& g) { return {g.make_real(), g.make_real(), g.make_real()}; }

constexpr Complex kI(0.0, 1.0);

}  // namespace

NavierStokesSolver::NavierStokesSolver(const GridOptions& grid, const SolverParameters& parameters,
                                       const ForcingParameters& forcing)
    : grid_(grid), parameters_(parameters), forcing_(forcing) {
  check_parameters(parameters_);
  validate(forcing_);
  velocity_hat_ = make_spectral_vector(grid_);
  nonlinear_hat_ = make_spectral_vector(grid_);
  for (auto& s : scratch_) s = grid_.make_spectral();
  u_ = make_real_vector(grid_);
  omega_ = make_real_vector(grid_);
  nonlinear_ = make_real_vector(grid_);

  const int n = grid_.n();
  wavenumber_xy_.resize(n);
  keep_xy_.resize(n);
  keep_z_.resize(grid_.half());
  for (int i = 0; i < n; ++i) {
    const int k = grid_.wavenumber(i);
    wavenumber_xy_[i] = k;
    keep_xy_[i] = 3 * std::abs(k) < n && 2 * i != n;
  }
  for (int kz = 0; kz < grid_.half(); ++kz) keep_z_[kz] = 3 * kz < n;
  compute_exponentials();
  compute_forced_modes();
}

std::unique_ptr<NavierStokesSolver> NavierStokesSolver::from_state(const FlowState& state, GridOptions grid) {
  grid.n = state.n;
  grid.dealiasing = state.dealiasing;
  if (!state.fftw_wisdom.empty() && grid.wisdom.empty()) grid.wisdom = state.fftw_wisdom;
  auto solver = std::make_unique<NavierStokesSolver>(grid, state.parameters, state.forcing);
  solver->restore(state);
  return solver;
}

void NavierStokesSolver::compute_exponentials() {
  const int n = grid_.n();
  decay_xy_.resize(n);
  decay_z_.resize(grid_.half());
  const double a = parameters_.viscosity * parameters_.dt;
  for (int i = 0; i < n; ++i) {
    const double k = wavenumber_xy_[i];
    decay_xy_[i] = std::exp(-a * k * k);
  }
  for (int kz = 0; kz < grid_.half(); ++kz) decay_z_[kz] = std::exp(-a * kz * kz);
}

void NavierStokesSolver::compute_forced_modes() {
  forced_modes_.clear();
  forced_weights_.clear();
  if (forcing_.scheme == ForcingScheme::none) return;
  const double kf2 = forcing_.band_wavenumber * forcing_.band_wavenumber;
  const int n = grid_.n();
  const int kmax = static_cast<int>(std::ceil(forcing_.band_wavenumber));
  grid_.for_each_row([&](int i, int j, std::size_t row) {
    const int kx = grid_.wavenumber(i);
    const int ky = grid_.wavenumber(j);
    if (std::abs(kx) > kmax || std::abs(ky) > kmax) return;
    for (int kz = 0; kz <= std::min(kmax, grid_.half() - 1); ++kz) {
      const int k2 = kx * kx + ky * ky + kz * kz;
      if (k2 == 0 || k2 > kf2 + 1e-12) continue;
      if (!grid_.retained(kx, ky, kz)) continue;
      forced_modes_.push_back(row + kz);
      forced_weights_.push_back(grid_.hermitian_weight(kz));
    }
  });
  if (grid_.layout().sum(static_cast<double>(forced_modes_.size())) == 0.0) {
    std::ostringstream m;
    m << "forcing band wavenumber k_f = " << forcing_.band_wavenumber << " is not allowed: no resolved mode has "
      << "0 < |k| <= k_f on the " << n << "^3 grid";
    throw std::invalid_argument(m.str());
  }
}

void NavierStokesSolver::set_forcing(const ForcingParameters& forcing) {
  validate(forcing);
  forcing_ = forcing;
  compute_forced_modes();
}

void NavierStokesSolver::set_time_step(double dt) {
  SolverParameters p = parameters_;
  p.dt = dt;
  check_parameters(p);
  if (dt == parameters_.dt) return;
  time_origin_ = time();
  step_origin_ = step_;
  parameters_.dt = dt;
  compute_exponentials();
  has_history_ = false;
}

void NavierStokesSolver::set_time(double t) {
  time_origin_ = t;
  step_origin_ = step_;
}

void NavierStokesSolver::clean(SpectralVector& v) const {
  const int n = grid_.n();
  const int h = grid_.half();
  grid_.for_each_row([&](int i, int j, std::size_t row) {
    const double kx = wavenumber_xy_[i];
    const double ky = wavenumber_xy_[j];
    {
      for (int kz = 0; kz < h; ++kz) {
        const std::size_t idx = row + kz;
        const double k2 = kx * kx + ky * ky + double(kz) * kz;
        const bool keep = k2 > 0.0 && 2 * i != n && 2 * j != n && 2 * kz != n &&
                          grid_.retained(static_cast<int>(kx), static_cast<int>(ky), kz);
        if (!keep) {
          v[0][idx] = v[1][idx] = v[2][idx] = Complex(0.0, 0.0);
          continue;
        }
        const Complex kdotv = kx * v[0][idx] + ky * v[1][idx] + double(kz) * v[2][idx];
        const Complex s = kdotv / k2;
        v[0][idx] -= kx * s;
        v[1][idx] -= ky * s;
        v[2][idx] -= double(kz) * s;
      }
    }
  });
  make_kz0_plane_hermitian(v);
}

// The kz = 0 plane must be Hermitian (û(−k) = conj û(k)) for the field to be real; average the
// pairs so that a field given with an inconsistent plane becomes the nearest real one. Each pair is
// averaged once, and 0.5·(a + conj b) is exactly conj of 0.5·(b + conj a), so the result does not
// depend on which member of a pair is visited first. On several ranks (i, j) and (−i, −j) lie on
// different y slabs: the plane (N² modes, small) is gathered, averaged on every rank alike, and
// each rank keeps its part.
void NavierStokesSolver::make_kz0_plane_hermitian(SpectralVector& v) const {
  const int n = grid_.n();
  const SlabDecomposition& layout = grid_.layout();
  if (!layout.distributed()) {
    for (int i = 0; i < n; ++i) {
      const int im = (n - i) % n;
      for (int j = 0; j < n; ++j) {
        const int jm = (n - j) % n;
        const std::size_t a = grid_.spectral_index(i, j, 0);
        const std::size_t b = grid_.spectral_index(im, jm, 0);
        if (b < a) continue;
        for (int c = 0; c < 3; ++c) {
          const Complex mean = 0.5 * (v[c][a] + std::conj(v[c][b]));
          v[c][a] = mean;
          v[c][b] = std::conj(mean);
        }
      }
    }
    return;
  }
  // The plane in the serial order (i, j), 3 complex components per mode.
  std::vector<double> part;
  part.reserve(static_cast<std::size_t>(layout.y_count()) * n * 6);
  grid_.for_each_row([&](int, int, std::size_t row) {
    for (int c = 0; c < 3; ++c) {
      part.push_back(v[c][row].real());
      part.push_back(v[c][row].imag());
    }
  });
  const std::vector<double> parts = layout.all_gather(part);  // rank r: rows (j = r·n_y + jl, i)
  std::vector<Complex> plane(static_cast<std::size_t>(n) * n * 3);
  std::size_t at = 0;
  for (int r = 0; r < layout.ranks(); ++r)
    for (int jl = 0; jl < layout.y_count(); ++jl)
      for (int i = 0; i < n; ++i) {
        const int j = r * layout.y_count() + jl;
        for (int c = 0; c < 3; ++c, at += 2)
          plane[(static_cast<std::size_t>(i) * n + j) * 3 + c] = Complex(parts[at], parts[at + 1]);
      }
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      const std::size_t a = static_cast<std::size_t>(i) * n + j;
      const std::size_t b = static_cast<std::size_t>((n - i) % n) * n + (n - j) % n;
      if (b < a) continue;
      for (int c = 0; c < 3; ++c) {
        const Complex mean = 0.5 * (plane[3 * a + c] + std::conj(plane[3 * b + c]));
        plane[3 * a + c] = mean;
        plane[3 * b + c] = std::conj(mean);
      }
    }
  grid_.for_each_row([&](int i, int j, std::size_t row) {
    for (int c = 0; c < 3; ++c) v[c][row] = plane[(static_cast<std::size_t>(i) * n + j) * 3 + c];
  });
}

void NavierStokesSolver::set_velocity_hat(SpectralVector velocity_hat) {
  for (const auto& c : velocity_hat)
    if (c.size() != grid_.spectral_size())
      throw std::invalid_argument("velocity_hat has the wrong size for the " + std::to_string(n()) + "^3 grid");
  clean(velocity_hat);
  velocity_hat_ = std::move(velocity_hat);
  has_history_ = false;
  physical_current_ = false;
  gradient_current_ = false;
}

void NavierStokesSolver::set_velocity(const RealVector& velocity) {
  SpectralVector v = make_spectral_vector(grid_);
  RealArray copy = grid_.make_real();
  for (int c = 0; c < 3; ++c) {
    if (velocity[c].size() != grid_.real_size())
      throw std::invalid_argument("velocity field has the wrong size for the " + std::to_string(n()) + "^3 grid");
    std::copy(velocity[c].begin(), velocity[c].end(), copy.begin());
    grid_.forward(copy, v[c]);
    const double s = grid_.normalisation();
    for (auto& x : v[c]) x *= s;
  }
  set_velocity_hat(std::move(v));
}

FlowState NavierStokesSolver::state() const {
  FlowState s;
  s.n = n();
  s.dealiasing = grid_.dealiasing();
  s.parameters = parameters_;
  s.forcing = forcing_;
  s.step = step_;
  s.step_origin = step_origin_;
  s.time_origin = time_origin_;
  s.has_history = has_history_;
  s.forcing_work = forcing_work_;
  s.body_force_work = body_force_work_;
  s.previous_forcing_power = previous_forcing_power_;
  s.previous_body_force_power = previous_body_force_power_;
  s.velocity_hat = velocity_hat_;
  if (has_history_) s.history = history_;
  s.seed = seed;
  s.initial_condition = initial_condition;
  s.fftw_wisdom = SpectralGrid::wisdom_text();
  if (grid_.layout().distributed()) {
    s.slab = grid_.layout();
    grid_.layout().broadcast(s.fftw_wisdom);  // rank 0's, which holds the gathered wisdom of the ranks
  }
  return s;
}

void NavierStokesSolver::restore(const FlowState& s) {
  if (s.n != n() || s.dealiasing != grid_.dealiasing())
    throw std::invalid_argument("restore: the state is for a " + std::to_string(s.n) + "^3 " + to_string(s.dealiasing) +
                                " grid, the solver has " + std::to_string(n()) + "^3 " + to_string(grid_.dealiasing()));
  const bool slab = s.slab && s.slab->distributed();
  if (slab && (s.slab->ranks() != grid_.layout().ranks() || s.slab->rank() != grid_.layout().rank()))
    throw std::invalid_argument("restore: the state is a slab of " + std::to_string(s.slab->ranks()) +
                                " ranks, the solver runs on " + std::to_string(grid_.layout().ranks()));
  const std::size_t whole = slab ? grid_.spectral_size() : static_cast<std::size_t>(n()) * n() * grid_.half();
  for (const auto& c : s.velocity_hat)
    if (c.size() != whole) throw std::invalid_argument("restore: velocity_hat has the wrong size");
  if (s.has_history)
    for (const auto& c : s.history)
      if (c.size() != whole) throw std::invalid_argument("restore: AB2 history has the wrong size");
  check_parameters(s.parameters);
  validate(s.forcing);
  parameters_ = s.parameters;
  forcing_ = s.forcing;
  compute_exponentials();
  compute_forced_modes();
  step_ = s.step;
  step_origin_ = s.step_origin;
  time_origin_ = s.time_origin;
  forcing_work_ = s.forcing_work;
  body_force_work_ = s.body_force_work;
  previous_forcing_power_ = s.previous_forcing_power;
  previous_body_force_power_ = s.previous_body_force_power;
  // Bit-exact: no cleaning of a state the solver wrote itself.
  if (!grid_.layout().distributed() || slab) {
    velocity_hat_ = s.velocity_hat;
    has_history_ = s.has_history;
    if (has_history_) history_ = s.history;
  } else {
    has_history_ = s.has_history;
    if (has_history_ && history_[0].size() != grid_.spectral_size()) history_ = make_spectral_vector(grid_);
    for (int c = 0; c < 3; ++c) {
      grid_.layout().take_spectral(reinterpret_cast<const double*>(s.velocity_hat[c].data()),
                                   reinterpret_cast<double*>(velocity_hat_[c].data()), 2);
      if (has_history_)
        grid_.layout().take_spectral(reinterpret_cast<const double*>(s.history[c].data()),
                                     reinterpret_cast<double*>(history_[c].data()), 2);
    }
  }
  seed = s.seed;
  initial_condition = s.initial_condition;
  physical_current_ = false;
  gradient_current_ = false;
}

void NavierStokesSolver::synthesize(const SpectralVector& v, double& energy, double& dissipation) {
  const int h = grid_.half();
  double e = 0.0;
  double d = 0.0;
  grid_.for_each_row([&](int i, int j, std::size_t row) {
    const double kx = wavenumber_xy_[i];
    {
      const double ky = wavenumber_xy_[j];
      double e_row = 0.0;
      double d_row = 0.0;
      for (int kz = 0; kz < h; ++kz) {
        const std::size_t idx = row + kz;
        const double kzd = kz;
        const Complex a = v[0][idx];
        const Complex b = v[1][idx];
        const Complex c = v[2][idx];
        scratch_[0][idx] = a;
        scratch_[1][idx] = b;
        scratch_[2][idx] = c;
        // ω̂ = i k × û
        scratch_[3][idx] = kI * (ky * c - kzd * b);
        scratch_[4][idx] = kI * (kzd * a - kx * c);
        scratch_[5][idx] = kI * (kx * b - ky * a);
        const double w = grid_.hermitian_weight(kz);
        const double m2 = std::norm(a) + std::norm(b) + std::norm(c);
        e_row += w * m2;
        d_row += w * m2 * (kx * kx + ky * ky + kzd * kzd);
      }
      e += e_row;
      d += d_row;
    }
  });
  energy = 0.5 * grid_.layout().sum(e);
  dissipation = parameters_.viscosity * grid_.layout().sum(d);
  for (int c = 0; c < 3; ++c) {
    grid_.inverse(scratch_[c], u_[c]);
    grid_.inverse(scratch_[3 + c], omega_[c]);
  }
}

void NavierStokesSolver::update_physical_fields() {
  if (physical_current_) return;
  synthesize(velocity_hat_, current_energy_, current_dissipation_);
  physical_current_ = true;
}

const RealArray& NavierStokesSolver::velocity(int c) const {
  if (!physical_current_) throw std::logic_error("velocity(): call update_physical_fields() first");
  return u_.at(c);
}

const RealArray& NavierStokesSolver::vorticity(int c) const {
  if (!physical_current_) throw std::logic_error("vorticity(): call update_physical_fields() first");
  return omega_.at(c);
}

void NavierStokesSolver::update_velocity_gradient() {
  if (gradient_current_) return;
  for (auto& g : gradient_)
    if (g.size() != grid_.real_size()) g = grid_.make_real();
  const int h = grid_.half();
  SpectralArray& work = scratch_[0];
  for (int a = 0; a < 3; ++a) {
    for (int b = 0; b < 3; ++b) {
      grid_.for_each_row([&](int i, int j, std::size_t row) {
        const double kb_xy = b == 0 ? wavenumber_xy_[i] : wavenumber_xy_[j];
        for (int kz = 0; kz < h; ++kz) {
          const double kb = b == 2 ? double(kz) : kb_xy;
          work[row + kz] = kI * kb * velocity_hat_[a][row + kz];
        }
      });
      grid_.inverse(work, gradient_[3 * a + b]);
    }
  }
  gradient_current_ = true;
  // scratch_[0] held û_x for the next step's synthesis; it is rebuilt there, but the physical
  // fields themselves are untouched.
}

const RealArray& NavierStokesSolver::velocity_gradient(int a, int b) const {
  if (!gradient_current_) throw std::logic_error("velocity_gradient(): call update_velocity_gradient() first");
  if (a < 0 || a > 2 || b < 0 || b > 2) throw std::out_of_range("velocity_gradient index");
  return gradient_[3 * a + b];
}

void NavierStokesSolver::sample(const std::vector<Eigen::Vector3d>& positions, std::vector<FlowSample>& out,
                                bool with_gradient, int points) {
  if (grid_.layout().distributed())
    throw std::logic_error("sample(): interpolation across slab boundaries is not supported on several MPI ranks");
  update_physical_fields();
  if (with_gradient) update_velocity_gradient();
  const PeriodicInterpolator interpolator(n(), SpectralGrid::length(), points);
  std::array<const double*, 15> fields{};
  for (int c = 0; c < 3; ++c) {
    fields[c] = u_[c].data();
    fields[3 + c] = omega_[c].data();
  }
  const int count = with_gradient ? 15 : 6;
  if (with_gradient)
    for (int k = 0; k < 9; ++k) fields[6 + k] = gradient_[k].data();
  out.resize(positions.size());
  std::array<double, 15> values{};
  for (std::size_t p = 0; p < positions.size(); ++p) {
    const auto st = interpolator.stencil(positions[p]);
    interpolator.apply(st, fields.data(), count, values.data());
    FlowSample& s = out[p];
    s.velocity = Eigen::Vector3d(values[0], values[1], values[2]);
    s.vorticity = Eigen::Vector3d(values[3], values[4], values[5]);
    s.has_gradient = with_gradient;
    if (with_gradient)
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) s.velocity_gradient(a, b) = values[6 + 3 * a + b];
    else
      s.velocity_gradient.setZero();
  }
}

RealArray& NavierStokesSolver::body_force(int c) {
  if (c < 0 || c > 2) throw std::out_of_range("body_force component");
  if (body_force_[0].size() != grid_.real_size()) body_force_ = make_real_vector(grid_);
  body_force_enabled_ = true;
  return body_force_[c];
}

void NavierStokesSolver::clear_body_force() {
  for (auto& f : body_force_) std::fill(f.begin(), f.end(), 0.0);
  body_force_enabled_ = false;
}

double NavierStokesSolver::nonlinear_term() {
  const int n = grid_.n();
  const double* ux = u_[0].data();
  const double* uy = u_[1].data();
  const double* uz = u_[2].data();
  const double* wx = omega_[0].data();
  const double* wy = omega_[1].data();
  const double* wz = omega_[2].data();
  double* nx = nonlinear_[0].data();
  double* ny = nonlinear_[1].data();
  double* nz = nonlinear_[2].data();
  double body_power = 0.0;
  if (body_force_enabled_) {
    const double* fx = body_force_[0].data();
    const double* fy = body_force_[1].data();
    const double* fz = body_force_[2].data();
    grid_.for_each_real_row([&](std::size_t offset) {
      for (std::size_t p = offset; p < offset + n; ++p) {
        nx[p] = uy[p] * wz[p] - uz[p] * wy[p] + fx[p];
        ny[p] = uz[p] * wx[p] - ux[p] * wz[p] + fy[p];
        nz[p] = ux[p] * wy[p] - uy[p] * wx[p] + fz[p];
        body_power += ux[p] * fx[p] + uy[p] * fy[p] + uz[p] * fz[p];
      }
    });
    body_power = grid_.layout().sum(body_power) / grid_.points();
  } else {
    grid_.for_each_real_row([&](std::size_t offset) {
      for (std::size_t p = offset; p < offset + n; ++p) {
        nx[p] = uy[p] * wz[p] - uz[p] * wy[p];
        ny[p] = uz[p] * wx[p] - ux[p] * wz[p];
        nz[p] = ux[p] * wy[p] - uy[p] * wx[p];
      }
    });
  }
  for (int c = 0; c < 3; ++c) grid_.forward(nonlinear_[c], nonlinear_hat_[c]);
  return body_power;
}

double NavierStokesSolver::band_energy(const SpectralVector& v) const {
  double e = 0.0;
  for (std::size_t m = 0; m < forced_modes_.size(); ++m) {
    const std::size_t idx = forced_modes_[m];
    e += forced_weights_[m] * (std::norm(v[0][idx]) + std::norm(v[1][idx]) + std::norm(v[2][idx]));
  }
  return 0.5 * grid_.layout().sum(e);
}

double NavierStokesSolver::forcing_coefficient(const SpectralVector& v, double energy, double dissipation,
                                               double body_power, double& power) const {
  power = 0.0;
  if (forcing_.scheme == ForcingScheme::none) return 0.0;
  const double ef = band_energy(v);
  const double p = forcing_power(forcing_, energy, dissipation, body_power);
  const double alpha = band_forcing_coefficient(p, ef);
  power = ef > 0.0 ? p : 0.0;
  return alpha;
}

// G = P·(N̂·s) on retained modes (s the FFT normalisation), plus α û on the forced band (added to
// N̂ beforehand). The functor receives (index, E = decay factor, G components) per retained mode;
// `zero(index)` is called for k = 0 only. Truncated modes are skipped: û, G^{n−1} and the RK2 stage
// are zero there by construction (every state is truncated on entry), so only the ≈ 30 % of the
// stored modes that the 2/3 rule keeps are read and written — this sweep is memory-bound.
namespace {
template <class ModeUpdate>
void for_each_rhs(const SpectralGrid& g, const std::vector<double>& kxy, const std::vector<std::uint8_t>& keep_xy,
                  const std::vector<std::uint8_t>& keep_z, const std::vector<double>& dxy,
                  const std::vector<double>& dz, SpectralVector& nl, ModeUpdate&& update) {
  const int n = g.n();
  const double s = g.normalisation();
  const bool cubic = g.dealiasing() == Dealiasing::cubic;
  const double n2 = static_cast<double>(n) * n;
  int kz_end = 0;  // keep_z is a prefix: kz < N/3
  while (kz_end < g.half() && keep_z[kz_end]) ++kz_end;
  g.for_each_row([&](int i, int j, std::size_t row) {
    if (!keep_xy[i] || !keep_xy[j]) return;
    const double kx = kxy[i];
    {
      const double ky = kxy[j];
      const double exy = dxy[i] * dxy[j];
      for (int kz = 0; kz < kz_end; ++kz) {
        const std::size_t idx = row + kz;
        const double kzd = kz;
        const double k2 = kx * kx + ky * ky + kzd * kzd;
        if (!cubic && !(9.0 * k2 < n2)) continue;
        if (k2 == 0.0) {
          update.zero(idx);
          continue;
        }
        const Complex ax = nl[0][idx] * s;
        const Complex ay = nl[1][idx] * s;
        const Complex az = nl[2][idx] * s;
        const Complex q = (kx * ax + ky * ay + kzd * az) / k2;
        update(idx, exy * dz[kz], ax - kx * q, ay - ky * q, az - kzd * q);
      }
    }
  });
}
}  // namespace

void NavierStokesSolver::step() {
  if (has_history_)
    step_ab2();
  else
    step_rk2_start();
  ++step_;
  physical_current_ = false;
  gradient_current_ = false;
}

void NavierStokesSolver::step_ab2() {
  update_physical_fields();
  const double body_power = nonlinear_term();
  double power = 0.0;
  const double alpha = forcing_coefficient(velocity_hat_, current_energy_, current_dissipation_, body_power, power);
  // Add the band forcing to the projected nonlinear term: G = P·N̂ + α û (band). Done by adding
  // α û/s to N̂ on the few band modes before the sweep (û is solenoidal, so P leaves it alone).
  if (alpha != 0.0) {
    const double inv_s = 1.0 / grid_.normalisation();
    for (std::size_t idx : forced_modes_)
      for (int c = 0; c < 3; ++c) nonlinear_hat_[c][idx] += alpha * inv_s * velocity_hat_[c][idx];
  }
  const double dt = parameters_.dt;
  struct Ab2 {
    SpectralVector& u;
    SpectralVector& g;
    double dt;
    void zero(std::size_t idx) {
      for (int c = 0; c < 3; ++c) u[c][idx] = g[c][idx] = Complex(0.0, 0.0);
    }
    void operator()(std::size_t idx, double e, Complex gx, Complex gy, Complex gz) {
      const double a = 1.5 * dt;
      const double b = 0.5 * dt * e;
      u[0][idx] = e * (u[0][idx] + a * gx - b * g[0][idx]);
      u[1][idx] = e * (u[1][idx] + a * gy - b * g[1][idx]);
      u[2][idx] = e * (u[2][idx] + a * gz - b * g[2][idx]);
      g[0][idx] = gx;
      g[1][idx] = gy;
      g[2][idx] = gz;
    }
  } update{velocity_hat_, history_, dt};
  for_each_rhs(grid_, wavenumber_xy_, keep_xy_, keep_z_, decay_xy_, decay_z_, nonlinear_hat_, update);
  forcing_work_ += dt * (1.5 * power - 0.5 * previous_forcing_power_);
  body_force_work_ += dt * (1.5 * body_power - 0.5 * previous_body_force_power_);
  previous_forcing_power_ = power;
  previous_body_force_power_ = body_power;
}

void NavierStokesSolver::step_rk2_start() {
  const double dt = parameters_.dt;
  // Stage 1: G⁰ at û^n; û* = E(û^n + Δt G⁰) into `stage`; history_ ← G⁰.
  update_physical_fields();
  const double body_power0 = nonlinear_term();
  double power0 = 0.0;
  const double alpha0 = forcing_coefficient(velocity_hat_, current_energy_, current_dissipation_, body_power0, power0);
  const double inv_s = 1.0 / grid_.normalisation();
  if (alpha0 != 0.0)
    for (std::size_t idx : forced_modes_)
      for (int c = 0; c < 3; ++c) nonlinear_hat_[c][idx] += alpha0 * inv_s * velocity_hat_[c][idx];
  if (history_[0].size() != grid_.spectral_size()) history_ = make_spectral_vector(grid_);
  SpectralVector stage = make_spectral_vector(grid_);
  struct Stage1 {
    const SpectralVector& u;
    SpectralVector& g;
    SpectralVector& star;
    double dt;
    void zero(std::size_t idx) {
      for (int c = 0; c < 3; ++c) g[c][idx] = star[c][idx] = Complex(0.0, 0.0);
    }
    void operator()(std::size_t idx, double e, Complex gx, Complex gy, Complex gz) {
      g[0][idx] = gx;
      g[1][idx] = gy;
      g[2][idx] = gz;
      star[0][idx] = e * (u[0][idx] + dt * gx);
      star[1][idx] = e * (u[1][idx] + dt * gy);
      star[2][idx] = e * (u[2][idx] + dt * gz);
    }
  } first{velocity_hat_, history_, stage, dt};
  for_each_rhs(grid_, wavenumber_xy_, keep_xy_, keep_z_, decay_xy_, decay_z_, nonlinear_hat_, first);

  // Stage 2: G¹ at û*; û^{n+1} = E û^n + Δt/2 (E G⁰ + G¹).
  double energy1 = 0.0;
  double dissipation1 = 0.0;
  synthesize(stage, energy1, dissipation1);
  const double body_power1 = nonlinear_term();
  double power1 = 0.0;
  const double alpha1 = forcing_coefficient(stage, energy1, dissipation1, body_power1, power1);
  if (alpha1 != 0.0)
    for (std::size_t idx : forced_modes_)
      for (int c = 0; c < 3; ++c) nonlinear_hat_[c][idx] += alpha1 * inv_s * stage[c][idx];
  struct Stage2 {
    SpectralVector& u;
    const SpectralVector& g0;
    double dt;
    void zero(std::size_t idx) {
      for (int c = 0; c < 3; ++c) u[c][idx] = Complex(0.0, 0.0);
    }
    void operator()(std::size_t idx, double e, Complex gx, Complex gy, Complex gz) {
      const double h = 0.5 * dt;
      u[0][idx] = e * (u[0][idx] + h * g0[0][idx]) + h * gx;
      u[1][idx] = e * (u[1][idx] + h * g0[1][idx]) + h * gy;
      u[2][idx] = e * (u[2][idx] + h * g0[2][idx]) + h * gz;
    }
  } second{velocity_hat_, history_, dt};
  for_each_rhs(grid_, wavenumber_xy_, keep_xy_, keep_z_, decay_xy_, decay_z_, nonlinear_hat_, second);
  has_history_ = true;
  forcing_work_ += 0.5 * dt * (power0 + power1);
  body_force_work_ += 0.5 * dt * (body_power0 + body_power1);
  previous_forcing_power_ = power0;
  previous_body_force_power_ = body_power0;
}

double NavierStokesSolver::energy() const {
  double e = 0.0;
  const int h = grid_.half();
  grid_.for_each_row([&](int, int, std::size_t row) {
    for (int kz = 0; kz < h; ++kz) {
      const std::size_t idx = row + kz;
      e += grid_.hermitian_weight(kz) *
           (std::norm(velocity_hat_[0][idx]) + std::norm(velocity_hat_[1][idx]) + std::norm(velocity_hat_[2][idx]));
    }
  });
  return 0.5 * grid_.layout().sum(e);
}

double NavierStokesSolver::dissipation() const {
  double d = 0.0;
  const int h = grid_.half();
  grid_.for_each_row([&](int i, int j, std::size_t row) {
    for (int kz = 0; kz < h; ++kz) {
      const std::size_t idx = row + kz;
      const double k2 = wavenumber_xy_[i] * wavenumber_xy_[i] + wavenumber_xy_[j] * wavenumber_xy_[j] + double(kz) * kz;
      d += grid_.hermitian_weight(kz) * k2 *
           (std::norm(velocity_hat_[0][idx]) + std::norm(velocity_hat_[1][idx]) + std::norm(velocity_hat_[2][idx]));
    }
  });
  return parameters_.viscosity * grid_.layout().sum(d);
}

double NavierStokesSolver::max_divergence() const {
  double div = 0.0;
  double scale = 0.0;
  const int h = grid_.half();
  grid_.for_each_row([&](int i, int j, std::size_t row) {
    for (int kz = 0; kz < h; ++kz) {
      {
        const std::size_t idx = row + kz;
        const double kx = wavenumber_xy_[i];
        const double ky = wavenumber_xy_[j];
        const double kzd = kz;
        const Complex d = kx * velocity_hat_[0][idx] + ky * velocity_hat_[1][idx] + kzd * velocity_hat_[2][idx];
        const double k = std::sqrt(kx * kx + ky * ky + kzd * kzd);
        const double m = k * std::sqrt(std::norm(velocity_hat_[0][idx]) + std::norm(velocity_hat_[1][idx]) +
                                       std::norm(velocity_hat_[2][idx]));
        div = std::max(div, std::abs(d));
        scale = std::max(scale, m);
      }
    }
  });
  div = grid_.layout().max(div);
  scale = grid_.layout().max(scale);
  return scale > 0.0 ? div / scale : 0.0;
}

double cfl_number(const NavierStokesSolver& solver) {
  double umax = 0.0;
  const int n = solver.n();
  for (int c = 0; c < 3; ++c) {
    const double* u = solver.velocity(c).data();
    solver.grid().for_each_real_row([&](std::size_t offset) {
      for (std::size_t p = offset; p < offset + n; ++p) umax = std::max(umax, std::abs(u[p]));
    });
  }
  umax = solver.grid().layout().max(umax);
  return umax * solver.dt() / solver.dx();
}

}  // namespace agglo::flow
