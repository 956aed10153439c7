#include "model/population_balance_stepper.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

namespace agglo::model {
namespace {

// Every loop runs over sizes 0..hi only: hi bounds the occupied sizes of every vector in use
// (the state, the stages, their derivatives). It starts at the largest occupied size and grows
// with the reach of each aggregation gain (twice the occupied range, capped at N); entries above
// hi are exactly zero and never touched, so the cost follows the occupied sizes (the work arrays
// are ZeroedBuffers: their pages are not even mapped until used).
//
// The removal operator A* frozen at a state: decay d*_k = p_S lambda*_k + f*_k and breakage rate
// f*_k, valid for sizes 0..extent; above, lambda* follows from the state's tail weights.
struct FrozenOperator {
  ZeroedBuffer decay, rate;
  std::vector<double> tail;
  std::size_t extent = 0;
  explicit FrozenOperator(std::size_t len) : decay(len), rate(len) {}
  void copy_from(const FrozenOperator& from) {
    for (std::size_t k = 0; k <= from.extent; ++k) {
      decay[k] = from.decay[k];
      rate[k] = from.rate[k];
    }
    tail = from.tail;
    extent = from.extent;
  }
};

// What both IMEX schemes share: the right-hand side, the bound hi, the frozen removal operator
// A* = diag(d*) - B diag(f*) with its product and its O(N) back-substitution solve, f(y_n).
class ImexStepper : public TimeStepper {
 public:
  ImexStepper(PopulationBalanceRhs& rhs, PopulationState& state, IntegrationStatistics& stats,
              const IntegratorOptions& options, ErrorScale norm)
      : s_(rhs), state_(state), stats_(stats), method_(options.aggregation), norm_(norm),
        len_(rhs.max_size + 1), ps_(rhs.problem.sticking_probability), hi_(rhs.bound), frozen_(len_),
        flux_(len_), f0_(len_), y_new_(len_), rhs_vec_(len_), stage_(len_) {}

  std::span<const double> start_derivative() override {
    if (!have_f0_) {
      f0_lost_ = full_rhs(state_.n, f0_);
      freeze_last_evaluation(frozen_, hi_);
      start_evaluated();
      have_f0_ = true;
    }
    return f0_.span();
  }
  void accept(PopulationState& state) override {
    std::copy(y_new_.data(), y_new_.data() + hi_ + 1, state.n.begin());
    state.n[0] = 0.0;
    s_.bound = hi_;
    have_f0_ = false;
  }
  std::size_t bound() const override { return hi_; }

 protected:
  // Called once f(y_n) and A*(y_n) are evaluated (into f0_ and frozen_).
  virtual void start_evaluated() {}

  template <class Body>
  void upto(Body&& body) const {
    for (std::size_t k = 0; k <= hi_; ++k) body(k);
  }
  // A state shorter than N+1 is lengthened (zeros, doubling) to hold sizes 0..hi.
  void cover() {
    if (state_.n.size() <= hi_) state_.n.resize(std::min(len_, std::max(hi_ + 1, 2 * state_.n.size())), 0.0);
  }
  double full_rhs(std::span<const double> n, std::span<double> out) {
    ++stats_.rhs_evaluations;
    const double lost = s_.evaluate(n, out, method_, hi_);
    cover();
    return lost;
  }
  void freeze_last_evaluation(FrozenOperator& f, std::size_t reach) const {
    for (std::size_t k = 0; k <= reach; ++k) {
      f.decay[k] = ps_ * s_.lambda[k] + s_.rate[k];
      f.rate[k] = s_.rate[k];
    }
    f.tail = s_.tail;
    f.extent = reach;
  }
  void extend_frozen(FrozenOperator& f) const {
    for (std::size_t k = f.extent + 1; k <= hi_; ++k) {
      const double lambda = s_.tail_lambda(f.tail, k);
      const double rate = k >= 2 ? s_.fixed_rate[k] + s_.psi_at(k) * lambda : 0.0;
      f.decay[k] = ps_ * lambda + rate;
      f.rate[k] = rate;
    }
    f.extent = std::max(f.extent, hi_);
  }
  // A* x with the frozen decay d* and breakage rate F*: d*_k x_k - sum_{i>k} b(k|i) F*_i x_i.
  void apply_frozen(std::span<const double> x, std::span<double> out) {
    extend_frozen(frozen_);
    upto([&](std::size_t k) { out[k] = frozen_.decay[k] * x[k]; });
    if (s_.has_breakage) {
      upto([&](std::size_t k) { flux_[k] = frozen_.rate[k] * x[k]; });
      double running = 0.0;
      const std::span<const double> r = flux_.span().first(hi_ + 1);
      for (std::size_t k = hi_; k >= 1; --k) out[k] -= s_.problem.fragments->sweep_gain(k, r, running);
    }
    out[0] = 0.0;
  }
  // Solves (I + hg A*) x = r by back substitution from the largest size down.
  void solve_frozen(double hg, std::span<const double> r, std::span<double> x) {
    ++stats_.implicit_solves;
    extend_frozen(frozen_);
    double running = 0.0;
    const std::span<const double> fl = flux_.span().first(hi_ + 1);
    for (std::size_t k = hi_; k >= 1; --k) {
      double g = 0.0;
      if (s_.has_breakage) g = s_.problem.fragments->sweep_gain(k, fl, running);
      x[k] = (r[k] + hg * g) / (1.0 + hg * frozen_.decay[k]);
      if (s_.has_breakage) flux_[k] = frozen_.rate[k] * x[k];
    }
    x[0] = 0.0;
  }

