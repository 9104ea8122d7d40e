// Messages between the robots and the central long-horizon coordinator (DESIGN §1, §6.1). They
// cross the simulated lossy channel: any of them can be dropped, delayed, re-ordered or (after a
// re-send) duplicated, so each names the task and plan it is about.
#pragma once

#include <cstdint>

#include <Eigen/Core>

#include "mrnav/core/piecewise_curve.hpp"
#include "mrnav/core/time.hpp"

namespace mrnav::comm {

/// Per robot, 1, 2, ... (0 = no task yet).
using TaskId = std::uint64_t;
/// Per robot, increases with every assignment and every re-plan, across tasks (0 = none). A robot
/// takes an assignment only if its plan id is larger than the one it holds.
using PlanId = std::uint64_t;

/// LH -> robot: go to `goal` along `desired_trajectory` (t = 0 at `start_time`).
struct TaskAssignment {
  int robot = -1;
  TaskId task_id = 0;
  PlanId plan_id = 0;
  Eigen::Vector3d goal = Eigen::Vector3d::Zero();         ///< [m]
  mrnav::PiecewiseCurve<double, 3> desired_trajectory;    ///< piecewise linear, from where the robot was
  TimeNs start_time = 0;                                  ///< simulated time of the trajectory's t = 0 [ns]
  TimeNs sent_time = 0;                                   ///< when LH sent this copy [ns]
};

/// Robot -> LH: the robot reached the goal of task `task_id` at `position`.
struct TaskDone {
  int robot = -1;
  TaskId task_id = 0;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  ///< [m]
  TimeNs time = 0;                                     ///< when the robot sent it [ns]
};

/// Robot -> LH: no progress along the desired trajectory of plan `plan_id` for too long (a
/// deadlock the robot could not resolve locally); please re-plan from `position`.
struct DeadlockReport {
  int robot = -1;
  TaskId task_id = 0;
  PlanId plan_id = 0;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  ///< [m]
  TimeNs time = 0;                                     ///< [ns]
};

/// Robot -> LH (optional, periodic): where the robot is and which plan it follows. Lets LH notice
/// a lost assignment.
struct StateReport {
  int robot = -1;
  TaskId task_id = 0;
  PlanId plan_id = 0;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  ///< [m]
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();  ///< [m/s]
  TimeNs time = 0;                                     ///< [ns]
};

}  // namespace mrnav::comm
