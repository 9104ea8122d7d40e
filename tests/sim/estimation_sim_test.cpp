// The estimator's prediction check in the run summary (summary.json estimation.prediction_*): each
// plan's most probable hypothesis of every obstacle it predicts is rolled forward
// kPredictionCheckHorizon_s and compared with where the simulator's obstacle really is then.
// forest_400's obstacles rotate about the origin at 0.25-0.35 m/s, so over 2 s they move 0.5-0.7 m
// along a curve: a check that scored the observed position instead of a rollout, or a rollout
// of the wrong model, would be off by tens of centimetres.
#include <gtest/gtest.h>

#include <string>

#include "mrnav/sim/scenario.hpp"
#include "mrnav/sim/simulation.hpp"
#include "support/volume.hpp"

namespace mrnav::sim {
namespace {

TEST(EstimationSimulation, TopHypothesisPredictsForest400ObstaclesTwoSecondsAhead) {
  ScenarioParams sc = load_scenario(std::string(MRNAV_SOURCE_DIR) + "/scenarios/forest_400.yaml");
  sc.modules = "lh,mh,sh";
  sc.seed = 2;
  sc.duration_s = static_cast<double>(test::volume(10, 4));
  Simulation sim(sc);
  sim.run();
  const RunSummary s = sim.summary();
  ASSERT_GT(s.mh.estimation.predictions, 100u);
  // Predictions made less than the horizon before the end are never scored (in the short
  // sanitizer run that is about half of them).
  EXPECT_GT(s.mh.estimation.prediction_errors, 100u);
  EXPECT_LE(s.mh.estimation.prediction_errors, s.mh.estimation.predictions);
  EXPECT_GT(s.mh.estimation.prediction_error_mean_m, 0.0);  // sensing noise: never exact
  EXPECT_LT(s.mh.estimation.prediction_error_mean_m, 0.05);
  EXPECT_LT(s.mh.estimation.prediction_error_p95_m, 0.15);
  EXPECT_LE(s.mh.estimation.prediction_error_p50_m, s.mh.estimation.prediction_error_p95_m);
}

}  // namespace
}  // namespace mrnav::sim
