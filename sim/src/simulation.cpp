// The simulation loop (see simulation.hpp and DESIGN §5).
#include "mrnav/sim/simulation.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <variant>

#include <sys/resource.h>

#include "mrnav/comm/messages.hpp"
#include "mrnav/lh/coordinator.hpp"
#include "mrnav/map/static_map.hpp"
#include "mrnav/mh/planner.hpp"
#include "mrnav/mh/recording.hpp"
#include "mrnav/robot/onboard_stack.hpp"
#include "mrnav/sim/channel.hpp"
#include "mrnav/sim/collision.hpp"
#include "mrnav/sim/local_map.hpp"
#include "mrnav/sim/quadrotor_dynamics.hpp"
#include "mrnav/sim/recorder.hpp"
#include "mrnav/sim/run_metrics.hpp"
#include "mrnav/sim/sensing.hpp"
#include "mrnav/sim/worker_pool.hpp"
#include "mrnav/sim/world_prior.hpp"
#include "perception.hpp"

namespace mrnav::sim {
namespace {

using Clock = std::chrono::steady_clock;
using LhMessage = std::variant<comm::TaskAssignment, comm::TaskDone, comm::DeadlockReport, comm::StateReport>;

const char* message_kind(const LhMessage& m) {
  switch (m.index()) {
    case 0: return "assignment";
    case 1: return "task_done";
    case 2: return "deadlock";
    case 3: return "state";
  }
  return "?";
}

double elapsed_us(Clock::time_point since) {
  return std::chrono::duration<double, std::micro>(Clock::now() - since).count();
}

/// Measures the coordinator's planner calls (wall time, for timing.lh_plan_ms only).
class LhTimer : public lh::PlanObserver {
 public:
  explicit LhTimer(LatencyHistogram& h) : h_(h) {}
  void on_plan_begin(int) override { start_ = Clock::now(); }
  void on_plan_end(int, const lh::LongHorizonResult&) override { h_.add(elapsed_us(start_) / 1000.0); }

 private:
  LatencyHistogram& h_;
  Clock::time_point start_;
};

/// With --mh-record, every n-th plan input of each robot goes to the recording file, as the plan
/// starts. The pool then has one thread (see start()), so the file's order is the robots' order.
class PlanInputRecording {
 public:
  PlanInputRecording(const RunOptions& o, const ScenarioParams& sc, bool mh_on)
      : path_(mh_on ? o.mh_record_path : ""),
        every_(o.mh_record_every),
        first_(static_cast<std::uint64_t>(std::max(0, o.mh_record_first))),
        name_(sc.name),
        params_(sc.robot.mh),
        plans_(static_cast<std::size_t>(sc.robots), 0) {
    if (!path_.empty()) std::ofstream(path_, std::ios::trunc);  // a fresh file; records are appended
  }
  bool active() const { return !path_.empty(); }
  void on_plan_input(int robot, TimeNs now, const mh::MediumHorizonInput<double, 3>& in) {
    const std::uint64_t plan_number = plans_[static_cast<std::size_t>(robot)]++;
    if (path_.empty() || every_ <= 0 || plan_number < first_ ||
        (plan_number - first_) % static_cast<std::uint64_t>(every_) != 0)
      return;
    mh::write_plan_input(path_, in, name_ + "_r" + std::to_string(robot) + "_t" + std::to_string(now / 1000000), true,
                         &params_);
    ++recorded_;
  }
  std::uint64_t recorded() const { return recorded_; }

 private:
  std::string path_;
  int every_;
  std::uint64_t first_;
  std::string name_;
  mh::MediumHorizonParams params_;  ///< the robots' planner parameters, as recorded with each input
  std::vector<std::uint64_t> plans_;  ///< per robot, its plans so far
  std::uint64_t recorded_ = 0;
};

/// Times one robot's step stages (wall time, for timing.* only) and passes its plan inputs on to
/// the recording.
class RobotProbe : public robot::StepObserver {
 public:
  RobotProbe(LatencyHistogram& sh_us, PlanInputRecording& recording) : sh_us_(sh_us), recording_(recording) {}
  void on_plan_begin(int) override { plan_start_ = Clock::now(); }
  void on_plan_input(int robot, TimeNs now, const mh::MediumHorizonInput<double, 3>& in) override {
    recording_.on_plan_input(robot, now, in);
  }
  void on_plan_end(int) override { mh_ms = elapsed_us(plan_start_) / 1000.0; }
  void on_control_begin(int) override { control_start_ = Clock::now(); }
  void on_filter_begin(int) override { filter_start_ = Clock::now(); }
  void on_filter_end(int) override { sh_us_.add(elapsed_us(filter_start_)); }
  void on_control_end(int) override { control_us = elapsed_us(control_start_); }
  double mh_ms = 0, control_us = 0;  ///< the latest plan's and control stage's

 private:
  LatencyHistogram& sh_us_;
  PlanInputRecording& recording_;
  Clock::time_point plan_start_, control_start_, filter_start_;
};

/// Measures MH plans: the whole plan() call and its stages (wall time, for timing.mh_* only).
class MhTimer : public mh::PlanObserver {
 public:
  MhTimer(LatencyHistogram& goal, LatencyHistogram& search, LatencyHistogram& opt) : h_{&goal, &search, &opt} {}
  void on_stage_begin(mh::Stage) override { start_ = Clock::now(); }
  void on_stage_end(mh::Stage s, Status) override { h_[static_cast<int>(s)]->add(elapsed_us(start_) / 1000.0); }

