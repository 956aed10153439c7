#pragma once
// Turbulent collision statistics that feed the collision kernel (paper eq_gamma, Sec. 3.2):
//   Gamma(i,j) = 2 pi R_ij^2 <|w_r|> g(R_ij),   R_ij = R_g(i) + R_g(j).
//
// * Gamma_0(1,1) = (8 pi epsilon / (15 nu))^(1/2) (2 r_p)^3: zero-inertia kernel
//   (Saffman & Turner 1956, JFM 1), units L0^3/T0.
// * Gamma(1,1)/Gamma_0 versus St: the paper's measured values 7.0, 10.2, 11.1, 11.0 at
//   St = 1.4, 2.9, 5.8, 12 (Sec. 3.2), interpolated linearly in ln St; held at the last value
//   above St = 12; for St < 1.4 linear in St down to Gamma/Gamma_0 = 1 at St = 0 (the paper:
//   "increase from 1 to ~10 as St increases from 0 to ~1"; outside the calibrated range, flagged).
//   With <|w_r|> g taken independent of size (as the paper does), 2 pi <|w_r|> g = Gamma(1,1)/(2 r_p)^2.
// * Gyration radius R_g(1) = r_p, R_g(i) = r_p (i/k_f)^(1/D_f) for i >= 2 (docs/design.md §4). Default
//   D_f = 1.8, k_f = 1.3: R_g(2) = 1.27 r_p, the exact gyration radius of two touching spheres
//   being sqrt(8/5) r_p = 1.265 r_p.
// * vbar_n(St) = sqrt(<v_n^2>) at collision, in units of u'. The paper reports it at St = 5.8 only,
//   through Ad_n/Ad = (u'/vbar_n)^2 = 7.3/6.4 (figure fig_nevent1 and the run list), i.e.
//   vbar_n = 0.936 u'. The built-in model scales it to the other Stokes numbers with
//   Gamma(1,1)/Gamma_0, i.e. it assumes that the contact RDF g does not change with St over
//   1.4 <= St <= 12. This is an assumption of ours, not a result of the paper; note that taking
//   <|w_r|> = vbar_n literally (paper, below eq_gamma) gives g = Gamma(1,1)/(2 pi (2 r_p)^2 vbar_n)
//   = 0.57 at St = 5.8, so vbar_n is better read as an impact-velocity scale than as <|w_r|>.
//   Below St = 1.4 the table is an extrapolation (flagged as such by build_prediction); give
//   --mean-impact-velocity there. `agglo calibrate` replaces the table with measured values.
#include <string>
#include <vector>

#include "model/paper_constants.hpp"
#include "model/units.hpp"

namespace agglo::model {

// Gamma_0(1,1) = (8 pi eps/(15 nu))^(1/2) (2 r_p)^3.
double zero_inertia_kernel(double radius, const FlowConditions& flow);

// Gyration radius of an agglomerate of `size` primary particles.
double gyration_radius(std::size_t size, double radius, double fractal_dimension, double fractal_prefactor);

// The collision radius of an agglomerate in the kernel, R(1) = r_p, R(i) = r_p (i/k_f)^(1/D_f)
// (gyration_radius). The paper's R_ij = R_g(i) + R_g(j) with agglo's D_f = 1.8, k_f = 1.3 is the
// default; `agglo calibrate` fits k_f from the measured S_12 (model/fitting_calibration.hpp).
struct CollisionRadiusLaw {
  double fractal_dimension = paper::fractal_dimension;  // D_f, dimensionless, in (0, 3]
  double fractal_prefactor = paper::fractal_prefactor;  // k_f, dimensionless, > 0
  double radius(std::size_t size, double primary_radius) const {
    return gyration_radius(size, primary_radius, fractal_dimension, fractal_prefactor);
  }
  void validate() const;  // std::invalid_argument naming the bad field
};

// S_12 = Gamma(1,2)/Gamma(1,1) of Gamma(i,j) ∝ R_ij^2, R_ij = R(i) + R(j) (eq_gamma with <|w_r|> g
// independent of size): S_12 = ((1 + (2/k_f)^(1/D_f))/2)^2, dimensionless. 1.29 for D_f = 1.8,
// k_f = 1.3.
double singlet_doublet_ratio(double fractal_dimension, double fractal_prefactor);
// Its inverse in k_f at fixed D_f: the prefactor whose doublet radius R(2) = r_p (2 sqrt(S_12) - 1)
// gives S_12, k_f = 2 (2 sqrt(S_12) - 1)^(-D_f). S_12 must be > 1 (R(2) > r_p).
double prefactor_for_singlet_doublet_ratio(double singlet_doublet_ratio, double fractal_dimension);

// A table y(St) interpolated linearly in ln St, constant above the last point, and linear in St
// from (0, value_at_zero) to the first point below it.
class StokesTable {
 public:
  StokesTable(std::vector<double> stokes, std::vector<double> values, double value_at_zero);
  double operator()(double stokes) const;
  bool covers(double stokes) const {  // with a round-off margin at the ends
    return stokes >= stokes_.front() * (1 - 1e-9) && stokes <= stokes_.back() * (1 + 1e-9);
  }
  const std::vector<double>& stokes() const { return stokes_; }
  const std::vector<double>& values() const { return values_; }
  double value_at_zero() const { return zero_; }

