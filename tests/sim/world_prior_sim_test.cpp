// An imperfect prior map in the simulator (world.prior): LH's goals are drawn free in the truth and
// in its map together, so a pillar that is not there never leaves LH with a goal it cannot plan to;
// the summary says how the map differed.
#include <gtest/gtest.h>

#include <string>

#include "mrnav/sim/config.hpp"
#include "mrnav/sim/simulation.hpp"
#include "support/volume.hpp"

namespace mrnav::sim {
namespace {

const char* kPriorScenario = R"(
name: prior
seed: 4
duration_s: 20
robots: 4
modules: lh,mh,sh
world:
  kind: forest
  workspace_min: [-8, -8, 0]
  workspace_max: [8, 8, 3]
  forest: {num_pillars: 8}
  prior: {missing_share: 0.25, extra_count: 16}
)";

TEST(WorldPriorSimulation, EveryDrawnGoalIsPlannableOnThePriorMap) {
  ScenarioParams sc = load_yaml_string<ScenarioParams>(kPriorScenario, "prior");
  sc.duration_s = static_cast<double>(test::volume(20, 8));
  Simulation sim(sc);
  sim.run();
  const RunSummary s = sim.summary();
  EXPECT_EQ(s.maps.true_boxes, 8u);
  EXPECT_EQ(s.maps.prior_missing, 2u);
  EXPECT_EQ(s.maps.prior_extra, 16u);
  EXPECT_EQ(s.maps.prior_boxes, 8u - 2u + 16u);
  EXPECT_GE(s.lh.coordinator.tasks_assigned, 4u);
  EXPECT_EQ(s.lh.coordinator.plan_failures, 0u);
  EXPECT_EQ(s.collisions.episodes, 0);
}

}  // namespace
}  // namespace mrnav::sim
