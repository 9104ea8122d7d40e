// The on-board stack's wiring and its side of the LH protocol: ablation switches, which
// assignments it takes, re-timing, arrival and the SH pass-through.
#include <gtest/gtest.h>

#include "mrnav/robot/modules.hpp"
#include "mrnav/robot/onboard_stack.hpp"

namespace mrnav::robot {
namespace {

using V = Eigen::Vector3d;

TEST(Modules, ParsesPrintsAndRejects) {
  EXPECT_EQ(Modules::parse("lh,mh,sh").to_string(), "lh,mh,sh");
  EXPECT_EQ(Modules::parse("sh+LH").to_string(), "lh,sh");
  EXPECT_EQ(Modules::parse("none").to_string(), "none");
  EXPECT_EQ(Modules::parse("mh,sh").label(), "MH+SH");
  const Modules m = Modules::parse("lh");
  EXPECT_TRUE(m.lh);
  EXPECT_FALSE(m.mh);
  EXPECT_FALSE(m.sh);
  EXPECT_THROW(Modules::parse("lh,xh"), std::invalid_argument);
  EXPECT_THROW(Modules::parse(""), std::invalid_argument);
  EXPECT_THROW(Modules::parse("lh,"), std::invalid_argument);
}

comm::TaskAssignment assignment(comm::TaskId task, comm::PlanId plan, const V& from, const V& to) {
  comm::TaskAssignment a;
  a.robot = 0;
  a.task_id = task;
  a.plan_id = plan;
  a.goal = to;
  a.desired_trajectory = PiecewiseCurve<double, 3>::piecewise_linear_at_speed({from, to}, 1.0);
  return a;
}

model::QuadState at(const V& p) {
  model::QuadState s;
  s.p = p;
  return s;
}

TEST(OnboardStack, TakesOnlyNewerPlansAndRetimesThem) {
  OnboardStack stack(0, model::hummingbird(), OnboardParams{}, Modules::parse("lh"), 0.005);
  stack.hold(V(0, 0, 1), 0);
  EXPECT_TRUE(stack.accept(assignment(1, 2, V(0, 0, 1), V(4, 0, 1)), 3 * kNsPerSecond));
  EXPECT_EQ(stack.desired().start_ns, 3 * kNsPerSecond);  // starts when it arrived
  EXPECT_FALSE(stack.accept(assignment(1, 2, V(0, 0, 1), V(9, 9, 1)), 4 * kNsPerSecond));  // duplicate
  EXPECT_FALSE(stack.accept(assignment(1, 1, V(0, 0, 1), V(9, 9, 1)), 4 * kNsPerSecond));  // older
  EXPECT_EQ(stack.goal(), V(4, 0, 1));
  EXPECT_TRUE(stack.accept(assignment(1, 3, V(1, 0, 1), V(4, 0, 1)), 5 * kNsPerSecond));  // re-plan
  EXPECT_EQ(stack.plan_id(), 3u);
  // MH off: the reference is the desired trajectory.
  EXPECT_EQ(stack.reference().start_ns, stack.desired().start_ns);
}

/// One step at `now` with the robot at `p` in a 20 m x 20 m x 4 m workspace, sensing nothing.
const TickOutput& step_at(OnboardStack& stack, TimeNs now, const V& p) {
  TickInput in;
  in.now = now;
  in.state = at(p);
  in.workspace = AlignedBox<double, 3>(V(-10, -10, 0), V(10, 10, 4));
  return stack.step(in);
}

TEST(OnboardStack, ReportsArrivalOncePerTaskAndResendsItUntilANewTask) {
  OnboardParams params;
  params.task_done_resend_s = 1.0;
  OnboardStack stack(0, model::hummingbird(), params, Modules::parse("lh"), 0.005);
  stack.set_goal_tolerance(0.3);
  stack.hold(V(0, 0, 1), 0);
  EXPECT_FALSE(step_at(stack, 0, V(0, 0, 1)).arrived);  // no task yet
  ASSERT_TRUE(stack.accept(assignment(1, 1, V(0, 0, 1), V(2, 0, 1)), 0));
  EXPECT_FALSE(step_at(stack, 5'000'000, V(1, 0, 1)).task_done);
  const TickOutput& reached = step_at(stack, 10'000'000, V(1.9, 0, 1));
  EXPECT_TRUE(reached.arrived);
  ASSERT_TRUE(reached.task_done);
  EXPECT_EQ(reached.task_done->task_id, 1u);
  EXPECT_EQ(reached.task_done->position, V(1.9, 0, 1));
  EXPECT_FALSE(step_at(stack, 15'000'000, V(2, 0, 1)).task_done);  // once ...
  const TickOutput& resent = step_at(stack, 1'010'000'000, V(2, 0, 1));
  EXPECT_FALSE(resent.arrived);
  EXPECT_TRUE(resent.task_done);  // ... then again after task_done_resend_s
  ASSERT_TRUE(stack.accept(assignment(2, 2, V(2, 0, 1), V(2, 3, 1)), 1'100'000'000));
  EXPECT_FALSE(stack.reached());
  EXPECT_FALSE(step_at(stack, 2'100'000'000, V(2, 0, 1)).task_done);  // the new task stops the re-sends
  EXPECT_TRUE(step_at(stack, 2'105'000'000, V(2, 3, 1)).arrived);
}

TEST(OnboardStack, ReportsItsStateOnItsOwnPeriod) {
  OnboardParams params;
  params.state_report_period_s = 0.5;
  OnboardStack stack(3, model::hummingbird(), params, Modules::parse("lh"), 0.005);
  stack.set_first_state_report(100'000'000);
  stack.hold(V(0, 0, 1), 0);
  EXPECT_FALSE(step_at(stack, 95'000'000, V(0, 0, 1)).state_report);
  const TickOutput& first = step_at(stack, 100'000'000, V(1, 0, 1));
  ASSERT_TRUE(first.state_report);
  EXPECT_EQ(first.state_report->robot, 3);
  EXPECT_EQ(first.state_report->position, V(1, 0, 1));
  EXPECT_FALSE(step_at(stack, 595'000'000, V(0, 0, 1)).state_report);
  EXPECT_TRUE(step_at(stack, 600'000'000, V(0, 0, 1)).state_report);
}

TEST(OnboardStack, ShOffPassesTheDesiredAccelerationThrough) {
  OnboardStack stack(0, model::hummingbird(), OnboardParams{}, Modules::parse("lh"), 0.005);
  ASSERT_TRUE(stack.accept(assignment(1, 1, V(0, 0, 1), V(4, 0, 1)), 0));
  Perception p;
  p.static_boxes.push_back(AlignedBox<double, 3>(V(0.3, -1, 0), V(0.6, 1, 3)));  // would matter to SH
  const ControlTick& t = stack.control(kNsPerSecond, at(V(0, 0, 1)), p);
  EXPECT_EQ(t.safe_acceleration, t.desired_acceleration);
  EXPECT_EQ(t.sh_outcome, sh::Outcome::Unchanged);
}

TEST(OnboardStack, ShOnKeepsTheRobotFromAWallAhead) {
  OnboardStack stack(0, model::hummingbird(), OnboardParams{}, Modules::parse("lh,sh"), 0.005);
  ASSERT_TRUE(stack.accept(assignment(1, 1, V(0, 0, 1), V(4, 0, 1)), 0));
  Perception p;
  p.static_boxes.push_back(AlignedBox<double, 3>(V(0.6, -1, 0), V(0.9, 1, 3)));
  model::QuadState s = at(V(0, 0, 1));
  s.v = V(2.0, 0, 0);  // flying at the wall
  const ControlTick& t = stack.control(2 * kNsPerSecond, s, p);
  EXPECT_NE(t.sh_outcome, sh::Outcome::Unchanged);
  EXPECT_LT(t.safe_acceleration.x(), 0.0);  // braking
  EXPECT_GT(t.desired_acceleration.x(), 0.0);  // the reference pulls towards the wall
}

TEST(OnboardStack, FilterParametersComeFromTheVehicleAndTheControlPeriod) {
  model::VehicleParams v = model::hummingbird();
  v.max_accel_mps2 = 2.5;
  v.max_speed_mps = 2.0;
  v.gains.k_rate = Eigen::Vector3d(0.14, 0.14, 0.025);
  v.time_constant_down_s = 0.03;
  OnboardStack stack(0, v, OnboardParams{}, Modules::parse("lh,sh"), 0.01);
  EXPECT_EQ(stack.sh_params().max_accel_mps2, 2.5);
  EXPECT_EQ(stack.sh_params().max_speed_mps, 2.0);
  EXPECT_EQ(stack.sh_params().control_period_s, 0.01);
  EXPECT_EQ(stack.sh_params().horizontal_response_s, model::horizontal_response_s(v));
  EXPECT_EQ(stack.sh_params().horizontal_response2_s2, model::tilt_response_s2(v));
  EXPECT_EQ(stack.sh_params().vertical_response_s, 0.03);
}

// ---- medium horizon ----

MhPerception open_space(const std::vector<AlignedBox<double, 3>>& boxes) {
  MhPerception p;
  p.static_boxes = View<AlignedBox<double, 3>>(boxes);
  p.workspace = AlignedBox<double, 3>(V(-10, -10, 0), V(10, 10, 4));
  return p;
}

TEST(OnboardStackMh, PlansOnItsOwnClockAndAtOnceOnANewAssignment) {
  OnboardParams params;
  params.mh.replan_period_s = 0.2;
  OnboardStack stack(0, model::hummingbird(), params, Modules::parse("lh,mh,sh"), 0.005);
  stack.set_replan_phase(50'000'000);  // 0.05 s
  stack.hold(V(0, 0, 1), 0);
  EXPECT_FALSE(stack.replan_due(40'000'000));  // before its phase
  ASSERT_TRUE(stack.accept(assignment(1, 1, V(0, 0, 1), V(4, 0, 1)), 10'000'000));
  EXPECT_TRUE(stack.replan_due(10'000'000));  // the new assignment: at once
  const std::vector<AlignedBox<double, 3>> none;
  ASSERT_EQ(stack.replan(10'000'000, at(V(0, 0, 1)), open_space(none)), Status::Ok);
  EXPECT_EQ(stack.reference().start_ns, 10'000'000);
  EXPECT_FALSE(stack.replan_due(40'000'000));
  EXPECT_TRUE(stack.replan_due(50'000'000));  // back on the phase grid 0.05 + k 0.2
  ASSERT_EQ(stack.replan(50'000'000, at(V(0, 0, 1)), open_space(none)), Status::Ok);
  EXPECT_FALSE(stack.replan_due(249'999'999));
  EXPECT_TRUE(stack.replan_due(250'000'000));
  EXPECT_EQ(stack.mh_counters().plans, 2u);
  EXPECT_EQ(stack.mh_counters().failures, 0u);
  // The reference is the plan, not the desired trajectory: it starts at the sensed state and
  // heads for the goal.
  const auto& ref = stack.reference();
  EXPECT_LT((ref.curve.eval(0.0, 0) - V(0, 0, 1)).norm(), 1e-9);
  EXPECT_GT(ref.curve.eval(1.0, 0).x(), 0.1);
}

// Before its first assignment a robot keeps station through MH (hold): it plans on its phase
// grid, towards the hold point, and dodges what comes at it; with MH off it only hovers.
TEST(OnboardStackMh, KeepsStationThroughMhUntilTheFirstAssignment) {
  OnboardParams params;
  params.teammates = TeammateMode::Boxes;
  OnboardStack stack(0, model::hummingbird(), params, Modules::parse("lh,mh,sh"), 0.005);
  stack.set_replan_phase(50'000'000);
  stack.hold(V(0, 0, 1), 0);
  EXPECT_EQ(stack.task_id(), 0u);
  EXPECT_TRUE(stack.replan_due(50'000'000));
  const std::vector<AlignedBox<double, 3>> none;
  // Pushed 0.6 m off the hold point (SH dodging): the plan leads back towards it.
  ASSERT_EQ(stack.replan(50'000'000, at(V(0.6, 0, 1)), open_space(none)), Status::Ok);
  const auto& ref = stack.reference();
  EXPECT_LT((ref.curve.eval(0.0, 0) - V(0.6, 0, 1)).norm(), 1e-6);
  EXPECT_LT((ref.curve.eval(ref.curve.duration(), 0) - V(0, 0, 1)).norm(), 0.4);
  const TickOutput& held = step_at(stack, 100 * kNsPerSecond, V(0.6, 0, 1));
  EXPECT_FALSE(held.deadlock);  // no task: nothing to report
  EXPECT_FALSE(held.task_done);
  // The assignment replaces the station.
  ASSERT_TRUE(stack.accept(assignment(1, 1, V(0, 0, 1), V(4, 0, 1)), 60'000'000));
  EXPECT_NEAR(stack.desired().curve.eval(stack.desired().curve.duration(), 0).x(), 4.0, 1e-12);
  // A new hold (the simulator calls it once, at the start) does not undo an assignment.
  stack.hold(V(0, 0, 1), 70'000'000);
  EXPECT_NEAR(stack.desired().curve.eval(stack.desired().curve.duration(), 0).x(), 4.0, 1e-12);

  OnboardStack no_mh(0, model::hummingbird(), params, Modules::parse("lh,sh"), 0.005);
  no_mh.hold(V(0, 0, 1), 0);
  EXPECT_TRUE(no_mh.desired().empty());
  EXPECT_FALSE(no_mh.replan_due(kNsPerSecond));
}

TEST(OnboardStackMh, AFailedPlanKeepsThePreviousReference) {
  OnboardStack stack(0, model::hummingbird(), OnboardParams{}, Modules::parse("mh"), 0.005);
  ASSERT_TRUE(stack.accept(assignment(1, 1, V(0, 0, 1), V(4, 0, 1)), 0));
  const std::vector<AlignedBox<double, 3>> none;
  ASSERT_EQ(stack.replan(0, at(V(0, 0, 1)), open_space(none)), Status::Ok);
  const PiecewiseCurve<double, 3> before = stack.reference().curve;
  const TimeNs before_start = stack.reference().start_ns;
  // Forced failure: LH re-plans (a newer plan of the same task) to a desired trajectory that lies
  // wholly inside an obstacle the prior map did not have, so no goal on it is safe. The
  // assignment triggers a plan at once.
  ASSERT_TRUE(stack.accept(assignment(1, 2, V(3, 0, 1), V(4, 0, 1)), 200'000'000));
  const std::vector<AlignedBox<double, 3>> block{AlignedBox<double, 3>(V(2.5, -10, 0), V(10, 10, 4))};
  ASSERT_TRUE(stack.replan_due(200'000'000));
  const Status st = stack.replan(200'000'000, at(V(0, 0, 1)), open_space(block));
  ASSERT_NE(stack.last_plan(), nullptr);
  EXPECT_EQ(stack.last_plan()->failed_stage, mh::Stage::Goal);
  EXPECT_NE(st, Status::Ok);
  EXPECT_EQ(stack.mh_counters().failures, 1u);
  EXPECT_EQ(stack.reference().start_ns, before_start);
  for (double t = 0; t <= before.duration(); t += 0.05)
    EXPECT_EQ(stack.reference().curve.eval(t, 0), before.eval(t, 0)) << "t = " << t;
}

// Holds at the start, takes a task to (8, 0, 1) and plans it; returns where the reference is at
// `later` while the robot stays at its start.
V reference_when_left_behind(OnboardStack& stack, TimeNs later) {
  stack.hold(V(0, 0, 1), 0);
  EXPECT_TRUE(stack.accept(assignment(1, 1, V(0, 0, 1), V(8, 0, 1)), 0));
  const std::vector<AlignedBox<double, 3>> none;
  EXPECT_EQ(stack.replan(0, at(V(0, 0, 1)), open_space(none)), Status::Ok);
  return stack.reference().curve.eval(stack.reference().local_time(later), 0);
}

// Plans from the reference switch to the sensed state once the robot lags the reference by more
// than reference_reset_m (something held it back); a small tracking error keeps the reference.
TEST(OnboardStackMh, PlansFromTheSensedStateWhenTheRobotLagsTheReferenceFarBehind) {
  const double by_default = OnboardParams{}.reference_reset_m;
  ASSERT_GT(by_default, 0.3);  // the tracking error below must stay under it
  for (const double reset : {by_default, 0.0}) {
    OnboardParams params;
    params.plan_start = PlanStart::Reference;
    params.teammates = TeammateMode::Boxes;
    params.reference_reset_m = reset;
    OnboardStack stack(0, model::hummingbird(), params, Modules::parse("lh,mh,sh"), 0.005);
    const std::vector<AlignedBox<double, 3>> none;
    // 2 s on, the reference is well ahead of the start.
    const TimeNs later = 2 * kNsPerSecond;
    const V ahead = reference_when_left_behind(stack, later);
    ASSERT_GT((ahead - V(0, 0, 1)).norm(), 1.5);
    mh::MediumHorizonInput<double, 3> in;
    // Near the reference (0.3 m off): the plan starts on the reference.
    stack.mh_input(later, at(ahead + V(0, 0.3, 0)), open_space(none), in);
    EXPECT_LT((in.position - ahead).norm(), 1e-9);
    EXPECT_TRUE(stack.last_plan_from_reference());
    EXPECT_EQ(stack.mh_counters().reference_resets, 0u);
    // Held back at the start: from the sensed state, unless the reset is off.
    stack.mh_input(later, at(V(0, 0, 1)), open_space(none), in);
    if (reset > 0) {
      EXPECT_LT((in.position - V(0, 0, 1)).norm(), 1e-12);
      EXPECT_LT(in.velocity.norm(), 1e-12);
      EXPECT_FALSE(stack.last_plan_from_reference());
      EXPECT_EQ(stack.mh_counters().reference_resets, 1u);
      // The plan itself: the new reference starts where the robot is.
      ASSERT_EQ(stack.replan(later, at(V(0, 0, 1)), open_space(none)), Status::Ok);
      EXPECT_LT((stack.reference().curve.eval(0.0, 0) - V(0, 0, 1)).norm(), 1e-6);
      EXPECT_EQ(stack.mh_counters().reference_resets, 2u);
    } else {
      EXPECT_LT((in.position - ahead).norm(), 1e-9);
      EXPECT_TRUE(stack.last_plan_from_reference());
      EXPECT_EQ(stack.mh_counters().reference_resets, 0u);
    }
  }
}

// A reset plan (from the sensed state) that fails leaves a reference the robot cannot follow; the
// next plan starts on that reference and brings it back to where the robot is.
TEST(OnboardStackMh, AFailedResetPlanBringsTheReferenceBackToTheRobot) {
  OnboardParams params;
  params.plan_start = PlanStart::Reference;
  params.teammates = TeammateMode::Boxes;
  OnboardStack stack(0, model::hummingbird(), params, Modules::parse("lh,mh,sh"), 0.005);
  const TimeNs later = 2 * kNsPerSecond;
  const V ahead = reference_when_left_behind(stack, later);
  ASSERT_GT((ahead - V(0, 0, 1)).norm(), 1.5);
  // The robot is still at its start; LH's new desired trajectory lies inside an obstacle, so the
  // reset plan (triggered by the assignment) fails at goal selection.
  const std::vector<AlignedBox<double, 3>> block{AlignedBox<double, 3>(V(3.5, -10, 0), V(10, 10, 4))};
  ASSERT_LT(ahead.x(), 3.0);
  ASSERT_TRUE(stack.accept(assignment(1, 2, V(4, 0, 1), V(6, 0, 1)), later));
  EXPECT_NE(stack.replan(later, at(V(0, 0, 1)), open_space(block)), Status::Ok);
  EXPECT_EQ(stack.mh_counters().reference_resets, 1u);
  EXPECT_EQ(stack.mh_counters().reference_returns, 0u);
  // The next plan: from the reference, back to the robot.
  const TimeNs next = later + 200'000'000;
  ASSERT_TRUE(stack.replan_due(next));
  const V on_reference = stack.reference().curve.eval(stack.reference().local_time(next), 0);
  ASSERT_EQ(stack.replan(next, at(V(0, 0, 1)), open_space(block)), Status::Ok);
  EXPECT_EQ(stack.mh_counters().reference_returns, 1u);
  EXPECT_EQ(stack.mh_counters().reference_resets, 1u);
  EXPECT_TRUE(stack.last_plan_from_reference());
  const auto& back = stack.reference().curve;
  EXPECT_LT((back.eval(0.0, 0) - on_reference).norm(), 1e-6);
  // It ends within the search lattice's reach of the robot, inside the reset distance.
  EXPECT_LT((back.eval(back.duration(), 0) - V(0, 0, 1)).norm(), 0.5 * params.reference_reset_m);
  // Once the reference is back, plans follow LH's desired trajectory again.
  const TimeNs after = next + 200'000'000;
  mh::MediumHorizonInput<double, 3> in;
  stack.mh_input(after, at(V(0, 0, 1)), open_space(block), in);
  EXPECT_EQ(in.desired, &stack.desired().curve);
  EXPECT_EQ(stack.mh_counters().reference_returns, 1u);
}

// max_schedule_lag_s: a robot held back at its start sees MH's goal no further along the desired
// trajectory than the cap allows; without the cap the goal runs on with the clock.
TEST(OnboardStackMh, TheGoalWaitsForARobotThatFellBehindItsSchedule) {
  for (const double lag : {0.0, 2.0}) {
    OnboardParams params;
    params.teammates = TeammateMode::Boxes;
    params.max_schedule_lag_s = lag;
    OnboardStack stack(0, model::hummingbird(), params, Modules::parse("lh,mh,sh"), 0.005);
    stack.hold(V(0, 0, 1), 0);
    ASSERT_TRUE(stack.accept(assignment(1, 1, V(0, 0, 1), V(20, 0, 1)), 0));
    const std::vector<AlignedBox<double, 3>> none;
    mh::MediumHorizonInput<double, 3> in;
    const TimeNs later = 6 * kNsPerSecond;
    // Still at the start 6 s on.
    stack.mh_input(later, at(V(0, 0, 1)), open_space(none), in);
    EXPECT_NEAR(in.desired_time, lag > 0 ? lag : 6.0, 1e-12);
    // On schedule or ahead of it: the clock.
    const V on_time = stack.desired().curve.eval(6.0, 0);
    stack.mh_input(later, at(on_time), open_space(none), in);
    EXPECT_NEAR(in.desired_time, 6.0, 1e-12);
    stack.mh_input(later, at(stack.desired().curve.eval(9.0, 0)), open_space(none), in);
    EXPECT_NEAR(in.desired_time, 6.0, 1e-12);
    // A new assignment starts the robot's place on the route afresh.
    ASSERT_TRUE(stack.accept(assignment(1, 2, V(0, 0, 1), V(0, 20, 1)), later));
    stack.mh_input(later + 5 * kNsPerSecond, at(V(0, 0, 1)), open_space(none), in);
    EXPECT_NEAR(in.desired_time, lag > 0 ? lag : 5.0, 1e-12);
  }
}

TEST(OnboardStackMh, MhOffTracksTheDesiredTrajectoryAndNeverPlans) {
  OnboardStack stack(0, model::hummingbird(), OnboardParams{}, Modules::parse("lh,sh"), 0.005);
  ASSERT_TRUE(stack.accept(assignment(1, 1, V(0, 0, 1), V(4, 0, 1)), 0));
  EXPECT_FALSE(stack.replan_due(kNsPerSecond));
  EXPECT_EQ(stack.last_plan(), nullptr);
  const std::vector<AlignedBox<double, 3>> none;
  EXPECT_EQ(stack.replan(0, at(V(0, 0, 1)), open_space(none)), Status::Skipped);
}

}  // namespace
}  // namespace mrnav::robot
