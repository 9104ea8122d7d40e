// A robot's local static map: the sensed true boxes (see local_map.hpp).
#include "mrnav/sim/local_map.hpp"

namespace mrnav::sim {

LocalMap::LocalMap(const map::StaticMap& truth, double range_m)
    : truth_(&truth), range_m_(range_m), known_(truth.known_boxes().size(), 0) {
  ids_.reserve(truth.known_boxes().size());
}

void LocalMap::sense(const Eigen::Vector3d& p) {
  truth_->box_ids_near(p, range_m_, in_range_);
  for (std::uint32_t id : in_range_) {
    if (known_[id]) continue;
    known_[id] = 1;
    ids_.push_back(id);
  }
  last_sensed_at_ = p;
  ++sensings_;
}

bool LocalMap::covers(const Eigen::Vector3d& p, double radius) const {
  return sensings_ > 0 && (p - last_sensed_at_).norm() + radius <= range_m_;
}

}  // namespace mrnav::sim
