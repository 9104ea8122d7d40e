// Scenario checks and loading (see scenario.hpp).
#include "mrnav/sim/scenario.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include "mrnav/model/vehicle.hpp"
#include "mrnav/robot/modules.hpp"
#include "mrnav/sim/config.hpp"
#include "mrnav/sim/world_files.hpp"

namespace mrnav::sim {

namespace {

using fields::format_number;

[[noreturn]] void refuse(const std::string& key, const std::string& message) {
  throw ConfigError(message, {}, 0, 0, key);
}

/// A point for a message: six significant digits (box corners carry rounding noise).
std::string point(const Eigen::Vector3d& p) {
  std::ostringstream s;
  s.precision(6);
  s << "[" << p.x() << ", " << p.y() << ", " << p.z() << "]";
  return s.str();
}

/// `value` is a whole multiple of `step` (both > 0), the rule of every period against the physics step.
bool whole_multiple(double value, double step) {
  const double ratio = value / step;
  return std::abs(ratio - std::round(ratio)) <= 1e-9;
}

void check_clocks(const ScenarioParams& sc) {
  const double dt = sc.timing.physics_step_s;
  if (!whole_multiple(sc.timing.control_period_s, dt) || std::round(sc.timing.control_period_s / dt) < 1)
    refuse("timing.control_period_s", "timing.control_period_s must be a whole multiple of timing.physics_step_s");
  if (!whole_multiple(sc.timing.mh_latency_s, sc.timing.control_period_s))
    refuse("timing.mh_latency_s", "timing.mh_latency_s must be a whole multiple of timing.control_period_s");
  if (sc.timing.mh_latency_s >= sc.robot.mh.replan_period_s)
    refuse("timing.mh_latency_s", "timing.mh_latency_s must be shorter than robot.mh.replan_period_s");
  if (!whole_multiple(sc.recorder.state_period_s, dt))
    refuse("recorder.state_period_s", "recorder.state_period_s must be a whole multiple of timing.physics_step_s");
  if (!whole_multiple(sc.recorder.obstacle_period_s, dt))
    refuse("recorder.obstacle_period_s",
           "recorder.obstacle_period_s must be a whole multiple of timing.physics_step_s");
  if (sc.benchmark.enabled && !whole_multiple(sc.benchmark.sample_period_s, dt))
    refuse("benchmark.sample_period_s", "benchmark.sample_period_s must be a whole multiple of timing.physics_step_s");
}

/// A scripted point must leave room for the robot's box inside the workspace.
void check_inside(const std::string& key, const Eigen::Vector3d& p, const Box3& workspace,
                  const Eigen::Vector3d& robot_size) {
  if (!workspace.contains(Box3::from_center_size(p, robot_size)))
    refuse(key, point(p) + " is outside the workspace " + point(workspace.min) + " .. " + point(workspace.max) +
                    ": the robot's box (" + point(robot_size) + " m) must fit inside it");
}

void check_script_in_workspace(const ScenarioParams& sc, const Eigen::Vector3d& robot_size) {
  const Box3 workspace(sc.world.workspace_min, sc.world.workspace_max);
  for (std::size_t i = 0; i < sc.script.size(); ++i) {
    const std::string key = fields::index_key("script", i);
    check_inside(key + ".start", sc.script[i].start, workspace, robot_size);
    for (std::size_t g = 0; g < sc.script[i].goals.size(); ++g)
      check_inside(fields::index_key(key + ".goals", g), sc.script[i].goals[g], workspace, robot_size);
  }
}

/// A maze's doors must let the robot through.
void check_doors(const ScenarioParams& sc, const Eigen::Vector3d& robot_size) {
  if (sc.world.kind != WorldKind::Maze) return;
  const double width = std::max(robot_size.x(), robot_size.y());
  if (sc.world.maze.door_width_m < width)
    refuse("world.maze.door_width_m", "doors of " + format_number(sc.world.maze.door_width_m) + " m are narrower than the " +
                                          sc.vehicle + "'s " + format_number(width) + " m box: no robot could pass them");
}

/// The gap between two robots' boxes at their starts that DSHTs need (a separating plane with
/// min_gap_m, rows moved by plane_margin_m on both sides), with room to spare; 0 without DSHTs.
double dsht_start_gap(const ScenarioParams& sc) {
  if (!robot::Modules::parse(sc.modules).mh || sc.robot.teammates != robot::TeammateMode::Dsht) return 0.0;
  const mh::DshtParams& d = sc.robot.dsht;
  return 2.0 * (d.min_gap_m + 2.0 * d.plane_margin_m + d.check_tolerance_m) + 1e-3;
}

void check_dsht_gap(const ScenarioParams& sc) {
  const double gap = dsht_start_gap(sc);
  if (sc.script.empty() && sc.robots > 1 && sc.placement.min_separation_m < gap)
    refuse("robot.dsht.min_gap_m", "DSHTs need the robots to start more than " + format_number(gap) +
                                       " m apart (min_gap_m and plane_margin_m); starts are drawn placement.min_separation_m " +
                                       format_number(sc.placement.min_separation_m) + " m apart");
}

}  // namespace

void ScenarioParams::validate() const {
  // The name goes into the event log's header line and the summaries.
  for (const char c : name)
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f)
      refuse("name", "the name must be one line without control characters (tabs, line breaks)");
  try {
    robot::Modules::parse(modules);
  } catch (const std::invalid_argument& e) {
    refuse("modules", e.what());
  }
  model::VehicleParams v;
  try {
    v = model::preset(vehicle);
  } catch (const std::invalid_argument& e) {
    refuse("vehicle", e.what());
  }
  if (!script.empty() && static_cast<int>(script.size()) != robots)
    refuse("script", "script: " + std::to_string(script.size()) + " scripted robots for " + std::to_string(robots) +
                         " robots; give one entry per robot");
  if (benchmark.enabled && script.empty())
    refuse("benchmark.enabled", "benchmark.enabled needs a script: each robot's last scripted goal is its goal");
  for (std::size_t i = 0; benchmark.enabled && i < script.size(); ++i)
    if (script[i].goals.empty())
      refuse(fields::index_key("script", i) + ".goals", "benchmark.enabled needs at least one goal per scripted robot");
  check_clocks(*this);
  check_script_in_workspace(*this, v.box_size_m);
  check_doors(*this, v.box_size_m);
  check_dsht_gap(*this);
}

