// Lee geometric controller (Lee, Leok, McClamroch 2010; DESIGN §4): position loop, thrust vector
// limits, desired attitude, attitude loop with the gyroscopic term, allocation.
#include "mrnav/control/lee_controller.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace mrnav::control {
namespace {

Eigen::Vector3d vee(const Eigen::Matrix3d& s) { return Eigen::Vector3d(s(2, 1), s(0, 2), s(1, 0)); }

}  // namespace

LeeController::LeeController(const model::VehicleParams& params, double gravity_mps2)
    : params_(params), allocation_(params), g_(gravity_mps2) {
  if (!(std::isfinite(gravity_mps2) && gravity_mps2 > 0.0)) {
    throw std::invalid_argument("LeeController: gravity_mps2 = " + std::to_string(gravity_mps2) +
                                ": expected a finite value > 0");
  }
  f_max_ = params.max_thrust_fraction * model::max_total_thrust_N(params) / params.mass_kg;
  if (!(f_max_ > g_)) {
    throw std::invalid_argument("LeeController: the thrust limit (" + std::to_string(f_max_) +
                                " m/s^2) does not exceed gravity (" + std::to_string(g_) + ")");
  }
  tan_max_tilt_ = std::tan(params.max_tilt_rad);
  inertia_ = params.inertia_kgm2;
}

Eigen::Vector3d LeeController::desired_acceleration(const QuadState& s,
                                                    const ReferenceSample& ref) const {
  const Eigen::Vector3d e_p = s.p - ref.p;
  const Eigen::Vector3d e_v = s.v - ref.v;
  const model::LeeGains& k = params_.gains;
  return ref.a - (k.k_position.cwiseProduct(e_p) + k.k_velocity.cwiseProduct(e_v)) / params_.mass_kg;
}

ControlOutput LeeController::finish(const QuadState& s, const ReferenceSample& ref,
                                    const Eigen::Vector3d& safe_acceleration) const {
  ControlOutput out;

  // ---- specific thrust vector f = a + g e3, limited: altitude has priority over the horizontal.
  Eigen::Vector3d f = safe_acceleration;
  if (!f.allFinite()) {  // a broken upstream module must not take the vehicle with it
    f.setZero();
    out.thrust_limited = true;
  }
  f.z() += g_;
  const double f_min = params_.min_thrust_accel_mps2;
  if (f.z() < f_min) {
    f.z() = f_min;
    out.thrust_limited = true;
  }
  const double horizontal = std::hypot(f.x(), f.y());
  const double max_horizontal_tilt = f.z() * tan_max_tilt_;
  double scale = 1.0;
  if (horizontal > max_horizontal_tilt) {
    scale = max_horizontal_tilt / horizontal;
    out.tilt_limited = true;
  }
  if (f.z() > f_max_) {
    f.z() = f_max_;
    scale = 0.0;
    out.thrust_limited = true;
  } else {
    const double max_horizontal_thrust = std::sqrt(f_max_ * f_max_ - f.z() * f.z());
    if (scale * horizontal > max_horizontal_thrust) {
      scale = max_horizontal_thrust / horizontal;
      out.thrust_limited = true;
    }
  }
  f.x() *= scale;
  f.y() *= scale;
  out.thrust_accel = f;

  // ---- desired attitude. |b3d × b1c| ≥ cos(max tilt) > 0 because b1c is horizontal.
  const Eigen::Vector3d b3d = f.normalized();
  const Eigen::Vector3d b1c(std::cos(ref.yaw), std::sin(ref.yaw), 0.0);
  const Eigen::Vector3d b2d = b3d.cross(b1c).normalized();
  Eigen::Matrix3d r_d;
  r_d.col(0) = b2d.cross(b3d);
  r_d.col(1) = b2d;
  r_d.col(2) = b3d;
  out.desired_rotation = r_d;

  // ---- thrust along the current body z.
  const Eigen::Matrix3d r = s.q.toRotationMatrix();
  const double m = params_.mass_kg;
  out.thrust_N = std::clamp(m * f.dot(r.col(2)), 0.0, m * f_max_);

  // ---- attitude loop.
  const Eigen::Matrix3d r_dt_r = r_d.transpose() * r;
  out.attitude_error = 0.5 * vee(r_dt_r - r_dt_r.transpose());
  const Eigen::Vector3d omega_d(0.0, 0.0, ref.yaw_rate);
  out.rate_error = s.omega - r_dt_r.transpose() * omega_d;  // RᵀR_d = (R_dᵀR)ᵀ
  const model::LeeGains& k = params_.gains;
  out.torque_Nm = -k.k_attitude.cwiseProduct(out.attitude_error) -
                  k.k_rate.cwiseProduct(out.rate_error) +
                  s.omega.cross(inertia_.cwiseProduct(s.omega));

  out.rotor_limited = allocation_.allocate(out.torque_Nm, out.thrust_N, out.rotor_speed_cmd);
  out.saturated = out.tilt_limited || out.thrust_limited || out.rotor_limited;
  return out;
}

}  // namespace mrnav::control
