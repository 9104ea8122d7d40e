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

TaskBook::TaskBook(int robots, const TaskParams& params) : params_(params), current_(robots, -1) {}

void TaskBook::assign(int robot, int task_id, TimeNs now, double desired_duration_s) {
  TaskRecord r;
  r.robot = robot;
  r.task_id = task_id;
  r.assigned_ns = now;
  r.desired_duration_s = desired_duration_s;
  current_[robot] = static_cast<long>(records_.size());
  records_.push_back(r);
}

bool TaskBook::reach(int robot, TimeNs now) {
  if (current_[robot] < 0) return false;
  records_[current_[robot]].ended_ns = now;
  current_[robot] = -1;
  return true;
}

bool TaskBook::abandon(int robot, TimeNs now) {
  if (current_[robot] < 0) return false;
  TaskRecord& r = records_[current_[robot]];
  r.ended_ns = now;
  r.abandoned = true;
  current_[robot] = -1;
  return true;
}

void TaskBook::collision(int robot) {
  if (current_[robot] < 0) {
    ++collisions_outside_tasks_;
    return;
  }
  ++records_[current_[robot]].collisions;
}

bool TaskBook::deadlocked(int robot, TimeNs now) const {
  const TaskRecord* r = current(robot);
  if (!r) return false;
  const double limit = std::max(params_.deadlock_min_s, params_.deadlock_factor * r->desired_duration_s);
  return ns_to_seconds(now - r->assigned_ns) > limit;
}

TaskSummary TaskBook::summarize(TimeNs now) const {
  TaskSummary s;
  s.robots = static_cast<int>(current_.size());
  double sum = 0;
  for (const auto& r : records_) {
    if (r.abandoned) {
      ++s.tasks_abandoned;
    } else if (r.ended()) {
      ++s.tasks;
      if (r.collisions > 0) {
        ++s.tasks_collided;
      } else {
        ++s.tasks_completed;
        sum += r.duration_s();
      }
    } else {
      ++s.tasks_unfinished;
      if (r.collisions > 0) ++s.tasks_unfinished_collided;
    }
  }
  for (int i = 0; i < s.robots; ++i)
    if (deadlocked(i, now)) ++s.robots_deadlocked;
  s.avg_navigation_duration_s = s.tasks_completed ? sum / s.tasks_completed : 0.0;
  return s;
}

}  // namespace mrnav::sim
