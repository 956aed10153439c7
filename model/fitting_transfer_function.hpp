#pragma once
// The transfer function psi(v_n) measured from DNS-DEM histograms and its piecewise-linear fit
// (paper eq_pdfbrk, eq_psi_fitting, figure fig_transformation a).
//
// Measurement: inverting eq_pdfbrk, psi(v) = Psi P_B(v) / P_C(v) with Psi = N_B / N_C, the
// singlet-doublet breakage and collision counts of the pdf window. For histograms on the same bins
// (P = n_i / (N w_i)) this is exactly psi_i = n_B,i / n_C,i: the fraction of the bin's
// singlet-doublet collisions that broke the doublet, a binomial fraction whose 1-sigma is taken from
// the Beta(k+1, n-k+1) posterior (model/fitting.hpp), so that empty and full bins keep a finite
// weight.
//
// Fit (eq_psi_fitting): psi = slope (v - v_C1) on the linear part, i.e. the weighted straight line
// psi = c0 + c1 v with slope = c1 = (v_C2 - v_C1)^-1 and v_C1 = -c0/c1. The linear part is chosen
// iteratively, because it is defined by the fit itself:
//   1. usable bins: at least `min_bin_collisions` singlet-doublet collisions;
//   2. start: the usable bins with 0 < psi_i < 1 (at least one breakage and one survival);
//   3. fit the line on the current set; v_C1 = -c0/c1, v_C2 = v_C1 + 1/c1;
//   4. new set: the usable bins lying entirely inside [v_C1, v_C2] (v_lo >= v_C1 and v_hi <= v_C2),
//      so that no bin straddles a kink of the piecewise law; if fewer than 3 bins qualify, the bins
//      whose centre lies inside;
//   5. repeat 3-4 until the set no longer changes (at most 50 times; a cycle stops it and is
//      reported as not converged).
// The bin's abscissa is the P_C-weighted mean velocity inside the bin when the caller gives it,
// else the bin centre. Uncertainties: from the binomial errors, inflated by sqrt(chi^2/dof) when the
// scatter exceeds them.
#include <cstddef>
#include <string>
#include <vector>

#include "model/fitting.hpp"

namespace agglo::model {

struct TransferFunctionBin {
  double v_lo = 0.0, v_hi = 0.0;
  double v = 0.0;            // abscissa used in the fit (bin centre unless given)
  double collisions = 0.0;   // singlet-doublet collisions in the bin (n_C,i)
  double breakages = 0.0;    // of which broke the doublet (n_B,i)
  double psi = 0.0;          // n_B,i / n_C,i (0 for an empty bin)
  double sigma = 0.0;        // binomial 1-sigma (0 for an empty bin)
};

// psi per bin from counts on the same bins (throws std::invalid_argument if the bins differ or a
// bin has more breakages than collisions; `origin` names the data in messages).
std::vector<TransferFunctionBin> measure_transfer_function(const std::vector<double>& v_lo, const std::vector<double>& v_hi,
                                                           const std::vector<double>& collision_counts,
                                                           const std::vector<double>& breakage_counts,
                                                           const std::string& origin);

struct TransferFunctionFitOptions {
  double min_bin_collisions = 5.0;
  int max_iterations = 50;
  ErrorScaling scaling = ErrorScaling::inflate;
};

struct TransferFunctionFit {
  Estimate vc1;            // v_C1
  Estimate slope;          // (v_C2 - v_C1)^-1
  Estimate vc2;            // v_C1 + 1/slope
  LinearFit line;          // psi = c0 + c1 v on the linear part
  std::vector<std::size_t> linear_bins;  // indices into the bins
  int iterations = 0;
  bool converged = false;
};

// Throws std::invalid_argument (naming `origin`) when fewer than 2 bins can start the fit or the
// fitted slope is not > 0.
TransferFunctionFit fit_transfer_function(const std::vector<TransferFunctionBin>& bins, const std::string& origin,
                                          const TransferFunctionFitOptions& options = {});

}  // namespace agglo::model
