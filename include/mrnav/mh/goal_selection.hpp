// MH goal selection (DREAM / RLSS, DESIGN §6.2 step 1): the point of the desired trajectory at a
// look-ahead time, moved along the trajectory (alternately earlier and later) when the robot's
// box there is not safe — outside the allowed region or touching an obstacle — and, on request,
// back along it until the robot can fly to it in a straight line past the static obstacles.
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
  bool brought_into_sight = false;  ///< the safe goal was behind a static obstacle and was moved back to one in sight
  int candidates = 0;   ///< points checked
};

/// True when the robot's box (half extents h) moved in a straight line from a to b touches none
/// of `boxes`: the segment misses each box grown by h (the slab test; touching is a hit).
template <typename T, unsigned DIM>
bool straight_move_clear(const VectorDIM<T, DIM>& a, const VectorDIM<T, DIM>& b, const VectorDIM<T, DIM>& h,
                         View<AlignedBox<T, DIM>> boxes) {
  const VectorDIM<T, DIM> d = b - a;
  for (const auto& box : boxes) {
    T t0 = T(0), t1 = T(1);
    bool miss = false;
    for (unsigned k = 0; k < DIM && !miss; ++k) {
      const T lo = box.min[k] - h[k], hi = box.max[k] + h[k];
      if (d[k] == T(0)) {
        miss = a[k] < lo || a[k] > hi;
        continue;
      }
      T e0 = (lo - a[k]) / d[k], e1 = (hi - a[k]) / d[k];
      if (e0 > e1) std::swap(e0, e1);
      t0 = std::max(t0, e0);
      t1 = std::min(t1, e1);
      miss = t0 > t1;
    }
    if (!miss) return false;
  }
  return true;
}

/// Where goal selection looks from: the robot's position and the static obstacles that a
/// straight flight to the goal must miss. Without it the goal is not checked for sight.
template <typename T, unsigned DIM>
struct GoalSight {
  VectorDIM<T, DIM> from = VectorDIM<T, DIM>::Zero();
  View<AlignedBox<T, DIM>> static_boxes;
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

/// A goal selection `g` (select_goal's, Ok) whose goal the robot cannot fly to in a straight line
/// from sight.from (a wall or pillar in the way) moved back along `desired`, at steps of step_s,
/// to the latest safe point before it that it can; brought_into_sight says so. When no earlier
/// point is in sight, g comes back unchanged. (The planner asks for this only after a search
/// failed to reach the goal: planner.hpp, search_in_sight.)
template <typename T, unsigned DIM>
GoalSelection<T, DIM> bring_into_sight(GoalSelection<T, DIM> g, const PiecewiseCurve<T, DIM>& desired, T desired_time,
                                       T step_s, const VectorDIM<T, DIM>& half_extents,
                                       const AlignedBox<T, DIM>& position_bounds,
                                       View<PlanningObstacle<T, DIM>> obstacles, const GoalSight<T, DIM>& sight) {
  if (g.status != Status::Ok) return g;
  auto in_sight = [&](const VectorDIM<T, DIM>& p) {
    return straight_move_clear<T, DIM>(sight.from, p, half_extents, sight.static_boxes);
  };
  if (in_sight(g.goal)) return g;
  for (long k = 1;; ++k) {
    const T t = std::max(g.goal_time - T(k) * step_s, T(0));
    const VectorDIM<T, DIM> p = desired.eval(t);
    ++g.candidates;
    if (goal_is_safe<T, DIM>(p, half_extents, position_bounds, obstacles) && in_sight(p)) {
      g.brought_into_sight = true;
      g.goal = p;
      g.horizon_s = std::max(T(0), t - std::max(desired_time, T(0)));
      g.goal_time = t;
      g.at_end = t >= desired.duration();
      return g;
    }
    if (t == T(0)) return g;
  }
}

}  // namespace mrnav::mh
