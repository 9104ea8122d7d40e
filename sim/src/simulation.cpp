// The simulation loop (see simulation.hpp and DESIGN §5). Impl owns the world, the robots and
// the simulator's parts, and calls them in a fixed order every step:
//   perception.hpp     what each robot is handed at a tick (sensor sweeps, local maps)
//   lh_link.hpp        the coordinator, the robot <-> LH channel and the protocol's messages
//   recording.hpp      the event log's header, state and obstacle records; MH plan inputs
//   run_metrics.hpp    tasks, collision episodes, failure streaks, clearances (logged)
//   stack_metrics.hpp  module timings, MH scratch memory, the estimator against the truth
//   run_summary.hpp    the summary's sums over the robots and the maps
#include "mrnav/sim/simulation.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <optional>

#include "mrnav/comm/plan_messages.hpp"
#include "mrnav/map/static_map.hpp"
#include "mrnav/robot/onboard_stack.hpp"
#include "mrnav/sim/channel.hpp"
#include "mrnav/sim/collision.hpp"
#include "mrnav/sim/peer_metrics.hpp"
#include "mrnav/sim/quadrotor_dynamics.hpp"
#include "mrnav/sim/recorder.hpp"
#include "mrnav/sim/run_metrics.hpp"
#include "mrnav/sim/job_queue.hpp"
#include "mrnav/sim/worker_pool.hpp"
#include "mrnav/sim/world_prior.hpp"
#include "lh_link.hpp"
#include "perception.hpp"
#include "recording.hpp"
#include "run_summary.hpp"
#include "stack_metrics.hpp"

