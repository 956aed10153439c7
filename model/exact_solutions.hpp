#pragma once
// Closed-form solutions of the discrete population balance (model/population_balance.hpp, with its
// 1/2 convention for the gain), used by the tests and by `agglo validate`. Monodisperse start
// n_k(0) = n0 delta_{k1} unless stated. Factorials through log-gamma (std::lgamma).
//
// * constant kernel Gamma = K (Smoluchowski 1916, Phys. Z. 17, 557), tau = K n0 t / 2:
//     n_k = n0 tau^(k-1) / (1+tau)^(k+1),  M0 = n0/(1+tau),  M2 = n0 (1 + 2 tau).
// * additive kernel Gamma = K (i+j) (Golovin 1963, Izv. Geophys. Ser. 5, 482; discrete form as in
//   Aldous 1999, Bernoulli 5, 3, eq. for the additive coalescent), T = 1 - exp(-K n0 t):
//     n_k = n0 (1-T) (k T)^(k-1) exp(-k T) / k!,  M0 = n0 exp(-K n0 t),  M2 = n0 exp(2 K n0 t).
// * product kernel Gamma = K i j before gelation (McLeod 1962, Quart. J. Math. 13, 119; Ziff,
//   Ernst & Hendriks 1983, J. Phys. A 16, 2293), tau = K n0 t < 1:
//     n_k = n0 k^(k-2) tau^(k-1) exp(-k tau) / k!,  M2 = n0/(1-tau).
// * pure breakage, f_br(k) = s (k-1), uniform binary fragments (random scission: every bond breaks
//   independently at rate s; Montroll & Simha 1940, J. Chem. Phys. 8, 721; Ziff & McGrady 1985,
//   J. Phys. A 18, 3027), start n_L(0) = n0, p = 1 - exp(-s t):
//     n_k = n0 (1-p)^(k-1) [2 p + (L-k-1) p^2]  (k < L),   n_L = n0 (1-p)^(L-1).
// * any binary fragments with f_br(k) = s (k-1), any start: dM0/dt = s (M1 - M0), so
//     M0(t) = M1 - (M1 - M0(0)) exp(-s t).
// * constant aggregation K + linear breakage s (k-1) with uniform binary fragments (reversible
//   polymerisation, Blatz & Tobolsky 1945, J. Phys. Chem. 49, 77): detailed balance gives the
//   equilibrium n_k = (2s/K) x^k with x/(1-x)^2 = K M1 / (2 s) (x in (0,1)); and the number
//   density obeys the closed Riccati equation dM0/dt = -K M0^2/2 + s (M1 - M0), solved in closed
//   form by constant_linear_number_density.
#include <cstddef>
#include <functional>
#include <vector>

namespace agglo::model {

double constant_kernel_solution(std::size_t k, double t, double scale, double n0);
double constant_kernel_number_density(double t, double scale, double n0);
double constant_kernel_second_moment(double t, double scale, double n0);

double additive_kernel_solution(std::size_t k, double t, double scale, double n0);
double additive_kernel_number_density(double t, double scale, double n0);
double additive_kernel_second_moment(double t, double scale, double n0);

// Throws std::invalid_argument at or beyond the gel time t = 1/(K n0).
double product_kernel_solution(std::size_t k, double t, double scale, double n0);
double product_kernel_second_moment(double t, double scale, double n0);

double random_scission_solution(std::size_t k, double t, double rate_scale, std::size_t initial_size, double n0);
double binary_linear_breakage_number_density(double t, double rate_scale, double m0_initial, double m1);

// x of the Blatz-Tobolsky equilibrium and the equilibrium n_k.
double reversible_polymerization_ratio(double aggregation_scale, double rate_scale, double m1);
double reversible_polymerization_equilibrium(std::size_t k, double aggregation_scale, double rate_scale, double m1);
double constant_linear_number_density(double t, double aggregation_scale, double rate_scale,
                                      double m0_initial, double m1);

// v[k] = f(k) for k = 1..max_size, v[0] = 0.
std::vector<double> tabulate_distribution(std::size_t max_size, const std::function<double(std::size_t)>& f);

}  // namespace agglo::model
