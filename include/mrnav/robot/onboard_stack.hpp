// The on-board stack of one robot (DESIGN §1 data flow): desired trajectory (from LH) ->
// reference trajectory (MH, or the desired one when MH is off) -> reference sample -> Lee
// controller's desired acceleration -> SH filter (or pass-through) -> safe acceleration -> attitude,
// thrust, torques, rotor speeds. The ablation switches are run-time options (robot/modules.hpp).
// Also the robot's side of the LH protocol: which assignment it holds, when its task is done,
// when it is deadlocked. One door per control tick: step(TickInput) -> TickOutput (robot/tick.hpp).
#pragma once

#include <algorithm>
#include <limits>
#include <memory>
#include <optional>
#include <vector>

#include "mrnav/comm/messages.hpp"
#include "mrnav/control/lee_controller.hpp"
#include "mrnav/core/box.hpp"
#include "mrnav/core/fields.hpp"
#include "mrnav/core/piecewise_curve.hpp"
#include "mrnav/core/time.hpp"
#include "mrnav/lh/desired_trajectory.hpp"
#include "mrnav/comm/plan_messages.hpp"
#include "mrnav/mh/dsht.hpp"
#include "mrnav/mh/dsht_agent.hpp"
#include "mrnav/mh/planner.hpp"
#include "mrnav/model/vehicle.hpp"
#include "mrnav/robot/mh_counters.hpp"
#include "mrnav/robot/modules.hpp"
#include "mrnav/robot/tick.hpp"
#include "mrnav/robot/tracker.hpp"
#include "mrnav/sh/safety_filter.hpp"

namespace mrnav::robot {

using Trajectory3 = PiecewiseCurve<double, 3>;
using TimedTrajectory3 = TimedTrajectory<double, 3>;

/// How MH keeps clear of teammates.
enum class TeammateMode {
  Dsht,   ///< DSHTs negotiated over the channel (provably separated under ideal tracking)
  Boxes,  ///< sensed teammates as obstacle boxes at their current positions
};

inline const EnumNames<TeammateMode>& teammate_mode_names() {
  static const EnumNames<TeammateMode> names =
      enum_names<TeammateMode>({{TeammateMode::Dsht, "dsht"}, {TeammateMode::Boxes, "boxes"}});
  return names;
}

/// Which state a new MH plan starts from.
enum class PlanStart {
  Auto,       ///< the reference when DSHTs are on (their guarantee needs it), else the sensed state
  Sensed,     ///< the sensed position and velocity, the last safe acceleration
  Reference,  ///< the executing reference at now (RLSS/DREAM; tracking error is left to the controller and SH)
};

inline const EnumNames<PlanStart>& plan_start_names() {
  static const EnumNames<PlanStart> names = enum_names<PlanStart>(
      {{PlanStart::Auto, "auto"}, {PlanStart::Sensed, "sensed"}, {PlanStart::Reference, "reference"}});
  return names;
}

/// Parameters of the on-board stack (besides the vehicle's).
struct OnboardParams {
  double state_report_period_s = 1.0;  ///< period of the robot's state reports to LH [s], > 0
  double task_done_resend_s = 1.0;     ///< while waiting for a new task, re-send TaskDone this often [s], > 0
  lh::DeadlockDetectorParams deadlock;  ///< when the robot asks LH to re-plan
  mh::MediumHorizonParams mh;           ///< the medium-horizon planner (DREAM), used when the MH module is on
  mh::EstimatorParams estimation;       ///< on-board behaviour estimation of moving obstacles (MH only)
  TeammateMode teammates = TeammateMode::Dsht;  ///< how MH avoids teammates
  PlanStart plan_start = PlanStart::Auto;       ///< the initial state of each MH plan
  /// Plans that start from the reference start from the sensed state instead when the robot is
  /// farther than this from the reference at the planning instant [m]; 0 = never. The robot lags
  /// that far only when something held it back (SH against a wall or a moving obstacle); the
  /// reference then runs on alone, and plans from it can lead past walls the robot is behind.
  double reference_reset_m = 1.0;
  /// MH's goal selection reads "now" on the desired trajectory as at most this much later than
  /// the time of the robot's nearest point on it (lh::schedule_time) [s]; 0 = never capped. A
  /// robot held back (a moving obstacle in a gap, a lossy channel delaying LH's re-plan) would
  /// otherwise see its goal run on along the route, to the last point of it inside the planning
  /// region, which in a maze is often behind the wall the robot is at: its partial paths then
  /// lead into the dead end nearest to that goal.
  double max_schedule_lag_s = 2.0;
  mh::DshtParams dsht;                  ///< DSHTs (teammates = dsht); every robot must use the same values
  TrackerParams tracking;               ///< the tracks of the moving bodies SH reads
  sh::SafetyFilterParams sh;            ///< the SBC filter (its α, v_max and Δt are taken from the vehicle and the control period)