namespace mrnav::sim {
namespace {

std::string events_path(const RunOptions& o) {
  if (o.out_dir.empty() || !o.write_log) return {};
  std::filesystem::create_directories(o.out_dir);
  return (std::filesystem::path(o.out_dir) / "events.log").string();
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

/// The loop's clocks: the physics steps and the periods of what happens on them.
struct Clocks {
  Clocks() = default;
  explicit Clocks(const ScenarioParams& sc)
      : dt_ns(seconds_to_ns(sc.timing.physics_step_s)),
        control_every(static_cast<int>(std::llround(sc.timing.control_period_s / sc.timing.physics_step_s))),
        end_ns(seconds_to_ns(sc.duration_s)),
        state_period_ns(seconds_to_ns(sc.recorder.state_period_s)),
        obstacle_period_ns(seconds_to_ns(sc.recorder.obstacle_period_s)) {}
  TimeNs now() const { return step * dt_ns; }

  TimeNs dt_ns = 0;           ///< one physics step
  int control_every = 1;      ///< physics steps per control tick
  std::int64_t step = 0;      ///< physics steps done
  TimeNs end_ns = 0;          ///< the run's end (benchmark.stop_when_arrived may move it earlier)
  TimeNs state_period_ns = 0, obstacle_period_ns = 0;  ///< S and O records
};

struct Simulation::Impl {
  ScenarioParams sc;
  RunOptions options;
  robot::Modules modules;
  model::VehicleParams vehicle;
  Rng rng;
  World world;
  map::StaticMap true_map;
  map::StaticMap prior_map;
  PriorWorld prior;                          ///< how prior_map differs from the truth
  map::StaticMap goal_map;                   ///< truth and an imperfect prior together (LH's goals are free in both)
  const map::StaticMap* goals_in = nullptr;  ///< the map LH draws goals free in
  QuadrotorDynamics dynamics;
  DynamicObstacleSet obstacles;
  CollisionChecker checker;
  Recorder recorder;
  RunMetrics metrics;
  PlanInputRecording recording;
  StackMetrics stack_metrics;
  Perception perception;
  LhLink lh;
  Channel<comm::PlanBroadcast3d> mh_channel;  ///< robot-to-robot plan broadcasts (DSHTs)
  std::vector<robot::OnboardStack> stacks;
  std::unique_ptr<WorkerPool> pool;
  std::unique_ptr<JobQueue> plan_jobs;  ///< the MH plans in flight (timing.mh_latency_s > 0), else null

  Clocks clock;

  // per robot
  std::vector<model::QuadState> states;             ///< robot states read once per control tick
  std::vector<const robot::TickOutput*> outputs;    ///< each robot's output of the tick, written by its step only
  std::vector<robot::ControlTick> last_tick;        ///< for the S records
  std::vector<RobotBody> bodies;
  std::vector<Eigen::Vector3d> obstacle_robot_p, obstacle_robot_v;  ///< robot states interactive obstacles react to
  std::vector<Contact> contacts;
  std::vector<double> clearances;

  // peer metrics (scripted benchmarks)
  std::optional<PeerMetrics> peer;
  std::vector<Eigen::Vector3d> peer_p;
  std::int64_t peer_sample_every = 1;  ///< physics steps per peer-metric sample
  bool stopped_early = false;

  double wall_s = 0, cpu_s = 0;

  Impl(const ScenarioParams& s, const RunOptions& o);
  void start();
  std::vector<Eigen::Vector3d> robot_starts();
  void add_robots(const std::vector<Eigen::Vector3d>& starts);
  void build_prior_map(const std::vector<Eigen::Vector3d>& starts);
  TimeNs replan_phase(int i) const;
  void run_until(TimeNs t);
  void step_once();
  void deliver(TimeNs now);
  void on_assignment(int robot, const comm::TaskAssignment& a, TimeNs now);
  void control_tick(TimeNs now);
  void robot_step(TimeNs now, int i);
  void commit_robot(TimeNs now, int i);
  void commit_plan(TimeNs now, int i, const robot::TickOutput& out);
  void advance_physics();
  void check_collisions(TimeNs now);
  void peer_step(TimeNs now);
};

Simulation::Impl::Impl(const ScenarioParams& s, const RunOptions& o)
    : sc(s),
      options(o),
      modules(robot::Modules::parse(s.modules)),
      vehicle(model::preset(s.vehicle)),
      rng(s.seed),
      world(generate_world(s.world, rng.stream("world"))),
      true_map(build_true_map(world)),
      prior_map(true_map.resolution()),
      dynamics(QuadrotorDynamicsParams{}),
      obstacles(world),
      checker(world.static_boxes.empty() ? nullptr : &true_map.octree(), s.collision),
      recorder(events_path(o)),
      metrics(s.robots, s.tasks, task_limits(s), s.timing.clearance_cutoff_m, recorder),
      recording(o, s, modules.mh),
      stack_metrics(s.robots, recording),
      perception(s.sensing, s.robots, true_map, rng.stream("sensing")),
      lh(sc, rng.stream("lh_channel"), recorder),
      mh_channel(s.channel, rng.stream("mh_channel")) {
  sc.validate();
  checker.set_static_boxes(true_map.known_boxes());  // box ids of static contacts; exact box distances for clearances
  checker.set_workspace(world.workspace);
  clock = Clocks(sc);
  sc.placement.robot_size_m = vehicle.box_size_m;
  peer = make_peer_metrics(sc);
  peer_sample_every = std::max<std::int64_t>(1, std::llround(sc.benchmark.sample_period_s / sc.timing.physics_step_s));
  start();
}

void Simulation::Impl::start() {
  const auto n = static_cast<std::size_t>(sc.robots);
  record_header(recorder, sc, modules, world, vehicle);
  validate_script(sc, world);
  const std::vector<Eigen::Vector3d> starts = robot_starts();
  // Recording writes plan inputs to one file as the plans run: one thread keeps them in order.
  const int threads = options.mh_record_path.empty() ? std::min(options.threads, sc.robots) : 1;
  // With a planning time the threads compute the plans in flight; a tick's steps are then cheap
  // and run on this thread.
  const bool latency = sc.timing.mh_latency_s > 0.0 && modules.mh;
  pool = std::make_unique<WorkerPool>(latency ? 1 : threads);
  if (latency)
    plan_jobs = std::make_unique<JobQueue>(threads, n, [this](std::size_t i) { stacks[i].compute_plan(); });
  states.resize(n);
  outputs.assign(n, nullptr);
  bodies.resize(n);
  last_tick.resize(n);
  obstacle_robot_p.resize(n);
  obstacle_robot_v.resize(n);
  add_robots(starts);
  build_prior_map(starts);
  lh.start(prior_map, *goals_in, world.workspace, rng.stream("lh"), &stack_metrics.lh_observer(), starts,
           vehicle.box_size_m);
  record_states(recorder, 0, dynamics, last_tick);
  if (clock.obstacle_period_ns > 0) record_obstacles(recorder, 0, obstacles);
}

std::vector<Eigen::Vector3d> Simulation::Impl::robot_starts() {
  if (sc.script.empty())
    return sample_starts(world, static_cast<std::size_t>(sc.robots), sc.placement, rng.stream("placement"));
  std::vector<Eigen::Vector3d> starts;
  for (const auto& r : sc.script) starts.push_back(r.start);
  return starts;
}

// The robots' bodies hovering at their starts and their stacks holding station there; with
// DSHTs, the team's first DSHTs between the start boxes.
void Simulation::Impl::add_robots(const std::vector<Eigen::Vector3d>& starts) {
  const int n = sc.robots;
  stacks.reserve(static_cast<std::size_t>(n));
  model::RotorArray hover{};
  hover.fill(model::hover_rotor_speed(vehicle));
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d& p = starts[static_cast<std::size_t>(i)];
    dynamics.add(vehicle, p, 0.0);
    dynamics.set_rotor_speeds(i, hover);
    dynamics.set_rotor_commands(i, hover);
    robot::OnboardStack& st = stacks.emplace_back(i, vehicle, sc.robot, modules, sc.timing.control_period_s,
                                                  dynamics.gravity_mps2());
    st.hold(p, 0);
    stack_metrics.attach(st);
    st.set_replan_phase(replan_phase(i));
    st.set_plan_latency(seconds_to_ns(sc.timing.mh_latency_s));
    // Stagger the periodic reports so that robots do not all talk in the same tick.
    st.set_first_state_report(seconds_to_ns(sc.robot.state_report_period_s * (1.0 + static_cast<double>(i) / n)));
    st.set_goal_tolerance(sc.tasks.goal_tolerance_m);
    st.set_sensor_noise(sc.sensing.position_noise_std_m, sc.sensing.velocity_noise_std_mps);
    st.reserve(static_cast<std::size_t>(n), obstacles.size());
  }
  if (modules.mh && sc.robot.teammates == robot::TeammateMode::Dsht) {
    std::vector<mh::TeamMember<double, 3>> team(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) team[static_cast<std::size_t>(i)] = {starts[static_cast<std::size_t>(i)], vehicle.box_size_m / 2.0};
    for (auto& st : stacks) st.enable_dsht(team, 0);
    mh_channel.reserve(static_cast<std::size_t>(2 * n * n + 16));
  }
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
  record_prior(recorder, prior);
}

// The first MH planning instant of robot i (timing.mh_phase_slots).
TimeNs Simulation::Impl::replan_phase(int i) const {
  const double period = sc.robot.mh.replan_period_s;
  const int slots = sc.timing.mh_phase_slots;
  if (slots == 0) return seconds_to_ns(period * static_cast<double>(i) / sc.robots);
  return seconds_to_ns(period * static_cast<double>(i % slots) / slots);
}

void Simulation::Impl::deliver(TimeNs now) {
  while (auto e = mh_channel.pop_due(now)) stacks[static_cast<std::size_t>(e->to)].on_plan_message(e->message, now);
  lh.deliver(now, [&](int robot, const comm::TaskAssignment& a) { on_assignment(robot, a, now); });
}

void Simulation::Impl::on_assignment(int robot, const comm::TaskAssignment& a, TimeNs now) {
  auto& stack = stacks[static_cast<std::size_t>(robot)];
  const comm::TaskId previous_task = stack.task_id();
  if (!stack.accept(a, now)) return;
  recorder.begin('P').add(now).add(robot).add("lh").add("accepted").add(static_cast<std::int64_t>(a.task_id))
      .add(static_cast<std::int64_t>(a.plan_id)).add(a.desired_trajectory.duration()).end();
  // A task runs from LH's assignment (the plan's start time) to the arrival.
  if (a.task_id != previous_task)
    metrics.task_assigned(now, robot, static_cast<int>(a.task_id), a.start_time, a.desired_trajectory.duration(),
                          a.goal);
}

// A control tick in two passes. Every robot's step — its side of the LH protocol, sensing, MH,
// SH and the controller — on the worker pool: it reads the tick's shared inputs (states,
// obstacles, maps) and writes only the robot's stack, surroundings and output. Then, in robot
// order, what each step produced goes to the log, the channels and the metrics: the log is the
// one a single thread writes robot by robot.
void Simulation::Impl::control_tick(TimeNs now) {
  const int n = sc.robots;
  if (lh.has_waiting()) lh.start_waiting(now, [&](int i) { return dynamics.state(i).p; });
  for (int i = 0; i < n; ++i) states[static_cast<std::size_t>(i)] = dynamics.state(i);
  perception.begin_tick(states, vehicle.box_size_m, obstacles);
  if (plan_jobs)
    for (int i = 0; i < n; ++i)
      if (stacks[static_cast<std::size_t>(i)].plan_finishes_at(now)) plan_jobs->wait(static_cast<std::size_t>(i));
  auto task = [this, now](std::size_t i) { robot_step(now, static_cast<int>(i)); };
  // Without two MH plans in the tick the robots' steps are a few microseconds each, less than
  // waking the workers costs: they run on this thread (the result is the same either way).
  int due = 0;
  for (const auto& stack : stacks) due += stack.replan_due(now) ? 1 : 0;
  if (due >= 2) {
    pool->run(static_cast<std::size_t>(n), task);
  } else {
    for (int i = 0; i < n; ++i) task(static_cast<std::size_t>(i));
  }
  for (int i = 0; i < n; ++i) commit_robot(now, i);
  if (plan_jobs)
    for (int i = 0; i < n; ++i)
      if (outputs[static_cast<std::size_t>(i)]->plan_begun) plan_jobs->submit(static_cast<std::size_t>(i));
}

// Robot i's step (runs on the pool): what it senses in, what it commands and sends out.
void Simulation::Impl::robot_step(TimeNs now, int i) {
  const auto iu = static_cast<std::size_t>(i);
  robot::TickInput in;
  in.now = now;
  in.state = states[iu];
  in.surroundings = &perception.of(i);
  in.workspace = world.workspace;
  outputs[iu] = &stacks[iu].step(in);
}

// The ordered part of robot i's tick: its reports to the coordinator, then its plan's outcome,
// then its rotor commands.
void Simulation::Impl::commit_robot(TimeNs now, int i) {
  const auto iu = static_cast<std::size_t>(i);
  const robot::TickOutput& out = *outputs[iu];
  if (out.arrived) metrics.task_reached(now, i, static_cast<int>(out.task_done->task_id), out.task_done->position);
  lh.send_reports(now, i, out);
  if (out.planned) commit_plan(now, i, out);
  stack_metrics.control_done(i);
  last_tick[iu] = out.control;
  dynamics.set_rotor_commands(i, out.control.output.rotor_speed_cmd);
}

// An MH plan's outcome: metrics, estimator scoring, a failure record, the broadcast.
void Simulation::Impl::commit_plan(TimeNs now, int i, const robot::TickOutput& out) {
  metrics.mh_plan(now, i, out.plan_status == Status::Ok);
  stack_metrics.plan_done(out.plan_time, i, out, obstacles);
  if (out.plan_status != Status::Ok) {
    const char* stage = out.plan->status == Status::Ok ? "dsht_check" : mh::to_string(out.plan->failed_stage);
    recorder.begin('P').add(now).add(i).add("mh").add("failed").add(stage).add(to_string(out.plan_status)).end();
  }
  if (out.send_plan)
    for (int j = 0; j < sc.robots; ++j)
      if (j != i) mh_channel.send(now, i, j, out.plan_message);
}

// Physics for one step: the bodies, then the obstacles (interactive ones react to the robots'
// states at the step's start); with ideal tracking the robots are put on their references.
void Simulation::Impl::advance_physics() {
  const auto t0 = Clock::now();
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
    const TimeNs t = (clock.step + 1) * clock.dt_ns;
    for (int i = 0; i < sc.robots; ++i) {
      const auto& ref = stacks[static_cast<std::size_t>(i)].reference();
      model::QuadState q;
      q.p = ref.curve.eval(ref.local_time(t), 0);
      q.v = ref.curve.eval(ref.local_time(t), 1);
      dynamics.set_state(i, q);
    }
  }
  stack_metrics.add_physics_us(elapsed_us(t0));
}

void Simulation::Impl::check_collisions(TimeNs now) {
  const int n = sc.robots;
  for (int i = 0; i < n; ++i) {
    const model::QuadState s = dynamics.state(i);
    bodies[static_cast<std::size_t>(i)] = RobotBody{s.p, s.rotation(), vehicle.box_size_m};
  }
  const auto t0 = Clock::now();
  checker.check(bodies, obstacles.boxes(), contacts);
  stack_metrics.add_collision_us(elapsed_us(t0));
  metrics.contacts(now, contacts, bodies);
  if (clock.step % sc.timing.clearance_every_steps == 0) {
    checker.clearances(bodies, obstacles.boxes(), sc.timing.clearance_cutoff_m, clearances);
    metrics.clearances(clearances);
  }
}

// The peer metrics' checks: separation and arrival every physics step, the samples at their period.
void Simulation::Impl::peer_step(TimeNs now) {
  peer_p.resize(static_cast<std::size_t>(sc.robots));
  const bool sample = clock.step % peer_sample_every == 0;
  for (int i = 0; i < sc.robots; ++i) {
    const model::QuadState q = dynamics.state(i);
    peer_p[static_cast<std::size_t>(i)] = q.p;
    if (sample) peer->sample(now, i, q.p, q.v);
  }
  peer->positions(now, peer_p);
  if (sc.benchmark.stop_when_arrived && peer->all_arrived() && !stopped_early) {
    stopped_early = true;
    clock.end_ns = now;
  }
}

void Simulation::Impl::step_once() {
  const TimeNs now = clock.now();
  deliver(now);
  if (clock.step % clock.control_every == 0) control_tick(now);
  advance_physics();
  ++clock.step;
  const TimeNs after = clock.now();
  if (clock.step % sc.timing.collision_every_steps == 0) check_collisions(after);
  if (peer) peer_step(after);
  if (after % clock.state_period_ns == 0) record_states(recorder, after, dynamics, last_tick);
  stack_metrics.score_due(after, obstacles);
  if (clock.obstacle_period_ns > 0 && after % clock.obstacle_period_ns == 0) record_obstacles(recorder, after, obstacles);
}

void Simulation::Impl::run_until(TimeNs t) {
  const auto t0 = Clock::now();
  const double cpu0 = process_cpu_s();
  // end_ns may move earlier while stepping (benchmark.stop_when_arrived).
  while (clock.now() < std::min(t, clock.end_ns)) step_once();
  // No plan is computed while the caller reads the run (the results do not depend on it).
  if (plan_jobs) plan_jobs->wait_all();
  if (clock.now() >= clock.end_ns) metrics.finish(clock.now());
  recorder.flush();
  wall_s += std::chrono::duration<double>(Clock::now() - t0).count();
  cpu_s += process_cpu_s() - cpu0;
}

// ---- Simulation -------------------------------------------------------------------------------

Simulation::Simulation(const ScenarioParams& scenario, const RunOptions& options)
    : impl_(std::make_unique<Impl>(scenario, options)) {}
Simulation::~Simulation() = default;

void Simulation::run_until(TimeNs t) { impl_->run_until(t); }
TimeNs Simulation::now() const { return impl_->clock.now(); }
TimeNs Simulation::end_time() const { return impl_->clock.end_ns; }
const ScenarioParams& Simulation::scenario() const { return impl_->sc; }
const World& Simulation::world() const { return impl_->world; }
int Simulation::num_robots() const { return impl_->sc.robots; }
model::QuadState Simulation::robot_state(int i) const { return impl_->dynamics.state(i); }
bool Simulation::finished() const { return impl_->metrics.finished(); }
const TaskBook& Simulation::task_book() const { return impl_->metrics.task_book(); }
double Simulation::min_clearance_m() const { return impl_->metrics.min_clearance_m(); }
std::string Simulation::log_hash() const { return impl_->recorder.hash_hex(); }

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
  m.stack_metrics.fill(s);
  s.threads = m.plan_jobs ? m.plan_jobs->threads() : m.pool->threads();
  s.cpu_time_s = m.cpu_s;
  m.lh.fill(s);
  s.sh = sh_summary(m.stacks);
  add_mh_counters(m.stacks, s.mh);
  s.mh.messages = message_counts(m.mh_channel.stats());
  s.mh.recorded = m.recording.recorded();
  const auto& local_maps = m.perception.local_maps();
  s.maps = map_summary(m.world, m.prior_map, m.prior, local_maps);
  s.maps.mh_unknown_boxes = m.perception.mh_unknown_boxes();
  for (auto& r : s.per_robot)
    if (r.robot >= 0 && r.robot < static_cast<int>(local_maps.size()))
      r.local_boxes = local_maps[static_cast<std::size_t>(r.robot)].size();
  s.peak_rss_mb = peak_rss_mb();
  return s;
}

}  // namespace mrnav::sim
