#pragma once
// Collision kernels for the discrete population balance (docs/design.md §4), in separable form
//
//   Gamma(i,j) = sum_{m,p} C_mp phi_m(i) phi_p(j)                                (symmetric part)
//              + [i != j] sum_{m,p} D_mp phi_m(max(i,j)) phi_p(min(i,j))         (ordered part)
//
// for sizes i, j = 1..N, with a few basis vectors phi_m tabulated at sizes 0..N (index = number
// of primary particles, entry 0 unused and zero), C symmetric, D any matrix (zero for most
// kernels). Separability is what makes the aggregation gain a sum of convolutions (FFT,
// O(N log N)) and the loss sum a few O(N) moments mu_p = sum_j phi_p(j) n_j. The ordered part
// holds kernels that are separable on either side of the diagonal but not across it
// (|v_i - v_j| of differential sedimentation): its gain is an ordered convolution
// sum_{i+j=k, i>j}, computed exactly by divide and conquer over FFT blocks (O(N log^2 N)), its
// loss sums by prefix sums (O(N)).
//
// The basis vectors are SizeTables (model/size_table.hpp): given in full, or computed on first
// use, so that a solver whose distribution occupies small sizes never computes the large ones.
//
// Radii. Every size-dependent kernel takes the collision radius R(k) of a k-agglomerate, as a
// table (radii[k], k = 1..N) or as a function computed on first use; agglo uses the fractal law
// R(1) = r_p, R(k) = r_p (k/k_f)^(1/D_f) (gyration_radius, model/turbulent_collision.hpp;
// `--fractal-dimension --fractal-prefactor`). D_f = 3, k_f = 1 gives compact spheres of the same
// volume, R(k) = r_p k^(1/3).
//
// Kernels (Gamma in volume/time: m^3/s in SI, L0^3/T0 in agglo's dimensionless units; any
// consistent unit system works, the factories do no conversion):
// * turbulent (paper eq_gamma, Zhou, Wexler & Wang 2001 JFM 433):
//     Gamma = A (R_i + R_j)^2,  A = 2 pi <|w_r|> g (the caller's prefactor);
//     basis {1, R, R^2}, C = A [[0,0,1],[0,2,0],[1,0,0]] — exact.
// * brownian, continuum regime (Smoluchowski 1917; Friedlander, Smoke, Dust and Haze, 2nd ed.
//   2000, eq. 7.18):
//     Gamma = (2 k_B T / (3 mu)) (1/R_i + 1/R_j)(R_i + R_j)
//           = (2 k_B T / (3 mu)) (2 + R_i/R_j + R_j/R_i),
//     k_B T thermal energy (J), mu dynamic viscosity (Pa s); R is the mobility radius (taken equal
//     to the collision radius, Stokes-Einstein diffusivity k_B T/(6 pi mu R), no slip correction:
//     valid for R much larger than the gas mean free path). Equal radii give the constant kernel
//     8 k_B T/(3 mu). Basis {1, R, 1/R}, C = c [[2,0,0],[0,0,1],[0,1,0]] — exact.
// * shear, laminar (orthokinetic; Smoluchowski 1917):
//     Gamma = (4/3) G (R_i + R_j)^3,  G shear rate (1/s);
//     basis {1, R, R^2, R^3}, C = (4/3) G [[0,0,0,1],[0,0,3,0],[0,3,0,0],[1,0,0,0]] — exact.
// * saffman-turner, turbulent shear of zero-inertia particles (Saffman & Turner 1956, J. Fluid
//   Mech. 1, 16-30: collision rate 1.294 (R_i+R_j)^3 (eps/nu)^(1/2) n_i n_j, 1.294 = (8 pi/15)^(1/2)
//   from the Gaussian longitudinal velocity gradient with <(du/dx)^2> = eps/(15 nu)):
//     Gamma = (8 pi/15)^(1/2) (eps/nu)^(1/2) (R_i + R_j)^3,
//     eps dissipation rate (m^2/s^3), nu kinematic viscosity (m^2/s); same basis as `shear`.
//     Gamma(1,1) is the paper's zero-inertia kernel Gamma_0 (zero_inertia_kernel).
// * sedimentation, gravitational settling / differential sedimentation with collision efficiency
//   1 (Friedlander 2000, Sec. 7.9; Pruppacher & Klett 1997, Ch. 14):
//     Gamma = pi (R_i + R_j)^2 |v_i - v_j|,
//     v_k = k (4/3) pi r_p^3 (rho_p - rho_f) g / (6 pi mu R(k)) = (2/9) (rho_p - rho_f) g r_p^3 k / (mu R(k)),
//     the Stokes settling velocity of k primaries of radius r_p and density rho_p in a fluid of
//     density rho_f and dynamic viscosity mu under gravity g, with mobility radius R(k); for one
//     sphere (or compact spheres, D_f = 3, k_f = 1) v = (2/9)(rho_p - rho_f) g R^2 / mu.
//     Not separable across the diagonal. v_k must be monotone in k (true for D_f >= 1 with the
//     default k_f; rejected otherwise, when the velocities are computed): then |v_i - v_j| = s (v_max - v_min) with one sign s and
//     the kernel is exactly the ordered part, basis {1, R, R^2, v, R v, R^2 v}. Cost: the ordered
//     gain is O(N log^2 N) per evaluation, 6-7x the right-hand side of `turbulent` and 10x
//     (N = 1024) to 120x (N = 16384) faster than its direct sum (bench/README.md); no
//     approximation (the FFT round-off only).
// * constant: Gamma = K (Smoluchowski 1916);
// * additive: Gamma = K (i + j) (Golovin 1963), basis {1, i}, C = K [[0,1],[1,0]];
// * product (multiplicative): Gamma = K i j (McLeod 1962), basis {i}, C = [[K]].
// A sum of kernels ("brownian+turbulent") is their basis sets joined (identical basis vectors
// shared) with block coefficients: exact.
#include <cstddef>
#include <functional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "model/size_table.hpp"

