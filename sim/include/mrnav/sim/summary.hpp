// What a run reports (summary.json): every figure is declared once, in a field list that writes
// summary.json (mrnav::to_json) and its reference (docs/summary-reference.md). The robots' own
// counters (SH filter, MH planner, DSHT agent, LH coordinator) are declared by their modules and
// embedded here, added up over the robots by mrnav::add_fields; the field lists below declare the
// rest. The definitions of the task, collision and deadlock metrics are those of DESIGN §5.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "mrnav/core/fields.hpp"
#include "mrnav/lh/coordinator_stats.hpp"
#include "mrnav/mh/dsht_counters.hpp"
#include "mrnav/robot/mh_counters.hpp"
#include "mrnav/sh/safety_filter_counters.hpp"
#include "mrnav/sim/metrics.hpp"
#include "mrnav/sim/peer_metrics.hpp"

namespace mrnav::sim {

/// Horizon of the estimator's prediction check (mh.estimation.prediction_error_*) [s].
inline constexpr double kPredictionCheckHorizon_s = 2.0;
/// Streaks of failed MH plans longer than this are listed in the event log [s].
inline constexpr double kFailureStreakLog_s = 5.0;

/// Percentiles of one module's wall time per call (machine-dependent).
struct TimingStats {
  double p50 = 0, p99 = 0, max = 0, mean = 0;
  std::uint64_t count = 0;

  template <class V>
  void visit_fields(V& v) {
    v.field("p50", p50, "median");
    v.field("p99", p99, "99th percentile");
    v.field("max", max, "largest");
    v.field("mean", mean, "mean");
    v.field("count", count, "calls measured");
  }
};

/// Wall time of the modules per call.
struct ModuleTimings {
  TimingStats lh_plan_ms, sh_solve_us, control_us, physics_us, collision_us;
  TimingStats mh_plan_ms, mh_goal_ms, mh_search_ms, mh_opt_ms;

  template <class V>
  void visit_fields(V& v) {
    v.field("lh_plan_ms", lh_plan_ms, "LH planner call [ms]");
    v.field("sh_solve_us", sh_solve_us, "SH filter call [µs]");
    v.field("control_us", control_us, "one robot's control tick, SH included [µs]");
    v.field("physics_us", physics_us, "one physics step of every body [µs]");
    v.field("collision_us", collision_us, "one ground-truth collision check of every robot [µs]");
    v.field("mh_plan_ms", mh_plan_ms, "MH plan [ms]");
    v.field("mh_goal_ms", mh_goal_ms, "MH goal selection [ms]");
    v.field("mh_search_ms", mh_search_ms, "MH discrete search [ms]");
    v.field("mh_opt_ms", mh_opt_ms, "MH trajectory optimisation [ms]");
  }
};

/// Total duration of the collision episodes of each kind [s] (episodes still running at the end
/// count up to then; a teammate contact once per pair).
struct CollisionSeconds {
  double static_boxes = 0, dynamic = 0, teammate = 0, ground = 0, boundary = 0;

  template <class V>
  void visit_fields(V& v) {
    v.field("static", static_boxes, "with static boxes [s]");
    v.field("dynamic", dynamic, "with moving obstacles [s]");
    v.field("teammate", teammate, "between teammates, once per pair [s]");
    v.field("ground", ground, "with the ground [s]");
    v.field("boundary", boundary, "across the workspace's other faces [s]");
  }
};

/// One collision episode, where and when it began.
struct EpisodeNote {
  double t_s = 0;
  int robot = 0;
  std::string kind;          ///< static, dynamic, teammate, ground, boundary
  std::int64_t other = 0;    ///< as in the event log's C line
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  ///< the robot's, at the first contact [m]

  template <class V>
  void visit_fields(V& v) {
    v.field("t_s", t_s, "when it began [s]");
    v.field("robot", robot, "robot");
    v.field("kind", kind, "static, dynamic, teammate, ground or boundary");
    v.field("other", other, "static box, obstacle, teammate, 0 (ground) or workspace face");
    v.field("position", position, "the robot's position at the first contact [m]");
  }
};

/// The first episodes of a run are listed in its summary (the rest only in the event log).
inline constexpr std::size_t kListedEpisodes = 20;

/// Collision episodes: one per (robot, object) pair from first contact to separation.
struct CollisionSummary {
  int episodes = 0;  ///< all kinds (a teammate contact once per pair)
  int static_boxes = 0, dynamic = 0, teammate = 0, ground = 0, boundary = 0;
  int outside_tasks = 0;  ///< robot episodes begun while the robot had no task
  CollisionSeconds seconds;
  std::vector<EpisodeNote> first;  ///< the first kListedEpisodes episodes (a teammate contact once)

