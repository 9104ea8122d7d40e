// Tests of the checks a run makes before it starts (mrnav/sim/scenario_check.hpp, resources.hpp,
// the cross-field rules of ScenarioParams and WorldParams): refusals name the key to change, the
// shipped scenarios pass, the estimate never overflows and grows with what drives it, and the
// check builds the world the simulation builds.
#include "mrnav/sim/scenario_check.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>

#include "mrnav/sim/config.hpp"
#include "mrnav/sim/simulation.hpp"

namespace mrnav::sim {
namespace {

ResourceLimits limits(double memory_gb = 2.0) {
  ResourceLimits l;
  l.max_memory_gb = memory_gb;
  return l;
}

/// The key of the ConfigError that checking `yaml` throws ("" when it passes).
std::string refused_key(const std::string& yaml, std::string* message = nullptr) {
  try {
    const ScenarioParams sc = load_yaml_string<ScenarioParams>(yaml, "t.yaml");
    check_scenario(sc, limits());
  } catch (const ConfigError& e) {
    if (message) *message = e.what();
    return e.key();
  }
  return "";
}

TEST(ScenarioCheck, ShippedScenariosPass) {
  for (const auto& e : std::filesystem::directory_iterator(std::string(MRNAV_SOURCE_DIR) + "/scenarios")) {
    if (e.path().extension() != ".yaml") continue;  // scenarios/worlds/ holds the files of given worlds
    const ScenarioParams sc = load_scenario(e.path().string());
    const ScenarioCheck c = check_scenario(sc, limits());
    EXPECT_LT(c.estimate.memory_bytes(), 0.5 * 1024 * 1024 * 1024) << e.path();
    EXPECT_LT(c.estimate.cpu_s_per_sim_s(), 5.0) << e.path();
    EXPECT_EQ(c.starts_placed, sc.script.empty() ? static_cast<std::size_t>(sc.robots) : 0u) << e.path();
  }
}

TEST(ScenarioCheck, TheIssueCasesNameTheirKeys) {
  std::string why;
  EXPECT_EQ(refused_key("world:\n  dynamic:\n    count: 2000000\n", &why), "world.dynamic.count");
  EXPECT_NE(why.find("expected an integer in [0, 1000000]"), std::string::npos) << why;
  EXPECT_EQ(refused_key("world:\n  dynamic:\n    count: 500000\n", &why), "world.dynamic.count");
  EXPECT_NE(why.find("GB of memory"), std::string::npos) << why;
  EXPECT_NE(why.find("--max-memory-gb"), std::string::npos) << why;
  EXPECT_EQ(refused_key("world:\n  kind: maze\n  maze:\n    cell_size_m: 0.01\n", &why), "world.maze.cell_size_m");
  EXPECT_NE(why.find("t.yaml:4:5:"), std::string::npos) << why;  // located while loading
  EXPECT_EQ(refused_key("robots: 1\nscript:\n  - start: [100, 100, 100]\n", &why), "script[0].start");
  EXPECT_NE(why.find("t.yaml:3:5:"), std::string::npos) << why;
  EXPECT_EQ(refused_key("robots: 1\nscript:\n  - start: [0, 0, 3]\n    goals: [[1, 1, 2], [0, 0, -5]]\n"),
            "script[0].goals[1]");
}

TEST(ScenarioCheck, PlanningTimeFitsTheClocks) {
  std::string why;
  EXPECT_EQ(refused_key("timing:\n  mh_latency_s: 0.012\n", &why), "timing.mh_latency_s");
  EXPECT_NE(why.find("whole multiple of timing.control_period_s"), std::string::npos) << why;
  EXPECT_EQ(refused_key("timing:\n  mh_latency_s: 0.2\n", &why), "timing.mh_latency_s");
  EXPECT_NE(why.find("shorter than robot.mh.replan_period_s"), std::string::npos) << why;
  EXPECT_EQ(refused_key("timing:\n  mh_latency_s: 0.04\n"), "");
}

TEST(ScenarioCheck, NamesAreOneLine) {
  EXPECT_EQ(refused_key("name: \"a\\nb\"\n"), "name");  // it would break the event log's header
  EXPECT_EQ(refused_key("name: \"a b/c\"\nrobots: 2\n"), "");
}

TEST(ScenarioCheck, GeneratorInputsThatCannotMakeAWorld) {
  EXPECT_EQ(refused_key("world:\n  forest:\n    num_pillars: 1000\n"), "world.forest.num_pillars");
  EXPECT_EQ(refused_key("world:\n  forest:\n    min_width_m: 40\n    max_width_m: 40\n"), "world.forest.max_width_m");
  EXPECT_EQ(refused_key("world:\n  kind: maze\n  maze:\n    wall_thickness_m: 3\n"), "world.maze.cell_size_m");
  EXPECT_EQ(refused_key("world:\n  kind: maze\n  maze:\n    door_width_m: 0.2\n"), "world.maze.door_width_m");
  EXPECT_EQ(refused_key("world:\n  kind: maze\n  maze:\n    min_u_traps: 36\n"), "world.maze.min_u_traps");
  EXPECT_EQ(refused_key("world:\n  kind: maze\n  maze:\n    cell_size_m: 1e-300\n"), "world.maze.cell_size_m");
  EXPECT_EQ(refused_key("world:\n  dynamic: {count: 5, max_diagonal_m: 7}\n"), "world.dynamic.max_diagonal_m");
  EXPECT_EQ(refused_key("world:\n  dynamic: {count: 5, rotation_center_xy: [100, 0]}\n"),
            "world.dynamic.rotation_center_xy");
  EXPECT_EQ(refused_key("world:\n  workspace_min: [-1e6, -15, 0]\n"), "world.workspace_min[0]");
  // Below the packing bound the forest is built (it would take at most 263 of these pillars).
  EXPECT_EQ(refused_key("robots: 2\nworld:\n  forest:\n    num_pillars: 100\n"), "");
  // A budget that runs out names its key.
  EXPECT_EQ(refused_key("world:\n  forest:\n    num_pillars: 200\n    max_attempts: 10\n"), "world.forest.num_pillars");
  EXPECT_EQ(refused_key("robots: 200\nmodules: sh\nworld: {workspace_min: [-3, -3, 0], workspace_max: [3, 3, 2],"
                        " forest: {num_pillars: 0}}\n"),
            "robots");
}

TEST(ScenarioCheck, ScriptedPointsAgainstTheWorld) {
  // The maze's outer wall along x = -15 is 0.4 m thick: a robot at x = -14.7 is in it; cell centres are free.
  const std::string maze = "world: {kind: maze}\n";
  EXPECT_EQ(refused_key("robots: 1\n" + maze + "script:\n  - start: [-14.7, 2.5, 1]\n"), "script[0].start");
  EXPECT_EQ(refused_key("robots: 1\n" + maze + "script:\n  - start: [2.5, 2.5, 1]\n    goals: [[-14.7, 2.5, 1]]\n"),
            "script[0].goals[0]");
  EXPECT_EQ(refused_key("robots: 1\n" + maze + "script:\n  - start: [2.5, 2.5, 1]\n    goals: [[-12.5, 2.5, 1]]\n"), "");
  EXPECT_EQ(refused_key("robots: 2\nworld: {forest: {num_pillars: 0}}\n"
                        "script:\n  - start: [0, 0, 1]\n  - start: [0.1, 0, 1]\n"),
            "script[1].start");
  EXPECT_EQ(refused_key("robots: 2\nworld: {forest: {num_pillars: 0}}\n"
                        "script:\n  - start: [0, 0, 1]\n  - start: [3, 0, 1]\n"),
            "");
}

TEST(ScenarioCheck, ResourceLimitsNameTheFlag) {
  const ScenarioParams sc = load_scenario(std::string(MRNAV_SOURCE_DIR) + "/scenarios/forest_400.yaml");
  ResourceLimits tight = limits(0.001);
  try {
    check_scenario(sc, tight);
    ADD_FAILURE() << "no refusal";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("--max-memory-gb"), std::string::npos) << e.what();
  }
  tight = limits();
  tight.max_slowdown = 1e-6;
  EXPECT_THROW(check_scenario(sc, tight), ConfigError);
  tight = limits();
  tight.max_startup_s = 1e-9;
  EXPECT_THROW(check_scenario(sc, tight), ConfigError);
}

TEST(Resources, NoOverflowAtTheEdgesOfEveryRange) {
  ScenarioParams sc;
  sc.robots = 10000;
  sc.world.dynamic.count = 1000000;
  sc.world.workspace_min = Eigen::Vector3d(-3e5, -3e5, -3e5);
  sc.world.workspace_max = Eigen::Vector3d(3e5, 3e5, 3e5);
  sc.world.static_resolution_m = 10.0;
  sc.world.forest.num_pillars = 10000000;
  sc.world.forest.max_width_m = 1e4;
  sc.lh.planner.resolution_m = 1e-3;
  sc.robot.mh.max_expansions = 2147483647;
  sc.robot.estimation.max_samples = 100000;
  sc.timing.physics_step_s = 1e-5;
  for (const WorldKind kind : {WorldKind::Forest, WorldKind::Maze}) {
    sc.world.kind = kind;
    sc.world.maze.cell_size_m = 1e-3;
    const ResourceEstimate e = estimate_resources(sc);
    EXPECT_TRUE(std::isfinite(e.memory_bytes()) && e.memory_bytes() > 1e18);
    EXPECT_TRUE(std::isfinite(e.cpu_s_per_sim_s()) && std::isfinite(e.startup_s()));
    EXPECT_THROW(check_resources(e, limits()), ConfigError);
  }
}

TEST(Resources, GrowWithWhatDrivesThem) {
  ScenarioParams sc;
  double last_memory = 0.0, last_cpu = 0.0;
  for (const int count : {0, 100, 1000, 10000, 100000}) {
    sc.world.dynamic.count = count;
    const ResourceEstimate e = estimate_resources(sc);
    EXPECT_GT(e.memory_bytes(), last_memory);
    EXPECT_GE(e.cpu_s_per_sim_s(), last_cpu);
    last_memory = e.memory_bytes();
    last_cpu = e.cpu_s_per_sim_s();
  }
  const double base = estimate_resources(ScenarioParams{}).cpu_s_per_sim_s();
  sc = ScenarioParams{};
  sc.timing.physics_step_s = 1e-4;
  sc.timing.control_period_s = 1e-3;
  EXPECT_GT(estimate_resources(sc).cpu_s_per_sim_s(), 2.0 * base);  // physics and control ten times as often
}

TEST(ScenarioCheck, BuildsTheWorldTheSimulationBuilds) {
  ScenarioParams sc = load_scenario(std::string(MRNAV_SOURCE_DIR) + "/scenarios/demo.yaml");
  sc.duration_s = 0.01;
  const ScenarioCheck c = check_scenario(sc, limits());
  const Simulation sim(sc);
  EXPECT_EQ(c.world.static_boxes, sim.world().static_boxes);
  ASSERT_EQ(c.world.dynamic_obstacles.size(), sim.world().dynamic_obstacles.size());
  for (int i = 0; i < sim.num_robots(); ++i) EXPECT_TRUE(is_free(c.world, sim.robot_state(i).p, sc.placement, false));
}

TEST(ScenarioCheck, LocateErrorFindsTheKeyInTheDocument) {
  const YAML::Node doc = parse_yaml_string("robots: 2\nworld:\n  dynamic:\n    count: 9\n");
  const ConfigError e = locate_error(ConfigError("too many", {}, 0, 0, "world.dynamic.count"), "f.yaml", doc);
  EXPECT_STREQ(e.what(), "f.yaml:4:5: too many");
  EXPECT_STREQ(locate_error(ConfigError("x", {}, 0, 0, "seed"), "f.yaml", doc).what(), "f.yaml: x");
}

}  // namespace
}  // namespace mrnav::sim