  PopulationBalanceRhs& s_;
  PopulationState& state_;
  IntegrationStatistics& stats_;
  const AggregationMethod method_;
  const ErrorScale norm_;
  const std::size_t len_;
  const double ps_;
  std::size_t hi_;
  FrozenOperator frozen_;
  ZeroedBuffer flux_;
  ZeroedBuffer f0_;  // f(y_n)
  double f0_lost_ = 0.0;
  bool have_f0_ = false;
  ZeroedBuffer y_new_, rhs_vec_, stage_;  // candidate, stage right-hand side, stage value
};

// ARK4(3)6L[2]SA: A* implicit, f(n) + A* n explicit; embedded 3rd-order error estimate.
class Ark436Stepper final : public ImexStepper {
 public:
  Ark436Stepper(PopulationBalanceRhs& rhs, PopulationState& state, IntegrationStatistics& stats,
                const IntegratorOptions& options, ErrorScale norm)
      : ImexStepper(rhs, state, stats, options, norm), tab_(ark436l2sa_tableau()), fe_lost_(tab_.stages, 0.0),
        dndt_(len_), error_(len_) {
    for (std::size_t i = 0; i < tab_.stages; ++i) {
      fe_.emplace_back(len_);
      fi_.emplace_back(len_);
    }
  }
  double error_order() const override { return static_cast<double>(tab_.embedded_order + 1); }

  StepTrial attempt(double step) override {
    const std::size_t stages = tab_.stages;
    const PopulationState& state = state_;
    // Stage 0 is y_n itself (explicit first stage of the ESDIRK).
    apply_frozen(state.n, fi_[0]);
    upto([&](std::size_t k) {
      fi_[0][k] = -fi_[0][k];
      fe_[0][k] = f0_[k] - fi_[0][k];
    });
    fe_lost_[0] = f0_lost_;
    for (std::size_t i = 1; i < stages; ++i) {
      for (std::size_t k = 0; k <= hi_; ++k) {
        double acc = 0.0;
        for (std::size_t j = 0; j < i; ++j) acc += tab_.explicit_a[i][j] * fe_[j][k] + tab_.implicit_a[i][j] * fi_[j][k];
        rhs_vec_[k] = state.n[k] + step * acc;
      }
      solve_frozen(step * tab_.implicit_a[i][i], rhs_vec_, stage_);
      const double lost_rate = full_rhs(stage_, dndt_);  // may raise hi
      apply_frozen(stage_, fi_[i]);
      upto([&](std::size_t k) {
        fi_[i][k] = -fi_[i][k];
        fe_[i][k] = dndt_[k] - fi_[i][k];
      });
      fe_lost_[i] = lost_rate;
    }
    // Solution and embedded error; both tableaus share b, so sum b (fe + fi) = sum b f.
    StepTrial trial;
    for (std::size_t k = 0; k <= hi_; ++k) {
      double inc = 0.0, diff = 0.0;
      for (std::size_t j = 0; j < stages; ++j) {
        const double f = fe_[j][k] + fi_[j][k];
        inc += tab_.b[j] * f;
        diff += (tab_.b[j] - tab_.b_hat[j]) * f;
      }
      y_new_[k] = state.n[k] + step * inc;
      error_[k] = step * diff;
      if (k >= 1) {
        trial.error = std::max(trial.error, std::abs(error_[k]) / norm_(state.n[k], y_new_[k]));
        trial.min_value = std::min(trial.min_value, y_new_[k]);
      }
    }
    for (std::size_t j = 0; j < stages; ++j) trial.lost_increment += tab_.b[j] * fe_lost_[j];
    return trial;
  }

 private:
  const AdditiveTableau& tab_;
  std::vector<ZeroedBuffer> fe_, fi_;  // stage derivatives: explicit and implicit parts
  std::vector<double> fe_lost_;        // lost-mass rate of each stage (explicit only)
  ZeroedBuffer dndt_, error_;
};

// Linearly implicit IMEX Euler, (I + hs A(y)) y' = y + hs G(y) (G: aggregation gain), on
// j = 1..K equal substeps, extrapolated by Aitken-Neville (error expansion in powers of h).
// Every base value is positive and exactly mass-conserving; the substeps re-freeze A.
class ExtrapolatedImexEulerStepper final : public ImexStepper {
 public:
  ExtrapolatedImexEulerStepper(PopulationBalanceRhs& rhs, PopulationState& state, IntegrationStatistics& stats,
                               const IntegratorOptions& options, ErrorScale norm)
      : ImexStepper(rhs, state, stats, options, norm), order_(options.extrapolation_order), gain_work_(len_),
        f0_gain_(len_), f0_frozen_(len_) {
    table_.resize(order_);
    for (auto& row : table_) {
      for (std::size_t l = 0; l < order_; ++l) row.emplace_back(len_);
    }
    table_lost_.assign(order_, std::vector<double>(order_, 0.0));
  }
  double error_order() const override { return static_cast<double>(order_); }

