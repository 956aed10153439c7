#include "model/kernel.hpp"

#include <cmath>
#include <map>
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

std::vector<double> size_vector(std::size_t max_size, double power) {
  std::vector<double> v(max_size + 1, 0.0);
  for (std::size_t k = 1; k <= max_size; ++k) v[k] = std::pow(static_cast<double>(k), power);
  return v;
}

}  // namespace

double turbulent_kernel_value(double prefactor, double radius_i, double radius_j) {
  const double r = radius_i + radius_j;
  return prefactor * r * r;
}

SeparableKernel::SeparableKernel(std::string name, std::vector<std::vector<double>> basis,
                                 std::vector<double> coefficients)
    : name_(std::move(name)), basis_(std::move(basis)), coefficients_(std::move(coefficients)) {
  if (basis_.empty()) throw std::invalid_argument("SeparableKernel '" + name_ + "': the basis is empty");
  const std::size_t m = basis_.size();
  if (coefficients_.size() != m * m) {
    reject("SeparableKernel coefficient count", static_cast<double>(coefficients_.size()),
           "must be the square of the basis size " + std::to_string(m));
  }
  if (basis_[0].size() < 2) reject("SeparableKernel basis length", static_cast<double>(basis_[0].size()),
                                   "must be max_size+1 >= 2");
  max_size_ = basis_[0].size() - 1;
  for (auto& phi : basis_) {
    if (phi.size() != max_size_ + 1) {
      reject("SeparableKernel basis length", static_cast<double>(phi.size()),
             "all basis vectors must have max_size+1 = " + std::to_string(max_size_ + 1) + " entries");
    }
    for (double v : phi) {
      if (!std::isfinite(v)) reject("SeparableKernel basis entry", v, "must be finite");
    }
    phi[0] = 0.0;
  }
  for (std::size_t a = 0; a < m; ++a) {
    for (std::size_t b = 0; b < m; ++b) {
      const double cab = coefficients_[a * m + b];
      const double cba = coefficients_[b * m + a];
      if (!std::isfinite(cab)) reject("SeparableKernel coefficient", cab, "must be finite");
      if (cab != cba) reject("SeparableKernel coefficient asymmetry", cab - cba, "the coefficient matrix must be symmetric");
    }
  }
}

double SeparableKernel::operator()(std::size_t i, std::size_t j) const {
  const std::size_t m = basis_.size();
  double sum = 0.0;
  for (std::size_t a = 0; a < m; ++a) {
    for (std::size_t b = 0; b < m; ++b) {
      const double c = coefficients_[a * m + b];
      if (c != 0.0) sum += c * basis_[a][i] * basis_[b][j];
    }
  }
  return sum;
}

std::vector<double> SeparableKernel::basis_moments(std::span<const double> n) const {
  std::vector<double> mu(basis_.size(), 0.0);
  for (std::size_t p = 0; p < basis_.size(); ++p) {
    const auto& phi = basis_[p];
    double s = 0.0;
    for (std::size_t j = 1; j <= max_size_; ++j) s += phi[j] * n[j];
    mu[p] = s;
  }
  return mu;
}

void SeparableKernel::collision_frequency(std::span<const double> n, std::span<double> lambda) const {
  const std::size_t m = basis_.size();
  const std::vector<double> mu = basis_moments(n);
  // weight_a = sum_b C_ab mu_b, then lambda_k = sum_a weight_a phi_a(k).
  std::vector<double> weight(m, 0.0);
  for (std::size_t a = 0; a < m; ++a) {
    for (std::size_t b = 0; b < m; ++b) weight[a] += coefficients_[a * m + b] * mu[b];
  }
  lambda[0] = 0.0;
  for (std::size_t k = 1; k <= max_size_; ++k) lambda[k] = 0.0;
  for (std::size_t a = 0; a < m; ++a) {
    if (weight[a] == 0.0) continue;
    const auto& phi = basis_[a];
    for (std::size_t k = 1; k <= max_size_; ++k) lambda[k] += weight[a] * phi[k];
  }
}

