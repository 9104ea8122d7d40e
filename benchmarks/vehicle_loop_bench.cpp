// Vehicle loop benchmark: ODE physics at 1 kHz + motor model + Lee controller at 200 Hz for N
// quadrotors (half hovering, half tracking circles); reports simulated seconds per wall second.
#include <chrono>
#include <cmath>
#include <vector>

#include <benchmark/benchmark.h>

#include "mrnav/control/lee_controller.hpp"
#include "mrnav/sim/quadrotor_dynamics.hpp"

namespace {

using mrnav::control::ControlOutput;
using mrnav::control::LeeController;
using mrnav::control::ReferenceSample;
using mrnav::model::QuadState;

constexpr double kDt = 1e-3;
constexpr int kControlEvery = 5;
constexpr int kStepsPerIteration = 1000;  // one simulated second per benchmark iteration

ReferenceSample reference(int robot, double t) {
  const Eigen::Vector3d home(3.0 * (robot % 4), 3.0 * (robot / 4), 1.5);
  ReferenceSample r;
  if (robot % 2 == 0) {
    r.p = home;
    return r;
  }
  const double radius = 1.0, w = 1.0, phase = 0.3 * robot;  // 1 m/s circles
  const double c = std::cos(w * t + phase), s = std::sin(w * t + phase);
  r.p = home + Eigen::Vector3d(radius * c, radius * s, 0.0);
  r.v = Eigen::Vector3d(-radius * w * s, radius * w * c, 0.0);
  r.a = Eigen::Vector3d(-radius * w * w * c, -radius * w * w * s, 0.0);
  r.yaw = 0.1 * t;
  r.yaw_rate = 0.1;
  return r;
}

struct World {
  explicit World(int n) {
    const mrnav::model::VehicleParams p = mrnav::model::hummingbird();
    mrnav::model::RotorArray hover{};
    for (int i = 0; i < p.rotor_count; ++i) hover[i] = mrnav::model::hover_rotor_speed(p);
    for (int i = 0; i < n; ++i) {
      controllers.emplace_back(p);
      dynamics.add(p, reference(i, 0.0).p, 0.0);
      dynamics.set_rotor_speeds(i, hover);
    }
  }
  void step() {
    if (k % kControlEvery == 0) {
      const double t = static_cast<double>(k) * kDt;
      for (int i = 0; i < dynamics.size(); ++i) {
        const QuadState s = dynamics.state(i);
        const ReferenceSample r = reference(i, t);
        const LeeController& c = controllers[static_cast<std::size_t>(i)];
        // The seam SH would sit in: safe = desired here.
        const Eigen::Vector3d a_des = c.desired_acceleration(s, r);
        const ControlOutput out = c.finish(s, r, a_des);
        dynamics.set_rotor_commands(i, out.rotor_speed_cmd);
      }
    }
    dynamics.step(kDt);
    ++k;
  }
  mrnav::sim::QuadrotorDynamics dynamics;
  std::vector<LeeController> controllers;
  long k = 0;
};

/// The whole vehicle loop; counters: real_time_factor (simulated s per wall s), rtf_cpu (per CPU s).
void BM_VehicleLoop(benchmark::State& state) {
  World world(static_cast<int>(state.range(0)));
  for (int k = 0; k < 100; ++k) world.step();  // warm-up
  double wall_s = 0.0;
  for (auto _ : state) {
    const auto start = std::chrono::steady_clock::now();
    for (int k = 0; k < kStepsPerIteration; ++k) world.step();
    wall_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    benchmark::DoNotOptimize(world.dynamics.state(0).p.x());
  }
  const double simulated_s = static_cast<double>(state.iterations()) * kStepsPerIteration * kDt;
  state.counters["real_time_factor"] = simulated_s / wall_s;
  state.counters["rtf_cpu"] = benchmark::Counter(simulated_s, benchmark::Counter::kIsRate);
  state.counters["robots"] = static_cast<double>(state.range(0));
  // Sanity: the robots must still be on their references (a broken loop runs fast too).
  const int last = world.dynamics.size() - 1;
  const double t = static_cast<double>(world.k) * kDt;
  state.counters["track_err_m"] = (world.dynamics.state(last).p - reference(last, t).p).norm();
}
BENCHMARK(BM_VehicleLoop)->Arg(1)->Arg(8)->Unit(benchmark::kMillisecond);

/// Physics and motor model only (commands held), 8 robots, per physics step.
void BM_PhysicsStep(benchmark::State& state) {
  World world(static_cast<int>(state.range(0)));
  for (int k = 0; k < 100; ++k) world.step();
  for (auto _ : state) world.dynamics.step(kDt);
}
BENCHMARK(BM_PhysicsStep)->Arg(8)->Unit(benchmark::kMicrosecond);

/// One controller evaluation (desired acceleration + finish + allocation).
void BM_LeeController(benchmark::State& state) {
  const LeeController c(mrnav::model::hummingbird());
  QuadState s;
  s.p = Eigen::Vector3d(0.1, -0.2, 1.0);
  s.v = Eigen::Vector3d(0.3, 0.1, 0.0);
  s.q = Eigen::Quaterniond(Eigen::AngleAxisd(0.1, Eigen::Vector3d(1.0, 1.0, 0.0).normalized()));
  s.omega = Eigen::Vector3d(0.2, -0.1, 0.05);
  const ReferenceSample r = reference(1, 0.7);
  for (auto _ : state) {
    benchmark::DoNotOptimize(s);
    const ControlOutput out = c.compute(s, r);
    benchmark::DoNotOptimize(out.rotor_speed_cmd);
  }
}
BENCHMARK(BM_LeeController)->Unit(benchmark::kNanosecond);

}  // namespace

BENCHMARK_MAIN();