 private:
  std::vector<double> stokes_, values_;
  double zero_;
};

// The paper's Gamma(1,1)/Gamma_0 table (value 1 at St = 0).
StokesTable paper_kernel_ratio_table();

// Gamma(1,1) against the primary radius at fixed St (fig_rpnpscaling and the text below it): "for
// inertial particles (St >> 1) the approaching velocity of colliding particles is decorrelated from
// the local fluid gradient ... the r_p^2 scaling enters Gamma(1,1) through the effective collision
// area", Gamma(1,1) ∝ r_p^beta with beta = 2 (paper::kernel_radius_exponent), measured at
// St = 2.9-12 for r_p = 0.005-0.015 (below the Kolmogorov length; the paper says it may not hold for
// particles much larger than it). With an approach velocity that scales with u' (not with the
// shear across the pair, r_p/tau_eta, as Gamma_0's does), the ratio to Gamma_0 ∝ r_p^3/tau_eta
// goes with X = u' tau_eta / r_p (the distance swept at u' in a Kolmogorov time, in radii):
//   Gamma(1,1)/Gamma_0 (St, X) = [Gamma(1,1)/Gamma_0](St at X_0) (X / X_0)^(3 - beta),
// X_0 = u'_0 tau_eta,0 / r_p,0 of the flow and radius the table was measured at (the paper's:
// 0.28 * 0.309 / 0.01 = 8.64). At the table's flow this is the paper's r_p^beta at fixed St; X
// carrying u' tau_eta as well is agglo's reading of the paper's argument (a flow other than the
// table's also changes the ratio through u'/u_eta). `agglo calibrate` fits beta from runs at one
// point that differ in r_p. Dimensionless; radii and lengths in L0.
double kernel_ratio_sweep_factor(double sweep_ratio, double reference_sweep_ratio, double exponent);
struct KernelRadiusScaling {
  double reference_radius = paper::reference_radius;  // r_p,0 of the Gamma(1,1)/Gamma_0 table, L0, > 0
  double reference_sweep = paper_sweep_length();       // u'_0 tau_eta,0 of the table's flow, L0, > 0
  double exponent = paper::kernel_radius_exponent;     // beta, dimensionless, in [0, 4]
  // (X/X_0)^(3 - beta) for particles of radius r_p in a flow of u' tau_eta = sweep.
  double factor(double radius, double sweep) const;
  void validate() const;  // std::invalid_argument naming the bad field
  static double paper_sweep_length();  // u' tau_eta of the paper's flow (Sec. 2.3)
};
// vbar_n / u' built from the kernel table anchored at the paper's St = 5.8 value (see above).
StokesTable paper_mean_impact_velocity_table();

}  // namespace agglo::model