  template <class V>
  void visit_fields(V& v) {
    v.field("episodes", episodes, "collision episodes of every kind (a teammate contact once per pair)");
    v.field("static", static_boxes, "episodes with a static box (one per box touched)");
    v.field("dynamic", dynamic, "episodes with a moving obstacle");
    v.field("teammate", teammate, "episodes between two robots, once per pair");
    v.field("ground", ground, "episodes of a robot's box below the ground (z = workspace min z)");
    v.field("boundary", boundary, "episodes of a robot's box across another face of the workspace");
    v.field("outside_tasks", outside_tasks, "episodes begun while the robot had no task (per robot)");
    v.field("seconds", seconds, "total duration of the episodes");
    v.field("first", first, "the first 20 episodes, in order (all of them are C lines of the event log)");
  }
};

struct MessageCounts {
  std::uint64_t sent = 0, dropped = 0, delivered = 0, reordered = 0;

  template <class V>
  void visit_fields(V& v) {
    v.field("sent", sent, "messages sent");
    v.field("dropped", dropped, "lost (drops and outages)");
    v.field("delivered", delivered, "delivered by the end");
    v.field("reordered", reordered, "delivered after a message sent later on the same link");
  }
};

/// SH filter counters, summed over the robots, and the figures made from them.
struct ShSummary {
  sh::SafetyFilterCounters counters;
  std::uint64_t fallbacks = 0;        ///< counters.fallbacks()
  double intervention_mean_mps2 = 0;  ///< counters.intervention_sum_mps2 / counters.calls

  template <class V>
  void visit_fields(V& v) {
    counters.visit_fields(v);
    v.field("fallbacks", fallbacks, "calls that needed a fallback (softened, recovering, least_violation or braking)");
    v.field("intervention_mean_mps2", intervention_mean_mps2, "mean |a_safe - a_des| over calls [m/s²]");
  }
};

struct ScratchSummary {
  std::uint64_t released = 0;
  double kept_mb = 0, kept_max_mb = 0;

  template <class V>
  void visit_fields(V& v) {
    v.field("released", released, "per-plan buffers freed above scratch_cap_mib");
    v.field("kept_mb", kept_mb, "buffers the planners keep after their latest plans, summed [MB]");
    v.field("kept_max_mb", kept_max_mb, "the most kept_mb was over the run [MB]");
  }
};

/// The on-board behaviour estimation scored against the simulator's ground truth.
struct EstimationSummary {
  std::uint64_t predictions = 0, top_hypothesis_correct = 0;
  double top_hypothesis_accuracy = 0;
  std::uint64_t rotation_fits = 0;
  double rotation_center_error_mean_m = 0;
  double prediction_horizon_s = kPredictionCheckHorizon_s;
  std::uint64_t prediction_errors = 0;
  double prediction_error_mean_m = 0, prediction_error_p50_m = 0, prediction_error_p95_m = 0;

  template <class V>
  void visit_fields(V& v) {
    v.field("predictions", predictions, "predicted obstacles moved by a behaviour model (rotation, interactive), over all plans");
    v.field("top_hypothesis_correct", top_hypothesis_correct, "of which the most probable hypothesis has the true kinds");
    v.field("top_hypothesis_accuracy", top_hypothesis_accuracy, "top_hypothesis_correct / predictions");
    v.field("rotation_fits", rotation_fits, "rotation hypotheses on rotating obstacles");
    v.field("rotation_center_error_mean_m", rotation_center_error_mean_m, "their mean horizontal centre error [m]");
    v.field("prediction_horizon_s", prediction_horizon_s, "horizon of the prediction check [s]");
    v.field("prediction_errors", prediction_errors, "predictions of every obstacle scored (those due before the end)");
    v.field("prediction_error_mean_m", prediction_error_mean_m, "mean position error of the top hypothesis [m]");
    v.field("prediction_error_p50_m", prediction_error_p50_m, "its median [m]");
    v.field("prediction_error_p95_m", prediction_error_p95_m, "its 95th percentile [m]");
  }
};

/// MH planner and DSHT agent counters, summed over the robots, and what the simulator measured
/// of the planning.
struct MhSummary {
  robot::MhCounters counters;
  mh::DshtCounters dsht;
  std::uint64_t pruned = 0;                  ///< dsht.pruned + dsht.released
  double longest_failure_streak_s = 0;       ///< the longest run of failed plans of any robot [s]
  std::uint64_t failure_streaks_logged = 0;  ///< streaks longer than kFailureStreakLog_s
  std::uint64_t recorded = 0;
  MessageCounts messages;
  ScratchSummary scratch;
  EstimationSummary estimation;

