// Rigid-body dynamics of the quadrotors on ODE (DESIGN §5): one world, one body per vehicle, no
// geoms or contacts, fixed step dWorldStep; each step the motor model turns the latest rotor
// commands into a body wrench.
#pragma once

#include <memory>

#include <Eigen/Core>

#include "mrnav/model/motor_model.hpp"
#include "mrnav/model/vehicle.hpp"

namespace mrnav::sim {

/// World-level settings of the rigid-body simulation.
struct QuadrotorDynamicsParams {
  double gravity_mps2 = 9.81;  ///< gravity magnitude, along world −z [m/s²], ≥ 0
};

/// The vehicles' physics. Owns its ODE world (and an OdeLibrary reference, so ODE stays initialised
/// while it lives). Deterministic: the same calls give bit-identical states. step() allocates
/// nothing after the first call; add() may allocate. Move-only. Vehicle indices are the values
/// add() returned (0, 1, …, in order); an index out of range is a programming error (asserted).
class QuadrotorDynamics {
 public:
  /// @throws std::invalid_argument for a bad gravity, std::runtime_error if ODE fails.
  explicit QuadrotorDynamics(const QuadrotorDynamicsParams& params = {});
  ~QuadrotorDynamics();
  QuadrotorDynamics(QuadrotorDynamics&&) noexcept;
  QuadrotorDynamics& operator=(QuadrotorDynamics&&) noexcept;
  QuadrotorDynamics(const QuadrotorDynamics&) = delete;
  QuadrotorDynamics& operator=(const QuadrotorDynamics&) = delete;

  /// Adds a vehicle at rest, level, heading yaw_rad, rotors stopped and commanded to 0.
  /// Returns its index. @throws std::invalid_argument if the parameters do not validate.
  int add(const model::VehicleParams& params, const Eigen::Vector3d& position_m, double yaw_rad = 0.0);
  /// Number of vehicles.
  int size() const;

  /// Rotor speed commands [rad/s], held until the next call (clamped to [0, ω_max]).
  void set_rotor_commands(int i, const model::RotorArray& commands_radps);
  /// Overrides the rotor speeds (initial condition, e.g. hover_rotor_speed) [rad/s].
  void set_rotor_speeds(int i, const model::RotorArray& speeds_radps);
  /// Overrides the rigid-body state (position, attitude, world velocity, body rates).
  void set_state(int i, const model::QuadState& state);
  /// Uniform wind, world frame [m/s]; enters the rotor drag and rolling moment. Default 0.
  void set_wind(const Eigen::Vector3d& wind_world_mps);

  /// Advances every vehicle by dt_s (> 0; call it with one fixed value): motor model update from
  /// the latest commands → body force/torque → dWorldStep.
  void step(double dt_s);

  /// Position, attitude, world velocity and body rates of vehicle i.
  model::QuadState state(int i) const;
  /// Rotor speeds of vehicle i after the last step [rad/s].
  const model::RotorArray& rotor_speeds(int i) const;
  /// The body-frame force and torque applied to vehicle i in the last step.
  const model::Wrench& applied_wrench(int i) const;
  /// Parameters vehicle i was added with.
  const model::VehicleParams& params(int i) const;
  double gravity_mps2() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace mrnav::sim
