// The simulator's measurements of the on-board stacks (see stack_metrics.hpp).
#include "stack_metrics.hpp"

#include <algorithm>

namespace mrnav::sim {

/// Measures the coordinator's planner calls (timing.lh_plan_ms).
class StackMetrics::LhTimer : public lh::PlanObserver {
 public:
  explicit LhTimer(LatencyHistogram& h) : h_(h) {}
  void on_plan_begin(int) override { start_ = Clock::now(); }
  void on_plan_end(int, const lh::LongHorizonResult&) override { h_.add(elapsed_us(start_) / 1000.0); }

 private:
  LatencyHistogram& h_;
  Clock::time_point start_;
};

/// One robot's probe: times its step's stages (whole plans, MH's stages, SH, the control stage),
/// passes its plan inputs on to the recording and, as a plan ends, takes its predictions' top
/// guesses (a plan with a planning time ends on the thread that computed it, so that work leaves
/// the loop's thread too). Written only by the robot's own step or plan.
struct StackMetrics::RobotProbe : robot::StepObserver, mh::PlanObserver {
  explicit RobotProbe(PlanInputRecording& r) : recording(r) {}
  void on_plan_begin(int) override { plan_start = Clock::now(); }
  void on_plan_input(int robot, TimeNs now, const mh::MediumHorizonInput<double, 3>& in) override {
    recording.on_plan_input(robot, now, in);
  }
  void on_plan_end(int) override {
    mh_ms = elapsed_us(plan_start) / 1000.0;
    const auto& predicted = stack->predicted_obstacles();
    guess_all(View<mh::PredictedObstacle<double, 3>>(predicted), guesses);
    guessed = true;
  }
  void on_control_begin(int) override { control_start = Clock::now(); }
  void on_filter_begin(int) override { filter_start = Clock::now(); }
  void on_filter_end(int) override { sh_us.add(elapsed_us(filter_start)); }
  void on_control_end(int) override { control_us = elapsed_us(control_start); }
  void on_stage_begin(mh::Stage) override { stage_start = Clock::now(); }
  void on_stage_end(mh::Stage s, Status) override { stage_ms[static_cast<int>(s)].add(elapsed_us(stage_start) / 1000.0); }

