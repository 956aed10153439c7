#include "model/sticking.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include "model/paper_constants.hpp"

namespace agglo::model {

StickingProbability::StickingProbability(std::vector<std::pair<double, double>> anchors) : anchors_(std::move(anchors)) {
  if (anchors_.size() < 2) throw std::invalid_argument("sticking-probability law needs at least two anchor points");
  for (std::size_t i = 0; i < anchors_.size(); ++i) {
    const auto [a, p] = anchors_[i];
    if (!(a > 0.0) || !(p > 0.0 && p < 1.0)) {
      std::ostringstream m;
      m << "sticking-probability anchor (Ad_n = " << a << ", p_S = " << p << ") is not allowed: need Ad_n > 0 and 0 < p_S < 1";
      throw std::invalid_argument(m.str());
    }
    if (i > 0 && !(a > anchors_[i - 1].first && p > anchors_[i - 1].second))
      throw std::invalid_argument("sticking-probability anchors must increase in both Ad_n and p_S");
    x_.push_back(std::log(a));
    y_.push_back(std::log(p / (1.0 - p)));
  }
}

StickingProbability StickingProbability::paper_default() {
  return StickingProbability({{paper::rebound_regime_adhesion, paper::rebound_regime_sticking},
                              {paper::transient_adhesion, paper::transient_sticking_fraction},
                              {paper::sticking_regime_adhesion, paper::sticking_regime_sticking}});
}

double StickingProbability::operator()(double adn) const {
  if (!(adn >= 0.0)) {
    std::ostringstream m;
    m << "Ad_n = " << adn << " is not allowed: must be >= 0";
    throw std::invalid_argument(m.str());
  }
  if (adn == 0.0) return 0.0;
  if (std::isinf(adn)) return 1.0;
  const double x = std::log(adn);
  std::size_t i = 0;
  if (x >= x_.back()) i = x_.size() - 2;
  else
    while (i + 2 < x_.size() && x > x_[i + 1]) ++i;
  const double slope = (y_[i + 1] - y_[i]) / (x_[i + 1] - x_[i]);
  const double y = y_[i] + slope * (x - x_[i]);
  return 1.0 / (1.0 + std::exp(-y));
}

}  // namespace agglo::model