  template <class V>
  void visit_fields(V& v) {
    counters.visit_fields(v);
    v.field("longest_failure_streak_s", longest_failure_streak_s, "longest streak of failed plans of any robot, "
                                                                  "from its first failure to the next success [s]");
    v.field("failure_streaks_logged", failure_streaks_logged, "failure streaks longer than 5 s (P ... failure_streak lines)");
    v.field("recorded", recorded, "plan inputs written by --mh-record");
    dsht.visit_fields(v);
    v.field("pruned", pruned, "DSHTs pruned or released (dsht_pruned + dsht_released)");
    v.field("messages", messages, "robot-to-robot plan broadcasts");
    v.field("scratch", scratch, "per-plan buffers");
    v.field("estimation", estimation, "behaviour estimation against the ground truth (docs/behavior-estimation.md)");
  }
};

/// The LH coordinator's counters and the deadlock reports the robots sent it.
struct LhSummary {
  lh::CoordinatorStats coordinator;
  std::uint64_t deadlock_reports = 0;

  template <class V>
  void visit_fields(V& v) {
    coordinator.visit_fields(v);
    v.field("deadlock_reports", deadlock_reports, "deadlock reports the robots sent");
  }
};

/// LH's prior map against the true static world, and what the robots sensed of the world.
struct MapSummary {
  std::uint64_t true_boxes = 0;     ///< static boxes of the world
  std::uint64_t prior_boxes = 0;    ///< boxes of LH's prior map (0 without LH)
  std::uint64_t prior_missing = 0;  ///< true boxes the prior map lacks
  std::uint64_t prior_moved = 0;    ///< true boxes the prior map has elsewhere
  std::uint64_t prior_extra = 0;    ///< prior boxes that are not in the world
  std::uint64_t local_boxes_min = 0, local_boxes_max = 0;  ///< boxes in a robot's local map at the end
  double local_boxes_mean = 0;
  double local_known_share = 0;        ///< local_boxes_mean / true_boxes (0 without boxes)
  std::uint64_t sensings = 0;          ///< static sensing instants, all robots
  std::uint64_t mh_unknown_boxes = 0;  ///< true boxes in MH's planning regions not yet sensed, summed over plans

  template <class V>
  void visit_fields(V& v) {
    v.field("true_boxes", true_boxes, "static boxes of the world");
    v.field("prior_boxes", prior_boxes, "boxes of LH's prior map (0 without LH)");
    v.field("prior_missing", prior_missing, "true boxes the prior map lacks (world.prior.missing_share)");
    v.field("prior_moved", prior_moved, "true boxes the prior map has shifted (world.prior.moved_share)");
    v.field("prior_extra", prior_extra, "prior boxes that are not in the world (world.prior.extra_count)");
    v.field("local_boxes_min", local_boxes_min, "fewest boxes in a robot's local map at the end");
    v.field("local_boxes_max", local_boxes_max, "most boxes in a robot's local map at the end");
    v.field("local_boxes_mean", local_boxes_mean, "boxes in a robot's local map at the end, mean over the robots");
    v.field("local_known_share", local_known_share, "local_boxes_mean / true_boxes");
    v.field("sensings", sensings, "static sensing instants (at each MH plan, and when SH's radius needs one), all robots");
    v.field("mh_unknown_boxes", mh_unknown_boxes,
            "true boxes in MH's planning regions that the robot had not sensed, summed over the plans");
  }
};

/// One robot at the end of the run.
struct RobotSummary {
  int robot = 0;
  int tasks_completed = 0, tasks_collided = 0, tasks_abandoned = 0;
  int collision_episodes = 0;  ///< its own episodes (a teammate contact counts for both robots)
  bool has_task = false;
  double task_age_s = 0, idle_s = 0;
  bool deadlocked = false, starved = false;
  double longest_failure_streak_s = 0;
  std::uint64_t local_boxes = 0;  ///< static boxes in its local map

