// Task bookkeeping and latency histograms (see metrics.hpp).
#include "mrnav/sim/metrics.hpp"

#include <algorithm>
#include <cmath>

namespace mrnav::sim {

int LatencyHistogram::bucket_of(double v) {
  if (!(v > 0.0)) return 0;
  int e = 0;
  const double m = std::frexp(v, &e);  // v = m 2^e, m in [0.5, 1)
  if (e <= kMinExp) return 0;
  if (e > kMaxExp) return kBuckets - 1;
  const int sub = std::min(kSub - 1, static_cast<int>((m - 0.5) * 2.0 * kSub));
  return 1 + (e - kMinExp - 1) * kSub + sub;
}

double LatencyHistogram::bucket_mid(int b) {
  if (b <= 0) return 0.0;
  const int e = (b - 1) / kSub + kMinExp + 1;
  const int sub = (b - 1) % kSub;
  const double m = 0.5 + (sub + 0.5) / (2.0 * kSub);
  return std::ldexp(m, e);
}

void LatencyHistogram::add(double v) {
  ++buckets_[bucket_of(v)];
  ++count_;
  sum_ += v;
  max_ = std::max(max_, v);
}

double LatencyHistogram::quantile(double q) const {
  if (count_ == 0) return 0.0;
  if (q >= 1.0) return max_;
  const auto rank = static_cast<std::uint64_t>(std::ceil(q * static_cast<double>(count_)));
  std::uint64_t seen = 0;
  for (int b = 0; b < kBuckets; ++b) {
    seen += buckets_[b];
    if (seen >= std::max<std::uint64_t>(rank, 1)) return std::min(bucket_mid(b), max_);
  }
  return max_;
}

void LatencyHistogram::merge(const LatencyHistogram& o) {
  for (int b = 0; b < kBuckets; ++b) buckets_[b] += o.buckets_[b];
  count_ += o.count_;
  sum_ += o.sum_;
  max_ = std::max(max_, o.max_);
}

TaskBook::TaskBook(int robots, const TaskParams& params, std::vector<int> task_limits)
    : params_(params),
      current_(static_cast<std::size_t>(robots), -1),
      idle_since_(static_cast<std::size_t>(robots), 0),
      ended_(static_cast<std::size_t>(robots), 0),
      task_limits_(std::move(task_limits)) {
  task_limits_.resize(static_cast<std::size_t>(robots), -1);
}

void TaskBook::assign(int robot, int task_id, TimeNs assigned_ns, double desired_duration_s, bool in_contact) {
  TaskRecord r;
  r.robot = robot;
  r.task_id = task_id;
  r.assigned_ns = assigned_ns;
  r.desired_duration_s = desired_duration_s;
  r.collisions = in_contact ? 1 : 0;
  current_[robot] = static_cast<long>(records_.size());
  records_.push_back(r);
}

bool TaskBook::reach(int robot, TimeNs now) {
  if (current_[robot] < 0) return false;
  records_[current_[robot]].ended_ns = now;
  current_[robot] = -1;
  idle_since_[robot] = now;
  ++ended_[robot];
  return true;
}

bool TaskBook::abandon(int robot, TimeNs now) {
  if (current_[robot] < 0) return false;
  TaskRecord& r = records_[current_[robot]];
  r.ended_ns = now;
  r.abandoned = true;
  current_[robot] = -1;
  idle_since_[robot] = now;
  ++ended_[robot];
  return true;
}

bool TaskBook::collision(int robot) {
  if (current_[robot] < 0) {
    ++collisions_outside_tasks_;
    return false;
  }
  ++records_[current_[robot]].collisions;
  return true;
}

RobotTaskState TaskBook::state(int robot, TimeNs now) const {
  RobotTaskState s;
  if (const TaskRecord* r = current(robot)) {
    s.has_task = true;
    s.task_age_s = ns_to_seconds(now - r->assigned_ns);
    const double limit = std::max(params_.deadlock_min_s, params_.deadlock_factor * r->desired_duration_s);
    s.deadlocked = s.task_age_s > limit;
    return s;
  }
  const int limit = task_limits_[robot];
  if (limit >= 0 && ended_[robot] >= limit) return s;  // no further task is expected
  s.idle_s = ns_to_seconds(now - idle_since_[robot]);
  s.starved = s.idle_s > params_.deadlock_min_s;
  s.deadlocked = s.starved;
  return s;
}

TaskSummary TaskBook::summarize(TimeNs now) const {
  TaskSummary s;
  s.robots = static_cast<int>(current_.size());
  double sum = 0;
  for (const auto& r : records_) {
    if (r.collisions > 0) {
      ++s.tasks_collided;
      if (r.running()) ++s.tasks_collided_unfinished;
    } else if (r.running()) {
      ++s.tasks_unfinished;
    } else if (r.abandoned) {
      ++s.tasks_abandoned;
    } else {
      ++s.tasks_completed;
      sum += r.duration_s();
    }
  }
  s.tasks = s.tasks_completed + s.tasks_collided + s.tasks_abandoned;
  for (int i = 0; i < s.robots; ++i) {
    const RobotTaskState st = state(i, now);
    s.robots_deadlocked += st.deadlocked ? 1 : 0;
    s.robots_starved += st.starved ? 1 : 0;
  }
  s.avg_navigation_duration_s = s.tasks_completed ? sum / s.tasks_completed : 0.0;
  return s;
}

}  // namespace mrnav::sim
