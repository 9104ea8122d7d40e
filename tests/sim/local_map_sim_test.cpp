// The robots' local maps in the simulator (local_map.hpp, docs/simulator.md "Sensing"): every MH
// plan input, recorded, holds the true boxes of the planning region that the robot has sensed —
// all of those within the sensing range at the plan, none it has never been near — and the
// summary counts what the robots did not know.
#include <gtest/gtest.h>

#include <algorithm>
#include <string>

#include "mrnav/map/static_map.hpp"
#include "mrnav/mh/planner.hpp"
#include "mrnav/mh/recording.hpp"
#include "mrnav/sim/config.hpp"
#include "mrnav/sim/simulation.hpp"
#include "support/volume.hpp"

namespace mrnav::sim {
namespace {

const char* kSensingScenario = R"(
name: local_map
seed: 3
duration_s: 4
robots: 3
modules: lh,mh,sh
world:
  kind: forest
  workspace_min: [-10, -10, 0]
  workspace_max: [10, 10, 3]
  forest: {num_pillars: 30}
)";

struct Outcome {
  RunSummary summary;
  std::vector<mh::RecordedPlanInput> plans;
  World world;
};

Outcome run_with_range(double range_m) {
  ScenarioParams sc = load_yaml_string<ScenarioParams>(kSensingScenario, "local_map");
  sc.sensing.range_m = range_m;
  sc.duration_s = static_cast<double>(test::volume(4, 2));
  RunOptions opt;
  opt.mh_record_path = std::string(MRNAV_BINARY_DIR) + "/local_map_sim_test_" + std::to_string(range_m) + ".txt";
  opt.mh_record_every = 1;
  Simulation sim(sc, opt);
  sim.run();
  return {sim.summary(), mh::read_plan_inputs(opt.mh_record_path), sim.world()};
}

double box_distance(const Eigen::Vector3d& p, const Box3& b) { return point_box_distance<double, 3>(p, b).distance; }

TEST(LocalMapSimulation, PlansSeeTheSensedBoxesOnly) {
  const Outcome r = run_with_range(2.5);
  ASSERT_FALSE(r.plans.empty());
  const map::StaticMap truth = map::StaticMap::from_boxes(r.world.static_boxes, 0.2);
  // A plan starts from the robot's reference, which is within centimetres of where it sensed.
  const double slack_m = 0.3;
  std::size_t fewer = 0;
  std::vector<Box3> region_boxes;
  for (const auto& plan : r.plans) {
    ASSERT_TRUE(plan.params.has_value());
    const Box3 region =
        mh::MediumHorizonPlanner<double, 3>::planning_region(*plan.params, plan.position, r.world.workspace);
    truth.boxes_in(region.inflated(slack_m), region_boxes);
    for (const Box3& b : plan.static_boxes)
      EXPECT_NE(std::find(region_boxes.begin(), region_boxes.end(), b), region_boxes.end()) << plan.name;
    for (const Box3& b : region_boxes)
      if (box_distance(plan.position, b) <= 2.5 - slack_m && b.intersects(region.inflated(-slack_m))) {
        EXPECT_NE(std::find(plan.static_boxes.begin(), plan.static_boxes.end(), b), plan.static_boxes.end())
            << plan.name;
      }
    fewer += plan.static_boxes.size() + 2 < region_boxes.size();
  }
  EXPECT_GT(fewer, 0u);
  EXPECT_GT(r.summary.maps.mh_unknown_boxes, 0u);
  EXPECT_GT(r.summary.maps.local_boxes_max, 0u);
  EXPECT_LT(r.summary.maps.local_boxes_max, r.summary.maps.true_boxes);
  EXPECT_EQ(r.summary.maps.true_boxes, r.world.static_boxes.size());
  EXPECT_EQ(r.summary.maps.prior_boxes, r.summary.maps.true_boxes);  // a perfect prior
  for (const auto& robot : r.summary.per_robot) EXPECT_LE(robot.local_boxes, r.summary.maps.local_boxes_max);
}

TEST(LocalMapSimulation, NothingInRangeNothingKnown) {
  const Outcome r = run_with_range(0.0);
  ASSERT_FALSE(r.plans.empty());
  for (const auto& plan : r.plans) EXPECT_TRUE(plan.static_boxes.empty()) << plan.name;
  EXPECT_EQ(r.summary.maps.local_boxes_max, 0u);
  EXPECT_GT(r.summary.maps.mh_unknown_boxes, 0u);
  EXPECT_GT(r.summary.maps.sensings, 0u);
}

}  // namespace
}  // namespace mrnav::sim
