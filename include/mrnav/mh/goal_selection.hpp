// MH goal selection (DREAM / RLSS, DESIGN §6.2 step 1): the point of the desired trajectory at a
// look-ahead time, moved along the trajectory (alternately earlier and later) when the robot's
// box there is not safe — outside the allowed region or touching an obstacle.
#pragma once

#include <algorithm>
#include <cmath>

#include "mrnav/core/box.hpp"
#include "mrnav/core/piecewise_curve.hpp"
#include "mrnav/core/status.hpp"
#include "mrnav/mh/params.hpp"

namespace mrnav::mh {

template <typename T, unsigned DIM>
struct GoalSelection {
  Status status = Status::Skipped;
  VectorDIM<T, DIM> goal = VectorDIM<T, DIM>::Zero();  ///< the selected goal (robot centre) [m]
  T goal_time = T(0);   ///< its time along the desired trajectory [s]
  T horizon_s = T(0);   ///< goal_time - desired_time (>= 0) [s]
  bool moved = false;   ///< the look-ahead point was unsafe and the goal was moved
  bool at_end = false;  ///< the goal is the desired trajectory's last point
  int candidates = 0;   ///< points checked
};

/// True when a robot with `half_extents` centred at p lies within `position_bounds` (the allowed
/// region already shrunk by the robot box) and touches no obstacle with a non-zero probability.
template <typename T, unsigned DIM>
bool goal_is_safe(const VectorDIM<T, DIM>& p, const VectorDIM<T, DIM>& half_extents,
                  const AlignedBox<T, DIM>& position_bounds, View<PlanningObstacle<T, DIM>> obstacles) {
  if (!position_bounds.contains(p)) return false;
  const AlignedBox<T, DIM> robot(p - half_extents, p + half_extents);
  for (const auto& o : obstacles)
    if (o.probability > T(0) && boxes_touch(robot, o.box)) return false;
  return true;
}

/// Selects the goal on `desired` (time since its start): t* = min(max(desired_time, 0) +
/// lookahead, duration); if the robot is not safe at desired(t*), the times t* - k·step and
/// t* + k·step (k = 1, 2, ...) are tried alternately within [0, duration] (earlier than now too:
/// a robot that lags behind its desired trajectory, or is stuck, gets a goal inside its region).
/// Ok, NoPath (no safe point) or InvalidInput (empty trajectory, non-finite time, step <= 0).
template <typename T, unsigned DIM>
GoalSelection<T, DIM> select_goal(const PiecewiseCurve<T, DIM>& desired, T desired_time, T lookahead_s, T step_s,
                                  const VectorDIM<T, DIM>& half_extents, const AlignedBox<T, DIM>& position_bounds,
                                  View<PlanningObstacle<T, DIM>> obstacles) {
  GoalSelection<T, DIM> g;
  if (desired.empty() || !std::isfinite(desired_time) || !(step_s > T(0)) || !(lookahead_s >= T(0))) {
    g.status = Status::InvalidInput;
    return g;
  }
  const T end = desired.duration();
  const T now = std::clamp(desired_time, T(0), end);
  const T target = std::min(now + lookahead_s, end);
  const T lo = T(0);
  auto accept = [&](T t) {
    const VectorDIM<T, DIM> p = desired.eval(t);
    ++g.candidates;
    if (!goal_is_safe<T, DIM>(p, half_extents, position_bounds, obstacles)) return false;
    g.status = Status::Ok;
    g.goal = p;
    g.goal_time = t;
    g.horizon_s = std::max(T(0), t - std::max(desired_time, T(0)));
    g.at_end = t >= end;
    return true;
  };
  if (accept(target)) return g;
  g.moved = true;
  for (long k = 1;; ++k) {
    const T back = target - T(k) * step_s, ahead = target + T(k) * step_s;
    const bool back_ok = back >= lo, ahead_ok = ahead <= end;
    if (!back_ok && !ahead_ok) break;
    if (back_ok && accept(back)) return g;
    if (ahead_ok && accept(ahead)) return g;
  }
  // The exact ends of the range are candidates too (the steps may skip over them).
  if (lo < target && accept(lo)) return g;
  if (end > target && accept(end)) return g;
  g.status = Status::NoPath;
  return g;
}

}  // namespace mrnav::mh
