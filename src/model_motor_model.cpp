// RotorS-style rotor model: asymmetric first-order speed filter, thrust, drag torque, rotor drag
// (Martin & Salaün 2010) and rolling moment (research/sbc-controller-motor.md §3.1).
#include "mrnav/model/motor_model.hpp"

#include <algorithm>
#include <cmath>

namespace mrnav::model {

MotorModel::MotorModel(const VehicleParams& p)
    : n_(p.rotor_count),
      k_f_(p.thrust_constant),
      k_m_(p.moment_constant_m),
      omega_max_(p.max_rotor_speed_radps),
      tau_up_(p.time_constant_up_s),
      tau_down_(p.time_constant_down_s),
      lambda_(p.rotor_drag_coefficient),
      mu_(p.rolling_moment_coefficient) {
  validate(p);
  for (int i = 0; i < kMaxRotors; ++i) {
    const auto k = static_cast<std::size_t>(i);
    position_[k] = i < n_ ? rotor_position(p.rotors[k]) : Eigen::Vector3d::Zero();
    spin_[k] = i < n_ ? static_cast<double>(static_cast<int>(p.rotors[k].spin)) : 0.0;
  }
}

void MotorModel::set_commands(const RotorArray& commands) {
  for (int i = 0; i < n_; ++i) {
    const auto k = static_cast<std::size_t>(i);
    // NaN maps to 0 (std::clamp would pass it through).
    commands_[k] = commands[k] > 0.0 ? std::min(commands[k], omega_max_) : 0.0;
  }
}

void MotorModel::set_speeds(const RotorArray& speeds) {
  for (int i = 0; i < n_; ++i) {
    const auto k = static_cast<std::size_t>(i);
    speeds_[k] = speeds[k] > 0.0 ? std::min(speeds[k], omega_max_) : 0.0;
  }
}

void MotorModel::update(double dt_s) {
  if (dt_s != cached_dt_) {
    cached_dt_ = dt_s;
    beta_up_ = std::exp(-dt_s / tau_up_);
    beta_down_ = std::exp(-dt_s / tau_down_);
  }
  for (int i = 0; i < n_; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const double beta = commands_[k] > speeds_[k] ? beta_up_ : beta_down_;
    speeds_[k] = beta * speeds_[k] + (1.0 - beta) * commands_[k];
  }
}

Wrench MotorModel::wrench(const Eigen::Vector3d& air_velocity_body,
                          const Eigen::Vector3d& omega_body) const {
  Wrench w;
  for (int i = 0; i < n_; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const double omega = speeds_[k];  // ≥ 0, so |ω| = ω
    const double thrust = k_f_ * omega * omega;
    // Air velocity of the hub, without its component along the rotor axis (body z).
    Eigen::Vector3d v_perp = air_velocity_body + omega_body.cross(position_[k]);
    v_perp.z() = 0.0;
    Eigen::Vector3d force = -(omega * lambda_) * v_perp;
    force.z() += thrust;
    w.force_N += force;
    w.torque_Nm += position_[k].cross(force) - (omega * mu_) * v_perp;
    w.torque_Nm.z() -= spin_[k] * k_m_ * thrust;
  }
  return w;
}

}  // namespace mrnav::model
