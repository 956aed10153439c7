#pragma once
// Discrete Smoluchowski population balance with aggregation and breakage (docs/design.md §4; paper
// eq_colrate, eq_gamma, eq_col), sizes k = 1..N (number of primary particles):
//
//   dn_k/dt = 1/2 sum_{i+j=k} p_S Gamma(i,j) n_i n_j - n_k sum_{j=1}^{N} p_S Gamma(k,j) n_j
//             - f_br(k) n_k + sum_{i>k} b(k|i) f_br(i) n_i,
//   f_br(k) = f_fixed(k) + Psi sum_{j=1}^{N} Gamma(k,j) n_j   (k >= 2; f_br(1) = 0),
//
// n_k: number density of k-agglomerates (1/L0^3); Gamma: L0^3/T0; f_br: 1/T0 (or any consistent
// units). f_fixed is any per-size rate vector (empirical laws eq_fbr_vs_adn / eq_fbr_vs_A, shear
// breakage eq_fbr_sh, the `linear` verification law s (k-1)); the Psi part is the mechanistic
// collision-induced law eq_col.
//
// Truncation at N: collisions whose product is larger than N remove both partners from the system.
// The primary particles they carry are integrated as `lost_mass`, so M1 + lost_mass is conserved
// to round-off by construction and nothing is lost silently.
//
// Aggregation gain (model/aggregation.hpp): FFT convolutions of (phi_m n) with (phi_p n) over the
// kernel's separable basis (FFTW r2c/c2r, products summed in Fourier space, one inverse transform
// per evaluation; O(S log S)), an ordered divide-and-conquer convolution for kernels with an
// ordered part (differential sedimentation; O(S log^2 S)), or the direct O(S^2) sum (reference
// path). Loss and collision-breakage sums are O(S) basis moments. FFT values below the
// convolution's round-off floor are set to zero: empty size classes then stay exactly empty, as
// in the direct sum. The lost-mass rate is sum_k k p_S lambda_k n_k - sum_{k<=N} k gain_k, the
// exact balance of the truncated system, so M1 + lost_mass is conserved to round-off by either
// path.
//
// Cost follows the occupied sizes S, not the largest tracked size N. The integrator keeps a bound
// hi of the occupied sizes of every vector in use (the state, the stages, their derivatives): it
// starts at the largest size with n_k != 0 and grows with the reach min(N, 2 S) of each
// aggregation gain (sizes above 2S receive nothing). Every loop, transform and table runs over
// 0..hi only; entries above are exactly zero and never touched: the work arrays are mapped lazily
// (model/zeroed_buffer.hpp), the kernel's basis tables are computed on first use
// (model/size_table.hpp), the removal operator above the sizes where it was frozen follows from
// the kernel's tail weights, and the state itself may be shorter than N+1 (it is lengthened as
// sizes fill). The tail criterion is exact: a size is occupied when n_k != 0, and the FFT floor
// keeps round-off from occupying sizes (the direct path has no floor: there the occupied range
// reaches the sizes where n_k underflows, ~20x wider for the default prediction). So a run whose distribution stays at small sizes costs the
// same for N = 10^3 and N = 10^6, and one that fills all N sizes costs O(N log N) per evaluation
// as before. (The explicit GSL path works on all N+1 sizes.)
//
// Time integration (default): additive Runge-Kutta IMEX scheme ARK4(3)6L[2]SA (Kennedy & Carpenter
// 2003, Appl. Numer. Math. 44, 139-181), 4th order with an embedded 3rd-order error estimate,
// L-stable and stiffly accurate implicit part. At the start of every step the linear "removal"
// operator A* = diag(p_S lambda*_k + f*_k) - B diag(f*_k) is frozen at the current state (lambda*,
// f*: collision frequency and total breakage rate there); it is treated implicitly, the rest
// f(n) + A* n (aggregation gain and the change of the rates within the step) explicitly. Because
// f_E + f_I = f exactly the scheme keeps its full order. The implicit stage systems
// (I + h gamma A*) Y = R are upper triangular in size (fragments are smaller than their parent), so
// they are solved in O(N) by back substitution with the fragment distribution's suffix-sum sweep:
// no Jacobian is formed, and stiffness from fast breakage or from the fast loss of large sizes does
// not limit the step. The update weights of both tableaus are equal, so every linear invariant of
// the right-hand side (here M1 + lost_mass) is conserved exactly by the step. Step control: max
// norm of e_k / (atol + rtol |n_k|), PI controller (Gustafsson 1991), steps landing exactly on the
// output times. A step whose result has n_k < -atol is rejected and retried with h/4.
// Alternatives: imex_euler_extrapolation — the linearly implicit IMEX Euler step
// (I + h A(y)) y' = y + h G(y) (G the aggregation gain; positive and mass-conserving for any h)
// on 1..K substeps, Aitken-Neville extrapolated to order K (Deuflhard 1985, SIAM Rev. 27, 505;
// Constantinescu & Sandu 2010, J. Sci. Comput. 44, 28), error from the last two columns; about
// twice as many RHS evaluations as ARK4(3)6L[2]SA at rtol 1e-6. explicit_rk8pd — GSL's
// Prince-Dormand 8(9) for non-stiff problems and cross-checks (no negativity control).
//
// Where the pieces live: the right-hand side in model/population_balance_rhs.hpp; the schemes
// behind one stepper interface, the run record and the GSL path in
// model/population_balance_stepper.hpp; the one controller loop of the adaptive schemes (step
// size, output times, rejections, interruption) in model/population_balance.cpp.
#include <cstddef>
#include <functional>
#include <limits>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "model/aggregation.hpp"
#include "model/fragment.hpp"
#include "model/kernel.hpp"

