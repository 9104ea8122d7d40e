// Closed-loop tests: ODE rigid body at 1 ms + motor model + Lee controller at 5 ms (commands held
// between ticks, SH off: safe = desired). Hover, 1 m steps, a circle, and no heap use in the loop.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <string>

#include <gtest/gtest.h>

#include "mrnav/control/lee_controller.hpp"
#include "mrnav/sim/quadrotor_dynamics.hpp"

// Counts malloc calls (operator new, Eigen and ODE all end there) to check that the loop does not
// touch the heap after warm-up. glibc only, and not under AddressSanitizer (which owns malloc).
#if defined(__GLIBC__) && !defined(__SANITIZE_ADDRESS__)
#define MRNAV_COUNT_MALLOC 1
namespace {
std::atomic<long> g_mallocs{0};
}  // namespace
extern "C" void* __libc_malloc(std::size_t n);
extern "C" void* malloc(std::size_t n) noexcept {
  g_mallocs.fetch_add(1, std::memory_order_relaxed);
  return __libc_malloc(n);
}
#endif

namespace mrnav::control {
namespace {

using model::VehicleParams;

constexpr double kDt = 1e-3;
constexpr int kControlEvery = 5;
constexpr double kPi = 3.14159265358979323846;

/// One vehicle in closed loop. ref(t) gives the reference sample at simulated time t.
class Loop {
 public:
  Loop(const VehicleParams& p, const Eigen::Vector3d& start, bool rotors_at_hover = false)
      : controller_(p) {
    index_ = dynamics_.add(p, start, 0.0);
    if (rotors_at_hover) {
      model::RotorArray hover{};
      for (int i = 0; i < p.rotor_count; ++i) hover[i] = model::hover_rotor_speed(p);
      dynamics_.set_rotor_speeds(index_, hover);
    }
  }

  /// Runs for `steps` physics steps; calls on_control(t, state, ref) at every control tick.
  template <typename RefFn, typename OnControl>
  void run(long steps, RefFn&& ref, OnControl&& on_control) {
    for (long k = 0; k < steps; ++k, ++step_) {
      if (step_ % kControlEvery == 0) {
        const double t = static_cast<double>(step_) * kDt;
        const QuadState s = dynamics_.state(index_);
        const ReferenceSample r = ref(t);
        const ControlOutput out = controller_.compute(s, r);
        dynamics_.set_rotor_commands(index_, out.rotor_speed_cmd);
        on_control(t, s, r, out);
      }
      dynamics_.step(kDt);
    }
  }

  QuadState state() const { return dynamics_.state(index_); }

