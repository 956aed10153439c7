// The paper's constants (model/paper_constants.hpp) are the numbers printed in the paper (Chen &
// Li, JFM), and the model's laws take them as their defaults.
#include "model/paper_constants.hpp"

#include <gtest/gtest.h>

#include "model/breakage_laws.hpp"
#include "model/sticking.hpp"
#include "model/transfer_function.hpp"
#include "model/turbulent_collision.hpp"
#include "model/units.hpp"

namespace agglo::model {
namespace {

TEST(PaperConstants, AreThePapersNumbers) {
  EXPECT_EQ(paper::slope_coefficient, 2.1);           // eq_slopad_fitting
  EXPECT_EQ(paper::slope_reference_adhesion, 13.0);   // eq_slopad_fitting
  EXPECT_EQ(paper::onset_prefactor, 7.4e-4);          // Sec. 3.2, v_C1 = a Ad^2
  EXPECT_EQ(paper::doublet_breakage_prefactor, 86.0); // eq_fbr_vs_adn
  EXPECT_EQ(paper::doublet_breakage_exponent, 0.12);  // eq_fbr_vs_adn
  EXPECT_EQ(paper::zeta_prefactor, 0.012);            // Sec. 3.3
  EXPECT_EQ(paper::zeta_exponent, -0.81);             // Sec. 3.3
  EXPECT_EQ(paper::rebound_regime_adhesion, 1.5);     // Sec. 3.1
  EXPECT_EQ(paper::sticking_regime_adhesion, 35.0);   // Sec. 3.1
  EXPECT_EQ(paper::kernel_ratio[2], 11.1);            // Sec. 3.2, St = 5.8
  EXPECT_EQ(paper::u_rms, 0.28);                      // Table 1
}

TEST(PaperConstants, AreTheDefaultsOfTheLaws) {
  EXPECT_EQ(SlopeLaw{}.coefficient, paper::slope_coefficient);
  EXPECT_EQ(SlopeLaw{}.reference_adhesion, paper::slope_reference_adhesion);
  EXPECT_EQ(OnsetVelocityLaw{}.prefactor, paper::onset_prefactor);
  EXPECT_EQ(DoubletBreakageLaw{}.prefactor, paper::doublet_breakage_prefactor);
  EXPECT_EQ(DoubletBreakageLaw{}.exponent, paper::doublet_breakage_exponent);
  EXPECT_EQ(SizeBreakageLaw{}.zeta_prefactor, paper::zeta_prefactor);
  EXPECT_EQ(SizeBreakageLaw{}.zeta_exponent, paper::zeta_exponent);
  EXPECT_EQ(ShearBreakageLaw{}.alpha_low, paper::shear_alpha_low);
  EXPECT_EQ(FlowConditions{}.dissipation, paper::dissipation);
  const auto p = StickingProbability::paper_default();
  EXPECT_NEAR(p(paper::rebound_regime_adhesion), paper::rebound_regime_sticking, 1e-12);
  EXPECT_NEAR(p(paper::sticking_regime_adhesion), paper::sticking_regime_sticking, 1e-12);
  EXPECT_NEAR(p(paper::transient_adhesion), paper::transient_sticking_fraction, 1e-12);
  const auto table = paper_kernel_ratio_table();
  for (std::size_t k = 0; k < paper::kernel_ratio.size(); ++k)
    EXPECT_DOUBLE_EQ(table(paper::kernel_ratio_stokes[k]), paper::kernel_ratio[k]);
}

}  // namespace
}  // namespace agglo::model
