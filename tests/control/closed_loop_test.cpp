// Closed-loop tests: ODE rigid body at 1 ms + motor model + Lee controller at 5 ms (commands held
// between ticks, SH off: safe = desired). Hover, 1 m steps, a circle, no heap use in the loop, and
// the escape roll-outs' vehicle model (sh::VehicleResponse) against the loop.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <string>

#include <gtest/gtest.h>

#include "mrnav/control/lee_controller.hpp"
#include "mrnav/sh/escape.hpp"
#include "mrnav/sh/vehicle_response.hpp"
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
    run_ticks(steps, [&](double t, const QuadState& s) {
      const ReferenceSample r = ref(t);
      const ControlOutput out = controller_.compute(s, r);
      on_control(t, s, r, out);
      return out;
    });
  }

  /// Runs for `steps` physics steps with the acceleration command(t, state) (gravity removed) in
  /// place of the position loop's; calls on_control(t, state, out) at every control tick.
  template <typename CommandFn, typename OnControl>
  void run_commanded(long steps, CommandFn&& command, OnControl&& on_control) {
    run_ticks(steps, [&](double t, const QuadState& s) {
      const ControlOutput out = controller_.finish(s, ReferenceSample{}, command(t, s));
      on_control(t, s, out);
      return out;
    });
  }

  QuadState state() const { return dynamics_.state(index_); }

 private:
  /// Steps the body; at every control tick, tick(t, state) gives the rotor commands to hold.
  template <typename TickFn>
  void run_ticks(long steps, TickFn&& tick) {
    for (long k = 0; k < steps; ++k, ++step_) {
      if (step_ % kControlEvery == 0) {
        const double t = static_cast<double>(step_) * kDt;
        dynamics_.set_rotor_commands(index_, tick(t, dynamics_.state(index_)).rotor_speed_cmd);
      }
      dynamics_.step(kDt);
    }
  }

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

TEST(ClosedLoop, VehicleResponsePredictsAReversalUnderAVerticalBrake) {
  // Hovering, the vehicle is commanded (−3, 0, −3) m/s² for 0.2 s, then (3, 0, 3): the escape's
  // step that stops on both axes at once. From the state at the reversal (the realised
  // acceleration and its rate), sh::VehicleResponse predicts the next 0.4 s of x within 5 mm. A
  // per-axis first-order lag of the acceleration (τ = k_Ω/k_R, the thrust's 25 ms) misses the
  // thrust raised while the axis still leans back, and the attitude loop's slow start: it is
  // 13.5 cm off.
  const model::VehicleParams p = model::hummingbird();
  const double g = 9.81, m = p.mass_kg, reversal = 2.2, end = 2.6;
  Loop loop(p, Eigen::Vector3d(0, 0, 2), true);
  const Eigen::Vector3d down_back(-3, 0, -3), up_forward(3, 0, 3);
  auto command = [&](double t, const QuadState&) -> Eigen::Vector3d {
    if (t < 2.0) return Eigen::Vector3d(0, 0, 0);
    return t < reversal - 1e-9 ? down_back : up_forward;
  };
  using Response = sh::VehicleResponse<double, 3>;
  const Response model(Eigen::Vector3d(model::horizontal_response_s(p), model::horizontal_response_s(p),
                                       model::vertical_response_s(p)),
                       Eigen::Vector3d::Constant(model::tilt_response_s2(p)), 0.005);
  Response::State predicted;
  Eigen::Vector3d first_p, first_v, first_a;
  const sh::SecondOrderLag<double> lag_xy = sh::SecondOrderLag<double>::over(model::horizontal_response_s(p), 0.0, 0.005);
  double worst = 0.0, worst_first_order = 0.0, last_thrust = 0.0;
  loop.run_commanded(static_cast<long>(end / kDt), command, [&](double t, const QuadState& s, const ControlOutput& out) {
    if (t >= reversal - 1e-9) {
      if (t < reversal + 1e-9) {
        const Eigen::Vector3d b3 = s.rotation().col(2);
        const Eigen::Vector3d a = last_thrust / m * b3 - g * Eigen::Vector3d::UnitZ();
        const Eigen::Vector3d jerk = last_thrust / m * (s.rotation() * s.omega.cross(Eigen::Vector3d::UnitZ()));
        predicted = Response::start(s.p, s.v, a, jerk);
        first_p = s.p, first_v = s.v, first_a = a;
      } else {
        worst = std::max(worst, std::abs(predicted.p.x() - s.p.x()));
        worst_first_order = std::max(worst_first_order, std::abs(first_p.x() - s.p.x()));
      }
      model.advance(predicted, up_forward);
      double rate = 0.0;
      const double a0 = first_a.x();
      lag_xy.advance(first_a.x(), rate, up_forward.x());
      first_p.x() += 0.005 * (first_v.x() + 0.25 * 0.005 * (a0 + first_a.x()));
      first_v.x() += 0.5 * 0.005 * (a0 + first_a.x());
    }
    last_thrust = out.thrust_N;
  });
  EXPECT_LT(worst, 0.005);
  EXPECT_GT(worst_first_order, 0.1);
}

