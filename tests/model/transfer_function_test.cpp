// psi(v_n) (eq_psi_fitting) and its fitted laws (eq_slopad_fitting, v_C1 = 7.4e-4 Ad^2).
#include <gtest/gtest.h>

#include <cmath>

#include "model/transfer_function.hpp"

using namespace agglo::model;

TEST(TransferFunction, PiecewiseLinearShape) {
  const TransferFunction psi(0.1, 2.0);  // v_C2 = 0.6
  EXPECT_DOUBLE_EQ(psi.vc2(), 0.6);
  EXPECT_EQ(psi(0.0), 0.0);
  EXPECT_EQ(psi(0.1), 0.0);
  EXPECT_DOUBLE_EQ(psi(0.35), 0.5);
  EXPECT_DOUBLE_EQ(psi(0.6), 1.0);
  EXPECT_EQ(psi(5.0), 1.0);
}

TEST(TransferFunction, PaperLawsAtPaperAdhesionNumbers) {
  const SlopeLaw slope;
  const OnsetVelocityLaw onset;
  // (v_C2 - v_C1)^-1 = -2.1 ln(Ad/13)
  EXPECT_NEAR(slope(1.3), 2.1 * std::log(10.0), 1e-12);
  EXPECT_NEAR(slope(6.4), -2.1 * std::log(6.4 / 13.0), 1e-12);
  EXPECT_NEAR(onset(6.4), 7.4e-4 * 6.4 * 6.4, 1e-15);
  const auto psi = TransferFunction::from_laws(12.0, slope, onset);
  EXPECT_NEAR(psi.vc1(), 7.4e-4 * 144.0, 1e-15);
  EXPECT_NEAR(psi.vc2() - psi.vc1(), 1.0 / (-2.1 * std::log(12.0 / 13.0)), 1e-12);
  // The slope diverges as Ad -> 0: a sharp breakage threshold (Liu et al. 2018 limit).
  EXPECT_GT(slope(1e-6), 30.0);
}

TEST(TransferFunction, FitOutsideItsRangeIsAnError) {
  const SlopeLaw slope;
  EXPECT_THROW(slope(13.0), std::domain_error);
  EXPECT_THROW(slope(50.0), std::domain_error);
  try {
    slope(20.0);
  } catch (const std::domain_error& e) {
    EXPECT_NE(std::string(e.what()).find("Ad < 13"), std::string::npos) << e.what();
  }
  EXPECT_THROW(TransferFunction(0.1, 0.0), std::invalid_argument);
  EXPECT_THROW(TransferFunction(-0.1, 1.0), std::invalid_argument);
}
