// p_S(Ad_n) reproduces the paper's regime boundaries (Sec. 3.1, fig_nevent2).
#include <gtest/gtest.h>

#include "model/sticking.hpp"

using namespace agglo::model;

TEST(StickingProbability, PaperRegimeBoundaries) {
  const auto p = StickingProbability::paper_default();
  EXPECT_NEAR(p(1.5), 0.05, 1e-12);   // rebound > 95 % below Ad_n = 1.5
  EXPECT_NEAR(p(35.0), 0.95, 1e-12);  // sticking > 95 % above Ad_n = 35
  EXPECT_NEAR(p(7.3), 0.4, 1e-12);    // "the sticking probability is small (~0.4)" at Ad_n = 7.3
  EXPECT_LT(p(0.73), 0.05);           // fig_nevent1 a: N_R close to N_C
  EXPECT_GT(p(70.0), 0.95);           // fig_nevent1 c: N_S ~ N_C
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
