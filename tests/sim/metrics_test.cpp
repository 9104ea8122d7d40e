// The run metrics (DESIGN §5) on scripted scenes, each counted as the definitions say, and an
// independent recount from events.log (tests/support/log_recount.hpp) held against summary.json
// for every module combination.
#include <unistd.h>

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "mrnav/sim/config.hpp"
#include "mrnav/sim/scenario.hpp"
#include "mrnav/sim/simulation.hpp"
#include "support/log_recount.hpp"
#include "support/volume.hpp"

namespace mrnav::sim {
namespace {

namespace fs = std::filesystem;

struct SceneRun {
  RunSummary summary;
  nlohmann::json json;  ///< summary.json as written
  test::Recount recount;
};

/// Runs `yaml` with events.log and summary.json in a fresh directory (one per process: test
/// runs of two build trees may share the machine), and recounts the log.
SceneRun run_scene(const std::string& yaml, const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("mrnav_metrics_" + name + "." + std::to_string(::getpid()));
  fs::remove_all(dir);
  RunOptions opt;
  opt.out_dir = dir.string();
  Simulation sim(load_yaml_string<ScenarioParams>(yaml, name), opt);
  sim.run();
  SceneRun r;
  r.summary = sim.summary();
  std::ofstream((dir / "summary.json").string()) << r.summary.to_json();
  std::ifstream in((dir / "summary.json").string());
  in >> r.json;
  r.recount = test::recount_log((dir / "events.log").string());
  fs::remove_all(dir);
  return r;
}

/// summary.json against the recount, field by field.
void expect_recount_matches(const SceneRun& r, const std::string& what) {
  const nlohmann::json& j = r.json;
  const test::Recount& c = r.recount;
  EXPECT_TRUE(c.finished) << what;
  EXPECT_EQ(j["finished"].get<bool>(), c.finished) << what;
  EXPECT_EQ(j["tasks"].get<int>(), c.tasks) << what;
  EXPECT_EQ(j["tasks_completed"].get<int>(), c.completed) << what;
  EXPECT_EQ(j["tasks_collided"].get<int>(), c.collided) << what;
  EXPECT_EQ(j["tasks_abandoned"].get<int>(), c.abandoned) << what;
  EXPECT_EQ(j["tasks_unfinished"].get<int>(), c.unfinished) << what;
  EXPECT_EQ(j["tasks_collided_unfinished"].get<int>(), c.collided_unfinished) << what;
  EXPECT_EQ(j["robots_deadlocked"].get<int>(), c.deadlocked) << what;
  EXPECT_EQ(j["robots_starved"].get<int>(), c.starved) << what;
  const auto& col = j["collisions"];
  EXPECT_EQ(col["episodes"].get<int>(), c.episodes_total) << what;
  for (const char* kind : {"static", "dynamic", "teammate", "ground", "boundary"}) {
    const auto it = c.episodes.find(kind);
    EXPECT_EQ(col[kind].get<int>(), it == c.episodes.end() ? 0 : it->second) << what << " " << kind;
  }
  EXPECT_EQ(col["outside_tasks"].get<int>(), c.outside_tasks) << what;
  const bool clean = c.episodes_total == 0 && c.deadlocked == 0 && c.abandoned_lines == 0;
  EXPECT_EQ(j["clean"].get<bool>(), clean) << what;
  EXPECT_EQ(j["tasks"].get<int>(), j["tasks_completed"].get<int>() + j["tasks_collided"].get<int>() +
                                       j["tasks_abandoned"].get<int>())
      << what;
}

const char* kOpenWorld = R"(
world:
  kind: forest
  workspace_min: [-10, -10, 0]
  workspace_max: [10, 10, 4]
  forest: {num_pillars: 0}
  dynamic: {count: 0}
)";

const char* kDive = R"(
world: {kind: forest, workspace_min: [-10, -10, 0], workspace_max: [10, 10, 6], forest: {num_pillars: 0},
        dynamic: {count: 0}}
duration_s: 12
robots: 1
lh: {planner: {desired_speed_mps: 3.0}}
script:
  - {start: [0, 0, 5.5], goals: [[0.5, 0, 0.4], [4, 0, 1.5]]}
)";

TEST(MetricsScenes, ARobotCommandedIntoTheGroundCollidesWithIt) {
  // No module: the reference is a straight dive at 3 m/s from 5.5 m to a goal 0.4 m up, which
  // stops dead there; the robot overshoots into the ground just after it arrives, during its next
  // task.
  const SceneRun r = run_scene(std::string(kDive) + "modules: none\n", "ground");
  EXPECT_GE(r.summary.collisions.ground, 1);
  EXPECT_EQ(r.summary.collisions.episodes, r.summary.collisions.ground);
  EXPECT_GT(r.summary.collisions.seconds.ground, 0.1);
  EXPECT_GE(r.summary.tasks.tasks_collided, 1);
  EXPECT_EQ(r.summary.min_clearance_m, 0.0);
  EXPECT_FALSE(r.summary.clean);
  expect_recount_matches(r, "ground");
}

TEST(MetricsScenes, TheSafetyFilterHoldsTheSameDiveOffTheGround) {
  // The same reference with SH on: the ground is a barrier row for the tilted body, so the robot
  // pulls up short of it and every task ends without an episode.
  const SceneRun r = run_scene(std::string(kDive) + "modules: sh\n", "ground_sh");
  EXPECT_EQ(r.summary.collisions.episodes, 0);
  EXPECT_GT(r.summary.min_clearance_m, 0.0);
  EXPECT_EQ(r.summary.tasks.tasks_collided, 0);
  EXPECT_GE(r.summary.tasks.tasks_completed, 1);
  expect_recount_matches(r, "ground with SH");
}