  template <class V>
  void visit_fields(V& v) {
    v.field("robot", robot, "robot id");
    v.field("tasks_completed", tasks_completed, "its completed tasks");
    v.field("tasks_collided", tasks_collided, "its collided tasks");
    v.field("tasks_abandoned", tasks_abandoned, "its abandoned tasks");
    v.field("collision_episodes", collision_episodes, "its collision episodes (a teammate contact counts for both)");
    v.field("has_task", has_task, "it has a task at the end");
    v.field("task_age_s", task_age_s, "age of that task [s]");
    v.field("idle_s", idle_s, "time without a task at the end [s] (0 once no task is expected)");
    v.field("deadlocked", deadlocked, "deadlocked at the end");
    v.field("starved", starved, "deadlocked for lack of a task");
    v.field("longest_failure_streak_s", longest_failure_streak_s, "its longest streak of failed MH plans [s]");
    v.field("local_boxes", local_boxes, "static boxes in its local map (the ones it has sensed)");
  }
};

/// Everything summary.json holds.
struct RunSummary {
  std::string scenario;
  std::uint64_t seed = 0;
  std::string modules;
  double sim_time_s = 0;
  double wall_time_s = 0;
  double real_time_factor = 0;
  int threads = 1;
  double cpu_time_s = 0;
  bool finished = false;  ///< the run reached its end (the event log's E line)
  bool clean = false;     ///< no collision episode of any kind, no deadlocked robot, no abandoned task
  TaskSummary tasks;
  CollisionSummary collisions;
  double min_clearance_m = 0;
  std::string log_hash;
  std::uint64_t log_lines = 0;
  ModuleTimings timing;
  MessageCounts messages;  ///< the robot <-> LH link
  ShSummary sh;
  MhSummary mh;
  LhSummary lh;
  MapSummary maps;
  std::vector<RobotSummary> per_robot;
  PeerSummary benchmark;  ///< the peer planners' metrics (scenario benchmark.enabled)
  double peak_rss_mb = 0;

  template <class V>
  void visit_fields(V& v) {
    v.field("scenario", scenario, "scenario name");
    v.field("seed", seed, "scenario seed");
    v.field("modules", modules, "modules on (lh, mh, sh)");
    v.field("sim_time_s", sim_time_s, "simulated time [s]");
    v.field("wall_time_s", wall_time_s, "wall time spent stepping [s] (machine-dependent)");
    v.field("real_time_factor", real_time_factor, "sim_time_s / wall_time_s (machine-dependent)");
    v.field("threads", threads, "threads that ran the robots' work: the MH plans in flight with a planning time (timing.mh_latency_s > 0), else each control tick's steps (the log does not depend on it)");
    v.field("cpu_time_s", cpu_time_s, "CPU time of the process while stepping, all threads [s] (machine-dependent)");
    v.field("finished", finished, "the run reached its end");
    v.field("clean", clean, "no collision episode of any kind, no deadlocked robot and no abandoned task");
    tasks.visit_fields(v);
    v.field("collisions", collisions, "collision episodes by kind");
    v.field("min_clearance_m", min_clearance_m, "smallest distance of a robot's box to any obstacle, teammate, the "
                                                "ground or a workspace face, clipped at timing.clearance_cutoff_m [m]");
    v.field("log_hash", log_hash, "FNV-1a hash of the event log");
    v.field("log_lines", log_lines, "lines of the event log");
    v.field("timing", timing, "module wall times (machine-dependent)");
    v.field("messages", messages, "the robot <-> LH link");
    v.field("sh", sh, "SH filter");
    v.field("mh", mh, "MH planner");
    v.field("lh", lh, "LH coordinator");
    v.field("maps", maps, "LH's prior map against the truth; the robots' local maps");
    v.field("per_robot", per_robot, "each robot at the end");
    v.field("benchmark", benchmark, "the metrics of the peer planners' circle benchmarks (all 0 unless enabled)");
    v.field("peak_rss_mb", peak_rss_mb, "peak resident memory of the process [MB] (machine-dependent)");
  }

  /// The JSON text of summary.json.
  std::string to_json() const;
  /// A few human-readable lines for the terminal.
  std::string to_text() const;
};

}  // namespace mrnav::sim
