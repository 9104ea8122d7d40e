// Central long-horizon coordinator (LH-NDM, DESIGN §1 and §6.1): holds each robot's task, draws a
// new goal and desired trajectory when a robot reports its task done, re-plans from the robot's
// position when it reports a deadlock it cannot resolve locally. Pure logic: the simulator moves
// its messages over the lossy channel and calls it; it copes with lost, late, duplicated and
// re-ordered messages by naming every task and plan.
#pragma once

#include <cstddef>
#include <limits>
#include <memory>
#include <vector>

#include <Eigen/Core>

#include "mrnav/comm/messages.hpp"
#include "mrnav/core/fields.hpp"
#include "mrnav/core/rng.hpp"
#include "mrnav/core/status.hpp"
#include "mrnav/core/time.hpp"
#include "mrnav/lh/coordinator_stats.hpp"
#include "mrnav/lh/desired_trajectory.hpp"
#include "mrnav/lh/goal_sampler.hpp"
#include "mrnav/map/static_map.hpp"

namespace mrnav::lh {

struct CoordinatorParams {
  LongHorizonParams planner;           ///< A* and desired trajectories
  GoalSamplerParams goals;             ///< goal drawing
  int max_replans_per_task = -1;       ///< deadlock re-plans towards one goal before a new goal is drawn, >= 0; -1 = never a new goal (the paper's LH: it only re-plans)
  int max_goal_attempts = 20;          ///< goals drawn and planned to per assignment before giving up, >= 1
  double resend_after_s = 2.0;         ///< a report on an older plan made this long after the current one was sent means it was lost [s], >= 0
  double min_resend_interval_s = 1.0;  ///< at most one re-send per robot per this long [s], >= 0

  template <class V>
  void visit_fields(V& v) {
    v.field("planner", planner, "A* and desired trajectories");
    v.field("goals", goals, "goal drawing");
    v.field("max_replans_per_task", max_replans_per_task,
            "deadlock re-plans towards one goal before a new goal is drawn; -1 = never (the paper's LH: it only re-plans)",
            range::at_least(-1));
    v.field("max_goal_attempts", max_goal_attempts, "goals drawn and planned to per assignment before giving up", range::in(1, 1e4));
    v.field("resend_after_s", resend_after_s,
            "a report on an older plan made this long after the current plan was sent means the "
            "assignment was lost and is sent again [s]", range::in(0.0, 1e7));
    v.field("min_resend_interval_s", min_resend_interval_s, "at most one re-send per robot per this long [s]", range::in(0.0, 1e7));
  }
  void validate() const { planner.validate(); }
};

/// What the coordinator knows about one robot.
struct RobotTask {
  int robot = -1;
  map::Box3 robot_box;                  ///< shape relative to the robot's position
  comm::TaskAssignment assignment;      ///< the current task and plan (task_id 0: none yet)
  TimeNs plan_sent_time = 0;            ///< when the current plan was first sent [ns]
  TimeNs last_resend_time = std::numeric_limits<TimeNs>::min();  ///< [ns]
  int replans = 0;                      ///< deadlock re-plans for the current task
  Eigen::Vector3d last_position = Eigen::Vector3d::Zero();  ///< from the latest report [m]
  Rng rng{0};                           ///< this robot's goal stream
  bool scripted = false;                ///< goals come from `script` (in order) instead of the sampler
  std::vector<Eigen::Vector3d> script;  ///< scripted goals [m]
  std::size_t next_script = 0;          ///< index of the next scripted goal
  bool has_task() const { return assignment.task_id != 0; }
};

/// Hooks around every planner call (the simulator reads its wall clock here for
/// timing.lh_plan_ms; the library never does).
class PlanObserver {
 public:
  virtual ~PlanObserver() = default;
  virtual void on_plan_begin(int /*robot*/) {}
  virtual void on_plan_end(int /*robot*/, const LongHorizonResult& /*result*/) {}
};

/// The central coordinator. Plans on `prior_map` (empty for the LH ablation: straight lines) and
/// draws goals free in `goal_map` (the true static map, so that goals are never inside
/// obstacles). Both maps must outlive it. Deterministic: robot i's goals come from
/// rng.stream("lh_goals", i); robots are kept in the order they were added.
///
/// Message rules (every `handle` appends its answers to `out` and returns Ok when it sent an
/// assignment, Skipped when it ignored the report, or the planning failure):
/// - TaskDone for the current task -> a new task (new goal, from the reported position). A
///   duplicate names an old task: ignored, unless it shows a lost assignment (below).
/// - DeadlockReport for the current plan -> re-plan to the same goal from the reported position.
///   With max_replans_per_task = -1 the goal is never given up: a re-plan that finds no path
///   sends nothing (the robot keeps its trajectory and its next report tries again). Otherwise,
///   after max_replans_per_task re-plans for one task, or when the re-plan fails, a new goal.
///   Reports naming an older plan are stale: ignored (unless lost, below); newer ones too.
/// - StateReport: updates the position; a robot without a task gets one.
/// - Lost assignment: a report naming an older plan, made at least resend_after_s after the
///   current plan was sent, re-sends the current assignment (at most once per
///   min_resend_interval_s).
/// When no goal can be planned to, the robot keeps its old trajectory and the next report of it
/// triggers another attempt.
class Coordinator {
 public:
  using Vector3 = Eigen::Vector3d;
  using Out = std::vector<comm::TaskAssignment>;

