// p_S(Ad_n): the interpolation law against closed forms and hand-worked values (Sec. 3.1, fig_nevent2).
#include <gtest/gtest.h>

#include <cmath>

#include "model/sticking.hpp"

using namespace agglo::model;

// Two anchors make the law an exact logistic in ln Ad_n: anchors (1, 1/2) and (e, 1/(1 + e^-2))
// give p_S = Ad_n^2/(1 + Ad_n^2) everywhere, inside and outside the anchors.
TEST(StickingProbability, TwoAnchorsGiveTheClosedFormLogistic) {
  const StickingProbability p({{1.0, 0.5}, {std::exp(1.0), 1.0 / (1.0 + std::exp(-2.0))}});
  for (double a : {0.1, 0.5, 2.0, 3.0, 20.0}) EXPECT_NEAR(p(a), a * a / (1.0 + a * a), 1e-13) << a;
}

// Values between and beyond the paper's anchors, worked out by hand from the law's definition
// (linear in ln Ad_n and logit p_S, end slopes outside): at the geometric midpoint of 1.5 and 7.3
// the mean of logit(0.05) and logit(0.4); above 35 and below 1.5 the end segments' slopes.
TEST(StickingProbability, PaperLawBetweenAndBeyondItsAnchors) {
  const auto p = StickingProbability::paper_default();
  EXPECT_NEAR(p(std::sqrt(1.5 * 7.3)), 0.157765059, 1e-8);
  EXPECT_NEAR(p(70.0), 0.988176691, 1e-8);  // fig_nevent1 c: N_S close to N_C
  EXPECT_NEAR(p(0.75), 0.017013423, 1e-8);  // fig_nevent1 a: N_R close to N_C
}

TEST(StickingProbability, MonotoneAndBounded) {
  const auto p = StickingProbability::paper_default();
  double last = 0.0;
  for (double a = 1e-3; a < 1e4; a *= 1.1) {
    const double v = p(a);
    EXPECT_GT(v, last);
    EXPECT_LT(v, 1.0);
    last = v;
  }
  EXPECT_EQ(p(0.0), 0.0);
  EXPECT_THROW(p(-1.0), std::invalid_argument);
}

TEST(StickingProbability, RejectsBadAnchors) {
  EXPECT_THROW(StickingProbability({{1.0, 0.5}}), std::invalid_argument);
  EXPECT_THROW(StickingProbability({{1.0, 0.5}, {2.0, 0.4}}), std::invalid_argument);
  EXPECT_THROW(StickingProbability({{1.0, 0.0}, {2.0, 0.4}}), std::invalid_argument);
}