  PlanInputRecording& recording;
  const robot::OnboardStack* stack = nullptr;
  double mh_ms = 0, control_us = 0;  ///< the latest plan's and control stage's
  std::vector<TopGuess> guesses;  ///< of the latest plan's predictions, when guessed
  bool guessed = false;
  LatencyHistogram sh_us;
  LatencyHistogram stage_ms[3];  ///< goal, search, optimize
  Clock::time_point plan_start, control_start, filter_start, stage_start;
};

StackMetrics::StackMetrics(int robots, PlanInputRecording& recording)
    : recording_(recording), lh_timer_(std::make_unique<LhTimer>(lh_ms_)) {
  for (int i = 0; i < robots; ++i) probes_.push_back(std::make_unique<RobotProbe>(recording_));
  scratch_kept_.assign(static_cast<std::size_t>(robots), 0);
}

StackMetrics::~StackMetrics() = default;

void StackMetrics::attach(robot::OnboardStack& stack) {
  RobotProbe& p = *probes_[static_cast<std::size_t>(stack.id())];
  p.stack = &stack;
  stack.set_observer(&p);
  stack.set_plan_observer(&p);
}

lh::PlanObserver& StackMetrics::lh_observer() { return *lh_timer_; }

void StackMetrics::control_done(int i) { control_us_.add(probes_[static_cast<std::size_t>(i)]->control_us); }

void StackMetrics::plan_done(TimeNs now, int i, const robot::TickOutput& out, const DynamicObstacleSet& truth) {
  const auto iu = static_cast<std::size_t>(i);
  RobotProbe& probe = *probes_[iu];
  mh_ms_.add(probe.mh_ms);
  if (out.plan) {
    scratch_released_ += static_cast<std::uint64_t>(out.plan->scratch_released);
    auto& kept = scratch_kept_[iu];
    scratch_kept_sum_ += out.plan->scratch_kept_bytes - kept;
    kept = out.plan->scratch_kept_bytes;
    scratch_kept_max_ = std::max(scratch_kept_max_, scratch_kept_sum_);
  }
  // A plan that did not end through the probe (none ran) is guessed here.
  if (!probe.guessed || probe.guesses.size() != out.predictions.size) guess_all(out.predictions, probe.guesses);
  probe.guessed = false;
  score_estimator(now, out.predictions, probe.guesses, truth);
}

void StackMetrics::guess_all(View<mh::PredictedObstacle<double, 3>> predicted, std::vector<TopGuess>& out) {
  out.clear();
  for (const auto& o : predicted) {
    TopGuess g;
    for (int h = 1; h < o.num_hypotheses; ++h)
      if (o.hypotheses[static_cast<std::size_t>(h)].probability > o.hypotheses[static_cast<std::size_t>(g.top)].probability) g.top = h;
    // The same model rolled forward with the robot held where it is (what the model predicts for
    // a hovering robot; exact for the non-interactive ones).
    if (o.num_hypotheses > 0)
      g.at_horizon = o.hypotheses[static_cast<std::size_t>(g.top)].model.rollout(o.position, kPredictionCheckHorizon_s);
    out.push_back(g);
  }
}

// Estimator accuracy against the simulator's ground truth (the robot never reads it).
void StackMetrics::score_estimator(TimeNs now, View<mh::PredictedObstacle<double, 3>> predicted,
                                   const std::vector<TopGuess>& guesses, const DynamicObstacleSet& truth) {
  for (std::size_t j = 0; j < predicted.size; ++j) {
    const auto& o = predicted[j];
    if (o.num_hypotheses == 0 || o.id >= truth.size()) continue;
    const int top = guesses[j].top;
    const auto& guess = o.hypotheses[static_cast<std::size_t>(top)].model;
    const auto& real = truth.behavior(o.id);
    // A scripted motion has no true hypothesis to name: only its position prediction is scored.
    const bool modelled = truth.has_behavior_model(o.id);
    predictions_ += modelled;
    if (modelled && guess.movement.kind == real.movement.kind && guess.interaction.kind == real.interaction.kind) ++top_correct_;
    pending_.push_back({now + seconds_to_ns(kPredictionCheckHorizon_s), o.id, guesses[j].at_horizon});
    if (modelled && guess.movement.kind == mh::MovementKind::Rotation && real.movement.kind == mh::MovementKind::Rotation) {
      ++rotation_fits_;
      center_error_sum_ += (guess.movement.center - real.movement.center).head<2>().norm();
    }
  }
}

void StackMetrics::score_due(TimeNs now, const DynamicObstacleSet& truth) {
  while (!pending_.empty() && pending_.front().due <= now) {
    const PendingPrediction& e = pending_.front();
    prediction_error_m_.add((e.predicted - truth.positions()[e.id]).norm());
    pending_.pop_front();
  }
}

namespace {

TimingStats timing_of(const LatencyHistogram& h) {
  return TimingStats{h.quantile(0.5), h.quantile(0.99), h.max(), h.mean(), h.count()};
}

double ratio(double num, std::uint64_t den) { return den ? num / static_cast<double>(den) : 0.0; }

}  // namespace

void StackMetrics::fill(RunSummary& s) const {
  LatencyHistogram sh_us, goal_ms, search_ms, opt_ms;
  for (const auto& p : probes_) {
    sh_us.merge(p->sh_us);
    goal_ms.merge(p->stage_ms[0]);
    search_ms.merge(p->stage_ms[1]);
    opt_ms.merge(p->stage_ms[2]);
  }
  s.timing = {timing_of(lh_ms_),      timing_of(sh_us),          timing_of(control_us_),
              timing_of(physics_us_), timing_of(collision_us_),  timing_of(mh_ms_),
              timing_of(goal_ms),     timing_of(search_ms),      timing_of(opt_ms)};
  s.mh.scratch = {scratch_released_, static_cast<double>(scratch_kept_sum_) / (1024.0 * 1024.0),
                  static_cast<double>(scratch_kept_max_) / (1024.0 * 1024.0)};
  EstimationSummary& e = s.mh.estimation;
  e.predictions = predictions_;
  e.top_hypothesis_correct = top_correct_;
  e.top_hypothesis_accuracy = ratio(static_cast<double>(top_correct_), predictions_);
  e.rotation_fits = rotation_fits_;
  e.rotation_center_error_mean_m = ratio(center_error_sum_, rotation_fits_);
  e.prediction_errors = prediction_error_m_.count();
  e.prediction_error_mean_m = prediction_error_m_.mean();
  e.prediction_error_p50_m = prediction_error_m_.quantile(0.5);
  e.prediction_error_p95_m = prediction_error_m_.quantile(0.95);
}

}  // namespace mrnav::sim
