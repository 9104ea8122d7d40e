// The run's metrics as events happen (DESIGN §5): tasks (assigned, reached, abandoned), collision
// episodes of every kind with their durations, streaks of failed MH plans, the smallest clearance.
// Every event that a metric depends on is also written to the event log (T, C, X, P failure_streak
// and the closing E line), so that the log alone suffices to recount the summary's metrics.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "mrnav/core/time.hpp"
#include "mrnav/sim/collision.hpp"
#include "mrnav/sim/metrics.hpp"
#include "mrnav/sim/recorder.hpp"
#include "mrnav/sim/summary.hpp"

namespace mrnav::sim {

class RunMetrics {
 public:
  /// `task_limits`: see TaskBook; clearances are clipped at `clearance_cutoff_m`. The recorder
  /// must outlive this object.
  RunMetrics(int robots, const TaskParams& params, std::vector<int> task_limits, double clearance_cutoff_m,
             Recorder& recorder);

  /// LH's assignment of task `task_id` (a new goal) reached robot `robot` at `now`; the task runs
  /// from `assigned_ns`, when LH planned it. A task the robot still had is abandoned.
  void task_assigned(TimeNs now, int robot, int task_id, TimeNs assigned_ns, double desired_duration_s,
                     const Eigen::Vector3d& goal);
  /// Robot `robot` arrived at its goal at `now`, at `position`.
  void task_reached(TimeNs now, int robot, int task_id, const Eigen::Vector3d& position);
  /// The contacts of a ground-truth check at `now` (sorted, as CollisionChecker::check returns
  /// them) and the robots' positions then.
  void contacts(TimeNs now, const std::vector<Contact>& current, const std::vector<RobotBody>& bodies);
  /// An MH plan of robot `robot` at `now` succeeded (`ok`) or failed.
  void mh_plan(TimeNs now, int robot, bool ok);
  /// Per-robot clearances of a check.
  void clearances(const std::vector<double>& per_robot);
  /// The run reached its end at `now`: open failure streaks are logged, then the E line.
  void finish(TimeNs now);

  bool finished() const { return finished_; }
  const TaskBook& task_book() const { return tasks_; }
  double min_clearance_m() const { return min_clearance_; }
  /// The metrics at `now` into `s` (tasks, collisions, per_robot, mh.longest_failure_streak_s,
  /// mh.failure_streaks_logged, min_clearance_m, finished, clean).
  void fill(TimeNs now, RunSummary& s) const;

 private:
  struct Streak {
    TimeNs since = -1;  ///< first failed plan of the current streak; -1: none
    std::uint64_t plans = 0;
    double longest_s = 0;
  };
  void episode_begins(TimeNs now, const Contact& c, const RobotBody& body);
  void episode_ends(const EndedContact& e);
  void end_streak(TimeNs now, int robot, bool open);
  bool in_contact(int robot) const;

  Recorder& recorder_;
  TaskBook tasks_;
  ContactTracker tracker_;
  std::vector<Contact> entered_;
  std::vector<EndedContact> ended_;
  CollisionSummary collisions_;
  std::vector<int> robot_episodes_;
  std::vector<Streak> streaks_;
  std::uint64_t streaks_logged_ = 0;
  double min_clearance_ = 0;
  bool finished_ = false;
  TimeNs end_ns_ = 0;
};

}  // namespace mrnav::sim
