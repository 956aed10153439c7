#include "model/kernel.hpp"

#include <cmath>
#include <algorithm>
#include <map>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <utility>

namespace agglo::model {
namespace {

[[noreturn]] void reject(const std::string& parameter, double value, const std::string& allowed) {
  std::ostringstream message;
  message << parameter << " = " << value << " is not allowed: " << allowed;
  throw std::invalid_argument(message.str());
}

void require_max_size(std::size_t max_size) {
  if (max_size < 1) reject("max_size", static_cast<double>(max_size), "need at least one size class");
}

void require_positive_finite(const std::string& parameter, double value) {
  if (!(value > 0.0) || !std::isfinite(value)) reject(parameter, value, "must be positive and finite");
}

// k^power (power 0 or 1), computed on first use.
SizeTablePtr size_power(std::size_t max_size, int power) {
  return std::make_shared<SizeTable>(max_size, [power](std::size_t first, std::size_t last, double* v) {
    for (std::size_t k = first; k <= last; ++k) v[k] = power == 0 ? 1.0 : static_cast<double>(k);
  });
}

}  // namespace

double turbulent_kernel_value(double prefactor, double radius_i, double radius_j) {
  const double r = radius_i + radius_j;
  return prefactor * r * r;
}

double brownian_kernel_value(double thermal_energy, double dynamic_viscosity, double radius_i, double radius_j) {
  return 2.0 * thermal_energy / (3.0 * dynamic_viscosity) * (1.0 / radius_i + 1.0 / radius_j) * (radius_i + radius_j);
}

double shear_kernel_value(double shear_rate, double radius_i, double radius_j) {
  const double r = radius_i + radius_j;
  return 4.0 / 3.0 * shear_rate * r * r * r;
}

double saffman_turner_kernel_value(double dissipation, double kinematic_viscosity, double radius_i, double radius_j) {
  const double r = radius_i + radius_j;
  return std::sqrt(8.0 * std::numbers::pi / 15.0 * dissipation / kinematic_viscosity) * r * r * r;
}

double sedimentation_kernel_value(double radius_i, double radius_j, double velocity_i, double velocity_j) {
  const double r = radius_i + radius_j;
  return std::numbers::pi * r * r * std::abs(velocity_i - velocity_j);
}

double stokes_settling_velocity(double size, double primary_radius, double mobility_radius, double particle_density,
                                double fluid_density, double gravity, double dynamic_viscosity) {
  const double rp3 = primary_radius * primary_radius * primary_radius;
  return 2.0 / 9.0 * (particle_density - fluid_density) * gravity * rp3 * size / (dynamic_viscosity * mobility_radius);
}

SeparableKernel::SeparableKernel(std::string name, std::vector<std::vector<double>> basis,
                                 std::vector<double> coefficients, std::vector<double> ordered_coefficients)
    : name_(std::move(name)), coefficients_(std::move(coefficients)), ordered_(std::move(ordered_coefficients)) {
  if (basis.empty()) throw std::invalid_argument("SeparableKernel '" + name_ + "': the basis is empty");
  if (basis[0].size() < 2) reject("SeparableKernel basis length", static_cast<double>(basis[0].size()), "must be max_size+1 >= 2");
  for (auto& phi : basis) {
    if (phi.size() != basis[0].size()) {
      reject("SeparableKernel basis length", static_cast<double>(phi.size()),
             "all basis vectors must have max_size+1 = " + std::to_string(basis[0].size()) + " entries");
    }
    for (double v : phi) {
      if (!std::isfinite(v)) reject("SeparableKernel basis entry", v, "must be finite");
    }
    basis_.push_back(std::make_shared<SizeTable>(std::move(phi)));
  }
  validate();
}

SeparableKernel::SeparableKernel(std::string name, std::vector<SizeTablePtr> basis, std::vector<double> coefficients,
                                 std::vector<double> ordered_coefficients)
    : name_(std::move(name)),
      basis_(std::move(basis)),
      coefficients_(std::move(coefficients)),
      ordered_(std::move(ordered_coefficients)) {
  if (basis_.empty()) throw std::invalid_argument("SeparableKernel '" + name_ + "': the basis is empty");
  for (const auto& table : basis_) {
    if (!table) throw std::invalid_argument("SeparableKernel '" + name_ + "': a basis table is missing");
    if (table->max_size() != basis_[0]->max_size()) {
      reject("SeparableKernel basis max_size", static_cast<double>(table->max_size()),
             "all basis tables must have max_size " + std::to_string(basis_[0]->max_size()));
    }
  }
  validate();
}

void SeparableKernel::validate() {
  const std::size_t m = basis_.size();
  max_size_ = basis_[0]->max_size();
  if (coefficients_.size() != m * m) {
    reject("SeparableKernel coefficient count", static_cast<double>(coefficients_.size()),
           "must be the square of the basis size " + std::to_string(m));
  }
  if (!ordered_.empty() && ordered_.size() != m * m) {
    reject("SeparableKernel ordered coefficient count", static_cast<double>(ordered_.size()),
           "must be 0 or the square of the basis size " + std::to_string(m));
  }
  for (std::size_t a = 0; a < m; ++a) {
    for (std::size_t b = 0; b < m; ++b) {
      const double cab = coefficients_[a * m + b];
      const double cba = coefficients_[b * m + a];
      if (!std::isfinite(cab)) reject("SeparableKernel coefficient", cab, "must be finite");
      if (cab != cba) reject("SeparableKernel coefficient asymmetry", cab - cba, "the coefficient matrix must be symmetric");
    }
  }
  for (double d : ordered_) {
    if (!std::isfinite(d)) reject("SeparableKernel ordered coefficient", d, "must be finite");
  }
  if (std::all_of(ordered_.begin(), ordered_.end(), [](double d) { return d == 0.0; })) ordered_.clear();
}

double SeparableKernel::operator()(std::size_t i, std::size_t j) const {
  const std::size_t m = basis_.size();
  double sum = 0.0;
  for (std::size_t a = 0; a < m; ++a) {
    for (std::size_t b = 0; b < m; ++b) {
      const double c = coefficients_[a * m + b];
      if (c != 0.0) sum += c * (*basis_[a])[i] * (*basis_[b])[j];
    }
  }
  if (!ordered_.empty() && i != j) {
    const std::size_t hi = std::max(i, j), lo = std::min(i, j);
    for (std::size_t a = 0; a < m; ++a) {
      for (std::size_t b = 0; b < m; ++b) {
        const double d = ordered_[a * m + b];
        if (d != 0.0) sum += d * (*basis_[a])[hi] * (*basis_[b])[lo];
      }
    }
  }
  return sum;
}

std::vector<double> SeparableKernel::basis_moments(std::span<const double> n) const {
  return basis_moments(n, max_size_);
}

std::vector<double> SeparableKernel::basis_moments(std::span<const double> n, std::size_t support) const {
  std::vector<double> mu(basis_.size(), 0.0);
  for (std::size_t p = 0; p < basis_.size(); ++p) {
    const auto phi = basis_[p]->values(support);
    double s = 0.0;
    for (std::size_t j = 1; j <= support; ++j) s += phi[j] * n[j];
    mu[p] = s;
  }
  return mu;
}

std::vector<double> SeparableKernel::tail_weights(std::span<const double> mu) const {
  const std::size_t m = basis_.size();
  std::vector<double> weight(m, 0.0);
  for (std::size_t a = 0; a < m; ++a) {
    for (std::size_t b = 0; b < m; ++b) weight[a] += coefficients_[a * m + b] * mu[b];
  }
  if (!ordered_.empty()) {
    for (std::size_t a = 0; a < m; ++a) {
      for (std::size_t b = 0; b < m; ++b) weight[a] += ordered_[a * m + b] * mu[b];
    }
  }
  return weight;
}

void SeparableKernel::collision_frequency(std::span<const double> n, std::span<double> lambda) const {
  collision_frequency(n, lambda, max_size_, max_size_);
}

void SeparableKernel::collision_frequency(std::span<const double> n, std::span<double> lambda, std::size_t support,
                                          std::size_t up_to) const {
  if (support > up_to || up_to > max_size_) {
    reject("collision_frequency range", static_cast<double>(up_to),
           "needs support " + std::to_string(support) + " <= up_to <= max_size " + std::to_string(max_size_));
  }
  const std::size_t m = basis_.size();
  const std::vector<double> mu = basis_moments(n, support);
  std::vector<std::span<const double>> phi;
  for (const auto& table : basis_) phi.push_back(table->values(up_to));
  // Symmetric part: weight_a = sum_b C_ab mu_b, then lambda_k = sum_a weight_a phi_a(k).
  std::vector<double> weight(m, 0.0);
  for (std::size_t a = 0; a < m; ++a) {
    for (std::size_t b = 0; b < m; ++b) weight[a] += coefficients_[a * m + b] * mu[b];
  }
  lambda[0] = 0.0;
  for (std::size_t k = 1; k <= up_to; ++k) lambda[k] = 0.0;
  for (std::size_t a = 0; a < m; ++a) {
    if (weight[a] == 0.0) continue;
    for (std::size_t k = 1; k <= up_to; ++k) lambda[k] += weight[a] * phi[a][k];
  }
  if (ordered_.empty()) return;
  // Ordered part: partners j < k contribute D_ab phi_a(k) phi_b(j), partners j > k contribute
  // D_ab phi_a(j) phi_b(k); prefix sums upwards, suffix sums downwards (no cancellation).
  struct Term {
    std::size_t a, b;
    double d;
  };
  std::vector<Term> terms;
  for (std::size_t a = 0; a < m; ++a) {
    for (std::size_t b = 0; b < m; ++b) {
      if (ordered_[a * m + b] != 0.0) terms.push_back({a, b, ordered_[a * m + b]});
    }
  }
  std::vector<double> below(m, 0.0), above(m, 0.0);  // sum_{j<k} phi n, sum_{j>k} phi n
  for (std::size_t k = 1; k <= up_to; ++k) {
    double s = 0.0;
    for (const Term& t : terms) s += t.d * phi[t.a][k] * below[t.b];
    lambda[k] += s;
    if (k <= support) {
      for (std::size_t b = 0; b < m; ++b) below[b] += phi[b][k] * n[k];
    }
  }
  for (std::size_t k = support; k >= 1; --k) {
    double s = 0.0;
    for (const Term& t : terms) s += t.d * phi[t.b][k] * above[t.a];
    lambda[k] += s;
    for (std::size_t a = 0; a < m; ++a) above[a] += phi[a][k] * n[k];
  }
}

SeparableKernel SeparableKernel::scaled(double factor) const {
  std::vector<double> c = coefficients_;
  for (double& v : c) v *= factor;
  std::vector<double> d = ordered_;
  for (double& v : d) v *= factor;
  return SeparableKernel(name_, basis_, std::move(c), std::move(d));
}

SizeTablePtr radius_table(std::vector<double> radii) { return std::make_shared<SizeTable>(std::move(radii)); }

SizeTablePtr radius_table(std::size_t max_size, std::function<double(std::size_t)> radius) {
  if (!radius) throw std::invalid_argument("radius_table: no radius function");
  return std::make_shared<SizeTable>(max_size, [radius = std::move(radius)](std::size_t first, std::size_t last, double* r) {
    for (std::size_t k = first; k <= last; ++k) {
      r[k] = radius(k);
      require_positive_finite("radius R(" + std::to_string(k) + ")", r[k]);
    }
  });
}

namespace {

// Powers R^p of one radius table and products of such tables, each made once: the kernels of a
// sum share them, so identical basis vectors are one table (one FFT per evaluation).
class RadiusBasis {
 public:
  RadiusBasis(SizeTablePtr radii, std::function<double(std::size_t)> radius_at)
      : radii_(std::move(radii)), radius_at_(std::move(radius_at)) {}
  std::size_t max_size() const { return radii_->max_size(); }
  double radius(std::size_t k) const { return radius_at_(k); }
  const SizeTablePtr& radii() const { return radii_; }

