// Long-horizon planner: straight lines on the empty map (LH ablation), collision-free desired
// trajectories on maze and forest maps (dense sampling with the robot box), NoPath for enclosed
// or occupied goals, start snapping, timing; the deadlock rule.
#include "mrnav/lh/desired_trajectory.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "mrnav/lh/goal_sampler.hpp"
#include "mrnav/map/test_worlds.hpp"
#include "lh/scene.hpp"

namespace mrnav::lh {
namespace {

using V = Eigen::Vector3d;
using map::Box3;
using map::StaticMap;

using test::kWorkspace;
using test::kRobot;

/// Brute force: the robot box (grown by `margin`) at p overlaps no known box.
bool free_at(const StaticMap& m, const V& p, double margin) {
  const Box3 b = kRobot.translated(p).inflated(margin);
  for (const Box3& o : m.known_boxes())
    if (o.overlaps_interior(b)) return false;
  return true;
}

/// Every point of the desired trajectory, sampled every 2 cm, is free with the given margin and
/// inside the workspace; the waypoints match the curve.
void expect_collision_free(const StaticMap& m, const LongHorizonResult& r, double margin, std::size_t from_waypoint = 0) {
  ASSERT_EQ(r.status, Status::Ok);
  const auto& w = r.waypoints;
  ASSERT_GE(w.size(), 1u);
  for (std::size_t i = from_waypoint; i + 1 < w.size(); ++i) {
    const double len = (w[i + 1] - w[i]).norm();
    const int n = std::max(1, static_cast<int>(std::ceil(len / 0.02)));
    for (int k = 0; k <= n; ++k) {
      const V p = w[i] + (w[i + 1] - w[i]) * (static_cast<double>(k) / n);
      ASSERT_TRUE(free_at(m, p, margin)) << "segment " << i << " at " << p.transpose();
      ASSERT_TRUE(kWorkspace.inflated(1e-9).contains(kRobot.translated(p)));
    }
  }
  EXPECT_TRUE(r.desired_trajectory.eval(0.0).isApprox(w.front()));
  EXPECT_TRUE(r.desired_trajectory.eval(r.desired_trajectory.duration()).isApprox(w.back()));
}

std::vector<std::pair<V, V>> random_tasks(const StaticMap& m, std::uint64_t seed, int n) {
  GoalSamplerParams gp;
  gp.clearance_m = 0.3;
  gp.min_separation_m = 0.0;
  gp.min_travel_m = 8.0;
  GoalSampler sampler(m, kWorkspace, gp);
  Rng rng(seed);
  std::vector<std::pair<V, V>> tasks;
  const std::vector<V> none;
  for (int i = 0; i < n; ++i) {
    V s, g;
    EXPECT_EQ(sampler.sample(rng, kRobot, none, nullptr, s), Status::Ok);
    EXPECT_EQ(sampler.sample(rng, kRobot, none, &s, g), Status::Ok);
    tasks.emplace_back(s, g);
  }
  return tasks;
}

TEST(LongHorizonPlanner, EmptyMapGivesTheStraightLine) {
  const StaticMap empty(0.2);
  Rng rng(1);
  for (bool direct : {true, false}) {
    LongHorizonParams p;
    p.direct_if_free = direct;
    p.desired_speed_mps = 1.5;
    LongHorizonPlanner planner(empty, kWorkspace, kRobot, p);
    for (int i = 0; i < 50; ++i) {
      const V s(rng.uniform(-14, 14), rng.uniform(-14, 14), rng.uniform(0.5, 5.5));
      const V g(rng.uniform(-14, 14), rng.uniform(-14, 14), rng.uniform(0.5, 5.5));
      const LongHorizonResult r = planner.plan(s, g);
      ASSERT_EQ(r.status, Status::Ok);
      ASSERT_EQ(r.waypoints.size(), 2u);
      EXPECT_EQ(r.waypoints[0], s);
      EXPECT_EQ(r.waypoints[1], g);
      EXPECT_EQ(r.straight, direct);
      if (direct) {
        EXPECT_EQ(r.expansions, 0u);
      }
      EXPECT_NEAR(r.length_m, (g - s).norm(), 1e-12);
      EXPECT_NEAR(r.desired_trajectory.duration(), (g - s).norm() / 1.5, 1e-12);
      EXPECT_TRUE(r.desired_trajectory.eval(0.5 * r.desired_trajectory.duration()).isApprox(0.5 * (s + g)));
    }
  }
  // Start == goal: a constant trajectory.
  LongHorizonPlanner planner(empty, kWorkspace, kRobot);
  const LongHorizonResult r = planner.plan(V(1, 2, 3), V(1, 2, 3));
  ASSERT_EQ(r.status, Status::Ok);
  EXPECT_EQ(r.waypoints.size(), 1u);
  EXPECT_EQ(r.desired_trajectory.duration(), 0.0);
}

TEST(LongHorizonPlanner, MazePathsNeverCrossInflatedObstacles) {
  Rng world(2);
  const StaticMap maze = StaticMap::from_boxes(map::make_maze_world(world), 0.2);
  const auto tasks = random_tasks(maze, 3, 40);
  for (int conn : {6, 26}) {
    LongHorizonParams p;
    p.connectivity = conn;
    LongHorizonPlanner planner(maze, kWorkspace, kRobot, p);
    EXPECT_TRUE(planner.extruded());
    int searched = 0;
    for (const auto& [s, g] : tasks) {
      const LongHorizonResult r = planner.plan(s, g);
      ASSERT_EQ(r.status, Status::Ok) << s.transpose() << " -> " << g.transpose();
      expect_collision_free(maze, r, p.clearance_m - 1e-6);
      EXPECT_GE(r.length_m, (g - s).norm() - 1e-9);
      if (!r.straight) {
        EXPECT_TRUE(r.planar);
        ++searched;
      }
    }
    EXPECT_GT(searched, 20);
  }
}

TEST(LongHorizonPlanner, ThreeDimensionalSearchOnAForest) {
  Rng world(4);
  const StaticMap forest = StaticMap::from_boxes(map::make_forest_world(world), 0.2);
  const auto tasks = random_tasks(forest, 5, 25);
  for (int conn : {6, 18, 26}) {
    LongHorizonParams p;
    p.connectivity = conn;
    p.resolution_m = 0.3;
    p.planar_if_extruded = false;
    p.direct_if_free = false;
    for (bool shortcut : {true, false}) {
      p.shortcut = shortcut;
      LongHorizonPlanner planner(forest, kWorkspace, kRobot, p);
      for (const auto& [s, g] : tasks) {
        const LongHorizonResult r = planner.plan(s, g);
        ASSERT_EQ(r.status, Status::Ok);
        EXPECT_FALSE(r.planar);
        EXPECT_GT(r.expansions, 0u);
        expect_collision_free(forest, r, p.clearance_m - 1e-6);
        if (shortcut) {
          EXPECT_LE(r.length_m, r.grid_cost_m + 2 * p.resolution_m);
        }
      }
    }
  }
}

TEST(LongHorizonPlanner, PlanarAndThreeDimensionalAgreeOnAnExtrudedMap) {
  Rng world(6);
  const StaticMap maze = StaticMap::from_boxes(map::make_maze_world(world), 0.2);
  const auto tasks = random_tasks(maze, 7, 8);
  LongHorizonParams p;
  p.resolution_m = 0.4;
  LongHorizonPlanner planar(maze, kWorkspace, kRobot, p);
  p.planar_if_extruded = false;
  LongHorizonPlanner full(maze, kWorkspace, kRobot, p);
  for (const auto& [s, g] : tasks) {
    const LongHorizonResult a = planar.plan(s, g), b = full.plan(s, g);
    ASSERT_EQ(a.status, Status::Ok);
    ASSERT_EQ(b.status, Status::Ok);
    expect_collision_free(maze, b, p.clearance_m - 1e-6);
    EXPECT_NEAR(a.length_m, b.length_m, 0.1 * b.length_m);
  }
}

TEST(LongHorizonPlanner, EnclosedOrOccupiedGoal) {
  const Box3 ws(V(-5, -5, 0), V(5, 5, 4));
  // A closed hollow room (walls, floor and ceiling) around (2, 2, 2).
  std::vector<Box3> room;
  const V c(2, 2, 2);
  const double r = 1.0, t = 0.2;
  for (int axis = 0; axis < 3; ++axis)
    for (double side : {-1.0, 1.0}) {
      V lo = c.array() - r - t, hi = c.array() + r + t;
      if (side < 0) hi[axis] = c[axis] - r; else lo[axis] = c[axis] + r;
      room.emplace_back(lo, hi);
    }
  room.emplace_back(V(-3, -3, 0), V(-2, -2, 4));  // and a pillar
  const StaticMap m = StaticMap::from_boxes(room, 0.2);
  LongHorizonPlanner planner(m, ws, kRobot);
  EXPECT_FALSE(planner.extruded());
  const LongHorizonResult enclosed = planner.plan(V(-4, -4, 1), c);
  EXPECT_EQ(enclosed.status, Status::NoPath);
  EXPECT_GT(enclosed.expansions, 0u);
  EXPECT_TRUE(enclosed.desired_trajectory.empty());
  EXPECT_EQ(planner.plan(V(-4, -4, 1), V(-2.5, -2.5, 2)).status, Status::NoPath);  // inside the pillar
  EXPECT_EQ(planner.plan(V(-4, -4, 1), V(0, 0, 9)).status, Status::InvalidInput);  // out of the workspace
  EXPECT_EQ(planner.plan(V(std::nan(""), 0, 1), V(0, 0, 1)).status, Status::InvalidInput);
  LongHorizonParams small;
  small.max_expansions = 10;
  LongHorizonPlanner budget(m, ws, kRobot, small);
  EXPECT_EQ(budget.plan(V(-4, -4, 1), c).status, Status::IterationLimit);
  // A reachable goal behind the room is found in 3-D.
  const LongHorizonResult ok = planner.plan(V(-4, -4, 1), V(4.2, 4.2, 3));
  expect_collision_free(m, ok, 0.1 - 1e-6);
}

TEST(LongHorizonPlanner, StartInsideAnObstacleLeavesTowardsFreeSpace) {
  const std::vector<Box3> walls{Box3(V(-1, -10, 0), V(1, 10, 6)), Box3(V(-10, 4, 0), V(-3, 5, 6))};
  const StaticMap m = StaticMap::from_boxes(walls, 0.2);
  LongHorizonPlanner planner(m, kWorkspace, kRobot);
  // Inside the wall, near its -x face.
  const V start(-0.8, 0, 2), goal(-6, 8, 2);
  const LongHorizonResult r = planner.plan(start, goal);
  ASSERT_EQ(r.status, Status::Ok);
  EXPECT_TRUE(r.start_snapped);
  EXPECT_EQ(r.waypoints.front(), start);
  EXPECT_LT((r.waypoints[1] - start).norm(), 1.0);
  EXPECT_LT(r.waypoints[1].x(), -1.0);
  expect_collision_free(m, r, 0.1 - 1e-6, 1);
  // Next to the wall, within the clearance but free: the path is free from the start on.
  const LongHorizonResult near = planner.plan(V(-1.3, 0, 2), goal);
  ASSERT_EQ(near.status, Status::Ok);
  EXPECT_TRUE(near.start_snapped);
  expect_collision_free(m, near, 0.0);
  // Goal next to the wall, within the clearance: reached.
  const LongHorizonResult g = planner.plan(goal, V(-1.3, -3, 2));
  ASSERT_EQ(g.status, Status::Ok);
  EXPECT_TRUE(g.goal_snapped);
  expect_collision_free(m, g, 0.0);
}

TEST(LongHorizonPlanner, RebuildsWhenTheMapChanges) {
  StaticMap m(0.2);
  LongHorizonPlanner planner(m, kWorkspace, kRobot);
  const V s(-5, 0, 2), g(5, 0, 2);
  EXPECT_TRUE(planner.plan(s, g).straight);
  m.insert_box(Box3(V(-0.5, -3, 0), V(0.5, 3, 6)));
  const LongHorizonResult r = planner.plan(s, g);
  ASSERT_EQ(r.status, Status::Ok);
  EXPECT_FALSE(r.straight);
  expect_collision_free(m, r, 0.1 - 1e-6);
  EXPECT_GT(r.length_m, 10.5);
}

TEST(LongHorizonPlanner, RejectsBadConfiguration) {
  const StaticMap m(0.2);
  LongHorizonParams p;
  p.connectivity = 8;
  EXPECT_THROW(LongHorizonPlanner(m, kWorkspace, kRobot, p), std::invalid_argument);
  p = {};
  p.desired_speed_mps = 0.0;
  EXPECT_THROW(LongHorizonPlanner(m, kWorkspace, kRobot, p), std::invalid_argument);
  EXPECT_THROW(LongHorizonPlanner(m, Box3(V::Zero(), V(0.3, 0.3, 0.3)), kRobot), std::invalid_argument);
  EXPECT_EQ(fields::field_names(LongHorizonParams{}).size(), 9u);
}

TEST(DistanceToGo, DecreasesAlongTheTrajectoryAlsoOnDetours) {
  // A U-shaped desired trajectory: away from the goal first, back along a parallel leg 2 m away.
  const std::vector<V> w{V(0, 0, 1), V(5, 0, 1), V(5, 2, 1), V(0, 2, 1)};
  const auto d = DesiredTrajectory::piecewise_linear_at_speed(w, 1.0);
  std::size_t piece = 0;
  EXPECT_NEAR(distance_to_go(d, w[0], piece), 12.0, 1e-12);
  double prev = 1e9;
  for (double t = 0.0; t <= d.duration(); t += 0.1) {
    const double v = distance_to_go(d, d.eval(t), piece);
    EXPECT_NEAR(v, d.duration() - t, 1e-9) << t;
    EXPECT_LE(v, prev + 1e-12);
    prev = v;
  }
  EXPECT_EQ(piece, 2u);
  // Off the first leg: the distance to it plus what remains of the path, not a jump to the
  // return leg (which is nearer to the goal).
  piece = 0;
  EXPECT_NEAR(distance_to_go(d, V(2, 0.9, 1), piece), 0.9 + 3.0 + 2.0 + 5.0, 1e-12);
  EXPECT_EQ(piece, 0u);
  // The lookahead lets it skip ahead when the robot really is further on.
  EXPECT_NEAR(distance_to_go(d, V(1, 2, 1), piece), 1.0, 1e-12);
  EXPECT_EQ(piece, 2u);
  // The piece only moves forward.
  EXPECT_NEAR(distance_to_go(d, V(2, 0, 1), piece), 2.0 + 2.0, 1e-12);
  std::size_t p0 = 0;
  EXPECT_EQ(distance_to_go(DesiredTrajectory(), V(1, 1, 1), p0), 0.0);
}

TEST(ScheduleTime, IsTheTimeOfTheSamePointDistanceToGoMeasuresFrom) {
  // The U of DistanceToGo at 2 m/s: the legs take 2.5, 1 and 2.5 s.
  const std::vector<V> w{V(0, 0, 1), V(5, 0, 1), V(5, 2, 1), V(0, 2, 1)};
  const auto d = DesiredTrajectory::piecewise_linear_at_speed(w, 2.0);
  std::size_t piece = 0;
  for (double t = 0.0; t <= d.duration(); t += 0.1) {
    std::size_t before = piece;
    EXPECT_NEAR(schedule_time(d, d.eval(t), piece), t, 1e-9) << t;
    EXPECT_GE(piece, before);
  }
  // Off the route: the time of the nearest point of the robot's own part of it, not of the
  // return leg behind it, and the piece is the one distance_to_go keeps.
  piece = 0;
  std::size_t piece_to_go = 0;
  EXPECT_NEAR(schedule_time(d, V(2, 0.9, 1), piece), 1.0, 1e-12);
  distance_to_go(d, V(2, 0.9, 1), piece_to_go);
  EXPECT_EQ(piece, piece_to_go);
  // Behind the start and past the end: clamped to the schedule.
  piece = 0;
  EXPECT_EQ(schedule_time(d, V(-3, 0, 1), piece), 0.0);
  EXPECT_NEAR(schedule_time(d, V(-3, 2, 1), piece), d.duration(), 1e-12);
  EXPECT_EQ(piece, 2u);
  std::size_t p0 = 0;
  EXPECT_EQ(schedule_time(DesiredTrajectory(), V(1, 1, 1), p0), 0.0);
}

TEST(DeadlockDetector, ReportsAfterTimeoutWithoutProgressAndRepeats) {
  DeadlockDetectorParams p;
  p.progress_epsilon_m = 0.2;
  p.timeout_s = 10.0;
  p.repeat_s = 5.0;
  DeadlockDetector det(p);
  const TimeNs s = kNsPerSecond;
  det.reset(0);
  // Progress (0.3 m per step of 0.1 s) for 10 s: never reports.
  for (int i = 0; i <= 100; ++i) EXPECT_FALSE(det.update(i * s / 10, 30.0 - 0.3 * i));
  // Then stuck, with jitter below epsilon.
  int reports = 0;
  TimeNs first = -1;
  for (int i = 101; i <= 600; ++i) {
    const bool r = det.update(i * s / 10, 0.05 * std::sin(i));
    if (r && first < 0) first = i * s / 10;
    reports += r;
  }
  EXPECT_EQ(first, 20 * s);  // timeout 10 s after the last progress
  EXPECT_EQ(reports, 9);     // 20 s, then every 5 s up to 60 s
  EXPECT_TRUE(det.deadlocked(60 * s));
  // A new plan resets it.
  det.reset(60 * s);
  EXPECT_FALSE(det.deadlocked(61 * s));
  EXPECT_FALSE(det.update(61 * s, 10.0));
}

}  // namespace
}  // namespace mrnav::lh
