// Constant-velocity Kalman filters of the moving bodies the safety filter sees, one per sensed id.
//
// SH's rows and its escape roll-outs read each body's position and velocity at every control
// tick. A sensor with white noise on both gives every tick a different body: a 1 s roll-out of a
// box whose velocity is off by 0.1 m/s ends 0.1 m away, as much as the margins the escape ranks
// its ways out by, so its choice jumps from tick to tick. A track per body, with the sensor's own
// noise figures as the measurement noise, smooths what SH reads and lags it only as much as the
// body's assumed acceleration allows. With a noiseless sensor the tracker passes every
// observation through unchanged.
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <limits>
#include <vector>

#include <Eigen/Core>

#include "mrnav/core/fields.hpp"

namespace mrnav::robot {

/// How the robot tracks the moving bodies it senses (the sensor's noise figures come from the
/// sensor, OnboardStack::set_sensor_noise).
struct TrackerParams {
  /// σ_a: std of a moving obstacle's acceleration per axis, the tracks' process noise [m/s²], > 0.
  /// Teammates are tracked with their vehicle's α instead.
  double obstacle_accel_std_mps2 = 1.0;
  double forget_s = 0.1;  ///< a body unseen for longer than this starts a new track [s], > 0

  template <class V>
  void visit_fields(V& v) {
    v.field("obstacle_accel_std_mps2", obstacle_accel_std_mps2,
            "std of a moving obstacle's acceleration per axis, the tracks' process noise [m/s²]", range::in(1e-6, 1e3));
    v.field("forget_s", forget_s, "a body unseen for longer than this starts a new track [s]", range::in(1e-6, 1e7));
  }
};

/// One track per id. An observation's position and velocity are both measured (H = I) with
/// independent noise σ_p, σ_v per axis; between observations the body moves at constant velocity
/// driven by white acceleration of std σ_a (the discrete white-noise-acceleration model), each
/// axis separately. Not thread-safe; nothing allocates once reserve() has seen the largest id.
class Tracker {
 public:
  Tracker() = default;
  /// `accel_std` is σ_a [m/s²] (> 0), `forget_s` the age after which a track restarts [s].
  Tracker(double accel_std, double forget_s) : accel_var_(accel_std * accel_std), forget_s_(forget_s) {}

  /// The sensor's noise std per component: position [m] and velocity [m/s], both >= 0. Both 0:
  /// observations pass through unchanged.
  void set_noise(double position_std_m, double velocity_std_mps) {
    // A component measured without noise gets a tiny one, so that the gain stays defined.
    constexpr double kFloor = 1e-8;
    passthrough_ = position_std_m <= 0.0 && velocity_std_mps <= 0.0;
    r_pp_ = std::max(position_std_m * position_std_m, kFloor);
    r_vv_ = std::max(velocity_std_mps * velocity_std_mps, kFloor);
  }
  bool passthrough() const { return passthrough_; }

  /// Room for ids below `ids` (none is needed while observations pass through).
  void reserve(std::size_t ids) {
    if (!passthrough_ && tracks_.size() < ids) tracks_.resize(ids);
  }

  /// Filters the observation (p, v) of body `id` at time `t` [s] in place: on return they hold
  /// the track's estimate.
  void update(std::uint32_t id, double t, Eigen::Vector3d& p, Eigen::Vector3d& v) {
    if (passthrough_) return;
    if (tracks_.size() <= id) tracks_.resize(static_cast<std::size_t>(id) + 1);
    Track& track = tracks_[id];
    const double dt = t - track.t;
    const bool fresh = !(dt >= 0.0 && dt <= forget_s_);
    track.t = t;
    for (int k = 0; k < 3; ++k) {
      Axis& a = track.axes[static_cast<std::size_t>(k)];
      if (fresh) a = Axis{p[k], v[k], r_pp_, 0.0, r_vv_};
      else update_axis(a, dt, p[k], v[k]);
      p[k] = a.p;
      v[k] = a.v;
    }
  }

 private:
  struct Axis {
    double p = 0.0, v = 0.0;             // the estimate
    double c_pp = 0.0, c_pv = 0.0, c_vv = 0.0;  // its covariance
  };
  struct Track {
    double t = -std::numeric_limits<double>::infinity();  // the last observation [s]
    std::array<Axis, 3> axes{};
  };

  void update_axis(Axis& a, double dt, double zp, double zv) const {
    // Predict: x⁻ = F x, P⁻ = F P Fᵀ + Q with F = [1 dt; 0 1], Q = σ_a² [dt⁴/4 dt³/2; dt³/2 dt²].
    const double dt2 = dt * dt;
    const double pp = a.c_pp + 2.0 * dt * a.c_pv + dt2 * a.c_vv + accel_var_ * dt2 * dt2 / 4.0;
    const double pv = a.c_pv + dt * a.c_vv + accel_var_ * dt2 * dt / 2.0;
    const double vv = a.c_vv + accel_var_ * dt2;
    const double xp = a.p + dt * a.v, xv = a.v;
    // Update with H = I: K = P⁻ S⁻¹, S = P⁻ + R; x = x⁻ + K (z − x⁻); P = (I − K) P⁻ = P⁻ S⁻¹ R.
    const double s_pp = pp + r_pp_, s_vv = vv + r_vv_, s_pv = pv;
    const double det = s_pp * s_vv - s_pv * s_pv;
    const double i_pp = s_vv / det, i_pv = -s_pv / det, i_vv = s_pp / det;
    const double k_pp = pp * i_pp + pv * i_pv, k_pv = pp * i_pv + pv * i_vv;
    const double k_vp = pv * i_pp + vv * i_pv, k_vv = pv * i_pv + vv * i_vv;
    const double ep = zp - xp, ev = zv - xv;
    a.p = xp + k_pp * ep + k_pv * ev;
    a.v = xv + k_vp * ep + k_vv * ev;
    a.c_pp = (1.0 - k_pp) * pp - k_pv * pv;
    a.c_pv = (1.0 - k_pp) * pv - k_pv * vv;
    a.c_vv = -k_vp * pv + (1.0 - k_vv) * vv;
  }

  std::vector<Track> tracks_;
  double accel_var_ = 0.25, forget_s_ = 0.1;
  double r_pp_ = 0.0, r_vv_ = 0.0;
  bool passthrough_ = true;
};

}  // namespace mrnav::robot
