// The simulator's perception part (see perception.hpp).
#include "perception.hpp"

namespace mrnav::sim {

RobotSurroundings::RobotSurroundings(std::size_t robot, Sensor& sensor, LocalMap& local_map,
                                     const map::StaticMap& truth)
    : robot_(robot), sensor_(&sensor), local_map_(&local_map), truth_(&truth) {}

void RobotSurroundings::begin_tick(const std::vector<RobotKinematics>& robots, const DynamicObstacleSet& obstacles) {
  if (scene_.teammates.capacity() < robots.size()) scene_.reserve(robots.size(), obstacles.size());
  robots_ = &robots;
  obstacles_ = &obstacles;
  swept_ = false;
}

const robot::SensedScene& RobotSurroundings::scene() {
  if (!swept_) sensor_->sense(robot_, *robots_, *obstacles_, scene_);
  swept_ = true;
  return scene_;
}

const std::vector<robot::SensedObject>& RobotSurroundings::obstacles() {
  return obstacles_->empty() ? none_ : scene().obstacles;
}

void RobotSurroundings::static_boxes_in(const AlignedBox<double, 3>& region, std::vector<AlignedBox<double, 3>>& out) {
  local_map_->sense((*robots_)[robot_].position);
  truth_->boxes_in(region, out);
  unknown_boxes_ += out.size();
  local_map_->boxes_in(region, out);
  unknown_boxes_ -= out.size();
}

// Sensing again whenever the latest instant leaves a box within the radius unsensed keeps the
// boxes returned those of the truth.
void RobotSurroundings::nearest_static_boxes(const Eigen::Vector3d& p, double radius, std::size_t k,
                                             std::vector<AlignedBox<double, 3>>& out) {
  if (!local_map_->covers(p, radius)) local_map_->sense(p);
  local_map_->nearest_boxes(p, radius, k, out);
}

Perception::Perception(const SensingParams& params, int robots, const map::StaticMap& truth, const Rng& rng)
    : sensor_(params, static_cast<std::size_t>(robots), rng) {
  const auto n = static_cast<std::size_t>(robots);
  local_maps_.reserve(n);
  for (std::size_t i = 0; i < n; ++i) local_maps_.emplace_back(truth, params.range_m);
  kinematics_.resize(n);
  surroundings_.reserve(n);
  for (std::size_t i = 0; i < n; ++i) surroundings_.emplace_back(i, sensor_, local_maps_[i], truth);
}

void Perception::begin_tick(const std::vector<model::QuadState>& states, const Eigen::Vector3d& robot_size,
                            const DynamicObstacleSet& obstacles) {
  for (std::size_t i = 0; i < states.size(); ++i) kinematics_[i] = RobotKinematics{states[i].p, states[i].v, robot_size};
  sensor_.index_obstacles(obstacles.boxes());
  for (auto& s : surroundings_) s.begin_tick(kinematics_, obstacles);
}

std::uint64_t Perception::mh_unknown_boxes() const {
  std::uint64_t n = 0;
  for (const auto& s : surroundings_) n += s.unknown_boxes();
  return n;
}

}  // namespace mrnav::sim
