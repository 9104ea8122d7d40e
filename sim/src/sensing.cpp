// Simulated sensing: range test from the robot's centre to each object's box, then seeded
// Gaussian noise per component (drawn only when its std is > 0).
#include "mrnav/sim/sensing.hpp"

#include <cassert>

namespace mrnav::sim {

Sensor::Sensor(const SensingParams& params, std::size_t num_robots, const Rng& rng) : params_(params) {
  check_fields(params_);
  rngs_.reserve(num_robots);
  for (std::size_t r = 0; r < num_robots; ++r) rngs_.push_back(rng.stream("sensing", r));
}

SensedObject Sensor::observe(std::uint32_t id, const Eigen::Vector3d& p, const Eigen::Vector3d& v,
                             const Eigen::Vector3d& size, Rng& rng) const {
  SensedObject o;
  o.id = id;
  o.position = p;
  o.velocity = v;
  if (params_.position_noise_std_m > 0.0)
    for (int k = 0; k < 3; ++k) o.position[k] += rng.normal(0.0, params_.position_noise_std_m);
  if (params_.velocity_noise_std_mps > 0.0)
    for (int k = 0; k < 3; ++k) o.velocity[k] += rng.normal(0.0, params_.velocity_noise_std_mps);
  o.box = AlignedBox<double, 3>::from_center_size(o.position, size);
  return o;
}

void Sensor::sense(std::size_t robot, const std::vector<RobotKinematics>& robots,
                   const std::vector<AlignedBox<double, 3>>& obstacle_boxes,
                   const std::vector<Eigen::Vector3d>& obstacle_velocities, SensedScene& out) {
  assert(robot < robots.size() && robot < rngs_.size() && obstacle_boxes.size() == obstacle_velocities.size());
  out.teammates.clear();
  out.obstacles.clear();
  Rng& rng = rngs_[robot];
  const Eigen::Vector3d& p = robots[robot].position;
  const double r2 = params_.range_m * params_.range_m;
  for (std::size_t j = 0; j < robots.size(); ++j) {
    if (j == robot) continue;
    const RobotKinematics& t = robots[j];
    const Eigen::Vector3d d = ((p - t.position).cwiseAbs() - t.size / 2).cwiseMax(0.0);
    if (d.squaredNorm() > r2) continue;
    out.teammates.push_back(observe(static_cast<std::uint32_t>(j), t.position, t.velocity, t.size, rng));
  }
  for (std::size_t i = 0; i < obstacle_boxes.size(); ++i) {
    const AlignedBox<double, 3>& b = obstacle_boxes[i];
    const Eigen::Vector3d d = (b.min - p).cwiseMax(p - b.max).cwiseMax(0.0);
    if (d.squaredNorm() > r2) continue;
    out.obstacles.push_back(observe(static_cast<std::uint32_t>(i), b.center(), obstacle_velocities[i], b.size(), rng));
  }
}

}  // namespace mrnav::sim