namespace agglo::model {

struct PopulationBalanceProblem {
  SeparableKernel kernel;                   // Gamma(i,j); kernel.max_size() is N
  double sticking_probability = 1.0;        // p_S in [0, 1]
  std::vector<double> fixed_breakage_rate;  // empty, or N+1 entries >= 0, index = size; [0], [1] must be 0
  double collision_breakage_fraction = 0.0;  // Psi in [0, 1]
  // Optional per-size Psi(k) (N+1 entries, index = size, [0] and [1] ignored) replacing the
  // scalar: f_br(k) = f_fixed(k) + Psi(k) lambda_k. Used to express empirical laws such as
  // eq_fbr_vs_adn (doublets only) as a fraction of collisions.
  std::vector<double> collision_breakage_fraction_by_size;
  std::shared_ptr<const FragmentDistribution> fragments;  // required when any breakage rate is non-zero
};

enum class TimeScheme {
  imex_ark436,               // ARK4(3)6L[2]SA, stiff-capable (default)
  imex_euler_extrapolation,  // extrapolated linearly implicit IMEX Euler (order = extrapolation_order)
  explicit_rk8pd             // GSL rk8pd, non-stiff problems only
};

struct IntegratorOptions {
  double rtol = 1e-6;
  double atol = -1.0;          // < 0: rtol * 1e-4 * max_k n_k(t0) (floor 1e-14 * max_k n_k(t0))
  double initial_step = 0.0;   // 0: automatic
  double max_step = std::numeric_limits<double>::infinity();
  std::size_t max_steps = 10'000'000;  // accepted + rejected; exceeded -> std::runtime_error
  AggregationMethod aggregation = AggregationMethod::fft;
  TimeScheme scheme = TimeScheme::imex_ark436;
  std::size_t extrapolation_order = 5;  // columns of the extrapolation tableau (2..8), imex_euler_extrapolation only
};

// The state carried by the integrator; checkpoint all three fields to restart exactly.
struct PopulationState {
  double time = 0.0;
  // Index = size, n[0] = 0; N+1 entries, or fewer when the sizes beyond are empty: integrate()
  // lengthens n (with zeros, never beyond N+1) as larger sizes become occupied.
  std::vector<double> n;
  double lost_mass = 0.0;  // primary particles (per volume) that left through sizes > N
};

struct Moments {
  double m0 = 0.0, m1 = 0.0, m2 = 0.0;
  double mean_size = 0.0;       // M1/M0 (number-averaged)
  double mass_mean_size = 0.0;  // M2/M1 (mass-averaged)
};
// M_q = sum_{k=1}^{N} k^q n_k.
Moments compute_moments(std::span<const double> n);

// Largest k with n_k != 0 (0 if none); O(N).
std::size_t occupied_size(std::span<const double> n);

// n_1 = n0, all other sizes empty; N+1 entries.
std::vector<double> monodisperse_distribution(std::size_t max_size, double n0);

// Per-size terms of the right-hand side (each N+1 entries, index = size) for rates.csv.
struct PopulationRates {
  std::vector<double> aggregation_gain;         // 1/2 sum_{i+j=k} p_S Gamma n_i n_j
  std::vector<double> aggregation_loss;         // n_k sum_j p_S Gamma(k,j) n_j
  std::vector<double> breakage_loss;            // f_br(k) n_k
  std::vector<double> breakage_gain;            // sum_{i>k} b(k|i) f_br(i) n_i
  std::vector<double> collision_frequency;      // lambda_k = sum_j Gamma(k,j) n_j (1/time)
  std::vector<double> collision_breakage_rate;  // Psi lambda_k for k >= 2 (1/time)
  std::vector<double> breakage_rate;            // f_br(k) = fixed + collision (1/time)
  std::vector<double> dndt;                     // the full right-hand side
  double lost_mass_rate = 0.0;                  // d(lost_mass)/dt
  double collision_rate = 0.0;                  // 1/2 sum_k lambda_k n_k: collisions per volume per time
};

struct IntegrationProgress {
  double time, start_time, end_time, step;
  std::size_t accepted_steps, rejected_steps;
};

struct IntegrationStatistics {
  std::size_t accepted_steps = 0;
  std::size_t rejected_steps = 0;         // all rejections, including...
  std::size_t negativity_rejections = 0;  // ...those caused by n_k < -atol
  std::size_t rhs_evaluations = 0;
  std::size_t implicit_solves = 0;
  double first_step = 0.0, last_step = 0.0, smallest_step = 0.0, largest_step = 0.0;
  double initial_mass = 0.0;     // M1 + lost_mass at the start
  double final_m1 = 0.0;
  double final_lost_mass = 0.0;
  double mass_error = 0.0;       // |M1 + lost - initial| / initial at the end
  double max_mass_error = 0.0;   // the same, maximum over all accepted steps
  double most_negative = 0.0;    // min(0, min_k n_k) over accepted states
  double atol = 0.0;             // the absolute tolerance used
  double time_reached = 0.0;
  bool completed = false;             // reached t_end
  bool stopped_by_callback = false;   // the progress callback returned false
};

using OutputCallback = std::function<void(const PopulationState&)>;
// Called after every accepted step; return false to stop (e.g. on SIGINT, then checkpoint).
using ProgressCallback = std::function<bool(const IntegrationProgress&)>;

// The additive Runge-Kutta tableau of the default scheme (exposed so tests can check its order
// conditions): explicit a_e (strictly lower), implicit a_i (ESDIRK), shared b, embedded b_hat, c.
struct AdditiveTableau {
  std::size_t stages = 0;
  int order = 0, embedded_order = 0;
  std::vector<std::vector<double>> explicit_a, implicit_a;
  std::vector<double> b, b_hat, c;
};
const AdditiveTableau& ark436l2sa_tableau();

class PopulationBalanceSolver {
 public:
  explicit PopulationBalanceSolver(PopulationBalanceProblem problem, FftPlanning planning = FftPlanning::estimate);
  ~PopulationBalanceSolver();
  PopulationBalanceSolver(PopulationBalanceSolver&&) noexcept;
  PopulationBalanceSolver& operator=(PopulationBalanceSolver&&) noexcept;
  PopulationBalanceSolver(const PopulationBalanceSolver&) = delete;
  PopulationBalanceSolver& operator=(const PopulationBalanceSolver&) = delete;