  StepTrial attempt(double step) override {
    for (std::size_t j = 1; j <= order_; ++j) {
      table_lost_[j - 1][0] = euler_substeps(step, j, table_[j - 1][0]);
      extrapolate_row(j);
    }
    const ZeroedBuffer& best = table_[order_ - 1][order_ - 1];
    const ZeroedBuffer& lower = table_[order_ - 1][order_ - 2];
    StepTrial trial;
    for (std::size_t k = 0; k <= hi_; ++k) {
      y_new_[k] = best[k];
      if (k >= 1) {
        trial.error = std::max(trial.error, std::abs(best[k] - lower[k]) / norm_(state_.n[k], best[k]));
        trial.min_value = std::min(trial.min_value, best[k]);
      }
    }
    trial.lost_increment = table_lost_[order_ - 1][order_ - 1] / step;
    return trial;
  }

 private:
  void start_evaluated() override {
    upto([&](std::size_t k) { f0_gain_[k] = s_.gain[k]; });
    f0_frozen_.copy_from(frozen_);
  }
  // Aggregation gain and frozen removal operator at y (into gain_work_ and frozen_).
  void freeze_at(std::span<const double> y) {
    ++stats_.rhs_evaluations;
    s_.aggregation(y, gain_work_, method_, hi_);
    cover();
    s_.breakage_rates(s_.rate, hi_);
    freeze_last_evaluation(frozen_, hi_);
  }
  // j Euler substeps of step/j from y_n into y; returns the lost mass they remove.
  double euler_substeps(double step, std::size_t j, ZeroedBuffer& y) {
    const double hs = step / static_cast<double>(j);
    upto([&](std::size_t k) { y[k] = state_.n[k]; });
    double lost = 0.0;
    for (std::size_t m = 0; m < j; ++m) {
      if (m == 0) {
        frozen_.copy_from(f0_frozen_);
        upto([&](std::size_t k) { gain_work_[k] = f0_gain_[k]; });
      } else {
        freeze_at(y);
      }
      upto([&](std::size_t k) { rhs_vec_[k] = y[k] + hs * gain_work_[k]; });
      solve_frozen(hs, rhs_vec_, stage_);
      double removed = 0.0, formed = 0.0;
      for (std::size_t k = 1; k <= hi_; ++k) {
        const double kk = static_cast<double>(k);
        removed += kk * (frozen_.decay[k] - frozen_.rate[k]) * stage_[k];
        formed += kk * gain_work_[k];
      }
      lost += hs * (removed - formed);
      std::swap(y, stage_);
    }
    return lost;
  }
  // Aitken-Neville: row j of the tableau from rows j and j-1.
  void extrapolate_row(std::size_t j) {
    for (std::size_t l = 1; l < j; ++l) {
      const double ratio = static_cast<double>(j) / static_cast<double>(j - l) - 1.0;
      const ZeroedBuffer& a = table_[j - 1][l - 1];
      const ZeroedBuffer& b = table_[j - 2][l - 1];
      ZeroedBuffer& out = table_[j - 1][l];
      upto([&](std::size_t k) { out[k] = a[k] + (a[k] - b[k]) / ratio; });
      table_lost_[j - 1][l] = table_lost_[j - 1][l - 1] + (table_lost_[j - 1][l - 1] - table_lost_[j - 2][l - 1]) / ratio;
    }
  }

  const std::size_t order_;
  std::vector<std::vector<ZeroedBuffer>> table_;  // extrapolation tableau T[j][l]
  std::vector<std::vector<double>> table_lost_;   // its lost-mass entries
  ZeroedBuffer gain_work_, f0_gain_;              // gain of the current substep; gain at y_n
  FrozenOperator f0_frozen_;                      // A*(y_n)
};

}  // namespace

std::unique_ptr<TimeStepper> make_imex_stepper(PopulationBalanceRhs& rhs, PopulationState& state,
                                               IntegrationStatistics& stats, const IntegratorOptions& options,
                                               ErrorScale norm) {
  if (options.scheme == TimeScheme::imex_euler_extrapolation)
    return std::make_unique<ExtrapolatedImexEulerStepper>(rhs, state, stats, options, norm);
  return std::make_unique<Ark436Stepper>(rhs, state, stats, options, norm);
}

}  // namespace agglo::model
