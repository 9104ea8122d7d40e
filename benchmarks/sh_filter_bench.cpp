// One SH filter call (DESIGN §7: median <= 10 µs) with 8 teammates, 10 dynamic obstacles and 16
// static boxes, on seeded scenes where the desired acceleration must be modified; the same scenes
// through each QP backend (sh::SmallQpSolver, qp::DualActiveSetSolver, qp::NloptSlsqpSolver).
//   build-sh/bin/sh_filter_bench --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <cstdio>
#include <vector>

#include "mrnav/core/rng.hpp"
#include "mrnav/qp/dual_active_set.hpp"
#include "mrnav/qp/nlopt_slsqp.hpp"
#include "mrnav/sh/safety_filter.hpp"

namespace {

using Vec = Eigen::Vector3d;
using Box = mrnav::AlignedBox<double, 3>;
using Agent = mrnav::sh::Agent<double, 3>;
using Filter = mrnav::sh::SafetyFilter<double, 3>;

struct Scene {
  std::vector<Agent> teammates, dynamics;
  std::vector<Box> statics;
  mrnav::sh::SafetyFilterInput<double, 3> in;
  void bind() {
    in.teammates = teammates;
    in.dynamic_obstacles = dynamics;
    in.static_boxes = statics;
  }
};

Vec random_vec(mrnav::Rng& rng, double lo, double hi) {
  return Vec(rng.uniform(lo, hi), rng.uniform(lo, hi), rng.uniform(lo, hi));
}

// Scenes with exactly 8 + 10 + 16 rows (all static boxes inside the influence radius) whose
// desired acceleration the hard QP modifies.
const std::vector<Scene>& scenes() {
  static const std::vector<Scene> all = [] {
    std::vector<Scene> out;
    mrnav::Rng rng = mrnav::Rng(5).stream("sh_filter_bench");
    Filter f;
    while (out.size() < 256) {
      Scene s;
      s.in.position = Vec::Zero();
      s.in.velocity = random_vec(rng, -2.0, 2.0);
      s.in.half_extents = Vec(0.25, 0.25, 0.15);
      s.in.desired_acceleration = random_vec(rng, -3.0, 3.0);
      auto around = [&](double r_min, double r_max) {
        Vec d;
        do {
          d = random_vec(rng, -r_max, r_max);
        } while (d.norm() < r_min || d.norm() > r_max);
        return d;
      };
      for (int j = 0; j < 8; ++j)
        s.teammates.push_back(Agent{around(1.2, 5.0), random_vec(rng, -1.5, 1.5), Vec(0.25, 0.25, 0.15), 3.0});
      for (int j = 0; j < 10; ++j)
        s.dynamics.push_back(Agent{around(1.5, 5.0), random_vec(rng, -0.35, 0.35), Vec::Constant(0.5), 0.0});
      for (int j = 0; j < 16; ++j) {
        const Vec c = around(0.9, 1.2), half = Vec::Constant(0.1);
        s.statics.push_back(Box(c - half, c + half));
      }
      s.bind();
      const auto o = f.filter(s.in);
      if (o.outcome == mrnav::sh::Outcome::Modified && o.rows == 34) out.push_back(std::move(s));
    }
    for (Scene& s : out) s.bind();
    return out;
  }();
  return all;
}

void run(benchmark::State& state, mrnav::qp::Solver* solver) {
  const auto& all = scenes();
  Filter f({}, solver);
  std::size_t i = 0;
  int rows = 0;
  for (auto _ : state) {
    const auto out = f.filter(all[i].in);
    benchmark::DoNotOptimize(out.safe_acceleration.data());
    rows = out.rows;
    i = (i + 1) % all.size();
  }
  state.counters["rows"] = rows;
  state.counters["fallbacks"] = static_cast<double>(f.counters().fallbacks());
  state.counters["intervention_share"] =
      static_cast<double>(f.counters().interventions) / static_cast<double>(f.counters().calls);
}

void BM_ShFilter_SmallQp(benchmark::State& state) { run(state, nullptr); }
void BM_ShFilter_DualActiveSet(benchmark::State& state) {
  mrnav::qp::DualActiveSetSolver s;
  run(state, &s);
}
void BM_ShFilter_NloptSlsqp(benchmark::State& state) {
  mrnav::qp::NloptSlsqpSolver s;
  run(state, &s);
}
// The fast path alone: the same scenes with a desired acceleration that is already safe.
void BM_ShFilter_Unchanged(benchmark::State& state) {
  const auto& all = scenes();
  std::vector<Scene> safe = all;
  Filter f;
  for (Scene& s : safe) {
    s.bind();
    s.in.desired_acceleration = f.filter(s.in).safe_acceleration;  // the QP solution is safe
  }
  std::size_t i = 0;
  for (auto _ : state) {
    const auto out = f.filter(safe[i].in);
    benchmark::DoNotOptimize(out.safe_acceleration.data());
    i = (i + 1) % safe.size();
  }
  state.counters["unchanged_share"] =
      1.0 - static_cast<double>(f.counters().interventions) / static_cast<double>(f.counters().calls);
}

// The hard QP alone (H = I, 34 rows, per-axis bounds), as the filter builds it for these scenes.
const std::vector<mrnav::qp::Problem>& problems() {
  static const std::vector<mrnav::qp::Problem> all = [] {
    std::vector<mrnav::qp::Problem> out;
    Filter f;
    for (const Scene& s : scenes()) {
      f.filter(s.in);
      mrnav::qp::Problem p;
      const int m = static_cast<int>(f.rows().size());
      p.H = Eigen::MatrixXd::Identity(3, 3);
      p.g = -s.in.desired_acceleration;
      p.A_in.resize(m, 3);
      p.b_in.resize(m);
      for (int i = 0; i < m; ++i) {
        p.A_in.row(i) = f.rows()[i].a.transpose();
        p.b_in[i] = f.rows()[i].rhs;
      }
      p.lb = Vec::Constant(-f.params().max_accel_mps2);
      p.ub = Vec::Constant(f.params().max_accel_mps2);
      out.push_back(std::move(p));
    }
    return out;
  }();
  return all;
}

void run_qp(benchmark::State& state, mrnav::qp::Solver& solver) {
  const auto& all = problems();
  mrnav::qp::Options o;
  o.feasibility_tol = 1e-9;
  mrnav::qp::Result r;
  std::size_t i = 0, failed = 0;
  for (auto _ : state) {
    solver.solve_into(all[i], o, r);
    failed += r.status != mrnav::qp::Status::Optimal;
    benchmark::DoNotOptimize(r.x.data());
    i = (i + 1) % all.size();
  }
  state.counters["not_optimal"] = static_cast<double>(failed);
}
void BM_ShQp_SmallQp(benchmark::State& state) {
  mrnav::sh::SmallQpSolver s;
  run_qp(state, s);
}
void BM_ShQp_DualActiveSet(benchmark::State& state) {
  mrnav::qp::DualActiveSetSolver s;
  run_qp(state, s);
}
void BM_ShQp_NloptSlsqp(benchmark::State& state) {
  mrnav::qp::NloptSlsqpSolver s;
  run_qp(state, s);
}

BENCHMARK(BM_ShFilter_SmallQp);
BENCHMARK(BM_ShFilter_DualActiveSet);
BENCHMARK(BM_ShFilter_NloptSlsqp);
BENCHMARK(BM_ShFilter_Unchanged);
BENCHMARK(BM_ShQp_SmallQp);
BENCHMARK(BM_ShQp_DualActiveSet);
BENCHMARK(BM_ShQp_NloptSlsqp);

}  // namespace

BENCHMARK_MAIN();
