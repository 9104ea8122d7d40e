// The peer-benchmark metrics (sim/peer_metrics.hpp) on hand-made trajectories with known answers:
// L∞ episodes, arrival and travel time, path length, stops, ∫‖a‖² and ∫‖j‖²; and in the
// simulator: the start stagger, the early end and the every-step L∞ check.
#include <gtest/gtest.h>

#include <string>

#include "mrnav/core/error.hpp"
#include "mrnav/sim/config.hpp"
#include "mrnav/sim/peer_metrics.hpp"
#include "mrnav/sim/scenario.hpp"
#include "mrnav/sim/simulation.hpp"

namespace mrnav::sim {
namespace {

using V3 = Eigen::Vector3d;

TimeNs at(double s) { return seconds_to_ns(s); }

PeerMetrics two_robots(double start1_s = 0.0) {
  PeerMetricsParams p;
  p.enabled = true;
  return PeerMetrics(p, {V3(5, 0, 1), V3(-5, 0, 1)}, {0.0, start1_s});
}

TEST(PeerMetrics, LinfIsTheLargestAxisGapAndEachEpisodeCountsOnce) {
  PeerMetrics m = two_robots();
  // L∞ 0.3 (Euclidean 0.36): not a violation; then two close instants, apart, close again.
  m.positions(at(0.001), {V3(0, 0, 1), V3(0.2, 0.3, 1)});
  m.positions(at(0.002), {V3(0, 0, 1), V3(0.2, 0.2, 1.1)});
  m.positions(at(0.003), {V3(0, 0, 1), V3(0.24, 0.1, 1)});
  m.positions(at(0.004), {V3(0, 0, 1), V3(0, 0, 1.5)});
  m.positions(at(0.005), {V3(0, 0, 1), V3(-0.1, 0.21, 1)});
  const PeerSummary s = m.summary(false);
  EXPECT_EQ(s.linf_violations, 2);
  EXPECT_DOUBLE_EQ(s.min_linf_m, 0.2);
}

TEST(PeerMetrics, TravelTimeRunsFromTheFirstStartToTheFirstInstantAllAreAtTheirGoals) {
  PeerMetrics m = two_robots(1.5);
  m.positions(at(3.0), {V3(5, 0.1, 1), V3(0, 0, 1)});      // only robot 0 there
  EXPECT_FALSE(m.all_arrived());
  m.positions(at(4.0), {V3(5, 0.1, 1), V3(-5, 0, 1.14)});  // both within 0.15 m
  EXPECT_TRUE(m.all_arrived());
  m.positions(at(5.0), {V3(5, 0.5, 1), V3(-5, 0, 1)});     // robot 0 drifts off afterwards
  const PeerSummary s = m.summary(true);
  EXPECT_TRUE(s.all_arrived);
  EXPECT_TRUE(s.stopped_early);
  EXPECT_DOUBLE_EQ(s.travel_time_s, 4.0);
  EXPECT_EQ(s.robots_arrived, 1);  // at the end
}

TEST(PeerMetrics, NeverAllArrivedGivesNoTravelTime) {
  PeerMetrics m = two_robots();
  m.positions(at(1.0), {V3(5, 0, 1), V3(-4.8, 0, 1)});
  const PeerSummary s = m.summary(false);
  EXPECT_FALSE(s.all_arrived);
  EXPECT_EQ(s.travel_time_s, 0.0);
  EXPECT_EQ(s.robots_arrived, 1);
}

// Robot 0 at 1 m/s for 2 s, stopped 1 s, 1 m/s for 1 s, stopped to the end; robot 1 hovers.
// Samples every 10 ms; stops: two, the last lasting to the end and so excluded.
TEST(PeerMetrics, PathLengthAndStopsTheFinalOneExcluded) {
  PeerMetrics m = two_robots(10.0);  // robot 1 starts after the end: no samples count
  double x = 0;
  for (int k = 0; k <= 500; ++k) {
    const double t = 0.01 * k;
    const bool moving = (t > 0 && t <= 2.0) || (t > 3.0 && t <= 4.0);
    const double vx = moving ? 1.0 : 0.0;
    if (k > 0) x += vx * 0.01;
    m.sample(at(t), 0, V3(x, 0, 1), V3(vx, 0, 0));
    m.sample(at(t), 1, V3(0, static_cast<double>(k), 1), V3(0, 1, 0));
  }
  const PeerSummary s = m.summary(false);
  EXPECT_NEAR(s.distance_mean_m, 3.0 / 2, 1e-9);  // robot 1's motion before its start is ignored
  EXPECT_NEAR(s.stops_mean, 1.0 / 2, 1e-12);
}

// v = 0 for 0.1 s, then v = 2 m/s² · t for 1 s: ∫‖a‖² = 4 · 1 s; the one jump of a (0 to 2 in
// 10 ms) gives j = 200 m/s³ for one sample, ∫‖j‖² = 200² · 0.01 = 400.
TEST(PeerMetrics, AccelerationAndJerkIntegralsFromVelocityDifferences) {
  PeerMetricsParams p;
  p.enabled = true;
  PeerMetrics m(p, {V3(0, 0, 1)}, {0.0});
  for (int k = 0; k <= 110; ++k) {
    const double v = k <= 10 ? 0.0 : 2.0 * (k - 10) * 0.01;
    m.sample(at(0.01 * k), 0, V3(0, 0, 1), V3(0, 0, v));
  }
  const PeerSummary s = m.summary(false);
  EXPECT_NEAR(s.accel_sq_mean, 4.0, 1e-9);
  EXPECT_NEAR(s.jerk_sq_mean, 400.0, 1e-6);
  EXPECT_NEAR(s.distance_mean_m, 0.0, 1e-12);  // vertical motion is not path length
}

// ---- in the simulator ----------------------------------------------------------------------------

const char* kEmptyCircleWorld = R"(
world:
  kind: forest
  workspace_min: [-10, -10, 0]
  workspace_max: [10, 10, 4]
  forest: {num_pillars: 0}
  dynamic: {count: 0}
recorder: {messages: false}
)";

TEST(PeerMetricsSim, AStaggeredRobotHoversAtItsStartUntilItsStartTime) {
  const std::string yaml = std::string(kEmptyCircleWorld) + R"(
duration_s: 5
robots: 2
modules: lh,mh,sh
script:
  - {start: [-3, 2, 1], goals: [[3, 2, 1]]}
  - {start: [-3, -2, 1], goals: [[3, -2, 1]], start_s: 2.5}
)";
  Simulation sim(load_yaml_string<ScenarioParams>(yaml, "stagger"));
  sim.run_until(at(2.4));
  EXPECT_GT((sim.robot_state(0).p - V3(-3, 2, 1)).norm(), 0.3);
  EXPECT_LT((sim.robot_state(1).p - V3(-3, -2, 1)).norm(), 0.01);
  EXPECT_FALSE(sim.task_book().has_task(1));
  sim.run_until(at(2.6));
  EXPECT_TRUE(sim.task_book().has_task(1));
  sim.run_until(at(5.0));
  EXPECT_GT((sim.robot_state(1).p - V3(-3, -2, 1)).norm(), 0.3);
}

