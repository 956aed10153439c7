#pragma once
// Separable collision kernels for the discrete population balance (DESIGN.md §4).
//
//   Gamma(i,j) = sum_{m,p} C_mp phi_m(i) phi_p(j),   i, j = 1..N,   C symmetric,
//
// with a few basis vectors phi_m (tabulated at sizes 0..N; index = number of primary particles,
// entry 0 unused and zero). Separability is what makes the aggregation gain a sum of convolutions
// (FFT, O(N log N)) and the loss sum a few O(N) moments mu_p = sum_j phi_p(j) n_j.
//
// Kernels (units of Gamma: volume/time, i.e. L0^3/T0 when dimensionless):
// * turbulent (paper eq_gamma, Zhou, Wexler & Wang 2001 JFM 433):
//     Gamma(i,j) = A (R_i + R_j)^2,  A = 2 pi <|w_r|> g  (the caller's prefactor),
//     R_i = R_g(i) the gyration radius (caller's table). Expanding the square gives the basis
//     {1, R, R^2} with C = A [[0,0,1],[0,2,0],[1,0,0]] — exact, not an approximation.
// * constant: Gamma = K (Smoluchowski 1916);
// * additive: Gamma = K (i + j) (Golovin 1963), basis {1, i}, C = K [[0,1],[1,0]];
// * product (multiplicative): Gamma = K i j (McLeod 1962), basis {i}, C = [[K]].
#include <cstddef>
#include <functional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace agglo::model {

// Pure formula of the turbulent kernel for one pair: prefactor (R_i + R_j)^2.
double turbulent_kernel_value(double prefactor, double radius_i, double radius_j);

class SeparableKernel {
 public:
  SeparableKernel() = default;  // empty (max_size 0); the solver rejects it
  // basis[m] has max_size+1 entries (index = size, entry 0 ignored and stored as 0);
  // coefficients is row-major M x M and must be symmetric. Throws std::invalid_argument otherwise.
  SeparableKernel(std::string name, std::vector<std::vector<double>> basis, std::vector<double> coefficients);

  const std::string& name() const { return name_; }
  std::size_t max_size() const { return max_size_; }
  std::size_t basis_count() const { return basis_.size(); }
  const std::vector<double>& basis(std::size_t m) const { return basis_.at(m); }
  double coefficient(std::size_t m, std::size_t p) const { return coefficients_[m * basis_.size() + p]; }

  // Gamma(i,j) for 1 <= i, j <= max_size.
  double operator()(std::size_t i, std::size_t j) const;

  // mu_p = sum_{j=1}^{N} phi_p(j) n_j for every basis vector; n has max_size+1 entries.
  std::vector<double> basis_moments(std::span<const double> n) const;
  // lambda_k = sum_{j=1}^{N} Gamma(k,j) n_j (collision frequency of one k-agglomerate, 1/time),
  // written to lambda[1..N] (lambda[0] = 0). O(N M^2).
  void collision_frequency(std::span<const double> n, std::span<double> lambda) const;

  // The same kernel multiplied by a constant (e.g. a sticking probability).
  SeparableKernel scaled(double factor) const;

 private:
  std::string name_;
  std::size_t max_size_ = 0;
  std::vector<std::vector<double>> basis_;
  std::vector<double> coefficients_;
};

// Gamma(i,j) = prefactor (R_i + R_j)^2 with radii[i] = R_g(i); radii has max_size+1 entries
// (radii[0] ignored). prefactor = 2 pi <|w_r|> g > 0, radii > 0.
SeparableKernel make_turbulent_kernel(double prefactor, std::vector<double> radii);
SeparableKernel make_turbulent_kernel(double prefactor, std::size_t max_size,
                                      const std::function<double(std::size_t)>& radius);
SeparableKernel make_constant_kernel(double scale, std::size_t max_size);
SeparableKernel make_additive_kernel(double scale, std::size_t max_size);
SeparableKernel make_product_kernel(double scale, std::size_t max_size);

// Registry: keyword -> factory (DESIGN.md §5 `--kernel turbulent|constant|additive|product`).
// `scale` is K for the verification kernels and the prefactor 2 pi <|w_r|> g for `turbulent`,
// which also needs `radii` (max_size+1 entries); the others ignore `radii`.
struct KernelParameters {
  std::size_t max_size = 0;
  double scale = 1.0;
  std::vector<double> radii;
};
SeparableKernel make_kernel(std::string_view keyword, const KernelParameters& parameters);
std::vector<std::string> kernel_keywords();

}  // namespace agglo::model
