// Unit tests of the Lee controller (control/lee_controller.hpp) on known states: the position
// loop, the desired attitude, e_R, Lee's e_Ω (not RotorS'), the gyroscopic term, the limits.
#include "mrnav/control/lee_controller.hpp"

#include <cmath>
#include <stdexcept>

#include <gtest/gtest.h>

#include "mrnav/core/rng.hpp"

namespace mrnav::control {
namespace {

using model::VehicleParams;

Eigen::Matrix3d rot(double angle, const Eigen::Vector3d& axis) {
  return Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
}

Eigen::Vector3d vee(const Eigen::Matrix3d& s) { return {s(2, 1), s(0, 2), s(1, 0)}; }

TEST(LeeController, HoverAtTheReferenceNeedsOnlyGravityCompensation) {
  for (const char* name : {"hummingbird", "firefly", "crazyflie2"}) {
    SCOPED_TRACE(name);
    const VehicleParams p = model::preset(name);
    const LeeController c(p);
    QuadState s;
    s.p = Eigen::Vector3d(1.0, 2.0, 3.0);
    ReferenceSample r;
    r.p = s.p;
    EXPECT_NEAR(c.desired_acceleration(s, r).norm(), 0.0, 1e-15);
    const ControlOutput out = c.compute(s, r);
    EXPECT_NEAR(out.thrust_N, p.mass_kg * 9.81, 1e-12);
    EXPECT_NEAR(out.torque_Nm.norm(), 0.0, 1e-15);
    EXPECT_FALSE(out.saturated);
    for (int i = 0; i < p.rotor_count; ++i) {
      EXPECT_NEAR(out.rotor_speed_cmd[i], model::hover_rotor_speed(p), 1e-9);
    }
  }
}

TEST(LeeController, DesiredAccelerationIsThePdLawPlusFeedForward) {
  const VehicleParams p = model::hummingbird();
  const LeeController c(p);
  QuadState s;
  s.p = Eigen::Vector3d(0.3, -0.2, 1.1);
  s.v = Eigen::Vector3d(0.5, 0.1, -0.4);
  ReferenceSample r;
  r.p = Eigen::Vector3d(0.0, 0.0, 1.0);
  r.v = Eigen::Vector3d(1.0, 0.0, 0.0);
  r.a = Eigen::Vector3d(0.2, 0.3, -0.1);
  const Eigen::Vector3d expected =
      r.a - (4.0 * (s.p - r.p) + 2.2 * (s.v - r.v)) / p.mass_kg;
  EXPECT_NEAR((c.desired_acceleration(s, r) - expected).norm(), 0.0, 1e-14);
}

TEST(LeeController, DesiredAttitudeFollowsThrustDirectionAndYaw) {
  const LeeController c(model::hummingbird());
  QuadState s;
  ReferenceSample r;
  r.yaw = 0.7;
  const Eigen::Vector3d a_safe(1.5, -0.8, 0.6);
  const ControlOutput out = c.finish(s, r, a_safe);
  const Eigen::Matrix3d& rd = out.desired_rotation;
  EXPECT_NEAR((rd.transpose() * rd - Eigen::Matrix3d::Identity()).norm(), 0.0, 1e-14);
  EXPECT_NEAR(rd.determinant(), 1.0, 1e-14);
  const Eigen::Vector3d f = a_safe + Eigen::Vector3d(0.0, 0.0, 9.81);
  EXPECT_NEAR((rd.col(2) - f.normalized()).norm(), 0.0, 1e-14);
  // b1d is b1c = (cos ψ, sin ψ, 0) projected onto the plane normal to b3d: b2d ⟂ b1c, b1d · b1c > 0.
  const Eigen::Vector3d b1c(std::cos(0.7), std::sin(0.7), 0.0);
  EXPECT_NEAR(rd.col(1).dot(b1c), 0.0, 1e-14);
  EXPECT_NEAR((rd.col(0) - (b1c - b1c.dot(rd.col(2)) * rd.col(2)).normalized()).norm(), 0.0, 1e-14);
  // Thrust is the projection on the current (level) body z.
  EXPECT_NEAR(out.thrust_N, 0.716 * f.z(), 1e-12);
}

TEST(LeeController, AttitudeErrorIsSinOfTheAngleAboutTheAxis) {
  const LeeController c(model::hummingbird());
  Rng rng(3);
  for (int trial = 0; trial < 1000; ++trial) {
    ReferenceSample r;
    r.yaw = rng.uniform(-3.0, 3.0);
    const Eigen::Vector3d a_safe(rng.uniform(-3, 3), rng.uniform(-3, 3), rng.uniform(-3, 3));
    const Eigen::Vector3d axis(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1));
    const double angle = rng.uniform(-1.5, 1.5);
    // R_d first (at R = I), then R = R_d exp(angle n̂): R_dᵀR = exp(angle n̂), e_R = sin(angle) n.
    QuadState s;
    const Eigen::Matrix3d rd = c.finish(s, r, a_safe).desired_rotation;
    s.q = Eigen::Quaterniond(rd * rot(angle, axis));
    const ControlOutput out = c.finish(s, r, a_safe);
    ASSERT_NEAR((out.desired_rotation - rd).norm(), 0.0, 1e-14);
    EXPECT_NEAR((out.attitude_error - std::sin(angle) * axis.normalized()).norm(), 0.0, 1e-12);
  }
}

TEST(LeeController, TorqueUsesLeesRateErrorAndTheGyroscopicTerm) {
  const VehicleParams p = model::hummingbird();
  const LeeController c(p);
  ReferenceSample r;
  r.yaw = 0.4;
  r.yaw_rate = 1.5;
  QuadState s;
  s.q = Eigen::Quaterniond(rot(0.3, Eigen::Vector3d(1.0, 0.2, 0.0)));
  s.omega = Eigen::Vector3d(0.1, 0.2, 0.3);
  const ControlOutput out = c.finish(s, r, Eigen::Vector3d::Zero());  // level thrust: R_d = Rz(ψ)
  const Eigen::Matrix3d rd = rot(0.4, Eigen::Vector3d::UnitZ());
  ASSERT_NEAR((out.desired_rotation - rd).norm(), 0.0, 1e-14);
  const Eigen::Matrix3d r_now = s.q.toRotationMatrix();
  const Eigen::Vector3d omega_d(0.0, 0.0, 1.5);
  const Eigen::Vector3d e_r = 0.5 * vee(rd.transpose() * r_now - r_now.transpose() * rd);
  const Eigen::Vector3d e_omega_lee = s.omega - r_now.transpose() * rd * omega_d;
  const Eigen::Vector3d e_omega_rotors = s.omega - rd.transpose() * r_now * omega_d;
  EXPECT_NEAR((out.attitude_error - e_r).norm(), 0.0, 1e-14);
  EXPECT_NEAR((out.rate_error - e_omega_lee).norm(), 0.0, 1e-14);
  EXPECT_GT((out.rate_error - e_omega_rotors).norm(), 0.1);  // not the transposed one
  const Eigen::Vector3d j = p.inertia_kgm2;
  const Eigen::Vector3d gyro = s.omega.cross(j.cwiseProduct(s.omega));
  const Eigen::Vector3d expected = -p.gains.k_attitude.cwiseProduct(e_r) -
                                   p.gains.k_rate.cwiseProduct(e_omega_lee) + gyro;
  EXPECT_NEAR((out.torque_Nm - expected).norm(), 0.0, 1e-15);
}

TEST(LeeController, GyroscopicTermIsPresent) {
  // R = R_d, Ω_d = 0: the torque is exactly −k_Ω∘Ω + Ω × JΩ (RotorS drops the second term).
  const VehicleParams p = model::hummingbird();
  const LeeController c(p);
  QuadState s;
  s.omega = Eigen::Vector3d(2.0, -1.5, 3.0);
  const ControlOutput out = c.compute(s, ReferenceSample{});
  EXPECT_NEAR(out.attitude_error.norm(), 0.0, 1e-15);
  const Eigen::Vector3d jw = p.inertia_kgm2.cwiseProduct(s.omega);
  const Eigen::Vector3d gyro = s.omega.cross(jw);
  ASSERT_GT(gyro.norm(), 0.01);
  EXPECT_NEAR((out.torque_Nm - (-p.gains.k_rate.cwiseProduct(s.omega) + gyro)).norm(), 0.0, 1e-15);
}

TEST(LeeController, TiltAndThrustAreLimited) {
  const VehicleParams p = model::hummingbird();
  const LeeController c(p);
  QuadState s;
  const ReferenceSample r;
  // Far sideways: tilt limited to max_tilt, vertical component (hover) kept.
  ControlOutput out = c.finish(s, r, Eigen::Vector3d(50.0, 0.0, 0.0));
  EXPECT_TRUE(out.tilt_limited);
  EXPECT_TRUE(out.saturated);
  const double tilt = std::acos(out.desired_rotation(2, 2));
  EXPECT_NEAR(tilt, p.max_tilt_rad, 1e-12);
  EXPECT_NEAR(out.thrust_accel.z(), 9.81, 1e-12);
  // Straight up beyond the thrust limit.
  out = c.finish(s, r, Eigen::Vector3d(0.0, 0.0, 100.0));
  EXPECT_TRUE(out.thrust_limited);
  EXPECT_NEAR(out.thrust_accel.norm(), c.max_thrust_accel_mps2(), 1e-12);
  EXPECT_LE(out.thrust_N, p.mass_kg * c.max_thrust_accel_mps2() + 1e-12);
  // Up and sideways beyond the limit: the vertical part wins.
  out = c.finish(s, r, Eigen::Vector3d(20.0, 0.0, 15.0));
  EXPECT_TRUE(out.thrust_limited);
  EXPECT_NEAR(out.thrust_accel.norm(), c.max_thrust_accel_mps2(), 1e-12);
  EXPECT_NEAR(out.thrust_accel.z(), 24.81, 1e-12);
  // Free fall requested: the minimum thrust keeps the attitude defined.
  out = c.finish(s, r, Eigen::Vector3d(1.0, 0.0, -20.0));
  EXPECT_TRUE(out.thrust_limited);
  EXPECT_NEAR(out.thrust_accel.z(), p.min_thrust_accel_mps2, 1e-12);
  EXPECT_LE(std::acos(out.desired_rotation(2, 2)), p.max_tilt_rad + 1e-12);
  // Non-finite input: hover thrust, flagged.
  out = c.finish(s, r, Eigen::Vector3d(std::nan(""), 0.0, 0.0));
  EXPECT_TRUE(out.saturated);
  EXPECT_NEAR(out.thrust_N, p.mass_kg * 9.81, 1e-12);
  EXPECT_TRUE(out.torque_Nm.allFinite());
}

TEST(LeeController, EveryAccelerationInTheVehicleBoxIsRealisable) {
  // The planning figure max_accel_mps2 promises that SH/MH accelerations are not clipped.
  Rng rng(11);
  for (const char* name : {"hummingbird", "firefly", "crazyflie2"}) {
    SCOPED_TRACE(name);
    const VehicleParams p = model::preset(name);
    const LeeController c(p);
    const double a = p.max_accel_mps2;
    for (int trial = 0; trial < 2000; ++trial) {
      Eigen::Vector3d acc(rng.uniform(-a, a), rng.uniform(-a, a), rng.uniform(-a, a));
      if (trial < 8) acc = Eigen::Vector3d(trial & 1 ? a : -a, trial & 2 ? a : -a, trial & 4 ? a : -a);
      const ControlOutput out = c.finish(QuadState{}, ReferenceSample{}, acc);
      EXPECT_FALSE(out.tilt_limited || out.thrust_limited) << acc.transpose();
      EXPECT_NEAR((out.thrust_accel - acc - Eigen::Vector3d(0, 0, 9.81)).norm(), 0.0, 1e-12);
    }
  }
}

TEST(LeeController, RejectsBadGravity) {
  EXPECT_THROW(LeeController(model::hummingbird(), 0.0), std::invalid_argument);
  EXPECT_THROW(LeeController(model::hummingbird(), 50.0), std::invalid_argument);  // above f_max
}

}  // namespace
}  // namespace mrnav::control
