// Recording MH plan inputs in the simulator (RunOptions::mh_record_path, `mrnav run --mh-record`):
// a few seconds of forest_400 with the full stack (moving obstacles, DSHTs), every plan recorded.
// Recording does not change the run (same event log hash, same summary counters), and replaying
// every record through a planner with the recorded parameters reproduces the simulator's plans:
// the same failures per stage and the same per-plan statistics, summed over the run.
#include <gtest/gtest.h>

#include <cstdio>
#include <string>

#include "mrnav/mh/recording.hpp"
#include "mrnav/sim/scenario.hpp"
#include "mrnav/sim/simulation.hpp"
#include "support/volume.hpp"

namespace mrnav::sim {
namespace {

TEST(MhRecordingSimulation, Forest400RecordsReplayAsPlanned) {
  ScenarioParams sc = load_scenario(std::string(MRNAV_SOURCE_DIR) + "/scenarios/forest_400.yaml");
  sc.modules = "lh,mh,sh";
  sc.seed = 1;
  sc.duration_s = static_cast<double>(test::volume(8, 3));
  const std::string path = std::string(MRNAV_BINARY_DIR) + "/mh_recording_sim_test.txt";

  Simulation plain(sc);
  plain.run();
  const RunSummary a = plain.summary();

  RunOptions opt;
  opt.mh_record_path = path;
  opt.mh_record_every = 1;
  Simulation recorded(sc, opt);
  recorded.run();
  const RunSummary b = recorded.summary();

  EXPECT_EQ(a.log_hash, b.log_hash);
  EXPECT_EQ(a.mh.counters.plans, b.mh.counters.plans);
  EXPECT_EQ(a.mh.counters.failures, b.mh.counters.failures);
  EXPECT_EQ(a.mh.counters.reference_resets, b.mh.counters.reference_resets);
  EXPECT_EQ(a.mh.dsht.timed_planes, b.mh.dsht.timed_planes);
  EXPECT_EQ(b.mh.recorded, b.mh.counters.plans);

  const auto records = mh::read_plan_inputs(path);
  ASSERT_EQ(records.size(), b.mh.counters.plans);
  std::uint64_t failures_by_stage[3] = {0, 0, 0}, considered = 0, hypotheses = 0, with_obstacles = 0, with_dshts = 0,
                ok = 0, soft = 0, partial = 0;
  std::unique_ptr<mh::MediumHorizonPlanner<double, 3>> planner;
  mh::MediumHorizonOutput<double, 3> out;
  for (const auto& r : records) {
    ASSERT_EQ(r.version, 3);
    ASSERT_TRUE(r.params.has_value());
    if (!planner) planner = std::make_unique<mh::MediumHorizonPlanner<double, 3>>(*r.params);
    const Status st = planner->plan(r.input(), out);
    if (st != Status::Ok) ++failures_by_stage[static_cast<int>(out.failed_stage)];
    else {
      ++ok;
      soft += out.optimization.soft_used;
      partial += out.search.partial;
    }
    considered += static_cast<std::uint64_t>(out.dynamic.obstacles_considered);
    hypotheses += static_cast<std::uint64_t>(out.dynamic.hypotheses_considered);
    with_obstacles += !r.dynamic_obstacles.empty();
    with_dshts += !r.dshts.empty();
  }
  // The records carry what the planner read.
  EXPECT_GT(with_obstacles, records.size() / 2);
  EXPECT_GT(with_dshts, records.size() / 2);
  EXPECT_GT(hypotheses, 0u);
  // Replays are the simulator's plans.
  EXPECT_EQ(failures_by_stage[0], b.mh.counters.failures_goal);
  EXPECT_EQ(failures_by_stage[1], b.mh.counters.failures_search);
  EXPECT_EQ(failures_by_stage[2], b.mh.counters.failures_optimize);
  EXPECT_EQ(considered, b.mh.counters.dynamic_considered);
  EXPECT_EQ(hypotheses, b.mh.counters.hypotheses_considered);
  if (b.mh.counters.dsht_rejected == 0) {  // (then every Ok plan was accepted and counted)
    EXPECT_EQ(soft, b.mh.counters.soft_used);
    EXPECT_EQ(partial, b.mh.counters.partial);
  }
  std::remove(path.c_str());
}

}  // namespace
}  // namespace mrnav::sim
