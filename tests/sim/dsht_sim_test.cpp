// DSHTs in the simulator (issue 8): robots that only run MH, with ideal tracking, swap through a
// crowded centre over a channel that drops half the plan broadcasts and delays the rest by up to
// 1 s. The DSHT protocol must keep every pair apart (zero teammate contacts) and the robots must
// still get through. Also: the plan broadcasts really go over the faulty channel, and the full
// stack runs with DSHTs on.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "mrnav/sim/config.hpp"
#include "mrnav/sim/scenario.hpp"
#include "mrnav/sim/simulation.hpp"
#include "support/volume.hpp"

namespace mrnav::sim {
namespace {

std::string swap_scene(int robots, double radius, std::uint64_t seed) {
  std::string y = R"(
name: swap
duration_s: 25
vehicle: hummingbird
modules: mh
timing: {ideal_tracking: true}
world:
  kind: forest
  workspace_min: [-8, -8, 0]
  workspace_max: [8, 8, 3]
  forest: {num_pillars: 0}
  dynamic: {count: 0}
channel: {drop_probability: 0.5, delay_distribution: uniform, delay_min_s: 0.0, delay_max_s: 1.0}
)";
  y += "seed: " + std::to_string(seed) + "\nrobots: " + std::to_string(robots) + "\nscript:\n";
  for (int k = 0; k < robots; ++k) {
    const double a = 2.0 * M_PI * k / robots;
    const double x = radius * std::cos(a), yy = radius * std::sin(a);
    y += "  - {start: [" + std::to_string(x) + ", " + std::to_string(yy) + ", 1.5], goals: [[" + std::to_string(-x) +
         ", " + std::to_string(-yy) + ", 1.5]]}\n";
  }
  return y;
}

TEST(DshtSimulation, IdealTrackingSwapOverAFaultyChannelNeverTouches) {
  int arrived = 0, total = 0;
  const std::uint64_t seeds = test::volume(3, 1);
  for (std::uint64_t seed = 1; seed <= seeds; ++seed) {
    Simulation sim(load_yaml_string<ScenarioParams>(swap_scene(4, 4.0, seed), "swap"));
    sim.run();
    const RunSummary s = sim.summary();
    EXPECT_EQ(s.collisions.teammate, 0) << "seed " << seed;
    EXPECT_EQ(s.collisions.static_boxes + s.collisions.dynamic, 0) << "seed " << seed;
    EXPECT_GT(s.min_clearance_m, 0.0) << "seed " << seed;
    EXPECT_GT(s.mh.dsht.timed_planes, 0u);
    EXPECT_GT(s.mh.messages.dropped, s.mh.messages.sent / 4);  // the channel really is faulty
    EXPECT_GT(s.mh.messages.reordered, 0u);
    EXPECT_EQ(s.mh.counters.dsht_rejected, 0u);  // the optimiser never hands the agent a violating plan
    arrived += s.tasks.tasks_completed;
    total += s.tasks.robots;
  }
  EXPECT_GE(arrived, total - 1) << arrived << " of " << total << " robots arrived";
}

// All pairs near (the 16 m world keeps every two plans closer than far_gap_m): the one-plane
// form never applies, so the run is the same as with it off, bit for bit.
TEST(DshtSimulation, NearPairsRunAsWithoutOnePlaneDshts) {
  const std::string y = swap_scene(4, 4.0, 1);
  Simulation bounded(load_yaml_string<ScenarioParams>(y, "swap"));
  Simulation unbounded(load_yaml_string<ScenarioParams>(y + "robot: {dsht: {far_gap_m: 0}}\n", "swap"));
  const TimeNs until = static_cast<TimeNs>(test::volume(25, 8)) * kNsPerSecond;
  bounded.run_until(until);
  unbounded.run_until(until);
  EXPECT_EQ(bounded.log_hash(), unbounded.log_hash());
}

// Six robots swap across a 40 m circle: pairs start far apart (one-plane DSHTs) and close in
// at the centre (per-window DSHTs), over the faulty channel. No contact, they get through, and
// the far pairs' planes change no plan. With the schedule-lag cap (the default) no far pair's
// plane reaches this scene's optimiser at all (the two plane counts are equal), so the cap is
// off here, for the one-plane form to have planes to save.
TEST(DshtSimulation, FarPairsThatCloseInNeverTouch) {
  std::string y = swap_scene(6, 20.0, 1);
  const std::string world = "workspace_min: [-8, -8, 0]\n  workspace_max: [8, 8, 3]";
  y.replace(y.find(world), world.size(), "workspace_min: [-23, -23, 0]\n  workspace_max: [23, 23, 3]");
  y.replace(y.find("duration_s: 25"), 14, "duration_s: 60");
  Simulation sim(load_yaml_string<ScenarioParams>(y + "robot: {max_schedule_lag_s: 0}\n", "swap"));
  sim.run();
  const RunSummary s = sim.summary();
  EXPECT_EQ(s.collisions.teammate, 0);
  EXPECT_GT(s.min_clearance_m, 0.0);
  EXPECT_EQ(s.mh.counters.dsht_rejected, 0u);
  EXPECT_GE(s.tasks.tasks_completed, s.tasks.robots - 1);
  // The one-plane form was used (far pairs hand the optimiser one TimedPlane per DSHT instead of
  // one per window), and its planes stayed out of every plan: the run is the same as without.
  Simulation unbounded(
      load_yaml_string<ScenarioParams>(y + "robot: {max_schedule_lag_s: 0, dsht: {far_gap_m: 0}}\n", "swap"));
  unbounded.run();
  EXPECT_LT(s.mh.dsht.timed_planes, unbounded.summary().mh.dsht.timed_planes);
  EXPECT_EQ(sim.log_hash(), unbounded.log_hash());
}

TEST(DshtSimulation, TeammateBoxesModeSendsNoPlanBroadcasts) {
  std::string y = swap_scene(2, 3.0, 1);
  y += "robot: {teammates: boxes}\n";
  Simulation sim(load_yaml_string<ScenarioParams>(y, "swap"));
  sim.run_until(2 * kNsPerSecond);
  const RunSummary s = sim.summary();
  EXPECT_EQ(s.mh.messages.sent, 0u);
  EXPECT_EQ(s.mh.dsht.timed_planes, 0u);
  EXPECT_GT(s.mh.counters.plans, 0u);
}

}  // namespace
}  // namespace mrnav::sim
