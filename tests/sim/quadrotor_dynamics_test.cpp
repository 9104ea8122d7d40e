// Tests of the ODE quadrotor dynamics (sim/quadrotor_dynamics.hpp) and OdeLibrary: free fall,
// thrust and torque responses, state round trip, wind, ODE heap use in step, determinism.
#include "mrnav/sim/quadrotor_dynamics.hpp"

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>

#include <gtest/gtest.h>
#include <ode/ode.h>

#include "mrnav/control/lee_controller.hpp"
#include "mrnav/sim/ode_library.hpp"

namespace mrnav::sim {
namespace {

using model::RotorArray;
using model::VehicleParams;

RotorArray uniform(double value, int n) {
  RotorArray a{};
  for (int i = 0; i < n; ++i) a[static_cast<std::size_t>(i)] = value;
  return a;
}

TEST(OdeLibrary, IsReferenceCounted) {
  const int base = OdeLibrary::reference_count();
  {
    OdeLibrary a;
    EXPECT_EQ(OdeLibrary::reference_count(), base + 1);
    {
      OdeLibrary b;
      QuadrotorDynamics d;
      EXPECT_EQ(OdeLibrary::reference_count(), base + 3);
    }
    EXPECT_EQ(OdeLibrary::reference_count(), base + 1);
  }
  EXPECT_EQ(OdeLibrary::reference_count(), base);
  // Init/close cycles work.
  for (int k = 0; k < 3; ++k) {
    QuadrotorDynamics d;
    d.add(model::hummingbird(), Eigen::Vector3d::Zero());
    d.step(1e-3);
  }
}

TEST(QuadrotorDynamics, FreeFallWithRotorsStopped) {
  QuadrotorDynamics d(QuadrotorDynamicsParams{9.81});
  const int i = d.add(model::hummingbird(), Eigen::Vector3d(1.0, 2.0, 10.0), 0.3);
  EXPECT_EQ(i, 0);
  EXPECT_EQ(d.size(), 1);
  for (int k = 0; k < 1000; ++k) d.step(1e-3);
  const model::QuadState s = d.state(i);
  // Semi-implicit Euler: z = z0 − g dt² n(n+1)/2.
  EXPECT_NEAR(s.p.z(), 10.0 - 9.81 * 1e-6 * 1000.0 * 1001.0 / 2.0, 1e-9);
  EXPECT_NEAR(s.v.z(), -9.81, 1e-9);
  EXPECT_NEAR(s.p.x(), 1.0, 1e-12);
  EXPECT_NEAR(s.q.angularDistance(Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()))),
              0.0, 1e-12);
}

TEST(QuadrotorDynamics, GravityIsConfigurable) {
  QuadrotorDynamics d(QuadrotorDynamicsParams{1.62});
  EXPECT_EQ(d.gravity_mps2(), 1.62);
  d.add(model::hummingbird(), Eigen::Vector3d::Zero());
  for (int k = 0; k < 100; ++k) d.step(1e-3);
  EXPECT_NEAR(d.state(0).v.z(), -0.162, 1e-12);
  EXPECT_THROW(QuadrotorDynamics(QuadrotorDynamicsParams{-1.0}), std::invalid_argument);
}

TEST(QuadrotorDynamics, HoverSpeedsBalanceGravity) {
  for (const char* name : {"hummingbird", "firefly", "crazyflie2"}) {
    SCOPED_TRACE(name);
    const VehicleParams p = model::preset(name);
    QuadrotorDynamics d;
    d.add(p, Eigen::Vector3d(0.0, 0.0, 1.0));
    const RotorArray hover = uniform(model::hover_rotor_speed(p, d.gravity_mps2()), p.rotor_count);
    d.set_rotor_speeds(0, hover);
    d.set_rotor_commands(0, hover);
    for (int k = 0; k < 2000; ++k) d.step(1e-3);
    const model::QuadState s = d.state(0);
    EXPECT_NEAR(s.p.z(), 1.0, 1e-9);
    EXPECT_NEAR(s.v.norm(), 0.0, 1e-9);
    EXPECT_NEAR(s.omega.norm(), 0.0, 1e-9);
    EXPECT_NEAR(d.applied_wrench(0).force_N.z(), p.mass_kg * 9.81, 1e-12);
  }
}

