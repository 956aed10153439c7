// p_S(Ad_n) (model/sticking.hpp) against numbers it was not built from: closed-form logistics, the
// physical limits Ad_n -> 0 and Ad_n -> infinity, the paper's regimes over the whole Ad_n range
// (Sec. 3.1, fig_nevent2) and the fig_nevent1 cases at Ad_n = 0.73 and 70 (not anchors), and
// values between the anchors evaluated in the test from the law's definition.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "model/sticking.hpp"

using namespace agglo::model;

namespace {
double logit(double p) { return std::log(p / (1.0 - p)); }
double logistic(double y) { return 1.0 / (1.0 + std::exp(-y)); }
}  // namespace

// Independent number: a logistic p = 1/(1 + exp(-(alpha + beta ln Ad_n))) sampled at four anchors.
// The law is piecewise linear in (ln Ad_n, logit p_S), so it must reproduce that closed form at every
// point that is not an anchor, between them and beyond them (end-slope extrapolation).
TEST(StickingProbability, AnchorsOnALogisticReproduceItEverywhere) {
  const double alpha = -1.2, beta = 1.7;
  auto closed = [&](double a) { return logistic(alpha + beta * std::log(a)); };
  const StickingProbability p({{0.5, closed(0.5)}, {2.0, closed(2.0)}, {9.0, closed(9.0)}, {40.0, closed(40.0)}});
  for (double a : {0.01, 0.3, 0.77, 1.1, 3.3, 7.0, 15.0, 39.0, 100.0, 1e3}) EXPECT_NEAR(p(a), closed(a), 1e-13) << a;
  // Two anchors (1, 1/2) and (e, 1/(1 + e^-2)): p_S = Ad_n^2/(1 + Ad_n^2).
  const StickingProbability q({{1.0, 0.5}, {std::exp(1.0), 1.0 / (1.0 + std::exp(-2.0))}});
  for (double a : {0.1, 0.5, 2.0, 3.0, 20.0}) EXPECT_NEAR(q(a), a * a / (1.0 + a * a), 1e-13) << a;
}

// Physics: without adhesion nothing sticks, with unbounded adhesion everything does (the paper's
// rebound and sticking regimes as Ad_n -> 0 and Ad_n -> infinity).
TEST(StickingProbability, LimitsOfVanishingAndUnboundedAdhesion) {
  const auto p = StickingProbability::paper_default();
  EXPECT_EQ(p(0.0), 0.0);
  EXPECT_LT(p(1e-3), 1e-5);
  EXPECT_LT(p(1e-6), 1e-9);
  EXPECT_GT(p(1e4), 1.0 - 1e-5);
  EXPECT_GT(p(1e7), 1.0 - 1e-9);
  EXPECT_EQ(p(INFINITY), 1.0);
  EXPECT_THROW(p(-1.0), std::invalid_argument);
  EXPECT_THROW(p(NAN), std::invalid_argument);
}

// The paper's regimes (Sec. 3.1): rebound > 95 % of collisions below Ad_n = 1.5, sticking > 95 %
// above Ad_n = 35, a transient regime between; checked on a dense scan of the whole range (the
// anchors fix the law only at the two boundaries), with p_S strictly increasing.
TEST(StickingProbability, PapersRegimesOverTheWholeRange) {
  const auto p = StickingProbability::paper_default();
  double last = 0.0;
  for (double a = 1e-3; a < 1e4; a *= 1.01) {
    const double v = p(a);
    EXPECT_GT(v, last) << a;
    if (a < 1.5 * (1 - 1e-9)) {
      EXPECT_LT(v, 0.05) << a;
    } else if (a > 35.0 * (1 + 1e-9)) {
      EXPECT_GT(v, 0.95) << a;
    } else {
      EXPECT_TRUE(v >= 0.05 - 1e-12 && v <= 0.95 + 1e-12) << a;
    }
    EXPECT_LT(v, 1.0);
    last = v;
  }
}

// Published cases the law was not built from (fig_nevent1, St = 5.8): at Ad_n = 0.73 "N_R is close to
// N_C and both N_S and N_B are nearly zero"; at Ad_n = 70 "N_S ~ N_C, almost all collisions lead to
// agglomeration".
TEST(StickingProbability, Fig_nevent1CasesThatAreNotAnchors) {
  const auto p = StickingProbability::paper_default();
  EXPECT_LT(p(0.73), 0.05);
  EXPECT_GT(p(70.0), 0.95);
}

// Between two anchors the law lies between their p_S; at points that are not anchors it equals the
// logistic of the logit interpolated linearly in ln Ad_n, evaluated here from the paper's anchor
// numbers (Sec. 3.1: p_S = 0.05 at 1.5, 0.4 at 7.3, 0.95 at 35), and beyond the last anchors it
// continues the end segments.
TEST(StickingProbability, BetweenAndBeyondTheAnchors) {
  const auto p = StickingProbability::paper_default();
  const double a[] = {1.5, 7.3, 35.0}, s[] = {0.05, 0.4, 0.95};
  for (int i = 0; i < 2; ++i) {
    for (double w : {0.1, 0.37, 0.5, 0.9}) {
      const double x = std::exp((1 - w) * std::log(a[i]) + w * std::log(a[i + 1]));
      const double expected = logistic((1 - w) * logit(s[i]) + w * logit(s[i + 1]));
      EXPECT_NEAR(p(x), expected, 1e-12) << x;
      EXPECT_GT(p(x), s[i]);
      EXPECT_LT(p(x), s[i + 1]);
    }
  }
  // Extrapolation: Ad_n = 70 continues the upper segment, 0.75 the lower one.
  const double up = (logit(0.95) - logit(0.4)) / std::log(35.0 / 7.3), lo = (logit(0.4) - logit(0.05)) / std::log(7.3 / 1.5);
  EXPECT_NEAR(p(70.0), logistic(logit(0.95) + up * std::log(2.0)), 1e-12);
  EXPECT_NEAR(p(0.75), logistic(logit(0.05) - lo * std::log(2.0)), 1e-12);
}

TEST(StickingProbability, RejectsBadAnchors) {
  EXPECT_THROW(StickingProbability({{1.0, 0.5}}), std::invalid_argument);
  EXPECT_THROW(StickingProbability({{1.0, 0.5}, {2.0, 0.4}}), std::invalid_argument);
  EXPECT_THROW(StickingProbability({{1.0, 0.0}, {2.0, 0.4}}), std::invalid_argument);
  EXPECT_THROW(StickingProbability({{2.0, 0.3}, {1.0, 0.5}}), std::invalid_argument);
}
