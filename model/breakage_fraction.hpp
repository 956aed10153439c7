#pragma once
// Breakage fraction Psi = int_0^inf P_C(v_n) psi(v_n) dv_n   (paper eq_Psi).
//
// The analytic path integrates P_C psi over the ramp [v_C1, v_C2] with GSL's adaptive
// Gauss-Kronrod (QAGS) and adds the survival function S(v_C2) for the plateau psi = 1. Tabulated
// histograms are integrated exactly bin by bin. Integrating by parts gives the equivalent
//   Psi = slope * int_{v_C1}^{v_C2} S(v) dv,
// which the tests use as an independent closed form. Dimensionless (a probability).
#include "model/impact_velocity.hpp"
#include "model/transfer_function.hpp"

namespace agglo::model {

struct QuadratureReport {
  double value = 0.0;
  double abs_error = 0.0;  // GSL's error estimate (0 for exact paths)
};

// Direct quadrature of P_C * psi over [0, inf) (GSL QAGS on [0, v_C2] plus the tail S(v_C2)).
QuadratureReport breakage_fraction(const ImpactVelocityDistribution& pc, const TransferFunction& psi,
                                   double rel_tolerance = 1e-10);
// Exact piecewise integration for a histogram.
double breakage_fraction(const TabulatedImpactVelocity& pc, const TransferFunction& psi);

// Closed form for the exponential P_C(v) = exp(-v/b)/b:  Psi = b * slope * (exp(-v_C1/b) - exp(-v_C2/b)).
double breakage_fraction_exponential(double scale, const TransferFunction& psi);

}  // namespace agglo::model