  Coordinator(const map::StaticMap& prior_map, const map::StaticMap& goal_map, const map::Box3& workspace,
              const CoordinatorParams& params, const Rng& rng);
  ~Coordinator();
  Coordinator(const Coordinator&) = delete;
  Coordinator& operator=(const Coordinator&) = delete;

  void set_plan_observer(PlanObserver* observer) { observer_ = observer; }

  /// Registers a robot (id not yet known, else InvalidInput) and assigns its first task. With a
  /// `goal_script`, the robot's goals are those points in order (scripted scenarios and tests);
  /// after the last one it gets no new task.
  Status add_robot(int robot, const map::Box3& robot_box, const Vector3& position, TimeNs now, Out& out,
                   const std::vector<Vector3>* goal_script = nullptr);
  Status handle(const comm::TaskDone& m, TimeNs now, Out& out);
  Status handle(const comm::DeadlockReport& m, TimeNs now, Out& out);
  Status handle(const comm::StateReport& m, TimeNs now, Out& out);
  /// A new task for `robot` from `position` now, whatever it is doing.
  Status assign_new_task(int robot, const Vector3& position, TimeNs now, Out& out);

  /// nullptr for an unknown id.
  const RobotTask* robot(int id) const;
  const std::vector<RobotTask>& robots() const { return robots_; }
  const CoordinatorStats& stats() const { return stats_; }
  const CoordinatorParams& params() const { return params_; }
  /// The most recent planner call's result.
  const LongHorizonResult& last_plan() const { return plan_; }

 private:
  RobotTask* find(int id);
  LongHorizonPlanner& planner_for(const map::Box3& robot_box);
  Status plan(const RobotTask& r, const Vector3& from, const Vector3& goal);
  Status new_task(RobotTask& r, const Vector3& from, TimeNs now, Out& out);
  void send_new_plan(RobotTask& r, TimeNs now, Out& out);
  Status stale(RobotTask& r, TimeNs report_time, TimeNs now, Out& out);

  const map::StaticMap* prior_map_;
  const map::StaticMap* goal_map_;
  map::Box3 workspace_;
  CoordinatorParams params_;
  Rng rng_;
  GoalSampler sampler_;
  std::vector<RobotTask> robots_;
  std::vector<std::unique_ptr<LongHorizonPlanner>> planners_;  ///< one per distinct robot box
  LongHorizonResult plan_;
  std::vector<Vector3> avoid_;
  PlanObserver* observer_ = nullptr;
  CoordinatorStats stats_;
};

}  // namespace mrnav::lh
