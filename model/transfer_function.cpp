#include "model/transfer_function.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace agglo::model {

double transfer_function(double v, double vc1, double slope) {
  if (v <= vc1) return 0.0;
  const double linear = (v - vc1) * slope;
  return linear < 1.0 ? linear : 1.0;
}

double SlopeLaw::operator()(double adhesion) const {
  if (!(adhesion > 0.0)) {
    std::ostringstream m;
    m << "adhesion number Ad = " << adhesion << ": the transfer-function slope law needs Ad > 0";
    throw std::domain_error(m.str());
  }
  if (adhesion >= reference_adhesion) {
    std::ostringstream m;
    m << "adhesion number Ad = " << adhesion << " is outside the range of the transfer-function fit "
      << "(eq_slopad_fitting, (v_C2 - v_C1)^-1 = -" << coefficient << " ln(Ad/" << reference_adhesion
      << ")): the fit is only meaningful for Ad < " << reference_adhesion
      << "; supply a calibration that covers it or fix the breakage fraction with --breakage-fraction";
    throw std::domain_error(m.str());
  }
  return extended(adhesion);
}

double OnsetVelocityLaw::operator()(double adhesion) const {
  if (!(adhesion >= 0.0)) throw std::domain_error("adhesion number must be >= 0 for the v_C1 law");
  return prefactor * std::pow(adhesion, exponent);
}

TransferFunction::TransferFunction(double vc1, double slope) : vc1_(vc1), slope_(slope) {
  if (!(vc1 >= 0.0) || !std::isfinite(vc1)) {
    std::ostringstream m;
    m << "v_C1 = " << vc1 << " is not allowed: must be finite and >= 0";
    throw std::invalid_argument(m.str());
  }
  if (!(slope > 0.0)) {
    std::ostringstream m;
    m << "transfer-function slope 1/(v_C2 - v_C1) = " << slope << " is not allowed: must be > 0";
    throw std::invalid_argument(m.str());
  }
}

TransferFunction TransferFunction::from_laws(double adhesion, const SlopeLaw& slope, const OnsetVelocityLaw& onset) {
  return TransferFunction(onset(adhesion), slope(adhesion));
}

}  // namespace agglo::model
