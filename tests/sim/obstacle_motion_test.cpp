// Tests of the obstacle motions (mrnav/sim/obstacle_motion.hpp, world.dynamic.motions): each kind's
// kinematics, the shares' rounding and validation (located errors), stream independence, and
// determinism of a run that mixes every kind.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "mrnav/core/error.hpp"
#include "mrnav/sim/config.hpp"
#include "mrnav/sim/scenario.hpp"
#include "mrnav/sim/simulation.hpp"
#include "mrnav/sim/world.hpp"

namespace mrnav::sim {
namespace {

using V3 = Eigen::Vector3d;
constexpr double kDt = 1e-3;

/// A world of `n` obstacles all moving by `m` (no pillars unless asked).
World world_of(const MotionParams& m, int n, int pillars = 0, std::uint64_t seed = 3) {
  WorldParams p;
  p.forest.num_pillars = pillars;
  p.dynamic.count = n;
  p.dynamic.motions = {m};
  return generate_world(p, Rng(seed));
}

MotionParams motion(MotionKind k) {
  MotionParams m;
  m.kind = k;
  return m;
}

/// A hand-made constant-velocity obstacle: a cube of edge `edge` at c moving at v.
DynamicObstacle cv_obstacle(const V3& c, const V3& v, double edge) {
  DynamicObstacle o;
  o.box = Box3::from_center_size(c, V3::Constant(edge));
  o.motion.kind = MotionKind::ConstantVelocity;
  o.motion.velocity = v;
  return o;
}

/// Depth of the overlap of two boxes' interiors (0 when apart).
double penetration(const Box3& a, const Box3& b) {
  double d = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 3; ++k) d = std::min(d, std::min(a.max[k], b.max[k]) - std::max(a.min[k], b.min[k]));
  return std::max(0.0, d);
}

TEST(ObstacleMotion, TrefoilFollowsTheFormulaAtSampleTimes) {
  MotionParams m = motion(MotionKind::Trefoil);
  m.size_m = 0.4;
  m.center_min = V3(-5.5, -5.5, 1.0);
  m.center_max = V3(5.5, 5.5, 1.0);
  ScriptedTrefoil hand;  // and one placed by hand, after the drawn ones
  hand.center = V3(2.0, -1.0, 3.0);
  hand.phase = 0.7;
  WorldParams p;
  p.forest.num_pillars = 0;
  p.dynamic.count = 5;
  p.dynamic.motions = {m};
  p.dynamic.trefoils = {hand};
  const World w = generate_world(p, Rng(3));
  ASSERT_EQ(w.dynamic_obstacles.size(), 6u);
  DynamicObstacleSet set(w);
  int step = 0;
  for (const double t : {0.0, 0.5, 3.3, 12.0}) {
    while (step < static_cast<int>(std::lround(t / kDt))) set.step(kDt), ++step;
    for (std::size_t i = 0; i < set.size(); ++i) {
      const Trefoil& tr = w.dynamic_obstacles[i].motion.trefoil;
      const double tau = set.time_s() / tr.time_scale_s + tr.phase;
      const V3 want = tr.center + tr.scale_m * V3(std::sin(tau) + 2 * std::sin(2 * tau),
                                                  std::cos(tau) - 2 * std::cos(2 * tau), -std::sin(3 * tau));
      EXPECT_LT((set.positions()[i] - want).norm(), 1e-9) << "obstacle " << i << " t " << t;
      EXPECT_NEAR(set.boxes()[i].size().x(), 0.4, 1e-12);
    }
    EXPECT_NEAR(set.time_s(), t, 1e-9);
  }
  for (std::size_t i = 0; i + 1 < set.size(); ++i) {
    const Trefoil& tr = w.dynamic_obstacles[i].motion.trefoil;
    EXPECT_TRUE(tr.center.x() >= -5.5 && tr.center.x() <= 5.5 && tr.center.y() >= -5.5 && tr.center.y() <= 5.5);
    EXPECT_EQ(tr.center.z(), 1.0);
    EXPECT_TRUE(tr.phase >= -kTwoPi && tr.phase <= kTwoPi);
    EXPECT_EQ(tr.time_scale_s, 5.2);
  }
  EXPECT_EQ(w.dynamic_obstacles.back().motion.trefoil.center, hand.center);
  // The velocity is the formula's derivative (central difference).
  const Trefoil& tr = w.dynamic_obstacles[0].motion.trefoil;
  EXPECT_LT((tr.velocity(2.0) - (tr.position(2.0 + 1e-6) - tr.position(2.0 - 1e-6)) / 2e-6).norm(), 1e-6);
}

TEST(ObstacleMotion, ConstantVelocityReflectsAtAWorkspaceFace) {
  World w;
  w.workspace = Box3(V3(-5, -5, 0), V3(5, 5, 4));
  w.dynamic_obstacles = {cv_obstacle(V3(4.0, 0, 2), V3(1.0, 0.5, 0), 1.0)};
  DynamicObstacleSet set(w);
  double max_x = -1e9;
  for (int k = 0; k < 2000; ++k) {
    set.step(kDt);
    max_x = std::max(max_x, set.boxes()[0].max.x());
  }
  EXPECT_LE(max_x, 5.0);
  EXPECT_GT(max_x, 5.0 - 1.1 * kDt);  // it reached the face
  EXPECT_LT(set.velocities()[0].x(), 0.0);  // and turned back
  EXPECT_DOUBLE_EQ(set.velocities()[0].y(), 0.5);  // the tangential component is kept
  EXPECT_NEAR(set.velocities()[0].norm(), std::hypot(1.0, 0.5), 1e-12);
}

TEST(ObstacleMotion, ConstantVelocityReflectsAtAStaticBox) {
  World w;
  w.workspace = Box3(V3(-10, -10, 0), V3(10, 10, 6));
  w.static_boxes = {Box3(V3(2, -1, 0), V3(3, 1, 6))};
  w.dynamic_obstacles = {cv_obstacle(V3(0, 0, 3), V3(1.0, 0, 0), 1.0)};
  DynamicObstacleSet set(w);
  double deepest = 0.0;
  for (int k = 0; k < 3000; ++k) {
    set.step(kDt);
    deepest = std::max(deepest, penetration(set.boxes()[0], w.static_boxes[0]));
  }
  EXPECT_LE(deepest, 1.0 * kDt);
  EXPECT_LT(set.velocities()[0].x(), 0.0);
  EXPECT_LT(set.positions()[0].x(), 1.0);  // left again after touching the face at x = 1.5
}

TEST(ObstacleMotion, ConstantVelocityNeverPenetratesPillarsOrLeavesTheWorkspace) {
  MotionParams m = motion(MotionKind::ConstantVelocity);
  m.vertical = true;
  m.speed_mps = Eigen::Vector2d(1.0, 2.0);
  const World w = world_of(m, 24, 70);
  DynamicObstacleSet set(w);
  double deepest = 0.0, outside = 0.0;
  for (int k = 0; k < 8000; ++k) {
    set.step(kDt);
    for (const Box3& b : set.boxes()) {
      for (const Box3& s : w.static_boxes) deepest = std::max(deepest, penetration(b, s));
      outside = std::max({outside, (w.workspace.min - b.min).maxCoeff(), (b.max - w.workspace.max).maxCoeff()});
    }
  }
  EXPECT_LE(deepest, 2.0 * kDt);  // the fastest travel of one step
  EXPECT_LE(outside, 0.0);
}

TEST(ObstacleMotion, WaypointsLoopInOrder) {
  MotionParams m = motion(MotionKind::Waypoints);
  m.num_waypoints = 3;
  m.speed_mps = Eigen::Vector2d(1.0, 1.0);
  const World w = world_of(m, 1);
  const auto& wp = w.dynamic_obstacles[0].motion.waypoints;
  ASSERT_EQ(wp.size(), 3u);
  EXPECT_EQ(wp[0], w.dynamic_obstacles[0].box.center());
  EXPECT_EQ(wp[1].z(), wp[0].z());  // not vertical: one height
  const double loop = (wp[1] - wp[0]).norm() + (wp[2] - wp[1]).norm() + (wp[0] - wp[2]).norm();
  DynamicObstacleSet set(w);
  std::vector<int> visits;
  const int steps = static_cast<int>(std::ceil(2.0 * loop / kDt)) + 10;
  for (int k = 0; k < steps; ++k) {
    set.step(kDt);
    for (int p = 0; p < 3; ++p)
      if ((set.positions()[0] - wp[static_cast<std::size_t>(p)]).norm() < 1e-12 && (visits.empty() || visits.back() != p))
        visits.push_back(p);
    EXPECT_NEAR(set.velocities()[0].norm(), 1.0, 1e-9);
  }
  EXPECT_EQ(visits, (std::vector<int>{1, 2, 0, 1, 2, 0}));
}

TEST(ObstacleMotion, GoalSeekingReachesItsGoalAndDrawsANewOne) {
  MotionParams m = motion(MotionKind::GoalSeeking);
  m.speed_mps = Eigen::Vector2d(2.0, 2.0);
  const World w = world_of(m, 1, 20);
  DynamicObstacleSet set(w);
  const Box3 region = w.dynamic_obstacles[0].motion.goal_region;
  int reached = 0;
  for (int k = 0; k < 60000 && reached < 3; ++k) {
    const V3 goal = set.script(0).goal;
    const double before = (set.positions()[0] - goal).norm();
    set.step(kDt);
    if (set.positions()[0] == goal) {
      ++reached;
      const V3 next = set.script(0).goal;
      EXPECT_NE(next, goal);  // a new goal, drawn in the region at the obstacle's height
      EXPECT_TRUE(region.contains(next));
      EXPECT_EQ(next.z(), goal.z());
      EXPECT_NEAR(set.velocities()[0].norm(), 2.0, 1e-9);
    } else {
      EXPECT_NEAR(before - (set.positions()[0] - goal).norm(), 2.0 * kDt, 1e-9);  // straight at it
    }
  }
  EXPECT_EQ(reached, 3);
}

TEST(ObstacleMotion, InteractiveObstacleMovesAwayFromANearbyRobotAndReturns) {
  MotionParams m = motion(MotionKind::Interactive);
  const World w = world_of(m, 1);
  const V3 home = w.dynamic_obstacles[0].box.center();
  ASSERT_TRUE(w.dynamic_obstacles[0].behavior.interactive());
  DynamicObstacleSet set(w);
  EXPECT_TRUE(set.any_interactive());
  EXPECT_TRUE(set.has_behavior_model(0));
  const std::vector<V3> robot_p = {home + V3(1.0, 0, 0)}, robot_v = {V3::Zero()};
  for (int k = 0; k < 500; ++k) set.step(kDt, robot_p, robot_v);
  const V3 pushed = set.positions()[0];
  EXPECT_LT(pushed.x(), home.x() - 0.1);  // pushed along -x, away from the robot
  EXPECT_NEAR(pushed.y(), home.y(), 1e-9);
  // With no robot about it flies home.
  for (int k = 0; k < 20000; ++k) set.step(kDt);
  EXPECT_LT((set.positions()[0] - home).norm(), 0.05);
  // Without robots it holds its station.
  DynamicObstacleSet still(w);
  for (int k = 0; k < 100; ++k) still.step(kDt);
  EXPECT_EQ(still.positions()[0], home);
}

TEST(ObstacleMotion, ScriptedKindsAreNotBehaviourModels) {
  for (MotionKind k : {MotionKind::ConstantVelocity, MotionKind::Waypoints, MotionKind::Trefoil, MotionKind::GoalSeeking}) {
    const DynamicObstacleSet set(world_of(motion(k), 2));
    EXPECT_FALSE(set.has_behavior_model(0)) << to_string(k);
    EXPECT_FALSE(set.any_interactive());
  }
  const DynamicObstacleSet rot(world_of(motion(MotionKind::Rotation), 2));
  EXPECT_TRUE(rot.has_behavior_model(1));
  EXPECT_FALSE(rot.any_interactive());
}

TEST(ObstacleMotion, SharesAreRoundedByLargestRemainder) {
  std::vector<MotionParams> ms(6);
  const double shares[] = {0.3, 0.15, 0.15, 0.1, 0.133333, 0.166667};
  for (int k = 0; k < 6; ++k) ms[static_cast<std::size_t>(k)].share = shares[k];
  EXPECT_EQ(motion_counts(ms, 300), (std::vector<int>{90, 45, 45, 30, 40, 50}));
  ms.insert(ms.begin() + 2, MotionParams{});
  ms[2].share = 0.0;
  EXPECT_EQ(motion_counts(ms, 300), (std::vector<int>{90, 45, 0, 45, 30, 40, 50}));
  std::vector<MotionParams> thirds(3);
  for (auto& m : thirds) m.share = 1.0 / 3.0;
  EXPECT_EQ(motion_counts(thirds, 10), (std::vector<int>{4, 3, 3}));  // ties: list order
}

/// Obstacles of a world with every kind, optionally with a zero-share entry of a kind in front.
std::vector<DynamicObstacle> mixed(bool with_zero_entry) {
  WorldParams p;
  p.forest.num_pillars = 30;
  p.dynamic.count = 60;
  for (MotionKind k : {MotionKind::Rotation, MotionKind::ConstantVelocity, MotionKind::Waypoints, MotionKind::Trefoil,
                       MotionKind::GoalSeeking, MotionKind::Interactive}) {
    p.dynamic.motions.push_back(motion(k));
    p.dynamic.motions.back().share = 1.0 / 6.0;
  }
  if (with_zero_entry) {
    p.dynamic.motions.insert(p.dynamic.motions.begin(), motion(MotionKind::Waypoints));
    p.dynamic.motions.front().share = 0.0;
  }
  return generate_world(p, Rng(5)).dynamic_obstacles;
}

TEST(ObstacleMotion, AZeroShareEntryDrawsNothingAndMovesNoOtherObstacle) {
  const auto a = mixed(false), b = mixed(true);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].box, b[i].box) << i;
    EXPECT_EQ(a[i].motion.kind, b[i].motion.kind) << i;
    EXPECT_EQ(a[i].motion.waypoints, b[i].motion.waypoints) << i;
    EXPECT_EQ(a[i].behavior, b[i].behavior) << i;
  }
}