SeparableKernel SeparableKernel::scaled(double factor) const {
  std::vector<double> c = coefficients_;
  for (double& v : c) v *= factor;
  return SeparableKernel(name_, basis_, std::move(c));
}

SeparableKernel make_turbulent_kernel(double prefactor, std::vector<double> radii) {
  require_positive_finite("turbulent kernel prefactor 2 pi <|w_r|> g", prefactor);
  if (radii.size() < 2) reject("turbulent kernel radius count", static_cast<double>(radii.size()), "must be max_size+1 >= 2");
  for (std::size_t k = 1; k < radii.size(); ++k) {
    require_positive_finite("gyration radius R_g(" + std::to_string(k) + ")", radii[k]);
  }
  radii[0] = 0.0;
  std::vector<double> ones(radii.size(), 1.0);
  std::vector<double> squares(radii.size());
  for (std::size_t k = 0; k < radii.size(); ++k) squares[k] = radii[k] * radii[k];
  // (R_i + R_j)^2 = 1 * R_j^2 + 2 R_i R_j + R_i^2 * 1.
  std::vector<double> c = {0.0, 0.0, prefactor, 0.0, 2.0 * prefactor, 0.0, prefactor, 0.0, 0.0};
  return SeparableKernel("turbulent", {std::move(ones), std::move(radii), std::move(squares)}, std::move(c));
}

SeparableKernel make_turbulent_kernel(double prefactor, std::size_t max_size,
                                      const std::function<double(std::size_t)>& radius) {
  require_max_size(max_size);
  std::vector<double> radii(max_size + 1, 0.0);
  for (std::size_t k = 1; k <= max_size; ++k) radii[k] = radius(k);
  return make_turbulent_kernel(prefactor, std::move(radii));
}

SeparableKernel make_constant_kernel(double scale, std::size_t max_size) {
  require_positive_finite("kernel scale K", scale);
  require_max_size(max_size);
  return SeparableKernel("constant", {size_vector(max_size, 0.0)}, {scale});
}

SeparableKernel make_additive_kernel(double scale, std::size_t max_size) {
  require_positive_finite("kernel scale K", scale);
  require_max_size(max_size);
  return SeparableKernel("additive", {size_vector(max_size, 0.0), size_vector(max_size, 1.0)},
                         {0.0, scale, scale, 0.0});
}

SeparableKernel make_product_kernel(double scale, std::size_t max_size) {
  require_positive_finite("kernel scale K", scale);
  require_max_size(max_size);
  return SeparableKernel("product", {size_vector(max_size, 1.0)}, {scale});
}

namespace {
using KernelFactory = SeparableKernel (*)(const KernelParameters&);
const std::map<std::string, KernelFactory, std::less<>>& kernel_registry() {
  static const std::map<std::string, KernelFactory, std::less<>> registry = {
      {"turbulent",
       [](const KernelParameters& p) {
         if (p.radii.size() != p.max_size + 1) {
           reject("turbulent kernel radius count", static_cast<double>(p.radii.size()),
                  "must be max_size+1 = " + std::to_string(p.max_size + 1));
         }
         return make_turbulent_kernel(p.scale, p.radii);
       }},
      {"constant", [](const KernelParameters& p) { return make_constant_kernel(p.scale, p.max_size); }},
      {"additive", [](const KernelParameters& p) { return make_additive_kernel(p.scale, p.max_size); }},
      {"product", [](const KernelParameters& p) { return make_product_kernel(p.scale, p.max_size); }},
  };
  return registry;
}
}  // namespace

SeparableKernel make_kernel(std::string_view keyword, const KernelParameters& parameters) {
  const auto& registry = kernel_registry();
  const auto it = registry.find(keyword);
  if (it == registry.end()) {
    throw std::invalid_argument("kernel '" + std::string(keyword) +
                                "' is not known: allowed are turbulent, constant, additive, product");
  }
  return it->second(parameters);
}

std::vector<std::string> kernel_keywords() {
  std::vector<std::string> names;
  for (const auto& entry : kernel_registry()) names.push_back(entry.first);
  return names;
}

}  // namespace agglo::model
