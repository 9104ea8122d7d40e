// MH planner speed (issue 6 item 5, DESIGN §7): the spline QP on recorded forest and maze
// instances with the NLopt SLSQP baseline (equality-eliminated, whitened) and the Goldfarb–Idnani
// dual active-set solver; the same for the QPs re-built from recorded plan inputs; and whole plans
// (goal + search + QP) on the recorded plan inputs, with per-stage medians. Medians and p99 over
// instances are reported as counters (per solve / per plan), Google Benchmark's time is per pass
// over the whole set. Samples are thread CPU time (CLOCK_THREAD_CPUTIME_ID), so that other
// processes on the machine do not inflate the tail; the wall-clock figures of Google Benchmark's
// own columns include that noise. Data: benchmarks/data/mh_{qp,plan}_{forest,maze}.txt (MRNAV_MH_DATA_DIR
// overrides the directory); regenerate with
//   MRNAV_MH_RECORD_DIR=benchmarks/data build/bin/mrnav_test_mh --gtest_filter='*ClosedLoop*'
// and benchmarks/data/mh_plan_forest_400.txt (BM_PlanRecordedForest400: the full stack's plans in
// forest_400, moving obstacles and DSHTs included) as benchmarks/data/README.md says.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <benchmark/benchmark.h>

#include "mrnav/core/rng.hpp"
#include "mrnav/mh/dsht_agent.hpp"
#include "mrnav/mh/planner.hpp"
#include "mrnav/mh/recording.hpp"
#include "mrnav/qp/dual_active_set.hpp"
#include "mrnav/qp/nlopt_slsqp.hpp"

// Heap allocations, counted to show what the planner allocates after warm-up: malloc itself is
// interposed (Eigen allocates with malloc, std containers through operator new -> malloc).
static std::size_t g_allocations = 0;
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* malloc(std::size_t n) {
  ++g_allocations;
  return __libc_malloc(n);
}
void* calloc(std::size_t n, std::size_t m) {
  ++g_allocations;
  return __libc_calloc(n, m);
}
void* realloc(void* p, std::size_t n) {
  ++g_allocations;
  return __libc_realloc(p, n);
}
}

namespace {

using namespace mrnav;

// Thread CPU time [µs].
double cpu_us() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e6 + static_cast<double>(ts.tv_nsec) * 1e-3;
}

std::string data_dir() {
  const char* d = std::getenv("MRNAV_MH_DATA_DIR");
  return d ? std::string(d) : std::string(MRNAV_SOURCE_DIR) + "/benchmarks/data";
}

const std::vector<mh::RecordedQp>& qps(const std::string& set) {
  static std::vector<mh::RecordedQp> forest, maze;
  static bool loaded = false;
  if (!loaded) {
    loaded = true;
    try {
      forest = mh::read_qp_instances(data_dir() + "/mh_qp_forest.txt");
      maze = mh::read_qp_instances(data_dir() + "/mh_qp_maze.txt");
    } catch (const std::exception&) {
    }
  }
  return set == "forest" ? forest : maze;
}

const std::vector<mh::RecordedPlanInput>& plans(const std::string& set) {
  static std::vector<mh::RecordedPlanInput> forest, maze, forest_400;
  static bool loaded = false;
  if (!loaded) {
    loaded = true;
    for (auto [v, f] : {std::pair{&forest, "/mh_plan_forest.txt"}, std::pair{&maze, "/mh_plan_maze.txt"},
                        std::pair{&forest_400, "/mh_plan_forest_400.txt"}}) {
      try {
        *v = mh::read_plan_inputs(data_dir() + f);
      } catch (const std::exception& e) {
        std::fprintf(stderr, "%s\n", e.what());
      }
    }
  }
  return set == "forest" ? forest : set == "maze" ? maze : forest_400;
}

// The QPs the default planner builds for the recorded plan inputs (every attempt).
const std::vector<qp::Problem>& replayed_qps(const std::string& set) {
  static std::vector<qp::Problem> forest, maze;
  std::vector<qp::Problem>& out = set == "forest" ? forest : maze;
  if (!out.empty()) return out;
  struct Capture : mh::PlanObserver {
    std::vector<qp::Problem>* out;
    void on_qp(const qp::Problem& p, const qp::Result&, bool) override { out->push_back(p); }
  } cap;
  cap.out = &out;
  mh::MediumHorizonPlanner<double, 3> planner(mh::MediumHorizonParams{});
  planner.set_observer(&cap);
  mh::MediumHorizonOutput<double, 3> o;
  for (const auto& r : plans(set)) planner.plan(r.input(), o);
  return out;
}

std::unique_ptr<qp::Solver> make_solver(int which) {
  if (which == 0) return std::make_unique<qp::DualActiveSetSolver>();
  return std::make_unique<qp::NloptSlsqpSolver>();
}

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const std::size_t i = static_cast<std::size_t>(std::min<double>(static_cast<double>(v.size() - 1), q * static_cast<double>(v.size() - 1) + 0.5));
  return v[i];
}

void report(benchmark::State& state, const std::vector<double>& samples_us, const char* unit_name, double scale) {
  state.counters[std::string("median_") + unit_name] = quantile(samples_us, 0.5) * scale;
  state.counters[std::string("p99_") + unit_name] = quantile(samples_us, 0.99) * scale;
  state.counters[std::string("max_") + unit_name] = quantile(samples_us, 1.0) * scale;
  double sum = 0;
  for (double s : samples_us) sum += s;
  state.counters[std::string("mean_") + unit_name] = samples_us.empty() ? 0 : sum / static_cast<double>(samples_us.size()) * scale;
}

