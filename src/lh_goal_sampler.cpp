// Goal sampler (see mrnav/lh/goal_sampler.hpp).
#include "mrnav/lh/goal_sampler.hpp"

#include <stdexcept>

namespace mrnav::lh {

GoalSampler::GoalSampler(const map::StaticMap& map, const map::Box3& region, const GoalSamplerParams& params)
    : map_(&map), region_(region), params_(params) {
  if (!region.min.allFinite() || !region.max.allFinite() || region.is_empty())
    throw std::invalid_argument("GoalSampler: the region must be a finite, non-empty box");
  if (!(params.clearance_m >= 0.0) || !(params.min_separation_m >= 0.0) || !(params.min_travel_m >= 0.0) ||
      params.max_attempts < 1)
    throw std::invalid_argument("GoalSampler: parameters out of range");
}

bool GoalSampler::acceptable(const Eigen::Vector3d& goal, const map::Box3& robot_box,
                             const std::vector<Eigen::Vector3d>& avoid, const Eigen::Vector3d* from) const {
  const map::Box3 grown = robot_box.translated(goal).inflated(params_.clearance_m);
  if (!region_.contains(grown)) return false;
  const double sep2 = params_.min_separation_m * params_.min_separation_m;
  for (const Eigen::Vector3d& a : avoid)
    if ((a - goal).squaredNorm() < sep2) return false;
  if (from && (*from - goal).squaredNorm() < params_.min_travel_m * params_.min_travel_m) return false;
  return map_->box_free(grown);
}

Status GoalSampler::sample(Rng& rng, const map::Box3& robot_box, const std::vector<Eigen::Vector3d>& avoid,
                           const Eigen::Vector3d* from, Eigen::Vector3d& goal) const {
  // Positions whose grown box lies in the region.
  const Eigen::Vector3d lo = region_.min - robot_box.min + Eigen::Vector3d::Constant(params_.clearance_m);
  const Eigen::Vector3d hi = region_.max - robot_box.max - Eigen::Vector3d::Constant(params_.clearance_m);
  if ((hi.array() < lo.array()).any() || robot_box.is_empty()) return Status::InvalidInput;
  for (int attempt = 0; attempt < params_.max_attempts; ++attempt) {
    Eigen::Vector3d p;
    for (int k = 0; k < 3; ++k) p[k] = rng.uniform(lo[k], hi[k]);
    if (acceptable(p, robot_box, avoid, from)) {
      goal = p;
      return Status::Ok;
    }
  }
  return Status::IterationLimit;
}

}  // namespace mrnav::lh
