// Central coordinator: assigns on TaskDone, re-plans after a DeadlockReport, ignores stale and
// duplicate reports, re-sends a lost assignment, draws new goals after repeated deadlocks; the
// LH ablation (empty prior map) gives straight lines to goals that are free in the true map.
#include "mrnav/lh/coordinator.hpp"

#include <gtest/gtest.h>

#include "mrnav/map/test_worlds.hpp"
#include "lh/scene.hpp"

namespace mrnav::lh {
namespace {

using V = Eigen::Vector3d;
using map::Box3;
using map::StaticMap;

using test::kWorkspace;
using test::kRobot;
constexpr TimeNs kS = kNsPerSecond;

class CountingObserver : public PlanObserver {
 public:
  void on_plan_begin(int robot) override {
    ++begins;
    last_robot = robot;
  }
  void on_plan_end(int robot, const LongHorizonResult& r) override {
    ++ends;
    EXPECT_EQ(robot, last_robot);
    expansions += r.expansions;
  }
  int begins = 0, ends = 0, last_robot = -1;
  std::size_t expansions = 0;
};

bool free_in(const StaticMap& m, const V& p) {
  for (const Box3& o : m.known_boxes())
    if (o.overlaps_interior(kRobot.translated(p))) return false;
  return true;
}

class CoordinatorTest : public ::testing::Test {
 protected:
  static CoordinatorParams params() {
    CoordinatorParams p;
    p.max_replans_per_task = 3;  // these tests cover the goal change after repeated deadlocks
    return p;
  }
  CoordinatorTest() : maze(make_maze()), coord(maze, maze, kWorkspace, params(), Rng(99)) {
    coord.set_plan_observer(&observer);
  }
  static StaticMap make_maze() {
    Rng rng(5);
    return StaticMap::from_boxes(map::make_maze_world(rng), 0.2);
  }
  /// A free start for robot i (robots in separate spots).
  V start(int i) const {
    GoalSampler s(maze, kWorkspace, GoalSamplerParams{});
    Rng rng(1000 + static_cast<std::uint64_t>(i));
    V p;
    EXPECT_EQ(s.sample(rng, kRobot, {}, nullptr, p), Status::Ok);
    return p;
  }
  StaticMap maze;
  Coordinator coord;
  CountingObserver observer;
  std::vector<comm::TaskAssignment> out;
};

TEST_F(CoordinatorTest, AssignsFirstTaskAndNewTaskOnTaskDone) {
  const V p0 = start(0);
  ASSERT_EQ(coord.add_robot(0, kRobot, p0, 0, out), Status::Ok);
  ASSERT_EQ(out.size(), 1u);
  const comm::TaskAssignment a = out[0];
  EXPECT_EQ(a.robot, 0);
  EXPECT_EQ(a.task_id, 1u);
  EXPECT_EQ(a.plan_id, 1u);
  EXPECT_EQ(a.start_time, 0);
  EXPECT_TRUE(a.desired_trajectory.eval(0.0).isApprox(p0));
  EXPECT_TRUE(a.desired_trajectory.eval(a.desired_trajectory.duration()).isApprox(a.goal));
  EXPECT_TRUE(free_in(maze, a.goal));
  EXPECT_EQ(coord.add_robot(0, kRobot, p0, 0, out), Status::InvalidInput);

  out.clear();
  const comm::TaskDone done{0, 1, a.goal, 30 * kS};
  ASSERT_EQ(coord.handle(done, 30 * kS, out), Status::Ok);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].task_id, 2u);
  EXPECT_EQ(out[0].plan_id, 2u);
  EXPECT_EQ(out[0].start_time, 30 * kS);
  EXPECT_NE(out[0].goal, a.goal);
  EXPECT_TRUE(out[0].desired_trajectory.eval(0.0).isApprox(a.goal));
  EXPECT_EQ(coord.stats().tasks_assigned, 2u);
  EXPECT_EQ(observer.begins, observer.ends);
  EXPECT_GE(observer.begins, 2);

