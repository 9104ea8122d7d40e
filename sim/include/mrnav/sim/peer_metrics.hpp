// The metrics the decentralized multi-quadrotor planners report on their circle benchmarks (MADER,
// RMADER and the planners they compare with; docs/results/peers.md): the smallest L∞ distance
// between two robot centres and the pairs that came closer than a threshold, checked every physics
// step; the time until every robot is near its goal; per robot the horizontal path length, the
// stops, and the integrals of the squared acceleration and jerk from velocity differences at a
// fixed sample period. Off unless a scenario asks for it (`benchmark.enabled`).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "mrnav/core/fields.hpp"
#include "mrnav/core/time.hpp"

namespace mrnav::sim {

/// Which peer metrics a run keeps, and their thresholds (defaults: the RMADER plotting scripts).
struct PeerMetricsParams {
  bool enabled = false;            ///< keep the metrics (needs a `script`: each robot's last goal is its goal)
  double separation_linf_m = 0.25; ///< two robot centres closer than this in L∞ are a violation [m], >= 0
  double goal_tolerance_m = 0.15;  ///< a robot is at its goal within this distance [m], > 0
  double stop_speed_mps = 0.01;    ///< a robot is stopped below this horizontal speed [m/s], > 0
  double sample_period_s = 0.01;   ///< period of the path, stop, acceleration and jerk samples [s], a multiple of the physics step
  bool stop_when_arrived = false;  ///< end the run at the first instant every robot is at its goal

  template <class V>
  void visit_fields(V& v) {
    v.field("enabled", enabled, "keep the peer-benchmark metrics (needs script: a robot's last goal is its goal)");
    v.field("separation_linf_m", separation_linf_m, "robot centres closer than this in L∞ are a violation [m]",
            range::in(0.0, 1e3));
    v.field("goal_tolerance_m", goal_tolerance_m, "a robot is at its goal within this distance [m]",
            range::in_open_closed(0.0, 1e3));
    v.field("stop_speed_mps", stop_speed_mps, "a robot is stopped below this horizontal speed [m/s]",
            range::in_open_closed(0.0, 1e3));
    v.field("sample_period_s", sample_period_s,
            "period of the path, stop, acceleration and jerk samples, a multiple of the physics step [s]",
            range::in_open_closed(0.0, 10.0));
    v.field("stop_when_arrived", stop_when_arrived, "end the run when every robot is at its goal");
  }
};

/// The peer metrics of a run (summary.json's `benchmark`).
struct PeerSummary {
  bool enabled = false;
  double min_linf_m = 0;         ///< smallest L∞ distance of two robot centres, any physics step [m]
  int linf_violations = 0;       ///< pair episodes closer than separation_linf_m (entry to exit)
  int robots_arrived = 0;        ///< robots at their goal at the end
  bool all_arrived = false;      ///< every robot was at its goal at one instant
  double travel_time_s = 0;      ///< from the first robot's start to that instant (0 if never) [s]
  bool stopped_early = false;    ///< the run ended there (stop_when_arrived)
  double distance_mean_m = 0;    ///< horizontal path length per robot, from its start [m]
  double stops_mean = 0;         ///< stops per robot, the final one excluded
  double accel_sq_mean = 0;      ///< ∫‖a‖²dt per robot [m²/s³]
  double jerk_sq_mean = 0;       ///< ∫‖j‖²dt per robot [m²/s⁵]
  double sample_period_s = 0;    ///< of the samples above [s]

  template <class V>
  void visit_fields(V& v) {
    v.field("enabled", enabled, "the peer-benchmark metrics were kept (scenario benchmark.enabled)");
    v.field("min_linf_m", min_linf_m, "smallest L∞ distance between two robot centres, every physics step [m]");
    v.field("linf_violations", linf_violations, "robot pairs closer than benchmark.separation_linf_m (one per episode)");
    v.field("robots_arrived", robots_arrived, "robots within benchmark.goal_tolerance_m of their last goal at the end");
    v.field("all_arrived", all_arrived, "every robot was within the tolerance of its goal at one instant");
    v.field("travel_time_s", travel_time_s, "from the first robot's start to that instant, 0 if never [s]");
    v.field("stopped_early", stopped_early, "the run ended at that instant (benchmark.stop_when_arrived)");
    v.field("distance_mean_m", distance_mean_m, "horizontal path length per robot from its start [m]");
    v.field("stops_mean", stops_mean, "stops per robot (horizontal speed falling below benchmark.stop_speed_mps; "
                                      "a stop lasting to the end excluded)");
    v.field("accel_sq_mean", accel_sq_mean, "integral of the squared acceleration per robot [m²/s³]");
    v.field("jerk_sq_mean", jerk_sq_mean, "integral of the squared jerk per robot [m²/s⁵]");
    v.field("sample_period_s", sample_period_s, "period of the samples behind distance, stops, acceleration, jerk [s]");
  }
};

/// Accumulates the peer metrics from the robots' true states.
class PeerMetrics {
 public:
  /// `goals[i]`: robot i's goal; `start_s[i]`: when it starts (samples before are ignored).
  PeerMetrics(const PeerMetricsParams& params, std::vector<Eigen::Vector3d> goals, std::vector<double> start_s);

  /// The robots' centres at `now` (every physics step): L∞ separation and arrival.
  void positions(TimeNs now, const std::vector<Eigen::Vector3d>& p);
  /// Robot `robot`'s position and velocity at `now`, every sample_period_s.
  void sample(TimeNs now, int robot, const Eigen::Vector3d& p, const Eigen::Vector3d& v);
  /// Every robot has been at its goal at one instant.
  bool all_arrived() const { return arrived_at_ >= 0; }
  PeerSummary summary(bool stopped_early) const;

 private:
  struct Track {
    bool started = false, stopped = false;
    int samples = 0, stops = 0;
    Eigen::Vector3d p, v, a;
    double distance_m = 0, accel_sq = 0, jerk_sq = 0;
  };
  PeerMetricsParams params_;
  std::vector<Eigen::Vector3d> goals_;
  std::vector<double> start_s_;
  std::vector<Track> tracks_;
  std::vector<std::uint8_t> close_;  ///< per pair (i < j, row by row): closer than the threshold now
  std::vector<std::uint8_t> at_goal_;
  double min_linf_ = 0;
  int violations_ = 0;
  TimeNs arrived_at_ = -1;
};

}  // namespace mrnav::sim