namespace agglo::model {

// Pure formulas of the kernels for one pair.
double turbulent_kernel_value(double prefactor, double radius_i, double radius_j);
double brownian_kernel_value(double thermal_energy, double dynamic_viscosity, double radius_i, double radius_j);
double shear_kernel_value(double shear_rate, double radius_i, double radius_j);
double saffman_turner_kernel_value(double dissipation, double kinematic_viscosity, double radius_i, double radius_j);
double sedimentation_kernel_value(double radius_i, double radius_j, double velocity_i, double velocity_j);
// Stokes settling velocity of an agglomerate of `size` primaries (see above), signed: > 0 downwards.
double stokes_settling_velocity(double size, double primary_radius, double mobility_radius, double particle_density,
                                double fluid_density, double gravity, double dynamic_viscosity);

class SeparableKernel {
 public:
  SeparableKernel() = default;  // empty (max_size 0); the solver rejects it
  // basis[m] has max_size+1 entries (index = size, entry 0 ignored and stored as 0);
  // coefficients (C) is row-major M x M and must be symmetric; ordered_coefficients (D) is empty
  // or row-major M x M. Throws std::invalid_argument otherwise.
  SeparableKernel(std::string name, std::vector<std::vector<double>> basis, std::vector<double> coefficients,
                  std::vector<double> ordered_coefficients = {});
  // The same with basis tables (all of one max_size) that may compute their entries on first use.
  SeparableKernel(std::string name, std::vector<SizeTablePtr> basis, std::vector<double> coefficients,
                  std::vector<double> ordered_coefficients = {});

  const std::string& name() const { return name_; }
  std::size_t max_size() const { return max_size_; }
  std::size_t basis_count() const { return basis_.size(); }
  // phi_m at sizes 0..up_to (computed if needed), or 0..max_size.
  std::span<const double> basis(std::size_t m, std::size_t up_to) const { return basis_.at(m)->values(up_to); }
  std::span<const double> basis(std::size_t m) const { return basis(m, max_size_); }
  const SizeTablePtr& basis_table(std::size_t m) const { return basis_.at(m); }
  double coefficient(std::size_t m, std::size_t p) const { return coefficients_[m * basis_.size() + p]; }
  bool has_ordered_part() const { return !ordered_.empty(); }
  // D_mp (0 when there is no ordered part).
  double ordered_coefficient(std::size_t m, std::size_t p) const {
    return ordered_.empty() ? 0.0 : ordered_[m * basis_.size() + p];
  }

  // Gamma(i,j) for 1 <= i, j <= max_size.
  double operator()(std::size_t i, std::size_t j) const;

  // mu_p = sum_{j=1}^{N} phi_p(j) n_j for every basis vector; n has max_size+1 entries.
  std::vector<double> basis_moments(std::span<const double> n) const;
  // The same over sizes 1..support only (n_j = 0 above support assumed; n needs support+1 entries).
  std::vector<double> basis_moments(std::span<const double> n, std::size_t support) const;
  // lambda_k = sum_{j=1}^{N} Gamma(k,j) n_j (collision frequency of one k-agglomerate, 1/time),
  // written to lambda[1..N] (lambda[0] = 0). O(N M^2).
  void collision_frequency(std::span<const double> n, std::span<double> lambda) const;
  // The same for sizes 1..up_to only, when n_j = 0 for every j > support (support <= up_to <= N;
  // n needs support+1 entries): O(up_to M^2); lambda entries above up_to are not touched.
  void collision_frequency(std::span<const double> n, std::span<double> lambda, std::size_t support,
                           std::size_t up_to) const;
  // w_m with lambda_k = sum_m w_m phi_m(k) for every k larger than all occupied sizes, from the
  // basis moments mu of n: w = (C + D) mu.
  std::vector<double> tail_weights(std::span<const double> mu) const;