void solve_set(benchmark::State& state, const std::vector<const qp::Problem*>& set) {
  if (set.empty()) {
    state.SkipWithError("no recorded instances (see the file comment)");
    return;
  }
  auto solver = make_solver(static_cast<int>(state.range(0)));
  qp::Options opt;
  opt.feasibility_tol = mh::MediumHorizonParams{}.qp_feasibility_tol;
  opt.max_iterations = mh::MediumHorizonParams{}.qp_max_iterations;
  qp::Result r;
  std::vector<double> us;
  int not_optimal = 0;
  for (auto _ : state) {
    for (const qp::Problem* p : set) {
      const double t0 = cpu_us();
      solver->solve_into(*p, opt, r);
      us.push_back(cpu_us() - t0);
      not_optimal += r.status != qp::Status::Optimal;
      benchmark::DoNotOptimize(r.x.data());
    }
  }
  report(state, us, "us", 1.0);
  state.counters["instances"] = static_cast<double>(set.size());
  state.counters["not_optimal_per_pass"] = static_cast<double>(not_optimal) / static_cast<double>(state.iterations());
  state.SetLabel(solver->name());
}

void BM_RecordedQp(benchmark::State& state, const char* set) {
  std::vector<const qp::Problem*> v;
  for (const auto& r : qps(set)) v.push_back(&r.problem);
  solve_set(state, v);
}
void BM_ReplayedQp(benchmark::State& state, const char* set) {
  std::vector<const qp::Problem*> v;
  for (const auto& p : replayed_qps(set)) v.push_back(&p);
  solve_set(state, v);
}

struct StageTimer : mh::PlanObserver {
  double begin_[3] = {};
  std::vector<double> us[3];
  void on_stage_begin(mh::Stage s) override { begin_[static_cast<int>(s)] = cpu_us(); }
  void on_stage_end(mh::Stage s, Status) override { us[static_cast<int>(s)].push_back(cpu_us() - begin_[static_cast<int>(s)]); }
};

// range(0): solver (0 dual active set, 1 NLopt); range(1): 1 = substitute the equalities, 0 = equality rows.
void BM_Plan(benchmark::State& state, const char* set) {
  const auto& inputs = plans(set);
  if (inputs.empty()) {
    state.SkipWithError("no recorded plan inputs (see the file comment)");
    return;
  }
  auto solver = make_solver(static_cast<int>(state.range(0)));
  mh::MediumHorizonParams params;
  params.eliminate_equalities = state.range(1) != 0;
  mh::MediumHorizonPlanner<double, 3> planner(params, solver.get());
  StageTimer timer;
  planner.set_observer(&timer);
  mh::MediumHorizonOutput<double, 3> out;
  std::vector<double> us;
  std::vector<mh::MediumHorizonInput<double, 3>> ins;
  for (const auto& r : inputs) ins.push_back(r.input());
  int failures = 0, soft = 0;
  double expansions = 0, rows = 0, vars = 0;
  for (const auto& in : ins) planner.plan(in, out);  // warm-up pass
  us.reserve(1u << 20);  // the sample vectors must not count
  for (auto& v : timer.us) {
    v.clear();
    v.reserve(1u << 20);
  }
  const std::size_t allocations_before = g_allocations;
  for (auto _ : state) {
    for (const auto& in : ins) {
      const double t0 = cpu_us();
      planner.plan(in, out);
      us.push_back(cpu_us() - t0);
      failures += out.status != Status::Ok;
      soft += out.optimization.soft_used;
      expansions += static_cast<double>(out.search.expansions);
      rows += out.optimization.inequalities;
      vars += out.optimization.variables;
    }
  }
  const double n = static_cast<double>(us.size());
  state.counters["allocs_per_plan"] = static_cast<double>(g_allocations - allocations_before) / n;
  report(state, us, "ms", 1e-3);
  state.counters["goal_median_ms"] = quantile(timer.us[0], 0.5) * 1e-3;
  state.counters["search_median_ms"] = quantile(timer.us[1], 0.5) * 1e-3;
  state.counters["search_p99_ms"] = quantile(timer.us[1], 0.99) * 1e-3;
  state.counters["opt_median_ms"] = quantile(timer.us[2], 0.5) * 1e-3;
  state.counters["opt_p99_ms"] = quantile(timer.us[2], 0.99) * 1e-3;
  state.counters["failure_rate"] = failures / n;
  state.counters["soft_rate"] = soft / n;
  state.counters["mean_expansions"] = expansions / n;
  state.counters["mean_rows"] = rows / n;
  state.counters["mean_vars"] = vars / n;
  state.counters["plans"] = static_cast<double>(ins.size());
  state.SetLabel(std::string(solver->name()) + (params.eliminate_equalities ? "/substituted" : "/equality_rows"));
}

