// Psi = int P_C psi dv (eq_Psi) by quadrature against closed forms.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include "model/breakage_fraction.hpp"

using namespace agglo::model;

TEST(BreakageFraction, ExponentialPdfClosedForm) {
  // P_C = exp(-v/b)/b with the piecewise-linear psi:  Psi = b s (e^{-v1/b} - e^{-v2/b}).
  for (double ad : {0.64, 1.3, 6.4, 12.0}) {
    const auto psi = TransferFunction::from_laws(ad, SlopeLaw{}, OnsetVelocityLaw{});
    for (double rms : {0.05, 0.26, 0.8}) {
      const ExponentialImpactVelocity pc(rms);
      const double exact = breakage_fraction_exponential(pc.scale(), psi);
      const auto q = breakage_fraction(pc, psi);
      EXPECT_NEAR(q.value, exact, 1e-10 * exact + 1e-15) << "Ad=" << ad << " rms=" << rms;
    }
  }
  // Hand-computed: b = 0.1, v1 = 0.05, v2 = 0.25 (s = 5): Psi = 0.5 (e^-0.5 - e^-2.5).
  const TransferFunction psi(0.05, 5.0);
  EXPECT_NEAR(breakage_fraction_exponential(0.1, psi), 0.5 * (std::exp(-0.5) - std::exp(-2.5)), 1e-15);
}

TEST(BreakageFraction, RayleighAgainstSurvivalIntegral) {
  // Psi = s int_{v1}^{v2} S(v) dv with S = exp(-v^2/(2 sigma^2)): an erf closed form.
  const double rms = 0.262, sigma = rms / std::sqrt(2.0);
  const TransferFunction psi(0.03, 1.5);
  const double a = psi.vc1() / (std::sqrt(2.0) * sigma), b = psi.vc2() / (std::sqrt(2.0) * sigma);
  const double exact = psi.slope() * sigma * std::sqrt(M_PI / 2.0) * (std::erf(b) - std::erf(a));
  EXPECT_NEAR(breakage_fraction(RayleighImpactVelocity(rms), psi).value, exact, 1e-11);
}

TEST(BreakageFraction, Gamma2AgainstSurvivalIntegral) {
  // S(v) = (1 + v/b) e^{-v/b};  int S = -b (2 + v/b) e^{-v/b}.
  const double rms = 0.3, b = rms / std::sqrt(6.0);
  const TransferFunction psi(0.02, 3.0);
  auto primitive = [&](double v) { return -b * (2.0 + v / b) * std::exp(-v / b); };
  const double exact = psi.slope() * (primitive(psi.vc2()) - primitive(psi.vc1()));
  EXPECT_NEAR(breakage_fraction(Gamma2ImpactVelocity(rms), psi).value, exact, 1e-11);
}

TEST(BreakageFraction, LimitsOfTheTransferFunction) {
  const RayleighImpactVelocity pc(0.2);
  // A very steep psi is a step at v_C1: Psi -> S(v_C1) (critical-velocity model, Kellogg et al. 2017).
  // The ramp of width 1e-6 lowers it by pdf(v_C1) * width / 2 = 2.1e-6.
  const TransferFunction step(0.15, 1e6);
  EXPECT_NEAR(breakage_fraction(pc, step).value, pc.survival(0.15) - 0.5e-6 * pc.pdf(0.15), 1e-9);
  // v_C1 far above every impact: no breakage.
  EXPECT_LT(breakage_fraction(pc, TransferFunction(5.0, 1.0)).value, 1e-100);
}

TEST(BreakageFraction, HistogramIsIntegratedExactly) {
  // Uniform density on [0, 1): Psi = int_{v1}^{v2} s (v - v1) dv + (1 - v2) = (v2 - v1)/2 + 1 - v2.
  const TabulatedImpactVelocity pc({0.0, 0.25, 0.5, 0.75, 1.0}, {3.0, 3.0, 3.0, 3.0});
  const TransferFunction psi(0.1, 2.5);  // v2 = 0.5
  EXPECT_NEAR(breakage_fraction(pc, psi), 0.2 + 0.5, 1e-15);
  EXPECT_NEAR(pc.rms(), std::sqrt(1.0 / 3.0), 1e-15);
  // The generic quadrature path on the same histogram agrees (psi kinks fall on bin interiors).
  EXPECT_NEAR(breakage_fraction(static_cast<const ImpactVelocityDistribution&>(pc), psi).value, 0.7, 1e-8);
}

TEST(BreakageFraction, HistogramFromCsvWithCountsAndClasses) {
  const std::string path = ::testing::TempDir() + "/pc_counts.csv";
  {
    std::ofstream out(path);
    out << "class,v_lo,v_hi,count\n"
        << "singlet-doublet,0,0.5,10\n"
        << "singlet-doublet,0.5,1.0,30\n"
        << "singlet-singlet,0,0.5,1000\n";
  }
  const auto pc = TabulatedImpactVelocity::read_csv(path, "singlet-doublet");
  ASSERT_EQ(pc.densities().size(), 2u);
  EXPECT_NEAR(pc.densities()[0], 0.5, 1e-15);
  EXPECT_NEAR(pc.densities()[1], 1.5, 1e-15);
  EXPECT_NEAR(pc.survival(0.5), 0.75, 1e-15);

  const std::string empty = ::testing::TempDir() + "/pc_empty.csv";
  {
    std::ofstream out(empty);
    out << "v_lo,v_hi,pdf\n0,0.5,0\n0.5,1,0\n";
  }
  EXPECT_THROW(TabulatedImpactVelocity::read_csv(empty), std::invalid_argument);
  EXPECT_THROW(TabulatedImpactVelocity::read_csv(::testing::TempDir() + "/does_not_exist.csv"), std::invalid_argument);
}

// Found by fuzzing the reader: bins whose edges are finite but whose second moment overflows gave an
// infinite rms velocity (and with it an infinite Ad_n downstream).
TEST(BreakageFraction, HistogramWhoseRmsOverflowsIsRefused) {
  EXPECT_THROW(TabulatedImpactVelocity({0.0, 1e100, 1e200}, {1e-300, 1e-300}), std::invalid_argument);
  std::istringstream in("v_lo,v_hi,pdf\n0,0.1,1\n0.1,1e200,1e-300\n");
  EXPECT_THROW(TabulatedImpactVelocity::read_csv(in, "overflow.csv"), std::invalid_argument);
  const TabulatedImpactVelocity fine({0.0, 1e100}, {1e-100});  // rms 1e100 / sqrt(3): representable
  EXPECT_NEAR(fine.rms() / 1e100, 1.0 / std::sqrt(3.0), 1e-12);
}
