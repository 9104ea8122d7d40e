// SH in the full simulator (ODE quadrotors, Lee controller, motor model): the scenes of issue 5.
// Straight desired trajectories (LH without a map) drive the robots into each other, into a wall
// and across moving boxes; the safety filter alone must keep every robot's true box clear.
#include <gtest/gtest.h>

#include <cmath>
#include <sstream>
#include <string>

#include "mrnav/sim/config.hpp"
#include "mrnav/sim/scenario.hpp"
#include "mrnav/sim/simulation.hpp"

namespace mrnav::sim {
namespace {

RunSummary run(const std::string& yaml) {
  Simulation sim(load_yaml_string<ScenarioParams>(yaml, "scene"));
  sim.run();
  return sim.summary();
}

int collisions(const RunSummary& s) { return s.collisions.episodes; }

// An empty world (no pillars, no obstacles) unless the scene adds some.
const char* kEmpty = R"(
world:
  kind: forest
  workspace_min: [-10, -10, 0]
  workspace_max: [10, 10, 4]
  forest: {num_pillars: 0}
  dynamic: {count: 0}
)";

TEST(SafetyScenes, HeadOnPairAt1p5MetresPerSecondNeverTouches) {
  const std::string yaml = std::string(kEmpty) + R"(
duration_s: 20
robots: 2
modules: sh
lh: {planner: {desired_speed_mps: 1.5}}
script:
  - {start: [-6, 0, 1.5], goals: [[6, 0, 1.5]]}
  - {start: [6, 0, 1.5], goals: [[-6, 0, 1.5]]}
)";
  const RunSummary with_sh = run(yaml);
  EXPECT_EQ(collisions(with_sh), 0);
  EXPECT_GT(with_sh.min_clearance_m, 0.0);
  EXPECT_GT(with_sh.sh.counters.interventions, 0u);
  // The same scene without SH collides: the test would notice a filter that does nothing.
  std::string without = yaml;
  without.replace(without.find("modules: sh"), 11, "modules: none");
  EXPECT_GT(run(without).collisions.teammate, 0);
}

TEST(SafetyScenes, RobotFlyingAtAWallAtFullSpeedStopsShort) {
  // A two-cell maze: the wall between the cells (with a 1 m door somewhere) stands across the
  // straight line to the goal; the desired speed is the vehicle's maximum.
  const std::string yaml = R"(
duration_s: 12
robots: 1
modules: sh
world:
  kind: maze
  workspace_min: [-10, -4, 0]
  workspace_max: [10, 4, 4]
  maze: {cell_size_m: 10, extra_door_fraction: 0, min_u_traps: 0, door_width_m: 1.0}
  dynamic: {count: 0}
lh: {planner: {desired_speed_mps: 3.0}}
script:
  - {start: [-8.5, -2, 1.5], goals: [[8.5, 2, 1.5]]}
)";
  Simulation sim(load_yaml_string<ScenarioParams>(yaml, "wall"));
  // The scene only tests something if the straight line crosses a wall.
  ASSERT_FALSE(sim.world().static_boxes.empty());
  sim.run();
  const RunSummary s = sim.summary();
  EXPECT_EQ(s.collisions.static_boxes, 0);
  EXPECT_GT(s.sh.counters.interventions, 0u);
  std::string without = yaml;
  without.replace(without.find("modules: sh"), 11, "modules: none");
  EXPECT_GT(run(without).collisions.static_boxes, 0);
}

TEST(SafetyScenes, RobotCrossesMovingBoxesWithoutTouching) {
  const std::string yaml = R"(
duration_s: 25
robots: 1
modules: sh
seed: 3
world:
  kind: forest
  workspace_min: [-6, -6, 0]
  workspace_max: [6, 6, 3]
  forest: {num_pillars: 0}
  dynamic: {count: 14}
script:
  - {start: [-5.5, -5.5, 1.5], goals: [[5.5, 5.5, 1.5], [-5.5, 5.5, 1.5], [5.5, -5.5, 1.5]]}
)";
  const RunSummary s = run(yaml);
  EXPECT_EQ(s.collisions.dynamic, 0);
  std::string without = yaml;
  without.replace(without.find("modules: sh"), 11, "modules: none");
  EXPECT_GT(run(without).collisions.dynamic, 0);
}

TEST(SafetyScenes, EightRobotsSwappingThroughTheOriginNeverTouch) {
  std::ostringstream y;
  y << kEmpty << "duration_s: 30\nrobots: 8\nmodules: sh\nscript:\n";
  for (int i = 0; i < 8; ++i) {
    const double a = 2.0 * M_PI * i / 8.0;
    const double x = 6.0 * std::cos(a), yy = 6.0 * std::sin(a);
    y << "  - {start: [" << x << ", " << yy << ", 1.5], goals: [[" << -x << ", " << -yy << ", 1.5]]}\n";
  }
  const RunSummary s = run(y.str());
  EXPECT_EQ(s.collisions.teammate, 0);
  EXPECT_GT(s.min_clearance_m, 0.0);
  std::string without = y.str();
  without.replace(without.find("modules: sh"), 11, "modules: none");
  EXPECT_GT(run(without).collisions.teammate, 0);
}

}  // namespace
}  // namespace mrnav::sim