// Worst case of the search: the goal sits in a closed shell of boxes (full 3-D lattice, 26
// directions, floating obstacles so no planar search), the search spends its whole budget and
// the plan fails (partial paths off) — what a stuck robot costs per plan.
void BM_PlanWorstCaseSearch(benchmark::State& state) {
  using V = Eigen::Vector3d;
  using B = AlignedBox<double, 3>;
  const V c(3, 0, 2.5);
  const double r = 1.0, t = 0.2;
  std::vector<B> boxes = {B(c + V(-r, -r, -r), c + V(r, r, -r + t)), B(c + V(-r, -r, r - t), c + V(r, r, r)),
                          B(c + V(-r, -r, -r), c + V(-r + t, r, r)), B(c + V(r - t, -r, -r), c + V(r, r, r)),
                          B(c + V(-r, -r, -r), c + V(r, -r + t, r)), B(c + V(-r, r - t, -r), c + V(r, r, r))};
  // A few floating boxes around, as clutter.
  for (int i = 0; i < 10; ++i) boxes.push_back(B::from_center_size(V(-3 + 0.7 * i, 2.5 - 0.5 * i, 1 + 0.3 * i), V(0.5, 0.5, 0.5)));
  const auto desired = PiecewiseCurve<double, 3>::piecewise_linear_at_speed({V(0, 0, 2.5), c}, 1.0);
  mh::MediumHorizonParams params;
  params.partial_paths = false;
  params.max_expansions = static_cast<int>(state.range(0));
  mh::MediumHorizonPlanner<double, 3> planner(params);
  mh::MediumHorizonInput<double, 3> in;
  in.desired = &desired;
  in.position = V(0, 0, 2.5);
  in.half_extents = V(0.25, 0.25, 0.15);
  in.workspace = B(V(-15, -15, 0), V(15, 15, 6));
  in.static_boxes = boxes;
  in.desired_time = 10;  // the goal is the enclosed end
  mh::MediumHorizonOutput<double, 3> out;
  std::vector<double> us;
  for (auto _ : state) {
    const double t0 = cpu_us();
    planner.plan(in, out);
    us.push_back(cpu_us() - t0);
  }
  report(state, us, "ms", 1e-3);
  state.counters["expansions"] = static_cast<double>(out.search.expansions);
  state.counters["generated"] = static_cast<double>(out.search.generated);
  state.SetLabel(to_string(out.status));
}

// The optimiser alone as the piece count grows: a zig-zag path of L segments (range 0) through a
// field of pillars (every pillar near the corridors gets planes), starting with the velocity
// along the path (range 1 = 0: one hard solve) or across it into the pillars (1: the hard
// attempts fail and the soft retry succeeds — four or five solves, the expensive case).
void BM_OptimizeScaling(benchmark::State& state) {
  using V = Eigen::Vector3d;
  using B = AlignedBox<double, 3>;
  const int L = static_cast<int>(state.range(0));
  std::vector<mh::PathSegment<double, 3>> segs(static_cast<std::size_t>(L));
  V p(0, 0, 2);
  for (int i = 0; i < L; ++i) {
    segs[static_cast<std::size_t>(i)].from = p;
    p += V(1.2, (i % 2 ? -0.8 : 0.8), 0);
    segs[static_cast<std::size_t>(i)].to = p;
    segs[static_cast<std::size_t>(i)].duration = 1.4;
  }
  std::vector<mh::PlanningObstacle<double, 3>> obs;
  for (int i = -1; i <= 2 * L; ++i)
    for (int side : {-1, 1}) {
      mh::PlanningObstacle<double, 3> o;
      const V c(0.6 * i, side * 1.05 + (i % 2 ? -0.8 : 0.8) * 0.5, 3);
      o.box = B::from_center_size(c, V(0.5, 0.5, 6));
      obs.push_back(o);
    }
  mh::MediumHorizonParams params;
  mh::TrajectoryOptimizer<double, 3> opt(params);
  qp::DualActiveSetSolver das;
  mh::OptimizationRequest<double, 3> rq;
  rq.position = segs[0].from;
  rq.velocity = state.range(1) ? V(0.5, -0.9, 0.2) : V((segs[0].to - segs[0].from) / 1.4);
  rq.half_extents = V(0.25, 0.25, 0.15);
  rq.position_bounds = B(V(-15, -15, 0.15), V(15, 15, 5.85));
  rq.segments = segs;
  rq.obstacles = obs;
  PiecewiseCurve<double, 3> out;
  mh::OptimizationStats st;
  std::vector<double> us;
  for (auto _ : state) {
    const double t0 = cpu_us();
    opt.optimize(rq, das, out, st);
    us.push_back(cpu_us() - t0);
  }
  report(state, us, "us", 1.0);
  state.counters["vars"] = st.variables;
  state.counters["rows"] = st.inequalities;
  state.counters["planes"] = st.obstacle_groups;
  state.counters["qp_iterations"] = st.qp_iterations;
  state.counters["solves"] = st.solves;
  state.SetLabel(std::string(to_string(st.status)) + (st.soft_used ? "/soft" : "/hard"));
}

}  // namespace

