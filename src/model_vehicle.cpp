// Vehicle presets (RotorS / CrazyS parameter tables, research/sbc-controller-motor.md §2.6, §3.3),
// parameter validation and derived figures (hover speed, realisable acceleration box).
#include "mrnav/model/vehicle.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "mrnav/core/math.hpp"

namespace mrnav::model {
namespace {

constexpr double kDeg = kPi / 180.0;

[[noreturn]] void bad(const std::string& field, double value, const char* expected) {
  throw std::invalid_argument("VehicleParams." + field + " = " + std::to_string(value) +
                              ": expected " + expected);
}

void require_positive(const std::string& field, double value) {
  if (!(std::isfinite(value) && value > 0.0)) bad(field, value, "a finite value > 0");
}

void require_non_negative(const std::string& field, double value) {
  if (!(std::isfinite(value) && value >= 0.0)) bad(field, value, "a finite value >= 0");
}

void require_positive(const std::string& field, const Eigen::Vector3d& v) {
  for (int k = 0; k < 3; ++k) require_positive(field + "[" + std::to_string(k) + "]", v[k]);
}

}  // namespace

VehicleParams hummingbird() { return VehicleParams{}; }

VehicleParams firefly() {
  VehicleParams p;
  p.mass_kg = 1.56779;  // controller yaml; xacro body 1.5 + 6 × 0.005 rotors (+ sensors)
  p.inertia_kgm2 = Eigen::Vector3d(0.0347563, 0.0458929, 0.0977);
  p.rotor_count = 6;
  p.rotors = {};
  const double angles_deg[6] = {30.0, 90.0, 150.0, -150.0, -90.0, -30.0};
  for (int i = 0; i < 6; ++i) {
    p.rotors[static_cast<std::size_t>(i)] = {angles_deg[i] * kDeg, 0.215, 0.037,
                                             (i % 2 == 0) ? Spin::kCCW : Spin::kCW};
  }
  // k_f, k_m, ω_max, τ_up/τ_down, λ, μ as the Hummingbird (table §3.3).
  p.gains.k_position = Eigen::Vector3d(6.0, 6.0, 6.0);
  p.gains.k_velocity = Eigen::Vector3d(4.7, 4.7, 4.7);
  p.gains.k_attitude = Eigen::Vector3d(3.0, 3.0, 0.15);
  p.gains.k_rate = Eigen::Vector3d(0.52, 0.52, 0.18);
  p.box_size_m = Eigen::Vector3d(0.7, 0.7, 0.3);  // span 2 × (0.215 arm + 0.1 rotor radius) = 0.63
  p.max_tilt_rad = 40.0 * kDeg;
  p.max_speed_mps = 3.0;
  p.max_accel_mps2 = 3.0;  // tilt-limited: max_box_acceleration = 3.65 m/s²
  return p;
}

VehicleParams crazyflie2() {
  VehicleParams p;
  p.mass_kg = 0.027;  // body 0.025 + 4 × 0.0005 rotors
  p.inertia_kgm2 = Eigen::Vector3d(1.657171e-5, 1.657171e-5, 2.9261652e-5);
  p.rotor_count = 4;
  p.rotors = {};
  // "×" layout of CrazyS' crazyflie2.xacro (its yaml's rotor angles do not match the xacro):
  // 0 front-right CCW, 1 back-right CW, 2 back-left CCW, 3 front-left CW.
  p.rotors[0] = {-45.0 * kDeg, 0.046, 0.024, Spin::kCCW};
  p.rotors[1] = {-135.0 * kDeg, 0.046, 0.024, Spin::kCW};
  p.rotors[2] = {135.0 * kDeg, 0.046, 0.024, Spin::kCCW};
  p.rotors[3] = {45.0 * kDeg, 0.046, 0.024, Spin::kCW};
  p.thrust_constant = 1.28192e-8;
  p.moment_constant_m = 5.964552e-3;
  p.max_rotor_speed_radps = 2618.0;
  p.time_constant_up_s = 0.0125;
  p.time_constant_down_s = 0.025;
  // CrazyS copies the Hummingbird's λ = 8.06428e-5, which on this 27 g vehicle gives a drag of
  // 2.7 × its weight at 1 m/s. We use Förster's identified Crazyflie 2.0 value (9.1785e-7 per
  // rad/s of rotor speed, summed over the rotors: the same form as ours), and scale μ from the
  // Hummingbird's μ/λ by the rotor radius ratio 0.0225/0.1 (an estimate; no source measured it).
  p.rotor_drag_coefficient = 9.1785e-7;
  p.rolling_moment_coefficient = 9.1785e-7 * (1e-6 / 8.06428e-5) * (0.0225 / 0.1);
  // Gains: the Hummingbird's closed loop (position ω_n 2.36 rad/s, ζ 0.65; roll/pitch ω_n 10 rad/s,
  // ζ 0.71; yaw ω_n 1.7 rad/s, ζ 0.61) scaled to this vehicle. Same damping ratios; natural
  // frequencies × √(l_HB / l_CF) = 1.92 (Froude scaling: a vehicle 3.7 × smaller is 1.9 × quicker),
  // so k_p, k_v scale with the mass and k_R, k_Ω with the inertia, times 3.7 (k_p, k_R) and 1.92
  // (k_v, k_Ω). Without the frequency factor the rotor drag acting 24 mm above the centre of mass
  // costs ~10 cm of tracking error at 1 m/s (circle test); with it 3 cm. The roll/pitch loop
  // (19 rad/s) stays below the motors' bandwidth (1/τ_up = 80, 1/τ_down = 40 rad/s).
  const double freq = std::sqrt(0.17 / 0.046);
  const double sm = 0.027 / 0.716;
  const double sxy = 1.657171e-5 / 0.007;
  const double sz = 2.9261652e-5 / 0.012;
  p.gains.k_position = Eigen::Vector3d::Constant(4.0 * sm * freq * freq);
  p.gains.k_velocity = Eigen::Vector3d::Constant(2.2 * sm * freq);
  p.gains.k_attitude = Eigen::Vector3d(0.7 * sxy, 0.7 * sxy, 0.035 * sz) * (freq * freq);
  p.gains.k_rate = Eigen::Vector3d(0.1 * sxy, 0.1 * sxy, 0.025 * sz) * freq;
  // Thrust-to-weight is only 1.33: a small tilt limit keeps the vertical thrust margin.
  p.max_tilt_rad = 25.0 * kDeg;
  p.box_size_m = Eigen::Vector3d(0.2, 0.2, 0.15);  // span 2 × (0.046 + 0.0225) = 0.137, + margin
  p.max_speed_mps = 1.5;
  p.max_accel_mps2 = 1.5;  // thrust-limited: max_box_acceleration = 1.69 m/s²
  return p;
}

VehicleParams preset(std::string_view name) {
  if (name == "hummingbird") return hummingbird();
  if (name == "firefly") return firefly();
  if (name == "crazyflie2") return crazyflie2();
  throw std::invalid_argument("unknown vehicle preset '" + std::string(name) +
                              "'; valid presets: hummingbird, firefly, crazyflie2");
}

void validate(const VehicleParams& p) {
  require_positive("mass_kg", p.mass_kg);
  require_positive("inertia_kgm2", p.inertia_kgm2);
  if (p.rotor_count < 4 || p.rotor_count > kMaxRotors) {
    bad("rotor_count", p.rotor_count, "4 <= rotor_count <= 8");
  }
  for (int i = 0; i < p.rotor_count; ++i) {
    const RotorParams& r = p.rotors[static_cast<std::size_t>(i)];
    const std::string f = "rotors[" + std::to_string(i) + "].";
    if (!std::isfinite(r.arm_angle_rad)) bad(f + "arm_angle_rad", r.arm_angle_rad, "a finite value");
    require_positive(f + "arm_length_m", r.arm_length_m);
    if (!std::isfinite(r.height_m)) bad(f + "height_m", r.height_m, "a finite value");
    if (r.spin != Spin::kCW && r.spin != Spin::kCCW) {
      bad(f + "spin", static_cast<double>(r.spin), "Spin::kCW (-1) or Spin::kCCW (+1)");
    }
  }
  require_positive("thrust_constant", p.thrust_constant);
  require_non_negative("moment_constant_m", p.moment_constant_m);
  require_positive("max_rotor_speed_radps", p.max_rotor_speed_radps);
  require_positive("time_constant_up_s", p.time_constant_up_s);
  require_positive("time_constant_down_s", p.time_constant_down_s);
  require_non_negative("rotor_drag_coefficient", p.rotor_drag_coefficient);
  require_non_negative("rolling_moment_coefficient", p.rolling_moment_coefficient);
  require_positive("gains.k_position", p.gains.k_position);
  require_positive("gains.k_velocity", p.gains.k_velocity);
  require_positive("gains.k_attitude", p.gains.k_attitude);
  require_positive("gains.k_rate", p.gains.k_rate);
  if (!(p.max_tilt_rad > 0.0 && p.max_tilt_rad < 0.5 * kPi)) {
    bad("max_tilt_rad", p.max_tilt_rad, "0 < max_tilt_rad < pi/2");
  }
  if (!(p.max_thrust_fraction > 0.0 && p.max_thrust_fraction <= 1.0)) {
    bad("max_thrust_fraction", p.max_thrust_fraction, "0 < max_thrust_fraction <= 1");
  }
  require_positive("min_thrust_accel_mps2", p.min_thrust_accel_mps2);
  require_positive("box_size_m", p.box_size_m);
  require_positive("max_speed_mps", p.max_speed_mps);
  require_positive("max_accel_mps2", p.max_accel_mps2);
  const double g = 9.81;
  if (p.max_thrust_fraction * max_total_thrust_N(p) <= p.mass_kg * g) {
    bad("max_thrust_fraction", p.max_thrust_fraction,
        "a thrust limit max_thrust_fraction * n k_f w_max^2 above the weight m g");
  }
  const double alpha = max_box_acceleration(p, g);
  if (p.max_accel_mps2 > alpha) {
    bad("max_accel_mps2", p.max_accel_mps2,
        ("<= " + std::to_string(alpha) +
         " m/s^2, the box the controller can realise with this tilt and thrust limit")
            .c_str());
  }
}

Eigen::Vector3d rotor_position(const RotorParams& r) {
  return Eigen::Vector3d(r.arm_length_m * std::cos(r.arm_angle_rad),
                         r.arm_length_m * std::sin(r.arm_angle_rad), r.height_m);
}

double max_total_thrust_N(const VehicleParams& p) {
  return p.rotor_count * p.thrust_constant * p.max_rotor_speed_radps * p.max_rotor_speed_radps;
}

double hover_rotor_speed(const VehicleParams& p, double g) {
  return std::sqrt(p.mass_kg * g / (p.rotor_count * p.thrust_constant));
}

double horizontal_response_s(const VehicleParams& p) {
  return std::max(p.gains.k_rate.x() / p.gains.k_attitude.x(), p.gains.k_rate.y() / p.gains.k_attitude.y());
}

double tilt_response_s2(const VehicleParams& p) {
  return std::max(p.inertia_kgm2.x() / p.gains.k_attitude.x(), p.inertia_kgm2.y() / p.gains.k_attitude.y());
}

double vertical_response_s(const VehicleParams& p) { return std::max(p.time_constant_up_s, p.time_constant_down_s); }

double max_box_acceleration(const VehicleParams& p, double g) {
  // Specific thrust f = a + g e3 must satisfy f_z >= f_min, |f_xy| <= f_z tan(tilt), |f| <= f_max.
  // Worst corners of the box |a_k| <= α: (α, α, −α) for the first two, (α, α, α) for the last.
  const double tan_tilt = std::tan(p.max_tilt_rad);
  const double f_max = p.max_thrust_fraction * max_total_thrust_N(p) / p.mass_kg;
  const double alpha_min_thrust = g - p.min_thrust_accel_mps2;
  const double alpha_tilt = tan_tilt * g / (std::sqrt(2.0) + tan_tilt);
  // (g + α)² + 2α² = f_max²  →  3α² + 2gα + g² − f_max² = 0.
  const double disc = 3.0 * f_max * f_max - 2.0 * g * g;
  const double alpha_thrust = disc > 0.0 ? (std::sqrt(disc) - g) / 3.0 : 0.0;
  return std::max(0.0, std::min({alpha_min_thrust, alpha_tilt, alpha_thrust}));
}

double commanded_tilt_bound(const VehicleParams& p, double g) {
  const double a = p.max_accel_mps2;
  const double tilt = a < g ? std::atan(std::sqrt(2.0) * a / (g - a)) : 0.5 * kPi;
  return std::min(tilt, p.max_tilt_rad);
}

Eigen::Vector3d attitude_envelope(const VehicleParams& p, double g) {
  // The extents of a rotated box are |R| h; take the largest over a grid of attitudes: tilt
  // angles up to the limit, tilt axes all round in 2° steps, headings within the allowance. The
  // extents change by at most |h| per radian of rotation, so between grid points they exceed the
  // grid's largest by at most |h| × 1°: 7 mm for the Hummingbird's box, added.
  const Eigen::Vector3d h = p.box_size_m / 2.0;
  Eigen::Vector3d most = h;
  const int tilts = 20, axes = 180, headings = 10;
  const double max_tilt = commanded_tilt_bound(p, g) + kTiltOvershoot_rad;
  for (int a = 0; a <= tilts; ++a) {
    const double tilt = max_tilt * a / tilts;
    for (int b = 0; b < axes; ++b) {
      const double phi = 2.0 * kPi * b / axes;
      const Eigen::Matrix3d tilted =
          Eigen::AngleAxisd(tilt, Eigen::Vector3d(std::cos(phi), std::sin(phi), 0.0)).toRotationMatrix();
      for (int c = -headings / 2; c <= headings / 2; ++c) {
        const double psi = kHeadingAllowance_rad * 2.0 * c / headings;
        const Eigen::Matrix3d r = Eigen::AngleAxisd(psi, Eigen::Vector3d::UnitZ()).toRotationMatrix() * tilted;
        most = most.cwiseMax(r.cwiseAbs() * h);
      }
    }
  }
  return most + Eigen::Vector3d::Constant(h.norm() * kPi / 180.0);
}

}  // namespace mrnav::model
