// Ground-truth collision checking per physics step (DESIGN §5): 8 robots (oriented boxes) against
// the forest octree, 400 dynamic obstacles and each other; also the clearance query used for
// min_clearance_m and the dynamic obstacles' own step. Robots fly seeded straight legs between
// random goals at 1.5 m/s with a 10 degree tilt, each leg keeping 0.3 m from the pillars (as a
// working planner would; dynamic obstacles are not avoided), one 1 ms physics step per iteration.
#include <benchmark/benchmark.h>

#include <cmath>
#include <vector>

#include "mrnav/map/static_map.hpp"
#include "mrnav/sim/collision.hpp"
#include "mrnav/sim/world.hpp"

namespace {

using namespace mrnav::sim;
using V3 = Eigen::Vector3d;

constexpr double kDt = 1e-3;

struct Scene {
  World world;
  mrnav::map::StaticMap map;
  DynamicObstacleSet obstacles;
  std::vector<RobotBody> robots;
  std::vector<V3> goals;
  mrnav::Rng rng{7};

  explicit Scene(int dynamic) {
    WorldParams p;
    p.kind = WorldKind::Forest;
    p.dynamic.count = dynamic;
    world = generate_world(p, mrnav::Rng(1));
    map = mrnav::map::StaticMap::from_boxes(world.static_boxes, 0.2);
    obstacles = DynamicObstacleSet(world.dynamic_obstacles);
    const auto starts = sample_starts(world, 8, PlacementParams{}, mrnav::Rng(1));
    for (const V3& s : starts) {
      RobotBody b;
      b.position = s;
      robots.push_back(b);
      goals.push_back(new_goal(s));
    }
  }
  /// A random goal reachable from `from` by a straight leg 0.3 m clear of the pillars.
  V3 new_goal(const V3& from) {
    for (;;) {
      const V3 g(rng.uniform(-14, 14), rng.uniform(-14, 14), rng.uniform(0.5, 5.5));
      if (map.segment_free(from, g, V3(0.55, 0.55, 0.45))) return g;
    }
  }
  /// One physics step of robot motion: 1.5 m/s towards the goal, tilted 10 degrees along it.
  void move_robots() {
    for (std::size_t i = 0; i < robots.size(); ++i) {
      V3 d = goals[i] - robots[i].position;
      if (d.norm() < 0.3) {
        goals[i] = new_goal(robots[i].position);
        d = goals[i] - robots[i].position;
      }
      const V3 dir = d.normalized();
      robots[i].position += 1.5 * kDt * dir;
      const V3 axis = V3::UnitZ().cross(dir);
      robots[i].rotation = axis.norm() > 1e-9 ? Eigen::AngleAxisd(0.17, axis.normalized()).toRotationMatrix()
                                              : Eigen::Matrix3d::Identity();
    }
  }
};

void BM_CollisionCheckStep(benchmark::State& state) {
  Scene scene(static_cast<int>(state.range(0)));
  CollisionParams params;
  params.static_certificates = state.range(1) != 0;
  CollisionChecker checker(&scene.map.octree(), params);
  std::vector<Contact> contacts;
  contacts.reserve(64);
  std::size_t n_contacts = 0;
  for (auto _ : state) {
    scene.move_robots();
    scene.obstacles.step(kDt);
    checker.check(scene.robots, scene.obstacles.boxes(), contacts);
    n_contacts += contacts.size();
    benchmark::DoNotOptimize(contacts.data());
  }
  const CollisionStats& s = checker.stats();
  const double checks = static_cast<double>(s.checks);
  state.counters["octree_collide_per_step"] = static_cast<double>(s.static_queries) / checks;
  state.counters["certificate_queries_per_step"] = static_cast<double>(s.certificate_queries) / checks;
  state.counters["dynamic_narrow_per_step"] = static_cast<double>(s.dynamic_narrow) / checks;
  state.counters["contacts_per_step"] = static_cast<double>(n_contacts) / checks;
}
BENCHMARK(BM_CollisionCheckStep)
    ->ArgNames({"dynamic", "certificates"})
    ->Args({400, 1})
    ->Args({400, 0})
    ->Args({0, 1})
    ->Unit(benchmark::kMicrosecond);

/// The motion alone (robots and obstacles), to subtract from BM_CollisionCheckStep.
void BM_MotionOnly(benchmark::State& state) {
  Scene scene(static_cast<int>(state.range(0)));
  for (auto _ : state) {
    scene.move_robots();
    scene.obstacles.step(kDt);
    benchmark::DoNotOptimize(scene.robots.data());
  }
}
BENCHMARK(BM_MotionOnly)->ArgName("dynamic")->Arg(400)->Arg(0)->Unit(benchmark::kMicrosecond);

void BM_ClearanceQuery(benchmark::State& state) {
  Scene scene(static_cast<int>(state.range(1)));
  CollisionChecker checker(&scene.map.octree());
  if (state.range(2)) checker.set_static_boxes(scene.map.known_boxes());
  std::vector<double> per_robot;
  for (auto _ : state) {
    state.PauseTiming();
    for (int k = 0; k < 10; ++k) scene.move_robots();  // the metric runs every 10th step
    for (int k = 0; k < 10; ++k) scene.obstacles.step(kDt);
    state.ResumeTiming();
    checker.clearances(scene.robots, scene.obstacles.boxes(), static_cast<double>(state.range(0)) / 10.0, per_robot);
    benchmark::DoNotOptimize(per_robot.data());
  }
}
BENCHMARK(BM_ClearanceQuery)
    ->ArgNames({"cutoff_dm", "dynamic", "static_boxes"})
    ->Args({10, 400, 1})
    ->Args({10, 400, 0})
    ->Args({5, 400, 1})
    ->Args({10, 0, 1})
    ->Args({10, 0, 0})
    ->Unit(benchmark::kMicrosecond);

void BM_DynamicObstacleStep(benchmark::State& state) {
  Scene scene(400);
  for (auto _ : state) {
    scene.obstacles.step(kDt);
    benchmark::DoNotOptimize(scene.obstacles.boxes().data());
  }
}
BENCHMARK(BM_DynamicObstacleStep)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
