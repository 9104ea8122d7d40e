// The simulator's recording part (see recording.hpp).
#include "recording.hpp"

#include <algorithm>
#include <fstream>
#include <sstream>

#include "mrnav/mh/recording.hpp"

namespace mrnav::sim {

std::vector<int> task_limits(const ScenarioParams& sc) {
  std::vector<int> limits;
  for (const auto& r : sc.script) limits.push_back(static_cast<int>(r.goals.size()));
  return limits;
}

namespace {

/// "key v0 v1 ..." with every value at full precision.
template <class... Values>
std::string full_precision(const char* key, const Values&... values) {
  std::ostringstream os;
  os.precision(17);
  os << key;
  ((os << " " << values), ...);
  return os.str();
}

}  // namespace

void record_header(Recorder& recorder, const ScenarioParams& sc, const robot::Modules& modules, const World& world,
                   const model::VehicleParams& vehicle) {
  recorder.comment("mrnav event log v1");
  recorder.comment("scenario " + sc.name);
  recorder.comment("seed " + std::to_string(sc.seed));
  recorder.comment("modules " + modules.to_string());
  recorder.comment("robots " + std::to_string(sc.robots));
  recorder.comment(full_precision("workspace", world.workspace.min.transpose(), world.workspace.max.transpose()));
  recorder.comment(full_precision("robot_size", vehicle.box_size_m.transpose()));
  recorder.comment(full_precision("tasks", sc.tasks.goal_tolerance_m, sc.tasks.deadlock_min_s, sc.tasks.deadlock_factor));
  if (!sc.script.empty()) {
    std::string limits = "task_limits";
    for (int l : task_limits(sc)) limits += " " + std::to_string(l);
    recorder.comment(limits);
  }
  for (std::size_t i = 0; i < world.static_boxes.size(); ++i) {
    const auto& b = world.static_boxes[i];
    recorder.begin('W').add(static_cast<std::int64_t>(i));
    for (int k = 0; k < 3; ++k) recorder.add(b.min[k]);
    for (int k = 0; k < 3; ++k) recorder.add(b.max[k]);
    recorder.end();
  }
}

void record_prior(Recorder& recorder, const PriorWorld& prior) {
  recorder.comment("prior missing " + std::to_string(prior.missing.size()) + " moved " +
                   std::to_string(prior.moved.size()) + " extra " + std::to_string(prior.extra));
}

void record_states(Recorder& recorder, TimeNs now, const QuadrotorDynamics& dynamics,
                   const std::vector<robot::ControlTick>& last_tick) {
  for (std::size_t i = 0; i < last_tick.size(); ++i) {
    const model::QuadState s = dynamics.state(static_cast<int>(i));
    const auto& tick = last_tick[i];
    recorder.begin('S').add(now).add(static_cast<int>(i));
    for (int k = 0; k < 3; ++k) recorder.add(s.p[k]);
    for (int k = 0; k < 3; ++k) recorder.add(s.v[k]);
    recorder.add(s.q.w()).add(s.q.x()).add(s.q.y()).add(s.q.z());
    for (int k = 0; k < 3; ++k) recorder.add(tick.desired_acceleration[k]);
    for (int k = 0; k < 3; ++k) recorder.add(tick.safe_acceleration[k]);
    recorder.end();
  }
}

void record_obstacles(Recorder& recorder, TimeNs now, const DynamicObstacleSet& obstacles) {
  const auto& boxes = obstacles.boxes();
  for (std::size_t j = 0; j < boxes.size(); ++j) {
    const Eigen::Vector3d c = boxes[j].center(), sz = boxes[j].size();
    recorder.begin('O').add(now).add(static_cast<std::int64_t>(j));
    for (int k = 0; k < 3; ++k) recorder.add(c[k]);
    for (int k = 0; k < 3; ++k) recorder.add(sz[k]);
    recorder.end();
  }
}

PlanInputRecording::PlanInputRecording(const RunOptions& options, const ScenarioParams& sc, bool mh_on)
    : path_(mh_on ? options.mh_record_path : ""),
      every_(options.mh_record_every),
      first_(static_cast<std::uint64_t>(std::max(0, options.mh_record_first))),
      name_(sc.name),
      params_(sc.robot.mh),
      plans_(static_cast<std::size_t>(std::max(0, sc.robots)), 0) {
  if (!path_.empty()) std::ofstream(path_, std::ios::trunc);  // a fresh file; records are appended
}

void PlanInputRecording::on_plan_input(int robot, TimeNs now, const mh::MediumHorizonInput<double, 3>& in) {
  const std::uint64_t plan_number = plans_[static_cast<std::size_t>(robot)]++;
  if (path_.empty() || every_ <= 0 || plan_number < first_ || (plan_number - first_) % static_cast<std::uint64_t>(every_) != 0)
    return;
  mh::write_plan_input(path_, in, name_ + "_r" + std::to_string(robot) + "_t" + std::to_string(now / 1000000), true,
                       &params_);
  ++recorded_;
}

}  // namespace mrnav::sim
