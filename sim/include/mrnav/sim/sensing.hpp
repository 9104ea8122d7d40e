// On-board sensing in the simulator (DESIGN §5): within a range, each robot senses its teammates'
// and the dynamic obstacles' position, velocity and box, with optional seeded Gaussian noise,
// into preallocated buffers in creation order.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "mrnav/core/box.hpp"
#include "mrnav/core/fields.hpp"
#include "mrnav/core/rng.hpp"
#include "mrnav/robot/tick.hpp"
#include "mrnav/sim/world.hpp"

namespace mrnav::sim {

struct SensingParams {
  double range_m = 5.0;                 ///< objects (static boxes too: local_map.hpp) whose box is this close to the robot's centre are sensed [m], >= 0
  double position_noise_std_m = 0.0;    ///< std of the Gaussian noise on each position component [m], >= 0
  double velocity_noise_std_mps = 0.0;  ///< std of the Gaussian noise on each velocity component [m/s], >= 0

  template <class V>
  void visit_fields(V& v) {
    v.field("range_m", range_m, "sensing range (robot centre to the object's box; static boxes too) [m]", range::in(0.0, 1e4));
    v.field("position_noise_std_m", position_noise_std_m, "std of the position noise per axis [m]", range::in(0.0, 1e3));
    v.field("velocity_noise_std_mps", velocity_noise_std_mps, "std of the velocity noise per axis [m/s]", range::in(0.0, 1e3));
  }
};

/// A sensed object and one robot's sensed scene are the robot's types (robot/tick.hpp).
using SensedObject = robot::SensedObject;
using SensedScene = robot::SensedScene;

/// A robot as its teammates see it: centre, velocity, planning box size.
struct RobotKinematics {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();     ///< [m]
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();     ///< [m/s]
  Eigen::Vector3d size = Eigen::Vector3d(0.5, 0.5, 0.3);  ///< box edges [m]
};

/// The sensors of all robots. Robot r draws its noise from stream ("sensing", r) of the seed, so
/// one robot's draws never shift another's.
class Sensor {
 public:
  Sensor(const SensingParams& params, std::size_t num_robots, const Rng& rng);

  const SensingParams& params() const { return params_; }

  /// Robot `robot`'s view of the other robots and of the obstacles given as boxes and velocities
  /// (same length; the position is the box centre).
  void sense(std::size_t robot, const std::vector<RobotKinematics>& robots,
             const std::vector<AlignedBox<double, 3>>& obstacle_boxes,
             const std::vector<Eigen::Vector3d>& obstacle_velocities, SensedScene& out);
  void sense(std::size_t robot, const std::vector<RobotKinematics>& robots, const DynamicObstacleSet& obstacles,
             SensedScene& out) {
    sense(robot, robots, obstacles.boxes(), obstacles.velocities(), out);
  }

  /// Indexes `boxes` (the obstacles as they are for the coming sense() calls; the vector must
  /// stay unchanged until then) so that a robot tests only the boxes near it. sense() gives the
  /// same scene with or without the index; calls with other boxes scan them all.
  void index_obstacles(const std::vector<AlignedBox<double, 3>>& boxes);

 private:
  SensedObject observe(std::uint32_t id, const Eigen::Vector3d& p, const Eigen::Vector3d& v,
                       const Eigen::Vector3d& size, Rng& rng) const;
  /// The indexed boxes that may lie within the range of `p`, ascending (the scan's order).
  const std::vector<std::uint32_t>& candidates(std::size_t robot, const Eigen::Vector3d& p);

  /// A uniform grid over x and y, cells of the sensing range; each box is listed in every cell
  /// its footprint overlaps (cell c's boxes are items[start[c] .. start[c + 1])).
  struct Grid {
    const std::vector<AlignedBox<double, 3>>* boxes = nullptr;  ///< what was indexed (null: nothing)
    std::size_t size = 0;
    double x0 = 0, y0 = 0, cell = 1;
    int nx = 0, ny = 0;
    std::vector<std::uint32_t> start, items;
    std::vector<std::uint32_t> next;  ///< while filling: each cell's next free item
  };
  SensingParams params_;
  std::vector<Rng> rngs_;
  Grid grid_;
  /// A robot's candidates: a bit per indexed box, and the set ones listed.
  struct Candidates {
    std::vector<std::uint64_t> mask;
    std::vector<std::uint32_t> ids;
  };
  std::vector<Candidates> candidates_;  ///< per robot: sense() runs for several robots at once
};

}  // namespace mrnav::sim
