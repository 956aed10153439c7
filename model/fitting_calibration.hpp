#pragma once
// Calibration of the reduced-order model from DNS-DEM run folders (`agglo calibrate`; paper Sec. 3,
// docs/design.md §1). Produces the calibration.json that model/calibration.hpp reads.
//
// Per run (or per group of runs with the same St, Ad and r_p and identical v_n bins, whose counts
// are pooled the way the paper pooled three seeds at Ad = 0.64):
//  * psi(v_n) = Psi P_B/P_C from the singlet-doublet histograms of the pdf window (eq_pdfbrk), with
//    binomial errors, and its piecewise-linear fit (eq_psi_fitting; linear part chosen as in
//    model/fitting_transfer_function.hpp): v_C1 and slope = (v_C2 - v_C1)^-1 with 1-sigma.
//    Psi = N_B(singlet-doublet)/N_C(singlet-doublet) in the pdf window.
//  * f_br(2) = N_B(2)/(Nbar(2) (t1 - t0)) over the pdf window: collision-induced breakages of
//    doublets (breakages.csv; pdf_breakage.csv's singlet-doublet count if that file is absent),
//    Nbar(2) the time-averaged number of doublets (agglomerates.csv); normalised
//    y = f_br(2) tau_k / (r_p^3 n(1)) (eq_fbr_vs_adn), sigma_y = y / sqrt(N_B(2)).
//  * f_br(A)/G = zeta A + chi (eq_fbr_vs_A) by weighted least squares over the sizes A >= 2 of
//    breakage_by_size.csv with N_breakages > min_size_breakages (the paper's "> 20"),
//    var(f_br) = f_br^2 / N_breakages; G = 1/tau_k.
//  * p_S = N_S/N_C (run totals) with its binomial count; vbar_n/u' and Gamma(1,1)/Gamma_0 from run.json.
//  * S_12 = Gamma(1,2)/Gamma(1,1) = [N_C(1,2)/P(1,2)] / [N_C(1,1)/P(1,1)], the collision counts of the
//    pdf window per pair of agglomerates (P(1,2) = <N(1) N(2)>, P(1,1) = <N(1)(N(1) - 1)/2>, time
//    averages of agglomerates.csv over the window), sigma = S_12 (1/N_C(1,2) + 1/N_C(1,1))^(1/2).
// Across runs:
//  * (v_C2 - v_C1)^-1 = -a ln(Ad/Ad_0): weighted straight line in ln Ad (eq_slopad_fitting);
//  * v_C1 = b Ad^2: weighted fit through the origin against Ad^2;
//  * f_br(2) tau_k/(r_p^3 n(1)) = C exp(-k Ad_n): line in (Ad_n, ln y) weighted by N_B(2);
//  * zeta = a Ad_n^b: line in (ln Ad_n, ln zeta) weighted by (zeta/sigma_zeta)^2; chi = weighted mean;
//  * p_S(Ad_n): the measured points (runs at the same Ad_n pooled), made non-decreasing by the
//    pool-adjacent-violators algorithm (count-weighted), written as the anchors of
//    model/sticking.hpp, p = (N_S + 1/2)/(N_C + 1); a logistic fit logit p = alpha + beta ln Ad_n gives
//    the regime boundaries (p_S = 0.05 and 0.95, the paper's 1.5 and 35) with 1-sigma;
//  * the collision radius (collision_radius): R_c(1) = r_p, R_c(i) = r_p (i/k_c)^(1/D_f) with the
//    fractal dimension D_f held and k_c from the weighted mean S_12 of the runs through
//    S_12 = ((r_p + R_c(2))/(2 r_p))^2 (Gamma(i,j) ∝ R_ij^2, model/turbulent_collision.hpp): the
//    size dependence of the kernel calibrated on its first step, singlet-doublet;
//  * vbar_n/u'(St) and Gamma(1,1)/Gamma_0(St): weighted means per Stokes number, as tables; runs
//    configured at one St are one point (at their mean measured St), whatever their measured St
//    (the flow's epsilon differs a little from run to run), so runs at one configured St fit no table.
//    Gamma(1,1)/Gamma_0 takes only the runs at the paper's r_p (at_reference_radius): at fixed St
//    the ratio changes with r_p;
//  * Gamma(1,1) ∝ r_p^beta (collision_kernel_radius, fig_rpnpscaling): in each class of runs at
//    one point and N that differ in r_p, the weighted line ln(Gamma(1,1)/Gamma_0) against
//    ln(X/X_0), X = u' tau_eta / r_p, slope 3 - beta (Gamma_0 ∝ r_p^3); the classes' beta by their
//    weighted mean; X_0 from the runs at r_p,0. The model takes the table at X_0 and this exponent
//    elsewhere (model/turbulent_collision.hpp).
// Each law needs data from at least two different Ad (Ad_n, St); a block that cannot be fitted is
// left out of the file (model/calibration.hpp then keeps the paper's value and lists it in
// `defaulted`), and the report says why. Uncertainties: 1-sigma, inflated by sqrt(chi^2/dof) when
// the scatter exceeds the counting errors (model/fitting.hpp, ErrorScaling::inflate).
//
// Too few events: a run (or pooled group) with fewer than min_breakages singlet-doublet breakages
// (psi fit) or doublet breakages (f_br(2)), or fewer than two sizes with enough breakages (zeta),
// throws InsufficientDataError naming the run and the count — unless skip_sparse is set, in which
// case that run is left out of that fit and a note says so.
#include <nlohmann/json.hpp>

#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "model/fitting.hpp"
#include "model/fitting_transfer_function.hpp"
#include "model/run_folder.hpp"

