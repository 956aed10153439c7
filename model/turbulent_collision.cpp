#include "model/turbulent_collision.hpp"

#include <cmath>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <string>

#include "model/paper_constants.hpp"

namespace agglo::model {

double zero_inertia_kernel(double radius, const FlowConditions& flow) {
  const double d = 2.0 * radius;
  return std::sqrt(8.0 * std::numbers::pi * flow.dissipation / (15.0 * flow.viscosity)) * d * d * d;
}

double gyration_radius(std::size_t size, double radius, double df, double kf) {
  if (size == 0) throw std::invalid_argument("agglomerate size must be >= 1");
  if (!(df > 0.0) || !(kf > 0.0)) {
    std::ostringstream m;
    m << "fractal dimension " << df << " and prefactor " << kf << " must both be > 0";
    throw std::invalid_argument(m.str());
  }
  if (size == 1) return radius;
  return radius * std::pow(static_cast<double>(size) / kf, 1.0 / df);
}

void CollisionRadiusLaw::validate() const {
  if (!(fractal_dimension > 0.0 && fractal_dimension <= 3.0)) {
    std::ostringstream m;
    m << "fractal dimension = " << fractal_dimension << " is not allowed: must lie in (0, 3]";
    throw std::invalid_argument(m.str());
  }
  if (!(fractal_prefactor > 0.0)) {
    std::ostringstream m;
    m << "fractal prefactor = " << fractal_prefactor << " is not allowed: must be > 0";
    throw std::invalid_argument(m.str());
  }
}

double singlet_doublet_ratio(double df, double kf) {
  const double r2 = gyration_radius(2, 1.0, df, kf);
  return 0.25 * (1.0 + r2) * (1.0 + r2);
}

double prefactor_for_singlet_doublet_ratio(double s12, double df) {
  if (!(s12 > 1.0) || !std::isfinite(s12)) {
    std::ostringstream m;
    m << "S_12 = " << s12 << " is not allowed: must be > 1 (a doublet larger than a singlet)";
    throw std::invalid_argument(m.str());
  }
  CollisionRadiusLaw{df, 1.0}.validate();
  return 2.0 * std::pow(2.0 * std::sqrt(s12) - 1.0, -df);
}

StokesTable::StokesTable(std::vector<double> stokes, std::vector<double> values, double value_at_zero)
    : stokes_(std::move(stokes)), values_(std::move(values)), zero_(value_at_zero) {
  if (stokes_.empty() || stokes_.size() != values_.size())
    throw std::invalid_argument("Stokes-number table: need the same, non-zero number of St values and entries");
  for (std::size_t i = 0; i < stokes_.size(); ++i) {
    if (!(stokes_[i] > 0.0) || (i > 0 && !(stokes_[i] > stokes_[i - 1])))
      throw std::invalid_argument("Stokes-number table: St values must be > 0 and increasing");
    if (!(values_[i] > 0.0) || !std::isfinite(values_[i]))
      throw std::invalid_argument("Stokes-number table: entries must be finite and > 0");
  }
}

double StokesTable::operator()(double st) const {
  if (!(st >= 0.0) || !std::isfinite(st)) {
    std::ostringstream m;
    m << "Stokes number " << st << " is not allowed: must be finite and >= 0";
    throw std::invalid_argument(m.str());
  }
  if (st <= stokes_.front()) return zero_ + (values_.front() - zero_) * st / stokes_.front();
  if (st >= stokes_.back()) return values_.back();
  std::size_t i = 0;
  while (st > stokes_[i + 1]) ++i;
  const double w = std::log(st / stokes_[i]) / std::log(stokes_[i + 1] / stokes_[i]);
  return values_[i] + w * (values_[i + 1] - values_[i]);
}

StokesTable paper_kernel_ratio_table() {
  return StokesTable({paper::kernel_ratio_stokes.begin(), paper::kernel_ratio_stokes.end()},
                     {paper::kernel_ratio.begin(), paper::kernel_ratio.end()}, 1.0);
}

double kernel_ratio_sweep_factor(double sweep_ratio, double reference_sweep_ratio, double exponent) {
  return std::pow(sweep_ratio / reference_sweep_ratio, 3.0 - exponent);
}

double KernelRadiusScaling::factor(double radius, double sweep) const {
  if (!(radius > 0.0) || !(sweep > 0.0)) {
    std::ostringstream m;
    m << "the Gamma(1,1)/Gamma_0 radius scaling needs r_p > 0 and u' tau_eta > 0 (given " << radius << ", " << sweep << ")";
    throw std::invalid_argument(m.str());
  }
  return kernel_ratio_sweep_factor(sweep / radius, reference_sweep / reference_radius, exponent);
}

double KernelRadiusScaling::paper_sweep_length() { return paper::u_rms * kolmogorov_time(FlowConditions{}); }

void KernelRadiusScaling::validate() const {
  if (!(reference_radius > 0.0) || !std::isfinite(reference_radius)) {
    std::ostringstream m;
    m << "collision kernel reference radius = " << reference_radius << " is not allowed: must be finite and > 0";
    throw std::invalid_argument(m.str());
  }
  if (!(reference_sweep > 0.0) || !std::isfinite(reference_sweep)) {
    std::ostringstream m;
    m << "collision kernel reference sweep u' tau_eta = " << reference_sweep << " is not allowed: must be finite and > 0";
    throw std::invalid_argument(m.str());
  }
  if (!(exponent >= 0.0 && exponent <= 4.0)) {
    std::ostringstream m;
    m << "collision kernel radius exponent = " << exponent
      << " is not allowed: must lie in [0, 4] (2: collision area, inertial particles; 3: shear, zero inertia)";
    throw std::invalid_argument(m.str());
  }
}

StokesTable paper_mean_impact_velocity_table() {
  const auto kernel = paper_kernel_ratio_table();
  const double anchor = std::sqrt(6.4 / 7.3);  // vbar_n/u' at St = 5.8 from Ad/Ad_n
  std::vector<double> v;
  for (double r : kernel.values()) v.push_back(anchor * r / kernel(5.8));
  return StokesTable(kernel.stokes(), v, anchor * kernel.value_at_zero() / kernel(5.8));
}

}  // namespace agglo::model
