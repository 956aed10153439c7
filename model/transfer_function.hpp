#pragma once
// Transfer function psi(v_n): the probability that a singlet-doublet collision with normal impact
// velocity v_n breaks the doublet (paper eq_pdfbrk, eq_psi_fitting).
//
//   psi(v_n) = 0                                for v_n < v_C1
//            = (v_n - v_C1) / (v_C2 - v_C1)     for v_C1 <= v_n <= v_C2
//            = 1                                for v_n > v_C2            (eq_psi_fitting)
//
// with the fitted laws of the paper (Sec. 3.2, figure fig_transformation b, c):
//   (v_C2 - v_C1)^-1 = -A ln(Ad / Ad_0),   A = 2.1, Ad_0 = 13        (eq_slopad_fitting)
//   v_C1 = a Ad^p,                          a = 7.4e-4, p = 2
// Velocities are in units of U0 = 10 m/s. The slope law is only meaningful for Ad < Ad_0 = 13
// (the slope reaches zero there): outside it the laws throw std::domain_error saying so.
#include <cmath>

#include "model/paper_constants.hpp"

namespace agglo::model {

// Pure formula: psi for given breakpoints v_C1 and slope 1/(v_C2 - v_C1) (> 0).
double transfer_function(double impact_velocity, double vc1, double slope);

// (v_C2 - v_C1)^-1 = -coefficient * ln(Ad / reference_adhesion)   (eq_slopad_fitting)
struct SlopeLaw {
  double coefficient = paper::slope_coefficient;
  double reference_adhesion = paper::slope_reference_adhesion;
  double operator()(double adhesion) const;  // throws std::domain_error for Ad >= reference
  // -a ln(Ad/Ad_0) at any Ad > 0: <= 0 from Ad_0 on, where the law leaves no ramp (no breakage).
  double extended(double adhesion) const { return -coefficient * std::log(adhesion / reference_adhesion); }
};

// v_C1 = prefactor * Ad^exponent
struct OnsetVelocityLaw {
  double prefactor = paper::onset_prefactor;
  double exponent = paper::onset_exponent;
  double operator()(double adhesion) const;
};

// psi(v_n) at one adhesion number, with its breakpoints.
class TransferFunction {
 public:
  TransferFunction(double vc1, double slope);  // slope = 1/(v_C2 - v_C1) > 0, vc1 >= 0
  static TransferFunction from_laws(double adhesion, const SlopeLaw& slope, const OnsetVelocityLaw& onset);

  double operator()(double impact_velocity) const { return transfer_function(impact_velocity, vc1_, slope_); }
  double vc1() const { return vc1_; }
  double vc2() const { return vc1_ + 1.0 / slope_; }
  double slope() const { return slope_; }

 private:
  double vc1_;
  double slope_;
};

}  // namespace agglo::model