// Moving obstacles (issue 7): a synthetic forest_400-like world — 80 full-height pillars and
// range(0) boxes (diagonals 1.2-1.6 m) rotating about the vertical axis through the origin at
// 0.25-0.35 m/s, over x, y in [-15, 15] — and 60 plan instances: a robot at a free random point
// with a straight 8 m desired line at 1 m/s, given the obstacles within 6 m of it. Each obstacle
// carries the hypotheses an estimator reports after a few seconds: rotation (its true model) with
// the rest split over constant velocity and zero; range(1) = 1 puts 0.8 / 0.2 on rotation /
// constant velocity (two hypotheses above the threshold), 0 puts 0.985 / 0.01 / 0.005 (one).
namespace {

/// One plan instance of BM_PlanDynamicForest.
struct DynamicForestInstance {
  PiecewiseCurve<double, 3> desired;
  Eigen::Vector3d start;
  std::vector<AlignedBox<double, 3>> boxes;
  std::vector<mh::PredictedObstacle<double, 3>> obs;
};
const Eigen::Vector3d kDynamicForestHalf(0.25, 0.25, 0.15);
const AlignedBox<double, 3> kDynamicForestWorkspace(Eigen::Vector3d(-15, -15, 0), Eigen::Vector3d(15, 15, 6));

/// The 80 pillars, `obstacles` rotating boxes and 60 instances of BM_PlanDynamicForest; `two`: two
/// hypotheses above the threshold per obstacle.
std::vector<DynamicForestInstance> dynamic_forest_instances(int obstacles, bool two) {
  using V = Eigen::Vector3d;
  using B = AlignedBox<double, 3>;
  Rng rng(2024);
  const B workspace = kDynamicForestWorkspace;
  std::vector<B> pillars;
  for (int i = 0; i < 80; ++i) {
    const double w = rng.uniform(0.3, 0.6);
    const V c(rng.uniform(-14, 14), rng.uniform(-14, 14), 3);
    pillars.push_back(B::from_center_size(c, V(w, w, 6)));
  }
  struct Obstacle {
    V p, half;
    double speed;
    bool cw;
  };
  std::vector<Obstacle> dyn;
  for (int i = 0; i < obstacles; ++i) {
    const double r = rng.uniform(1.0, 14.0), a = rng.uniform(0, 6.283185307179586);
    const double edge = rng.uniform(1.2, 1.6) / std::sqrt(3.0);
    dyn.push_back({V(r * std::cos(a), r * std::sin(a), rng.uniform(0.8, 5.2)), V::Constant(edge / 2), rng.uniform(0.25, 0.35), false});
  }
  const V half = kDynamicForestHalf;
  std::vector<DynamicForestInstance> instances;
  while (instances.size() < 60) {
    const V p(rng.uniform(-12, 12), rng.uniform(-12, 12), rng.uniform(1.0, 5.0));
    const B robot(p - half, p + half);
    bool free = true;
    for (const auto& b : pillars) free &= !robot.inflated(0.3).intersects(b);
    for (const auto& o : dyn) free &= !robot.inflated(0.3).intersects(B(o.p - o.half, o.p + o.half));
    if (!free) continue;
    DynamicForestInstance in;
    const double a = rng.uniform(0, 6.283185307179586);
    V end = p + 8.0 * V(std::cos(a), std::sin(a), 0);
    end = end.cwiseMax(workspace.min + V::Constant(0.5)).cwiseMin(workspace.max - V::Constant(0.5));
    in.desired = PiecewiseCurve<double, 3>::piecewise_linear_at_speed({p, end}, 1.0);
    in.start = p;
    const B region = mh::MediumHorizonPlanner<double, 3>::planning_region(mh::MediumHorizonParams{}, p, workspace);
    for (const auto& b : pillars)
      if (b.intersects(region)) in.boxes.push_back(b);
    for (std::size_t i = 0; i < dyn.size(); ++i) {
      const auto& o = dyn[i];
      if ((o.p - p).head<2>().norm() > 6.0) continue;
      mh::PredictedObstacle<double, 3> po;
      po.id = static_cast<std::uint32_t>(i);
      po.position = o.p;
      po.half_extents = o.half;
      const mh::BehaviorModel<double, 3> rot(mh::MovementModel<double, 3>::rotation(V::Zero(), o.speed, o.cw));
      po.velocity = rot.velocity(o.p);
      const mh::BehaviorModel<double, 3> cv(mh::MovementModel<double, 3>::constant_velocity(po.velocity));
      const mh::BehaviorModel<double, 3> zero(mh::MovementModel<double, 3>::zero());
      po.hypotheses[0] = {rot, two ? 0.8 : 0.985};
      po.hypotheses[1] = {cv, two ? 0.2 : 0.01};
      po.hypotheses[2] = {zero, two ? 0.0 : 0.005};
      po.num_hypotheses = two ? 2 : 3;
      in.obs.push_back(po);
    }
    instances.push_back(std::move(in));
  }
  return instances;
}

}  // namespace