  template <class V>
  void visit_fields(V& v) {
    v.field("state_report_period_s", state_report_period_s, "period of the state reports to LH [s]", range::in(1e-3, 1e7));
    v.field("task_done_resend_s", task_done_resend_s, "re-send period of TaskDone while no new task arrives [s]", range::in(1e-3, 1e7));
    v.field("deadlock", deadlock, "robot-side deadlock detection (asks LH for a re-plan)");
    v.field("mh", mh, "MH planner (DREAM pipeline: goal selection, discrete search, Bézier QP; docs/mh-planner.md)");
    v.field("estimation", estimation, "MH's on-board behaviour-model estimation of moving obstacles "
                                      "(docs/behavior-estimation.md)");
    v.field("teammates", teammates, "how MH avoids teammates: dsht (DSHTs over the channel, docs/dsht-protocol.md) "
                                    "or boxes (their sensed boxes)", teammate_mode_names());
    v.field("plan_start", plan_start, "initial state of MH plans: auto (reference with DSHTs, else sensed), "
                                      "sensed or reference", plan_start_names());
    v.field("reference_reset_m", reference_reset_m, "plans from the reference start from the sensed state when the "
                                                    "robot is farther than this from it [m]; 0 = never", range::in(0.0, 1e4));
    v.field("max_schedule_lag_s", max_schedule_lag_s, "MH's goal selection treats the robot as at most this far "
                                                      "behind the desired trajectory's schedule [s]; 0 = no cap", range::in(0.0, 1e7));
    v.field("dsht", dsht, "DSHT parameters (teammates = dsht)");
    v.field("tracking", tracking, "tracks of the sensed teammates and moving obstacles that SH reads "
                                  "(the sensor's noise figures are the measurement noise)");
    v.field("sh", sh, "SH safety filter (α and v_max are the vehicle's, Δt the control period)");
  }
};

/// What SH perceives at a control tick, in the filter's terms (step() builds it from its
/// Surroundings; a caller of control() builds its own; reused between ticks so nothing allocates).
struct Perception {
  std::vector<sh::Agent<double, 3>> teammates;  ///< with their on-board boxes (OnboardStack::half_extents())
  std::vector<sh::Agent<double, 3>> dynamic_obstacles;
  std::vector<AlignedBox<double, 3>> static_boxes;
  AlignedBox<double, 3> workspace = AlignedBox<double, 3>::empty();  ///< the robot's box stays inside (empty: unbounded)
  void clear() {
    teammates.clear();
    dynamic_obstacles.clear();
    static_boxes.clear();
  }
};

/// What the medium-horizon planner sees at a planning instant besides the robot's own state (views
/// of the caller's storage, valid during OnboardStack::replan()).
struct MhPerception {
  View<AlignedBox<double, 3>> static_boxes;  ///< the known static boxes covering the planning region
  View<mh::Teammate<double, 3>> teammates;   ///< sensed teammates
  AlignedBox<double, 3> workspace;               ///< the robot's box stays inside
};

/// Hooks around the stages of a step (the simulator reads its wall clock here for its timings and
/// records plan inputs; the library never reads a clock).
class StepObserver {
 public:
  virtual ~StepObserver() = default;
  virtual void on_plan_begin(int /*robot*/) {}
  /// The input of the MH plan about to run at `now` (valid during the call).
  virtual void on_plan_input(int /*robot*/, TimeNs /*now*/, const mh::MediumHorizonInput<double, 3>& /*in*/) {}
  virtual void on_plan_end(int /*robot*/) {}
  virtual void on_control_begin(int /*robot*/) {}
  virtual void on_filter_begin(int /*robot*/) {}
  virtual void on_filter_end(int /*robot*/) {}
  virtual void on_control_end(int /*robot*/) {}
};

class OnboardStack {
 public:
  /// `params.sh` is completed here from the vehicle (α, v_max) and `control_period_s`.
  OnboardStack(int id, const model::VehicleParams& vehicle, const OnboardParams& params, Modules modules,
               double control_period_s, double gravity_mps2 = 9.81)
      : id_(id),
        vehicle_(vehicle),
        params_(params),
        modules_(modules),
        controller_(vehicle, gravity_mps2),
        filter_(complete(params.sh, vehicle, control_period_s)),
        deadlock_(params.deadlock),
        teammate_tracks_(vehicle.max_accel_mps2, params.tracking.forget_s),
        obstacle_tracks_(params.tracking.obstacle_accel_std_mps2, params.tracking.forget_s) {
    half_extents_ = vehicle.box_size_m / 2.0;
    // Obstacles and teammates are kept from the level box, as DREAM and the barriers assume; the
    // ground and the faces from the box at every attitude the robot flies, whose lowest corner
    // reaches further down than the level box's underside.
    tilt_margin_ = (model::attitude_envelope(vehicle, gravity_mps2) - half_extents_).cwiseMax(0.0);
    if (modules_.mh) {
      planner_ = std::make_unique<mh::MediumHorizonPlanner<double, 3>>(params.mh);
      mh_out_ = std::make_unique<mh::MediumHorizonOutput<double, 3>>();
      estimator_ = std::make_unique<mh::BehaviorEstimator<double, 3>>(params.estimation);
      replan_period_ns_ = seconds_to_ns(params.mh.replan_period_s);
      // Obstacle observations at the estimator's sample interval, rounded up to whole control periods.
      const TimeNs control_ns = seconds_to_ns(control_period_s);
      const TimeNs want = seconds_to_ns(params.estimation.min_sample_interval_s);
      observe_period_ns_ = std::max<TimeNs>(1, (want + control_ns - 1) / control_ns) * control_ns;
    }
    next_state_report_ns_ = seconds_to_ns(params.state_report_period_s);
  }

  void set_observer(StepObserver* observer) { observer_ = observer; }
  /// Per-stage hooks of the MH planner (wall-clock timing lives in the caller).
  void set_plan_observer(mh::PlanObserver* observer) {
    if (planner_) planner_->set_observer(observer);
  }
  int id() const { return id_; }
  const Modules& modules() const { return modules_; }
  const model::VehicleParams& vehicle() const { return vehicle_; }
  /// The box the robot keeps clear of obstacles and teammates on board (MH, SH, its DSHTs).
  Eigen::Vector3d half_extents() const { return half_extents_; }

