// Benchmark of the closed-form box separator (geometry/separator.hpp, DESIGN §6.4) against the
// QP-based SVM oracles (geometry/svm.hpp) on the same seeded random disjoint box pairs, plus the
// swept box of a Bézier piece. Each benchmark runs 10 repetitions and reports mean/median/stddev;
// quote the *_median rows.
#include <benchmark/benchmark.h>

#include <cmath>
#include <utility>
#include <vector>

#include "mrnav/core/rng.hpp"
#include "mrnav/geometry/separator.hpp"
#include "mrnav/geometry/svm.hpp"
#include "mrnav/geometry/swept_box.hpp"

namespace {

using mrnav::AlignedBox;
using mrnav::Rng;

constexpr std::size_t kPairs = 4096;  // power of two: the index wraps with a mask

/// Seeded random disjoint pairs: per axis below / overlapping / above, at least one gap.
template <unsigned DIM>
std::vector<std::pair<AlignedBox<double, DIM>, AlignedBox<double, DIM>>> make_pairs(bool disjoint) {
  Rng rng = Rng(2024).stream("separator_bench", DIM);
  std::vector<std::pair<AlignedBox<double, DIM>, AlignedBox<double, DIM>>> pairs;
  while (pairs.size() < kPairs) {
    AlignedBox<double, DIM> a, b;
    bool any_gap = false;
    for (unsigned k = 0; k < DIM; ++k) {
      const double c = rng.uniform(-5, 5), s = rng.uniform(0.1, 3);
      a.min[k] = c - s / 2;
      a.max[k] = c + s / 2;
      const int rel = disjoint ? static_cast<int>(rng.uniform_int(-1, 1)) : 0;
      const double size = rng.uniform(0.1, 3);
      if (rel == 0) {
        const double m = rng.uniform(a.min[k], a.max[k]);
        b.min[k] = m - rng.uniform(0, 2);
        b.max[k] = m + rng.uniform(0, 2);
      } else {
        any_gap = true;
        const double gap = rng.uniform(0.01, 2);
        b.min[k] = rel > 0 ? a.max[k] + gap : a.min[k] - gap - size;
        b.max[k] = b.min[k] + size;
      }
    }
    if (disjoint == any_gap) pairs.emplace_back(a, b);
  }
  return pairs;
}

template <unsigned DIM>
void BM_Separator(benchmark::State& state) {
  const auto pairs = make_pairs<DIM>(true);
  std::size_t i = 0;
  for (auto _ : state) {
    const auto& [a, b] = pairs[i++ & (kPairs - 1)];
    benchmark::DoNotOptimize(mrnav::separating_hyperplane(a, b));
  }
  state.SetItemsProcessed(state.iterations());
}

template <unsigned DIM>
void BM_SeparatorWithMargin(benchmark::State& state) {
  const auto pairs = make_pairs<DIM>(true);
  std::size_t i = 0;
  for (auto _ : state) {
    const auto& [a, b] = pairs[i++ & (kPairs - 1)];
    benchmark::DoNotOptimize(mrnav::separating_hyperplane_with_margin(a, b));
  }
  state.SetItemsProcessed(state.iterations());
}

template <unsigned DIM>
void BM_SeparatorOverlapping(benchmark::State& state) {
  const auto pairs = make_pairs<DIM>(false);
  std::size_t i = 0;
  for (auto _ : state) {
    const auto& [a, b] = pairs[i++ & (kPairs - 1)];
    benchmark::DoNotOptimize(mrnav::separating_hyperplane(a, b));
  }
}

template <unsigned DIM>
void BM_SvmOracleActiveSet(benchmark::State& state) {
  const auto pairs = make_pairs<DIM>(true);
  std::size_t i = 0;
  for (auto _ : state) {
    const auto& [a, b] = pairs[i++ & (kPairs - 1)];
    benchmark::DoNotOptimize(mrnav::hard_margin_svm(a, b));
  }
  state.SetItemsProcessed(state.iterations());
}

template <unsigned DIM>
void BM_SvmOracleEnumeration(benchmark::State& state) {
  const auto pairs = make_pairs<DIM>(true);
  std::size_t i = 0;
  for (auto _ : state) {
    const auto& [a, b] = pairs[i++ & (kPairs - 1)];
    benchmark::DoNotOptimize(
        mrnav::hard_margin_svm_by_enumeration<double, DIM>(mrnav::box_corners(a), mrnav::box_corners(b)));
  }
  state.SetItemsProcessed(state.iterations());
}

/// Swept box of a robot along a window of a degree-7 piece (a sub-curve and its hull).
void BM_SweptBoxBezierWindow3(benchmark::State& state) {
  Rng rng = Rng(2024).stream("swept_box_bench");
  using Curve = mrnav::BezierCurve<double, 3>;
  std::vector<Curve> curves;
  for (std::size_t c = 0; c < 256; ++c) {
    Curve::ControlPoints cps(3, 8);
    for (int j = 0; j < 8; ++j) cps.col(j) = Eigen::Vector3d(rng.uniform(-5, 5), rng.uniform(-5, 5), rng.uniform(0, 3));
    curves.emplace_back(1.0, cps);
  }
  const auto shape = AlignedBox<double, 3>::from_center_size(Eigen::Vector3d::Zero(), Eigen::Vector3d(0.5, 0.5, 0.3));
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(mrnav::swept_box(shape, curves[i++ & 255], 0.25, 0.75));
  }
}

#define MRNAV_MEDIAN ->Repetitions(10)->ReportAggregatesOnly(true)
BENCHMARK_TEMPLATE(BM_Separator, 3) MRNAV_MEDIAN;
BENCHMARK_TEMPLATE(BM_Separator, 2) MRNAV_MEDIAN;
BENCHMARK_TEMPLATE(BM_SeparatorWithMargin, 3) MRNAV_MEDIAN;
BENCHMARK_TEMPLATE(BM_SeparatorOverlapping, 3) MRNAV_MEDIAN;
BENCHMARK_TEMPLATE(BM_SvmOracleActiveSet, 3) MRNAV_MEDIAN;
BENCHMARK_TEMPLATE(BM_SvmOracleActiveSet, 2) MRNAV_MEDIAN;
BENCHMARK_TEMPLATE(BM_SvmOracleEnumeration, 3)->Repetitions(5)->ReportAggregatesOnly(true)->Unit(benchmark::kMicrosecond);
BENCHMARK_TEMPLATE(BM_SvmOracleEnumeration, 2) MRNAV_MEDIAN->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_SweptBoxBezierWindow3) MRNAV_MEDIAN;

}  // namespace

BENCHMARK_MAIN();
