// Tests of the rotor/motor model (model/motor_model.hpp): time constants, clamping, thrust, drag
// torque signs, rotor drag and rolling moment, consistency with the allocation matrix.
#include "mrnav/model/motor_model.hpp"

#include <cmath>

#include <gtest/gtest.h>

#include "mrnav/control/allocation.hpp"
#include "mrnav/core/rng.hpp"

namespace mrnav::model {
namespace {

RotorArray uniform(double value, int n) {
  RotorArray a{};
  for (int i = 0; i < n; ++i) a[static_cast<std::size_t>(i)] = value;
  return a;
}

TEST(MotorModel, StepUpReaches63PercentAtTauUp) {
  const VehicleParams p = hummingbird();
  MotorModel m(p);
  const double dt = 1e-3;
  const double cmd = 600.0;
  m.set_commands(uniform(cmd, 4));
  double crossed_at = -1.0;
  for (int k = 1; k <= 100; ++k) {
    m.update(dt);
    // Exact discretisation of the first-order lag.
    ASSERT_NEAR(m.speeds()[0], cmd * (1.0 - std::exp(-k * dt / p.time_constant_up_s)), 1e-9);
    if (crossed_at < 0.0 && m.speeds()[0] >= (1.0 - std::exp(-1.0)) * cmd) crossed_at = k * dt;
  }
  EXPECT_GE(crossed_at, p.time_constant_up_s);
  EXPECT_LE(crossed_at, p.time_constant_up_s + dt);
}

TEST(MotorModel, StepDownUsesTauDown) {
  const VehicleParams p = hummingbird();
  MotorModel m(p);
  const double dt = 1e-3;
  const double start = 700.0;
  m.set_speeds(uniform(start, 4));
  m.set_commands(uniform(0.0, 4));
  const int steps = static_cast<int>(std::lround(p.time_constant_down_s / dt));  // 25
  for (int k = 0; k < steps; ++k) m.update(dt);
  EXPECT_NEAR(m.speeds()[2], start * std::exp(-1.0), 1e-9);  // 36.8 % left at τ_down
  // One step short / long bracket the 36.8 % point.
  MotorModel m2(p);
  m2.set_speeds(uniform(start, 4));
  m2.set_commands(uniform(0.0, 4));
  for (int k = 0; k < steps - 1; ++k) m2.update(dt);
  EXPECT_GT(m2.speeds()[2], start * std::exp(-1.0));
}

TEST(MotorModel, CommandsAreClampedAndPerRotor) {
  const VehicleParams p = hummingbird();
  MotorModel m(p);
  RotorArray cmd{};
  cmd[0] = -50.0;
  cmd[1] = 2000.0;
  cmd[2] = std::nan("");
  cmd[3] = 400.0;
  m.set_commands(cmd);
  EXPECT_EQ(m.commands()[0], 0.0);
  EXPECT_EQ(m.commands()[1], p.max_rotor_speed_radps);
  EXPECT_EQ(m.commands()[2], 0.0);
  EXPECT_EQ(m.commands()[3], 400.0);
  for (int k = 0; k < 2000; ++k) m.update(1e-3);
  EXPECT_NEAR(m.speeds()[1], p.max_rotor_speed_radps, 1e-6);
  EXPECT_NEAR(m.speeds()[3], 400.0, 1e-6);
  EXPECT_EQ(m.speeds()[4], 0.0);  // unused slots stay 0
}

TEST(MotorModel, ThrustAndYawTorqueSigns) {
  const VehicleParams p = hummingbird();
  MotorModel m(p);
  // Only the left rotor (CCW, σ = +1) turning.
  RotorArray s{};
  s[1] = 500.0;
  m.set_speeds(s);
  const Wrench w = m.wrench(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
  const double thrust = p.thrust_constant * 500.0 * 500.0;
  EXPECT_NEAR(w.force_N.z(), thrust, 1e-12);
  EXPECT_NEAR(w.force_N.x(), 0.0, 1e-15);
  // r × F with r = (0, l, h) is (l T, 0, 0): lifting the left side rolls about +x.
  EXPECT_NEAR(w.torque_Nm.x(), 0.17 * thrust, 1e-12);
  EXPECT_NEAR(w.torque_Nm.y(), 0.0, 1e-12);
  EXPECT_NEAR(w.torque_Nm.z(), -p.moment_constant_m * thrust, 1e-12);  // CCW rotor: −k_m T
  // Front rotor (CW), r = (l, 0, h): r × T e3 = (0, −l T, 0) lifts the nose; yaw torque +k_m T.
  RotorArray f{};
  f[0] = 500.0;
  m.set_speeds(f);
  const Wrench wf = m.wrench(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
  EXPECT_NEAR(wf.torque_Nm.y(), -0.17 * thrust, 1e-12);
  EXPECT_NEAR(wf.torque_Nm.z(), p.moment_constant_m * thrust, 1e-12);
}

TEST(MotorModel, RotorDragAndRollingMomentOpposeInPlaneAirspeed) {
  const VehicleParams p = hummingbird();
  MotorModel m(p);
  const double omega = 450.0;
  m.set_speeds(uniform(omega, 4));
  const Wrench still = m.wrench(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
  // Axial air velocity: no drag at all.
  const Wrench axial = m.wrench(Eigen::Vector3d(0.0, 0.0, 3.0), Eigen::Vector3d::Zero());
  EXPECT_NEAR((axial.force_N - still.force_N).norm(), 0.0, 1e-15);
  EXPECT_NEAR((axial.torque_Nm - still.torque_Nm).norm(), 0.0, 1e-15);
  // In-plane air velocity: F = −n |ω| λ v, M = −n |ω| μ v + Σ r_i × F_i (hub height h).
  const Eigen::Vector3d v(2.0, -1.0, 0.5);
  const Wrench moving = m.wrench(v, Eigen::Vector3d::Zero());
  const Eigen::Vector3d v_perp(2.0, -1.0, 0.0);
  const Eigen::Vector3d drag = -4.0 * omega * p.rotor_drag_coefficient * v_perp;
  EXPECT_NEAR((moving.force_N - still.force_N - drag).norm(), 0.0, 1e-13);
  const Eigen::Vector3d arm_torque = Eigen::Vector3d(0.0, 0.0, p.rotors[0].height_m).cross(drag);
  const Eigen::Vector3d rolling = -4.0 * omega * p.rolling_moment_coefficient * v_perp;
  EXPECT_NEAR((moving.torque_Nm - still.torque_Nm - arm_torque - rolling).norm(), 0.0, 1e-13);
  // A pure yaw rate moves every hub tangentially: drag forces cancel, their torque damps the yaw.
  const Wrench spinning = m.wrench(Eigen::Vector3d::Zero(), Eigen::Vector3d(0.0, 0.0, 2.0));
  EXPECT_NEAR((spinning.force_N - still.force_N).norm(), 0.0, 1e-14);
  EXPECT_LT(spinning.torque_Nm.z() - still.torque_Nm.z(), 0.0);
}

TEST(MotorModel, WrenchAtRestMatchesTheAllocationMatrix) {
  Rng rng(7);
  for (const char* name : {"hummingbird", "firefly", "crazyflie2"}) {
    SCOPED_TRACE(name);
    const VehicleParams p = preset(name);
    MotorModel m(p);
    const control::Allocation alloc(p);
    for (int trial = 0; trial < 200; ++trial) {
      RotorArray s{};
      for (int i = 0; i < p.rotor_count; ++i) {
        s[static_cast<std::size_t>(i)] = rng.uniform(0.0, p.max_rotor_speed_radps);
      }
      m.set_speeds(s);
      const Wrench w = m.wrench(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
      const Eigen::Vector4d expected = alloc.wrench(s);
      const double scale = expected.cwiseAbs().maxCoeff();
      EXPECT_NEAR(w.torque_Nm.x(), expected[0], 1e-12 * scale);
      EXPECT_NEAR(w.torque_Nm.y(), expected[1], 1e-12 * scale);
      EXPECT_NEAR(w.torque_Nm.z(), expected[2], 1e-12 * scale);
      EXPECT_NEAR(w.force_N.z(), expected[3], 1e-12 * scale);
      EXPECT_NEAR(w.force_N.head<2>().norm(), 0.0, 1e-15);
    }
  }
}

}  // namespace
}  // namespace mrnav::model
