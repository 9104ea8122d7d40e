// A half-space constraint on the robot's box over a time window of a new plan: the interface
// between the medium-horizon optimiser and the constraint sources of parts 2 and 3 of the planner
// (dynamic obstacles under behaviour hypotheses; DSHTs with teammates). The optimiser applies it to
// the control points of the plan's sub-curve over [t0, t1] (de Casteljau: those control points are
// linear in the piece's), shifted by the robot's half extents, so by the convex-hull property the
// robot's box stays on the own side over the whole window.
#pragma once

#include <cstdint>

#include "mrnav/core/hyperplane.hpp"

namespace mrnav::mh {

/// Where a timed plane came from (decides whether the soft retry may relax it).
enum class TimedPlaneSource : std::uint8_t {
  DynamicObstacle,  ///< a moving obstacle's swept box under one behaviour hypothesis; may be softened
  Dsht,             ///< a teammate's DSHT hyperplane; never softened
};

template <typename T, unsigned DIM>
struct TimedPlane {
  /// Own side n·x + d <= 0, for the robot's box (not yet shifted by the robot's half extents).
  Hyperplane<T, DIM> plane;
  T t0 = T(0);  ///< window start, in the new plan's local time (t = 0 is the plan's start) [s]
  T t1 = T(0);  ///< window end [s], >= t0; a window past the plan's end applies to its final point
  TimedPlaneSource source = TimedPlaneSource::DynamicObstacle;
  /// Rows with the same group share one slack in the soft retry (only DynamicObstacle sources).
  std::uint32_t group = 0;
  bool softenable() const { return source == TimedPlaneSource::DynamicObstacle; }
};

}  // namespace mrnav::mh
