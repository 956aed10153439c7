#pragma once
// Breakage-rate laws f_br(A) (rate per agglomerate, units 1/T0) and their comparison.
#include <cstddef>

#include "model/paper_constants.hpp"

namespace agglo::model {

// Mechanistic collision-induced rate (paper eq_col): f_br(i) = Psi * sum_j Gamma(i,j) n(j).
// `collision_frequency` is sum_j Gamma(i,j) n(j) (1/T0).
double collision_breakage_rate(double breakage_fraction, double collision_frequency);

// Doublet breakage, empirical (paper eq_fbr_vs_adn):
//   f_br(2) tau_k / (r_p^3 n(1)) = C exp(-k Ad_n),  C = 86, k = 0.12.
struct DoubletBreakageLaw {
  double prefactor = paper::doublet_breakage_prefactor;
  double exponent = paper::doublet_breakage_exponent;
  // Normalised rate f_br(2) tau_k/(r_p^3 n(1)).
  double normalised(double impact_adhesion) const;
  // f_br(2) for singlet number density n1 (1/L0^3), radius r_p (L0), tau_k (T0).
  double rate(double impact_adhesion, double radius, double singlet_density, double kolmogorov_time) const;
};

// Size dependence, empirical (paper eq_fbr_vs_A): f_br(A)/G = zeta(Ad_n) A + chi, A >= 2,
// zeta = a Ad_n^b with a = 0.012, b = -0.81 (figure fig_sizeeffect d). The paper does not report
// the intercept chi; it is a parameter (default 0). G = mean shear rate = 1/tau_k.
struct SizeBreakageLaw {
  double zeta_prefactor = paper::zeta_prefactor;
  double zeta_exponent = paper::zeta_exponent;
  double intercept = 0.0;
  double zeta(double impact_adhesion) const;
  double rate(std::size_t size, double impact_adhesion, double shear_rate) const;  // 0 for size 1; never < 0
};

// Shear-induced breakage of doublets (paper eq_fbr_sh, after Bonanno/Babler et al.):
//   f_sh = (k_f / tau_k) exp(-alpha N),   N = F_C / (6 pi mu r_p^2 G_eff),  F_C = 3 pi gamma R,
// R = r_p/2 for equal spheres, so N = gamma/(4 mu r_p G_eff) = Ad_sh/4.
// alpha = 4.8 for N < 0.5 and 1.8 for N > 1.5; between the two the exponent alpha*N is
// interpolated linearly in N (from 2.4 to 2.7), which keeps it continuous and increasing (the
// paper gives no value there; interpolating alpha itself would make the rate non-monotone).
struct ShearBreakageLaw {
  double prefactor = 1.0;  // k_f, "of order unity"
  double alpha_low = paper::shear_alpha_low;
  double alpha_high = paper::shear_alpha_high;
  double low_limit = paper::shear_bond_number_low;
  double high_limit = paper::shear_bond_number_high;
  double alpha(double bond_number) const;
  double rate(double bond_number, double kolmogorov_time) const;
};
// N = F_C/(6 pi mu r_p^2 G_eff) for a bond between two equal spheres.
double shear_bond_number(double surface_energy, double radius, double viscosity, double effective_shear_rate);

// Ratio of shear-induced to collision-induced breakage, paper eq_fbr_ratio:
//   f_sh/f_co ~ phi^-1 exp(-0.25 alpha Ad_sh) / exp(-0.12 Ad_n).
double shear_to_collision_breakage_ratio(double volume_fraction, double alpha, double shear_adhesion,
                                         double impact_adhesion,
                                         double collision_exponent = paper::doublet_breakage_exponent);
// log10 of the same ratio, which stays finite where the ratio itself under- or overflows
// (Ad_sh is in the thousands for the paper's particles).
double log10_shear_to_collision_breakage_ratio(double volume_fraction, double alpha, double shear_adhesion,
                                               double impact_adhesion,
                                               double collision_exponent = paper::doublet_breakage_exponent);

// Verification law (docs/design.md §5, --breakage linear): f_br(k) = s (k - 1).
double linear_breakage_rate(std::size_t size, double scale);

}  // namespace agglo::model