std::string one_robot_to_goal(bool stop) {
  return std::string(kEmptyCircleWorld) + R"(
duration_s: 30
robots: 1
modules: lh,mh,sh
tasks: {goal_tolerance_m: 0.15}
benchmark: {enabled: true, stop_when_arrived: )" + (stop ? "true" : "false") + R"(}
script:
  - {start: [0, 0, 1], goals: [[2, 0, 1]]}
)";
}

TEST(PeerMetricsSim, StopWhenArrivedEndsTheRunAtTheArrival) {
  Simulation stopping(load_yaml_string<ScenarioParams>(one_robot_to_goal(true), "early"));
  stopping.run();
  const RunSummary s = stopping.summary();
  EXPECT_TRUE(stopping.finished());
  EXPECT_TRUE(s.benchmark.stopped_early);
  ASSERT_TRUE(s.benchmark.all_arrived);
  EXPECT_LT(s.sim_time_s, 30.0);
  EXPECT_DOUBLE_EQ(s.sim_time_s, s.benchmark.travel_time_s);
  // The full-length run arrives at the same instant and goes on to the end.
  Simulation full(load_yaml_string<ScenarioParams>(one_robot_to_goal(false), "full"));
  full.run();
  EXPECT_DOUBLE_EQ(full.summary().sim_time_s, 30.0);
  EXPECT_FALSE(full.summary().benchmark.stopped_early);
  EXPECT_DOUBLE_EQ(full.summary().benchmark.travel_time_s, s.benchmark.travel_time_s);
}

TEST(PeerMetricsSim, LinfCheckRunsInsideTheSimulator) {
  // Two hovering robots 0.8 m apart in x, 0.1 m in z.
  auto run = [](double threshold) {
    const std::string yaml = std::string(kEmptyCircleWorld) + R"(
duration_s: 1
robots: 2
modules: sh
benchmark: {enabled: true, separation_linf_m: )" + std::to_string(threshold) + R"(}
script:
  - {start: [0, 0, 1], goals: [[0, 0, 1]]}
  - {start: [0.8, 0, 1.1], goals: [[0.8, 0, 1.1]]}
)";
    Simulation sim(load_yaml_string<ScenarioParams>(yaml, "linf"));
    sim.run();
    return sim.summary().benchmark;
  };
  const PeerSummary close = run(1.0), apart = run(0.5);
  EXPECT_EQ(close.linf_violations, 1);
  EXPECT_NEAR(close.min_linf_m, 0.8, 0.01);
  EXPECT_EQ(apart.linf_violations, 0);
  EXPECT_TRUE(close.all_arrived);
}

TEST(PeerMetricsSim, OffByDefaultAndRefusedWithoutAScript) {
  Simulation sim(load_yaml_string<ScenarioParams>(std::string(kEmptyCircleWorld) + "duration_s: 0.1\nrobots: 1\n", "off"));
  sim.run();
  EXPECT_FALSE(sim.summary().benchmark.enabled);
  const std::string bad = std::string(kEmptyCircleWorld) + "robots: 1\nbenchmark: {enabled: true}\n";
  try {
    load_yaml_string<ScenarioParams>(bad, "bad").validate();
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("benchmark.enabled"), std::string::npos) << e.what();
  }
  const std::string negative = std::string(kEmptyCircleWorld) + "robots: 1\nscript:\n  - {start: [0, 0, 1], goals: [[1, 0, 1]], start_s: -1}\n";
  EXPECT_THROW(load_yaml_string<ScenarioParams>(negative, "negative"), ConfigError);
}

}  // namespace
}  // namespace mrnav::sim
