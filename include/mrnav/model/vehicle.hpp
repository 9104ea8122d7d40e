// Multirotor vehicle parameters (rigid body, rotors, Lee gains, planning figures), the presets
// Hummingbird / Firefly / Crazyflie 2 (RotorS and CrazyS values, DESIGN §4) and the vehicle state.
#pragma once

#include <array>
#include <string_view>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace mrnav::model {

/// Largest number of rotors a vehicle may have (fixed capacity: nothing on the hot path allocates).
constexpr int kMaxRotors = 8;

/// One value per rotor (speeds [rad/s], commands); entries at index >= rotor_count are unused (0).
using RotorArray = std::array<double, kMaxRotors>;

/// Spin direction seen from above (body +z towards the viewer), the sign σ of DESIGN §4.
enum class Spin : int {
  kCW = -1,   ///< clockwise: reaction (drag) torque on the body along +z
  kCCW = +1,  ///< counter-clockwise: reaction torque along −z
};

/// One rotor: hub position in the body frame (FLU) and spin direction. The rotor axis is body +z.
struct RotorParams {
  double arm_angle_rad = 0.0;  ///< arm direction from body +x, counter-clockwise about +z [rad]
  double arm_length_m = 0.17;  ///< hub distance from the centre of mass in the xy-plane [m], > 0
  double height_m = 0.0;       ///< hub height above the centre of mass [m] (only rotor drag uses it)
  Spin spin = Spin::kCW;       ///< spin direction σ
};

/// Geometric controller gains (Lee, Leok, McClamroch 2010; units as RotorS' yaml: the position
/// terms are divided by the mass, the attitude terms are torques).
struct LeeGains {
  Eigen::Vector3d k_position{4.0, 4.0, 4.0};       ///< k_p per world axis [N/m], > 0
  Eigen::Vector3d k_velocity{2.2, 2.2, 2.2};       ///< k_v per world axis [N s/m], > 0
  Eigen::Vector3d k_attitude{0.7, 0.7, 0.035};     ///< k_R per body axis [N m/rad], > 0
  Eigen::Vector3d k_rate{0.1, 0.1, 0.025};         ///< k_Ω per body axis [N m s/rad], > 0
};

namespace detail {
/// "+" quadrotor: rotor 0 front (+x) CW, 1 left CCW, 2 back CW, 3 right CCW.
inline std::array<RotorParams, kMaxRotors> plus_quad_layout(double arm_m, double height_m) {
  constexpr double kHalfPi = 1.57079632679489661923;
  std::array<RotorParams, kMaxRotors> r{};
  r[0] = {0.0, arm_m, height_m, Spin::kCW};
  r[1] = {kHalfPi, arm_m, height_m, Spin::kCCW};
  r[2] = {2.0 * kHalfPi, arm_m, height_m, Spin::kCW};
  r[3] = {-kHalfPi, arm_m, height_m, Spin::kCCW};
  return r;
}
}  // namespace detail

/// Everything the motor model, the controller, the physics and the planners need to know about
/// one vehicle. In-class defaults are the AscTec Hummingbird of RotorS (DESIGN §4).
struct VehicleParams {
  // ---- rigid body ----
  double mass_kg = 0.716;  ///< total mass (body 0.68 + 4 rotors × 0.009) [kg], > 0
  Eigen::Vector3d inertia_kgm2{0.007, 0.007, 0.012};  ///< principal moments J about body x, y, z [kg m²], > 0

  // ---- rotors and motors ----
  int rotor_count = 4;  ///< number of rotors, 4 ≤ n ≤ kMaxRotors
  std::array<RotorParams, kMaxRotors> rotors = detail::plus_quad_layout(0.17, 0.01);  ///< first rotor_count used
  double thrust_constant = 8.54858e-6;       ///< k_f: thrust = k_f ω² [N/(rad/s)²], > 0
  double moment_constant_m = 0.016;          ///< k_m: drag torque = k_m × thrust [m], ≥ 0
  double max_rotor_speed_radps = 838.0;      ///< ω_max [rad/s], > 0
  double time_constant_up_s = 0.0125;        ///< τ_up, motor speeding up [s], > 0
  double time_constant_down_s = 0.025;       ///< τ_down, motor slowing down [s], > 0
  double rotor_drag_coefficient = 8.06428e-5;      ///< λ: F = −|ω| λ v⊥ [N s²/(m rad)], ≥ 0
  double rolling_moment_coefficient = 1e-6;        ///< μ: M = −|ω| μ v⊥ [N s²/rad], ≥ 0

  // ---- controller ----
  LeeGains gains{};                       ///< Lee controller gains (RotorS Hummingbird yaml)
  double max_tilt_rad = 0.6981317007977318;  ///< tilt limit of the desired attitude (40°) [rad], (0, π/2)
  double max_thrust_fraction = 0.9;       ///< collective thrust limit as a fraction of n k_f ω_max², (0, 1]
  double min_thrust_accel_mps2 = 1.0;     ///< lower bound on the vertical specific thrust commanded [m/s²], > 0