const char* kWallWorld = R"(
world:
  kind: maze
  workspace_min: [-10, -4, 0]
  workspace_max: [10, 4, 4]
  maze: {cell_size_m: 10, extra_door_fraction: 0, min_u_traps: 0, door_width_m: 1.0}
  dynamic: {count: 0}
)";

TEST(MetricsScenes, AGoalBehindAWallIsADeadlockNotAResult) {
  // SH alone flies the straight line and stops at the wall: the task never ends.
  const SceneRun r = run_scene(std::string(kWallWorld) + R"(
duration_s: 70
robots: 1
modules: sh
script:
  - {start: [-8.5, -2, 1.5], goals: [[8.5, 2, 1.5]]}
)", "unreachable");
  EXPECT_EQ(r.summary.collisions.episodes, 0);
  EXPECT_EQ(r.summary.tasks.tasks, 0);
  EXPECT_EQ(r.summary.tasks.tasks_unfinished, 1);
  EXPECT_EQ(r.summary.tasks.robots_deadlocked, 1);
  EXPECT_EQ(r.summary.tasks.robots_starved, 0);
  EXPECT_GT(r.summary.lh.coordinator.replans, 0u);  // LH keeps re-planning to the same goal
  EXPECT_EQ(r.summary.lh.coordinator.goals_changed_on_deadlock, 0u);
  EXPECT_FALSE(r.summary.clean);
  expect_recount_matches(r, "unreachable");
}

TEST(MetricsScenes, ARobotWhoseAssignmentsAreAllLostIsStarved) {
  // Every message from LH (endpoint 2) to robot 1 is lost for the whole run.
  const SceneRun r = run_scene(std::string(kOpenWorld) + R"(
duration_s: 65
robots: 2
modules: lh,sh
channel:
  outages: [{start_s: 0, end_s: 1000, from: 2, to: 1}]
script:
  - {start: [-5, 0, 1.5], goals: [[5, 0, 1.5]]}
  - {start: [-5, 4, 1.5], goals: [[5, 4, 1.5]]}
)", "starved");
  EXPECT_EQ(r.summary.tasks.tasks_completed, 1);  // robot 0's
  EXPECT_EQ(r.summary.tasks.robots_deadlocked, 1);
  EXPECT_EQ(r.summary.tasks.robots_starved, 1);
  ASSERT_EQ(r.summary.per_robot.size(), 2u);
  EXPECT_FALSE(r.summary.per_robot[0].deadlocked);  // done with its script: not starved
  EXPECT_TRUE(r.summary.per_robot[1].starved);
  EXPECT_GT(r.summary.per_robot[1].idle_s, 60.0);
  EXPECT_FALSE(r.summary.clean);
  expect_recount_matches(r, "starved");
}

TEST(MetricsScenes, AGoalGivenUpOnADeadlockIsAbandoned) {
  // With max_replans_per_task 0, LH answers the first deadlock report with the next goal.
  const SceneRun r = run_scene(std::string(kWallWorld) + R"(
duration_s: 45
robots: 1
modules: sh
lh: {max_replans_per_task: 0}
script:
  - {start: [-8.5, -2, 1.5], goals: [[8.5, 2, 1.5], [-8.5, 2, 1.5]]}
)", "abandoned");
  EXPECT_EQ(r.summary.lh.coordinator.goals_changed_on_deadlock, 1u);
  EXPECT_EQ(r.summary.tasks.tasks_abandoned, 1);
  EXPECT_EQ(r.summary.tasks.tasks_completed, 1);  // the second goal
  EXPECT_EQ(r.summary.tasks.tasks, 2);
  EXPECT_FALSE(r.summary.clean);
  expect_recount_matches(r, "abandoned");
}

// A busy little world where the weaker combinations collide: pillars, moving boxes, a lossy
// channel, robots flying low.
const char* kBusyWorld = R"(
robots: 5
world:
  kind: forest
  workspace_min: [-7, -7, 0]
  workspace_max: [7, 7, 2.5]
  forest: {num_pillars: 10}
  dynamic: {count: 25}
channel:
  drop_probability: 0.3
  delay_max_s: 0.5
lh: {goals: {clearance_m: 0.2}}
)";

TEST(MetricsRecount, SummaryMatchesTheEventLogForEveryCombination) {
  int with_collisions = 0;
  for (const char* modules : {"none", "sh", "mh", "lh", "mh,sh", "lh,sh", "lh,mh", "lh,mh,sh"}) {
    std::ostringstream yaml;
    yaml << kBusyWorld << "duration_s: " << test::volume(40, 8) << "\nmodules: " << modules << "\n";
    const SceneRun r = run_scene(yaml.str(), std::string("recount_") + modules);
    expect_recount_matches(r, modules);
    with_collisions += r.summary.collisions.episodes > 0;
  }
  // The recount was tested on runs with collisions: in this world the combinations without SH
  // collide (with SH the ground and the faces are rows too), at least two of them within the
  // sanitizer build's 8 s.
  EXPECT_GE(with_collisions, 2);
}

}  // namespace
}  // namespace mrnav::sim
