// QP backends on the two call-site shapes of DESIGN.md §6.4: (a) the SH filter QP, 3 variables,
// 40 halfspaces and |u_k| <= 8; (b) the MH spline QP, 8 pieces x 6 control points x 3 dims =
// 144 variables, 51 equalities, 624 rows. Seeded instances cycled through; medians over
// repetitions, plus per-solve p50/p99 over all timed solves.
#include <algorithm>
#include <chrono>
#include <memory>
#include <vector>

#include <benchmark/benchmark.h>

#include "mrnav/core/rng.hpp"
#include "mrnav/qp/dual_active_set.hpp"
#include "mrnav/qp/enumeration.hpp"
#include "mrnav/qp/generators.hpp"
#include "mrnav/qp/nlopt_slsqp.hpp"

namespace {

using mrnav::qp::Problem;

const std::vector<Problem>& sh_problems() {
  static const std::vector<Problem> problems = [] {
    mrnav::Rng rng = mrnav::Rng(2024).stream("qp_bench_sh");
    std::vector<Problem> v;
    for (int i = 0; i < 64; ++i) v.push_back(mrnav::qp::halfspace_problem(rng, 40, 8.0));
    return v;
  }();
  return problems;
}

// Eight spline instances; all share H and A_eq (fixed durations), as MH re-plans do. The
// "refactorise" set alternates with copies whose H differs in the last bit, so that every solve
// sees a new H.
const std::vector<Problem>& spline_problems(bool refactorise) {
  static const std::vector<Problem> same = [] {
    mrnav::Rng rng = mrnav::Rng(2024).stream("qp_bench_spline");
    std::vector<Problem> v;
    for (int i = 0; i < 8; ++i) v.push_back(mrnav::qp::spline_problem(rng));
    return v;
  }();
  static const std::vector<Problem> alternating = [] {
    std::vector<Problem> v;
    for (const Problem& p : same) {
      v.push_back(p);
      Problem q = p;
      q.H *= 1.0 + 0x1.0p-50;
      v.push_back(q);
    }
    return v;
  }();
  return refactorise ? alternating : same;
}

template <typename SolverT>
void run(benchmark::State& state, const std::vector<Problem>& problems) {
  SolverT solver;
  mrnav::qp::Result out;
  const mrnav::qp::Options options;
  for (const Problem& p : problems) solver.solve_into(p, options, out);  // warm-up
  std::vector<double> times_us;
  times_us.reserve(1 << 20);
  std::size_t i = 0;
  long iterations = 0, failures = 0;
  for (auto _ : state) {
    const Problem& p = problems[i++ % problems.size()];
    const auto t0 = std::chrono::steady_clock::now();
    solver.solve_into(p, options, out);
    const auto t1 = std::chrono::steady_clock::now();
    benchmark::DoNotOptimize(out.x.data());
    if (times_us.size() < times_us.capacity())
      times_us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
    iterations += out.iterations;
    failures += out.status != mrnav::qp::Status::Optimal;
  }
  std::sort(times_us.begin(), times_us.end());
  const auto pct = [&](double q) {
    return times_us.empty() ? 0.0 : times_us[static_cast<std::size_t>(q * (times_us.size() - 1))];
  };
  state.counters["p50_us"] = pct(0.5);
  state.counters["p99_us"] = pct(0.99);
  state.counters["iters"] =
      static_cast<double>(iterations) / std::max<double>(1, state.iterations());
  state.counters["failures"] = static_cast<double>(failures);
}

void BM_ShQp_DualActiveSet(benchmark::State& s) {
  run<mrnav::qp::DualActiveSetSolver>(s, sh_problems());
}
void BM_ShQp_NloptSlsqp(benchmark::State& s) { run<mrnav::qp::NloptSlsqpSolver>(s, sh_problems()); }
void BM_SplineQp_DualActiveSet(benchmark::State& s) {
  run<mrnav::qp::DualActiveSetSolver>(s, spline_problems(false));
}
void BM_SplineQp_DualActiveSet_Refactorise(benchmark::State& s) {
  run<mrnav::qp::DualActiveSetSolver>(s, spline_problems(true));
}
void BM_SplineQp_NloptSlsqp(benchmark::State& s) {
  run<mrnav::qp::NloptSlsqpSolver>(s, spline_problems(false));
}
void BM_SplineQp_NloptSlsqp_Refactorise(benchmark::State& s) {
  run<mrnav::qp::NloptSlsqpSolver>(s, spline_problems(true));
}
// The oracle, for scale (16,262 candidate active sets per SH instance).
void BM_ShQp_Enumeration(benchmark::State& state) {
  const auto& problems = sh_problems();
  std::size_t i = 0;
  for (auto _ : state) {
    const mrnav::qp::Result r = mrnav::qp::solve_by_enumeration(problems[i++ % problems.size()]);
    benchmark::DoNotOptimize(r.x.data());
  }
}

BENCHMARK(BM_ShQp_DualActiveSet)->Unit(benchmark::kMicrosecond)->Repetitions(7)
    ->ReportAggregatesOnly(true);
BENCHMARK(BM_ShQp_NloptSlsqp)->Unit(benchmark::kMicrosecond)->Repetitions(7)
    ->ReportAggregatesOnly(true);
BENCHMARK(BM_ShQp_Enumeration)->Unit(benchmark::kMicrosecond)->Repetitions(3)
    ->ReportAggregatesOnly(true);
BENCHMARK(BM_SplineQp_DualActiveSet)->Unit(benchmark::kMillisecond)->Repetitions(7)
    ->ReportAggregatesOnly(true);
BENCHMARK(BM_SplineQp_DualActiveSet_Refactorise)->Unit(benchmark::kMillisecond)->Repetitions(7)
    ->ReportAggregatesOnly(true);
BENCHMARK(BM_SplineQp_NloptSlsqp)->Unit(benchmark::kMillisecond)->Repetitions(5)
    ->ReportAggregatesOnly(true);
BENCHMARK(BM_SplineQp_NloptSlsqp_Refactorise)->Unit(benchmark::kMillisecond)->Repetitions(5)
    ->ReportAggregatesOnly(true);

}  // namespace

BENCHMARK_MAIN();