void BM_PlanDynamicForest(benchmark::State& state) {
  const std::vector<DynamicForestInstance> instances =
      dynamic_forest_instances(static_cast<int>(state.range(0)), state.range(1) != 0);
  mh::MediumHorizonParams params;
  mh::MediumHorizonPlanner<double, 3> planner(params);
  StageTimer timer;
  planner.set_observer(&timer);
  mh::MediumHorizonOutput<double, 3> out;
  std::vector<mh::MediumHorizonInput<double, 3>> ins;
  for (const auto& inst : instances) {
    mh::MediumHorizonInput<double, 3> in;
    in.desired = &inst.desired;
    in.position = inst.start;
    in.half_extents = kDynamicForestHalf;
    in.workspace = kDynamicForestWorkspace;
    in.static_boxes = inst.boxes;
    in.dynamic_obstacles = inst.obs;
    ins.push_back(in);
  }
  for (const auto& in : ins) planner.plan(in, out);  // warm-up
  std::vector<double> us;
  us.reserve(1u << 20);
  for (auto& v : timer.us) {
    v.clear();
    v.reserve(1u << 20);
  }
  int failures = 0, soft = 0;
  double obstacles = 0, hyps = 0, rows = 0, dyn_rows = 0, expansions = 0, dyn_p = 0, escapes = 0, escaped = 0, dodged = 0;
  const std::size_t allocations_before = g_allocations;
  for (auto _ : state) {
    for (const auto& in : ins) {
      const double t0 = cpu_us();
      planner.plan(in, out);
      us.push_back(cpu_us() - t0);
      failures += out.status != Status::Ok;
      soft += out.optimization.soft_used;
      obstacles += out.dynamic.obstacles_considered;
      hyps += out.dynamic.hypotheses_considered;
      rows += out.optimization.inequalities;
      dyn_rows += out.optimization.dynamic_rows;
      expansions += static_cast<double>(out.search.expansions);
      dyn_p += out.dynamic.probability;
      escapes += out.search.escape_searched;
      escaped += out.search.escaped;
      dodged += out.search.dodged;
    }
  }
  const double n = static_cast<double>(us.size());
  state.counters["allocs_per_plan"] = static_cast<double>(g_allocations - allocations_before) / n;
  report(state, us, "ms", 1e-3);
  state.counters["search_median_ms"] = quantile(timer.us[1], 0.5) * 1e-3;
  state.counters["search_p99_ms"] = quantile(timer.us[1], 0.99) * 1e-3;
  state.counters["opt_median_ms"] = quantile(timer.us[2], 0.5) * 1e-3;
  state.counters["opt_p99_ms"] = quantile(timer.us[2], 0.99) * 1e-3;
  state.counters["failure_rate"] = failures / n;
  state.counters["soft_rate"] = soft / n;
  state.counters["mean_dyn_obstacles"] = obstacles / n;
  state.counters["mean_dyn_hypotheses"] = hyps / n;
  state.counters["mean_dyn_rows"] = dyn_rows / n;
  state.counters["mean_rows"] = rows / n;
  state.counters["mean_expansions"] = expansions / n;
  state.counters["mean_dyn_probability"] = dyn_p / n;
  state.counters["escape_search_rate"] = escapes / n;
  state.counters["escape_kept_rate"] = escaped / n;
  state.counters["dodge_rate"] = dodged / n;
}

// Part 3: the cost of DSHT rows and of the search's DSHT term. Plan inputs are recorded from a
// closed loop of 4 robots swapping through the centre (MH only, ideal tracking, perfect channel,
// 200 ms periods with random phases, 12 s) with the DSHT protocol on; each is then planned
// (range 0 = 1) with its DSHT rows and held DSHTs (no teammate boxes), or
// (range 0 = 0) from the same state with the part-1 teammate boxes instead.
struct DshtInstance {
  std::size_t robot = 0;
  double desired_time = 0;
  Eigen::Vector3d p, v, a;
  TimeNs now = 0;
  std::vector<mh::TimedPlane<double, 3>> rows;
  std::vector<mh::Dsht<double, 3>> dshts;
  std::vector<mh::Teammate<double, 3>> teammates;
};

struct DshtRecording {
  std::vector<PiecewiseCurve<double, 3>> desired;
  std::vector<DshtInstance> instances;
};

const DshtRecording& dsht_recording() {
  static const DshtRecording rec = [] {
    using V = Eigen::Vector3d;
    DshtRecording r;
    const int n = 4;
    const V half(0.25, 0.25, 0.15);
    std::vector<mh::TeamMember<double, 3>> team(n);
    for (int i = 0; i < n; ++i) {
      const double a = 2 * M_PI * i / n + 0.1;
      team[i].start_position = V(3 * std::cos(a), 3 * std::sin(a), 1);
      team[i].half_extents = half;
      r.desired.push_back(PiecewiseCurve<double, 3>::piecewise_linear_at_speed({team[i].start_position, -team[i].start_position + V(0, 0, 2)}, 1.0));
    }
    mh::MediumHorizonParams prm;
    std::vector<mh::DshtAgent<double, 3>> agents;
    std::vector<std::unique_ptr<mh::MediumHorizonPlanner<double, 3>>> planners;
    for (int i = 0; i < n; ++i) {
      agents.emplace_back(mh::DshtParams{}, i, team, 0);
      planners.push_back(std::make_unique<mh::MediumHorizonPlanner<double, 3>>(prm));
    }
    Rng rng(808);
    const TimeNs period = 200'000'000;
    std::vector<TimeNs> phase(n);
    for (int i = 0; i < n; ++i) phase[i] = rng.uniform_int(1, period);
    const AlignedBox<double, 3> ws(V(-10, -10, 0), V(10, 10, 2));
    mh::MediumHorizonOutput<double, 3> out;
    comm::PlanBroadcast<double, 3> msg;
    std::vector<const mh::Dsht<double, 3>*> held;
    for (TimeNs k = 0; k < 60; ++k)
      for (int i = 0; i < n; ++i) {
        const TimeNs now = phase[i] + k * period;
        DshtInstance in;
        in.robot = static_cast<std::size_t>(i);
        in.now = now;
        in.desired_time = ns_to_seconds(now);
        const auto& ex = agents[i].executing();
        const double lt = ex.local_time(now);
        in.p = ex.curve.eval(lt);
        in.v = ex.curve.eval(lt, 1);
        in.a = ex.curve.eval(lt, 2);
        agents[i].constraints_for_new_plan(now, in.rows);
        agents[i].held_dshts(held);
        for (const auto* d : held) in.dshts.push_back(*d);
        for (int j = 0; j < n; ++j)
          if (j != i) {
            mh::Teammate<double, 3> tm;
            tm.position = agents[j].executing().position(now);
            tm.half_extents = half;
            in.teammates.push_back(tm);
          }
        mh::MediumHorizonInput<double, 3> mi;
        mi.desired = &r.desired[i];
        mi.desired_time = in.desired_time;
        mi.position = in.p;
        mi.velocity = in.v;
        mi.acceleration = in.a;
        mi.half_extents = half;
        mi.workspace = ws;
        mi.timed_planes = in.rows;
        mi.dshts = held;
        mi.plan_start_ns = now;
        if (planners[i]->plan(mi, out) == Status::Ok) agents[i].on_plan_success(out.reference, now);
        agents[i].make_broadcast(msg, now);
        for (int j = 0; j < n; ++j)
          if (j != i) agents[j].on_message(msg, now);
        r.instances.push_back(std::move(in));
      }
    return r;
  }();
  return rec;
}