TEST(ClosedLoop, AnEscapeHoldingAnAxisSettlesItWithoutRinging) {
  // The escape's way out along +x, re-solved at every control tick from the vehicle's state,
  // drifting at 0.3 m/s along y (held, d_y = 0): y's command reverses at most once and the drift
  // is below 2 cm/s after 1.5 s, through the ODE body, the motors and the Lee controller.
  using Search = sh::EscapeSearch<double, 3>;
  const model::VehicleParams p = model::hummingbird();
  const double m = p.mass_kg, g = 9.81;
  Loop loop(p, Eigen::Vector3d(0, 0, 2), true);
  loop.run(3000,
           [&](double t) {
             ReferenceSample r = fixed(Eigen::Vector3d(0, 0.3 * t, 2));
             r.v = Eigen::Vector3d(0, 0.3, 0);
             return r;
           },
           [](double, const QuadState&, const ReferenceSample&, const ControlOutput&) {});
  Search::Limits limits{3.0, 3.0, 0.13};
  limits.response_s = Eigen::Vector3d(model::horizontal_response_s(p), model::horizontal_response_s(p),
                                      model::vertical_response_s(p));
  limits.response2_s2 = Eigen::Vector3d::Constant(model::tilt_response_s2(p));
  int along_x = 0;
  while (Search::direction(along_x) != Eigen::Vector3d(1, 0, 0) || Search::step_length(along_x) != 0.0) ++along_x;
  double last_thrust = m * g, last = 0.0, drift = 0.0, start = -1.0;
  int reversals = 0;
  Search search;
  loop.run_commanded(
      2000,
      [&](double t, const QuadState& s) -> Eigen::Vector3d {
        if (start < 0.0) start = t;
        if (t == start) {
          EXPECT_NEAR(s.v.y(), 0.3, 0.01);
        }
        const Eigen::Vector3d b3 = s.rotation().col(2);
        Search::Ego ego;
        ego.position = s.p;
        ego.velocity = s.v;
        ego.half_extents = Eigen::Vector3d(0.25, 0.25, 0.15);
        ego.acceleration = last_thrust / m * b3 - g * Eigen::Vector3d::UnitZ();
        ego.jerk = last_thrust / m * (s.rotation() * s.omega.cross(Eigen::Vector3d::UnitZ()));
        search.begin(ego, limits);
        const Eigen::Vector3d u = search.acceleration(along_x);
        if (u.y() * last < 0.0) ++reversals;
        if (u.y() != 0.0) last = u.y();
        return u;
      },
      [&](double t, const QuadState& s, const ControlOutput& out) {
        last_thrust = out.thrust_N;
        if (start >= 0.0 && t >= start + 1.5 && drift == 0.0) drift = std::abs(s.v.y()) + 1e-12;
      });
  EXPECT_LE(reversals, 1);
  EXPECT_LT(drift, 0.02);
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
