#include "model/breakage_fraction.hpp"

#include <gsl/gsl_errno.h>
#include <gsl/gsl_integration.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <stdexcept>
#include <string>

namespace agglo::model {

namespace {
struct Integrand {
  const ImpactVelocityDistribution* pc;
  const TransferFunction* psi;
};

double integrand(double v, void* params) {
  const auto* p = static_cast<const Integrand*>(params);
  return p->pc->pdf(v) * (*p->psi)(v);
}
}  // namespace

QuadratureReport breakage_fraction(const ImpactVelocityDistribution& pc, const TransferFunction& psi,
                                   double rel_tolerance) {
  constexpr std::size_t workspace_size = 1000;
  std::unique_ptr<gsl_integration_workspace, decltype(&gsl_integration_workspace_free)> workspace(
      gsl_integration_workspace_alloc(workspace_size), &gsl_integration_workspace_free);
  Integrand params{&pc, &psi};
  gsl_function f{&integrand, &params};
  const auto old_handler = gsl_set_error_handler_off();
  double value = 0.0, error = 0.0;
  // psi has kinks at v_C1 and v_C2: integrate the linear ramp on its own interval.
  const int status = gsl_integration_qags(&f, psi.vc1(), psi.vc2(), 0.0, rel_tolerance, workspace_size,
                                          workspace.get(), &value, &error);
  gsl_set_error_handler(old_handler);
  if (status != GSL_SUCCESS && status != GSL_EROUND)
    throw std::runtime_error(std::string("breakage-fraction quadrature failed: ") + gsl_strerror(status));
  // psi = 1 above v_C2: the remaining probability is the survival function there.
  return {value + pc.survival(psi.vc2()), error};
}

double breakage_fraction(const TabulatedImpactVelocity& pc, const TransferFunction& psi) {
  const auto& e = pc.edges();
  const auto& d = pc.densities();
  const double v1 = psi.vc1(), v2 = psi.vc2(), s = psi.slope();
  double total = 0.0;
  for (std::size_t i = 0; i < d.size(); ++i) {
    const double a = e[i], b = e[i + 1];
    // ramp part on [max(a,v1), min(b,v2)]
    const double lo = std::max(a, v1), hi = std::min(b, v2);
    if (hi > lo) total += d[i] * s * (0.5 * (hi * hi - lo * lo) - v1 * (hi - lo));
    // plateau part on [max(a,v2), b]
    const double plo = std::max(a, v2);
    if (b > plo) total += d[i] * (b - plo);
  }
  return total;
}

double breakage_fraction_exponential(double b, const TransferFunction& psi) {
  if (!(b > 0.0)) throw std::invalid_argument("exponential P_C scale must be > 0");
  return b * psi.slope() * (std::exp(-psi.vc1() / b) - std::exp(-psi.vc2() / b));
}

}  // namespace agglo::model
