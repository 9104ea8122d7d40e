// Determinism of the whole simulator: the same scenario and seed give the same event-log hash on
// repeated runs in one process, and the hash equals a golden value recorded once, so that
// separate processes and the sanitizer build (Debug, -O1) vs Release (-O3) are compared in CI.
#include <gtest/gtest.h>

#include <algorithm>
#include <string>
#include <vector>

#include "mrnav/sim/config.hpp"
#include "mrnav/sim/scenario.hpp"
#include "mrnav/sim/simulation.hpp"
#include "support/volume.hpp"

namespace mrnav::sim {
namespace {

// A short scene exercising every part of the loop: pillars, rotating boxes, LH over a lossy
// channel, SH, collisions (modules none would collide; lh,sh mostly avoids).
const char* kScenario = R"(
name: golden
seed: 7
duration_s: 4
robots: 4
modules: lh,sh
world:
  kind: forest
  workspace_min: [-6, -6, 0]
  workspace_max: [6, 6, 3]
  forest: {num_pillars: 8}
  dynamic: {count: 12}
channel:
  drop_probability: 0.2
  delay_min_s: 0.0
  delay_max_s: 0.3
sensing:
  position_noise_std_m: 0.01
  velocity_noise_std_mps: 0.01
)";

std::string run_hash(const std::string& text, const std::string& modules = {}, int threads = 1) {
  ScenarioParams sc = load_yaml_string<ScenarioParams>(text, "golden");
  if (!modules.empty()) sc.modules = modules;
  RunOptions options;
  options.threads = threads;
  Simulation sim(sc, options);
  sim.run();
  return sim.log_hash();
}

TEST(Determinism, RepeatedRunsInOneProcessGiveTheSameLog) {
  const std::string a = run_hash(kScenario);
  const std::string b = run_hash(kScenario);
  EXPECT_EQ(a, b);
}

TEST(Determinism, DifferentSeedsGiveDifferentLogs) {
  std::string other = kScenario;
  other.replace(other.find("seed: 7"), 7, "seed: 8");
  EXPECT_NE(run_hash(kScenario), run_hash(other));
}

// The golden hash: recorded from a Release build and checked in every build type (CI runs this
// test in the Release build and in the Debug ASan+UBSan build). If a change alters the simulated
// behaviour on purpose, update the value and say so in the commit message.
TEST(Determinism, GoldenHash) {
  EXPECT_EQ(run_hash(kScenario), "2e8d1607ff53fe24");
}

// The full stack (MH's search and QP solver, DSHTs, estimation), checked in every build type like
// the others: the Release build is -O3, the sanitizer build -O1.
TEST(Determinism, GoldenHashFullStack) {
  EXPECT_EQ(run_hash(kScenario, "lh,mh,sh"), "f9c8625c3c393ee5");
}

// The robots' work in a control tick runs on a pool of threads; the log must not depend on how
// many (1, 2, 4 and more threads than the scene's four robots; the sanitizer build checks 2).
TEST(Determinism, GoldenHashesAtEveryThreadCount) {
  const std::vector<int> counts = test::kSanitized ? std::vector<int>{2} : std::vector<int>{2, 4, 6};
  for (int threads : counts) {
    EXPECT_EQ(run_hash(kScenario, {}, threads), "2e8d1607ff53fe24") << threads << " threads";
    EXPECT_EQ(run_hash(kScenario, "lh,mh,sh", threads), "f9c8625c3c393ee5") << threads << " threads";
  }
}

// Every robot in one MH phase: the four plans of a planning tick run at once on the threads.
TEST(Determinism, OnePhaseGivesTheSameLogAtEveryThreadCount) {
  std::string one_phase = kScenario;
  one_phase += "timing: {mh_phase_slots: 1}\n";
  const std::string at_one = run_hash(one_phase, "lh,mh,sh", 1);
  EXPECT_NE(at_one, "f9c8625c3c393ee5");  // the phases moved, so the plans did
  const std::vector<int> counts = test::kSanitized ? std::vector<int>{2} : std::vector<int>{2, 4};
  for (int threads : counts) EXPECT_EQ(run_hash(one_phase, "lh,mh,sh", threads), at_one) << threads << " threads";
}

// With a planning time the plans of robots that began in different ticks are computed side by
// side, beside the loop: the log must not depend on the thread count either.
TEST(Determinism, PlanningTimeGivesTheSameLogAtEveryThreadCount) {
  std::string with_latency = kScenario;
  with_latency += "timing: {mh_latency_s: 0.02}\n";
  const std::string at_one = run_hash(with_latency, "lh,mh,sh", 1);
  EXPECT_NE(at_one, "f9c8625c3c393ee5");  // the plans take effect later
  const std::vector<int> counts = test::kSanitized ? std::vector<int>{2} : std::vector<int>{2, 4};
  for (int threads : counts) EXPECT_EQ(run_hash(with_latency, "lh,mh,sh", threads), at_one) << threads << " threads";
}

// The summary names the threads that did the robots' work: with a planning time those computing
// the plans in flight (the steps then run on the loop's thread), else the tick's pool; at most
// one per robot either way.
TEST(Determinism, TheSummaryCountsTheThreadsThatDidTheWork) {
  std::string with_latency = kScenario;
  with_latency += "timing: {mh_latency_s: 0.02}\n";
  for (const std::string& text : {std::string(kScenario), with_latency}) {
    ScenarioParams sc = load_yaml_string<ScenarioParams>(text, "golden");
    sc.duration_s = 0.5;
    sc.modules = "lh,mh,sh";
    for (int threads : {1, 2, 6}) {
      RunOptions options;
      options.threads = threads;
      Simulation sim(sc, options);
      sim.run();
      EXPECT_EQ(sim.summary().threads, std::min(threads, sc.robots)) << threads << " threads";
    }
  }
}

// LH on an imperfect prior map (missing, moved and extra pillars): its own golden hash, the same
// at every thread count.
std::string with_imperfect_prior() {
  std::string text = kScenario;
  const std::string world_line = "  dynamic: {count: 12}\n";
  text.insert(text.find(world_line) + world_line.size(),
              "  prior: {missing_share: 0.25, moved_share: 0.25, extra_count: 3}\n");
  return text;
}

TEST(Determinism, ImperfectPriorGivesTheSameLogAtEveryThreadCount) {
  const std::string text = with_imperfect_prior();
  EXPECT_EQ(run_hash(text, "lh,mh,sh"), "2d25d66b021ddbcb");
  const std::vector<int> counts = test::kSanitized ? std::vector<int>{2} : std::vector<int>{2, 4};
  for (int threads : counts) EXPECT_EQ(run_hash(text, "lh,mh,sh", threads), "2d25d66b021ddbcb") << threads << " threads";
}

TEST(Determinism, GoldenHashWithoutSafetyFilter) {
  EXPECT_EQ(run_hash(kScenario, "none"), "6d838e4e3360004b");
}

}  // namespace
}  // namespace mrnav::sim
