// The simulator's recording part: the event log's header, the robots' state records and the
// obstacles' records (docs/simulator.md, "The event log"), and with --mh-record the MH plan
// inputs (mh/recording.hpp).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "mrnav/mh/planner.hpp"
#include "mrnav/model/vehicle.hpp"
#include "mrnav/robot/modules.hpp"
#include "mrnav/robot/tick.hpp"
#include "mrnav/sim/quadrotor_dynamics.hpp"
#include "mrnav/sim/recorder.hpp"
#include "mrnav/sim/scenario.hpp"
#include "mrnav/sim/simulation.hpp"
#include "mrnav/sim/world.hpp"
#include "mrnav/sim/world_prior.hpp"

namespace mrnav::sim {

/// Per robot, the number of tasks after which it expects no new one: its scripted goals (none
/// without a script).
std::vector<int> task_limits(const ScenarioParams& sc);

/// The header: the scenario in short, then a W record per static box of the world.
void record_header(Recorder& recorder, const ScenarioParams& sc, const robot::Modules& modules, const World& world,
                   const model::VehicleParams& vehicle);
/// How LH's imperfect prior map differs from the truth (a comment line).
void record_prior(Recorder& recorder, const PriorWorld& prior);
/// An S record per robot: its true state and its latest tick's desired and safe accelerations.
void record_states(Recorder& recorder, TimeNs now, const QuadrotorDynamics& dynamics,
                   const std::vector<robot::ControlTick>& last_tick);
/// An O record per moving obstacle: its box's centre and size.
void record_obstacles(Recorder& recorder, TimeNs now, const DynamicObstacleSet& obstacles);

/// With --mh-record, every n-th plan input of each robot goes to the recording file, as the plan
/// starts (robot::StepObserver::on_plan_input). The simulator then steps the robots on one
/// thread, so the file's order is the robots' order.
class PlanInputRecording {
 public:
  /// Truncates the file when recording (MH on and a path given).
  PlanInputRecording(const RunOptions& options, const ScenarioParams& sc, bool mh_on);
  bool active() const { return !path_.empty(); }
  void on_plan_input(int robot, TimeNs now, const mh::MediumHorizonInput<double, 3>& in);
  /// Inputs written so far.
  std::uint64_t recorded() const { return recorded_; }

 private:
  std::string path_;
  int every_;
  std::uint64_t first_;
  std::string name_;
  mh::MediumHorizonParams params_;    ///< the robots' planner parameters, as recorded with each input
  std::vector<std::uint64_t> plans_;  ///< per robot, its plans so far
  std::uint64_t recorded_ = 0;
};

}  // namespace mrnav::sim
