// The simulator's measurements of the on-board stacks, beside the run metrics (run_metrics.hpp):
// the modules' wall times (timing.*), the MH planners' scratch memory (mh.scratch) and the
// behaviour estimator scored against the ground truth (mh.estimation). None of it reaches the
// event log or a decision: the wall clock is read here only.
#pragma once

#include <chrono>
#include <cstdint>
#include <deque>
#include <memory>
#include <vector>

#include "mrnav/lh/coordinator.hpp"
#include "mrnav/mh/planner.hpp"
#include "mrnav/robot/onboard_stack.hpp"
#include "mrnav/sim/metrics.hpp"
#include "mrnav/sim/summary.hpp"
#include "mrnav/sim/world.hpp"
#include "recording.hpp"

namespace mrnav::sim {

using Clock = std::chrono::steady_clock;

inline double elapsed_us(Clock::time_point since) {
  return std::chrono::duration<double, std::micro>(Clock::now() - since).count();
}

class StackMetrics {
 public:
  /// Plan inputs go on to `recording` (which must outlive this object) as the plans start.
  StackMetrics(int robots, PlanInputRecording& recording);
  StackMetrics(const StackMetrics&) = delete;
  StackMetrics& operator=(const StackMetrics&) = delete;
  ~StackMetrics();

  /// Hooks robot `stack.id()`'s stages to its probe.
  void attach(robot::OnboardStack& stack);
  /// Times the coordinator's planner calls.
  lh::PlanObserver& lh_observer();

  /// Robot i's step ended: its control stage's time.
  void control_done(int i);
  /// Robot i planned at `now`: the plan's time and scratch, and its predictions of the moving
  /// obstacles, to be scored against `truth` kPredictionCheckHorizon_s later.
  void plan_done(TimeNs now, int i, const robot::TickOutput& out, const DynamicObstacleSet& truth);
  /// Scores the predictions due by `now` against where the obstacles are.
  void score_due(TimeNs now, const DynamicObstacleSet& truth);
  void add_physics_us(double us) { physics_us_.add(us); }
  void add_collision_us(double us) { collision_us_.add(us); }

  /// timing, mh.scratch and mh.estimation of `s`.
  void fill(RunSummary& s) const;

 private:
  class LhTimer;
  struct RobotProbe;
  struct PendingPrediction {
    TimeNs due;
    std::uint32_t id;
    Eigen::Vector3d predicted;
  };
  /// A prediction's top hypothesis and where that model puts the obstacle
  /// kPredictionCheckHorizon_s ahead: the expensive part of scoring, which the probe computes
  /// at the end of the plan, on the thread that ran it.
  struct TopGuess {
    int top = 0;
    Eigen::Vector3d at_horizon = Eigen::Vector3d::Zero();
  };
  static void guess_all(View<mh::PredictedObstacle<double, 3>> predicted, std::vector<TopGuess>& out);
  void score_estimator(TimeNs now, View<mh::PredictedObstacle<double, 3>> predicted,
                       const std::vector<TopGuess>& guesses, const DynamicObstacleSet& truth);

  PlanInputRecording& recording_;
  LatencyHistogram lh_ms_, control_us_, physics_us_, collision_us_, mh_ms_;
  std::unique_ptr<LhTimer> lh_timer_;
  std::vector<std::unique_ptr<RobotProbe>> probes_;  ///< per robot; never moved (the stacks point to them)
  // MH scratch
  std::uint64_t scratch_released_ = 0;
  std::vector<std::size_t> scratch_kept_;  ///< per robot, after its latest plan [bytes]
  std::size_t scratch_kept_sum_ = 0, scratch_kept_max_ = 0;
  // estimator scoring
  std::uint64_t predictions_ = 0, top_correct_ = 0, rotation_fits_ = 0;
  double center_error_sum_ = 0;
  /// Each plan's top-hypothesis prediction of each obstacle kPredictionCheckHorizon_s ahead,
  /// scored against where the obstacle really is then (due times are non-decreasing: a FIFO).
  std::deque<PendingPrediction> pending_;
  LatencyHistogram prediction_error_m_;
};

}  // namespace mrnav::sim
