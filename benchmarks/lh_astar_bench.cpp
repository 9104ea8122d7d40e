// LH plan time on the maze and forest maps (DESIGN §7: "LH A* on a maze map, median <= 5 ms").
// Each benchmark plans a fixed, seeded set of start/goal pairs drawn like the coordinator draws
// goals; besides Google Benchmark's mean per plan it reports the median, p90 and max plan time
// (wall and thread CPU, over the pairs of the last iteration) and A* expansions.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <ctime>
#include <vector>

#include "mrnav/lh/desired_trajectory.hpp"
#include "mrnav/lh/goal_sampler.hpp"
#include "mrnav/map/test_worlds.hpp"

namespace {

using mrnav::Rng;
using mrnav::lh::LongHorizonParams;
using mrnav::lh::LongHorizonPlanner;
using mrnav::lh::LongHorizonResult;
using mrnav::map::Box3;
using mrnav::map::StaticMap;
using V = Eigen::Vector3d;

const Box3 kWorkspace(V(-15, -15, 0), V(15, 15, 6));
const Box3 kRobot(V(-0.25, -0.25, -0.15), V(0.25, 0.25, 0.15));
constexpr int kPairs = 64;

const StaticMap& maze_map() {
  static const StaticMap m = [] {
    Rng rng(2024);
    return StaticMap::from_boxes(mrnav::map::make_maze_world(rng), 0.2);
  }();
  return m;
}

const StaticMap& forest_map() {
  static const StaticMap m = [] {
    Rng rng(2024);
    return StaticMap::from_boxes(mrnav::map::make_forest_world(rng), 0.2);
  }();
  return m;
}

std::vector<std::pair<V, V>> pairs_on(const StaticMap& m) {
  mrnav::lh::GoalSamplerParams gp;
  gp.min_separation_m = 0.0;
  gp.min_travel_m = 10.0;
  mrnav::lh::GoalSampler sampler(m, kWorkspace, gp);
  Rng rng(7);
  std::vector<std::pair<V, V>> pairs;
  const std::vector<V> none;
  while (static_cast<int>(pairs.size()) < kPairs) {
    V s, g;
    if (sampler.sample(rng, kRobot, none, nullptr, s) != mrnav::Status::Ok) continue;
    if (sampler.sample(rng, kRobot, none, &s, g) != mrnav::Status::Ok) continue;
    pairs.emplace_back(s, g);
  }
  return pairs;
}

/// This thread's CPU time [ms] (plan times on a shared, loaded machine).
double thread_cpu_ms() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e3 + static_cast<double>(ts.tv_nsec) * 1e-6;
}

/// args: resolution [cm], connectivity, planar_if_extruded, direct_if_free
void run(benchmark::State& state, const StaticMap& m) {
  LongHorizonParams p;
  p.resolution_m = static_cast<double>(state.range(0)) / 100.0;
  p.connectivity = static_cast<int>(state.range(1));
  p.planar_if_extruded = state.range(2) != 0;
  p.direct_if_free = state.range(3) != 0;
  LongHorizonPlanner planner(m, kWorkspace, kRobot, p);
  const auto pairs = pairs_on(m);
  LongHorizonResult r;
  std::vector<double> ms, cpu_ms, expansions;
  double straight = 0, failed = 0, length = 0;
  for (auto _ : state) {
    ms.clear();
    cpu_ms.clear();
    expansions.clear();
    straight = failed = length = 0;
    for (const auto& [s, g] : pairs) {
      const double c0 = thread_cpu_ms();
      const auto t0 = std::chrono::steady_clock::now();
      planner.plan(s, g, r);
      const auto t1 = std::chrono::steady_clock::now();
      const double c1 = thread_cpu_ms();
      // Not DoNotOptimize(r.length_m): benchmark 1.7.1's "+r,m" form clobbers a double lvalue
      // under GCC 12 -O3.
      benchmark::DoNotOptimize(r.waypoints.data());
      ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
      cpu_ms.push_back(c1 - c0);
      expansions.push_back(static_cast<double>(r.expansions));
      straight += r.straight;
      failed += r.status != mrnav::Status::Ok;
      length += r.length_m;
    }
  }
  std::sort(ms.begin(), ms.end());
  std::sort(cpu_ms.begin(), cpu_ms.end());
  std::sort(expansions.begin(), expansions.end());
  const double n = static_cast<double>(pairs.size());
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(pairs.size()));
  state.counters["median_ms"] = ms[ms.size() / 2];
  state.counters["p90_ms"] = ms[ms.size() * 9 / 10];
  state.counters["max_ms"] = ms.back();
  state.counters["median_cpu_ms"] = cpu_ms[cpu_ms.size() / 2];
  state.counters["p90_cpu_ms"] = cpu_ms[cpu_ms.size() * 9 / 10];
  state.counters["median_exp"] = expansions[expansions.size() / 2];
  state.counters["max_exp"] = expansions.back();
  state.counters["straight"] = straight / n;
  state.counters["failed"] = failed;
  state.counters["mean_len_m"] = length / n;
}

void BM_LhMaze(benchmark::State& state) { run(state, maze_map()); }
void BM_LhForest(benchmark::State& state) { run(state, forest_map()); }

// Defaults: 0.2 m, 26-connected, 2.5-D on extruded maps, straight line when free.
BENCHMARK(BM_LhMaze)
    ->ArgNames({"res_cm", "conn", "planar", "direct"})
    ->Args({20, 26, 1, 1})
    ->Args({20, 26, 1, 0})
    ->Args({20, 6, 1, 1})
    ->Args({20, 26, 0, 1})
    ->Args({40, 26, 0, 1})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3);
BENCHMARK(BM_LhForest)
    ->ArgNames({"res_cm", "conn", "planar", "direct"})
    ->Args({20, 26, 1, 1})
    ->Args({20, 26, 1, 0})
    ->Args({20, 26, 0, 0})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3);

/// StaticMap queries on the maze (what MH and SH call): nearest boxes within the 5 m sensing
/// range, the boxes of a 10 m region, a 2 m robot-box sweep. Random query points, seeded.
void BM_MapQuery(benchmark::State& state) {
  const StaticMap& m = maze_map();
  Rng rng(3);
  std::vector<V> points;
  for (int i = 0; i < 1024; ++i) points.emplace_back(rng.uniform(-14, 14), rng.uniform(-14, 14), rng.uniform(0.5, 5.5));
  std::vector<Box3> out;
  std::size_t i = 0, found = 0;
  const V half = kRobot.half_extents();
  for (auto _ : state) {
    const V& p = points[i++ & 1023];
    if (state.range(0) == 0) m.nearest_boxes(p, 5.0, 8, out);
    if (state.range(0) == 1) m.boxes_in(Box3(p, p).inflated(5.0), out);
    if (state.range(0) == 2) found += m.segment_free(p, points[i & 1023], half);
    if (state.range(0) == 3) found += m.segment_free(p, p + V(1.4, 1.4, 0.2), half);
    if (state.range(0) == 4) found += m.occupied(p);
    found += out.size();
  }
  benchmark::DoNotOptimize(found);
  state.SetLabel(state.range(0) == 0   ? "nearest_boxes r=5 m k=8"
                 : state.range(0) == 1 ? "boxes_in 10 m cube"
                 : state.range(0) == 2 ? "segment_free random pair"
                 : state.range(0) == 3 ? "segment_free 2 m"
                                       : "occupied");
}
BENCHMARK(BM_MapQuery)->DenseRange(0, 4)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