TEST(ObstacleMotion, AnEmptyListIsOneRotationEntry) {
  WorldParams p;
  p.dynamic.count = 40;
  const World a = generate_world(p, Rng(9));
  p.dynamic.motions = {motion(MotionKind::Rotation)};
  const World b = generate_world(p, Rng(9));
  ASSERT_EQ(a.dynamic_obstacles.size(), 40u);
  for (std::size_t i = 0; i < 40; ++i) {
    EXPECT_EQ(a.dynamic_obstacles[i].box, b.dynamic_obstacles[i].box);
    EXPECT_EQ(a.dynamic_obstacles[i].behavior, b.dynamic_obstacles[i].behavior);
    EXPECT_EQ(a.dynamic_obstacles[i].behavior.movement.kind, mh::MovementKind::Rotation);
  }
}

ConfigError motion_load_error(const std::string& dynamic_yaml) {
  const std::string text = "name: x\nworld:\n  dynamic:\n    count: 10\n" + dynamic_yaml;
  try {
    load_yaml_string<ScenarioParams>(text, "scenarios/x.yaml");
  } catch (const ConfigError& e) {
    return e;
  }
  ADD_FAILURE() << "no ConfigError for\n" << text;
  return ConfigError("none");
}

TEST(ObstacleMotion, BadEntriesGiveLocatedErrors) {
  ConfigError e = motion_load_error("    motions:\n      - {kind: rotation, share: 0.5}\n      - {kind: spiral, share: 0.5}\n");
  EXPECT_EQ(e.key(), "world.dynamic.motions[1].kind");
  EXPECT_EQ(e.line(), 7);
  EXPECT_NE(e.message().find("constant_velocity"), std::string::npos) << e.message();

  e = motion_load_error("    motions:\n      - {kind: rotation, share: 1.5}\n      - {kind: trefoil, share: -0.5}\n");
  EXPECT_EQ(e.key(), "world.dynamic.motions[0].share");

  e = motion_load_error("    motions:\n      - {kind: rotation, share: 1}\n      - {kind: trefoil, share: -0.5}\n");
  EXPECT_EQ(e.key(), "world.dynamic.motions[1].share");
  EXPECT_EQ(e.line(), 7);

  e = motion_load_error("    motions:\n      - {kind: rotation, share: 0.5}\n      - {kind: trefoil, share: 0.4}\n");
  EXPECT_EQ(e.key(), "world.dynamic.motions");
  EXPECT_NE(e.message().find("sum to 0.9"), std::string::npos) << e.message();

  e = motion_load_error("    motions:\n      - {kind: interactive, share: 1, repulsive_strength: 0}\n");
  EXPECT_EQ(e.key(), "world.dynamic.motions[0].repulsive_strength");

  e = motion_load_error("    motions:\n      - {kind: trefoil, share: 1, center_min: [0, 0, 1]}\n");
  EXPECT_EQ(e.key(), "world.dynamic.motions[0].center_max");

  e = motion_load_error("    motions:\n      - {kind: trefoil, share: 1, time_scale_s: 0.01}\n");
  EXPECT_EQ(e.key(), "world.dynamic.motions[0].time_scale_s");

  e = motion_load_error("    trefoils:\n      - {center: [0, 0, 1]}\n      - {center: [40, 0, 1]}\n");
  EXPECT_EQ(e.key(), "world.dynamic.trefoils[1].center");
}

