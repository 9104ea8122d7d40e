// summary.json and the terminal summary of a run (see summary.hpp).
#include "mrnav/sim/summary.hpp"

#include <cstdio>

namespace mrnav::sim {

std::string RunSummary::to_json() const { return mrnav::to_json(*this); }

std::string RunSummary::to_text() const {
  const CollisionSummary& c = collisions;
  char buf[1536];
  std::snprintf(buf, sizeof buf,
                "scenario %s  seed %llu  modules %s%s\n"
                "simulated %.1f s in %.1f s wall (%.1f s CPU, %d threads): %.1fx real time, peak memory %.0f MB\n"
                "tasks %d: completed %d, collided %d, abandoned %d; unfinished %d; deadlocked robots %d/%d"
                " (starved %d)\n"
                "avg navigation duration %.2f s; collision episodes %d: static %d, dynamic %d, teammate %d, "
                "ground %d, boundary %d (%d outside tasks); min clearance %.3f m\n"
                "%s; log hash %s\n",
                scenario.c_str(), static_cast<unsigned long long>(seed), modules.c_str(),
                finished ? "" : "  (not finished)", sim_time_s, wall_time_s, cpu_time_s, threads, real_time_factor, peak_rss_mb,
                tasks.tasks, tasks.tasks_completed, tasks.tasks_collided, tasks.tasks_abandoned,
                tasks.tasks_unfinished, tasks.robots_deadlocked, tasks.robots, tasks.robots_starved,
                tasks.avg_navigation_duration_s, c.episodes, c.static_boxes, c.dynamic, c.teammate, c.ground,
                c.boundary, c.outside_tasks, min_clearance_m,
                clean ? "clean: no collision, no deadlock, no abandoned task" : "NOT clean", log_hash.c_str());
  return buf;
}

}  // namespace mrnav::sim
