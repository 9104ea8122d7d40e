// The workspace and robot box the LH tests share.
#pragma once

#include <Eigen/Core>

#include "mrnav/map/static_map.hpp"

namespace mrnav::lh::test {

inline const map::Box3 kWorkspace(Eigen::Vector3d(-15, -15, 0), Eigen::Vector3d(15, 15, 6));
inline const map::Box3 kRobot(Eigen::Vector3d(-0.25, -0.25, -0.15), Eigen::Vector3d(0.25, 0.25, 0.15));

}  // namespace mrnav::lh::test