  // The same TaskDone again (duplicate, shortly after): no second assignment.
  out.clear();
  EXPECT_EQ(coord.handle(done, 30 * kS + kS / 2, out), Status::Skipped);
  EXPECT_TRUE(out.empty());
  EXPECT_EQ(coord.robot(0)->assignment.task_id, 2u);
  // A TaskDone for a task never assigned: ignored.
  EXPECT_EQ(coord.handle(comm::TaskDone{0, 7, a.goal, 31 * kS}, 31 * kS, out), Status::Skipped);
  EXPECT_TRUE(out.empty());
  // Unknown robot.
  EXPECT_EQ(coord.handle(comm::TaskDone{5, 1, a.goal, 31 * kS}, 31 * kS, out), Status::InvalidInput);
}

TEST_F(CoordinatorTest, ReplansAfterDeadlockAndIgnoresStaleReports) {
  const V p0 = start(0);
  ASSERT_EQ(coord.add_robot(0, kRobot, p0, 0, out), Status::Ok);
  const comm::TaskAssignment first = out.back();
  out.clear();

  // Deadlocked somewhere along the way.
  const V stuck = first.desired_trajectory.eval(0.5 * first.desired_trajectory.duration());
  const comm::DeadlockReport report{0, first.task_id, first.plan_id, stuck, 20 * kS};
  ASSERT_EQ(coord.handle(report, 20 * kS, out), Status::Ok);
  ASSERT_EQ(out.size(), 1u);
  const comm::TaskAssignment replan = out[0];
  EXPECT_EQ(replan.task_id, first.task_id);  // same task, same goal
  EXPECT_EQ(replan.goal, first.goal);
  EXPECT_EQ(replan.plan_id, first.plan_id + 1);
  EXPECT_EQ(replan.start_time, 20 * kS);
  EXPECT_TRUE(replan.desired_trajectory.eval(0.0).isApprox(stuck));
  EXPECT_TRUE(replan.desired_trajectory.eval(replan.desired_trajectory.duration()).isApprox(first.goal));
  EXPECT_EQ(coord.stats().replans, 1u);

  // The same report delivered twice, or late: names the old plan, ignored.
  out.clear();
  EXPECT_EQ(coord.handle(report, 20 * kS + kS / 10, out), Status::Skipped);
  EXPECT_TRUE(out.empty());
  comm::DeadlockReport late = report;
  late.time = 19 * kS;
  EXPECT_EQ(coord.handle(late, 21 * kS, out), Status::Skipped);
  EXPECT_TRUE(out.empty());
  // A report about a plan newer than any sent: ignored.
  comm::DeadlockReport future = report;
  future.plan_id = 50;
  EXPECT_EQ(coord.handle(future, 21 * kS, out), Status::Skipped);
  EXPECT_TRUE(out.empty());
  EXPECT_EQ(coord.robot(0)->assignment.plan_id, replan.plan_id);
  EXPECT_GE(coord.stats().ignored, 3u);

  // After TaskDone, a deadlock report from the old task is stale too.
  ASSERT_EQ(coord.handle(comm::TaskDone{0, first.task_id, first.goal, 40 * kS}, 40 * kS, out), Status::Ok);
  out.clear();
  comm::DeadlockReport old = report;
  old.plan_id = replan.plan_id;
  old.time = 39 * kS;
  EXPECT_EQ(coord.handle(old, 40 * kS + kS / 2, out), Status::Skipped);
  EXPECT_TRUE(out.empty());
}

TEST_F(CoordinatorTest, DefaultNeverChangesTheGoalOnDeadlock) {
  Coordinator coord(maze, maze, kWorkspace, CoordinatorParams{}, Rng(99));
  ASSERT_EQ(coord.add_robot(0, kRobot, start(0), 0, out), Status::Ok);
  comm::TaskAssignment cur = out.back();
  const comm::TaskAssignment first = cur;
  TimeNs t = 10 * kS;
  for (int i = 0; i < 10; ++i) {
    out.clear();
    ASSERT_EQ(coord.handle(comm::DeadlockReport{0, cur.task_id, cur.plan_id, cur.desired_trajectory.eval(1.0), t}, t, out),
              Status::Ok);
    ASSERT_EQ(out.size(), 1u);
    EXPECT_EQ(out[0].task_id, first.task_id);
    EXPECT_EQ(out[0].goal, first.goal);
    cur = out[0];
    t += 10 * kS;
  }
  EXPECT_EQ(coord.stats().goals_changed_on_deadlock, 0u);
}

