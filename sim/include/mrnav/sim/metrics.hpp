// Run metrics (DESIGN §5): task bookkeeping (assigned → reached, collided or not), deadlocks at the
// end of a run, navigation durations, and constant-memory latency histograms for module timings.
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <vector>

#include "mrnav/core/fields.hpp"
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

/// One task: from LH's assignment of a goal until the robot arrives within the goal tolerance
/// (reached), LH replaces the goal first (abandoned) or the run ends (unfinished).
struct TaskRecord {
  int robot = 0;
  int task_id = 0;
  TimeNs assigned_ns = 0;
  TimeNs ended_ns = -1;            ///< when it was reached or abandoned; -1 while running
  bool abandoned = false;          ///< LH replaced the goal before the robot reached it
  int collisions = 0;              ///< collision episodes during the task (one already running at the assignment counts)
  double desired_duration_s = 0;   ///< duration of the desired trajectory when assigned
  bool running() const { return ended_ns < 0; }
  bool reached() const { return ended_ns >= 0 && !abandoned; }
  double duration_s() const { return ns_to_seconds(ended_ns - assigned_ns); }
};

/// Parameters of the task and deadlock metrics.
struct TaskParams {
  double goal_tolerance_m = 0.3;     ///< a task ends when the robot is this close to its goal [m], > 0
  double deadlock_min_s = 60.0;      ///< a task older than max(this, factor × desired duration), or no task for this long, is a deadlock [s], > 0
  double deadlock_factor = 3.0;      ///< see deadlock_min_s, > 0

  template <class V>
  void visit_fields(V& v) {
    v.field("goal_tolerance_m", goal_tolerance_m, "distance to the goal at which a task ends [m]", range::positive());
    v.field("deadlock_min_s", deadlock_min_s, "a robot whose task is older than max(this, deadlock_factor × its "
                                              "desired duration), or that has had no task for this long, is "
                                              "deadlocked [s]", range::positive());
    v.field("deadlock_factor", deadlock_factor, "a task older than this times its desired duration is a deadlock",
            range::positive());
  }
};

/// The paper's task metrics over a run (DESIGN §5, docs/simulator.md "Tasks and metrics"). The
/// categories tasks_completed, tasks_collided and tasks_abandoned are disjoint and make up
/// `tasks`, the rates' denominator; a collided task is one with a collision episode, whether it
/// was reached, abandoned or still running.
struct TaskSummary {
  int tasks = 0;                      ///< completed + collided + abandoned
  int tasks_completed = 0;            ///< reached without a collision
  int tasks_collided = 0;             ///< with at least one collision episode (reached, abandoned or running)
  int tasks_abandoned = 0;            ///< replaced before arrival, without a collision
  int tasks_unfinished = 0;           ///< running at the end without a collision (not in `tasks`)
  int tasks_collided_unfinished = 0;  ///< of tasks_collided: still running at the end
  int robots = 0;
  int robots_deadlocked = 0;          ///< task older than the deadlock threshold, or starved
  int robots_starved = 0;             ///< of robots_deadlocked: no task for longer than deadlock_min_s
  double avg_navigation_duration_s = 0;  ///< mean duration of the completed tasks [s]

  template <class V>
  void visit_fields(V& v) {
    v.field("robots", robots, "robots in the run");
    v.field("tasks", tasks, "tasks that ended or collided: completed + collided + abandoned (the rates' denominator)");
    v.field("tasks_completed", tasks_completed, "tasks reached without a collision episode");
    v.field("tasks_collided", tasks_collided, "tasks with a collision episode of any kind, reached or not");
    v.field("tasks_abandoned", tasks_abandoned, "tasks whose goal LH replaced before arrival, without a collision");
    v.field("tasks_unfinished", tasks_unfinished, "tasks running at the end without a collision (not in tasks)");
    v.field("tasks_collided_unfinished", tasks_collided_unfinished, "of tasks_collided, those still running at the end");
    v.field("robots_deadlocked", robots_deadlocked, "robots deadlocked at the end: current task older than "
                                                    "max(deadlock_min_s, deadlock_factor × desired duration), or starved");
    v.field("robots_starved", robots_starved, "of robots_deadlocked, robots without a task for longer than deadlock_min_s");
    v.field("avg_navigation_duration_s", avg_navigation_duration_s, "mean duration of the completed tasks [s]");
  }
};

/// One robot's state in the task metrics at some instant.
struct RobotTaskState {
  bool has_task = false;
  double task_age_s = 0;   ///< age of the current task [s] (0 without one)
  double idle_s = 0;       ///< time without a task [s] (0 with one, or once no task is expected)
  bool deadlocked = false;
  bool starved = false;    ///< deadlocked for lack of a task
};

/// Tracks every robot's current task and the ended ones.
class TaskBook {
 public:
  /// `task_limits[i]` (when given): robot i expects no task after that many have ended (a scripted
  /// robot's goal list), so time without a task after them is not starvation; -1 = no limit.
  TaskBook(int robots, const TaskParams& params, std::vector<int> task_limits = {});
  /// A new task starts for `robot` at `assigned_ns` (the previous one must have ended).
  /// `in_contact`: the robot is in a collision episode now, which then counts for this task.
  void assign(int robot, int task_id, TimeNs assigned_ns, double desired_duration_s, bool in_contact);
  /// The robot reached its goal: its current task ends. Returns false if it had none.
  bool reach(int robot, TimeNs now);
  /// LH gave the robot a new goal before it reached the current one: the task ends unreached,
  /// abandoned. Returns false if it had none.
  bool abandon(int robot, TimeNs now);
  /// A collision episode began for `robot`: counted in its current task, or as outside tasks.
  /// Returns true when the robot had a task.
  bool collision(int robot);
  bool has_task(int robot) const { return current_[robot] >= 0; }
  const TaskRecord* current(int robot) const { return current_[robot] >= 0 ? &records_[current_[robot]] : nullptr; }
  /// Robot `robot` at `now`: its task's age, its idle time, deadlocked or starved.
  RobotTaskState state(int robot, TimeNs now) const;
  bool deadlocked(int robot, TimeNs now) const { return state(robot, now).deadlocked; }
  TaskSummary summarize(TimeNs now) const;
  const std::vector<TaskRecord>& records() const { return records_; }
  /// Collision episodes that began while their robot had no task (a teammate contact once per robot).
  int collisions_outside_tasks() const { return collisions_outside_tasks_; }

 private:
  TaskParams params_;
  std::vector<TaskRecord> records_;
  std::vector<long> current_;       ///< index into records_ or -1
  std::vector<TimeNs> idle_since_;  ///< when the robot's last task ended (0: the run's start)
  std::vector<int> ended_;          ///< tasks ended per robot
  std::vector<int> task_limits_;
  int collisions_outside_tasks_ = 0;
};

}  // namespace mrnav::sim