// A short run with every kind (interactive ones near the robots) and the full stack: the same
// event log twice, and the estimator scored only on the behaviour-model obstacles.
const char* kMixed = R"(
name: mixed
seed: 4
duration_s: 3
robots: 3
modules: lh,mh,sh
world:
  kind: forest
  workspace_min: [-6, -6, 0]
  workspace_max: [6, 6, 3]
  forest: {num_pillars: 6}
  dynamic:
    count: 24
    min_diagonal_m: 0.6
    max_diagonal_m: 0.8
    motions:
      - {kind: rotation, share: 0.2}
      - {kind: constant_velocity, share: 0.2}
      - {kind: waypoints, share: 0.1}
      - {kind: trefoil, share: 0.1, scale_m: 0.5}
      - {kind: goal_seeking, share: 0.2}
      - {kind: interactive, share: 0.2}
    trefoils:
      - {center: [1, 1, 1.5], phase: 0.3}
)";

TEST(ObstacleMotion, AMixedRunIsDeterministic) {
  const ScenarioParams sc = load_yaml_string<ScenarioParams>(kMixed, "mixed");
  Simulation a(sc), b(sc);
  a.run();
  b.run();
  EXPECT_EQ(a.log_hash(), b.log_hash());
  const RunSummary s = a.summary();
  EXPECT_GT(s.mh.estimation.prediction_errors, 0u);
}

}  // namespace
}  // namespace mrnav::sim
