// Central long-horizon coordinator (see mrnav/lh/coordinator.hpp).
#include "mrnav/lh/coordinator.hpp"

#include <stdexcept>

namespace mrnav::lh {

Coordinator::Coordinator(const map::StaticMap& prior_map, const map::StaticMap& goal_map, const map::Box3& workspace,
                         const CoordinatorParams& params, const Rng& rng)
    : prior_map_(&prior_map),
      goal_map_(&goal_map),
      workspace_(workspace),
      params_(params),
      rng_(rng),
      sampler_(goal_map, workspace, params.goals) {
  params_.validate();
  if (params_.max_replans_per_task < -1 || params_.max_goal_attempts < 1 || !(params_.resend_after_s >= 0.0) ||
      !(params_.min_resend_interval_s >= 0.0))
    throw std::invalid_argument("Coordinator: parameters out of range");
}

Coordinator::~Coordinator() = default;

RobotTask* Coordinator::find(int id) {
  for (RobotTask& r : robots_)
    if (r.robot == id) return &r;
  return nullptr;
}

const RobotTask* Coordinator::robot(int id) const {
  for (const RobotTask& r : robots_)
    if (r.robot == id) return &r;
  return nullptr;
}

LongHorizonPlanner& Coordinator::planner_for(const map::Box3& robot_box) {
  for (auto& p : planners_)
    if (p->robot_box() == robot_box) return *p;
  planners_.push_back(std::make_unique<LongHorizonPlanner>(*prior_map_, workspace_, robot_box, params_.planner));
  return *planners_.back();
}

Status Coordinator::plan(const RobotTask& r, const Vector3& from, const Vector3& goal) {
  LongHorizonPlanner& planner = planner_for(r.robot_box);
  if (observer_) observer_->on_plan_begin(r.robot);
  const Status s = planner.plan(from, goal, plan_);
  if (observer_) observer_->on_plan_end(r.robot, plan_);
  ++stats_.plans;
  stats_.expansions += plan_.expansions;
  if (s != Status::Ok) ++stats_.plan_failures;
  return s;
}

void Coordinator::send_new_plan(RobotTask& r, TimeNs now, Out& out) {
  comm::TaskAssignment& a = r.assignment;
  ++a.plan_id;
  a.robot = r.robot;
  a.desired_trajectory = plan_.desired_trajectory;
  a.start_time = now;
  a.sent_time = now;
  r.plan_sent_time = now;
  out.push_back(a);
}

Status Coordinator::new_task(RobotTask& r, const Vector3& from, TimeNs now, Out& out) {
  avoid_.clear();
  for (const RobotTask& o : robots_)
    if (o.robot != r.robot && o.has_task()) avoid_.push_back(o.assignment.goal);
  Status last = Status::NoPath;
  if (r.scripted) {
    // Scripted goals in order; after the last one the robot keeps its trajectory (no new task).
    if (r.next_script >= r.script.size()) return Status::Skipped;
    const Vector3 goal = r.script[r.next_script];
    last = plan(r, from, goal);
    if (last != Status::Ok) {
      ++stats_.assignment_failures;
      return last;
    }
    ++r.next_script;
    ++r.assignment.task_id;
    r.assignment.goal = goal;
    r.replans = 0;
    send_new_plan(r, now, out);
    ++stats_.tasks_assigned;
    return Status::Ok;
  }
  for (int attempt = 0; attempt < params_.max_goal_attempts; ++attempt) {
    Vector3 goal;
    last = sampler_.sample(r.rng, r.robot_box, avoid_, &from, goal);
    if (last != Status::Ok) break;  // the sampler already tried many draws
    last = plan(r, from, goal);
    if (last == Status::Ok) {
      ++r.assignment.task_id;
      r.assignment.goal = goal;
      r.replans = 0;
      send_new_plan(r, now, out);
      ++stats_.tasks_assigned;
      return Status::Ok;
    }
  }
  ++stats_.assignment_failures;
  return last;
}

Status Coordinator::stale(RobotTask& r, TimeNs report_time, TimeNs now, Out& out) {
  const bool lost = r.has_task() && report_time >= r.plan_sent_time + seconds_to_ns(params_.resend_after_s);
  const bool allowed = r.last_resend_time == std::numeric_limits<TimeNs>::min() ||
                       now - r.last_resend_time >= seconds_to_ns(params_.min_resend_interval_s);
  if (lost && allowed) {
    r.last_resend_time = now;
    comm::TaskAssignment copy = r.assignment;
    copy.sent_time = now;
    out.push_back(std::move(copy));
    ++stats_.resends;
    return Status::Ok;
  }
  ++stats_.ignored;
  return Status::Skipped;
}

Status Coordinator::add_robot(int robot, const map::Box3& robot_box, const Vector3& position, TimeNs now, Out& out,
                              const std::vector<Vector3>* goal_script) {
  if (find(robot) || robot_box.is_empty() || !position.allFinite()) return Status::InvalidInput;
  RobotTask r;
  r.robot = robot;
  if (goal_script) {
    r.scripted = true;
    r.script = *goal_script;
  }
  r.robot_box = robot_box;
  r.assignment.robot = robot;
  r.last_position = position;
  r.rng = rng_.stream("lh_goals", static_cast<std::uint64_t>(robot));
  robots_.push_back(r);
  return new_task(robots_.back(), position, now, out);
}

Status Coordinator::assign_new_task(int robot, const Vector3& position, TimeNs now, Out& out) {
  RobotTask* r = find(robot);
  if (!r || !position.allFinite()) return Status::InvalidInput;
  r->last_position = position;
  return new_task(*r, position, now, out);
}

Status Coordinator::handle(const comm::TaskDone& m, TimeNs now, Out& out) {
  RobotTask* r = find(m.robot);
  if (!r || !m.position.allFinite()) {
    ++stats_.ignored;
    return Status::InvalidInput;
  }
  if (m.task_id == r->assignment.task_id) {
    r->last_position = m.position;
    return new_task(*r, m.position, now, out);
  }
  if (m.task_id < r->assignment.task_id) return stale(*r, m.time, now, out);
  ++stats_.ignored;  // names a task never assigned
  return Status::Skipped;
}

Status Coordinator::handle(const comm::DeadlockReport& m, TimeNs now, Out& out) {
  RobotTask* r = find(m.robot);
  if (!r || !m.position.allFinite()) {
    ++stats_.ignored;
    return Status::InvalidInput;
  }
  const comm::TaskAssignment& a = r->assignment;
  if (m.task_id < a.task_id || (m.task_id == a.task_id && m.plan_id < a.plan_id))
    return stale(*r, m.time, now, out);
  if (m.task_id != a.task_id || m.plan_id != a.plan_id) {
    ++stats_.ignored;
    return Status::Skipped;
  }
  r->last_position = m.position;
  if (!r->has_task()) return new_task(*r, m.position, now, out);
  const bool keep_goal = params_.max_replans_per_task < 0;
  if (keep_goal || r->replans < params_.max_replans_per_task) {
    const Status s = plan(*r, m.position, a.goal);
    if (s == Status::Ok) {
      ++r->replans;
      send_new_plan(*r, now, out);
      ++stats_.replans;
      return Status::Ok;
    }
    ++stats_.replan_failures;
    if (keep_goal) return s;
  }
  ++stats_.goals_changed_on_deadlock;
  return new_task(*r, m.position, now, out);
}

Status Coordinator::handle(const comm::StateReport& m, TimeNs now, Out& out) {
  RobotTask* r = find(m.robot);
  if (!r || !m.position.allFinite()) {
    ++stats_.ignored;
    return Status::InvalidInput;
  }
  r->last_position = m.position;
  if (!r->has_task()) return new_task(*r, m.position, now, out);
  if (m.plan_id < r->assignment.plan_id) return stale(*r, m.time, now, out);
  return Status::Skipped;
}

}  // namespace mrnav::lh
