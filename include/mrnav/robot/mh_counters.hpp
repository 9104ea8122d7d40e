// The counters of one robot's medium-horizon planning (OnboardStack::mh_counters()). Kept apart
// from onboard_stack.hpp so that the run summary, which adds them up over the robots and writes
// them out through their field list, does not compile the stack.
#pragma once

#include <cstdint>

namespace mrnav::robot {

/// Counters of the medium-horizon planner of one robot.
struct MhCounters {
  std::uint64_t plans = 0;              ///< plan() calls
  std::uint64_t failures = 0;           ///< plans that failed (the previous reference was kept)
  std::uint64_t failures_goal = 0;      ///< of which in goal selection
  std::uint64_t failures_search = 0;    ///< of which in the search
  std::uint64_t failures_optimize = 0;  ///< of which in the optimisation
  std::uint64_t soft_used = 0;  ///< successful plans whose QP needed the soft retry
  std::uint64_t partial = 0;    ///< successful plans along a partial search path (goal not reached)
  std::uint64_t truncated = 0;  ///< successful plans truncated to max_pieces
  std::uint64_t goals_in_sight = 0;  ///< plans whose search could not reach a goal behind a static obstacle and reached one moved back into sight
  // moving obstacles, summed over plans
  std::uint64_t dynamic_obstacles = 0;   ///< predicted obstacles passed to the planner
  std::uint64_t dynamic_considered = 0;  ///< of which could reach the planning region
  std::uint64_t hypotheses_considered = 0;  ///< (obstacle, hypothesis) pairs the search rolled out
  std::uint64_t dynamic_rows = 0;        ///< QP rows from moving-obstacle planes (successful plans)
  std::uint64_t unseparable = 0;         ///< piece windows of avoided pairs without a separating plane
  std::uint64_t dsht_rejected = 0;       ///< plans the DSHT agent rejected (counted in failures too)
  std::uint64_t reference_resets = 0;    ///< plans started from the sensed state because the robot lagged the reference by more than reference_reset_m
  std::uint64_t reference_returns = 0;   ///< plans from the reference back to the robot, after a reset plan failed

  template <class V>
  void visit_fields(V& v) {
    v.field("plans", plans, "plans made");
    v.field("failures", failures, "plans that failed (the previous reference was kept)");
    v.field("failures_goal", failures_goal, "of which in goal selection");
    v.field("failures_search", failures_search, "of which in the search");
    v.field("failures_optimize", failures_optimize, "of which in the optimisation");
    v.field("soft_used", soft_used, "successful plans that needed the soft QP");
    v.field("partial", partial, "successful plans along a partial search path");
    v.field("truncated", truncated, "successful plans truncated to max_pieces");
    v.field("goals_in_sight", goals_in_sight, "plans whose search could not reach a goal behind a static obstacle and reached one moved back into sight");
    v.field("dynamic_obstacles", dynamic_obstacles, "predicted obstacles given to the planner, summed over plans");
    v.field("dynamic_considered", dynamic_considered, "of which could reach the planning region");
    v.field("hypotheses_considered", hypotheses_considered, "(obstacle, hypothesis) pairs the search rolled out");
    v.field("dynamic_rows", dynamic_rows, "QP rows from moving-obstacle planes");
    v.field("unseparable_windows", unseparable, "piece windows of avoided pairs without a separating plane");
    v.field("dsht_rejected", dsht_rejected, "plans the DSHT agent rejected");
    v.field("reference_resets", reference_resets, "plans started from the sensed state (robot far from its reference)");
    v.field("reference_returns", reference_returns,
            "plans from the reference back to where the robot is, after a plan from the sensed state failed");
  }
};

}  // namespace mrnav::robot
