// Kinematic dynamic obstacles: axis-aligned boxes moved each physics step by their behaviour
// models with the same Euler step as mh::BehaviorModel::step (so on-board rollouts with the
// physics step reproduce the simulator exactly), or by their scripts (obstacle_motion.hpp).
// No allocation per step.
#include <limits>

#include "mrnav/sim/world.hpp"

namespace mrnav::sim {

DynamicObstacleSet::DynamicObstacleSet(const std::vector<DynamicObstacle>& obstacles) {
  const std::size_t n = obstacles.size();
  initial_centers_.reserve(n);
  half_extents_.reserve(n);
  models_.reserve(n);
  initial_motions_.reserve(n);
  scripted_.reserve(n);
  for (const DynamicObstacle& o : obstacles) {
    initial_centers_.push_back(o.box.center());
    half_extents_.push_back(o.box.half_extents());
    models_.push_back(o.behavior);
    initial_motions_.push_back(o.motion);
    scripted_.push_back(!is_behavior_motion(o.motion.kind));
    any_interactive_ = any_interactive_ || (!scripted_.back() && o.behavior.interactive());
  }
  centers_.resize(n);
  velocities_.resize(n);
  boxes_.resize(n);
  reset();
}

DynamicObstacleSet::DynamicObstacleSet(const World& world) : DynamicObstacleSet(world.dynamic_obstacles) {
  workspace_ = world.workspace;
  statics_ = StaticBoxGrid(world.workspace, world.static_boxes);
}

void DynamicObstacleSet::reset() {
  time_s_ = 0.0;
  motions_ = initial_motions_;
  for (std::size_t i = 0; i < centers_.size(); ++i) {
    centers_[i] = initial_centers_[i];
    boxes_[i] = Box3(centers_[i] - half_extents_[i], centers_[i] + half_extents_[i]);
    if (scripted_[i]) refresh_scripted_velocity(i);
    else refresh_velocity(i, nullptr, nullptr);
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

/// The velocity a scripted obstacle moves at from where it is now.
void DynamicObstacleSet::refresh_scripted_velocity(std::size_t i) {
  const ScriptedMotion& s = motions_[i];
  auto heading = [&](const Eigen::Vector3d& target) -> Eigen::Vector3d {
    const Eigen::Vector3d d = target - centers_[i];
    const double n = d.norm();
    return n > 0.0 ? Eigen::Vector3d((s.speed_mps / n) * d) : Eigen::Vector3d::Zero();
  };
  switch (s.kind) {
    case MotionKind::ConstantVelocity: velocities_[i] = s.velocity; break;
    case MotionKind::Waypoints: velocities_[i] = heading(s.waypoints[s.next]); break;
    case MotionKind::GoalSeeking: velocities_[i] = heading(s.goal); break;
    case MotionKind::Trefoil: velocities_[i] = s.trefoil.velocity(time_s_); break;
    case MotionKind::Rotation:
    case MotionKind::Interactive: break;
  }
}

void DynamicObstacleSet::advance_scripted(std::size_t i, double dt) {
  ScriptedMotion& s = motions_[i];
  Eigen::Vector3d& c = centers_[i];
  Eigen::Vector3d v;
  switch (s.kind) {
    case MotionKind::ConstantVelocity: bounce_step(c, s.velocity, half_extents_[i], dt, workspace_, statics_); break;
    case MotionKind::Waypoints:
      if (fly_towards(c, s.waypoints[s.next], s.speed_mps, dt, v)) s.next = (s.next + 1) % s.waypoints.size();
      break;
    case MotionKind::GoalSeeking:
      if (fly_towards(c, s.goal, s.speed_mps, dt, v))
        s.goal = draw_free_center(s.goal_region, half_extents_[i], statics_, s.goal_rng);
      break;
    case MotionKind::Trefoil: c = s.trefoil.position(time_s_); break;  // time_s_ is already the step's end
    case MotionKind::Rotation:
    case MotionKind::Interactive: break;
  }
  boxes_[i] = Box3(c - half_extents_[i], c + half_extents_[i]);
  refresh_scripted_velocity(i);
}

void DynamicObstacleSet::step(double dt) {
  time_s_ += dt;
  for (std::size_t i = 0; i < centers_.size(); ++i) {
    if (scripted_[i]) {
      advance_scripted(i, dt);
      continue;
    }
    // velocities_[i] is v(p) at the current position: this is BehaviorModel::step(p, dt).
    centers_[i] = centers_[i] + dt * velocities_[i];
    boxes_[i] = Box3(centers_[i] - half_extents_[i], centers_[i] + half_extents_[i]);
    refresh_velocity(i, nullptr, nullptr);
  }
}

void DynamicObstacleSet::step(double dt, const std::vector<Eigen::Vector3d>& robot_positions,
                              const std::vector<Eigen::Vector3d>& robot_velocities) {
  time_s_ += dt;
  for (std::size_t i = 0; i < centers_.size(); ++i) {
    if (scripted_[i]) {
      advance_scripted(i, dt);
      continue;
    }
    if (models_[i].interactive()) refresh_velocity(i, &robot_positions, &robot_velocities);
    centers_[i] = centers_[i] + dt * velocities_[i];
    boxes_[i] = Box3(centers_[i] - half_extents_[i], centers_[i] + half_extents_[i]);
    refresh_velocity(i, &robot_positions, &robot_velocities);
  }
}

}  // namespace mrnav::sim
