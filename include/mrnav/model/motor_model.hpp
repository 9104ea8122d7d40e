// Rotor and motor model of RotorS (research/sbc-controller-motor.md §3.1, DESIGN §4): asymmetric
// first-order rotor speed dynamics, thrust k_f ω², drag torque, rotor drag and rolling moment.
#pragma once

#include <array>

#include <Eigen/Core>

#include "mrnav/model/vehicle.hpp"

namespace mrnav::model {

/// Force and torque on the body, both in the body frame, torque about the centre of mass.
struct Wrench {
  Eigen::Vector3d force_N = Eigen::Vector3d::Zero();    ///< [N], body frame
  Eigen::Vector3d torque_Nm = Eigen::Vector3d::Zero();  ///< [N m], body frame
};

/// The rotors of one vehicle. Per rotor i, every step Δt:
///   ω_cmd clamped to [0, ω_max];  ω ← β ω + (1 − β) ω_cmd,  β = exp(−Δt/τ),
///   τ = τ_up if ω_cmd > ω else τ_down;
/// and, at the new speeds,
///   F_i = k_f ω_i² e3 − |ω_i| λ v⊥_i,   M = Σ r_i × F_i − σ_i k_m k_f ω_i² e3 − |ω_i| μ v⊥_i,
/// with v⊥_i the air velocity of hub i (body frame) without its component along the rotor axis.
/// Allocation-free; copyable; one per vehicle.
class MotorModel {
 public:
  /// @throws std::invalid_argument if the parameters do not validate.
  explicit MotorModel(const VehicleParams& params);

  /// Sets the speed commands [rad/s], clamped to [0, ω_max]; unused entries are ignored.
  void set_commands(const RotorArray& commands_radps);
  /// Sets the rotor speeds directly (initial condition) [rad/s], clamped to [0, ω_max].
  void set_speeds(const RotorArray& speeds_radps);
  /// Advances the rotor speeds by one step of dt_s (> 0) towards the commands.
  void update(double dt_s);

  /// Force and torque at the current rotor speeds. air_velocity_body: velocity of the centre of
  /// mass relative to the air (v − wind), body frame [m/s]; omega_body: body rates [rad/s].
  Wrench wrench(const Eigen::Vector3d& air_velocity_body, const Eigen::Vector3d& omega_body) const;

  const RotorArray& speeds() const { return speeds_; }      ///< current ω_i [rad/s]
  const RotorArray& commands() const { return commands_; }  ///< clamped commands [rad/s]
  int rotor_count() const { return n_; }

 private:
  int n_;
  double k_f_, k_m_, omega_max_, tau_up_, tau_down_, lambda_, mu_;
  std::array<Eigen::Vector3d, kMaxRotors> position_;  // hub positions, body frame
  std::array<double, kMaxRotors> spin_;               // σ_i
  RotorArray commands_{};
  RotorArray speeds_{};
  // β for the last dt, cached so that the fixed-step loop calls exp() twice per run, not per step.
  double cached_dt_ = -1.0, beta_up_ = 0.0, beta_down_ = 0.0;
};

}  // namespace mrnav::model
