// Stress-test variants: drawn inside their documented ranges, the same on every call, all robot
// parameters at their defaults, and every drawn world can be generated.
#include "mrnav/sim/variants.hpp"

#include <gtest/gtest.h>

#include "mrnav/sim/config.hpp"
#include "mrnav/sim/world.hpp"
#include "support/volume.hpp"

namespace mrnav::sim {
namespace {

TEST(Variants, DrawsStayInTheirRangesAndEveryWorldCanBeGenerated) {
  const VariantRanges r;
  const std::string default_robot = to_yaml(ScenarioParams{}.robot);
  int mazes = 0, forests = 0;
  for (int k = 1; k <= static_cast<int>(test::volume(60, 12)); ++k) {
    const ScenarioParams sc = draw_variant(5, k);
    EXPECT_EQ(sc.name, "stress_" + std::to_string(k));
    EXPECT_EQ(sc.modules, "lh,mh,sh");
    EXPECT_EQ(to_yaml(sc.robot), default_robot) << "draw " << k << ": robot parameters must stay at their defaults";
    const double width = sc.world.workspace_max.x() - sc.world.workspace_min.x();
    EXPECT_GE(width, r.min_width_m);
    EXPECT_LE(width, r.max_width_m);
    EXPECT_GE(sc.robots, r.min_robots);
    EXPECT_LE(sc.robots, r.max_robots);
    EXPECT_GE(sc.world.dynamic.count, r.min_obstacles);
    EXPECT_LE(sc.world.dynamic.count, r.max_obstacles);
    EXPECT_GE(sc.world.dynamic.min_speed_mps, r.min_obstacle_speed_mps);
    EXPECT_LE(sc.world.dynamic.max_speed_mps, r.max_obstacle_speed_mps);
    EXPECT_LE(sc.world.dynamic.min_speed_mps, sc.world.dynamic.max_speed_mps);
    EXPECT_LE(sc.channel.drop_probability, r.max_drop_probability);
    EXPECT_LE(sc.channel.delay_max_s, r.max_delay_s);
    EXPECT_LE(sc.sensing.position_noise_std_m, r.max_position_noise_m);
    if (sc.world.kind == WorldKind::Maze) {
      ++mazes;
      EXPECT_GE(sc.world.maze.cell_size_m, r.min_cell_m);
      EXPECT_LE(sc.world.maze.cell_size_m, r.max_cell_m);
      EXPECT_GE(sc.world.maze.door_width_m, r.min_door_m);
      EXPECT_LE(sc.world.maze.door_width_m, r.max_door_m);
    } else {
      ++forests;
      EXPECT_LE(sc.world.forest.num_pillars, r.max_pillars);
    }
    sc.validate();
    EXPECT_NO_THROW(generate_world(sc.world, Rng(sc.seed).stream("world"))) << describe_variant(sc);
    // The same draw twice; another batch seed draws another variant.
    EXPECT_EQ(to_yaml(draw_variant(5, k)), to_yaml(sc));
    EXPECT_NE(to_yaml(draw_variant(6, k)), to_yaml(sc));
  }
  EXPECT_GT(mazes, 0);
  EXPECT_GT(forests, 0);
}

TEST(Variants, AVariantLoadsBackFromItsYaml) {
  const ScenarioParams sc = draw_variant(11, 3, 42.0);
  const ScenarioParams back = load_yaml_string<ScenarioParams>(to_yaml(sc, true), "variant");
  EXPECT_EQ(to_yaml(back), to_yaml(sc));
  EXPECT_EQ(back.duration_s, 42.0);
}

}  // namespace
}  // namespace mrnav::sim