TEST(QuadrotorDynamics, TorqueGivesTheExpectedAngularAcceleration) {
  // Speed up the front/back (CW) pair and slow the left/right (CCW) pair: pure yaw torque +z.
  const VehicleParams p = model::hummingbird();
  QuadrotorDynamics d;
  d.add(p, Eigen::Vector3d(0.0, 0.0, 5.0));
  RotorArray s = uniform(450.0, 4);
  s[0] = s[2] = 480.0;
  d.set_rotor_speeds(0, s);
  d.set_rotor_commands(0, s);
  const double dt = 1e-3;
  d.step(dt);
  const double torque_z = d.applied_wrench(0).torque_Nm.z();
  const double expected = p.moment_constant_m * p.thrust_constant * 2.0 * (480.0 * 480.0 - 450.0 * 450.0);
  EXPECT_NEAR(torque_z, expected, 1e-12);
  EXPECT_NEAR(d.state(0).omega.z(), expected / p.inertia_kgm2.z() * dt, 1e-9);
  EXPECT_NEAR(d.state(0).omega.head<2>().norm(), 0.0, 1e-12);
}

TEST(QuadrotorDynamics, StateRoundTripAndBodyRates) {
  QuadrotorDynamics d(QuadrotorDynamicsParams{0.0});
  d.add(model::hummingbird(), Eigen::Vector3d::Zero());
  model::QuadState s;
  s.p = Eigen::Vector3d(1.0, -2.0, 3.0);
  s.q = Eigen::Quaterniond(Eigen::AngleAxisd(0.8, Eigen::Vector3d(1.0, 1.0, 0.5).normalized()));
  s.v = Eigen::Vector3d(0.3, 0.2, -0.1);
  s.omega = Eigen::Vector3d(0.5, -0.4, 0.2);
  d.set_state(0, s);
  const model::QuadState back = d.state(0);
  EXPECT_NEAR((back.p - s.p).norm(), 0.0, 1e-15);
  EXPECT_NEAR(back.q.angularDistance(s.q), 0.0, 1e-12);
  EXPECT_NEAR((back.v - s.v).norm(), 0.0, 1e-15);
  EXPECT_NEAR((back.omega - s.omega).norm(), 0.0, 1e-12);
  // Torque-free rotation about a principal axis keeps body rates constant.
  s.omega = Eigen::Vector3d(0.0, 0.0, 2.0);
  d.set_state(0, s);
  for (int k = 0; k < 1000; ++k) d.step(1e-3);
  EXPECT_NEAR((d.state(0).omega - s.omega).norm(), 0.0, 1e-9);
}

TEST(QuadrotorDynamics, WindDragsAHoveringVehicleDownwind) {
  const VehicleParams p = model::hummingbird();
  QuadrotorDynamics d;
  d.add(p, Eigen::Vector3d(0.0, 0.0, 1.0));
  const RotorArray hover = uniform(model::hover_rotor_speed(p), 4);
  d.set_rotor_speeds(0, hover);
  d.set_rotor_commands(0, hover);
  d.set_wind(Eigen::Vector3d(2.0, 0.0, 0.0));
  d.step(1e-3);
  const double expected = 4.0 * hover[0] * p.rotor_drag_coefficient * 2.0;  // body = world here
  EXPECT_NEAR(d.applied_wrench(0).force_N.x(), expected, 1e-12);
  EXPECT_GT(d.state(0).v.x(), 0.0);
}

// ODE's allocator hooks are global: count calls while stepping.
long g_ode_allocs = 0;
void* counting_alloc(dsizeint n) {
  ++g_ode_allocs;
  return std::malloc(n);
}
void* counting_realloc(void* p, dsizeint, dsizeint n) {
  ++g_ode_allocs;
  return std::realloc(p, n);
}
void plain_free(void* p, dsizeint) { std::free(p); }