  /// Hover at `p` until the first assignment arrives. With MH on, the robot keeps station there
  /// through MH meanwhile (a desired trajectory that rests at p), so that it dodges moving
  /// obstacles: over a lossy channel the first assignment can take many seconds, and SH alone,
  /// chased by a box into a pillar, can be pinched. The assignment replaces it; without faults it
  /// arrives before the first plan, so the hold then changes nothing.
  void hold(const Eigen::Vector3d& p, TimeNs now) {
    reference_.curve = Trajectory3::piecewise_linear({p}, {});
    reference_.start_ns = now;
    if (modules_.mh && task_id_ == 0) {
      desired_.curve = Trajectory3::piecewise_linear({p, p}, {1.0});
      desired_.start_ns = now;
      schedule_piece_ = 0;
    }
  }

  /// An assignment arrived over the channel at `now`. Taken only when its plan id is newer than
  /// the one held (late, duplicated or re-ordered copies are ignored); the trajectory is re-timed
  /// to start at `now` (the robot cannot have flown it before it arrived). Returns true if taken.
  bool accept(const comm::TaskAssignment& a, TimeNs now) {
    if (a.plan_id <= plan_id_ || a.desired_trajectory.empty()) return false;
    const bool new_task = a.task_id != task_id_;
    task_id_ = a.task_id;
    plan_id_ = a.plan_id;
    goal_ = a.goal;
    desired_.curve = a.desired_trajectory;
    desired_.start_ns = now;
    schedule_piece_ = 0;
    if (!modules_.mh) reference_ = desired_;
    else plan_now_ = true;  // plan against the new desired trajectory at once (off the phase grid)
    if (new_task) {
      reached_ = false;
      next_done_resend_ns_ = kNever;
    }
    deadlock_.reset(now);
    return true;
  }

  /// The robot's first state report to LH (later ones follow every state_report_period_s; by
  /// default the first is one period after the start). A team staggers them so that its robots
  /// do not all report in the same tick.
  void set_first_state_report(TimeNs at) { next_state_report_ns_ = at; }
  /// The distance to its goal within which the robot's task is reached [m], > 0.
  void set_goal_tolerance(double m) { goal_tolerance_m_ = m; }
  /// Grows the step's scratch for `robots` teammates and `obstacles` moving obstacles, so that
  /// step() does not allocate.
  void reserve(std::size_t robots, std::size_t obstacles) {
    perception_.teammates.reserve(robots);
    perception_.dynamic_obstacles.reserve(obstacles);
    perception_.static_boxes.reserve(static_cast<std::size_t>(std::max(16, params_.sh.max_static_boxes)));
    mh_teammates_.reserve(robots);
    teammate_tracks_.reserve(robots);
    obstacle_tracks_.reserve(obstacles);
  }
  /// The sensor's noise std per component (position [m], velocity [m/s]), the measurement noise
  /// of the tracks SH reads; 0 and 0 (the default): SH reads each observation as sensed.
  void set_sensor_noise(double position_std_m, double velocity_std_mps) {
    teammate_tracks_.set_noise(position_std_m, velocity_std_mps);
    obstacle_tracks_.set_noise(position_std_m, velocity_std_mps);
  }

  // ---- the control tick ----

  /// One control tick, in this order: the robot's side of the LH protocol (arrival, deadlock,
  /// state report), observations of the moving obstacles for MH's estimator (at its sample
  /// interval), an MH plan when the re-planning clock is due (then the broadcast to the
  /// teammates), SH and the controller. The robot asks `in.surroundings` only for what these
  /// stages use: the moving bodies when it observes, plans or filters, the static boxes of its
  /// planning region and of SH's radius. The output is valid until the next step. The robot needs
  /// a reference to track first: hold() or an assignment.
  const TickOutput& step(const TickInput& in) {
    report_to_lh(in);
    out_.planned = false;
    out_.plan_begun = false;
    out_.plan = nullptr;
    out_.predictions = {};
    out_.send_plan = false;
    if (plan_finishes_at(in.now)) finish_stage(in.now);
    const bool due = replan_due(in.now);
    observe_obstacles(in);
    if (due && plan_latency_ns_ == 0) {
      plan_stage(in);
    } else if (due) {
      begin_stage(in);
    }
    control_stage(in);
    return out_;
  }
  /// The output of the latest step.
  const TickOutput& last_output() const { return out_; }

  // ---- planning time ----

  /// MH's planning time in simulated time: a plan begun by the step at t (from what the robot
  /// sensed, received and executed at t) takes effect in the first step at or after t + latency;
  /// meanwhile the robot flies its previous reference. 0 (the default): in the step that began it.
  /// The latency must stay below mh.replan_period_s.
  void set_plan_latency(TimeNs latency) { plan_latency_ns_ = latency; }
  /// True from the step that began a plan (TickOutput::plan_begun) until the one it takes effect in.
  bool plan_in_flight() const { return in_flight_; }
  /// True when the step at `now` will finish the plan in flight: compute_plan() must have returned.
  bool plan_finishes_at(TimeNs now) const { return in_flight_ && now >= commit_ns_; }
  /// Computes the plan in flight, the expensive part of a plan. It touches only the plan's own
  /// state (its input, copied when it began, the planner and its output), so it may run on another
  /// thread while this robot's steps go on, until the step that finishes it.
  void compute_plan() {
    if (observer_) observer_->on_plan_begin(id_);
    if (estimate_in_plan_) {
      // The estimator's refit is part of the plan's cost, so it runs here too; the observations
      // made in flight wait until the plan is finished (finish_stage).
      estimate(plan_start_ns_);
      mh_in_.dynamic_obstacles = View<mh::PredictedObstacle<double, 3>>(predicted_);
      if (observer_) observer_->on_plan_input(id_, plan_start_ns_, mh_in_);
    }
    pending_status_ = planner_->plan(mh_in_, *mh_out_);
    if (observer_) observer_->on_plan_end(id_);
  }