 private:
  sim::QuadrotorDynamics dynamics_;
  LeeController controller_;
  int index_ = 0;
  long step_ = 0;
};

ReferenceSample fixed(const Eigen::Vector3d& p) {
  ReferenceSample r;
  r.p = p;
  return r;
}

TEST(ClosedLoop, HoverHoldsAltitudeForEveryPreset) {
  for (const char* name : {"hummingbird", "firefly", "crazyflie2"}) {
    SCOPED_TRACE(name);
    const Eigen::Vector3d target(0.0, 0.0, 1.0);
    Loop loop(model::preset(name), target);  // rotors start at rest: it drops, then recovers
    double worst_z = 0.0, worst_xy = 0.0;
    loop.run(6000, [&](double) { return fixed(target); },
             [&](double t, const QuadState& s, const ReferenceSample&, const ControlOutput& out) {
               if (t >= 3.0) {
                 worst_z = std::max(worst_z, std::abs(s.p.z() - target.z()));
                 worst_xy = std::max(worst_xy, (s.p - target).head<2>().norm());
                 EXPECT_FALSE(out.saturated) << "t = " << t;
               }
             });
    EXPECT_LT(worst_z, 0.02);
    EXPECT_LT(worst_xy, 0.02);
    const QuadState s = loop.state();
    EXPECT_LT(s.v.norm(), 0.01);
    EXPECT_LT(s.omega.norm(), 0.01);
  }
}

TEST(ClosedLoop, OneMetreStepsSettleWithSmallOvershoot) {
  const Eigen::Vector3d start(0.0, 0.0, 1.0);
  for (const char* name : {"hummingbird", "firefly", "crazyflie2"}) {
    for (int axis : {0, 2}) {
      SCOPED_TRACE(std::string(name) + (axis == 0 ? " x" : " z"));
      Loop loop(model::preset(name), start, true);
      const Eigen::Vector3d goal = start + Eigen::Vector3d::Unit(axis);
      double peak = 0.0, final_error = 0.0;
      double settled_since = -1.0;
      loop.run(8000, [&](double) { return fixed(goal); },
               [&](double t, const QuadState& s, const ReferenceSample&, const ControlOutput&) {
                 const double progress = s.p[axis] - start[axis];
                 peak = std::max(peak, progress);
                 final_error = std::abs(progress - 1.0);
                 if (final_error > 0.02) {
                   settled_since = -1.0;
                 } else if (settled_since < 0.0) {
                   settled_since = t;
                 }
               });
      const double overshoot = peak - 1.0;
      RecordProperty(std::string("overshoot_") + name + (axis == 0 ? "_x" : "_z"),
                     std::to_string(overshoot));
      EXPECT_LT(overshoot, 0.2);
      EXPECT_LT(final_error, 0.01);
      EXPECT_GE(settled_since, 0.0);
      EXPECT_LT(settled_since, 6.0) << "2 % settling time";
    }
  }
}

ReferenceSample circle(double t) {
  // Radius 2 m at 1 m/s around (0, 0, 1): ω = 0.5 rad/s; feed-forward velocity and acceleration.
  const double radius = 2.0, w = 0.5;
  ReferenceSample r;
  r.p = Eigen::Vector3d(radius * std::cos(w * t), radius * std::sin(w * t), 1.0);
  r.v = Eigen::Vector3d(-radius * w * std::sin(w * t), radius * w * std::cos(w * t), 0.0);
  r.a = Eigen::Vector3d(-radius * w * w * std::cos(w * t), -radius * w * w * std::sin(w * t), 0.0);
  return r;
}

TEST(ClosedLoop, CircleTrackingRmsBelowTenCentimetres) {
  for (const char* name : {"hummingbird", "firefly", "crazyflie2"}) {
    SCOPED_TRACE(name);
    const double lap_s = 2.0 * kPi / 0.5;
    Loop loop(model::preset(name), circle(0.0).p, true);
    double sum_sq = 0.0, worst = 0.0;
    long samples = 0;
    const long steps = static_cast<long>(std::ceil(2.0 * lap_s / kDt));
    loop.run(steps, circle,
             [&](double t, const QuadState& s, const ReferenceSample& r, const ControlOutput&) {
               if (t < lap_s) return;  // first lap: transient
               const double e = (s.p - r.p).norm();
               sum_sq += e * e;
               worst = std::max(worst, e);
               ++samples;
             });
    const double rms = std::sqrt(sum_sq / static_cast<double>(samples));
    RecordProperty(std::string("circle_rms_") + name, std::to_string(rms));
    EXPECT_LT(rms, 0.10);
    EXPECT_LT(worst, 0.15);
  }
}

TEST(ClosedLoop, LoopDoesNotAllocateAfterWarmUp) {
#ifndef MRNAV_COUNT_MALLOC
  GTEST_SKIP() << "malloc counting needs glibc without AddressSanitizer";
#else
  const long at_start = g_mallocs.load();
  Loop loop(model::hummingbird(), circle(0.0).p, true);
  ASSERT_GT(g_mallocs.load() - at_start, 0) << "the malloc hook does not see the set-up";
  auto ignore = [](double, const QuadState&, const ReferenceSample&, const ControlOutput&) {};
  loop.run(100, circle, ignore);  // warm-up
  const long before = g_mallocs.load();
  loop.run(5000, circle, ignore);
  const long after = g_mallocs.load();
  EXPECT_EQ(after - before, 0);
#endif
}

}  // namespace
}  // namespace mrnav::control
