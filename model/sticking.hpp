#pragma once
// Sticking probability p_S(Ad_n): the fraction of collisions that leave the two bodies bonded.
//
// Default law: monotone interpolation that is linear in (ln Ad_n, logit p_S) through anchor
// points, extrapolated with the end slopes. The built-in anchors are the paper's regime
// boundaries and its sticking fraction at Ad_n = 7.3 (Sec. 3.1, figures fig_nevent1, fig_nevent2):
//   p_S(1.5) = 0.05  (rebound > 95 % below),  p_S(7.3) = 0.4,  p_S(35) = 0.95 (sticking > 95 % above).
// Dimensionless. A calibration.json from `agglo calibrate` can replace the anchors.
#include <utility>
#include <vector>

namespace agglo::model {

class StickingProbability {
 public:
  // anchors: (Ad_n, p_S) pairs with Ad_n > 0 strictly increasing and 0 < p_S < 1 increasing.
  explicit StickingProbability(std::vector<std::pair<double, double>> anchors);
  static StickingProbability paper_default();

  double operator()(double impact_adhesion) const;
  const std::vector<std::pair<double, double>>& anchors() const { return anchors_; }

 private:
  std::vector<std::pair<double, double>> anchors_;
  std::vector<double> x_, y_;  // ln Ad_n, logit p_S
};

}  // namespace agglo::model