void validate_script(const ScenarioParams& sc, const World& world) {
  const Eigen::Vector3d size = model::preset(sc.vehicle).box_size_m;
  auto check_clear = [&](const std::string& key, const Eigen::Vector3d& p) {
    const Box3 robot = Box3::from_center_size(p, size);
    for (std::size_t b = 0; b < world.static_boxes.size(); ++b)
      if (robot.overlaps_interior(world.static_boxes[b]))
        refuse(key, point(p) + " is inside static box " + std::to_string(b) + " (" + point(world.static_boxes[b].min) +
                        " .. " + point(world.static_boxes[b].max) + "): the robot's box must be clear of it");
  };
  for (std::size_t i = 0; i < sc.script.size(); ++i) {
    const std::string key = fields::index_key("script", i);
    check_clear(key + ".start", sc.script[i].start);
    for (std::size_t g = 0; g < sc.script[i].goals.size(); ++g)
      check_clear(fields::index_key(key + ".goals", g), sc.script[i].goals[g]);
    const double gap = dsht_start_gap(sc);
    for (std::size_t j = 0; j < i; ++j) {
      const Box3 a = Box3::from_center_size(sc.script[i].start, size), b = Box3::from_center_size(sc.script[j].start, size);
      const Eigen::Vector3d d = (a.min - b.max).cwiseMax(b.min - a.max).cwiseMax(0.0);
      if (a.overlaps_interior(b) || d.norm() < gap)
        refuse(key + ".start", point(sc.script[i].start) + " is too close to the start of script[" + std::to_string(j) +
                                   "]: robots must start apart" +
                                   (gap > 0.0 ? " (with DSHTs, more than " + format_number(gap) + " m between their boxes)" : ""));
    }
  }
}

ScenarioParams load_scenario(const std::string& path) {
  ScenarioParams sc = load_yaml_file<ScenarioParams>(path);
  resolve_world_files(sc.world, path);
  return sc;
}

}  // namespace mrnav::sim