  std::size_t max_size() const;
  const PopulationBalanceProblem& problem() const;
  // An upper bound of the occupied sizes (n_k = 0 above it) of the state integrate() advances:
  // valid inside its output and progress callbacks and after it returns (max_size() before the
  // first call). Lets callers touch only the occupied sizes, O(bound) instead of O(N).
  std::size_t occupied_bound() const;

  // dndt[1..N] (dndt[0] = 0) of the full equation; returns d(lost_mass)/dt. Not thread-safe
  // (uses the solver's work buffers); use one solver per thread.
  double rhs(std::span<const double> n, std::span<double> dndt,
             AggregationMethod method = AggregationMethod::fft);

  // Aggregation gain alone, gain[k] = 1/2 sum_{i+j=k} p_S Gamma(i,j) n_i n_j for k = 1..N;
  // returns the lost-mass rate 1/2 sum_{i+j>N} (i+j) p_S Gamma(i,j) n_i n_j.
  double aggregation_gain(std::span<const double> n, std::span<double> gain, AggregationMethod method);

  // Total breakage rate f_br(k), k = 0..N, at state n.
  std::vector<double> breakage_rate(std::span<const double> n) const;

  PopulationRates rates(std::span<const double> n, AggregationMethod method = AggregationMethod::fft);
  // The same with per-size vectors of sizes 0..up_to only (n must be empty above up_to; the
  // scalar totals cover every size): costs O(up_to), not O(N).
  PopulationRates rates(std::span<const double> n, AggregationMethod method, std::size_t up_to);

  // Advances state from state.time to t_end. on_output is called at every output time in
  // [state.time, t_end] (ascending; the state is exactly at that time; times outside are skipped,
  // so a restart can pass the full output grid). n_k < -1e-6 max|n| is rejected. Throws
  // std::invalid_argument for bad options or state, std::runtime_error if max_steps is exceeded
  // or the step size underflows.
  IntegrationStatistics integrate(PopulationState& state, double t_end, const IntegratorOptions& options = {},
                                  const std::vector<double>& output_times = {},
                                  const OutputCallback& on_output = {},
                                  const ProgressCallback& on_progress = {});

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace agglo::model