  // ---- medium horizon ----

  /// The first planning instant (the phase of this robot's re-planning clock); later plans follow
  /// on the grid first + k·mh.replan_period_s. A new assignment also triggers one plan at once,
  /// without moving the grid (robots keep their own phases).
  void set_replan_phase(TimeNs first) { next_plan_ns_ = first; }
  /// True when MH is on, a desired trajectory is held and the re-planning clock is due (or a new
  /// assignment arrived).
  bool replan_due(TimeNs now) const {
    return planner_ && !desired_.empty() && !in_flight_ && (plan_now_ || now >= next_plan_ns_);
  }
  /// Turns the DSHT protocol on (MH on and teammates = dsht): `team` holds every robot's start
  /// point and box half extents in robot-index order; all robots hover at their start points from
  /// `start_ns`. @throws std::invalid_argument when two start boxes leave no gap.
  void enable_dsht(const std::vector<mh::TeamMember<double, 3>>& team, TimeNs start_ns) {
    if (!planner_ || params_.teammates != TeammateMode::Dsht) return;
    dsht_ = std::make_unique<mh::DshtAgent<double, 3>>(params_.dsht, id_, team, start_ns);
  }
  /// The DSHT agent (null unless enabled).
  const mh::DshtAgent<double, 3>* dsht_agent() const { return dsht_.get(); }
  /// A teammate's plan broadcast arrived.
  void on_plan_message(const comm::PlanBroadcast3d& msg, TimeNs now) {
    if (dsht_) dsht_->on_message(msg, now);
  }
  /// True when this plan starts from the executing reference (else from the sensed state).
  bool plans_from_reference() const {
    return params_.plan_start == PlanStart::Reference || (params_.plan_start == PlanStart::Auto && dsht_ != nullptr);
  }

  /// The behaviour estimator (null when MH is off). A plan in flight refits it: read it between
  /// plans.
  const mh::BehaviorEstimator<double, 3>* estimator() const { return estimator_.get(); }
  /// The moving obstacles as predicted for the last plan (with a planning time, once computed).
  const std::vector<mh::PredictedObstacle<double, 3>>& predicted_obstacles() const { return predicted_; }

  /// Fills the planner input for a plan at `now` from the sensed `state` (the plan's initial
  /// position and velocity; the initial acceleration is the last safe acceleration, which is what
  /// the controller is realising). replan() builds its input with this (StepObserver::on_plan_input
  /// shows it); called on its own it updates the estimator and counts a reference reset or return
  /// as a plan would.
  void mh_input(TimeNs now, const model::QuadState& state, const MhPerception& perception,
                mh::MediumHorizonInput<double, 3>& in) {
    estimate(now);
    input_without_estimate(now, state, perception, in);
  }
  /// The estimator's update and predictions for a plan at `now`.
  void estimate(TimeNs now) {
    if (!estimator_) return;
    estimator_->update(ns_to_seconds(now));
    estimator_->predictions(ns_to_seconds(now), predicted_);
  }
  /// mh_input() but for the estimator: `in.dynamic_obstacles` views the last predictions.
  void input_without_estimate(TimeNs now, const model::QuadState& state, const MhPerception& perception,
                              mh::MediumHorizonInput<double, 3>& in) {
    in = mh::MediumHorizonInput<double, 3>{};
    in.desired = &desired_.curve;
    in.desired_time = desired_.local_time(now);
    if (params_.max_schedule_lag_s > 0.0 && !desired_.empty())
      in.desired_time = std::min(in.desired_time, lh::schedule_time(desired_.curve, state.p, schedule_piece_) +
                                                      params_.max_schedule_lag_s);
    plan_start_state(now, state, in);
    in.half_extents = half_extents_;
    // The box keeps MH's static-obstacle margin from the workspace's faces too.
    in.workspace = shrunk(perception.workspace, tilt_margin_ + Eigen::Vector3d::Constant(params_.mh.obstacle_margin_m));
    in.static_boxes = perception.static_boxes;
    // With DSHTs the teammates are kept apart by the DSHT rows, not by their current boxes.
    in.teammates = params_.teammates == TeammateMode::Boxes ? perception.teammates : View<mh::Teammate<double, 3>>();
    in.dynamic_obstacles = View<mh::PredictedObstacle<double, 3>>(predicted_);
    if (dsht_) {
      // The held DSHTs as hard rows (the filter leaves out planes the plan cannot reach).
      dsht_rows_.clear();
      mh::RowFilter<double, 3> filter;
      filter.position = in.position;
      filter.max_speed_mps = Eigen::Vector3d::Constant(
          params_.mh.limit_mode == mh::LimitMode::PerAxis ? params_.mh.max_velocity_mps
                                                          : params_.mh.max_velocity_mps / std::sqrt(3.0));
      filter.max_duration_s = dsht_max_plan_duration();
      dsht_->constraints_for_new_plan(now, dsht_rows_, &filter);
      dsht_->held_dshts(dsht_held_);
      in.timed_planes = View<mh::TimedPlane<double, 3>>(dsht_rows_);
      in.dshts = dsht_held_;
      in.plan_start_ns = now;
    }
  }
  /// The plan's initial state: the executing reference at `now`, or the sensed state (by
  /// plan_start, or by a reference reset when the robot is far from the reference). After a
  /// reset plan failed, the reference the robot cannot follow would run on with nothing to bring
  /// it back; the next plan starts from it and goes back to where the robot is instead (its
  /// desired trajectory ends at the robot's position), so that the reference the controller tracks
  /// is one the robot can reach, planned against everything the reference must keep to (with
  /// DSHTs, the robot cannot plan from the sensed state while it is across a held plane).
  void plan_start_state(TimeNs now, const model::QuadState& state, mh::MediumHorizonInput<double, 3>& in) {
    const bool from_reference = plans_from_reference() && !reference_.empty();
    const bool returning = return_to_robot_ && from_reference;
    return_to_robot_ = false;
    last_plan_reset_ = false;
    last_plan_from_reference_ = from_reference;
    if (from_reference) {
      const double t = reference_.local_time(now);
      in.position = reference_.curve.eval(t, 0);
      in.velocity = reference_.curve.eval(t, 1);
      in.acceleration = reference_.curve.eval(t, 2);
    }
    if (returning) {
      // The line from the reference to the robot: goal selection moves the goal back along it
      // when the robot's own place is unsafe (pinned inside a margin).
      return_desired_ = Trajectory3::piecewise_linear({in.position, state.p}, {1.0});
      in.desired = &return_desired_;
      in.desired_time = 0.0;
      ++mh_counters_.reference_returns;
    } else if (from_reference && params_.reference_reset_m > 0.0 &&
               (in.position - state.p).norm() > params_.reference_reset_m) {
      last_plan_from_reference_ = false;
      last_plan_reset_ = true;
      ++mh_counters_.reference_resets;
    }
    if (!last_plan_from_reference_) {
      in.position = state.p;
      in.velocity = state.v;
      in.acceleration = out_.control.safe_acceleration;
    }
  }
  /// One MH plan at `now` (call when replan_due()). On success the reference becomes the new plan
  /// (t = 0 at `now`); on failure the previous reference stays and the failure is counted.
  /// Advances the re-planning clock by whole periods past `now`.
  Status replan(TimeNs now, const model::QuadState& state, const MhPerception& perception) {
    if (!planner_) return Status::Skipped;
    if (observer_) observer_->on_plan_begin(id_);
    const Status st = plan_once(now, state, perception);
    if (observer_) observer_->on_plan_end(id_);
    return st;
  }
  /// The last plan's full output (null when MH is off).
  const mh::MediumHorizonOutput<double, 3>* last_plan() const { return mh_out_.get(); }
  const MhCounters& mh_counters() const { return mh_counters_; }
  /// True when the last mh_input() started the plan from the executing reference (false: from
  /// the sensed state, by plan_start or by a reference reset).
  bool last_plan_from_reference() const { return last_plan_from_reference_; }

