// The tracks SH reads: a noiseless sensor passes through, a noisy one is smoothed without bias
// on a body moving at constant velocity, and a track restarts after the body was out of sight.
#include <gtest/gtest.h>

#include <cmath>

#include "mrnav/core/rng.hpp"
#include "mrnav/robot/tracker.hpp"

namespace mrnav::robot {
namespace {

using V = Eigen::Vector3d;

constexpr double kDt = 0.005;  // the control period

TEST(Tracker, ANoiselessSensorPassesEveryObservationThrough) {
  Tracker tracker(0.5, 0.1);
  tracker.set_noise(0.0, 0.0);
  EXPECT_TRUE(tracker.passthrough());
  for (int n = 0; n < 10; ++n) {
    V p(1.0 + n, -2.0, 0.5 * n), v(0.3 * n, 1.0, -n);
    const V p0 = p, v0 = v;
    tracker.update(7, n * kDt, p, v);
    EXPECT_EQ(p, p0);
    EXPECT_EQ(v, v0);
  }
}

/// RMS error of the tracked and the raw velocity of a body moving at constant velocity.
struct Errors {
  double tracked_v = 0.0, raw_v = 0.0, tracked_p = 0.0, raw_p = 0.0, mean_v = 0.0;
};

Errors track_constant_velocity(double sigma_p, double sigma_v, double accel_std) {
  Tracker tracker(accel_std, 0.1);
  tracker.set_noise(sigma_p, sigma_v);
  Rng rng(42);
  const V p0(2.0, -1.0, 1.5), vel(0.5, -0.3, 0.05);
  Errors e;
  int counted = 0;
  for (int n = 0; n < 4000; ++n) {
    const double t = n * kDt;
    const V truth = p0 + t * vel;
    V p = truth, v = vel;
    for (int k = 0; k < 3; ++k) {
      p[k] += rng.normal(0.0, sigma_p);
      v[k] += rng.normal(0.0, sigma_v);
    }
    const V raw_p = p, raw_v = v;
    tracker.update(3, t, p, v);
    if (n < 400) continue;  // past the start-up
    ++counted;
    e.tracked_v += (v - vel).squaredNorm();
    e.raw_v += (raw_v - vel).squaredNorm();
    e.tracked_p += (p - truth).squaredNorm();
    e.raw_p += (raw_p - truth).squaredNorm();
    e.mean_v += v[0] - vel[0];
  }
  e.tracked_v = std::sqrt(e.tracked_v / counted);
  e.raw_v = std::sqrt(e.raw_v / counted);
  e.tracked_p = std::sqrt(e.tracked_p / counted);
  e.raw_p = std::sqrt(e.raw_p / counted);
  e.mean_v /= counted;
  return e;
}

TEST(Tracker, ANoisySensorIsSmoothedWithoutBias) {
  const Errors e = track_constant_velocity(0.05, 0.1, 1.0);
  // The discrete white-noise-acceleration filter at 200 Hz with σ_a = 1 m/s² against σ_p =
  // 0.05 m, σ_v = 0.1 m/s: the velocity's error is about a sixth of the sensor's.
  EXPECT_LT(e.tracked_v, 0.25 * e.raw_v);
  EXPECT_LT(e.tracked_p, 0.5 * e.raw_p);
  EXPECT_LT(std::abs(e.mean_v), 0.01);
}

TEST(Tracker, ALargerAssumedAccelerationSmoothsLess) {
  const Errors calm = track_constant_velocity(0.05, 0.1, 1.0);
  const Errors agile = track_constant_velocity(0.05, 0.1, 5.0);
  EXPECT_LT(calm.tracked_v, agile.tracked_v);
}

TEST(Tracker, AVelocityOnlyNoiseLeavesThePositionAlmostAsSensed) {
  const Errors e = track_constant_velocity(0.0, 0.1, 1.0);
  EXPECT_LT(e.tracked_p, 1e-3);
  EXPECT_LT(e.tracked_v, 0.5 * e.raw_v);
}

TEST(Tracker, ATurningBodyIsFollowedWithASmallLag) {
  // A body on a circle of radius 1 m at 0.6 m/s (0.36 m/s² towards the centre), noiseless but
  // tracked as if the sensor had noise, with the default σ_a: the estimate trails the truth by
  // a few cm/s.
  Tracker tracker(TrackerParams{}.obstacle_accel_std_mps2, 0.1);
  tracker.set_noise(0.05, 0.1);
  const double speed = 0.6, radius = 1.0, w = speed / radius;
  double worst = 0.0;
  for (int n = 0; n < 4000; ++n) {
    const double t = n * kDt;
    const V truth_v(-speed * std::sin(w * t), speed * std::cos(w * t), 0.0);
    V p(radius * std::cos(w * t), radius * std::sin(w * t), 1.0), v = truth_v;
    tracker.update(0, t, p, v);
    if (n > 400) worst = std::max(worst, (v - truth_v).norm());
  }
  EXPECT_LT(worst, 0.05);
}

TEST(Tracker, ABodyOutOfSightStartsANewTrack) {
  Tracker tracker(0.5, 0.1);
  tracker.set_noise(0.05, 0.1);
  V p(0.0, 0.0, 1.0), v(1.0, 0.0, 0.0);
  for (int n = 0; n < 100; ++n) {
    p = V(n * kDt, 0.0, 1.0);
    v = V(1.0, 0.0, 0.0);
    tracker.update(5, n * kDt, p, v);
  }
  // Seen again 1 s later somewhere else, moving the other way: taken as observed.
  V q(-3.0, 2.0, 1.0), w(-1.0, 0.0, 0.0);
  tracker.update(5, 1.5, q, w);
  EXPECT_EQ(q, V(-3.0, 2.0, 1.0));
  EXPECT_EQ(w, V(-1.0, 0.0, 0.0));
  // Another id has its own track.
  V r(9.0, 9.0, 1.0), u(0.0, 0.0, 0.0);
  tracker.update(6, 1.5, r, u);
  EXPECT_EQ(r, V(9.0, 9.0, 1.0));
}

}  // namespace
}  // namespace mrnav::robot
