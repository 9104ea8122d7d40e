// The simulator's perception part (docs/simulator.md, "Sensing"): what each robot is handed at a
// control tick. The moving bodies come from one sensor sweep per tick, taken when the robot first
// asks for them; the static boxes from the robot's local map, which senses the true map at each
// MH plan and whenever SH's radius reaches past what the latest sensing covered.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "mrnav/map/static_map.hpp"
#include "mrnav/model/vehicle.hpp"
#include "mrnav/robot/tick.hpp"
#include "mrnav/sim/local_map.hpp"
#include "mrnav/sim/sensing.hpp"
#include "mrnav/sim/world.hpp"

namespace mrnav::sim {

/// One robot's surroundings during a tick. Each robot's object is touched only by that robot's
/// step (its sensor stream, its local map, its scene), so the robots' steps can run in parallel.
class RobotSurroundings final : public robot::Surroundings {
 public:
  RobotSurroundings(std::size_t robot, Sensor& sensor, LocalMap& local_map, const map::StaticMap& truth);

  /// A new tick: the robots as sensed bodies and the moving obstacles, as they are now (both
  /// outlive the tick). The robot's own position is robots[robot].position.
  void begin_tick(const std::vector<RobotKinematics>& robots, const DynamicObstacleSet& obstacles);

  const robot::SensedScene& scene() override;
  const std::vector<robot::SensedObject>& obstacles() override;
  /// A sensing instant of the local map, then its boxes in `region`.
  void static_boxes_in(const AlignedBox<double, 3>& region, std::vector<AlignedBox<double, 3>>& out) override;
  void nearest_static_boxes(const Eigen::Vector3d& p, double radius, std::size_t k,
                            std::vector<AlignedBox<double, 3>>& out) override;

  /// True boxes in the regions the robot asked for that it did not know then, all ticks.
  std::uint64_t unknown_boxes() const { return unknown_boxes_; }

 private:
  std::size_t robot_;
  Sensor* sensor_;
  LocalMap* local_map_;
  const map::StaticMap* truth_;
  const std::vector<RobotKinematics>* robots_ = nullptr;
  const DynamicObstacleSet* obstacles_ = nullptr;
  robot::SensedScene scene_;
  bool swept_ = false;  ///< scene_ holds this tick's sweep
  std::uint64_t unknown_boxes_ = 0;
  std::vector<robot::SensedObject> none_;
};

/// Sensing and local maps of the whole team.
class Perception {
 public:
  /// `truth` must outlive this object.
  Perception(const SensingParams& params, int robots, const map::StaticMap& truth, const Rng& rng);
  Perception(const Perception&) = delete;
  Perception& operator=(const Perception&) = delete;

  /// A new tick from the robots' states (read once per tick, so that every robot senses the same
  /// snapshot) and the obstacles as they are now (which must outlive the tick).
  void begin_tick(const std::vector<model::QuadState>& states, const Eigen::Vector3d& robot_size,
                  const DynamicObstacleSet& obstacles);
  /// What robot `i` is handed this tick.
  robot::Surroundings& of(int i) { return surroundings_[static_cast<std::size_t>(i)]; }

  const std::vector<LocalMap>& local_maps() const { return local_maps_; }
  /// True boxes in the robots' planning regions they did not know, all plans of all robots.
  std::uint64_t mh_unknown_boxes() const;

 private:
  Sensor sensor_;
  std::vector<LocalMap> local_maps_;
  std::vector<RobotKinematics> kinematics_;
  std::vector<RobotSurroundings> surroundings_;
};

}  // namespace mrnav::sim
