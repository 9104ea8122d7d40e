// The simulator's loop (DESIGN §5): one process, one loop, fixed steps. Physics (ODE) every step,
// controller + SH every control period, LH on events over the lossy channel, dynamic obstacles
// stepped kinematically, ground-truth collisions with FCL, task bookkeeping, the event log.
// Deterministic: the same scenario and seed give a bit-identical event log (log_hash); the wall
// clock is read only to time the modules, never to decide anything.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "mrnav/model/vehicle.hpp"
#include "mrnav/sim/metrics.hpp"
#include "mrnav/sim/scenario.hpp"
#include "mrnav/sim/world.hpp"

namespace mrnav::sim {

/// Where a run writes its files.
struct RunOptions {
  std::string out_dir;   ///< directory for events.log (created if missing); empty: no files
  bool write_log = true; ///< write events.log into out_dir (the hash is computed either way)
  std::string mh_record_path;  ///< when set (and MH is on): write MH plan inputs to this file (mh/recording.hpp)
  int mh_record_every = 10;    ///< record every n-th plan of each robot, >= 1 ...
  int mh_record_first = 0;     ///< ... from its plan number mh_record_first on (0: its first plan), >= 0
};

/// Percentiles of one module's wall time per call.
struct TimingSummary {
  std::string name;  ///< e.g. "sh_solve_us", "lh_plan_ms"
  double p50 = 0, p99 = 0, max = 0, mean = 0;
  std::uint64_t count = 0;
};

/// Everything `summary.json` holds.
/// Horizon of the estimator's prediction check in summary.json (estimation.prediction_error_*) [s].
inline constexpr double kPredictionCheckHorizon_s = 2.0;

struct RunSummary {
  std::string scenario;
  std::uint64_t seed = 0;
  std::string modules;
  double sim_time_s = 0;
  double wall_time_s = 0;
  double real_time_factor = 0;
  TaskSummary tasks;
  int collisions_static = 0, collisions_dynamic = 0, collisions_teammate = 0;  ///< contact episodes
  int collisions_outside_tasks = 0;
  double min_clearance_m = 0;
  std::string log_hash;
  std::uint64_t log_lines = 0;
  std::vector<TimingSummary> timing;
  std::uint64_t messages_sent = 0, messages_dropped = 0, messages_delivered = 0, messages_reordered = 0;
  // SH
  std::uint64_t sh_calls = 0, sh_interventions = 0, sh_infeasible = 0, sh_fallbacks = 0, sh_braking = 0,
                sh_least_violation = 0, sh_pinch_escapes = 0;
  double sh_intervention_mean_mps2 = 0, sh_intervention_max_mps2 = 0;
  // MH
  std::uint64_t mh_plans = 0, mh_failures = 0, mh_failures_by_stage[3] = {0, 0, 0}, mh_soft_used = 0, mh_partial = 0,
                mh_truncated = 0, mh_recorded = 0;
  std::uint64_t mh_dynamic_obstacles = 0, mh_dynamic_considered = 0, mh_hypotheses_considered = 0, mh_dynamic_rows = 0,
                mh_unseparable = 0;
  std::uint64_t mh_dsht_rows = 0, mh_dsht_pruned = 0, mh_dsht_not_formed = 0, mh_dsht_rejected = 0;
  std::uint64_t mh_reference_resets = 0;  ///< MH plans started from the sensed state (robot too far from its reference)
  std::uint64_t mh_messages_sent = 0, mh_messages_dropped = 0, mh_messages_delivered = 0, mh_messages_reordered = 0;
  /// Per-plan buffers (MediumHorizonParams::scratch_cap_mib): how many were freed over the run, and
  /// what the robots' planners keep, summed over the robots after each one's latest plan, now and
  /// at most over the run [MB].
  std::uint64_t mh_scratch_released = 0;
  double mh_scratch_kept_mb = 0, mh_scratch_kept_max_mb = 0;
  // MH behaviour estimation vs the simulator's ground truth (counted at every plan, per predicted obstacle)
  std::uint64_t est_predictions = 0, est_top_correct = 0, est_rotation_fits = 0;
  double est_center_error_mean_m = 0;
  /// Top-hypothesis position error kPredictionCheckHorizon_s after each plan (every predicted
  /// obstacle, against its true position then) [m].
  std::uint64_t est_prediction_errors = 0;
  double est_prediction_error_mean_m = 0, est_prediction_error_p50_m = 0, est_prediction_error_p95_m = 0;
  // LH
  std::uint64_t lh_tasks_assigned = 0, lh_replans = 0, lh_plan_failures = 0, lh_resends = 0;
  std::uint64_t deadlock_reports = 0;
  double peak_rss_mb = 0;

  /// The JSON text of summary.json (stable key names).
  std::string to_json() const;
  /// A few human-readable lines for the terminal.
  std::string to_text() const;
};

class Simulation {
 public:
  /// Builds the world, the robots and the coordinator. @throws mrnav::ConfigError or
  /// std::invalid_argument for a scenario that cannot be run (e.g. a module not available).
  explicit Simulation(const ScenarioParams& scenario, const RunOptions& options = {});
  ~Simulation();
  Simulation(const Simulation&) = delete;
  Simulation& operator=(const Simulation&) = delete;

  /// Steps until simulated time reaches min(t, end_time()).
  void run_until(TimeNs t);
  /// Steps to the end of the scenario. `on_progress(done_s, total_s)` is called about every
  /// simulated second (may be empty).
  template <class F>
  void run(F&& on_progress) {
    const TimeNs second = kNsPerSecond;
    while (now() < end_time()) {
      run_until(now() + second);
      on_progress(ns_to_seconds(now()), ns_to_seconds(end_time()));
    }
  }
  void run() {
    run([](double, double) {});
  }

  TimeNs now() const;
  TimeNs end_time() const;
  /// The metrics so far (wall time: time spent inside run_until).
  RunSummary summary() const;

  // ---- inspection (tests, examples) ----
  const ScenarioParams& scenario() const;
  const World& world() const;
  int num_robots() const;
  model::QuadState robot_state(int i) const;
  const TaskBook& task_book() const;
  /// Smallest clearance seen so far [m] (clipped at timing.clearance_cutoff_m).
  double min_clearance_m() const;
  std::string log_hash() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Peak resident set size of this process [MB] (from /proc/self/status; 0 if unknown).
double peak_rss_mb();

}  // namespace mrnav::sim
