// Kinematic dynamic obstacles: axis-aligned boxes moved each physics step by their behaviour
// models with the same Euler step as mh::BehaviorModel::step (so on-board rollouts with the
// physics step reproduce the simulator exactly). No allocation per step.
#include <limits>

#include "mrnav/sim/world.hpp"

namespace mrnav::sim {

DynamicObstacleSet::DynamicObstacleSet(const std::vector<DynamicObstacle>& obstacles) {
  const std::size_t n = obstacles.size();
  initial_centers_.reserve(n);
  half_extents_.reserve(n);
  models_.reserve(n);
  for (const DynamicObstacle& o : obstacles) {
    initial_centers_.push_back(o.box.center());
    half_extents_.push_back(o.box.half_extents());
    models_.push_back(o.behavior);
  }
  centers_.resize(n);
  velocities_.resize(n);
  boxes_.resize(n);
  reset();
}

void DynamicObstacleSet::reset() {
  for (std::size_t i = 0; i < centers_.size(); ++i) {
    centers_[i] = initial_centers_[i];
    boxes_[i] = Box3(centers_[i] - half_extents_[i], centers_[i] + half_extents_[i]);
    refresh_velocity(i, nullptr, nullptr);
  }
}

void DynamicObstacleSet::refresh_velocity(std::size_t i, const std::vector<Eigen::Vector3d>* rp,
                                          const std::vector<Eigen::Vector3d>* rv) {
  const BehaviorModel3& m = models_[i];
  if (!m.interactive() || !rp || rp->empty()) {
    velocities_[i] = m.velocity(centers_[i]);
    return;
  }
  std::size_t best = 0;
  double best_d2 = std::numeric_limits<double>::infinity();
  for (std::size_t r = 0; r < rp->size(); ++r) {
    const double d2 = ((*rp)[r] - centers_[i]).squaredNorm();
    if (d2 < best_d2) {
      best_d2 = d2;
      best = r;
    }
  }
  velocities_[i] = m.velocity(centers_[i], (*rp)[best], (*rv)[best]);
}

void DynamicObstacleSet::step(double dt) {
  for (std::size_t i = 0; i < centers_.size(); ++i) {
    // velocities_[i] is v(p) at the current position: this is BehaviorModel::step(p, dt).
    centers_[i] = centers_[i] + dt * velocities_[i];
    boxes_[i] = Box3(centers_[i] - half_extents_[i], centers_[i] + half_extents_[i]);
    refresh_velocity(i, nullptr, nullptr);
  }
}

void DynamicObstacleSet::step(double dt, const std::vector<Eigen::Vector3d>& robot_positions,
                              const std::vector<Eigen::Vector3d>& robot_velocities) {
  for (std::size_t i = 0; i < centers_.size(); ++i) {
    if (models_[i].interactive()) refresh_velocity(i, &robot_positions, &robot_velocities);
    centers_[i] = centers_[i] + dt * velocities_[i];
    boxes_[i] = Box3(centers_[i] - half_extents_[i], centers_[i] + half_extents_[i]);
    refresh_velocity(i, &robot_positions, &robot_velocities);
  }
}

}  // namespace mrnav::sim