void BM_PlanDsht(benchmark::State& state) {
  using V = Eigen::Vector3d;
  const DshtRecording& rec = dsht_recording();
  const bool dsht = state.range(0) != 0;
  mh::MediumHorizonPlanner<double, 3> planner(mh::MediumHorizonParams{});
  StageTimer timer;
  planner.set_observer(&timer);
  mh::MediumHorizonOutput<double, 3> out;
  const AlignedBox<double, 3> ws(V(-10, -10, 0), V(10, 10, 2));
  std::vector<std::vector<const mh::Dsht<double, 3>*>> held(rec.instances.size());
  std::vector<mh::MediumHorizonInput<double, 3>> ins;
  for (std::size_t k = 0; k < rec.instances.size(); ++k) {
    const auto& r = rec.instances[k];
    mh::MediumHorizonInput<double, 3> in;
    in.desired = &rec.desired[r.robot];
    in.desired_time = r.desired_time;
    in.position = r.p;
    in.velocity = r.v;
    in.acceleration = r.a;
    in.half_extents = V(0.25, 0.25, 0.15);
    in.workspace = ws;
    if (dsht) {
      for (const auto& d : r.dshts) held[k].push_back(&d);
      in.timed_planes = r.rows;
      in.dshts = held[k];
      in.plan_start_ns = r.now;
    } else {
      in.teammates = r.teammates;
    }
    ins.push_back(in);
  }
  for (const auto& in : ins) planner.plan(in, out);  // warm-up
  std::vector<double> us;
  us.reserve(1u << 20);
  for (auto& v : timer.us) {
    v.clear();
    v.reserve(1u << 20);
  }
  int failures = 0;
  double rows = 0, dsht_rows = 0, timed = 0, expansions = 0;
  const std::size_t allocations_before = g_allocations;
  for (auto _ : state) {
    for (const auto& in : ins) {
      const double t0 = cpu_us();
      planner.plan(in, out);
      us.push_back(cpu_us() - t0);
      failures += out.status != Status::Ok;
      rows += out.optimization.inequalities;
      dsht_rows += out.optimization.dsht_rows;
      timed += out.dsht.timed_planes;
      expansions += static_cast<double>(out.search.expansions);
    }
  }
  const double n = static_cast<double>(us.size());
  state.counters["allocs_per_plan"] = static_cast<double>(g_allocations - allocations_before) / n;
  report(state, us, "ms", 1e-3);
  state.counters["search_median_ms"] = quantile(timer.us[1], 0.5) * 1e-3;
  state.counters["search_p99_ms"] = quantile(timer.us[1], 0.99) * 1e-3;
  state.counters["opt_median_ms"] = quantile(timer.us[2], 0.5) * 1e-3;
  state.counters["opt_p99_ms"] = quantile(timer.us[2], 0.99) * 1e-3;
  state.counters["failure_rate"] = failures / n;
  state.counters["mean_rows"] = rows / n;
  state.counters["mean_dsht_rows"] = dsht_rows / n;
  state.counters["mean_dsht_timed_planes"] = timed / n;
  state.counters["mean_expansions"] = expansions / n;
  state.counters["plans"] = static_cast<double>(ins.size());
  state.SetLabel(dsht ? "dsht" : "teammate_boxes");
}

