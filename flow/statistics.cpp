#include "flow/statistics.hpp"

#include <cmath>
#include <stdexcept>

namespace agglo::flow {

std::vector<double> energy_spectrum(const SpectralGrid& grid, const SpectralVector& v) {
  const int n = grid.n();  // the shells of the whole grid, on every rank
  const int h = grid.half();
  const int shells = static_cast<int>(std::ceil(std::sqrt(3.0) * n / 2.0)) + 1;
  std::vector<double> e(shells, 0.0);
  grid.for_each_row([&](int i, int j, std::size_t row) {
    const int kx = grid.wavenumber(i);
    const int ky = grid.wavenumber(j);
    for (int kz = 0; kz < h; ++kz) {
      const std::size_t idx = row + kz;
      const double k = std::sqrt(double(kx * kx + ky * ky + kz * kz));
      const int shell = static_cast<int>(std::floor(k + 0.5));
      e[shell] += 0.5 * grid.hermitian_weight(kz) * (std::norm(v[0][idx]) + std::norm(v[1][idx]) + std::norm(v[2][idx]));
    }
  });
  grid.layout().sum(e);
  return e;
}

FlowStatistics spectral_statistics(const std::vector<double>& spectrum, double nu, double kmax, double dissipation,
                                   double energy) {
  FlowStatistics s;
  s.spectrum = spectrum;
  s.energy = energy;
  s.dissipation = dissipation;
  s.u_rms = std::sqrt(2.0 * energy / 3.0);
  double inverse_k = 0.0;
  for (std::size_t k = 1; k < spectrum.size(); ++k) inverse_k += spectrum[k] / static_cast<double>(k);
  const double u2 = s.u_rms * s.u_rms;
  s.integral_length = u2 > 0.0 ? 3.14159265358979323846 / (2.0 * u2) * inverse_k : 0.0;
  s.integral_time = s.u_rms > 0.0 ? s.integral_length / s.u_rms : 0.0;
  if (dissipation > 0.0 && nu > 0.0) {
    s.taylor_microscale = std::sqrt(15.0 * nu * u2 / dissipation);
    s.re_lambda = s.u_rms * s.taylor_microscale / nu;
    s.kolmogorov_length = std::pow(nu * nu * nu / dissipation, 0.25);
    s.kolmogorov_time = std::sqrt(nu / dissipation);
    s.eddy_turnover_time = u2 / dissipation;
    s.kmax_eta = kmax * s.kolmogorov_length;
  }
  return s;
}

FlowStatistics compute_statistics(NavierStokesSolver& solver, bool with_gradient) {
  const auto spectrum = energy_spectrum(solver.grid(), solver.velocity_hat());
  FlowStatistics s = spectral_statistics(spectrum, solver.viscosity(), solver.grid().max_resolved_wavenumber(),
                                         solver.dissipation(), solver.energy());
  s.time = solver.time();
  if (!with_gradient) return s;
  solver.update_velocity_gradient();
  const SpectralGrid& grid = solver.grid();
  const double size = grid.points();
  const int n = grid.n();
  double skew = 0.0;
  for (int a = 0; a < 3; ++a) {
    const double* d = solver.velocity_gradient(a, a).data();
    double m2 = 0.0;
    double m3 = 0.0;
    grid.for_each_real_row([&](std::size_t offset) {
      for (std::size_t p = offset; p < offset + n; ++p) {
        const double x = d[p];
        m2 += x * x;
        m3 += x * x * x;
      }
    });
    m2 = grid.layout().sum(m2) / size;
    m3 = grid.layout().sum(m3) / size;
    skew += m2 > 0.0 ? m3 / std::pow(m2, 1.5) : 0.0;
  }
  s.derivative_skewness = skew / 3.0;
  const double tau = s.kolmogorov_time > 0.0 ? s.kolmogorov_time : 1.0;
  const RealArray q = q_criterion_field(solver, tau);
  double q1 = 0.0;
  double q2 = 0.0;
  grid.for_each_real_row([&](std::size_t offset) {
    for (std::size_t p = offset; p < offset + n; ++p) {
      q1 += q[p];
      q2 += q[p] * q[p];
    }
  });
  s.q_mean = grid.layout().sum(q1) / size;
  s.q_rms = std::sqrt(grid.layout().sum(q2) / size);
  s.has_gradient_statistics = true;
  return s;
}

RealArray q_criterion_field(const NavierStokesSolver& solver, double tau) {
  RealArray q = solver.grid().make_real();
  const std::size_t size = solver.grid().real_size();
  std::array<const double*, 9> a{};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) a[3 * i + j] = solver.velocity_gradient(i, j).data();
  const double t2 = tau * tau;
  for (std::size_t p = 0; p < size; ++p) {
    double trace_a2 = 0.0;  // A_ab A_ba
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) trace_a2 += a[3 * i + j][p] * a[3 * j + i][p];
    q[p] = -0.5 * t2 * trace_a2;
  }
  return q;
}

}  // namespace agglo::flow
