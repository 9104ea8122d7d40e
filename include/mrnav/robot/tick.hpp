// The robot's door per control tick (OnboardStack::step): a TickInput with what the robot senses,
// a TickOutput with what it commands and sends. Messages that arrive between ticks are handed to
// the robot as they arrive (OnboardStack::accept, OnboardStack::on_plan_message).
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "mrnav/comm/messages.hpp"
#include "mrnav/comm/plan_messages.hpp"
#include "mrnav/control/lee_controller.hpp"
#include "mrnav/core/box.hpp"
#include "mrnav/core/status.hpp"
#include "mrnav/core/time.hpp"
#include "mrnav/core/types.hpp"
#include "mrnav/mh/planner.hpp"
#include "mrnav/model/vehicle.hpp"
#include "mrnav/sh/safety_filter.hpp"

namespace mrnav::robot {

/// A sensed body (teammate or moving obstacle). The box has the body's true size, centred at the
/// sensed position.
struct SensedObject {
  std::uint32_t id = 0;                                ///< teammate index or obstacle id
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  ///< centre [m]
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();  ///< [m/s]
  AlignedBox<double, 3> box;
};

/// What one robot senses of the moving bodies at one instant, ids ascending. Reuse it: sensing
/// clears and refills it without allocating once it has grown.
struct SensedScene {
  std::vector<SensedObject> teammates;
  std::vector<SensedObject> obstacles;
  void reserve(std::size_t robots, std::size_t dynamic_obstacles) {
    teammates.reserve(robots);
    obstacles.reserve(dynamic_obstacles);
  }
};

/// The robot's sensors and its map of the static world during one step, asked on demand: the
/// robot asks only for what the step uses, so a step that neither plans nor filters takes no
/// sensing sweep (a sweep draws sensor noise). Answers stay valid until the step returns.
class Surroundings {
 public:
  virtual ~Surroundings() = default;
  /// The teammates and moving obstacles in range now (one sweep per step, on the first ask).
  virtual const SensedScene& scene() = 0;
  /// The moving obstacles in range now: scene().obstacles, or nothing without a sweep when the
  /// world has no moving obstacles.
  virtual const std::vector<SensedObject>& obstacles() = 0;
  /// The known static boxes intersecting `region` (MH's planning region), replacing `out`.
  virtual void static_boxes_in(const AlignedBox<double, 3>& region, std::vector<AlignedBox<double, 3>>& out) = 0;
  /// Up to `k` known static boxes within `radius` of `p`, nearest first (SH), replacing `out`.
  virtual void nearest_static_boxes(const Eigen::Vector3d& p, double radius, std::size_t k,
                                    std::vector<AlignedBox<double, 3>>& out) = 0;
};

/// What the robot is handed at a control tick.
struct TickInput {
  TimeNs now = 0;
  model::QuadState state;                 ///< the robot's sensed state
  Surroundings* surroundings = nullptr;   ///< what it senses around it (null: nothing)
  AlignedBox<double, 3> workspace = AlignedBox<double, 3>::empty();  ///< its box stays inside (empty: unbounded)
};

/// Everything one control tick computed for the controller (recorded in the event log).
struct ControlTick {
  control::ReferenceSample reference;
  Eigen::Vector3d desired_acceleration = Eigen::Vector3d::Zero();
  Eigen::Vector3d safe_acceleration = Eigen::Vector3d::Zero();
  sh::Outcome sh_outcome = sh::Outcome::Unchanged;
  control::ControlOutput output;  ///< the rotor speed commands among them
};

/// What the robot returns from a control tick: its commands, its messages, its plan's outcome.
struct TickOutput {
  ControlTick control;
  // The robot's side of the LH protocol, to the coordinator in this order.
  bool arrived = false;                          ///< the robot reached its goal at this tick (task_done reports it)
  std::optional<comm::TaskDone> task_done;       ///< on arrival, and re-sent while no new task comes
  std::optional<comm::DeadlockReport> deadlock;  ///< no progress along the desired trajectory: LH should re-plan
  std::optional<comm::StateReport> state_report; ///< the periodic report
  // Medium horizon.
  bool plan_begun = false;                       ///< an MH plan with a planning time began: compute it before it finishes
  bool planned = false;                          ///< an MH plan took effect (or failed) at this tick ...
  TimeNs plan_time = 0;                          ///< ... planned from what the robot knew at this time ...
  Status plan_status = Status::Ok;               ///< ... with this result
  const mh::MediumHorizonOutput<double, 3>* plan = nullptr;  ///< ... and this output (when planned)
  View<mh::PredictedObstacle<double, 3>> predictions;        ///< the moving obstacles as the plan predicted them
  bool send_plan = false;                        ///< plan_message goes to every teammate
  comm::PlanBroadcast3d plan_message;
};

}  // namespace mrnav::robot