// Recorded forest_400 plans: every input as the full stack planned it in the simulator
// (`mrnav run scenarios/forest_400.yaml --modules lh,mh,sh --seed 1 --mh-record FILE
// --mh-record-every K`, see benchmarks/data/README.md) — static boxes, moving obstacles with their
// behaviour hypotheses, DSHT rows and held DSHTs — replayed through a planner with the recorded
// parameters (so each replay is the simulator's plan). One pass plans every instance; the
// counters are per plan: median / p99 / max over instances of each instance's median CPU time
// over the passes, the pooled mean, and the split over the stages (goal, search, optimisation:
// medians, p99s and each stage's share of the total time), and what the search and the optimiser
// did. The slowest instances are listed on stderr once (where the tail comes from). Arg 1 replays
// without the vertical-escape search (other plans, for attribution only).
namespace {

/// One planner per distinct recorded parameter set (a run has one), and each input's planner.
struct RecordedPlanners {
  std::vector<std::string> keys;
  std::vector<std::unique_ptr<mh::MediumHorizonPlanner<double, 3>>> planners;
  std::vector<std::size_t> planner_of;
};

RecordedPlanners recorded_planners(const std::vector<mh::RecordedPlanInput>& inputs, bool no_vertical_escape) {
  RecordedPlanners r;
  for (const auto& rec : inputs) {
    mh::MediumHorizonParams prm = rec.params ? *rec.params : mh::MediumHorizonParams{};
    if (no_vertical_escape) prm.dynamic_vertical_escape = false;  // (attribution: what the escape search costs)
    const std::string key = mh::params_to_text(prm);
    std::size_t k = 0;
    while (k < r.keys.size() && r.keys[k] != key) ++k;
    if (k == r.keys.size()) {
      r.keys.push_back(key);
      r.planners.push_back(std::make_unique<mh::MediumHorizonPlanner<double, 3>>(prm));
    }
    r.planner_of.push_back(k);
  }
  return r;
}

/// What BM_PlanRecordedForest400 counts: per instance its CPU times over the passes (total and per
/// stage) and what its latest plan did, and the sums over every plan.
struct RecordedTally {
  explicit RecordedTally(std::size_t n)
      : per(n), status(n), inst_exp(n), inst_solves(n), inst_hyps(n), inst_rows(n), inst_wait(n), inst_escape(n) {
    for (auto& s3 : stage_per) s3.assign(n, {});
    pooled.reserve(1u << 20);
    for (auto& v : per) v.reserve(4096);
  }
  /// Instance i planned in `t` us, its stages in `stage_us`, with output `out`.
  void add(std::size_t i, double t, const double stage_us[3], const mh::MediumHorizonOutput<double, 3>& out) {
    per[i].push_back(t);
    pooled.push_back(t);
    total_sum += t;
    for (int k = 0; k < 3; ++k) {
      stage_per[k][i].push_back(stage_us[k]);
      stage_sum[k] += stage_us[k];
    }
    failures += out.status != Status::Ok;
    soft += out.optimization.soft_used;
    waits += out.search.wait_searched;
    escapes += out.search.escape_searched;
    expansions += static_cast<double>(out.search.expansions);
    rows += out.optimization.inequalities;
    dyn_rows += out.optimization.dynamic_rows;
    dsht_rows += out.optimization.dsht_rows;
    hyps += out.dynamic.hypotheses_considered;
    inter += out.dynamic.interactive_hypotheses;
    dyn_obs += out.dynamic.obstacles_considered;
    dsht_relevant += out.dsht.relevant;
    solves += out.optimization.solves;
    status[i] = out.status;
    inst_exp[i] = static_cast<int>(out.search.expansions);
    inst_solves[i] = out.optimization.solves;
    inst_hyps[i] = out.dynamic.hypotheses_considered;
    inst_rows[i] = out.optimization.inequalities;
    inst_wait[i] = out.search.wait_searched;
    inst_escape[i] = out.search.escape_searched;
  }
  /// Per instance, the median over the passes of its total (med) and of each stage (med_stage).
  void medians() {
    const std::size_t n_in = per.size();
    med.resize(n_in);
    for (std::size_t i = 0; i < n_in; ++i) med[i] = quantile(per[i], 0.5);
    for (int k = 0; k < 3; ++k) {
      med_stage[k].resize(n_in);
      for (std::size_t i = 0; i < n_in; ++i) med_stage[k][i] = quantile(stage_per[k][i], 0.5);
    }
  }
  void report(benchmark::State& state) const;
  void list_slowest(const std::vector<mh::RecordedPlanInput>& inputs) const;

