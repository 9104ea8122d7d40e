// A robot's local static map (DESIGN §5, sensing): the true static boxes it has sensed so far. A
// box is sensed when its distance to the robot's centre is at most the sensing range at a sensing
// instant; the robot remembers it from then on (the static world does not change). MH's planning
// region and SH's nearest boxes are read from this map only, never from the truth.
//
// The map is a mask over the true map's boxes, so that its queries are the true map's index
// queries restricted to the mask: no octree per robot, and nothing allocated after the
// construction (the sensing scratch grows to the most boxes in range once).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "mrnav/map/static_map.hpp"

namespace mrnav::sim {

class LocalMap {
 public:
  /// An empty local map of the world `truth` (which must outlive it), sensed within range_m [m].
  LocalMap(const map::StaticMap& truth, double range_m);

  /// A sensing instant at robot centre p: every true box within range_m of p is known from now on.
  void sense(const Eigen::Vector3d& p);
  /// True when every true box within `radius` of p is known: the latest sensing was at most
  /// range_m - radius from p (false before the first sensing, and when radius > range_m).
  bool covers(const Eigen::Vector3d& p, double radius) const;

  /// The known boxes that intersect `region` (map::StaticMap::boxes_in's order).
  void boxes_in(const map::Box3& region, std::vector<map::Box3>& out) const {
    truth_->boxes_in(region, known_, out);
  }
  /// Up to k known boxes within `radius` of p, nearest first (map::StaticMap::nearest_boxes).
  void nearest_boxes(const Eigen::Vector3d& p, double radius, std::size_t k, std::vector<map::Box3>& out) const {
    truth_->nearest_boxes(p, radius, k, known_, out);
  }

  /// The true box `id` (its position in the true map's known_boxes()) is known.
  bool knows(std::uint32_t id) const { return id < known_.size() && known_[id] != 0; }
  /// Ids of the known boxes in the order they were first sensed.
  const std::vector<std::uint32_t>& ids() const { return ids_; }
  std::size_t size() const { return ids_.size(); }
  /// Sensing instants so far.
  std::uint64_t sensings() const { return sensings_; }
  double range_m() const { return range_m_; }

 private:
  const map::StaticMap* truth_;
  double range_m_;
  map::StaticMap::BoxMask known_;       ///< per true box: sensed
  std::vector<std::uint32_t> ids_;      ///< sensed boxes, first-sensed order
  std::vector<std::uint32_t> in_range_;  ///< scratch of sense()
  Eigen::Vector3d last_sensed_at_ = Eigen::Vector3d::Zero();
  std::uint64_t sensings_ = 0;
};

}  // namespace mrnav::sim
