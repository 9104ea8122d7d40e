// One escape search of SH's least-violation stage (sh::EscapeSearch: begin, the boxes, choose) on
// seeded pinch scenes: the ego at rest or drifting with the Hummingbird's response, a pillar and a
// moving box closing on it from either side, and 0–10 more moving boxes within a metre or two.
// This search runs only on ticks where every QP of the filter is infeasible (well under 1 % of
// them in the shipped scenarios), so its figure is per such tick.
//   build/bin/escape_bench --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <vector>

#include "mrnav/core/rng.hpp"
#include "mrnav/sh/escape.hpp"

namespace {

using Vec = Eigen::Vector3d;
using Box = mrnav::AlignedBox<double, 3>;
using Search = mrnav::sh::EscapeSearch<double, 3>;
using MovingBox = mrnav::sh::MovingBox<double, 3>;

const Vec kEgoHalf(0.25, 0.25, 0.15);

struct Scene {
  Search::Ego ego;
  std::vector<MovingBox> boxes;
};

Vec random_vec(mrnav::Rng& rng, double lo, double hi) {
  return Vec(rng.uniform(lo, hi), rng.uniform(lo, hi), rng.uniform(lo, hi));
}

const std::vector<Scene>& scenes(int extra_boxes) {
  static std::vector<std::vector<Scene>> all(11);
  std::vector<Scene>& s = all[static_cast<std::size_t>(extra_boxes)];
  if (!s.empty()) return s;
  mrnav::Rng rng(20261224 + static_cast<std::uint64_t>(extra_boxes));
  for (int i = 0; i < 64; ++i) {
    Scene sc;
    sc.ego.position = Vec(0, 0, rng.uniform(0.5, 3.0));
    sc.ego.velocity = random_vec(rng, -0.5, 0.5);
    sc.ego.half_extents = kEgoHalf;
    sc.ego.workspace = Box(Vec(-15, -15, 0), Vec(15, 15, 6));
    sc.ego.acceleration = random_vec(rng, -3.0, 3.0);
    const double side = rng.bernoulli(0.5) ? 1.0 : -1.0;
    const Vec pillar_half(0.3, 0.3, 3.0), box_half(0.35, 0.35, 0.35);
    sc.boxes.push_back({Vec(side * (0.25 + rng.uniform(0.02, 0.12) + 0.3), rng.uniform(-0.3, 0.3), 3.0), Vec::Zero(),
                        pillar_half + kEgoHalf});
    sc.boxes.push_back({Vec(-side * (0.25 + rng.uniform(0.02, 0.12) + 0.35), rng.uniform(-0.3, 0.3),
                            sc.ego.position.z() + rng.uniform(-0.3, 0.3)),
                        Vec(side * rng.uniform(0.1, 0.4), rng.uniform(-0.2, 0.2), 0.0), box_half + kEgoHalf});
    for (int k = 0; k < extra_boxes; ++k)
      sc.boxes.push_back({sc.ego.position + random_vec(rng, -1.5, 1.5), random_vec(rng, -0.4, 0.4),
                          box_half + kEgoHalf});
    s.push_back(sc);
  }
  return s;
}

void BM_EscapeSearch(benchmark::State& state) {
  const std::vector<Scene>& all = scenes(static_cast<int>(state.range(0)));
  Search search;
  search.reserve(16);
  Search::Limits limits{3.0, 3.0, 0.13};
  limits.response_s = Vec(0.1 / 0.7, 0.1 / 0.7, 0.025);
  limits.response2_s2 = Vec::Constant(0.007 / 0.7);
  std::size_t i = 0;
  for (auto _ : state) {
    const Scene& sc = all[i++ % all.size()];
    search.begin(sc.ego, limits);
    for (const MovingBox& b : sc.boxes) search.add_box(b);
    benchmark::DoNotOptimize(search.choose(-1));
  }
}
BENCHMARK(BM_EscapeSearch)->Arg(0)->Arg(4)->Arg(10);

}  // namespace

BENCHMARK_MAIN();
