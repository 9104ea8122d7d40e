// Tests of the control allocation (control/allocation.hpp): exact inverse, pseudo-inverse for the
// hexarotor, round trips, clamping, rank check.
#include "mrnav/control/allocation.hpp"

#include <cmath>
#include <stdexcept>

#include <gtest/gtest.h>

#include "mrnav/core/rng.hpp"

namespace mrnav::control {
namespace {

using model::RotorArray;
using model::VehicleParams;

TEST(Allocation, InverseIsExact) {
  for (const char* name : {"hummingbird", "firefly", "crazyflie2"}) {
    SCOPED_TRACE(name);
    const Allocation alloc(model::preset(name));
    const Eigen::Matrix4d product = alloc.matrix() * alloc.inverse();
    EXPECT_LT((product - Eigen::Matrix4d::Identity()).cwiseAbs().maxCoeff(), 1e-12);
  }
}

TEST(Allocation, HummingbirdInverseMatchesTheClosedForm) {
  const VehicleParams p = model::hummingbird();
  const Allocation alloc(p);
  const double l = 0.17, km = p.moment_constant_m, kf = p.thrust_constant;
  Eigen::Matrix4d expected;
  expected << 0, -1 / (2 * l), 1 / (4 * km), 0.25,  //
      1 / (2 * l), 0, -1 / (4 * km), 0.25,          //
      0, 1 / (2 * l), 1 / (4 * km), 0.25,           //
      -1 / (2 * l), 0, -1 / (4 * km), 0.25;
  expected /= kf;
  const Eigen::Matrix4d inv = alloc.inverse();
  EXPECT_LT(((inv - expected).cwiseAbs().array() / expected.cwiseAbs().maxCoeff()).maxCoeff(), 1e-12);
}

TEST(Allocation, RoundTripOfFeasibleWrenches) {
  Rng rng(42);
  for (const char* name : {"hummingbird", "firefly", "crazyflie2"}) {
    SCOPED_TRACE(name);
    const VehicleParams p = model::preset(name);
    const Allocation alloc(p);
    const double w_max = p.max_rotor_speed_radps;
    for (int trial = 0; trial < 2000; ++trial) {
      // A wrench that some rotor speeds in [0.2, 0.9] ω_max produce; for the hexa the allocated
      // speeds differ from these (minimum-norm solution) but must give the same wrench.
      RotorArray speeds{};
      for (int i = 0; i < p.rotor_count; ++i) speeds[i] = rng.uniform(0.2 * w_max, 0.9 * w_max);
      const Eigen::Vector4d wrench = alloc.wrench(speeds);
      RotorArray out{};
      const bool clamped = alloc.allocate(wrench.head<3>(), wrench[3], out);
      if (p.rotor_count == 4) {
        ASSERT_FALSE(clamped);
        for (int i = 0; i < 4; ++i) EXPECT_NEAR(out[i], speeds[i], 1e-9 * w_max);
      }
      if (!clamped) {
        const Eigen::Vector4d back = alloc.wrench(out);
        EXPECT_LT((back - wrench).cwiseAbs().maxCoeff(), 1e-12 * wrench.cwiseAbs().maxCoeff());
      }
      for (int i = p.rotor_count; i < model::kMaxRotors; ++i) EXPECT_EQ(out[i], 0.0);
    }
  }
}

TEST(Allocation, HoverIsUniform) {
  for (const char* name : {"hummingbird", "firefly", "crazyflie2"}) {
    SCOPED_TRACE(name);
    const VehicleParams p = model::preset(name);
    const Allocation alloc(p);
    RotorArray out{};
    EXPECT_FALSE(alloc.allocate(Eigen::Vector3d::Zero(), p.mass_kg * 9.81, out));
    for (int i = 0; i < p.rotor_count; ++i) {
      EXPECT_NEAR(out[i], model::hover_rotor_speed(p), 1e-9 * out[i]);
    }
  }
}

TEST(Allocation, ClampsAndReports) {
  const VehicleParams p = model::hummingbird();
  const Allocation alloc(p);
  RotorArray out{};
  // Huge roll torque: some ω² negative → 0, others large.
  EXPECT_TRUE(alloc.allocate(Eigen::Vector3d(5.0, 0.0, 0.0), 7.0, out));
  for (int i = 0; i < 4; ++i) {
    EXPECT_GE(out[i], 0.0);
    EXPECT_LE(out[i], p.max_rotor_speed_radps);
  }
  // Thrust beyond the maximum: every rotor at ω_max.
  EXPECT_TRUE(alloc.allocate(Eigen::Vector3d::Zero(), 100.0, out));
  for (int i = 0; i < 4; ++i) EXPECT_EQ(out[i], p.max_rotor_speed_radps);
  // NaN input never produces NaN speeds.
  EXPECT_TRUE(alloc.allocate(Eigen::Vector3d(std::nan(""), 0.0, 0.0), 7.0, out));
  for (int i = 0; i < 4; ++i) EXPECT_FALSE(std::isnan(out[i]));
}

TEST(Allocation, RejectsRankDeficientLayouts) {
  VehicleParams p = model::hummingbird();
  for (int i = 0; i < 4; ++i) p.rotors[i].spin = model::Spin::kCW;
  // All CW: the yaw row is a multiple of the thrust row → rank 3.
  EXPECT_THROW(Allocation{p}, std::invalid_argument);
  VehicleParams q = model::hummingbird();
  for (int i = 0; i < 4; ++i) q.rotors[i].arm_angle_rad = 0.0;  // all on the +x arm
  EXPECT_THROW(Allocation{q}, std::invalid_argument);
}

}  // namespace
}  // namespace mrnav::control
