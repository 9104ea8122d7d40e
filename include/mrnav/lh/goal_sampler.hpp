// Goal sampler of the long-horizon module (DESIGN §5 "Starts and goals are drawn in free space
// with clearance"): uniformly random goals by rejection, never inside obstacles, seeded.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "mrnav/core/fields.hpp"
#include "mrnav/core/rng.hpp"
#include "mrnav/core/status.hpp"
#include "mrnav/map/static_map.hpp"

namespace mrnav::lh {

struct GoalSamplerParams {
  double clearance_m = 0.5;        ///< free margin around the robot box at a goal (also from the region's faces) [m], >= 0
  double min_separation_m = 1.0;   ///< least distance from the other robots' goals [m], >= 0 (0: off)
  double min_travel_m = 0.0;       ///< least distance from the robot's current position [m], >= 0
  int max_attempts = 10'000;       ///< draws before giving up, >= 1

  template <class V>
  void visit_fields(V& v) {
    v.field("clearance_m", clearance_m,
            "free margin around the robot box at a goal, also from the region's faces [m]", range::in(0.0, 1e4));
    v.field("min_separation_m", min_separation_m, "least distance from the other robots' goals [m]", range::in(0.0, 1e4));
    v.field("min_travel_m", min_travel_m, "least distance from the robot's current position [m]", range::in(0.0, 1e4));
    v.field("max_attempts", max_attempts, "draws before giving up", range::in(1, 1e8));
  }
};

/// Draws goals uniformly over the positions where the robot box, grown by the clearance, lies in
/// `region` and overlaps no obstacle of `map` (rejection sampling). Holds a reference to the map.
class GoalSampler {
 public:
  GoalSampler(const map::StaticMap& map, const map::Box3& region, const GoalSamplerParams& params = {});

  /// A free goal for a robot of shape `robot_box` (relative to its position), at least
  /// min_separation_m from every point of `avoid` and min_travel_m from `*from` (when given).
  /// Ok; InvalidInput (the grown box does not fit in the region); IterationLimit (max_attempts
  /// draws failed). Draws from `rng` only.
  Status sample(Rng& rng, const map::Box3& robot_box, const std::vector<Eigen::Vector3d>& avoid,
                const Eigen::Vector3d* from, Eigen::Vector3d& goal) const;
  /// The test a goal must pass (without the draw).
  bool acceptable(const Eigen::Vector3d& goal, const map::Box3& robot_box,
                  const std::vector<Eigen::Vector3d>& avoid, const Eigen::Vector3d* from) const;

  const GoalSamplerParams& params() const { return params_; }
  const map::Box3& region() const { return region_; }

 private:
  const map::StaticMap* map_;
  map::Box3 region_;
  GoalSamplerParams params_;
};

}  // namespace mrnav::lh
