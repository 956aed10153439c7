#include "flow/initial_conditions.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include "flow/statistics.hpp"

namespace agglo::flow {

namespace {
// SplitMix64 (Steele, Lea & Flood 2014): a counter-based generator, so mode k's numbers do not
// depend on the order in which modes are visited.
std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}

double uniform_open(std::uint64_t bits) {  // (0, 1)
  return (static_cast<double>(bits >> 11) + 0.5) * (1.0 / 9007199254740992.0);
}

// Three complex Gaussian numbers (unit variance per component) for mode (kx, ky, kz).
std::array<Complex, 3> mode_noise(std::uint64_t seed, int kx, int ky, int kz) {
  std::uint64_t key = splitmix64(seed);
  key = splitmix64(key ^ static_cast<std::uint64_t>(static_cast<std::int64_t>(kx) + (1LL << 20)));
  key = splitmix64(key ^ (static_cast<std::uint64_t>(static_cast<std::int64_t>(ky) + (1LL << 20)) << 21));
  key = splitmix64(key ^ (static_cast<std::uint64_t>(kz) << 42));
  std::array<Complex, 3> z;
  for (int c = 0; c < 3; ++c) {
    const double u1 = uniform_open(key = splitmix64(key));
    const double u2 = uniform_open(key = splitmix64(key));
    const double r = std::sqrt(-2.0 * std::log(u1));
    const double phi = 6.283185307179586 * u2;
    z[c] = Complex(r * std::cos(phi), r * std::sin(phi));
  }
  return z;
}
}  // namespace

std::vector<double> model_spectrum(double total_energy, double peak, int kmax) {
  std::vector<double> e(static_cast<std::size_t>(kmax) + 1, 0.0);
  double sum = 0.0;
  for (int k = 1; k <= kmax; ++k) {
    const double x = static_cast<double>(k);
    e[k] = x * x * x * x * std::exp(-2.0 * x * x / (peak * peak));
    sum += e[k];
  }
  for (auto& v : e) v *= total_energy / sum;
  return e;
}

void set_random_field(NavierStokesSolver& solver, const RandomFieldParameters& p) {
  if (!(std::isfinite(p.energy) && p.energy > 0.0)) {
    std::ostringstream m;
    m << "initial energy = " << p.energy << " is not allowed: a finite number > 0";
    throw std::invalid_argument(m.str());
  }
  if (!(std::isfinite(p.peak_wavenumber) && p.peak_wavenumber > 0.0)) {
    std::ostringstream m;
    m << "initial spectrum peak wavenumber = " << p.peak_wavenumber << " is not allowed: a finite number > 0";
    throw std::invalid_argument(m.str());
  }
  const SpectralGrid& g = solver.grid();
  SpectralVector v{g.make_spectral(), g.make_spectral(), g.make_spectral()};
  g.for_each_row([&](int i, int j, std::size_t row) {
    const int kx = g.wavenumber(i);
    const int ky = g.wavenumber(j);
    for (int kz = 0; kz < g.half(); ++kz) {
      // On the kz = 0 plane only one of ±(kx, ky) draws; the other is its conjugate (real field).
      const bool canonical = kz > 0 || kx > 0 || (kx == 0 && ky >= 0);
      auto z = canonical ? mode_noise(p.seed, kx, ky, kz) : mode_noise(p.seed, -kx, -ky, kz);
      const std::size_t idx = row + kz;
      for (int c = 0; c < 3; ++c) v[c][idx] = canonical ? z[c] : std::conj(z[c]);
    }
  });
  solver.set_velocity_hat(std::move(v));  // truncation + projection
  SpectralVector w = solver.velocity_hat();
  const auto actual = energy_spectrum(g, w);
  const int kmax = static_cast<int>(actual.size()) - 1;
  // Target only over the shells that hold modes.
  std::vector<double> target = model_spectrum(1.0, p.peak_wavenumber, kmax);
  double sum = 0.0;
  for (int k = 1; k <= kmax; ++k)
    if (actual[k] > 0.0) sum += target[k];
  g.for_each_row([&](int i, int j, std::size_t row) {
    const int kx = g.wavenumber(i);
    const int ky = g.wavenumber(j);
    for (int kz = 0; kz < g.half(); ++kz) {
      const int shell = static_cast<int>(std::floor(std::sqrt(double(kx * kx + ky * ky + kz * kz)) + 0.5));
      const std::size_t idx = row + kz;
      const double f = actual[shell] > 0.0 ? std::sqrt(p.energy * target[shell] / sum / actual[shell]) : 0.0;
      for (int c = 0; c < 3; ++c) w[c][idx] *= f;
    }
  });
  solver.set_velocity_hat(std::move(w));
  solver.seed = p.seed;
  solver.initial_condition = "random";
}

void set_taylor_green(NavierStokesSolver& solver, double v0) {
  if (!std::isfinite(v0)) throw std::invalid_argument("Taylor-Green velocity V0 must be finite");
  const SpectralGrid& g = solver.grid();
  const int n = g.n();
  RealVector u{g.make_real(), g.make_real(), g.make_real()};
  const double dx = g.dx();
  const int i_begin = g.layout().x_start();  // this rank's x planes (all of them on one rank)
  for (int i = i_begin; i < i_begin + g.layout().x_count(); ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k) {
        const double x = i * dx, y = j * dx, z = k * dx;
        const std::size_t idx = g.real_index(i, j, k);
        u[0][idx] = v0 * std::sin(x) * std::cos(y) * std::cos(z);
        u[1][idx] = -v0 * std::cos(x) * std::sin(y) * std::cos(z);
      }
  solver.set_velocity(u);
  solver.seed = 0;
  solver.initial_condition = "taylor-green";
}

SpectralVector resample_spectral(const SpectralVector& from, int from_n, const SpectralGrid& to) {
  const std::size_t from_half = static_cast<std::size_t>(from_n / 2 + 1);
  for (const auto& c : from)
    if (c.size() != static_cast<std::size_t>(from_n) * from_n * from_half)
      throw std::invalid_argument("resample: the field does not match its grid size " + std::to_string(from_n));
  SpectralVector out{to.make_spectral(), to.make_spectral(), to.make_spectral()};
  const int limit = std::min(from_n, to.n()) / 2;  // |k| < limit on both grids, Nyquist excluded
  auto index_of = [](int k, int n) { return k >= 0 ? k : k + n; };
  for (int kx = -limit + 1; kx < limit; ++kx)
    for (int ky = -limit + 1; ky < limit; ++ky)
      for (int kz = 0; kz < limit; ++kz) {
        const std::size_t a =
            (static_cast<std::size_t>(index_of(kx, from_n)) * from_n + index_of(ky, from_n)) * from_half + kz;
        if (!to.layout().owns_mode(index_of(kx, to.n()), index_of(ky, to.n()))) continue;
        const std::size_t b = to.spectral_index(index_of(kx, to.n()), index_of(ky, to.n()), kz);
        for (int c = 0; c < 3; ++c) out[c][b] = from[c][a];
      }
  return out;
}

}  // namespace agglo::flow