 private:
  LatencyHistogram* h_[3];
  Clock::time_point start_;
};

}  // namespace

struct Simulation::Impl {
  ScenarioParams sc;
  RunOptions options;
  robot::Modules modules;
  model::VehicleParams vehicle;
  Rng rng;
  World world;
  map::StaticMap true_map;
  map::StaticMap prior_map;
  PriorWorld prior;                        ///< how prior_map differs from the truth
  map::StaticMap goal_map;                 ///< truth and an imperfect prior together (LH's goals are free in both)
  const map::StaticMap* goals_in = nullptr;  ///< the map LH draws goals free in
  QuadrotorDynamics dynamics;
  DynamicObstacleSet obstacles;
  Perception perception;
  CollisionChecker checker;
  Channel<LhMessage> lh_channel;
  Channel<comm::PlanBroadcast3d> mh_channel;  ///< robot-to-robot plan broadcasts (DSHTs)
  std::unique_ptr<lh::Coordinator> coordinator;
  std::vector<robot::OnboardStack> stacks;
  Recorder recorder;
  RunMetrics metrics;

  // clocks
  TimeNs dt_ns = 0;
  int control_every = 1;
  std::int64_t step = 0;
  TimeNs end_ns = 0;
  TimeNs state_period_ns = 0, obstacle_period_ns = 0;

  // per robot
  std::vector<model::QuadState> states;  ///< robot states read once per control tick
  std::vector<RobotBody> bodies;
  std::vector<robot::ControlTick> last_tick;
  std::vector<Eigen::Vector3d> obstacle_robot_p, obstacle_robot_v;  ///< robot states interactive obstacles react to
  std::vector<int> waiting;  ///< robots whose script start_s has not come yet, by start time
  std::optional<PeerMetrics> peer;
  std::vector<Eigen::Vector3d> peer_p;
  std::int64_t peer_sample_every = 1;  ///< physics steps per peer-metric sample
  bool stopped_early = false;
  int coordinator_id = 0;

  PlanInputRecording recording;
  // One robot's step in a control tick. The robots' steps run on the worker pool, each robot
  // writing only its own stack, surroundings and RobotWork; what the steps produced is logged,
  // sent and counted afterwards in robot order (control_tick), so the log does not depend on the
  // thread count.
  struct RobotWork {
    explicit RobotWork(PlanInputRecording& recording) : probe(h_sh_us, recording) {}
    const robot::TickOutput* out = nullptr;  ///< the robot's output this tick
    LatencyHistogram h_sh_us, h_mh_goal_ms, h_mh_search_ms, h_mh_opt_ms;
    RobotProbe probe;
    MhTimer mh_timer{h_mh_goal_ms, h_mh_search_ms, h_mh_opt_ms};
  };
  std::vector<std::unique_ptr<RobotWork>> work;  ///< per robot; never moved (the timers point into it)
  std::unique_ptr<WorkerPool> pool;

  // scratch
  std::uint64_t mh_scratch_released = 0;
  std::vector<std::size_t> mh_scratch_kept;  ///< per robot, after its latest plan [bytes]
  std::size_t mh_scratch_kept_sum = 0, mh_scratch_kept_max = 0;
  std::uint64_t est_predictions = 0, est_top_correct = 0, est_rotation_fits = 0;
  double est_center_error_sum = 0;
  // Each plan's top-hypothesis prediction of each obstacle kPredictionCheckHorizon_s ahead, scored
  // against where the obstacle really is then (due times are non-decreasing: a FIFO).
  struct PendingPrediction {
    TimeNs due;
    std::uint32_t id;
    Eigen::Vector3d predicted;
  };
  std::deque<PendingPrediction> est_pending;
  LatencyHistogram h_est_error_m;
  std::vector<Contact> contacts;
  std::vector<double> clearances;
  std::vector<comm::TaskAssignment> out;

  // metrics
  std::uint64_t deadlock_reports = 0;
  LatencyHistogram h_lh_ms, h_control_us, h_physics_us, h_collision_us, h_mh_ms;
  LhTimer lh_timer{h_lh_ms};
  double wall_s = 0, cpu_s = 0;

