// Seeded start and goal sampling in the free space of a World (rejection sampling against the
// static boxes, the workspace faces, the dynamic obstacles at t = 0 and the other robots).
#include <string>

#include "mrnav/core/error.hpp"
#include "mrnav/sim/world.hpp"

namespace mrnav::sim {

namespace {

/// Squared Euclidean gap between two boxes (0 when they touch or overlap).
double gap_sq(const Box3& a, const Box3& b) {
  const Eigen::Vector3d d = (a.min - b.max).cwiseMax(b.min - a.max).cwiseMax(0.0);
  return d.squaredNorm();
}

/// True when the gap between the boxes is at least `clearance` (for 0: interiors do not overlap).
bool far_from(const Box3& robot, const Box3& b, double clearance) {
  if (!robot.inflated(clearance).intersects(b)) return true;  // cheap reject
  if (clearance > 0.0) return gap_sq(robot, b) >= clearance * clearance;
  return !robot.overlaps_interior(b);
}

bool apart_from_others(const Box3& robot, const std::vector<Eigen::Vector3d>& others, const PlacementParams& pp) {
  for (const Eigen::Vector3d& o : others)
    if (!far_from(robot, Box3::from_center_size(o, pp.robot_size_m), pp.min_separation_m)) return false;
  return true;
}

std::vector<Eigen::Vector3d> sample_many(const World& world, std::size_t n, const PlacementParams& params,
                                         bool check_dynamic, Rng rng, const char* what) {
  std::vector<Eigen::Vector3d> out;
  out.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    const auto p = sample_free_point(world, params, out, check_dynamic, rng);
    if (!p)
      throw ConfigError(std::string("could not place ") + what + " " + std::to_string(i + 1) + " of " +
                        std::to_string(n) + " in free space (" + std::to_string(params.max_attempts) +
                        " attempts); lower the clearances or the robot count");
    out.push_back(*p);
  }
  return out;
}

}  // namespace

bool is_free(const World& world, const Eigen::Vector3d& p, const PlacementParams& params, bool check_dynamic) {
  const Box3 robot = Box3::from_center_size(p, params.robot_size_m);
  if (!world.workspace.inflated(-params.static_clearance_m).contains(robot)) return false;
  for (const Box3& b : world.static_boxes)
    if (!far_from(robot, b, params.static_clearance_m)) return false;
  if (check_dynamic)
    for (const DynamicObstacle& d : world.dynamic_obstacles)
      if (!far_from(robot, d.box, params.dynamic_clearance_m)) return false;
  return true;
}

std::optional<Eigen::Vector3d> sample_free_point(const World& world, const PlacementParams& params,
                                                 const std::vector<Eigen::Vector3d>& others, bool check_dynamic,
                                                 Rng& rng) {
  const Eigen::Vector3d shrink = params.robot_size_m / 2 + Eigen::Vector3d::Constant(params.static_clearance_m);
  const Box3 region = world.workspace.inflated(Eigen::Vector3d(-shrink));
  if (region.is_empty()) return std::nullopt;
  for (int a = 0; a < params.max_attempts; ++a) {
    Eigen::Vector3d p;
    for (int k = 0; k < 3; ++k) p[k] = rng.uniform(region.min[k], region.max[k]);
    if (!is_free(world, p, params, check_dynamic)) continue;
    if (!apart_from_others(Box3::from_center_size(p, params.robot_size_m), others, params)) continue;
    return p;
  }
  return std::nullopt;
}

std::vector<Eigen::Vector3d> sample_starts(const World& world, std::size_t n, const PlacementParams& params,
                                           const Rng& rng) {
  return sample_many(world, n, params, true, rng.stream("starts"), "start");
}

std::vector<Eigen::Vector3d> sample_goals(const World& world, std::size_t n, const PlacementParams& params,
                                          const Rng& rng) {
  return sample_many(world, n, params, false, rng.stream("goals"), "goal");
}

}  // namespace mrnav::sim
