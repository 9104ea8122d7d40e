// The peer-benchmark metrics (see peer_metrics.hpp).
#include "mrnav/sim/peer_metrics.hpp"

#include <algorithm>
#include <limits>

namespace mrnav::sim {

PeerMetrics::PeerMetrics(const PeerMetricsParams& params, std::vector<Eigen::Vector3d> goals, std::vector<double> start_s)
    : params_(params),
      goals_(std::move(goals)),
      start_s_(std::move(start_s)),
      tracks_(goals_.size()),
      close_(goals_.size() * goals_.size(), 0),
      at_goal_(goals_.size(), 0),
      min_linf_(std::numeric_limits<double>::infinity()) {}

void PeerMetrics::positions(TimeNs now, const std::vector<Eigen::Vector3d>& p) {
  const std::size_t n = goals_.size();
  bool all = true;
  for (std::size_t i = 0; i < n; ++i) {
    at_goal_[i] = (p[i] - goals_[i]).norm() <= params_.goal_tolerance_m;
    all = all && at_goal_[i];
    for (std::size_t j = i + 1; j < n; ++j) {
      const double d = (p[i] - p[j]).cwiseAbs().maxCoeff();
      min_linf_ = std::min(min_linf_, d);
      std::uint8_t& c = close_[i * n + j];
      const bool now_close = d < params_.separation_linf_m;
      if (now_close && !c) ++violations_;  // one per episode, however long it lasts
      c = now_close;
    }
  }
  if (all && arrived_at_ < 0 && n > 0) arrived_at_ = now;
}

// Velocity differences give the acceleration, their differences the jerk; the first two samples
// after the start only seed them.
void PeerMetrics::sample(TimeNs now, int robot, const Eigen::Vector3d& p, const Eigen::Vector3d& v) {
  Track& t = tracks_[static_cast<std::size_t>(robot)];
  if (ns_to_seconds(now) < start_s_[static_cast<std::size_t>(robot)] - 1e-12) return;
  const double dt = params_.sample_period_s;
  const bool stopped = v.head<2>().norm() < params_.stop_speed_mps;
  if (t.samples > 0) {
    t.distance_m += (p - t.p).head<2>().norm();
    if (stopped && !t.stopped) ++t.stops;
    const Eigen::Vector3d a = (v - t.v) / dt;
    t.accel_sq += a.squaredNorm() * dt;
    if (t.samples > 1) t.jerk_sq += ((a - t.a) / dt).squaredNorm() * dt;
    t.a = a;
  }
  t.p = p;
  t.v = v;
  t.stopped = stopped;
  ++t.samples;
}

PeerSummary PeerMetrics::summary(bool stopped_early) const {
  PeerSummary s;
  s.enabled = true;
  s.sample_period_s = params_.sample_period_s;
  s.min_linf_m = std::isfinite(min_linf_) ? min_linf_ : 0.0;
  s.linf_violations = violations_;
  s.all_arrived = arrived_at_ >= 0;
  s.stopped_early = stopped_early;
  if (s.all_arrived) {
    const double first = start_s_.empty() ? 0.0 : *std::min_element(start_s_.begin(), start_s_.end());
    s.travel_time_s = ns_to_seconds(arrived_at_) - first;
  }
  const double n = static_cast<double>(std::max<std::size_t>(1, tracks_.size()));
  for (std::size_t i = 0; i < tracks_.size(); ++i) {
    const Track& t = tracks_[i];
    s.robots_arrived += at_goal_[i] ? 1 : 0;
    s.distance_mean_m += t.distance_m / n;
    // A stop that lasts to the end is the final one (at the goal, or waiting there when time ran out).
    s.stops_mean += (t.stops - (t.stopped && t.stops > 0 ? 1 : 0)) / n;
    s.accel_sq_mean += t.accel_sq / n;
    s.jerk_sq_mean += t.jerk_sq / n;
  }
  return s;
}

}  // namespace mrnav::sim