  /// The control stage of step(): reference sample, desired acceleration, SH, attitude, thrust,
  /// rotor speeds, from a perception the caller built.
  const ControlTick& control(TimeNs now, const model::QuadState& state, const Perception& perception) {
    if (observer_) observer_->on_control_begin(id_);
    ControlTick& t = out_.control;
    const double s = reference_.local_time(now);
    t.reference.p = reference_.curve.eval(s, 0);
    t.reference.v = reference_.curve.eval(s, 1);
    t.reference.a = reference_.curve.eval(s, 2);
    t.desired_acceleration = controller_.desired_acceleration(state, t.reference);
    if (modules_.sh) {
      sh::SafetyFilterInput<double, 3> in;
      in.desired_acceleration = t.desired_acceleration;
      in.position = state.p;
      in.velocity = state.v;
      in.acceleration = realised_acceleration(state, t.output);
      in.jerk = realised_jerk(state, t.output);
      in.half_extents = half_extents_;
      in.teammates = perception.teammates;
      in.dynamic_obstacles = perception.dynamic_obstacles;
      in.static_boxes = perception.static_boxes;
      in.workspace = shrunk(perception.workspace, tilt_margin_);
      if (observer_) observer_->on_filter_begin(id_);
      const auto out = filter_.filter(in);
      if (observer_) observer_->on_filter_end(id_);
      t.safe_acceleration = out.safe_acceleration;
      t.sh_outcome = out.outcome;
    } else {
      t.safe_acceleration = t.desired_acceleration;
      t.sh_outcome = sh::Outcome::Unchanged;
    }
    t.output = controller_.finish(state, t.reference, t.safe_acceleration);
    if (observer_) observer_->on_control_end(id_);
    return t;
  }

  comm::TaskId task_id() const { return task_id_; }
  comm::PlanId plan_id() const { return plan_id_; }
  bool reached() const { return reached_; }
  const Eigen::Vector3d& goal() const { return goal_; }
  const TimedTrajectory3& desired() const { return desired_; }
  const TimedTrajectory3& reference() const { return reference_; }
  const sh::SafetyFilter<double, 3>& filter() const { return filter_; }
  const control::LeeController& controller() const { return controller_; }
  /// The SH parameters in force (after completion from the vehicle).
  const sh::SafetyFilterParams& sh_params() const { return filter_.params(); }

  /// The filter parameters with α and v_max from the vehicle and Δt from the control loop.
  static sh::SafetyFilterParams complete(sh::SafetyFilterParams p, const model::VehicleParams& v,
                                         double control_period_s) {
    p.max_accel_mps2 = v.max_accel_mps2;
    p.max_speed_mps = v.max_speed_mps;
    p.control_period_s = control_period_s;
    p.horizontal_response_s = model::horizontal_response_s(v);
    p.vertical_response_s = model::vertical_response_s(v);
    p.horizontal_response2_s2 = model::tilt_response_s2(v);
    return p;
  }