TEST(Coordinator, AFailedReplanKeepsTheGoalByDefault) {
  // A sealed room (walls of full height): from inside it no path leads to a goal outside.
  const std::vector<Box3> room = {Box3(V(2.0, 2.0, 0), V(2.4, 6.0, 6)), Box3(V(5.6, 2.0, 0), V(6.0, 6.0, 6)),
                                  Box3(V(2.0, 2.0, 0), V(6.0, 2.4, 6)), Box3(V(2.0, 5.6, 0), V(6.0, 6.0, 6))};
  const StaticMap map = StaticMap::from_boxes(room, 0.2);
  for (const int max_replans : {-1, 0}) {
    CoordinatorParams p;
    p.max_replans_per_task = max_replans;
    Coordinator coord(map, map, kWorkspace, p, Rng(3));
    std::vector<comm::TaskAssignment> out;
    ASSERT_EQ(coord.add_robot(0, kRobot, V(-8, -8, 2), 0, out, nullptr), Status::Ok);
    const comm::TaskAssignment first = out.back();
    ASSERT_FALSE(first.goal.x() > 2.0 && first.goal.x() < 6.0 && first.goal.y() > 2.0 && first.goal.y() < 6.0);
    out.clear();
    const Status s = coord.handle(comm::DeadlockReport{0, first.task_id, first.plan_id, V(4, 4, 2), 5 * kS}, 5 * kS, out);
    EXPECT_EQ(coord.stats().replan_failures, max_replans < 0 ? 1u : 0u);
    if (max_replans < 0) {
      EXPECT_NE(s, Status::Ok);
      EXPECT_TRUE(out.empty());  // nothing sent: the robot keeps its trajectory and its task
      EXPECT_EQ(coord.robot(0)->assignment.task_id, first.task_id);
      EXPECT_EQ(coord.stats().goals_changed_on_deadlock, 0u);
    } else {
      EXPECT_EQ(coord.stats().goals_changed_on_deadlock, 1u);  // no re-plan allowed: a new goal
    }
  }
}

TEST_F(CoordinatorTest, NewGoalAfterRepeatedDeadlocks) {
  ASSERT_EQ(coord.add_robot(3, kRobot, start(3), 0, out), Status::Ok);
  const comm::TaskAssignment first = out.back();
  const int n = coord.params().max_replans_per_task;
  TimeNs t = 10 * kS;
  comm::TaskAssignment cur = first;
  for (int i = 0; i < n; ++i) {
    out.clear();
    const V p = cur.desired_trajectory.eval(1.0);
    ASSERT_EQ(coord.handle(comm::DeadlockReport{3, cur.task_id, cur.plan_id, p, t}, t, out), Status::Ok);
    ASSERT_EQ(out.size(), 1u);
    EXPECT_EQ(out[0].task_id, first.task_id);
    EXPECT_EQ(out[0].goal, first.goal);
    cur = out[0];
    t += 10 * kS;
  }
  out.clear();
  ASSERT_EQ(coord.handle(comm::DeadlockReport{3, cur.task_id, cur.plan_id, cur.desired_trajectory.eval(1.0), t}, t, out),
            Status::Ok);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].task_id, first.task_id + 1);
  EXPECT_NE(out[0].goal, first.goal);
  EXPECT_EQ(coord.stats().goals_changed_on_deadlock, 1u);
  EXPECT_EQ(coord.robot(3)->replans, 0);
}

