// Explicit instantiations of the medium-horizon planner (search, optimiser, pipeline) for double
// in 3-D and 2-D, matching the extern template declarations at the end of each header.
#include "mrnav/mh/bezier_qp.hpp"
#include "mrnav/mh/dynamic_obstacles.hpp"
#include "mrnav/mh/planner.hpp"
#include "mrnav/mh/search.hpp"

namespace mrnav::mh {
template class StaticObstacleEvaluator<double, 3>;
template class StaticObstacleEvaluator<double, 2>;
template class SpatioTemporalSearch<double, 3>;
template class SpatioTemporalSearch<double, 2>;
template class CompositeEvaluator<double, 3>;
template class CompositeEvaluator<double, 2>;
template class DynamicObstacleEvaluator<double, 3>;
template class DynamicObstacleEvaluator<double, 2>;
template class DynamicPlaneProvider<double, 3>;
template class DynamicPlaneProvider<double, 2>;
template class TrajectoryOptimizer<double, 3>;
template class TrajectoryOptimizer<double, 2>;
template class DshtSearchEvaluator<double, 3>;
template class DshtSearchEvaluator<double, 2>;
template class MediumHorizonPlanner<double, 3>;
template class MediumHorizonPlanner<double, 2>;
}  // namespace mrnav::mh