 private:
  // ---- stages of step() ----

  /// The acceleration the vehicle realises now, gravity removed: the thrust last commanded along
  /// the body's z axis (the rotors' own lag and their drag left out) [m/s²]; zero before the first
  /// command.
  Eigen::Vector3d realised_acceleration(const model::QuadState& state, const control::ControlOutput& last) const {
    if (!(last.thrust_N > 0.0)) return Eigen::Vector3d::Zero();
    const double g = controller_.gravity_mps2();
    return last.thrust_N / controller_.params().mass_kg * state.rotation().col(2) - g * Eigen::Vector3d::UnitZ();
  }

  /// That acceleration's rate as the body turns: the thrust times the rate of the body's z axis,
  /// R (ω × e_z) (the thrust's own rate left out) [m/s³]; zero before the first command.
  Eigen::Vector3d realised_jerk(const model::QuadState& state, const control::ControlOutput& last) const {
    if (!(last.thrust_N > 0.0)) return Eigen::Vector3d::Zero();
    const Eigen::Vector3d axis_rate = state.rotation() * state.omega.cross(Eigen::Vector3d::UnitZ());
    return last.thrust_N / controller_.params().mass_kg * axis_rate;
  }

  void report_to_lh(const TickInput& in) {
    const TimeNs now = in.now;
    const model::QuadState& s = in.state;
    out_.arrived = check_arrival(s.p, goal_tolerance_m_);
    out_.task_done.reset();
    out_.deadlock.reset();
    out_.state_report.reset();
    if (out_.arrived || (reached_ && now >= next_done_resend_ns_)) {
      out_.task_done = comm::TaskDone{id_, task_id_, s.p, now};
      next_done_resend_ns_ = now + seconds_to_ns(params_.task_done_resend_s);
    }
    if (check_deadlock(now, s.p)) out_.deadlock = comm::DeadlockReport{id_, task_id_, plan_id_, s.p, now};
    if (now >= next_state_report_ns_) {
      out_.state_report = comm::StateReport{id_, task_id_, plan_id_, s.p, s.v, now};
      next_state_report_ns_ += seconds_to_ns(params_.state_report_period_s);
    }
  }
  void observe_obstacles(const TickInput& in) {
    if (!estimator_ || !in.surroundings || in.now % observe_period_ns_ != 0) return;
    for (const auto& o : in.surroundings->obstacles())
      observe_obstacle(in.now, o.id, o.position, o.velocity, o.box.half_extents(), in.state);
  }
  // MH's perception: the sensed teammates (obstacle boxes unless DSHTs keep them apart) and the
  // known static boxes of the planning region (a box the robot does not know is free to MH).
  MhPerception mh_perception(const TickInput& in) {
    mh_teammates_.clear();
    mh_boxes_.clear();
    if (in.surroundings) {
      for (const auto& t : in.surroundings->scene().teammates) mh_teammates_.push_back({t.position, t.box.half_extents()});
      in.surroundings->static_boxes_in(mh::MediumHorizonPlanner<double, 3>::planning_region(params_.mh, in.state.p, in.workspace),
                                       mh_boxes_);
    }
    MhPerception mp;
    mp.static_boxes = View<AlignedBox<double, 3>>(mh_boxes_);
    mp.teammates = View<mh::Teammate<double, 3>>(mh_teammates_);
    mp.workspace = in.workspace;
    return mp;
  }
  // A plan that takes effect in the step that computes it.
  void plan_stage(const TickInput& in) {
    out_.planned = true;
    out_.plan_time = in.now;
    out_.plan_status = replan(in.now, in.state, mh_perception(in));
    report_plan(in.now);
  }
  // A plan with a planning time: its input is taken now, compute_plan() runs it, a later step
  // finishes it.
  void begin_stage(const TickInput& in) {
    // A plan that finished in this step reports the predictions it was planned with, which the
    // new plan's input would overwrite.
    if (out_.planned) {
      std::swap(predicted_, reported_predictions_);
      out_.predictions = View<mh::PredictedObstacle<double, 3>>(reported_predictions_);
    }
    estimate_in_plan_ = estimator_ != nullptr;
    prepare_plan(in.now, in.state, mh_perception(in));
    own_plan_input();
    in_flight_ = true;
    plan_start_ns_ = in.now;
    commit_ns_ = in.now + plan_latency_ns_;
    out_.plan_begun = true;
  }
  void finish_stage(TimeNs now) {
    in_flight_ = false;
    estimate_in_plan_ = false;
    for (const InFlightObservation& o : in_flight_observations_)
      estimator_->observe(o.id, o.t, o.p, o.v, o.half_extents, o.own_p, o.own_v);
    in_flight_observations_.clear();
    out_.planned = true;
    out_.plan_time = plan_start_ns_;
    out_.plan_status = finish_plan(pending_status_, plan_start_ns_, now);
    report_plan(now);
  }
  // The plan's outcome in the step's output. Every planning instant, successful or not, the robot
  // tells its teammates what it executes and which DSHTs it holds (docs/dsht-protocol.md: a robot
  // that stops talking pins old DSHTs).
  void report_plan(TimeNs now) {
    out_.plan = mh_out_.get();
    out_.predictions = View<mh::PredictedObstacle<double, 3>>(predicted_);
    out_.send_plan = make_plan_message(out_.plan_message, now);
  }
  // The input's views into state that later steps change (the desired trajectory, the DSHT
  // store) point to copies instead, so that compute_plan() can run beside those steps.
  void own_plan_input() {
    plan_desired_ = *mh_in_.desired;
    mh_in_.desired = &plan_desired_;
    dsht_copies_.resize(dsht_held_.size());
    for (std::size_t k = 0; k < dsht_held_.size(); ++k) {
      dsht_copies_[k] = *dsht_held_[k];
      dsht_held_[k] = &dsht_copies_[k];
    }
  }
  // SH's perception: the sensed bodies and the known static boxes within the filter's radius.
  void control_stage(const TickInput& in) {
    perception_.clear();
    if (modules_.sh && in.surroundings) {
      const SensedScene& scene = in.surroundings->scene();
      const double now = ns_to_seconds(in.now);
      for (const auto& t : scene.teammates) {
        sh::Agent<double, 3>& a = perception_.teammates.emplace_back(
            sh::Agent<double, 3>{t.position, t.velocity, t.box.half_extents(), vehicle_.max_accel_mps2});
        teammate_tracks_.update(t.id, now, a.position, a.velocity);
      }
      for (const auto& o : scene.obstacles) {
        sh::Agent<double, 3>& a =
            perception_.dynamic_obstacles.emplace_back(sh::Agent<double, 3>{o.position, o.velocity, o.box.half_extents(), 0.0});
        obstacle_tracks_.update(o.id, now, a.position, a.velocity);
      }
      const double radius = sh::static_query_radius<double, 3>(filter_.params(), in.state.v.norm(), half_extents_);
      in.surroundings->nearest_static_boxes(in.state.p, radius, static_cast<std::size_t>(filter_.params().max_static_boxes),
                                            perception_.static_boxes);
      perception_.workspace = in.workspace;
    }
    control(in.now, in.state, perception_);
  }