  SizeTablePtr power(int p) {
    if (p == 1) return radii_;
    auto& slot = powers_[p];
    if (!slot) {
      slot = std::make_shared<SizeTable>(max_size(), [r = radii_, p](std::size_t first, std::size_t last, double* v) {
        const auto radius = r->values(last);
        for (std::size_t k = first; k <= last; ++k) {
          const double x = radius[k];
          v[k] = p == 0 ? 1.0 : p == 2 ? x * x : p == 3 ? x * x * x : std::pow(x, p);
        }
      });
    }
    return slot;
  }
  SizeTablePtr product(const SizeTablePtr& a, const SizeTablePtr& b) {
    auto& slot = products_[{a.get(), b.get()}];
    if (!slot) {
      slot = std::make_shared<SizeTable>(max_size(), [a, b](std::size_t first, std::size_t last, double* v) {
        const auto x = a->values(last), y = b->values(last);
        for (std::size_t k = first; k <= last; ++k) v[k] = x[k] * y[k];
      });
    }
    return slot;
  }

 private:
  SizeTablePtr radii_;
  std::function<double(std::size_t)> radius_at_;
  std::map<int, SizeTablePtr> powers_;
  std::map<std::pair<const SizeTable*, const SizeTable*>, SizeTablePtr> products_;
};

RadiusBasis basis_of(const std::vector<double>& radii) {
  auto table = radius_table(radii);
  return RadiusBasis(table, [t = table.get()](std::size_t k) { return (*t)[k]; });
}

void require_radii(const std::string& what, const std::vector<double>& radii) {
  if (radii.size() < 2) reject(what + " count", static_cast<double>(radii.size()), "must be max_size+1 >= 2");
  for (std::size_t k = 1; k < radii.size(); ++k) require_positive_finite(what + "(" + std::to_string(k) + ")", radii[k]);
}

SeparableKernel turbulent_kernel(double prefactor, RadiusBasis& r) {
  require_positive_finite("turbulent kernel prefactor 2 pi <|w_r|> g", prefactor);
  // (R_i + R_j)^2 = 1 * R_j^2 + 2 R_i R_j + R_i^2 * 1 in the basis {1, R, R^2}.
  std::vector<double> c = {0.0, 0.0, prefactor, 0.0, 2.0 * prefactor, 0.0, prefactor, 0.0, 0.0};
  return SeparableKernel("turbulent", {r.power(0), r.power(1), r.power(2)}, std::move(c));
}

SeparableKernel brownian_kernel(double thermal_energy, double dynamic_viscosity, RadiusBasis& r) {
  require_positive_finite("brownian kernel thermal energy k_B T", thermal_energy);
  require_positive_finite("brownian kernel dynamic viscosity mu", dynamic_viscosity);
  // (2 k_B T/(3 mu)) (2 + R_i/R_j + R_j/R_i) in the basis {1, R, 1/R}.
  const double c = 2.0 * thermal_energy / (3.0 * dynamic_viscosity);
  std::vector<double> coefficients = {2.0 * c, 0.0, 0.0,  //
                                      0.0, 0.0, c,        //
                                      0.0, c, 0.0};
  return SeparableKernel("brownian", {r.power(0), r.power(1), r.power(-1)}, std::move(coefficients));
}

// prefactor (R_i + R_j)^3 in the basis {1, R, R^2, R^3}.
SeparableKernel cubic_radius_kernel(const std::string& name, double prefactor, RadiusBasis& r) {
  const double c = prefactor, c3 = 3.0 * prefactor;
  std::vector<double> coefficients = {0.0, 0.0, 0.0, c,    //
                                      0.0, 0.0, c3, 0.0,   //
                                      0.0, c3, 0.0, 0.0,   //
                                      c, 0.0, 0.0, 0.0};
  return SeparableKernel(name, {r.power(0), r.power(1), r.power(2), r.power(3)}, std::move(coefficients));
}

SeparableKernel shear_kernel(double shear_rate, RadiusBasis& r) {
  require_positive_finite("shear kernel shear rate G", shear_rate);
  return cubic_radius_kernel("shear", 4.0 / 3.0 * shear_rate, r);
}

SeparableKernel saffman_turner_kernel(double dissipation, double kinematic_viscosity, RadiusBasis& r) {
  require_positive_finite("saffman-turner kernel dissipation rate epsilon", dissipation);
  require_positive_finite("saffman-turner kernel kinematic viscosity nu", kinematic_viscosity);
  return cubic_radius_kernel("saffman-turner", std::sqrt(8.0 * std::numbers::pi / 15.0 * dissipation / kinematic_viscosity), r);
}

// For i > j: s pi (R_i + R_j)^2 (v_i - v_j), s = +1 if v rises with size, -1 if it falls, in the
// basis {1, R, R^2, v, R v, R^2 v} (index 0..5), as D_ab phi_a(i) phi_b(j).
SeparableKernel sedimentation_kernel(RadiusBasis& r, const SizeTablePtr& velocities, bool rising) {
  const double s = (rising ? 1.0 : -1.0) * std::numbers::pi;
  std::vector<double> ordered(36, 0.0);
  auto d = [&](std::size_t a, std::size_t b, double value) { ordered[a * 6 + b] = value; };
  d(5, 0, s);         // R_i^2 v_i * 1
  d(4, 1, 2.0 * s);   // 2 R_i v_i * R_j
  d(3, 2, s);         // v_i * R_j^2
  d(2, 3, -s);        // -R_i^2 * v_j
  d(1, 4, -2.0 * s);  // -2 R_i * R_j v_j
  d(0, 5, -s);        // -1 * R_j^2 v_j
  return SeparableKernel("sedimentation",
                         {r.power(0), r.power(1), r.power(2), velocities, r.product(r.power(1), velocities),
                          r.product(r.power(2), velocities)},
                         std::vector<double>(36, 0.0), std::move(ordered));
}

[[noreturn]] void reject_non_monotone(std::size_t k, double before, double at) {
  throw std::invalid_argument("sedimentation kernel: the settling velocity is not monotone in the size k (v(" +
                              std::to_string(k - 1) + ") = " + std::to_string(before) + ", v(" + std::to_string(k) +
                              ") = " + std::to_string(at) + "); it is for fractal dimensions D_f >= 1 with k_f >= 1");
}

}  // namespace

SeparableKernel make_turbulent_kernel(double prefactor, std::vector<double> radii) {
  require_positive_finite("turbulent kernel prefactor 2 pi <|w_r|> g", prefactor);
  require_radii("gyration radius R_g", radii);
  RadiusBasis r = basis_of(radii);
  return turbulent_kernel(prefactor, r);
}

SeparableKernel make_turbulent_kernel(double prefactor, std::size_t max_size,
                                      const std::function<double(std::size_t)>& radius) {
  require_max_size(max_size);
  std::vector<double> radii(max_size + 1, 0.0);
  for (std::size_t k = 1; k <= max_size; ++k) radii[k] = radius(k);
  return make_turbulent_kernel(prefactor, std::move(radii));
}

SeparableKernel make_brownian_kernel(double thermal_energy, double dynamic_viscosity, std::vector<double> radii) {
  require_radii("brownian kernel radius R", radii);
  RadiusBasis r = basis_of(radii);
  return brownian_kernel(thermal_energy, dynamic_viscosity, r);
}

SeparableKernel make_shear_kernel(double shear_rate, std::vector<double> radii) {
  require_radii("shear kernel radius R", radii);
  RadiusBasis r = basis_of(radii);
  return shear_kernel(shear_rate, r);
}

SeparableKernel make_saffman_turner_kernel(double dissipation, double kinematic_viscosity, std::vector<double> radii) {
  require_radii("saffman-turner kernel radius R", radii);
  RadiusBasis r = basis_of(radii);
  return saffman_turner_kernel(dissipation, kinematic_viscosity, r);
}

SeparableKernel make_sedimentation_kernel(std::vector<double> radii, std::vector<double> velocities) {
  require_radii("sedimentation kernel radius R", radii);
  if (velocities.size() != radii.size()) {
    reject("sedimentation kernel velocity count", static_cast<double>(velocities.size()),
           "must equal the radius count " + std::to_string(radii.size()));
  }
  bool rising = true, falling = true;
  for (std::size_t k = 1; k < velocities.size(); ++k) {
    if (!std::isfinite(velocities[k])) reject("sedimentation kernel settling velocity v(" + std::to_string(k) + ")", velocities[k], "must be finite");
    if (k >= 2 && velocities[k] < velocities[k - 1]) rising = false;
    if (k >= 2 && velocities[k] > velocities[k - 1]) falling = false;
  }
  if (!rising && !falling) {
    std::size_t k = 2;
    while (k + 1 < velocities.size() && (velocities[k] - velocities[k - 1]) * (velocities[2] - velocities[1]) >= 0.0) ++k;
    reject_non_monotone(k, velocities[k - 1], velocities[k]);
  }
  RadiusBasis r = basis_of(radii);
  return sedimentation_kernel(r, std::make_shared<SizeTable>(std::move(velocities)), rising);
}

SeparableKernel make_constant_kernel(double scale, std::size_t max_size) {
  require_positive_finite("kernel scale K", scale);
  require_max_size(max_size);
  return SeparableKernel("constant", {size_power(max_size, 0)}, {scale});
}

SeparableKernel make_additive_kernel(double scale, std::size_t max_size) {
  require_positive_finite("kernel scale K", scale);
  require_max_size(max_size);
  return SeparableKernel("additive", {size_power(max_size, 0), size_power(max_size, 1)}, {0.0, scale, scale, 0.0});
}

SeparableKernel make_product_kernel(double scale, std::size_t max_size) {
  require_positive_finite("kernel scale K", scale);
  require_max_size(max_size);
  return SeparableKernel("product", {size_power(max_size, 1)}, {scale});
}

SeparableKernel sum_kernels(const std::vector<SeparableKernel>& kernels) {
  if (kernels.empty()) throw std::invalid_argument("sum_kernels: no kernels given");
  if (kernels.size() == 1) return kernels.front();
  const std::size_t max_size = kernels.front().max_size();
  std::vector<SizeTablePtr> basis;
  std::string name;
  // index[k][m]: position of kernel k's basis table m in the joint basis (shared tables once).
  std::vector<std::vector<std::size_t>> index(kernels.size());
  bool ordered = false;
  for (std::size_t k = 0; k < kernels.size(); ++k) {
    const SeparableKernel& kernel = kernels[k];
    if (kernel.max_size() != max_size) {
      reject("sum_kernels max_size of '" + kernel.name() + "'", static_cast<double>(kernel.max_size()),
             "all kernels of a sum must have max_size " + std::to_string(max_size));
    }
    name += (k == 0 ? "" : "+") + kernel.name();
    ordered = ordered || kernel.has_ordered_part();
    for (std::size_t m = 0; m < kernel.basis_count(); ++m) {
      const auto it = std::find(basis.begin(), basis.end(), kernel.basis_table(m));
      index[k].push_back(static_cast<std::size_t>(it - basis.begin()));
      if (it == basis.end()) basis.push_back(kernel.basis_table(m));
    }
  }
  const std::size_t m = basis.size();
  std::vector<double> c(m * m, 0.0), d(ordered ? m * m : 0, 0.0);
  for (std::size_t k = 0; k < kernels.size(); ++k) {
    const SeparableKernel& kernel = kernels[k];
    for (std::size_t a = 0; a < kernel.basis_count(); ++a) {
      for (std::size_t b = 0; b < kernel.basis_count(); ++b) {
        c[index[k][a] * m + index[k][b]] += kernel.coefficient(a, b);
        if (ordered) d[index[k][a] * m + index[k][b]] += kernel.ordered_coefficient(a, b);
      }
    }
  }
  return SeparableKernel(name, std::move(basis), std::move(c), std::move(d));
}

namespace {

// Stokes settling velocities v(k) computed on first use, checked to be monotone in k (the sign
// of the ordered part is that of v(N) - v(1)).
struct SettlingVelocities {
  SizeTablePtr table;
  bool rising = true;
};
SettlingVelocities settling_velocities(const KernelPhysics& p, RadiusBasis& r) {
  require_positive_finite("sedimentation kernel gravity g", p.gravity);
  require_positive_finite("sedimentation kernel dynamic viscosity mu", p.dynamic_viscosity);
  require_positive_finite("sedimentation kernel primary radius r_p", p.primary_radius);
  require_positive_finite("sedimentation kernel particle density rho_p", p.particle_density);
  if (!(p.fluid_density >= 0.0) || !std::isfinite(p.fluid_density))
    reject("sedimentation kernel fluid density rho_f", p.fluid_density, "must be finite and >= 0");
  auto velocity = [p](std::size_t k, double radius) {
    return stokes_settling_velocity(static_cast<double>(k), p.primary_radius, radius, p.particle_density, p.fluid_density,
                                    p.gravity, p.dynamic_viscosity);
  };
  const std::size_t n = r.max_size();
  const bool rising = velocity(n, r.radius(n)) >= velocity(1, r.radius(1));
  auto table = std::make_shared<SizeTable>(n, [velocity, radii = r.radii(), rising](std::size_t first, std::size_t last, double* v) {
    const auto radius = radii->values(last);
    for (std::size_t k = first; k <= last; ++k) {
      v[k] = velocity(k, radius[k]);
      if (k >= 2 && (rising ? v[k] < v[k - 1] : v[k] > v[k - 1])) reject_non_monotone(k, v[k - 1], v[k]);
    }
  });
  return {table, rising};
}

using KernelFactory = SeparableKernel (*)(const KernelParameters&, RadiusBasis*);
const std::map<std::string, KernelFactory, std::less<>>& kernel_registry() {
  static const std::map<std::string, KernelFactory, std::less<>> registry = {
      {"turbulent", [](const KernelParameters& p, RadiusBasis* r) { return turbulent_kernel(p.turbulent_prefactor, *r); }},
      {"brownian",
       [](const KernelParameters& p, RadiusBasis* r) {
         return brownian_kernel(p.physics.thermal_energy, p.physics.dynamic_viscosity, *r);
       }},
      {"shear", [](const KernelParameters& p, RadiusBasis* r) { return shear_kernel(p.physics.shear_rate, *r); }},
      {"saffman-turner",
       [](const KernelParameters& p, RadiusBasis* r) {
         return saffman_turner_kernel(p.physics.dissipation, p.physics.kinematic_viscosity, *r);
       }},
      {"sedimentation",
       [](const KernelParameters& p, RadiusBasis* r) {
         const SettlingVelocities v = settling_velocities(p.physics, *r);
         return sedimentation_kernel(*r, v.table, v.rising);
       }},
      {"constant", [](const KernelParameters& p, RadiusBasis*) { return make_constant_kernel(p.scale, p.max_size); }},
      {"additive", [](const KernelParameters& p, RadiusBasis*) { return make_additive_kernel(p.scale, p.max_size); }},
      {"product", [](const KernelParameters& p, RadiusBasis*) { return make_product_kernel(p.scale, p.max_size); }},
  };
  return registry;
}

bool size_dependent(const std::string& keyword) {
  return keyword != "constant" && keyword != "additive" && keyword != "product";
}

// The radius tables of make_kernel: the table given, or the function computed on first use.
RadiusBasis radius_basis(const std::string& kernel, const KernelParameters& p) {
  if (!p.radii.empty()) {
    if (p.radii.size() != p.max_size + 1) {
      reject(kernel + " kernel radius count", static_cast<double>(p.radii.size()),
             "must be max_size+1 = " + std::to_string(p.max_size + 1));
    }
    require_radii(kernel + " kernel radius R", p.radii);
    return basis_of(p.radii);
  }
  if (!p.radius) {
    throw std::invalid_argument(kernel + " kernel: give the radii R(k), as a table or as a function");
  }
  require_max_size(p.max_size);
  return RadiusBasis(radius_table(p.max_size, p.radius), p.radius);
}

std::string allowed_kernels() {
  std::string list;
  for (const auto& entry : kernel_registry()) list += (list.empty() ? "" : ", ") + entry.first;
  return list;
}

}  // namespace

std::vector<std::string> parse_kernel_expression(std::string_view expression) {
  std::vector<std::string> names;
  std::size_t start = 0;
  while (true) {
    const std::size_t plus = expression.find('+', start);
    const std::string name(expression.substr(start, plus == std::string_view::npos ? std::string_view::npos : plus - start));
    if (kernel_registry().find(name) == kernel_registry().end()) {
      throw std::invalid_argument("kernel '" + name + "' is not known: allowed are " + allowed_kernels() +
                                  ", or a sum of them joined by '+' (e.g. brownian+turbulent)");
    }
    if (std::find(names.begin(), names.end(), name) != names.end()) {
      throw std::invalid_argument("kernel '" + name + "' appears twice in '" + std::string(expression) +
                                  "': each kernel may enter a sum once");
    }
    names.push_back(name);
    if (plus == std::string_view::npos) break;
    start = plus + 1;
  }
  return names;
}

SeparableKernel make_kernel(std::string_view keyword, const KernelParameters& parameters) {
  const std::vector<std::string> names = parse_kernel_expression(keyword);
  std::unique_ptr<RadiusBasis> radii;  // shared by the size-dependent kernels of the sum
  std::vector<SeparableKernel> parts;
  for (const std::string& name : names) {
    if (size_dependent(name) && !radii) radii = std::make_unique<RadiusBasis>(radius_basis(name, parameters));
    parts.push_back(kernel_registry().find(name)->second(parameters, radii.get()));
  }
  return parts.size() == 1 ? std::move(parts.front()) : sum_kernels(parts);
}

std::vector<std::string> kernel_keywords() {
  std::vector<std::string> names;
  for (const auto& entry : kernel_registry()) names.push_back(entry.first);
  return names;
}

}  // namespace agglo::model
