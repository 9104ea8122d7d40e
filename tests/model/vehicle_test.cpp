// Tests of the vehicle presets, parameter validation and derived figures (model/vehicle.hpp).
#include "mrnav/model/vehicle.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

namespace mrnav::model {
namespace {

TEST(VehicleParams, DefaultsAreTheHummingbird) {
  const VehicleParams p;
  EXPECT_DOUBLE_EQ(p.mass_kg, 0.716);
  EXPECT_DOUBLE_EQ(p.inertia_kgm2.x(), 0.007);
  EXPECT_DOUBLE_EQ(p.inertia_kgm2.z(), 0.012);
  EXPECT_EQ(p.rotor_count, 4);
  EXPECT_DOUBLE_EQ(p.thrust_constant, 8.54858e-6);
  EXPECT_DOUBLE_EQ(p.max_rotor_speed_radps, 838.0);
  EXPECT_DOUBLE_EQ(p.gains.k_attitude.z(), 0.035);
  // "+" layout: 0 front CW, 1 left CCW, 2 back CW, 3 right CCW.
  const Eigen::Vector3d front = rotor_position(p.rotors[0]);
  const Eigen::Vector3d left = rotor_position(p.rotors[1]);
  EXPECT_NEAR(front.x(), 0.17, 1e-15);
  EXPECT_NEAR(left.y(), 0.17, 1e-15);
  EXPECT_EQ(p.rotors[0].spin, Spin::kCW);
  EXPECT_EQ(p.rotors[1].spin, Spin::kCCW);
  EXPECT_EQ(p.rotors[2].spin, Spin::kCW);
  EXPECT_EQ(p.rotors[3].spin, Spin::kCCW);
  EXPECT_NEAR(rotor_position(p.rotors[3]).y(), -0.17, 1e-15);
}

TEST(VehicleParams, PresetsValidateAndHaveTheTableFigures) {
  for (const char* name : {"hummingbird", "firefly", "crazyflie2"}) {
    SCOPED_TRACE(name);
    const VehicleParams p = preset(name);
    EXPECT_NO_THROW(validate(p));
    EXPECT_LE(p.max_accel_mps2, max_box_acceleration(p));
    int spin_sum = 0;
    for (int i = 0; i < p.rotor_count; ++i) spin_sum += static_cast<int>(p.rotors[i].spin);
    EXPECT_EQ(spin_sum, 0) << "balanced spin directions";
  }
  // Hover speeds of research/sbc-controller-motor.md §3.3.
  EXPECT_NEAR(hover_rotor_speed(hummingbird()), 453.0, 1.0);
  EXPECT_NEAR(hover_rotor_speed(firefly()), 548.0, 1.0);
  EXPECT_NEAR(hover_rotor_speed(crazyflie2()), 2273.0, 1.0);
  EXPECT_NEAR(max_total_thrust_N(hummingbird()) / (0.716 * 9.81), 3.42, 0.01);
  EXPECT_NEAR(max_total_thrust_N(crazyflie2()) / (0.027 * 9.81), 1.33, 0.01);
  EXPECT_EQ(firefly().rotor_count, 6);
  EXPECT_EQ(firefly().rotors[1].spin, Spin::kCW);
  EXPECT_NEAR(firefly().rotors[0].arm_angle_rad, M_PI / 6.0, 1e-15);
  // Crazyflie "×": rotor 0 front-right.
  const Eigen::Vector3d r0 = rotor_position(crazyflie2().rotors[0]);
  EXPECT_GT(r0.x(), 0.0);
  EXPECT_LT(r0.y(), 0.0);
  EXPECT_EQ(crazyflie2().rotors[0].spin, Spin::kCCW);
}

TEST(VehicleParams, UnknownPresetNamesTheValidOnes) {
  try {
    preset("pelican");
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("pelican"), std::string::npos);
    EXPECT_NE(what.find("hummingbird"), std::string::npos);
    EXPECT_NE(what.find("firefly"), std::string::npos);
    EXPECT_NE(what.find("crazyflie2"), std::string::npos);
  }
}

TEST(VehicleParams, ValidateNamesTheBadField) {
  auto expect_bad = [](VehicleParams p, const char* field) {
    try {
      validate(p);
      ADD_FAILURE() << "expected std::invalid_argument for " << field;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  };
  VehicleParams p;
  p.mass_kg = 0.0;
  expect_bad(p, "mass_kg");
  p = {};
  p.inertia_kgm2.y() = -1.0;
  expect_bad(p, "inertia_kgm2[1]");
  p = {};
  p.rotor_count = 3;
  expect_bad(p, "rotor_count");
  p = {};
  p.rotor_count = 9;
  expect_bad(p, "rotor_count");
  p = {};
  p.rotors[2].arm_length_m = 0.0;
  expect_bad(p, "rotors[2].arm_length_m");
  p = {};
  p.time_constant_down_s = std::nan("");
  expect_bad(p, "time_constant_down_s");
  p = {};
  p.gains.k_rate.x() = 0.0;
  expect_bad(p, "gains.k_rate[0]");
  p = {};
  p.max_tilt_rad = 2.0;
  expect_bad(p, "max_tilt_rad");
  p = {};
  p.max_accel_mps2 = 10.0;  // beyond the tilt limit's box
  expect_bad(p, "max_accel_mps2");
  p = {};
  p.max_thrust_fraction = 0.2;  // below the weight
  expect_bad(p, "max_thrust_fraction");
}

TEST(VehicleParams, MaxBoxAccelerationIsTight) {
  // At α the worst corner (α, α, −α) sits exactly on the tilt limit (Hummingbird is tilt-limited).
  const VehicleParams p = hummingbird();
  const double g = 9.81;
  const double a = max_box_acceleration(p, g);
  const double tilt = std::atan2(std::sqrt(2.0) * a, g - a);
  EXPECT_NEAR(tilt, p.max_tilt_rad, 1e-12);
  // Crazyflie is thrust-limited: |(α, α, g + α)| = f_max.
  const VehicleParams c = crazyflie2();
  const double ac = max_box_acceleration(c, g);
  const double f_max = c.max_thrust_fraction * max_total_thrust_N(c) / c.mass_kg;
  EXPECT_NEAR(std::sqrt(2.0 * ac * ac + (g + ac) * (g + ac)), f_max, 1e-12);
}

TEST(VehicleParams, ResponseTimesComeFromTheGainsAndTheMotors) {
  // Horizontal: k_Ω/k_R of the attitude loop and its second-order term J/k_R; vertical: the
  // slower rotor time constant.
  const VehicleParams h = hummingbird();
  EXPECT_NEAR(horizontal_response_s(h), 0.1 / 0.7, 1e-12);
  EXPECT_NEAR(vertical_response_s(h), 0.025, 1e-12);
  EXPECT_NEAR(tilt_response_s2(h), 0.007 / 0.7, 1e-12);
  VehicleParams slow_pitch = h;
  slow_pitch.gains.k_rate.y() = 0.2;  // body y twice as damped: the larger ratio wins
  EXPECT_NEAR(horizontal_response_s(slow_pitch), 0.2 / 0.7, 1e-12);
  // The Crazyflie's gains are the Hummingbird's scaled by its frequency ratio: a faster loop.
  EXPECT_LT(horizontal_response_s(crazyflie2()), horizontal_response_s(h));
}

TEST(VehicleParams, AttitudeEnvelopeHoldsTheTiltedBox) {
  // Every attitude the envelope claims to cover, sampled off its grid, puts the box's corners
  // inside it; level it is the box itself widened by the heading allowance only.
  const VehicleParams p;
  const Eigen::Vector3d h = p.box_size_m / 2.0, env = attitude_envelope(p);
  const double tilt_max = commanded_tilt_bound(p) + kTiltOvershoot_rad;
  EXPECT_GT(tilt_max, 0.3);
  EXPECT_LE(commanded_tilt_bound(p), p.max_tilt_rad);
  EXPECT_GT(env.z() - h.z(), 0.1);  // the lowest corner of a tilted Hummingbird: far below the level box
  for (int k = 0; k < 3; ++k) EXPECT_GE(env[k], h[k]);
  for (int i = 0; i < 2000; ++i) {
    const double tilt = tilt_max * std::fmod(i * 0.6180339887, 1.0);
    const double phi = 2 * M_PI * std::fmod(i * 0.4142135623, 1.0);
    const double psi = kHeadingAllowance_rad * (2 * std::fmod(i * 0.7320508075, 1.0) - 1);
    const Eigen::Matrix3d r = (Eigen::AngleAxisd(psi, Eigen::Vector3d::UnitZ()) *
                               Eigen::AngleAxisd(tilt, Eigen::Vector3d(std::cos(phi), std::sin(phi), 0)))
                                  .toRotationMatrix();
    const Eigen::Vector3d reach = r.cwiseAbs() * h;
    for (int k = 0; k < 3; ++k) ASSERT_LE(reach[k], env[k]) << "attitude " << i << ", axis " << k;
  }
  // A vehicle that cannot tilt keeps nearly its own height (the overshoot allowance only).
  VehicleParams stiff = p;
  stiff.max_tilt_rad = 0.0;
  EXPECT_LT(attitude_envelope(stiff).z() - h.z(), 0.05);
}

}  // namespace
}  // namespace mrnav::model