  Impl(const ScenarioParams& s, const RunOptions& o);
  void start();
  void build_prior_map(const std::vector<Eigen::Vector3d>& starts);
  void record_header();
  void run_until(TimeNs t);
  void step_once();
  void deliver(TimeNs now);
  void control_tick(TimeNs now);
  void robot_step(TimeNs now, int i);
  void commit_robot(TimeNs now, int i);
  void commit_reports(TimeNs now, int i, const robot::TickOutput& out);
  void commit_plan(TimeNs now, int i, const robot::TickOutput& out);
  void score_estimator(TimeNs now, int i);
  TimeNs replan_phase(int i) const;
  void check_collisions(TimeNs now);
  void start_waiting_robots(TimeNs now);
  void peer_step(TimeNs now);
  void record_states(TimeNs now);
  void record_obstacles(TimeNs now);
  void send(TimeNs now, int from, int to, LhMessage m);
  void send_assignments(TimeNs now);
  void on_assignment(int robot, const comm::TaskAssignment& a, TimeNs now);
};

namespace {

robot::Modules parse_modules(const std::string& s) { return robot::Modules::parse(s); }

std::string events_path(const RunOptions& o) {
  if (o.out_dir.empty() || !o.write_log) return {};
  std::filesystem::create_directories(o.out_dir);
  return (std::filesystem::path(o.out_dir) / "events.log").string();
}

/// Per robot, the number of tasks after which it expects no new one: its scripted goals (-1: none).
std::vector<int> task_limits(const ScenarioParams& sc) {
  std::vector<int> limits;
  for (const auto& r : sc.script) limits.push_back(static_cast<int>(r.goals.size()));
  return limits;
}

/// The peer metrics of a scripted scenario: each robot's last goal, its start time.
std::optional<PeerMetrics> make_peer_metrics(const ScenarioParams& sc) {
  if (!sc.benchmark.enabled) return std::nullopt;
  std::vector<Eigen::Vector3d> goals;
  std::vector<double> start_s;
  for (const auto& r : sc.script) {
    goals.push_back(r.goals.back());
    start_s.push_back(r.start_s);
  }
  return PeerMetrics(sc.benchmark, std::move(goals), std::move(start_s));
}

map::StaticMap build_true_map(const World& w) {
  const double res = w.static_resolution_m > 0 ? w.static_resolution_m : 0.2;
  return map::StaticMap::from_boxes(w.static_boxes, res);
}

}  // namespace

Simulation::Impl::Impl(const ScenarioParams& s, const RunOptions& o)
    : sc(s),
      options(o),
      modules(parse_modules(s.modules)),
      vehicle(model::preset(s.vehicle)),
      rng(s.seed),
      world(generate_world(s.world, rng.stream("world"))),
      true_map(build_true_map(world)),
      prior_map(true_map.resolution()),
      dynamics(QuadrotorDynamicsParams{}),
      obstacles(world),
      perception(s.sensing, s.robots, true_map, rng.stream("sensing")),
      checker(world.static_boxes.empty() ? nullptr : &true_map.octree(), s.collision),
      lh_channel(s.channel, rng.stream("lh_channel")),
      mh_channel(s.channel, rng.stream("mh_channel")),
      recorder(events_path(o)),
      metrics(s.robots, s.tasks, task_limits(s), s.timing.clearance_cutoff_m, recorder),
      recording(o, s, modules.mh) {
  sc.validate();
  checker.set_static_boxes(true_map.known_boxes());  // box ids of static contacts; exact box distances for clearances
  checker.set_workspace(world.workspace);
  dt_ns = seconds_to_ns(sc.timing.physics_step_s);
  control_every = static_cast<int>(std::llround(sc.timing.control_period_s / sc.timing.physics_step_s));
  end_ns = seconds_to_ns(sc.duration_s);
  state_period_ns = seconds_to_ns(sc.recorder.state_period_s);
  obstacle_period_ns = seconds_to_ns(sc.recorder.obstacle_period_s);
  coordinator_id = sc.robots;
  sc.placement.robot_size_m = vehicle.box_size_m;
  peer = make_peer_metrics(sc);
  peer_sample_every = std::max<std::int64_t>(1, std::llround(sc.benchmark.sample_period_s / sc.timing.physics_step_s));
  start();
}

// The event log's header: the scenario in short, the world's boxes.
void Simulation::Impl::record_header() {
  recorder.comment("mrnav event log v1");
  recorder.comment("scenario " + sc.name);
  recorder.comment("seed " + std::to_string(sc.seed));
  recorder.comment("modules " + modules.to_string());
  recorder.comment("robots " + std::to_string(sc.robots));
  {
    std::ostringstream ws;
    ws.precision(17);
    ws << "workspace " << world.workspace.min.transpose() << " " << world.workspace.max.transpose();
    recorder.comment(ws.str());
    std::ostringstream rs;
    rs.precision(17);
    rs << "robot_size " << vehicle.box_size_m.transpose();
    recorder.comment(rs.str());
    std::ostringstream ts;
    ts.precision(17);
    ts << "tasks " << sc.tasks.goal_tolerance_m << " " << sc.tasks.deadlock_min_s << " " << sc.tasks.deadlock_factor;
    recorder.comment(ts.str());
    if (!sc.script.empty()) {
      std::string limits = "task_limits";
      for (int l : task_limits(sc)) limits += " " + std::to_string(l);
      recorder.comment(limits);
    }
  }
  for (std::size_t i = 0; i < world.static_boxes.size(); ++i) {
    const auto& b = world.static_boxes[i];
    recorder.begin('W').add(static_cast<std::int64_t>(i));
    for (int k = 0; k < 3; ++k) recorder.add(b.min[k]);
    for (int k = 0; k < 3; ++k) recorder.add(b.max[k]);
    recorder.end();
  }
}

void Simulation::Impl::start() {
  const int n = sc.robots;
  record_header();

  validate_script(sc, world);
  std::vector<Eigen::Vector3d> starts;
  if (sc.script.empty()) {
    starts = sample_starts(world, static_cast<std::size_t>(n), sc.placement, rng.stream("placement"));
  } else {
    for (const auto& r : sc.script) starts.push_back(r.start);
  }
  stacks.reserve(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) work.push_back(std::make_unique<RobotWork>(recording));
  // Recording writes plan inputs to one file as the plans run: one thread keeps them in order.
  pool = std::make_unique<WorkerPool>(options.mh_record_path.empty() ? std::min(options.threads, n) : 1);
  states.resize(static_cast<std::size_t>(n));
  bodies.resize(static_cast<std::size_t>(n));
  last_tick.resize(static_cast<std::size_t>(n));
  obstacle_robot_p.resize(static_cast<std::size_t>(n));
  obstacle_robot_v.resize(static_cast<std::size_t>(n));
  mh_scratch_kept.assign(static_cast<std::size_t>(n), 0);
  const model::RotorArray hover = [&] {
    model::RotorArray r{};
    r.fill(model::hover_rotor_speed(vehicle));
    return r;
  }();
  for (int i = 0; i < n; ++i) {
    dynamics.add(vehicle, starts[static_cast<std::size_t>(i)], 0.0);
    dynamics.set_rotor_speeds(i, hover);
    dynamics.set_rotor_commands(i, hover);
    stacks.emplace_back(i, vehicle, sc.robot, modules, sc.timing.control_period_s, dynamics.gravity_mps2());
    robot::OnboardStack& st = stacks.back();
    st.hold(starts[static_cast<std::size_t>(i)], 0);
    st.set_observer(&work[static_cast<std::size_t>(i)]->probe);
    st.set_plan_observer(&work[static_cast<std::size_t>(i)]->mh_timer);
    st.set_replan_phase(replan_phase(i));
    // Stagger the periodic reports so that robots do not all talk in the same tick.
    st.set_first_state_report(seconds_to_ns(sc.robot.state_report_period_s * (1.0 + static_cast<double>(i) / n)));
    st.set_goal_tolerance(sc.tasks.goal_tolerance_m);
    st.reserve(static_cast<std::size_t>(n), obstacles.size());
  }
  lh_channel.reserve(static_cast<std::size_t>(4 * n + 16));

  if (modules.mh && sc.robot.teammates == robot::TeammateMode::Dsht) {
    std::vector<mh::TeamMember<double, 3>> team(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i)
      team[static_cast<std::size_t>(i)] = {starts[static_cast<std::size_t>(i)], vehicle.box_size_m / 2.0};
    for (auto& st : stacks) st.enable_dsht(team, 0);
    mh_channel.reserve(static_cast<std::size_t>(2 * n * n + 16));
  }
  build_prior_map(starts);
  coordinator = std::make_unique<lh::Coordinator>(prior_map, *goals_in, world.workspace, sc.lh, rng.stream("lh"));
  coordinator->set_plan_observer(&lh_timer);
  const map::Box3 robot_box = map::Box3::from_center_size(Eigen::Vector3d::Zero(), vehicle.box_size_m);
  for (int i = 0; i < n; ++i) {
    // A scripted robot with a later start joins the coordinator then (start_waiting_robots).
    if (!sc.script.empty() && sc.script[static_cast<std::size_t>(i)].start_s > 0) {
      waiting.push_back(i);
      continue;
    }
    out.clear();
    coordinator->add_robot(i, robot_box, starts[static_cast<std::size_t>(i)], 0, out,
                           sc.script.empty() ? nullptr : &sc.script[static_cast<std::size_t>(i)].goals);
    send_assignments(0);
  }
  std::stable_sort(waiting.begin(), waiting.end(), [&](int a, int b) {
    return sc.script[static_cast<std::size_t>(a)].start_s < sc.script[static_cast<std::size_t>(b)].start_s;
  });
  record_states(0);
  if (obstacle_period_ns > 0) record_obstacles(0);
}

// LH's prior map: the truth, an imperfect copy of it (world.prior), or nothing (the LH ablation).
// With an imperfect prior LH draws goals free in the truth and the prior together, so that a goal
// is reachable and LH can plan to it; extra boxes keep clear of the starts and scripted goals.
void Simulation::Impl::build_prior_map(const std::vector<Eigen::Vector3d>& starts) {
  goals_in = &true_map;
  if (!modules.lh) return;
  if (sc.world.prior.perfect()) {
    prior_map = true_map;
    return;
  }
  prior = make_prior_world(sc.world, world, prior_keep_clear(sc, vehicle.box_size_m, starts), rng.stream("world"));
  prior_map = map::StaticMap::from_boxes(prior.boxes, true_map.resolution());
  std::vector<Box3> both = world.static_boxes;
  both.insert(both.end(), prior.boxes.begin(), prior.boxes.end());
  goal_map = map::StaticMap::from_boxes(both, true_map.resolution());
  goals_in = &goal_map;
  recorder.comment("prior missing " + std::to_string(prior.missing.size()) + " moved " +
                   std::to_string(prior.moved.size()) + " extra " + std::to_string(prior.extra));
}

// The first MH planning instant of robot i (timing.mh_phase_slots).
TimeNs Simulation::Impl::replan_phase(int i) const {
  const double period = sc.robot.mh.replan_period_s;
  const int slots = sc.timing.mh_phase_slots;
  if (slots == 0) return seconds_to_ns(period * static_cast<double>(i) / sc.robots);
  return seconds_to_ns(period * static_cast<double>(i % slots) / slots);
}

void Simulation::Impl::send(TimeNs now, int from, int to, LhMessage m) {
  const char* kind = message_kind(m);
  const SendFate fate = lh_channel.send(now, from, to, std::move(m));
  if (sc.recorder.messages)
    recorder.begin('M').add(now).add(kind).add(from).add(to).add(to_string(fate)).end();
}

void Simulation::Impl::send_assignments(TimeNs now) {
  for (auto& a : out) send(now, coordinator_id, a.robot, a);
  out.clear();
}

void Simulation::Impl::on_assignment(int robot, const comm::TaskAssignment& a, TimeNs now) {
  auto& stack = stacks[static_cast<std::size_t>(robot)];
  const comm::TaskId previous_task = stack.task_id();
  if (!stack.accept(a, now)) return;
  recorder.begin('P').add(now).add(robot).add("lh").add("accepted").add(static_cast<std::int64_t>(a.task_id))
      .add(static_cast<std::int64_t>(a.plan_id)).add(a.desired_trajectory.duration()).end();
  if (a.task_id != previous_task) {
    // A task runs from LH's assignment (the plan's start time) to the arrival.
    metrics.task_assigned(now, robot, static_cast<int>(a.task_id), a.start_time, a.desired_trajectory.duration(),
                          a.goal);
  }
}

void Simulation::Impl::deliver(TimeNs now) {
  while (auto e = mh_channel.pop_due(now)) stacks[static_cast<std::size_t>(e->to)].on_plan_message(e->message, now);
  while (auto e = lh_channel.pop_due(now)) {
    if (e->to == coordinator_id) {
      out.clear();
      std::visit(
          [&](const auto& m) {
            using M = std::decay_t<decltype(m)>;
            if constexpr (!std::is_same_v<M, comm::TaskAssignment>) coordinator->handle(m, now, out);
          },
          e->message);
      send_assignments(now);
    } else if (const auto* a = std::get_if<comm::TaskAssignment>(&e->message)) {
      on_assignment(e->to, *a, now);
    }
  }
}

// A control tick in two passes. Every robot's step — its side of the LH protocol, sensing, MH,
// SH and the controller — on the worker pool: it reads the tick's shared inputs (states,
// obstacles, maps) and writes only the robot's stack, surroundings and output. Then, in robot
// order, what each step produced goes to the log, the channels and the metrics: the log is the
// one a single thread writes robot by robot.
void Simulation::Impl::control_tick(TimeNs now) {
  const int n = sc.robots;
  if (!waiting.empty()) start_waiting_robots(now);
  for (int i = 0; i < n; ++i) states[static_cast<std::size_t>(i)] = dynamics.state(i);
  perception.begin_tick(states, vehicle.box_size_m, obstacles);
  auto task = [this, now](std::size_t i) { robot_step(now, static_cast<int>(i)); };
  // Without two MH plans in the tick the robots' steps are a few microseconds each, less than
  // waking the workers costs: they run on this thread (the result is the same either way).
  int plans = 0;
  for (const auto& stack : stacks) plans += stack.replan_due(now) ? 1 : 0;
  if (plans >= 2) {
    pool->run(static_cast<std::size_t>(n), task);
  } else {
    for (int i = 0; i < n; ++i) task(static_cast<std::size_t>(i));
  }
  for (int i = 0; i < n; ++i) commit_robot(now, i);
}

// Robot i's step (runs on the pool).
void Simulation::Impl::robot_step(TimeNs now, int i) {
  const auto iu = static_cast<std::size_t>(i);
  robot::TickInput in;
  in.now = now;
  in.state = states[iu];
  in.surroundings = &perception.of(i);
  in.workspace = world.workspace;
  work[iu]->out = &stacks[iu].step(in);
}

// The ordered part of robot i's tick: its reports to the coordinator, then its plan's outcome,
// then its rotor commands.
void Simulation::Impl::commit_robot(TimeNs now, int i) {
  const auto iu = static_cast<std::size_t>(i);
  RobotWork& w = *work[iu];
  const robot::TickOutput& out = *w.out;
  commit_reports(now, i, out);
  if (out.planned) commit_plan(now, i, out);
  h_control_us.add(w.probe.control_us);
  last_tick[iu] = out.control;
  dynamics.set_rotor_commands(i, out.control.output.rotor_speed_cmd);
}

// Robot side of the LH protocol: arrival, deadlock and state reports to the coordinator.
void Simulation::Impl::commit_reports(TimeNs now, int i, const robot::TickOutput& out) {
  if (out.arrived) metrics.task_reached(now, i, static_cast<int>(out.task_done->task_id), out.task_done->position);
  if (out.task_done) send(now, i, coordinator_id, *out.task_done);
  if (out.deadlock) {
    ++deadlock_reports;
    recorder.begin('P').add(now).add(i).add("robot").add("deadlock_report")
        .add(static_cast<std::int64_t>(out.deadlock->task_id)).add(static_cast<std::int64_t>(out.deadlock->plan_id)).end();
    send(now, i, coordinator_id, *out.deadlock);
  }
  if (out.state_report) send(now, i, coordinator_id, *out.state_report);
}

// An MH plan's outcome: metrics, estimator scoring, a failure record, the broadcast.
void Simulation::Impl::commit_plan(TimeNs now, int i, const robot::TickOutput& out) {
  const auto iu = static_cast<std::size_t>(i);
  h_mh_ms.add(work[iu]->probe.mh_ms);
  metrics.mh_plan(now, i, out.plan_status == Status::Ok);
  if (out.plan) {
    mh_scratch_released += static_cast<std::uint64_t>(out.plan->scratch_released);
    auto& kept = mh_scratch_kept[iu];
    mh_scratch_kept_sum += out.plan->scratch_kept_bytes - kept;
    kept = out.plan->scratch_kept_bytes;
    mh_scratch_kept_max = std::max(mh_scratch_kept_max, mh_scratch_kept_sum);
  }
  score_estimator(now, i);
  if (out.plan_status != Status::Ok) {
    const char* stage = out.plan->status == Status::Ok ? "dsht_check" : mh::to_string(out.plan->failed_stage);
    recorder.begin('P').add(now).add(i).add("mh").add("failed").add(stage).add(to_string(out.plan_status)).end();
  }
  if (out.send_plan)
    for (int j = 0; j < sc.robots; ++j)
      if (j != i) mh_channel.send(now, i, j, out.plan_message);
}

// Estimator accuracy against the simulator's ground truth (the robot never reads it).
void Simulation::Impl::score_estimator(TimeNs now, int i) {
  for (const auto& o : stacks[static_cast<std::size_t>(i)].predicted_obstacles()) {
    if (o.num_hypotheses == 0 || o.id >= obstacles.size()) continue;
    int top = 0;
    for (int h = 1; h < o.num_hypotheses; ++h)
      if (o.hypotheses[static_cast<std::size_t>(h)].probability > o.hypotheses[static_cast<std::size_t>(top)].probability) top = h;
    const auto& guess = o.hypotheses[static_cast<std::size_t>(top)].model;
    const auto& truth = obstacles.behavior(o.id);
    // A scripted motion has no true hypothesis to name: only its position prediction is scored.
    const bool modelled = obstacles.has_behavior_model(o.id);
    est_predictions += modelled;
    if (modelled && guess.movement.kind == truth.movement.kind && guess.interaction.kind == truth.interaction.kind) ++est_top_correct;
    // The same model rolled forward with the robot held where it is (what the model predicts for
    // a hovering robot; exact for the non-interactive ones).
    est_pending.push_back({now + seconds_to_ns(kPredictionCheckHorizon_s), o.id,
                           guess.rollout(o.position, kPredictionCheckHorizon_s)});
    if (modelled && guess.movement.kind == mh::MovementKind::Rotation && truth.movement.kind == mh::MovementKind::Rotation) {
      ++est_rotation_fits;
      est_center_error_sum += (guess.movement.center - truth.movement.center).head<2>().norm();
    }
  }
}

void Simulation::Impl::check_collisions(TimeNs now) {
  const int n = sc.robots;
  for (int i = 0; i < n; ++i) {
    const model::QuadState s = dynamics.state(i);
    bodies[static_cast<std::size_t>(i)] = RobotBody{s.p, s.rotation(), vehicle.box_size_m};
  }
  const auto t0 = Clock::now();
  checker.check(bodies, obstacles.boxes(), contacts);
  h_collision_us.add(elapsed_us(t0));
  metrics.contacts(now, contacts, bodies);
  if (step % sc.timing.clearance_every_steps == 0) {
    checker.clearances(bodies, obstacles.boxes(), sc.timing.clearance_cutoff_m, clearances);
    metrics.clearances(clearances);
  }
}

// Scripted robots whose start time has come get their first goal from the coordinator, from
// where they are (they have hovered at their starts).
void Simulation::Impl::start_waiting_robots(TimeNs now) {
  const map::Box3 robot_box = map::Box3::from_center_size(Eigen::Vector3d::Zero(), vehicle.box_size_m);
  std::size_t started = 0;
  for (; started < waiting.size(); ++started) {
    const int i = waiting[started];
    const auto& r = sc.script[static_cast<std::size_t>(i)];
    if (seconds_to_ns(r.start_s) > now) break;
    out.clear();
    coordinator->add_robot(i, robot_box, dynamics.state(i).p, now, out, &r.goals);
    send_assignments(now);
  }
  waiting.erase(waiting.begin(), waiting.begin() + static_cast<std::ptrdiff_t>(started));
}

// The peer metrics' checks: separation and arrival every physics step, the samples at their period.
void Simulation::Impl::peer_step(TimeNs now) {
  peer_p.resize(static_cast<std::size_t>(sc.robots));
  const bool sample = step % peer_sample_every == 0;
  for (int i = 0; i < sc.robots; ++i) {
    const model::QuadState q = dynamics.state(i);
    peer_p[static_cast<std::size_t>(i)] = q.p;
    if (sample) peer->sample(now, i, q.p, q.v);
  }
  peer->positions(now, peer_p);
  if (sc.benchmark.stop_when_arrived && peer->all_arrived() && !stopped_early) {
    stopped_early = true;
    end_ns = now;
  }
}

void Simulation::Impl::record_states(TimeNs now) {
  for (int i = 0; i < sc.robots; ++i) {
    const model::QuadState s = dynamics.state(i);
    const auto& tick = last_tick[static_cast<std::size_t>(i)];
    recorder.begin('S').add(now).add(i);
    for (int k = 0; k < 3; ++k) recorder.add(s.p[k]);
    for (int k = 0; k < 3; ++k) recorder.add(s.v[k]);
    recorder.add(s.q.w()).add(s.q.x()).add(s.q.y()).add(s.q.z());
    for (int k = 0; k < 3; ++k) recorder.add(tick.desired_acceleration[k]);
    for (int k = 0; k < 3; ++k) recorder.add(tick.safe_acceleration[k]);
    recorder.end();
  }
}

void Simulation::Impl::record_obstacles(TimeNs now) {
  const auto& boxes = obstacles.boxes();
  for (std::size_t j = 0; j < boxes.size(); ++j) {
    const Eigen::Vector3d c = boxes[j].center(), sz = boxes[j].size();
    recorder.begin('O').add(now).add(static_cast<std::int64_t>(j));
    for (int k = 0; k < 3; ++k) recorder.add(c[k]);
    for (int k = 0; k < 3; ++k) recorder.add(sz[k]);
    recorder.end();
  }
}

void Simulation::Impl::step_once() {
  const TimeNs now = step * dt_ns;
  deliver(now);
  if (step % control_every == 0) control_tick(now);
  const auto t0 = Clock::now();
  // Interactive obstacles react to the robots' states at the step's start.
  const bool interactive = obstacles.any_interactive();
  if (interactive)
    for (int i = 0; i < sc.robots; ++i) {
      const model::QuadState q = dynamics.state(i);
      obstacle_robot_p[static_cast<std::size_t>(i)] = q.p;
      obstacle_robot_v[static_cast<std::size_t>(i)] = q.v;
    }
  dynamics.step(sc.timing.physics_step_s);
  if (interactive) obstacles.step(sc.timing.physics_step_s, obstacle_robot_p, obstacle_robot_v);
  else obstacles.step(sc.timing.physics_step_s);
  if (sc.timing.ideal_tracking) {
    const TimeNs t = (step + 1) * dt_ns;
    for (int i = 0; i < sc.robots; ++i) {
      const auto& ref = stacks[static_cast<std::size_t>(i)].reference();
      model::QuadState q;
      q.p = ref.curve.eval(ref.local_time(t), 0);
      q.v = ref.curve.eval(ref.local_time(t), 1);
      dynamics.set_state(i, q);
    }
  }
  h_physics_us.add(elapsed_us(t0));
  ++step;
  const TimeNs after = step * dt_ns;
  if (step % sc.timing.collision_every_steps == 0) check_collisions(after);
  if (peer) peer_step(after);
  if (after % state_period_ns == 0) record_states(after);
  while (!est_pending.empty() && est_pending.front().due <= after) {
    const PendingPrediction& e = est_pending.front();
    h_est_error_m.add((e.predicted - obstacles.positions()[e.id]).norm());
    est_pending.pop_front();
  }
  if (obstacle_period_ns > 0 && after % obstacle_period_ns == 0) record_obstacles(after);
}

void Simulation::Impl::run_until(TimeNs t) {
  const auto t0 = Clock::now();
  const double cpu0 = process_cpu_s();
  // end_ns may move earlier while stepping (benchmark.stop_when_arrived).
  while (step * dt_ns < std::min(t, end_ns)) step_once();
  if (step * dt_ns >= end_ns) metrics.finish(step * dt_ns);
  recorder.flush();
  wall_s += std::chrono::duration<double>(Clock::now() - t0).count();
  cpu_s += process_cpu_s() - cpu0;
}

// ---- Simulation -------------------------------------------------------------------------------

Simulation::Simulation(const ScenarioParams& scenario, const RunOptions& options)
    : impl_(std::make_unique<Impl>(scenario, options)) {}
Simulation::~Simulation() = default;

void Simulation::run_until(TimeNs t) { impl_->run_until(t); }
TimeNs Simulation::now() const { return impl_->step * impl_->dt_ns; }
TimeNs Simulation::end_time() const { return impl_->end_ns; }
const ScenarioParams& Simulation::scenario() const { return impl_->sc; }
const World& Simulation::world() const { return impl_->world; }
int Simulation::num_robots() const { return impl_->sc.robots; }
model::QuadState Simulation::robot_state(int i) const { return impl_->dynamics.state(i); }
bool Simulation::finished() const { return impl_->metrics.finished(); }
const TaskBook& Simulation::task_book() const { return impl_->metrics.task_book(); }
double Simulation::min_clearance_m() const { return impl_->metrics.min_clearance_m(); }
std::string Simulation::log_hash() const { return impl_->recorder.hash_hex(); }

namespace {

TimingStats timing_of(const LatencyHistogram& h) {
  return TimingStats{h.quantile(0.5), h.quantile(0.99), h.max(), h.mean(), h.count()};
}

MessageCounts message_counts(const ChannelStats& c) { return {c.sent, c.dropped, c.delivered, c.reordered}; }

ShSummary sh_summary(const std::vector<robot::OnboardStack>& stacks) {
  ShSummary s;
  for (const auto& st : stacks) {
    const auto& c = st.filter().counters();
    s.calls += c.calls;
    s.interventions += c.interventions;
    s.infeasible += c.infeasible;
    s.fallbacks += c.fallbacks();
    s.braking += c.braking;
    s.least_violation += c.least_violation;
    s.pinch_escapes += c.pinch_escapes;
    s.intervention_max_mps2 = std::max(s.intervention_max_mps2, c.intervention_max_mps2);
    s.intervention_mean_mps2 += c.intervention_sum_mps2;
  }
  if (s.calls) s.intervention_mean_mps2 /= static_cast<double>(s.calls);
  return s;
}

/// The planners' counters summed over the robots.
void add_mh_counters(const std::vector<robot::OnboardStack>& stacks, MhSummary& s) {
  for (const auto& st : stacks) {
    const auto& c = st.mh_counters();
    s.plans += c.plans;
    s.failures += c.failures;
    s.failures_goal += c.failures_by_stage[0];
    s.failures_search += c.failures_by_stage[1];
    s.failures_optimize += c.failures_by_stage[2];
    s.soft_used += c.soft_used;
    s.partial += c.partial;
    s.truncated += c.truncated;
    s.dynamic_obstacles += c.dynamic_obstacles;
    s.dynamic_considered += c.dynamic_considered;
    s.hypotheses_considered += c.hypotheses_considered;
    s.dynamic_rows += c.dynamic_rows;
    s.unseparable_windows += c.unseparable;
    s.dsht_rejected += c.dsht_rejected;
    s.reference_resets += c.reference_resets;
    if (const auto* a = st.dsht_agent()) {
      const auto& d = a->counters();
      s.dsht_rows += d.timed_planes;
      s.pruned += d.pruned + d.released;
      s.dsht_not_formed += d.not_formed;
    }
  }
}

MapSummary map_summary(const World& world, const map::StaticMap& prior_map, const PriorWorld& prior,
                       const std::vector<LocalMap>& local_maps) {
  MapSummary s;
  s.true_boxes = world.static_boxes.size();
  s.prior_boxes = prior_map.known_boxes().size();
  s.prior_missing = prior.missing.size();
  s.prior_moved = prior.moved.size();
  s.prior_extra = prior.extra;
  if (local_maps.empty()) return s;
  s.local_boxes_min = std::numeric_limits<std::uint64_t>::max();
  for (const auto& m : local_maps) {
    s.local_boxes_min = std::min<std::uint64_t>(s.local_boxes_min, m.size());
    s.local_boxes_max = std::max<std::uint64_t>(s.local_boxes_max, m.size());
    s.local_boxes_mean += static_cast<double>(m.size());
    s.sensings += m.sensings();
  }
  s.local_boxes_mean /= static_cast<double>(local_maps.size());
  if (s.true_boxes) s.local_known_share = s.local_boxes_mean / static_cast<double>(s.true_boxes);
  return s;
}

}  // namespace

RunSummary Simulation::summary() const {
  const Impl& m = *impl_;
  RunSummary s;
  s.scenario = m.sc.name;
  s.seed = m.sc.seed;
  s.modules = m.modules.to_string();
  s.sim_time_s = ns_to_seconds(now());
  s.wall_time_s = m.wall_s;
  s.real_time_factor = m.wall_s > 0 ? s.sim_time_s / m.wall_s : 0.0;
  m.metrics.fill(now(), s);
  if (m.peer) s.benchmark = m.peer->summary(m.stopped_early);
  s.log_hash = m.recorder.hash_hex();
  s.log_lines = m.recorder.lines();
  LatencyHistogram sh_us, goal_ms, search_ms, opt_ms;
  for (int i = 0; i < m.sc.robots; ++i) {
    const auto& w = *m.work[static_cast<std::size_t>(i)];
    sh_us.merge(w.h_sh_us);
    goal_ms.merge(w.h_mh_goal_ms);
    search_ms.merge(w.h_mh_search_ms);
    opt_ms.merge(w.h_mh_opt_ms);
  }
  s.timing = {timing_of(m.h_lh_ms),      timing_of(sh_us),            timing_of(m.h_control_us),
              timing_of(m.h_physics_us), timing_of(m.h_collision_us), timing_of(m.h_mh_ms),
              timing_of(goal_ms),        timing_of(search_ms),        timing_of(opt_ms)};
  s.threads = m.pool->threads();
  s.cpu_time_s = m.cpu_s;
  s.messages = message_counts(m.lh_channel.stats());
  s.sh = sh_summary(m.stacks);
  add_mh_counters(m.stacks, s.mh);
  s.mh.messages = message_counts(m.mh_channel.stats());
  s.mh.recorded = m.recording.recorded();
  s.mh.scratch = {m.mh_scratch_released, static_cast<double>(m.mh_scratch_kept_sum) / (1024.0 * 1024.0),
                  static_cast<double>(m.mh_scratch_kept_max) / (1024.0 * 1024.0)};
  EstimationSummary& e = s.mh.estimation;
  e.predictions = m.est_predictions;
  e.top_hypothesis_correct = m.est_top_correct;
  e.top_hypothesis_accuracy = m.est_predictions ? static_cast<double>(m.est_top_correct) / static_cast<double>(m.est_predictions) : 0.0;
  e.rotation_fits = m.est_rotation_fits;
  e.rotation_center_error_mean_m = m.est_rotation_fits ? m.est_center_error_sum / static_cast<double>(m.est_rotation_fits) : 0.0;
  e.prediction_errors = m.h_est_error_m.count();
  e.prediction_error_mean_m = m.h_est_error_m.mean();
  e.prediction_error_p50_m = m.h_est_error_m.quantile(0.5);
  e.prediction_error_p95_m = m.h_est_error_m.quantile(0.95);
  const auto& ls = m.coordinator->stats();
  s.lh = {ls.tasks_assigned, ls.replans, ls.replan_failures, ls.goals_changed_on_deadlock, ls.plan_failures,
          ls.resends, m.deadlock_reports};
  const auto& local_maps = m.perception.local_maps();
  s.maps = map_summary(m.world, m.prior_map, m.prior, local_maps);
  s.maps.mh_unknown_boxes = m.perception.mh_unknown_boxes();
  for (auto& r : s.per_robot)
    if (r.robot >= 0 && r.robot < static_cast<int>(local_maps.size()))
      r.local_boxes = local_maps[static_cast<std::size_t>(r.robot)].size();
  s.peak_rss_mb = peak_rss_mb();
  return s;
}

double process_cpu_s() {
  struct rusage ru {};
  if (getrusage(RUSAGE_SELF, &ru) != 0) return 0.0;
  auto sec = [](const timeval& t) { return static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_usec); };
  return sec(ru.ru_utime) + sec(ru.ru_stime);
}

namespace {

/// A "Key:   N kB" line of /proc/self/status in MB (0 if absent).
double proc_status_mb(const std::string& key) {
  std::ifstream f("/proc/self/status");
  std::string line;
  while (std::getline(f, line)) {
    if (line.rfind(key, 0) == 0) {
      std::istringstream is(line.substr(key.size()));
      double kb = 0;
      is >> kb;
      return kb / 1024.0;
    }
  }
  return 0.0;
}

}  // namespace

double peak_rss_mb() { return proc_status_mb("VmHWM:"); }
double current_rss_mb() { return proc_status_mb("VmRSS:"); }

}  // namespace mrnav::sim