namespace agglo::model {

class InsufficientDataError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

struct CalibrationOptions {
  double min_breakages = 20.0;       // singlet-doublet (psi) and doublet (f_br(2)) breakages per run
  double min_size_breakages = 20.0;  // a size enters the zeta fit when N_breakages > this
  double min_bin_collisions = 5.0;   // a v_n bin enters the psi fit with at least this many collisions
  bool skip_sparse = false;          // leave sparse runs out of a fit instead of failing
  bool pool_replicas = true;         // pool runs with the same St, Ad, r_p for psi
};

// psi measured for one run or a pooled group of replicas.
struct TransferFunctionMeasurement {
  std::vector<std::string> runs;  // folder paths
  double stokes = 0.0, adhesion = 0.0, impact_adhesion = 0.0, radius = 0.0;
  double collisions = 0.0, breakages = 0.0;  // singlet-doublet, pdf window
  Estimate breakage_fraction;                // Psi = breakages / collisions
  std::vector<double> collision_counts;      // per bin (for P_C)
  std::vector<TransferFunctionBin> bins;
  std::optional<TransferFunctionFit> fit;
  double fitted_breakage_fraction = 0.0;     // int P_C psi_fit dv (eq_Psi) with the measured P_C
  std::string not_fitted;                    // why, when fit is empty
};

struct RunMeasurement {
  std::string path, name;
  // Whether the across-run fits take this run (false for a run without lubrication: its own
  // measurements are reported, but the laws are those of the runs with lubrication).
  bool in_fits = true;
  double stokes = 0.0, adhesion = 0.0, impact_adhesion = 0.0, radius = 0.0, particle_count = 0.0;
  double configured_stokes = 0.0;    // St as the run was configured (NaN if it gave rho_p instead)
  double configured_adhesion = 0.0;  // Ad as the run was configured (NaN if it gave gamma instead)
  double kolmogorov_time = 0.0, shear_rate = 0.0, u_rms = 0.0;
  // doublet breakage over the pdf window: the counts wherever doublets and n(1) were sampled; the
  // rate only from --min-breakages collision-induced doublet breakages on (the fits take it)
  std::optional<double> doublet_breakages, mean_doublets, singlet_density;
  std::optional<Estimate> doublet_rate;             // f_br(2)
  std::optional<Estimate> doublet_rate_normalised;  // f_br(2) tau_k / (r_p^3 n(1))
  std::string doublet_not_measured;
  // size dependence over the size window
  std::vector<SizeBreakageRow> size_rows;  // rows used in the zeta fit
  std::optional<LinearFit> size_fit;       // f_br(A)/G versus A
  std::string size_not_fitted;
  // event fractions
  double collisions = 0.0, sticks = 0.0, rebounds = 0.0, breakages = 0.0;
  Estimate sticking_fraction;
  // velocities and kernel
  std::optional<Estimate> vbar_over_urms;
  std::optional<Estimate> kernel_ratio;
  // S_12 = Gamma(1,2)/Gamma(1,1) (eq_col_bdl2) from the pdf window's collision counts per pair
  double singlet_singlet_collisions = 0.0, singlet_doublet_collisions = 0.0;
  std::optional<Estimate> singlet_doublet_ratio;
};

struct StokesPoint {
  double stokes = 0.0;
  Estimate value;
  std::vector<std::string> runs;
};

struct CalibrationReport {
  std::vector<RunMeasurement> runs;
  std::vector<TransferFunctionMeasurement> transfer_functions;
  std::optional<LogarithmicLaw> slope_law;
  std::optional<ProportionalFit> onset_law;
  std::optional<ExponentialLaw> doublet_law;
  std::optional<PowerLaw> zeta_law;
  std::optional<Estimate> size_intercept;
  std::vector<std::pair<double, double>> sticking_anchors;
  std::vector<double> sticking_anchor_sigma;
  std::optional<LogisticLaw> sticking_law;
  std::vector<StokesPoint> mean_impact_velocity, kernel_ratio;
  std::optional<Estimate> kernel_radius_exponent;  // beta of Gamma(1,1) ∝ r_p^beta (collision_kernel_radius)
  std::optional<Estimate> singlet_doublet_ratio;  // S_12 over the runs (weighted mean)
  std::vector<std::string> fitted;     // blocks written
  std::vector<std::string> defaulted;  // blocks left to the paper, with the reason
  std::vector<std::string> notes;      // runs left out, fits not converged, ...
  nlohmann::json calibration;          // the calibration.json content
};

// The St and Ad a run goes by: as configured where run.json has them (a campaign run's name), else
// as measured (the measured flow's epsilon differs by a few per cent from run to run, so runs
// configured alike measure slightly different St and Ad).
double nominal_stokes(const RunMeasurement& r);
double nominal_adhesion(const RunMeasurement& r);
// Whether two runs are at one point of the parameter space (nominal St and Ad within 1 %).
bool same_point(const RunMeasurement& a, const RunMeasurement& b);
// Whether a run's particles have the paper's radius r_{p,0} (within 1 %): Gamma(1,1)/Gamma_0
// changes with r_p at fixed St (r_p/eta changes), and the paper's table is at r_{p,0}.
bool at_reference_radius(const RunMeasurement& r);

RunMeasurement measure_run(const RunFolder& run, const CalibrationOptions& options, std::vector<std::string>& notes);
std::vector<TransferFunctionMeasurement> measure_transfer_functions(const std::vector<RunFolder>& runs,
                                                                    const CalibrationOptions& options,
                                                                    std::vector<std::string>& notes);

// Throws InsufficientDataError (too few events, see above) or std::invalid_argument (no runs,
// inconsistent data).
CalibrationReport calibrate_runs(const std::vector<RunFolder>& runs, const CalibrationOptions& options,
                                 const std::string& version);

}  // namespace agglo::model