  std::vector<std::vector<double>> per, stage_per[3];
  std::vector<double> pooled, med, med_stage[3];
  int failures = 0, soft = 0, waits = 0, escapes = 0;
  double expansions = 0, rows = 0, dyn_rows = 0, dsht_rows = 0, hyps = 0, inter = 0, solves = 0, dyn_obs = 0,
         dsht_relevant = 0, stage_sum[3] = {0, 0, 0}, total_sum = 0;
  std::vector<Status> status;
  std::vector<int> inst_exp, inst_solves, inst_hyps, inst_rows;
  std::vector<bool> inst_wait, inst_escape;
};

void RecordedTally::report(benchmark::State& state) const {
  const double n = static_cast<double>(pooled.size());
  // CPU time per plan (Google Benchmark's own time columns are per pass over all instances).
  state.counters["cpu_per_plan"] = benchmark::Counter(n, benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["median_ms"] = quantile(med, 0.5) * 1e-3;
  state.counters["p99_ms"] = quantile(med, 0.99) * 1e-3;
  state.counters["max_ms"] = quantile(med, 1.0) * 1e-3;
  state.counters["mean_ms"] = total_sum / n * 1e-3;
  state.counters["pooled_p99_ms"] = quantile(pooled, 0.99) * 1e-3;
  const char* names[3] = {"goal", "search", "opt"};
  for (int k = 0; k < 3; ++k) {
    state.counters[std::string(names[k]) + "_median_ms"] = quantile(med_stage[k], 0.5) * 1e-3;
    state.counters[std::string(names[k]) + "_p99_ms"] = quantile(med_stage[k], 0.99) * 1e-3;
    state.counters[std::string(names[k]) + "_share"] = total_sum > 0 ? stage_sum[k] / total_sum : 0;
  }
  state.counters["failure_rate"] = failures / n;
  state.counters["soft_rate"] = soft / n;
  state.counters["wait_search_rate"] = waits / n;
  state.counters["escape_search_rate"] = escapes / n;
  state.counters["mean_expansions"] = expansions / n;
  state.counters["mean_qp_solves"] = solves / n;
  state.counters["mean_rows"] = rows / n;
  state.counters["mean_dyn_rows"] = dyn_rows / n;
  state.counters["mean_dsht_rows"] = dsht_rows / n;
  state.counters["mean_dyn_obstacles"] = dyn_obs / n;
  state.counters["mean_dyn_hypotheses"] = hyps / n;
  state.counters["mean_interactive_hyps"] = inter / n;
  state.counters["mean_dsht_relevant"] = dsht_relevant / n;
  state.counters["plans"] = static_cast<double>(per.size());
}

// Where the tail comes from: the slowest instances.
void RecordedTally::list_slowest(const std::vector<mh::RecordedPlanInput>& inputs) const {
  const std::size_t n_in = per.size();
  std::vector<std::size_t> order(n_in);
  for (std::size_t i = 0; i < n_in; ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return med[a] > med[b]; });
  std::fprintf(stderr, "slowest recorded forest_400 plans (CPU ms: total goal/search/opt; expansions, qp solves, hypotheses, rows, wait/escape search, status):\n");
  for (std::size_t j = 0; j < std::min<std::size_t>(8, n_in); ++j) {
    const std::size_t i = order[j];
    std::fprintf(stderr, "  %-28s %7.2f  %5.2f/%6.2f/%6.2f  exp %6d  solves %d  hyps %3d  rows %4d  %s%s  %s\n",
                 inputs[i].name.c_str(), med[i] * 1e-3, med_stage[0][i] * 1e-3, med_stage[1][i] * 1e-3,
                 med_stage[2][i] * 1e-3, inst_exp[i], inst_solves[i], inst_hyps[i], inst_rows[i],
                 inst_wait[i] ? "W" : "-", inst_escape[i] ? "E" : "-", to_string(status[i]));
  }
}

}  // namespace

void BM_PlanRecordedForest400(benchmark::State& state) {
  const auto& inputs = plans("forest_400");
  if (inputs.empty()) {
    state.SkipWithError("no recorded plan inputs (benchmarks/data/mh_plan_forest_400.txt)");
    return;
  }
  RecordedPlanners rp = recorded_planners(inputs, state.range(0) == 1);
  StageTimer timer;
  for (auto& p : rp.planners) p->set_observer(&timer);
  mh::MediumHorizonOutput<double, 3> out;
  std::vector<mh::MediumHorizonInput<double, 3>> ins;
  for (const auto& r : inputs) ins.push_back(r.input());
  const std::size_t n_in = ins.size();
  for (std::size_t i = 0; i < n_in; ++i) rp.planners[rp.planner_of[i]]->plan(ins[i], out);  // warm-up
  for (auto& v : timer.us) {
    v.clear();
    v.reserve(1u << 16);
  }
  RecordedTally tally(n_in);
  const std::size_t allocations_before = g_allocations;
  for (auto _ : state) {
    for (std::size_t i = 0; i < n_in; ++i) {
      const std::size_t before[3] = {timer.us[0].size(), timer.us[1].size(), timer.us[2].size()};
      const double t0 = cpu_us();
      rp.planners[rp.planner_of[i]]->plan(ins[i], out);
      const double t = cpu_us() - t0;
      double stage_us[3] = {0, 0, 0};
      for (int k = 0; k < 3; ++k)
        for (std::size_t j = before[k]; j < timer.us[k].size(); ++j) stage_us[k] += timer.us[k][j];
      tally.add(i, t, stage_us, out);
    }
  }
  tally.medians();
  state.counters["allocs_per_plan"] =
      static_cast<double>(g_allocations - allocations_before) / static_cast<double>(tally.pooled.size());
  tally.report(state);
  state.SetLabel(std::string(rp.keys.size() == 1 ? "recorded params" : std::to_string(rp.keys.size()) + " param sets") +
                 (state.range(0) == 1 ? ", no vertical escape (not the simulator's plans)" : ""));
  // The slowest instances, once per process and variant.
  static bool listed[2] = {false, false};
  if (!listed[state.range(0) != 0]) {
    listed[state.range(0) != 0] = true;
    tally.list_slowest(inputs);
  }
}

// range(0): 0 = the recorded parameters (the simulator's plans); 1 = the same without the
// vertical-escape search (dynamic_vertical_escape = false), to show what that search costs.
BENCHMARK(BM_PlanRecordedForest400)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_OptimizeScaling)->ArgsProduct({{2, 3, 4, 5}, {0, 1}})->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_PlanDsht)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PlanDynamicForest)->ArgsProduct({{100, 400}, {0, 1}})->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PlanWorstCaseSearch)->Arg(3000)->Arg(10000)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_RecordedQp, forest, "forest")->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_RecordedQp, maze, "maze")->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_ReplayedQp, forest, "forest")->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_ReplayedQp, maze, "maze")->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Plan, forest, "forest")->Args({0, 1})->Args({0, 0})->Args({1, 1})->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Plan, maze, "maze")->Args({0, 1})->Args({0, 0})->Args({1, 1})->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
