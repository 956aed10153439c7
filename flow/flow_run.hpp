#pragma once
// The DNS driver as a library piece (docs/architecture-tools.md): the start of a flow (a new field
// or a stored state), the spin-up, the statistics rows with their energy budget and time averages,
// the run record a checkpoint carries, and the stepping loop with its statistics / checkpoint /
// snapshot cadence. `agglo flow` (tools/cmd_flow.cpp) and `agglo dnsdem` (DnsDemRun::start) use it;
// the files, the log and the messages that name options stay with the commands.
#include <nlohmann/json.hpp>

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "flow/initial_conditions.hpp"
#include "flow/navier_stokes.hpp"
#include "flow/statistics.hpp"

namespace agglo::flow {

// ---- start ---------------------------------------------------------------------------------

// The initial field of a new flow.
struct InitialField {
  enum class Kind { random, taylor_green, state } kind = Kind::random;
  RandomFieldParameters random{};   // Kind::random
  double tg_velocity = 1.0;         // Kind::taylor_green: V0
  const FlowState* state = nullptr;  // Kind::state: its û resampled to the new grid
  std::string name{};                // Kind::state: recorded as the initial condition (the file)
};

// A new solver on `grid` with `parameters` and `forcing`, holding the initial field.
std::unique_ptr<NavierStokesSolver> new_flow(const GridOptions& grid, const SolverParameters& parameters,
                                             const ForcingParameters& forcing, const InitialField& initial);

// Advances `solver` by `steps` steps, calling `progress` after every tenth of them. Ends early,
// saying why, as soon as the energy is not finite (the caller names the options in its message)
// or `stop` returns true (polled before every step: SIGINT/SIGTERM).
enum class SpinUpEnd { done, blew_up, stopped };
SpinUpEnd spin_up(NavierStokesSolver& solver, std::int64_t steps,
                  const std::function<void(const NavierStokesSolver&)>& progress = {},
                  const std::function<bool()>& stop = {});

// ---- statistics ----------------------------------------------------------------------------

// One statistics row as the time averages take it.
struct AverageRow {
  double time, energy, dissipation, dissipation_budget, u_rms, re_lambda, eta, tau_k, t_e, kmax_eta, lambda, length,
      skewness, q_rms;
  static AverageRow of(const FlowStatistics& s, double eps_budget);
  double* begin() { return &time; }
  const double* begin() const { return &time; }
  static constexpr std::size_t size = 14;
};
static_assert(sizeof(AverageRow) == AverageRow::size * sizeof(double));

// Time averages over the rows with t >= from (summed in time order), and the flow scales of the
// mean state; null if no row is in the range.
nlohmann::json time_averages(const std::vector<AverageRow>& rows, double from, double to, double dt, double nu,
                             double kmax);

// What a flow checkpoint carries about its run beside the flow state (its /flow_run record), so
// that a restart continues the run as if it had never stopped.
struct FlowRunState {
  nlohmann::json record;   // the run record of run.json (with its restarts)
  nlohmann::json options;  // the effective options of the invocation that wrote the checkpoint
  double t_start = 0.0;    // the run's start time (time averages begin from it)
  std::int64_t step_start = 0;
  std::vector<AverageRow> rows;
  bool have_budget = false;  // the last row's E, work and t (epsilon_budget of the next row)
  double budget_energy = 0.0, budget_work = 0.0, budget_time = 0.0;

  nlohmann::json to_json() const;
  static FlowRunState from_json(const nlohmann::json& j);
};

// The rows of the statistics files of a flow run (flow_stats.csv, flow_stats_extended.csv,
// spectrum.csv), kept in memory and rewritten whole.
struct FlowTables {
  std::vector<std::string> stats, extended, spectrum;
  // The rows of the files in `folder` up to time t_max (to continue a restarted run's files).
  void continue_files(const std::filesystem::path& folder, double t_max);
  void write(const std::filesystem::path& folder, bool with_spectrum) const;
};

// The statistics of the solver's state: appends their rows to `tables` and `run.rows` (with the
// energy budget since the previous row) and returns them.
FlowStatistics record_statistics(NavierStokesSolver& solver, FlowRunState& run, FlowTables& tables, bool gradients);

// ---- stepping ------------------------------------------------------------------------------

// Step counts between statistics rows, checkpoints and snapshots (0: none).
struct FlowCadence {
  std::int64_t stats = 0, checkpoint = 0, snapshot = 0;
};

struct FlowLoopHooks {
  std::function<bool()> stop;            // checked before every step
  std::function<void()> on_statistics;   // every cadence.stats steps and at the last step
  std::function<void()> on_checkpoint;   // every cadence.checkpoint steps except the last
  std::function<void()> on_snapshot;     // every cadence.snapshot steps
  std::function<void()> after_step;      // progress lines
};

// Steps `solver` to step `last_step` on the absolute cadence (a restarted run keeps it). Returns
// false if stop() ended it early.
bool step_flow(NavierStokesSolver& solver, std::int64_t last_step, const FlowCadence& cadence,
               const FlowLoopHooks& hooks);

}  // namespace agglo::flow