  // ---- planning figures (LH / MH / SH) ----
  Eigen::Vector3d box_size_m{0.5, 0.5, 0.3};  ///< full extents of the planning box [m], > 0
  double max_speed_mps = 3.0;                 ///< speed limit used by the planners [m/s], > 0
  double max_accel_mps2 = 3.0;  ///< per-axis acceleration bound α for planners and SH [m/s²], > 0,
                                ///< ≤ max_box_acceleration() so that the controller can realise it
};

/// The vehicle's kinematic state, as the controller and the planners see it.
struct QuadState {
  Eigen::Vector3d p = Eigen::Vector3d::Zero();           ///< position, world frame (ENU) [m]
  Eigen::Vector3d v = Eigen::Vector3d::Zero();           ///< velocity, world frame [m/s]
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();  ///< attitude R_WB (body FLU → world), unit
  Eigen::Vector3d omega = Eigen::Vector3d::Zero();       ///< angular velocity, body frame [rad/s]

  /// Rotation matrix R = R_WB of the attitude.
  Eigen::Matrix3d rotation() const { return q.toRotationMatrix(); }
};

/// AscTec Hummingbird (RotorS): 0.716 kg "+" quadrotor. Same as VehicleParams{}.
VehicleParams hummingbird();
/// AscTec Firefly (RotorS): 1.568 kg hexarotor, arms at 30°, 90°, …, −30°, CCW/CW alternating.
VehicleParams firefly();
/// Bitcraze Crazyflie 2 (CrazyS): 27 g "×" quadrotor; Lee gains scaled from the Hummingbird's
/// (see the definition for the derivation) and Förster's rotor drag instead of CrazyS'.
VehicleParams crazyflie2();
/// Preset by name: "hummingbird", "firefly" or "crazyflie2".
/// @throws std::invalid_argument naming the valid presets for any other name.
VehicleParams preset(std::string_view name);

/// Checks every field's range. @throws std::invalid_argument naming the first bad field.
void validate(const VehicleParams& params);

/// Hub position of a rotor in the body frame [m].
Eigen::Vector3d rotor_position(const RotorParams& rotor);

/// Thrust of all rotors at ω_max, n k_f ω_max² [N].
double max_total_thrust_N(const VehicleParams& params);

/// Rotor speed at which all rotors together carry the weight, √(m g / (n k_f)) [rad/s].
double hover_rotor_speed(const VehicleParams& params, double gravity_mps2 = 9.81);

/// Heading error the on-board box allows for (the controller holds the reference heading; the
/// six-hour run's largest error was 9.8°) [rad].
inline constexpr double kHeadingAllowance_rad = 0.20943951023931956;  // 12°
/// Tilt beyond the commanded bound that the on-board box allows for (attitude tracking
/// overshoot) [rad].
inline constexpr double kTiltOvershoot_rad = 0.05235987755982989;  // 3°

/// The largest tilt the controller commands when the planners and SH keep every axis of the
/// acceleration within max_accel_mps2 (α): atan(√2 α / (g − α)), capped by max_tilt_rad [rad].
double commanded_tilt_bound(const VehicleParams& params, double gravity_mps2 = 9.81);

/// Half extents of the world-frame box that holds the vehicle's planning box at every attitude it
/// flies (tilt up to commanded_tilt_bound + kTiltOvershoot_rad about any horizontal axis, heading
/// within kHeadingAllowance_rad) [m]. The workspace's faces, the ground among them, are kept
/// from this box: the tilted body's lowest corner reaches 0.18 m below the level box's underside
/// for the Hummingbird, more than any margin covers.
Eigen::Vector3d attitude_envelope(const VehicleParams& params, double gravity_mps2 = 9.81);


/// Time constant of the first-order lag that stands for the horizontal acceleration's response to
/// a step in the commanded one [s]: the mean delay (first moment of the impulse response) of the
/// closed attitude loop J θ̈ = k_R (θ_d − θ) − k_Ω θ̇, which is k_Ω/k_R whatever J, and the lag of
/// the motors inside the loop leaves it as it is; the larger of body x and y. A lag of this time
/// constant loses the same speed to the step as the loop does (the horizontal acceleration is
/// g·tan θ). Hummingbird: 0.1/0.7 = 0.143 s.
double horizontal_response_s(const VehicleParams& params);
/// The second-order term τ₂ of the tilt's lag, τ₂θ̈ + τθ̇ + θ = θ_d with τ = horizontal_response_s:
/// J/k_R of the closed attitude loop [s²], the larger of body x and y. Hummingbird: 0.007/0.7 =
/// 0.01 s² (natural frequency 10 rad/s, damping 0.71).
double tilt_response_s2(const VehicleParams& params);
/// Time constant of the lag of the vertical acceleration [s]: the collective thrust follows the
/// rotor speeds, which rise with τ_up and fall with τ_down; the slower of the two.
double vertical_response_s(const VehicleParams& params);

/// Largest per-axis bound α such that every acceleration a with |a_k| ≤ α (gravity removed) is
/// realisable without hitting the controller's tilt, thrust or minimum-thrust limits [m/s²], ≥ 0.
double max_box_acceleration(const VehicleParams& params, double gravity_mps2 = 9.81);

}  // namespace mrnav::model
