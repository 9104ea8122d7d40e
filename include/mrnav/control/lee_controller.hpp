// Geometric tracking controller on SE(3) (Lee, Leok, McClamroch, CDC 2010) in RotorS' form, with
// the seam for the safety filter (DESIGN §4): desired_acceleration() → SH → finish().
#pragma once

#include <Eigen/Core>

#include "mrnav/control/allocation.hpp"
#include "mrnav/model/vehicle.hpp"

namespace mrnav::control {

using model::QuadState;
using model::RotorArray;

/// One sample of the reference trajectory, world frame.
struct ReferenceSample {
  Eigen::Vector3d p = Eigen::Vector3d::Zero();  ///< position p_r [m]
  Eigen::Vector3d v = Eigen::Vector3d::Zero();  ///< velocity v_r [m/s] (feed-forward)
  Eigen::Vector3d a = Eigen::Vector3d::Zero();  ///< acceleration a_r [m/s²] (feed-forward)
  double yaw = 0.0;                             ///< heading ψ_r [rad]
  double yaw_rate = 0.0;                        ///< ψ̇_r [rad/s]
};

/// What the controller commands in one control period.
struct ControlOutput {
  double thrust_N = 0.0;                               ///< collective thrust T [N], ≥ 0
  Eigen::Vector3d torque_Nm = Eigen::Vector3d::Zero();  ///< body torque M [N m]
  RotorArray rotor_speed_cmd{};                        ///< allocated rotor speeds [rad/s]
  bool saturated = false;  ///< any of the three limits below was active
  bool tilt_limited = false;    ///< the desired thrust direction was tilted back to max_tilt_rad
  bool thrust_limited = false;  ///< the specific thrust was clamped to [min_thrust_accel, f_max]
  bool rotor_limited = false;   ///< allocation clamped some ω² to [0, ω_max²]
  Eigen::Vector3d thrust_accel = Eigen::Vector3d::Zero();  ///< f = a_safe + g e3 after limits, world [m/s²]
  Eigen::Matrix3d desired_rotation = Eigen::Matrix3d::Identity();  ///< R_d
  Eigen::Vector3d attitude_error = Eigen::Vector3d::Zero();  ///< e_R = ½ vee(R_dᵀR − RᵀR_d)
  Eigen::Vector3d rate_error = Eigen::Vector3d::Zero();      ///< e_Ω = Ω − RᵀR_d Ω_d [rad/s]
};

/// Stateless (no integrator), allocation-free after construction, thread-compatible.
///
///   a_des = −(k_p∘e_p + k_v∘e_v)/m + a_r                    (e_p = p − p_r, e_v = v − v_r)
///   f     = limits(a_safe + g e3)    tilt ≤ max_tilt, f_z ≥ min_thrust_accel, |f| ≤ f_max
///   b3d = f/|f|, b1c = (cos ψ_r, sin ψ_r, 0), b2d = b3d × b1c /‖·‖, R_d = [b2d × b3d, b2d, b3d]
///   T = m f·R e3,  e_R = ½ vee(R_dᵀR − RᵀR_d),  e_Ω = Ω − RᵀR_d Ω_d,  Ω_d = (0, 0, ψ̇_r)
///   M = −k_R∘e_R − k_Ω∘e_Ω + Ω × JΩ,  then Allocation.
/// Unlike RotorS: the gyroscopic term is present, e_Ω uses RᵀR_d (not R_dᵀR), tilt and thrust are
/// saturated.
class LeeController {
 public:
  /// @throws std::invalid_argument if the parameters do not validate or gravity is not > 0.
  explicit LeeController(const model::VehicleParams& params, double gravity_mps2 = 9.81);

  /// The acceleration the position loop wants, world frame, gravity removed [m/s²]. This is what
  /// the safety filter receives.
  Eigen::Vector3d desired_acceleration(const QuadState& state, const ReferenceSample& ref) const;

  /// Attitude, thrust, torque and rotor speeds for the (safe) acceleration, world frame, gravity
  /// removed [m/s²]. ref supplies only yaw and yaw_rate here.
  ControlOutput finish(const QuadState& state, const ReferenceSample& ref,
                       const Eigen::Vector3d& safe_acceleration) const;

  /// finish(state, ref, desired_acceleration(state, ref)): the controller with SH off.
  ControlOutput compute(const QuadState& state, const ReferenceSample& ref) const {
    return finish(state, ref, desired_acceleration(state, ref));
  }

  const model::VehicleParams& params() const { return params_; }
  const Allocation& allocation() const { return allocation_; }
  double gravity_mps2() const { return g_; }
  /// Upper bound on the specific thrust |f| [m/s²]: max_thrust_fraction n k_f ω_max² / m.
  double max_thrust_accel_mps2() const { return f_max_; }

 private:
  model::VehicleParams params_;
  Allocation allocation_;
  double g_;
  double f_max_;
  double tan_max_tilt_;
  Eigen::Vector3d inertia_;
};

}  // namespace mrnav::control