TEST(QuadrotorDynamics, StepDoesNotAllocateInOdeAfterWarmUp) {
  QuadrotorDynamics d;
  for (int i = 0; i < 8; ++i) d.add(model::hummingbird(), Eigen::Vector3d(i, 0.0, 1.0));
  for (int k = 0; k < 10; ++k) d.step(1e-3);
  dSetAllocHandler(counting_alloc);
  dSetReallocHandler(counting_realloc);
  dSetFreeHandler(plain_free);
  g_ode_allocs = 0;
  for (int k = 0; k < 1000; ++k) d.step(1e-3);
  const long allocs = g_ode_allocs;
  dSetAllocHandler(nullptr);
  dSetReallocHandler(nullptr);
  dSetFreeHandler(nullptr);
  EXPECT_EQ(allocs, 0);
}

// ---- determinism -------------------------------------------------------------------------------

std::uint64_t fnv_bytes(std::uint64_t h, const void* data, std::size_t n) {
  const auto* b = static_cast<const unsigned char*>(data);
  for (std::size_t k = 0; k < n; ++k) {
    h ^= b[k];
    h *= 0x100000001b3ULL;
  }
  return h;
}

std::uint64_t hash_state(std::uint64_t h, const model::QuadState& s, const RotorArray& w) {
  const double v[16] = {s.p.x(), s.p.y(), s.p.z(), s.q.w(), s.q.x(), s.q.y(), s.q.z(), s.v.x(),
                        s.v.y(), s.v.z(), s.omega.x(), s.omega.y(), s.omega.z(), w[0], w[1], w[5]};
  return fnv_bytes(h, v, sizeof v);
}

/// Three vehicles of different presets in closed loop (circle, step, hover with wind), 4 s.
class Scenario {
 public:
  Scenario() {
    const char* names[3] = {"hummingbird", "firefly", "crazyflie2"};
    for (int i = 0; i < 3; ++i) {
      controllers_.emplace_back(model::preset(names[i]));
      dyn_.add(model::preset(names[i]), Eigen::Vector3d(3.0 * i, 0.0, 1.0), 0.1 * i);
    }
    dyn_.set_wind(Eigen::Vector3d(0.5, -0.3, 0.0));
  }
  /// Advances one physics step and returns the running hash.
  std::uint64_t step() {
    if (k_ % 5 == 0) {
      const double t = 1e-3 * static_cast<double>(k_);
      for (int i = 0; i < 3; ++i) {
        control::ReferenceSample r;
        r.p = Eigen::Vector3d(3.0 * i + (i == 0 ? std::sin(t) : 1.0), i == 0 ? std::cos(t) - 1.0 : 0.0, 1.5);
        r.yaw = 0.2 * t;
        r.yaw_rate = 0.2;
        const control::ControlOutput out = controllers_[static_cast<std::size_t>(i)].compute(dyn_.state(i), r);
        dyn_.set_rotor_commands(i, out.rotor_speed_cmd);
      }
    }
    dyn_.step(1e-3);
    ++k_;
    for (int i = 0; i < 3; ++i) hash_ = hash_state(hash_, dyn_.state(i), dyn_.rotor_speeds(i));
    return hash_;
  }

 private:
  QuadrotorDynamics dyn_;
  std::vector<control::LeeController> controllers_;
  long k_ = 0;
  std::uint64_t hash_ = 0xcbf29ce484222325ULL;
};

TEST(QuadrotorDynamics, TwoRunsAreBitIdentical) {
  constexpr int kSteps = 4000;
  std::uint64_t first = 0, second = 0;
  {
    Scenario a;
    for (int k = 0; k < kSteps; ++k) first = a.step();
  }
  {
    Scenario b;
    for (int k = 0; k < kSteps; ++k) second = b.step();
  }
  EXPECT_EQ(first, second);
  // Two worlds alive at once, stepped alternately: no hidden shared state.
  Scenario c, e;
  std::uint64_t third = 0, fourth = 0;
  for (int k = 0; k < kSteps; ++k) {
    third = c.step();
    fourth = e.step();
  }
  EXPECT_EQ(third, first);
  EXPECT_EQ(fourth, first);
  RecordProperty("state_hash", std::to_string(first));
}

}  // namespace
}  // namespace mrnav::sim
