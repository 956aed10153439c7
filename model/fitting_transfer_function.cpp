#include "model/fitting_transfer_function.hpp"

#include <algorithm>
#include <iterator>
#include <cmath>
#include <set>
#include <sstream>
#include <stdexcept>

namespace agglo::model {

std::vector<TransferFunctionBin> measure_transfer_function(const std::vector<double>& v_lo, const std::vector<double>& v_hi,
                                                           const std::vector<double>& collision_counts,
                                                           const std::vector<double>& breakage_counts,
                                                           const std::string& origin) {
  const std::size_t n = v_lo.size();
  if (v_hi.size() != n || collision_counts.size() != n || breakage_counts.size() != n)
    throw std::invalid_argument(origin + ": collision and breakage histograms must have the same bins");
  std::vector<TransferFunctionBin> bins(n);
  for (std::size_t i = 0; i < n; ++i) {
    auto& b = bins[i];
    b.v_lo = v_lo[i];
    b.v_hi = v_hi[i];
    b.v = 0.5 * (v_lo[i] + v_hi[i]);
    b.collisions = collision_counts[i];
    b.breakages = breakage_counts[i];
    if (!(b.v_hi > b.v_lo) || b.collisions < 0.0 || b.breakages < 0.0) {
      std::ostringstream m;
      m << origin << ": bin [" << b.v_lo << ", " << b.v_hi << ") has bad edges or negative counts";
      throw std::invalid_argument(m.str());
    }
    if (b.breakages > b.collisions) {
      std::ostringstream m;
      m << origin << ": bin [" << b.v_lo << ", " << b.v_hi << ") has " << b.breakages << " breakages but only "
        << b.collisions << " singlet-doublet collisions (a breakage must come from a collision of the same class)";
      throw std::invalid_argument(m.str());
    }
    if (b.collisions > 0.0) {
      const Estimate f = binomial_fraction(b.breakages, b.collisions);
      b.psi = f.value;
      b.sigma = f.sigma;
    }
  }
  return bins;
}

TransferFunctionFit fit_transfer_function(const std::vector<TransferFunctionBin>& bins, const std::string& origin,
                                          const TransferFunctionFitOptions& options) {
  std::vector<std::size_t> usable;
  for (std::size_t i = 0; i < bins.size(); ++i)
    if (bins[i].collisions >= options.min_bin_collisions && bins[i].collisions > 0.0) usable.push_back(i);

  std::vector<std::size_t> current;
  for (std::size_t i : usable)
    if (bins[i].breakages > 0.0 && bins[i].breakages < bins[i].collisions) current.push_back(i);
  if (current.size() < 2) {
    std::ostringstream m;
    m << origin << ": only " << current.size() << " velocity bins with at least " << options.min_bin_collisions
      << " singlet-doublet collisions have 0 < psi < 1; the linear part of psi(v_n) needs at least 2";
    throw std::invalid_argument(m.str());
  }

  // Weights from the binomial variance of the MODEL psi (iteratively reweighted least squares, as
  // for a binomial GLM): weights from the measured psi would favour bins that fluctuated towards 0
  // or 1 and bias the line. The first pass uses the measured psi.
  auto fit_on = [&](const std::vector<std::size_t>& set) {
    std::vector<double> x, y, w(set.size());
    for (std::size_t i : set) {
      x.push_back(bins[i].v);
      y.push_back(bins[i].psi);
    }
    for (std::size_t k = 0; k < set.size(); ++k) w[k] = 1.0 / (bins[set[k]].sigma * bins[set[k]].sigma);
    LinearFit f = fit_line(x, y, w, options.scaling, "transfer function psi(v_n) linear part");
    for (int pass = 0; pass < 20; ++pass) {
      for (std::size_t k = 0; k < set.size(); ++k) {
        const double n = bins[set[k]].collisions;
        const double p = std::clamp(f(x[k]), 0.0, 1.0);
        const double var = (p * n + 1.0) * (n - p * n + 1.0) / ((n + 2.0) * (n + 2.0) * (n + 3.0));
        w[k] = 1.0 / var;
      }
      const LinearFit g = fit_line(x, y, w, options.scaling, "transfer function psi(v_n) linear part");
      const bool settled = std::abs(g.slope - f.slope) <= 1e-10 * std::abs(f.slope) &&
                           std::abs(g.intercept - f.intercept) <= 1e-10 * (std::abs(f.intercept) + std::abs(f.slope));
      f = g;
      if (settled) break;
    }
    return f;
  };

  TransferFunctionFit result;
  std::set<std::vector<std::size_t>> seen;
  seen.insert(current);
  for (int it = 1; it <= options.max_iterations; ++it) {
    result.line = fit_on(current);
    result.linear_bins = current;
    result.iterations = it;
    if (!(result.line.slope > 0.0)) {
      std::ostringstream m;
      m << origin << ": the fitted slope of psi(v_n) is " << result.line.slope
        << " (must be > 0: breakage cannot become less likely at higher impact velocity)";
      throw std::invalid_argument(m.str());
    }
    const double vc1 = -result.line.intercept / result.line.slope;
    const double vc2 = vc1 + 1.0 / result.line.slope;
    std::vector<std::size_t> next;
    for (std::size_t i : usable)
      if (bins[i].v_lo >= vc1 && bins[i].v_hi <= vc2) next.push_back(i);
    if (next.size() < 3) {
      next.clear();
      for (std::size_t i : usable)
        if (bins[i].v >= vc1 && bins[i].v <= vc2) next.push_back(i);
    }
    if (next.size() < 2) break;  // keep the last fit: the ramp is narrower than the binning resolves
    if (next == current) {
      result.converged = true;
      break;
    }
    if (!seen.insert(next).second) {
      // A bin at an edge flips in and out: fit on the bins both sets agree on.
      std::vector<std::size_t> common;
      std::set_intersection(current.begin(), current.end(), next.begin(), next.end(), std::back_inserter(common));
      if (common.size() >= 2) {
        result.line = fit_on(common);
        result.linear_bins = common;
      }
      break;
    }
    current = std::move(next);
  }
  result.slope = result.line.slope_estimate();
  result.vc1 = line_root(result.line);
  // v_C2 = v_C1 + 1/c1 = (1 - c0)/c1: the root of the line shifted down by one.
  LinearFit shifted = result.line;
  shifted.intercept -= 1.0;
  result.vc2 = line_root(shifted);
  return result;
}

}  // namespace agglo::model
