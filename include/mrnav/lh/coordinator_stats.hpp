// The LH coordinator's running counts (Coordinator::stats()). Kept apart from coordinator.hpp so
// that the run summary, which writes them out through their field list, does not compile the
// coordinator.
#pragma once

#include <cstddef>

namespace mrnav::lh {

/// Running counts of the coordinator, over all robots.
struct CoordinatorStats {
  std::size_t tasks_assigned = 0;         ///< new goals sent
  std::size_t replans = 0;                ///< deadlock re-plans sent (same goal)
  std::size_t goals_changed_on_deadlock = 0;  ///< deadlocks answered with a new goal
  std::size_t replan_failures = 0;        ///< deadlock re-plans that found no path (the goal is kept)
  std::size_t resends = 0;                ///< assignments sent again (lost)
  std::size_t ignored = 0;                ///< stale, duplicate or unknown reports
  std::size_t plans = 0;                  ///< planner calls
  std::size_t plan_failures = 0;          ///< planner calls without a path
  std::size_t assignment_failures = 0;    ///< reports that could not be answered with a plan
  std::size_t expansions = 0;             ///< A* expansions, all plans

  template <class V>
  void visit_fields(V& v) {
    v.field("tasks_assigned", tasks_assigned, "new goals sent");
    v.field("replans", replans, "deadlock re-plans to the same goal sent");
    v.field("replan_failures", replan_failures, "deadlock re-plans that found no path (the task is kept)");
    v.field("goals_changed", goals_changed_on_deadlock, "deadlocks answered with a new goal (max_replans_per_task >= 0)");
    v.field("plan_failures", plan_failures, "planner calls without a path");
    v.field("resends", resends, "assignments sent again because they were lost");
    v.field("plans", plans, "planner calls");
    v.field("assignment_failures", assignment_failures, "reports that could not be answered with a plan");
    v.field("ignored", ignored, "stale, duplicate or unknown reports");
    v.field("expansions", expansions, "A* expansions over all planner calls");
  }
};

}  // namespace mrnav::lh
