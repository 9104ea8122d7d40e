// A scenario: everything one run needs, as one parameter struct loaded from a YAML file (every key
// optional, defaults below and in the nested structs; docs/scenario-reference.md lists them all).
#pragma once

#include <cstdint>
#include <string>

#include "mrnav/core/fields.hpp"
#include "mrnav/lh/coordinator.hpp"
#include "mrnav/robot/onboard_stack.hpp"
#include "mrnav/sim/channel.hpp"
#include "mrnav/sim/collision.hpp"
#include "mrnav/sim/metrics.hpp"
#include "mrnav/sim/peer_metrics.hpp"
#include "mrnav/sim/sensing.hpp"
#include "mrnav/sim/world.hpp"

namespace mrnav::sim {

/// Clocks of the loop (DESIGN §5).
struct TimingParams {
  double physics_step_s = 0.001;     ///< ODE step [s], in [1e-5, 0.1]
  double control_period_s = 0.005;   ///< controller + SH period [s], a multiple of physics_step_s
  int collision_every_steps = 1;     ///< ground-truth collision check every this many physics steps, >= 1
  int clearance_every_steps = 20;    ///< clearance (min_clearance_m) every this many physics steps, >= 1
  double clearance_cutoff_m = 2.0;   ///< clearances are clipped at this distance [m], > 0
  /// Ideal tracking: after every physics step each robot is put exactly on its reference
  /// trajectory (position, velocity; level attitude), so the planners' guarantees can be tested
  /// without the controller's tracking error. The controller and SH still run; their output only
  /// shows in the log.
  bool ideal_tracking = false;
  /// MH re-planning phases. 0: each robot its own phase, spread evenly over the re-planning
  /// period (the robots plan asynchronously, rarely two in one control tick). k >= 1: the robots
  /// are dealt round-robin into k phases spread evenly over the period; the robots of one phase
  /// plan in the same control tick, so their plans run in parallel on the simulator's threads.
  int mh_phase_slots = 0;
  /// MH's planning time in simulated time: a plan taken from what a robot knows at t takes effect
  /// at t + mh_latency_s, the robot flying its previous plan meanwhile (a DSHT received in between
  /// is checked before the plan takes effect). 0: at once. With a latency the plans of robots
  /// that began in different ticks overlap, so they run side by side on the simulator's threads.
  /// A whole multiple of control_period_s, below robot.mh.replan_period_s.
  double mh_latency_s = 0.0;

  template <class V>
  void visit_fields(V& v) {
    v.field("physics_step_s", physics_step_s, "physics (ODE) step [s]", range::in(1e-5, 0.1));
    v.field("control_period_s", control_period_s, "controller + SH period, a multiple of physics_step_s [s]", range::in_open_closed(0.0, 1.0));
    v.field("collision_every_steps", collision_every_steps, "collision check every this many physics steps", range::in(1, 1e6));
    v.field("clearance_every_steps", clearance_every_steps, "clearance query every this many physics steps", range::in(1, 1e6));
    v.field("clearance_cutoff_m", clearance_cutoff_m, "clearances are clipped at this distance [m]", range::in_open_closed(0.0, 1e3));
    v.field("ideal_tracking", ideal_tracking, "robots follow their reference trajectory exactly (tests the "
                                              "planners without tracking error)");
    v.field("mh_phase_slots", mh_phase_slots, "MH re-planning phases: 0 = one per robot, spread over the period; "
                                              "k = the robots dealt into k phases (a phase's plans run in parallel)",
            range::in(0, 1e6));
    v.field("mh_latency_s", mh_latency_s, "MH's planning time: a plan takes effect this long after the instant it "
                                          "plans from, so plans of several robots overlap and run in parallel; 0 = "
                                          "at once; a multiple of control_period_s, below robot.mh.replan_period_s [s]",
            range::in(0.0, 10.0));
  }
};

/// What goes into the event log.
struct RecorderParams {
  double state_period_s = 0.1;     ///< robot state lines every this long [s], > 0
  double obstacle_period_s = 1.0;  ///< dynamic obstacle position lines every this long [s]; 0 = never
  bool messages = true;            ///< one line per message sent (with its fate)