TEST_F(CoordinatorTest, ResendsALostAssignment) {
  ASSERT_EQ(coord.add_robot(1, kRobot, start(1), 0, out), Status::Ok);
  const comm::TaskAssignment first = out.back();
  out.clear();
  ASSERT_EQ(coord.handle(comm::TaskDone{1, first.task_id, first.goal, 10 * kS}, 10 * kS, out), Status::Ok);
  const comm::TaskAssignment second = out.back();
  out.clear();
  // The robot never got `second`: its state reports still name the first plan.
  const comm::StateReport soon{1, first.task_id, first.plan_id, first.goal, V::Zero(), 10 * kS + kS / 2};
  EXPECT_EQ(coord.handle(soon, 10 * kS + kS / 2, out), Status::Skipped);  // may be in flight
  EXPECT_TRUE(out.empty());
  const comm::StateReport later{1, first.task_id, first.plan_id, first.goal, V::Zero(), 13 * kS};
  ASSERT_EQ(coord.handle(later, 13 * kS, out), Status::Ok);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].task_id, second.task_id);
  EXPECT_EQ(out[0].plan_id, second.plan_id);
  EXPECT_EQ(out[0].goal, second.goal);
  EXPECT_EQ(out[0].start_time, second.start_time);
  EXPECT_EQ(out[0].sent_time, 13 * kS);
  // Rate limited.
  out.clear();
  EXPECT_EQ(coord.handle(later, 13 * kS + kS / 2, out), Status::Skipped);
  EXPECT_TRUE(out.empty());
  // The robot keeps re-sending its old TaskDone: re-sends, not new tasks.
  ASSERT_EQ(coord.handle(comm::TaskDone{1, first.task_id, first.goal, 15 * kS}, 15 * kS, out), Status::Ok);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].task_id, second.task_id);
  EXPECT_EQ(coord.stats().resends, 2u);
  EXPECT_EQ(coord.stats().tasks_assigned, 2u);
  // A report on the current plan does nothing.
  out.clear();
  EXPECT_EQ(coord.handle(comm::StateReport{1, second.task_id, second.plan_id, first.goal, V::Zero(), 16 * kS}, 16 * kS, out),
            Status::Skipped);
  EXPECT_TRUE(out.empty());
}

TEST_F(CoordinatorTest, KeepsGoalsApartAndIsDeterministic) {
  Coordinator other(maze, maze, kWorkspace, CoordinatorParams{}, Rng(99));
  std::vector<comm::TaskAssignment> out2;
  for (int i = 0; i < 6; ++i) {
    ASSERT_EQ(coord.add_robot(i, kRobot, start(i), 0, out), Status::Ok);
    ASSERT_EQ(other.add_robot(i, kRobot, start(i), 0, out2), Status::Ok);
  }
  for (int round = 0; round < 3; ++round)
    for (int i = 0; i < 6; ++i) {
      const comm::TaskAssignment a = coord.robot(i)->assignment;
      const TimeNs t = (round + 1) * 60 * kS;
      ASSERT_EQ(coord.handle(comm::TaskDone{i, a.task_id, a.goal, t}, t, out), Status::Ok);
      ASSERT_EQ(other.handle(comm::TaskDone{i, a.task_id, a.goal, t}, t, out2), Status::Ok);
    }
  ASSERT_EQ(out.size(), out2.size());
  for (std::size_t k = 0; k < out.size(); ++k) {
    EXPECT_EQ(out[k].goal, out2[k].goal);
    EXPECT_EQ(out[k].desired_trajectory.num_pieces(), out2[k].desired_trajectory.num_pieces());
  }
  const double sep = coord.params().goals.min_separation_m;
  for (int i = 0; i < 6; ++i)
    for (int j = i + 1; j < 6; ++j)
      EXPECT_GE((coord.robot(i)->assignment.goal - coord.robot(j)->assignment.goal).norm(), sep);
}

TEST(CoordinatorAblation, EmptyPriorMapGivesStraightLinesToFreeGoals) {
  Rng rng(8);
  const StaticMap truth = StaticMap::from_boxes(map::make_maze_world(rng), 0.2);
  const StaticMap empty(0.2);
  Coordinator coord(empty, truth, kWorkspace, CoordinatorParams{}, Rng(1));
  std::vector<comm::TaskAssignment> out;
  ASSERT_EQ(coord.add_robot(0, kRobot, V(0.1, 0.1, 3), 0, out), Status::Ok);
  for (int i = 0; i < 20; ++i) {
    const auto& a = out.back();
    ASSERT_EQ(a.desired_trajectory.num_pieces(), 1u);
    EXPECT_TRUE(free_in(truth, a.goal));
    const TimeNs t = (i + 1) * 30 * kS;
    ASSERT_EQ(coord.handle(comm::TaskDone{0, a.task_id, a.goal, t}, t, out), Status::Ok);
  }
  EXPECT_EQ(coord.stats().expansions, 0u);
}

}  // namespace
}  // namespace mrnav::lh
