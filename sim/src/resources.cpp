// Resource estimate of a scenario (resources.hpp). The per-item costs below were measured on
// Release builds (peak RSS and user time of short `mrnav run`s, 2.5 simulated seconds, varying one
// input at a time) and rounded up; what depends on chance (how many obstacles a robot sees, how
// far a search gets) is taken at its worst. They are meant to be within a small factor of the
// truth, never to be far below it.
#include "mrnav/sim/resources.hpp"

#include <sys/resource.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "mrnav/core/error.hpp"
#include "mrnav/core/fields.hpp"
#include "mrnav/core/math.hpp"
#include "mrnav/robot/modules.hpp"
#include "mrnav/sim/world_files.hpp"

namespace mrnav::sim {
namespace {

constexpr double kMB = 1024.0 * 1024.0;
constexpr double kGB = 1024.0 * kMB;

// Memory [bytes].
constexpr double kProcessBytes = 24.0 * kMB;        // libraries, the program, buffers
constexpr double kRobotBytes = 3.0 * kMB;           // one on-board stack, its planners' fixed buffers
constexpr double kPairBytes = 16.0 * 1024.0;        // per ordered robot pair: sensing, messages (DSHTs apart)
constexpr double kDshtWindowBytes = 64.0;           // one window of a held DSHT
constexpr double kPlanBytes = 4096.0;               // one plan kept in a DSHT plan history
constexpr double kExpansionBytes = 700.0;           // one MH search expansion (node, successors, tables)
constexpr double kObstacleBytes = 800.0;            // one dynamic obstacle in the simulator
constexpr double kRobotObstacleBytes = 700.0;       // per robot and obstacle: buffers sized to the count
constexpr double kTrackedBytes = 4096.0;            // per robot and obstacle it sees: estimator state
constexpr double kSampleBytes = 128.0;              // one sample of an obstacle's history
constexpr double kRolloutBytes = 400.0;             // one rollout step of an obstacle's predictions
constexpr double kVoxelBytes = 64.0;                // one occupied voxel of an octree, before pruning
constexpr double kStaticBoxBytes = 1024.0;          // one static box: its copies and index entries
constexpr double kGridCellBytes = 18.0;             // one LH grid cell: blocked flag and A* node
constexpr double kOpenEntryBytes = 24.0;            // one A* open-list entry
constexpr double kWallCellBytes = 32.0;             // one cell of MH's wall-distance grid (distance, flag, heap)

// CPU time [s].
constexpr double kRobotPhysicsS = 4e-6;             // one robot, one physics step
constexpr double kObstacleStepS = 30e-9;            // one obstacle, one physics step (motion, collision)
constexpr double kRobotControlS = 40e-6;            // one robot, one control tick (controller, SH)
constexpr double kScanS = 12e-9;                    // one robot sensing one object, one control tick
constexpr double kPairCollisionS = 50e-9;           // one robot pair, one collision check
constexpr double kPairPlanS = 30e-6;                // one robot pair, one MH plan (DSHTs)
constexpr double kPlanS = 1.5e-3;                   // one MH plan, its fixed part
constexpr double kExpansionS = 2e-6;                // one MH search expansion
constexpr double kRolloutS = 80e-9;                 // one rollout step of one seen obstacle in one plan
constexpr double kSampleS = 15e-9;                  // one history sample of one seen obstacle, one observation
constexpr double kLhExpansionS = 150e-9;            // one LH A* expansion
constexpr double kGoalStepS = 1e-6;                 // one step of MH's goal search along the desired trajectory
constexpr double kWallCellS = 60e-9;                // one cell of MH's wall-distance grid (Dijkstra)
constexpr double kVoxelS = 40e-9;                   // inserting one voxel
constexpr double kGridCellS = 5e-9;                 // building one LH grid cell
constexpr double kAttemptS = 200e-9;                // one rejection-sampling draw and its tests
constexpr double kFreeTestS = 5e-9;                 // one box tested by a placement draw
constexpr double kMazeCellS = 100e-9;               // one maze cell in one spanning-tree attempt
constexpr double kLogLineS = 2e-6;                  // one event-log line
constexpr double kLogLineBytes = 200.0;             // one event-log line (an S line is about 330, an M line 40)
// A robot reaches a goal at most about this often (tasks are metres long at about 1 m/s) [1/s].
constexpr double kTasksPerRobotS = 0.5;

std::string three_digits(double x) {
  std::ostringstream s;
  s.precision(3);
  s << x;
  return s.str();
}
std::string count(double x) { return fields::format_number(std::round(x)); }

/// Everything the items share, in double.
struct Inputs {
  double robots, obstacles, steps_per_s, ticks_per_s, plans_per_s, observations_per_s;
  Eigen::Vector3d extent;
  bool lh, mh, sh;
  double static_boxes, voxels;
  std::string static_key, static_what;
};

double positive(double x) { return std::isfinite(x) && x > 0.0 ? x : 0.0; }

double file_bytes(const std::string& path) {
  std::error_code ec;
  const std::uintmax_t n = std::filesystem::file_size(path, ec);
  return ec ? 0.0 : static_cast<double>(n);
}

/// A world read from files is not read here: its size is bounded from the files' sizes (a CSV line
/// has at least 12 bytes; a .bt byte describes four children, at most 4 leaves) and, for the
/// voxels, by the workspace's cells (at most the merge limit for an octree).
void given_world(const WorldParams& w, Inputs& in, double res, double layers) {
  const double cells = std::ceil(in.extent.x() / res + 1.0) * std::ceil(in.extent.y() / res + 1.0) * layers;
  if (w.kind == WorldKind::Boxes) {
    in.static_boxes = static_cast<double>(w.boxes.size()) + (w.boxes_file.empty() ? 0.0 : file_bytes(w.boxes_file) / 12.0);
    in.voxels = cells;
    in.static_key = w.boxes_file.empty() ? "world.boxes" : "world.boxes_file";
  } else {
    const double bytes = file_bytes(w.octomap_file);
    in.voxels = std::min(kMaxOctomapVoxels, 32.0 * bytes);
    in.static_boxes = std::min(in.voxels, 4.0 * bytes);
    in.static_key = "world.octomap_file";
  }
}

/// Occupied voxels and boxes of the static world at its resolution.
void static_world(const ScenarioParams& sc, Inputs& in) {
  const WorldParams& w = sc.world;
  const double res = w.static_resolution_m > 0.0 ? w.static_resolution_m : kDefaultMapResolution_m;
  const double layers = std::ceil(in.extent.z() / res) + 1.0;
  if (w.kind == WorldKind::Boxes || w.kind == WorldKind::Octomap) {
    given_world(w, in, res, layers);
  } else if (w.kind == WorldKind::Forest) {
    const double side = std::ceil(w.forest.max_width_m / res) + 1.0;
    in.static_boxes = w.forest.num_pillars;
    in.voxels = in.static_boxes * side * side * layers;
    in.static_key = "world.forest.num_pillars";
  } else {
    const double nx = std::max(1.0, std::round(in.extent.x() / w.maze.cell_size_m));
    const double ny = std::max(1.0, std::round(in.extent.y() / w.maze.cell_size_m));
    const double wall_length = (nx + 1.0) * in.extent.y() + (ny + 1.0) * in.extent.x();
    const double across = std::ceil(w.maze.wall_thickness_m / res) + 1.0;
    in.static_boxes = 2.0 * (nx + 1.0) * (ny + 1.0) + 4.0;
    in.voxels = (wall_length / res + 2.0 * in.static_boxes) * across * layers;
    in.static_key = "world.maze.cell_size_m";
  }
  in.static_what = "static map: " + count(in.static_boxes) + " boxes, " + count(in.voxels) +
                   " voxels at world.static_resolution_m " + three_digits(res) + " m";
}

Inputs inputs_of(const ScenarioParams& sc) {
  Inputs in{};
  in.robots = std::max(0, sc.robots);
  in.obstacles = std::max(0, sc.world.dynamic.count) + static_cast<double>(sc.world.dynamic.trefoils.size());
  in.steps_per_s = 1.0 / std::max(positive(sc.timing.physics_step_s), 1e-9);
  in.ticks_per_s = 1.0 / std::max(positive(sc.timing.control_period_s), 1e-9);
  in.plans_per_s = 1.0 / std::max(positive(sc.robot.mh.replan_period_s), 1e-9);
  const double observe = std::max(positive(sc.robot.estimation.min_sample_interval_s), 1.0 / in.ticks_per_s);
  in.observations_per_s = 1.0 / observe;
  in.extent = (sc.world.workspace_max - sc.world.workspace_min).cwiseMax(0.0);
  robot::Modules modules;
  try {
    modules = robot::Modules::parse(sc.modules);
  } catch (const std::exception&) {
    modules = robot::Modules::parse("lh,mh,sh");  // validation reports the bad text
  }
  in.lh = modules.lh;
  in.mh = modules.mh;
  in.sh = modules.sh;
  static_world(sc, in);
  return in;
}

/// The robots themselves: stacks, physics, control.
void robot_items(const ScenarioParams& sc, const Inputs& in, std::vector<ResourceItem>& out) {
  const double n = in.robots;
  out.push_back({"robots", count(n) + " robots", n * kRobotBytes,
                 n * (in.steps_per_s * kRobotPhysicsS + in.ticks_per_s * kRobotControlS), 0.0});
  out.push_back({"timing.physics_step_s", "physics of the robots and obstacles at " + count(in.steps_per_s) +
                                              " steps per second",
                 0.0, in.steps_per_s * (n * kRobotPhysicsS + in.obstacles * kObstacleStepS), 0.0});
  const double pairs = n * std::max(0.0, n - 1.0);
  double pair_bytes = kPairBytes, pair_s = in.ticks_per_s * kScanS + in.steps_per_s * kPairCollisionS;
  if (in.mh && sc.robot.teammates == robot::TeammateMode::Dsht) {
    const mh::DshtParams& d = sc.robot.dsht;
    // A plan reaches about the lookahead beyond its pieces; its DSHTs cover it.
    const double horizon_s = sc.robot.mh.lookahead_s + sc.robot.mh.max_pieces * sc.robot.mh.replan_period_s;
    const double windows = std::min<double>(d.max_windows, d.rate_hz * horizon_s);
    pair_bytes += d.max_held_per_teammate * windows * kDshtWindowBytes + 2.0 * d.plan_history * kPlanBytes;
    pair_s += in.plans_per_s * kPairPlanS;
  }
  out.push_back({"robots", count(pairs) + " robot pairs (sensing, collisions, DSHTs)", pairs * pair_bytes,
                 pairs * pair_s, 0.0});
  if (in.mh) {
    const mh::MediumHorizonParams& p = sc.robot.mh;
    double budget = static_cast<double>(p.max_expansions) * (p.dynamic_wait ? 2.0 : 1.0);
    if (p.dynamic_vertical_escape) budget += p.dynamic_escape_max_expansions;
    out.push_back({"robot.mh.max_expansions", "MH searches of " + count(budget) + " expansions per plan",
                   n * budget * kExpansionBytes, n * in.plans_per_s * (kPlanS + budget * kExpansionS), 0.0});
    if (p.partial_around_walls) {
      // The distance-around-the-walls grid over the planning region: up to 8193 cells a side.
      const double side = std::min(8193.0, 2.0 * p.planning_radius_m / std::max(positive(p.grid_step_m), 1e-9) + 1.0);
      out.push_back({"robot.mh.grid_step_m", "MH wall-distance grids of " + count(side * side) + " cells",
                     n * side * side * kWallCellBytes, n * in.plans_per_s * side * side * kWallCellS, 0.0});
    }
    const double goal_steps = p.lookahead_s / std::max(positive(p.goal_search_step_s), 1e-9);
    out.push_back({"robot.mh.goal_search_step_s", "MH goal searches of " + count(goal_steps) + " steps per plan", 0.0,
                   n * in.plans_per_s * goal_steps * kGoalStepS, 0.0});
  }
}

/// Dynamic obstacles: the simulator's, the robots' buffers sized to them, and those a robot sees.
void obstacle_items(const ScenarioParams& sc, const Inputs& in, std::vector<ResourceItem>& out) {
  const double m = in.obstacles, n = in.robots;
  if (m == 0.0) return;
  out.push_back({"world.dynamic.count", count(m) + " dynamic obstacles", m * (kObstacleBytes + n * kRobotObstacleBytes),
                 n * m * in.ticks_per_s * kScanS, m * kAttemptS});
  // A robot sees the obstacles within range of its centre: a cylinder of that radius (grown by half
  // an obstacle) as tall as the workspace allows, at the obstacles' mean density, with 50 % spare
  // for clustering.
  const double r = sc.sensing.range_m + 0.5 * sc.world.dynamic.max_diagonal_m;
  const double sensed = kPi * r * r * std::min(in.extent.z(), 2.0 * r);
  const double volume = std::max(in.extent.prod(), 1e-9);
  const double seen = std::min(m, m * 1.5 * sensed / volume);
  double bytes = kTrackedBytes + sc.robot.estimation.max_samples * kSampleBytes;
  double cpu = in.observations_per_s * sc.robot.estimation.max_samples * kSampleS;
  if (in.mh) {
    const mh::MediumHorizonParams& p = sc.robot.mh;
    const double steps = p.dynamic_horizon_s / std::max(positive(p.dynamic_rollout_step_s), 1e-9);
    bytes += steps * kRolloutBytes;
    cpu += in.plans_per_s * steps * kRolloutS;
  }
  out.push_back({"world.dynamic.count", count(n * seen) + " obstacle tracks (" + count(seen) +
                                            " obstacles within sensing.range_m of each robot)",
                 n * seen * bytes, n * seen * cpu, 0.0});
}

/// The static map, the LH grid and the samplers.
void map_items(const ScenarioParams& sc, const Inputs& in, std::vector<ResourceItem>& out) {
  const double copies = in.lh ? 2.0 : 1.0;  // LH's prior map is a copy of the true map
  double generate_s = 0.0;
  if (sc.world.kind == WorldKind::Forest) {
    generate_s = sc.world.forest.max_attempts * kAttemptS;
  } else if (sc.world.kind == WorldKind::Maze) {
    const double cells = in.static_boxes / 2.0;
    generate_s = sc.world.maze.max_attempts * cells * kMazeCellS;
  }
  out.push_back({in.static_key, in.static_what, copies * in.voxels * kVoxelBytes + in.static_boxes * kStaticBoxBytes,
                 0.0, copies * in.voxels * kVoxelS + generate_s});
  const lh::LongHorizonParams& lp = sc.lh.planner;
  const double res = std::max(positive(lp.resolution_m), 1e-9);
  const Eigen::Vector3d cells_per_axis = (in.extent / res).array() + 2.0;
  const double cells = cells_per_axis.prod();
  // Pillars and walls span the workspace height, so with planar_if_extruded A* searches one layer.
  const double layer = lp.planar_if_extruded ? cells_per_axis.x() * cells_per_axis.y() : cells;
  const double searched = std::min<double>(lp.max_expansions, layer);
  const double plan_s = searched * kLhExpansionS;
  out.push_back({"lh.planner.resolution_m", "LH grid of " + count(cells) + " cells",
                 cells * kGridCellBytes + searched * kOpenEntryBytes, in.robots * kTasksPerRobotS * plan_s,
                 cells * kGridCellS + in.robots * plan_s});
  const double goal_draw_s = sc.lh.goals.max_attempts * sc.lh.max_goal_attempts * kAttemptS;
  out.push_back({"lh.goals.max_attempts", "LH goal draws", 0.0, in.robots * kTasksPerRobotS * goal_draw_s,
                 in.robots * goal_draw_s});
  if (sc.script.empty()) {
    // Placement ends at the first start it cannot place: one robot's whole budget at worst, a few
    // draws for each of the others.
    const double tests = in.static_boxes + in.obstacles + in.robots;
    out.push_back({"placement.max_attempts", "start placement", 0.0, 0.0,
                   (sc.placement.max_attempts + 100.0 * in.robots) * (kAttemptS + tests * kFreeTestS)});
  }
}

/// What the event log costs to write (its size is on disk, not in memory). Returns its bytes per
/// simulated second.
double log_items(const ScenarioParams& sc, const Inputs& in, std::vector<ResourceItem>& out) {
  double lines = in.robots / std::max(positive(sc.recorder.state_period_s), 1e-9);
  if (sc.recorder.obstacle_period_s > 0.0) lines += in.obstacles / sc.recorder.obstacle_period_s;
  if (sc.recorder.messages) lines += 4.0 * in.robots / std::max(positive(sc.robot.state_report_period_s), 1e-9);
  out.push_back({"recorder.state_period_s", "event log: " + count(lines) + " lines per simulated second", 0.0,
                 lines * kLogLineS, 0.0});
  return lines * kLogLineBytes;
}

const ResourceItem& largest(const std::vector<ResourceItem>& items, double ResourceItem::*field) {
  const ResourceItem* best = &items.front();
  for (const ResourceItem& i : items)
    if (i.*field > best->*field) best = &i;
  return *best;
}

/// "key (what: figure)" for the items that make most of `field`, largest first.
std::string main_items(const std::vector<ResourceItem>& items, double ResourceItem::*field, double scale,
                       const char* unit) {
  std::vector<const ResourceItem*> sorted;
  for (const ResourceItem& i : items) sorted.push_back(&i);
  std::stable_sort(sorted.begin(), sorted.end(), [&](auto* a, auto* b) { return a->*field > b->*field; });
  std::string out;
  for (std::size_t k = 0; k < sorted.size() && k < 3 && sorted[k]->*field > 0.0; ++k)
    out += (k ? ", " : "") + sorted[k]->key + " (" + sorted[k]->what + ": " + three_digits(sorted[k]->*field / scale) + unit + ")";
  return out;
}

/// Steps, periods, resolutions and cell sizes cost less when raised; counts and budgets when lowered.
bool cheaper_when_raised(const std::string& key) {
  for (const std::string end : {"_step_s", "_step_m", "_period_s", "resolution_m", "cell_size_m"})
    if (key.size() >= end.size() && key.compare(key.size() - end.size(), end.size(), end) == 0) return true;
  return false;
}

[[noreturn]] void refuse(const ResourceEstimate& e, double ResourceItem::*field, const std::string& what,
                         double figure, double limit, const char* unit, const char* flag, double scale) {
  const ResourceItem& top = largest(e.items, field);
  throw ConfigError("key '" + top.key + "': the run would need about " + three_digits(figure) + unit + " " + what +
                        " (limit " + three_digits(limit) + unit + ", " + flag + "); most of it: " +
                        main_items(e.items, field, scale, unit) + ". " + (cheaper_when_raised(top.key) ? "Raise " : "Lower ") +
                        top.key + ", or raise " + flag,
                    {}, 0, 0, top.key);
}

}  // namespace

double ResourceEstimate::memory_bytes() const {
  double s = kProcessBytes;
  for (const ResourceItem& i : items) s += i.bytes;
  return s;
}
double ResourceEstimate::cpu_s_per_sim_s() const {
  double s = 0.0;
  for (const ResourceItem& i : items) s += i.cpu_s_per_sim_s;
  return s;
}
double ResourceEstimate::startup_s() const {
  double s = 0.0;
  for (const ResourceItem& i : items) s += i.startup_s;
  return s;
}

std::string ResourceEstimate::to_text(double duration_s) const {
  std::string out = "  memory   ~" + three_digits(memory_bytes() / kGB) + " GB";
  if (!items.empty()) out += ": " + main_items(items, &ResourceItem::bytes, kGB, " GB");
  out += "\n  CPU      ~" + three_digits(cpu_s_per_sim_s()) + " s per simulated second (~" +
         three_digits(cpu_s_per_sim_s() * duration_s) + " s for " + three_digits(duration_s) + " s)";
  if (!items.empty()) out += ": " + main_items(items, &ResourceItem::cpu_s_per_sim_s, 1.0, " s");
  out += "\n  start-up ~" + three_digits(startup_s()) + " s at worst\n";
  out += "  disk     ~" + three_digits(log_bytes_per_sim_s / kMB) + " MB of events.log per simulated second (~" +
         three_digits(log_bytes_per_sim_s * duration_s / kGB) + " GB for " + three_digits(duration_s) + " s; none with --no-log)\n";
  return out;
}

ResourceEstimate estimate_resources(const ScenarioParams& sc) {
  const Inputs in = inputs_of(sc);
  ResourceEstimate e;
  robot_items(sc, in, e.items);
  obstacle_items(sc, in, e.items);
  map_items(sc, in, e.items);
  e.log_bytes_per_sim_s = log_items(sc, in, e.items);
  return e;
}

double default_memory_limit_gb() {
  double total_kb = 0.0;
  std::ifstream meminfo("/proc/meminfo");
  std::string name;
  double value = 0.0;
  std::string unit;
  while (meminfo >> name >> value >> unit)
    if (name == "MemTotal:") total_kb = value;
  double gb = total_kb > 0.0 ? 0.5 * total_kb * 1024.0 / kGB : 4.0;
  rlimit as{};
  if (getrlimit(RLIMIT_AS, &as) == 0 && as.rlim_cur != RLIM_INFINITY)
    gb = std::min(gb, 0.5 * static_cast<double>(as.rlim_cur) / kGB);
  return gb;
}

void check_resources(const ResourceEstimate& e, const ResourceLimits& limits) {
  const double memory_gb = limits.max_memory_gb > 0.0 ? limits.max_memory_gb : default_memory_limit_gb();
  if (e.items.empty()) return;
  if (e.memory_bytes() / kGB > memory_gb)
    refuse(e, &ResourceItem::bytes, "of memory", e.memory_bytes() / kGB, memory_gb, " GB", "--max-memory-gb", kGB);
  if (e.cpu_s_per_sim_s() > limits.max_slowdown)
    refuse(e, &ResourceItem::cpu_s_per_sim_s, "of CPU per simulated second", e.cpu_s_per_sim_s(),
           limits.max_slowdown, " s", "--max-slowdown", 1.0);
  if (e.startup_s() > limits.max_startup_s)
    refuse(e, &ResourceItem::startup_s, "of CPU to start, at worst", e.startup_s(), limits.max_startup_s, " s",
           "--max-startup-s", 1.0);
}

}  // namespace mrnav::sim