  /// The broadcast to send to every teammate after a planning instant (false: nothing to send).
  bool make_plan_message(comm::PlanBroadcast3d& msg, TimeNs now) {
    if (!dsht_) return false;
    dsht_->make_broadcast(msg, now);
    return true;
  }
  /// One observation of a moving obstacle (sensor id, centre, velocity, box half extents) at
  /// `now`, with the robot's own state (the interaction hypotheses are fitted against it). Ignored
  /// when MH is off. The estimator keeps a bounded window per obstacle.
  void observe_obstacle(TimeNs now, std::uint32_t id, const Eigen::Vector3d& p, const Eigen::Vector3d& v,
                        const Eigen::Vector3d& half_extents, const model::QuadState& own) {
    if (!estimator_) return;
    if (estimate_in_plan_) in_flight_observations_.push_back({id, ns_to_seconds(now), p, v, half_extents, own.p, own.v});
    else estimator_->observe(id, ns_to_seconds(now), p, v, half_extents, own.p, own.v);
  }
  /// True once per task when the robot is within `tolerance_m` of its goal.
  bool check_arrival(const Eigen::Vector3d& p, double tolerance_m) {
    if (task_id_ == 0 || reached_) return false;
    if ((p - goal_).norm() > tolerance_m) return false;
    reached_ = true;
    return true;
  }
  /// True when the robot should report a deadlock to LH now (no progress along the desired
  /// trajectory for a while, see lh::DeadlockDetector).
  bool check_deadlock(TimeNs now, const Eigen::Vector3d& p) {
    if (task_id_ == 0 || reached_ || desired_.empty()) return false;
    return deadlock_.update(now, desired_.curve, p);
  }

  int id_;
  model::VehicleParams vehicle_;
  OnboardParams params_;
  Modules modules_;
  control::LeeController controller_;
  sh::SafetyFilter<double, 3> filter_;
  lh::DeadlockDetector deadlock_;
  Tracker teammate_tracks_, obstacle_tracks_;  // what SH reads of the sensed bodies
  Eigen::Vector3d half_extents_;
  Eigen::Vector3d tilt_margin_;  ///< how far the tilted body reaches past the level box, per axis

