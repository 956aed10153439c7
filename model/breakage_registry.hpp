#pragma once
// Breakage-rate laws of a prediction by keyword (`agglo predict --breakage`, docs/design.md §5),
// the way kernels (model/kernel.hpp) and fragment distributions (model/fragment.hpp) are chosen.
// Rates per agglomerate in 1/T0; the formulas themselves are in model/breakage_laws.hpp.
//
//   none       f_br(k) = 0.
//   collision  f_br(k) = Psi lambda_k for k >= 2 (paper eq_col), lambda_k = sum_j Gamma(k,j) n_j,
//              Psi = int P_C(v_n) psi(v_n) dv_n (eq_Psi) with psi(v_n) from eq_psi_fitting at the
//              run's Ad (or Psi given, --breakage-fraction).
//   empirical  doublets: f_br(2) = 86 e^{-0.12 Ad_n} r_p^3 n(1)/tau_k (eq_fbr_vs_adn), written as
//              the fraction Psi_2 = f_br(2)/(Gamma(1,2) n(1)) of their collisions (capped at 1);
//              A >= 3: f_br(A) = G (zeta(Ad_n) A + chi), zeta = 0.012 Ad_n^-0.81 (eq_fbr_vs_A);
//              constants from the calibration.
//   linear     f_br(k) = s (k - 1), s = --breakage-scale (verification law, exact solutions).
//
// A law fills the breakage terms of PredictionSetup::problem (collision_breakage_fraction, its
// per-size form, fixed_breakage_rate) and says where its Psi came from. Adding one: its formula
// in model/breakage_laws.hpp, a function and one row of the table in model/breakage_registry.cpp.
#include <cstddef>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace agglo::model {

struct PredictionInputs;
struct PredictionSetup;
class ImpactVelocityDistribution;

// The law reads the inputs, the collision statistics P_C(v_n) and the set-up derived so far
// (flow groups, Ad_n, the kernel) and writes its terms into the set-up.
using BreakageLawFunction = void (*)(const PredictionInputs& inputs, const ImpactVelocityDistribution& impact_velocity,
                                     PredictionSetup& setup);

struct BreakageLawEntry {
  std::string_view keyword;
  BreakageLawFunction apply;
};

// The registry, in the order the keywords are listed to users.
std::span<const BreakageLawEntry> breakage_law_registry();
std::vector<std::string> breakage_law_keywords();

// Applies the law named by inputs.breakage; std::invalid_argument naming the allowed keywords
// for an unknown one, or for bad parameters of the law.
void apply_breakage_law(const PredictionInputs& inputs, const ImpactVelocityDistribution& impact_velocity,
                        PredictionSetup& setup);

// The per-size fixed breakage rates of the set-up's problem (N+1 entries, index = size),
// created zero on first use: laws that need none leave the table empty (nothing costs O(N)).
std::vector<double>& fixed_breakage_rates(PredictionSetup& setup, std::size_t max_size);

}  // namespace agglo::model