  template <class V>
  void visit_fields(V& v) {
    v.field("state_period_s", state_period_s, "period of the robot state lines [s]", range::in_open_closed(0.0, 1e7));
    v.field("obstacle_period_s", obstacle_period_s, "period of the dynamic obstacle lines [s], 0 = never", range::in(0.0, 1e7));
    v.field("messages", messages, "log every message sent and its fate");
  }
};

/// A robot whose start and goals are given instead of drawn (scripted scenes and tests).
struct ScriptedRobot {
  Eigen::Vector3d start = Eigen::Vector3d::Zero();  ///< start position [m]
  std::vector<Eigen::Vector3d> goals;               ///< goals in order [m]; after the last one the robot holds
  double start_s = 0.0;  ///< the robot hovers at its start without a task until then [s], >= 0

  template <class V>
  void visit_fields(V& v) {
    v.field("start", start, "start position [m]");
    v.field("goals", goals, "goals in order [m]; after the last one no new task is assigned");
    v.field("start_s", start_s, "the robot hovers at its start and gets its first goal at this time [s]",
            range::in(0.0, 1e7));
  }
};

struct ScenarioParams {
  std::string name = "scenario";     ///< label used in summaries and tables
  std::uint64_t seed = 1;            ///< every random stream of the run derives from it
  double duration_s = 300.0;         ///< simulated time [s], in (0, 1e7]
  int robots = 8;                    ///< number of robots, in [1, 10000]
  std::string vehicle = "hummingbird";  ///< vehicle preset: hummingbird, firefly, crazyflie2
  std::string modules = "lh,mh,sh";  ///< ablation switches: any of lh, mh, sh ("lh,mh,sh" = the full stack), or none
  WorldParams world;
  PlacementParams placement;         ///< robot_size_m is overwritten by the vehicle's box
  TimingParams timing;
  SensingParams sensing;
  ChannelParams channel;             ///< the robot <-> LH link
  lh::CoordinatorParams lh;
  robot::OnboardParams robot;
  TaskParams tasks;
  CollisionParams collision;
  RecorderParams recorder;
  PeerMetricsParams benchmark;       ///< the peer planners' benchmark metrics (off by default)
  std::vector<ScriptedRobot> script;  ///< if given: one entry per robot, replacing drawn starts and goals

  template <class V>
  void visit_fields(V& v) {
    v.field("name", name, "scenario label");
    v.field("seed", seed, "seed of every random stream");
    v.field("duration_s", duration_s, "simulated duration [s]", range::in_open_closed(0.0, 1e7));
    v.field("robots", robots, "number of robots", range::in(1, 10000));
    v.field("vehicle", vehicle, "vehicle preset: hummingbird, firefly or crazyflie2");
    v.field("modules", modules, "modules on: any of lh, mh, sh joined by ',' (e.g. 'lh,mh,sh'), or 'none'");
    v.field("world", world, "static and dynamic obstacles");
    v.field("placement", placement, "start and goal placement (robot_size_m: taken from the vehicle)");
    v.field("timing", timing, "clocks of the simulation loop");
    v.field("sensing", sensing, "on-board sensing of static obstacles, teammates and dynamic obstacles");
    v.field("channel", channel, "the lossy robot <-> LH link");
    v.field("lh", lh, "long-horizon planner and coordinator");
    v.field("robot", robot, "on-board stack (deadlock detection, SH filter)");
    v.field("tasks", tasks, "task and deadlock metrics");
    v.field("collision", collision, "ground-truth collision checking");
    v.field("recorder", recorder, "event log contents");
    v.field("benchmark", benchmark, "the metrics of the peer planners' circle benchmarks (docs/results/peers.md)");
    v.field("script", script, "scripted robots (one per robot): start and goals instead of drawn ones");
  }
  /// Cross-field checks: module and vehicle names, clocks, one script entry per robot, scripted
  /// starts and goals inside the workspace, maze doors wide enough for the vehicle.
  /// @throws mrnav::ConfigError naming the key that breaks a rule.
  void validate() const;
};

/// The checks that need the generated world: every scripted start and goal clear of the static
/// boxes, scripted starts apart from each other. @throws mrnav::ConfigError naming the key
/// (`script[1].goals[0]`).
void validate_script(const ScenarioParams& sc, const World& world);

/// Loads a scenario file (YAML). @throws mrnav::ConfigError naming file, line, key and what was
/// expected.
ScenarioParams load_scenario(const std::string& path);

}  // namespace mrnav::sim
