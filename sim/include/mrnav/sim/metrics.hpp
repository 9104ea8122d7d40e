// Run metrics (DESIGN §5): task bookkeeping (assigned → reached, collided or not), deadlocks at the
// end of a run, navigation durations, and constant-memory latency histograms for module timings.
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <vector>

#include "mrnav/core/time.hpp"

namespace mrnav::sim {

/// Constant-memory latency histogram (log-spaced buckets, ~3 % relative resolution) with exact
/// count, sum and max. Values are non-negative (e.g. microseconds).
class LatencyHistogram {
 public:
  void add(double v);
  std::uint64_t count() const { return count_; }
  double max() const { return count_ ? max_ : 0.0; }
  double mean() const { return count_ ? sum_ / static_cast<double>(count_) : 0.0; }
  /// Value at quantile q in [0, 1] (bucket midpoint; exact max for q = 1).
  double quantile(double q) const;
  void merge(const LatencyHistogram& o);

 private:
  static constexpr int kSub = 32;        // sub-buckets per power of two
  static constexpr int kMinExp = -20;    // smallest power of two tracked (~1e-6)
  static constexpr int kMaxExp = 40;     // largest (~1e12)
  static constexpr int kBuckets = (kMaxExp - kMinExp) * kSub + 2;
  static int bucket_of(double v);
  static double bucket_mid(int b);
  std::array<std::uint64_t, kBuckets> buckets_{};
  std::uint64_t count_ = 0;
  double sum_ = 0.0;
  double max_ = 0.0;
};

/// Outcome of one task.
struct TaskRecord {
  int robot = 0;
  int task_id = 0;
  TimeNs assigned_ns = 0;
  TimeNs ended_ns = -1;            ///< -1 while running
  int collisions = 0;              ///< collision episodes during the task
  double desired_duration_s = 0;   ///< duration of the desired trajectory when assigned
  bool abandoned = false;          ///< LH replaced the goal before it was reached (ended_ns: when)
  bool ended() const { return ended_ns >= 0 && !abandoned; }
  double duration_s() const { return ns_to_seconds(ended_ns - assigned_ns); }
};

/// Parameters of the task and deadlock metrics.
struct TaskParams {
  double goal_tolerance_m = 0.3;     ///< a task ends when the robot is this close to its goal [m], > 0
  double deadlock_min_s = 60.0;      ///< a task older than max(this, factor × desired duration) is a deadlock [s], > 0
  double deadlock_factor = 3.0;      ///< see deadlock_min_s, > 0

  template <class V>
  void visit_fields(V& v) {
    v.field("goal_tolerance_m", goal_tolerance_m, "distance to the goal at which a task ends [m]");
    v.field("deadlock_min_s", deadlock_min_s, "minimum task age counted as a deadlock [s]");
    v.field("deadlock_factor", deadlock_factor, "a task older than this times its desired duration is a deadlock");
  }
};

/// Aggregated task metrics of a run (the paper's four metrics plus details).
struct TaskSummary {
  int tasks = 0;             ///< ended tasks (goal reached)
  int tasks_collided = 0;    ///< ended tasks with at least one collision
  int tasks_completed = 0;   ///< ended tasks without collision
  int tasks_unfinished = 0;  ///< tasks still running at the end
  int tasks_unfinished_collided = 0;
  int tasks_abandoned = 0;   ///< goals LH replaced before they were reached (deadlock resolution)
  int robots = 0;
  int robots_deadlocked = 0;
  double avg_navigation_duration_s = 0;  ///< mean duration of completed (collision-free) tasks
};

/// Tracks every robot's current task and the ended ones.
class TaskBook {
 public:
  TaskBook(int robots, const TaskParams& params);
  /// A new task starts for `robot` (ends nothing: the previous one must have ended).
  void assign(int robot, int task_id, TimeNs now, double desired_duration_s);
  /// The robot reached its goal: its current task ends. Returns false if it had none.
  bool reach(int robot, TimeNs now);
  /// LH gave the robot a new goal before it reached the current one: the task ends unreached
  /// (counted apart from the rates). Returns false if it had none.
  bool abandon(int robot, TimeNs now);
  /// A collision episode started for `robot` (counted in its current task, if any).
  void collision(int robot);
  bool has_task(int robot) const { return current_[robot] >= 0; }
  const TaskRecord* current(int robot) const { return current_[robot] >= 0 ? &records_[current_[robot]] : nullptr; }
  /// True when the robot's current task has run longer than the deadlock threshold at `now`.
  bool deadlocked(int robot, TimeNs now) const;
  TaskSummary summarize(TimeNs now) const;
  const std::vector<TaskRecord>& records() const { return records_; }
  int collisions_outside_tasks() const { return collisions_outside_tasks_; }

 private:
  TaskParams params_;
  std::vector<TaskRecord> records_;
  std::vector<long> current_;  ///< index into records_ or -1
  int collisions_outside_tasks_ = 0;
};

}  // namespace mrnav::sim
