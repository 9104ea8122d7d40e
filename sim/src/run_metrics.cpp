// Run metrics as events happen (see run_metrics.hpp).
#include "mrnav/sim/run_metrics.hpp"

#include <algorithm>

namespace mrnav::sim {

RunMetrics::RunMetrics(int robots, const TaskParams& params, std::vector<int> task_limits,
                       double clearance_cutoff_m, Recorder& recorder)
    : recorder_(recorder),
      tasks_(robots, params, std::move(task_limits)),
      robot_episodes_(static_cast<std::size_t>(robots), 0),
      streaks_(static_cast<std::size_t>(robots)),
      min_clearance_(clearance_cutoff_m) {}

bool RunMetrics::in_contact(int robot) const {
  for (const Contact& c : tracker_.active())
    if (c.robot == static_cast<std::uint32_t>(robot)) return true;
  return false;
}

void RunMetrics::task_assigned(TimeNs now, int robot, int task_id, TimeNs assigned_ns, double desired_duration_s,
                               const Eigen::Vector3d& goal) {
  if (const TaskRecord* old = tasks_.current(robot)) {
    const int old_id = old->task_id;
    tasks_.abandon(robot, now);
    recorder_.begin('T').add(now).add(robot).add(old_id).add("abandoned").end();
  }
  tasks_.assign(robot, task_id, assigned_ns, desired_duration_s, in_contact(robot));
  recorder_.begin('T').add(now).add(robot).add(task_id).add("assigned").add(goal.x()).add(goal.y()).add(goal.z())
      .add(assigned_ns).add(desired_duration_s).end();
}

void RunMetrics::task_reached(TimeNs now, int robot, int task_id, const Eigen::Vector3d& position) {
  tasks_.reach(robot, now);
  recorder_.begin('T').add(now).add(robot).add(task_id).add("reached").add(position.x()).add(position.y())
      .add(position.z()).end();
}

void RunMetrics::contacts(TimeNs now, const std::vector<Contact>& current, const std::vector<RobotBody>& bodies) {
  tracker_.update(now, current, entered_, ended_);
  for (const EndedContact& e : ended_) episode_ends(e);
  for (const Contact& c : entered_) episode_begins(now, c, bodies[c.robot]);
}

namespace {

/// A teammate contact is one episode of the pair; it is tallied on the side of the lower id.
bool tallied(const Contact& c) { return c.kind != ContactKind::Teammate || c.robot < c.other; }

/// The member of `s` (the episode counts or their seconds, which name their kinds alike) for kind k.
template <class PerKind>
auto& of_kind(PerKind& s, ContactKind k) {
  switch (k) {
    case ContactKind::Static: return s.static_boxes;
    case ContactKind::Dynamic: return s.dynamic;
    case ContactKind::Teammate: return s.teammate;
    case ContactKind::Ground: return s.ground;
    case ContactKind::Boundary: break;
  }
  return s.boundary;
}

}  // namespace

void RunMetrics::episode_begins(TimeNs now, const Contact& c, const RobotBody& body) {
  const int robot = static_cast<int>(c.robot);
  if (!tasks_.collision(robot)) ++collisions_.outside_tasks;
  ++robot_episodes_[c.robot];
  const Eigen::Vector3d& p = body.position;
  if (tallied(c)) {
    ++collisions_.episodes;
    ++of_kind(collisions_, c.kind);
    if (collisions_.first.size() < kListedEpisodes)
      collisions_.first.push_back({ns_to_seconds(now), robot, to_string(c.kind), static_cast<std::int64_t>(c.other), p});
  }
  recorder_.begin('C').add(now).add(robot).add(to_string(c.kind)).add(static_cast<std::int64_t>(c.other))
      .add(p.x()).add(p.y()).add(p.z()).end();
}

void RunMetrics::episode_ends(const EndedContact& e) {
  const double duration_s = ns_to_seconds(e.end_ns - e.begin_ns);
  if (tallied(e.contact)) of_kind(collisions_.seconds, e.contact.kind) += duration_s;
  recorder_.begin('X').add(e.end_ns).add(static_cast<std::int64_t>(e.contact.robot)).add(to_string(e.contact.kind))
      .add(static_cast<std::int64_t>(e.contact.other)).add(duration_s).end();
}

void RunMetrics::mh_plan(TimeNs now, int robot, bool ok) {
  Streak& s = streaks_[static_cast<std::size_t>(robot)];
  if (!ok) {
    if (s.since < 0) s.since = now;
    ++s.plans;
    return;
  }
  if (s.since >= 0) end_streak(now, robot, false);
}

void RunMetrics::end_streak(TimeNs now, int robot, bool open) {
  Streak& s = streaks_[static_cast<std::size_t>(robot)];
  const double duration_s = ns_to_seconds(now - s.since);
  s.longest_s = std::max(s.longest_s, duration_s);
  if (duration_s > kFailureStreakLog_s) {
    ++streaks_logged_;
    recorder_.begin('P').add(now).add(robot).add("mh").add("failure_streak").add(duration_s)
        .add(static_cast<std::int64_t>(s.plans)).add(open ? "open" : "ended").end();
  }
  s.since = -1;
  s.plans = 0;
}

void RunMetrics::clearances(const std::vector<double>& per_robot) {
  for (double c : per_robot) min_clearance_ = std::min(min_clearance_, c);
}

void RunMetrics::finish(TimeNs now) {
  if (finished_) return;
  for (std::size_t i = 0; i < streaks_.size(); ++i)
    if (streaks_[i].since >= 0) end_streak(now, static_cast<int>(i), true);
  recorder_.begin('E').add(now).end();
  finished_ = true;
  end_ns_ = now;
}

void RunMetrics::fill(TimeNs now, RunSummary& s) const {
  s.tasks = tasks_.summarize(now);
  s.collisions = collisions_;
  const auto& active = tracker_.active();
  for (std::size_t k = 0; k < active.size(); ++k)
    if (tallied(active[k]))
      of_kind(s.collisions.seconds, active[k].kind) += ns_to_seconds(now - tracker_.active_since()[k]);
  s.min_clearance_m = min_clearance_;
  s.per_robot.assign(streaks_.size(), RobotSummary{});
  for (std::size_t i = 0; i < streaks_.size(); ++i) {
    RobotSummary& r = s.per_robot[i];
    r.robot = static_cast<int>(i);
    r.collision_episodes = robot_episodes_[i];
    const RobotTaskState st = tasks_.state(static_cast<int>(i), now);
    r.has_task = st.has_task;
    r.task_age_s = st.task_age_s;
    r.idle_s = st.idle_s;
    r.deadlocked = st.deadlocked;
    r.starved = st.starved;
    const Streak& k = streaks_[i];
    r.longest_failure_streak_s = std::max(k.longest_s, k.since >= 0 ? ns_to_seconds(now - k.since) : 0.0);
    s.mh.longest_failure_streak_s = std::max(s.mh.longest_failure_streak_s, r.longest_failure_streak_s);
  }
  for (const TaskRecord& t : tasks_.records()) {
    RobotSummary& r = s.per_robot[static_cast<std::size_t>(t.robot)];
    if (t.collisions > 0) ++r.tasks_collided;
    else if (t.abandoned) ++r.tasks_abandoned;
    else if (t.reached()) ++r.tasks_completed;
  }
  s.mh.failure_streaks_logged = streaks_logged_;
  s.finished = finished_;
  s.clean = s.collisions.episodes == 0 && s.tasks.robots_deadlocked == 0 && s.tasks.tasks_abandoned == 0;
}

}  // namespace mrnav::sim