  // The same kernel multiplied by a constant (e.g. a sticking probability).
  SeparableKernel scaled(double factor) const;

 private:
  void validate();  // the coefficients and max_size, after basis_ is set

  std::string name_;
  std::size_t max_size_ = 0;
  std::vector<SizeTablePtr> basis_;
  std::vector<double> coefficients_;
  std::vector<double> ordered_;
};

// Gamma(i,j) = prefactor (R_i + R_j)^2 with radii[i] = R_g(i); radii has max_size+1 entries
// (radii[0] ignored), or come from radius(k), evaluated here for every k. prefactor =
// 2 pi <|w_r|> g > 0, radii > 0. (For tables computed on first use, make_kernel with
// KernelParameters::radius.)
SeparableKernel make_turbulent_kernel(double prefactor, std::vector<double> radii);
SeparableKernel make_turbulent_kernel(double prefactor, std::size_t max_size,
                                      const std::function<double(std::size_t)>& radius);
// Radii as a table (N+1 entries, radii[0] ignored) or as a function R(k) computed on first use
// (kept and called later, as sizes are reached: it must own what it uses).
SizeTablePtr radius_table(std::vector<double> radii);
SizeTablePtr radius_table(std::size_t max_size, std::function<double(std::size_t)> radius);
SeparableKernel make_brownian_kernel(double thermal_energy, double dynamic_viscosity, std::vector<double> radii);
SeparableKernel make_shear_kernel(double shear_rate, std::vector<double> radii);
SeparableKernel make_saffman_turner_kernel(double dissipation, double kinematic_viscosity, std::vector<double> radii);
// velocities[k] = v_k (signed, monotone in k), radii[k] = R(k); both max_size+1 entries.
SeparableKernel make_sedimentation_kernel(std::vector<double> radii, std::vector<double> velocities);
SeparableKernel make_constant_kernel(double scale, std::size_t max_size);
SeparableKernel make_additive_kernel(double scale, std::size_t max_size);
SeparableKernel make_product_kernel(double scale, std::size_t max_size);
// Gamma = sum of the given kernels (same max_size); named "a+b+...".
SeparableKernel sum_kernels(const std::vector<SeparableKernel>& kernels);

// Physical inputs of the standard kernels, in one consistent unit system (SI, or agglo's
// dimensionless units: thermal energy in M0 L0^2/T0^2, viscosities in M0/(L0 T0) and L0 U0, ...).
struct KernelPhysics {
  double thermal_energy = 0.0;       // k_B T                       (brownian)
  double dynamic_viscosity = 0.0;    // mu                          (brownian, sedimentation)
  double kinematic_viscosity = 0.0;  // nu                          (saffman-turner)
  double dissipation = 0.0;          // epsilon                     (saffman-turner)
  double shear_rate = 0.0;           // G                           (shear)
  double gravity = 0.0;              // g                           (sedimentation)
  double primary_radius = 0.0;       // r_p                         (sedimentation)
  double particle_density = 0.0;     // rho_p                       (sedimentation)
  double fluid_density = 0.0;        // rho_f                       (sedimentation)
};

// Registry: keyword -> factory (docs/design.md §5 `--kernel`): turbulent, brownian, shear,
// saffman-turner, sedimentation, constant, additive, product.
struct KernelParameters {
  std::size_t max_size = 0;
  double scale = 1.0;                 // K of constant, additive, product
  double turbulent_prefactor = 0.0;   // 2 pi <|w_r|> g of turbulent
  // R(k) for every size-dependent kernel: a table of max_size+1 entries, or (when the table is
  // empty) a function computed on first use — the choice for large max_size; it is kept in the
  // kernel and called as sizes are reached, so it must own (capture by value) what it uses.
  std::vector<double> radii;
  std::function<double(std::size_t)> radius;
  KernelPhysics physics;              // brownian, shear, saffman-turner, sedimentation
};
// `keyword` is one registry keyword or several joined by '+' (each at most once), e.g.
// "brownian+turbulent": the sum of those kernels.
SeparableKernel make_kernel(std::string_view keyword, const KernelParameters& parameters);
std::vector<std::string> kernel_keywords();
// The keywords of a kernel expression "a+b+..."; throws std::invalid_argument naming the first
// unknown or repeated one and listing the allowed keywords.
std::vector<std::string> parse_kernel_expression(std::string_view expression);

}  // namespace agglo::model