  static AlignedBox<double, 3> shrunk(const AlignedBox<double, 3>& b, const Eigen::Vector3d& by) {
    return b.is_empty() ? b : AlignedBox<double, 3>(b.min + by, b.max - by);
  }
  TimedTrajectory3 desired_;
  std::size_t schedule_piece_ = 0;  ///< the robot's piece of desired_ for lh::schedule_time
  TimedTrajectory3 reference_;
  comm::TaskId task_id_ = 0;
  comm::PlanId plan_id_ = 0;
  Eigen::Vector3d goal_ = Eigen::Vector3d::Zero();
  bool reached_ = false;
  StepObserver* observer_ = nullptr;
  // the step's state and scratch
  static constexpr TimeNs kNever = std::numeric_limits<TimeNs>::max();
  TickOutput out_;
  Perception perception_;
  std::vector<AlignedBox<double, 3>> mh_boxes_;
  std::vector<mh::Teammate<double, 3>> mh_teammates_;
  TimeNs next_state_report_ns_ = 0;
  TimeNs next_done_resend_ns_ = kNever;
  double goal_tolerance_m_ = 0.3;
  TimeNs observe_period_ns_ = 0;  ///< MH's obstacle observations (behaviour estimation)
  // MH (only when the module is on; heap-held so that the stack stays cheap to move)
  std::unique_ptr<mh::MediumHorizonPlanner<double, 3>> planner_;
  std::unique_ptr<mh::MediumHorizonOutput<double, 3>> mh_out_;
  mh::MediumHorizonInput<double, 3> mh_in_;
  std::unique_ptr<mh::BehaviorEstimator<double, 3>> estimator_;
  std::unique_ptr<mh::DshtAgent<double, 3>> dsht_;
  std::vector<mh::TimedPlane<double, 3>> dsht_rows_;
  std::vector<const mh::Dsht<double, 3>*> dsht_held_;
  // a plan in flight (set_plan_latency)
  TimeNs plan_latency_ns_ = 0;
  bool in_flight_ = false;
  TimeNs plan_start_ns_ = 0;  ///< its input's time, t = 0 of its reference
  TimeNs commit_ns_ = 0;      ///< the first step that may finish it
  Status pending_status_ = Status::Ok;
  Trajectory3 plan_desired_;
  std::vector<mh::Dsht<double, 3>> dsht_copies_;
  std::vector<mh::PredictedObstacle<double, 3>> reported_predictions_;  ///< of a plan finished as the next began
  /// True while a plan in flight owns the estimator (compute_plan() refits it): observations
  /// wait in in_flight_observations_, in order, until the plan is finished.
  bool estimate_in_plan_ = false;
  struct InFlightObservation {
    std::uint32_t id;
    double t;
    Eigen::Vector3d p, v, half_extents, own_p, own_v;
  };
  std::vector<InFlightObservation> in_flight_observations_;
  /// The failure counter of a planner stage.
  std::uint64_t& failures_in(mh::Stage stage) {
    switch (stage) {
      case mh::Stage::Goal: return mh_counters_.failures_goal;
      case mh::Stage::Search: return mh_counters_.failures_search;
      case mh::Stage::Optimize: return mh_counters_.failures_optimize;
    }
    return mh_counters_.failures_optimize;  // not reached: every stage is listed
  }
  /// The plan of replan(), between the observer's hooks.
  Status plan_once(TimeNs now, const model::QuadState& state, const MhPerception& perception) {
    prepare_plan(now, state, perception);
    return finish_plan(planner_->plan(mh_in_, *mh_out_), now, now);
  }
  /// A plan's input at `now`; advances the re-planning clock by whole periods past `now`.
  void prepare_plan(TimeNs now, const model::QuadState& state, const MhPerception& perception) {
    plan_now_ = false;
    while (next_plan_ns_ <= now) next_plan_ns_ += replan_period_ns_;
    if (estimate_in_plan_) {
      input_without_estimate(now, state, perception, mh_in_);  // compute_plan() completes it
    } else {
      mh_input(now, state, perception, mh_in_);
      if (observer_) observer_->on_plan_input(id_, now, mh_in_);
    }
    ++mh_counters_.plans;
  }
  /// A computed plan (status `st`, t = 0 at `start_ns`) takes effect at `now`, if it succeeded
  /// and keeps every DSHT held now; counts its outcome.
  Status finish_plan(Status st, TimeNs start_ns, TimeNs now) {
    const auto& dyn = mh_out_->dynamic;
    mh_counters_.dynamic_obstacles += static_cast<std::uint64_t>(dyn.obstacles);
    mh_counters_.dynamic_considered += static_cast<std::uint64_t>(dyn.obstacles_considered);
    mh_counters_.hypotheses_considered += static_cast<std::uint64_t>(dyn.hypotheses_considered);
    mh_counters_.unseparable += static_cast<std::uint64_t>(dyn.unseparable);
    if (mh_out_->goal_selection.brought_into_sight) ++mh_counters_.goals_in_sight;
    bool accepted = st == Status::Ok;
    if (accepted && dsht_ && dsht_->on_plan_success(mh_out_->reference, start_ns, now) != mh::PlanVerdict::Accepted) {
      accepted = false;
      ++mh_counters_.dsht_rejected;
    }
    if (accepted) {
      mh_counters_.dynamic_rows += static_cast<std::uint64_t>(dyn.rows);
      reference_.curve = mh_out_->reference;
      reference_.start_ns = start_ns;
      if (mh_out_->optimization.soft_used) ++mh_counters_.soft_used;
      if (mh_out_->search.partial) ++mh_counters_.partial;
      if (mh_out_->search.truncated) ++mh_counters_.truncated;
    } else if (st != Status::Ok) {
      ++mh_counters_.failures;
      ++failures_in(mh_out_->failed_stage);
    } else {
      ++mh_counters_.failures;  // DSHT rejection (counted above)
    }
    return_to_robot_ = !accepted && last_plan_reset_;
    return accepted ? Status::Ok : (st == Status::Ok ? Status::Infeasible : st);
  }
  /// The longest plan the optimiser can return (search pieces at the least speed, every duration
  /// rescale), for the DSHT row filter.
  double dsht_max_plan_duration() const {
    const auto& m = params_.mh;
    const double reach = 2.0 * m.planning_radius_m * std::sqrt(3.0);
    double d = std::max(reach / m.min_speed_mps, m.replan_period_s + m.max_pieces * m.min_piece_duration_s);
    for (int k = 0; k < m.max_duration_rescales; ++k) d *= m.duration_rescale_factor;
    return d + m.replan_period_s;
  }
  std::vector<mh::PredictedObstacle<double, 3>> predicted_;
  TimeNs replan_period_ns_ = 0;
  TimeNs next_plan_ns_ = 0;
  bool plan_now_ = false;
  bool last_plan_from_reference_ = false;
  bool last_plan_reset_ = false;   ///< the last plan started from the sensed state by a reference reset
  bool return_to_robot_ = false;   ///< the next plan goes from the reference back to the robot
  Trajectory3 return_desired_;     ///< that plan's desired trajectory: the line from the reference to the robot
  MhCounters mh_counters_;
};

}  // namespace mrnav::robot
