// Moving obstacles in the MH planner (mrnav/mh/dynamic_obstacles.hpp, the timed planes of
// bezier_qp.hpp): the sub-curve matrix against de Casteljau splitting; the probability algebra
// over hypotheses and obstacles; the search and the planner avoiding an obstacle that crosses the
// straight path; ≥ 10³ seeded random optimiser instances whose timed planes hold at dense samples
// over each window; DSHT planes never relaxed by the soft retry; early rejection of edges
// (extend_within) leaving the search's results unchanged.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "mrnav/core/rng.hpp"
#include "mrnav/mh/dynamic_obstacles.hpp"
#include "mrnav/mh/planner.hpp"
#include "mrnav/qp/dual_active_set.hpp"

namespace mrnav::mh {
namespace {

using V3 = Eigen::Vector3d;
using Box3 = AlignedBox<double, 3>;
using B3 = BehaviorModel<double, 3>;
using M3 = MovementModel<double, 3>;

TEST(SubCurveMatrix, MatchesSplitting) {
  Rng rng(3);
  Eigen::MatrixXd S, work;
  for (int rep = 0; rep < 200; ++rep) {
    const int n = static_cast<int>(rng.uniform_int(2, 9));
    BezierCurve<double, 3>::ControlPoints P(3, n + 1);
    for (int j = 0; j <= n; ++j) P.col(j) = V3(rng.uniform(-2, 2), rng.uniform(-2, 2), rng.uniform(-2, 2));
    const double T = rng.uniform(0.2, 3.0);
    const BezierCurve<double, 3> c(T, P);
    double u0 = rng.uniform(0, 1), u1 = rng.uniform(0, 1);
    if (u0 > u1) std::swap(u0, u1);
    sub_curve_matrix(n, u0, u1, S, work);
    const auto sub = c.sub_curve(u0 * T, u1 * T);
    for (int j = 0; j <= n; ++j) {
      const V3 q = P * S.row(j).transpose();
      EXPECT_LT((q - sub.control_point(static_cast<unsigned>(j))).norm(), 1e-9) << n << " " << j;
    }
  }
}

PredictedObstacle<double, 3> obstacle(std::uint32_t id, const V3& p, const V3& half,
                                      std::vector<std::pair<B3, double>> hyps) {
  PredictedObstacle<double, 3> o;
  o.id = id;
  o.position = p;
  o.half_extents = half;
  for (const auto& [m, pr] : hyps) {
    o.hypotheses[static_cast<std::size_t>(o.num_hypotheses)].model = m;
    o.hypotheses[static_cast<std::size_t>(o.num_hypotheses)].probability = pr;
    ++o.num_hypotheses;
  }
  return o;
}

DynamicObstacleSettings settings() {
  DynamicObstacleSettings s;
  s.margin_m = 0.1;
  s.min_probability = 0.01;
  s.interactive_max_speed_mps = 3.0;
  s.horizon_s = 10.0;
  s.hold_s = 0.0;  // the hold term has tests of its own (dynamic_escape_test.cpp)
  s.goal_hold_s = 0.0;
  return s;
}

TEST(DynamicObstacleEvaluator, HypothesesOfOneObstacleAddUpObstaclesCombine) {
  // A still obstacle on the path: two hypotheses that both stay on it (zero, slow drift) count
  // p1 + p2, not 1 - (1 - p1)(1 - p2); a second obstacle combines independently.
  std::vector<PredictedObstacle<double, 3>> obs;
  obs.push_back(obstacle(0, V3(2, 0, 1), V3::Constant(0.3), {{B3(M3::zero()), 0.5}, {B3(M3::constant_velocity(V3(0, 0.01, 0))), 0.3},
                                                              {B3(M3::constant_velocity(V3(0, 3, 0))), 0.2}}));
  obs.push_back(obstacle(1, V3(3, 0, 1), V3::Constant(0.3), {{B3(M3::zero()), 0.4}}));
  StaticObstacleEvaluator<double, 3> statics;
  std::vector<PlanningObstacle<double, 3>> none;
  statics.reset(none, V3(0.25, 0.25, 0.15));
  DynamicObstacleEvaluator<double, 3> ev;
  ev.reset(&statics, obs, V3(0, 0, 1), V3(0.25, 0.25, 0.15), settings());
  ASSERT_EQ(ev.pairs().size(), 4u);
  EXPECT_TRUE(ev.time_dependent());
  const auto root = ev.begin_search();
  SearchCost<double> c;
  const auto a = ev.extend(root, SearchSegment<double, 3>{V3(0, 0, 1), V3(2, 0, 1), 0.0, 2.0}, c);
  EXPECT_NEAR(c.dynamic_probability, 0.8, 1e-12);  // the fast hypothesis left the path by t = 1.7
  const auto b = ev.extend(a, SearchSegment<double, 3>{V3(2, 0, 1), V3(2, 0, 1), 2.0, 2.5}, c);  // stay: no double counting
  EXPECT_NEAR(c.dynamic_probability, 0.8, 1e-12);
  ev.extend(b, SearchSegment<double, 3>{V3(2, 0, 1), V3(3, 0, 1), 2.5, 3.5}, c);
  EXPECT_NEAR(c.dynamic_probability, 1 - (1 - 0.8) * (1 - 0.4), 1e-12);
  EXPECT_EQ(c.static_probability, 0.0);
}

// An obstacle crossing the straight line from (0,0,1) to (5,0,1) at the time the robot would
// pass x = 2.5 (robot at 1 m/s), moving +y at 1 m/s.
PredictedObstacle<double, 3> crossing(double certainty = 1.0) {
  const V3 v(0, 1.0, 0);
  return obstacle(7, V3(2.5, -2.5, 1), V3(0.3, 0.3, 0.5),
                  certainty < 1 ? std::vector<std::pair<B3, double>>{{B3(M3::constant_velocity(v)), certainty}, {B3(M3::zero()), 1 - certainty}}
                                : std::vector<std::pair<B3, double>>{{B3(M3::constant_velocity(v)), 1.0}});
}

TEST(DynamicObstacleEvaluator, SearchAvoidsAnObstacleCrossingTheStraightPath) {
  std::vector<PredictedObstacle<double, 3>> obs{crossing()};
  StaticObstacleEvaluator<double, 3> statics;
  std::vector<PlanningObstacle<double, 3>> none;
  const V3 half(0.25, 0.25, 0.15);
  statics.reset(none, half);
  DynamicObstacleEvaluator<double, 3> ev;
  ev.reset(&statics, obs, V3(0, 0, 1), half, settings());
  SearchRequest<double, 3> rq;
  rq.start = V3(0, 0, 1);
  rq.goal = V3(5, 0, 1);
  rq.bounds = Box3(V3(-5, -5, 0.15), V3(10, 5, 2.85));
  rq.speed = 1.0;
  rq.planar = true;
  rq.max_expansions = 20000;
  rq.max_collision_probability = 0.999;
  SpatioTemporalSearch<double, 3> search;
  SearchResult<double, 3> res;
  // The straight line hits it.
  SearchCost<double> straight;
  ev.extend(ev.begin_search(), SearchSegment<double, 3>{rq.start, rq.goal, 0.0, 5.0}, straight);
  EXPECT_EQ(straight.dynamic_probability, 1.0);
  ASSERT_EQ(search.search(rq, ev, res), Status::Ok);
  EXPECT_EQ(res.cost.dynamic_probability, 0.0);
  EXPECT_GT(res.waypoints.size(), 2u);
  // Check the path against the obstacle's motion at fine resolution.
  const Box3 shape(-half, half);
  for (std::size_t i = 1; i < res.waypoints.size(); ++i) {
    const auto& a = res.waypoints[i - 1];
    const auto& b = res.waypoints[i];
    for (int s = 0; s <= 50; ++s) {
      const double t = a.time + (b.time - a.time) * s / 50.0;
      const V3 p = a.position + (b.position - a.position) * (s / 50.0);
      const V3 o = obs[0].position + t * V3(0, 1.0, 0);
      EXPECT_FALSE(shape.translated(p).intersects(Box3(o - obs[0].half_extents, o + obs[0].half_extents))) << t;
    }
  }
}

// Forwards a search's calls to `inner`. With `full`, extend_within is extend() (every edge
// evaluated in full: the search as it was before extend_within); else it is forwarded and the
// edges rejected early are counted.
class Forwarding final : public EdgeEvaluator<double, 3> {
 public:
  Forwarding(EdgeEvaluator<double, 3>* inner, bool full) : inner_(inner), full_(full) {}
  std::uint32_t begin_search() override { return inner_->begin_search(); }
  std::uint32_t extend(std::uint32_t parent, const SearchSegment<double, 3>& s, SearchCost<double>& c) override {
    return inner_->extend(parent, s, c);
  }
  std::uint32_t extend_within(std::uint32_t parent, const SearchSegment<double, 3>& s, SearchCost<double>& c,
                              const SearchCost<double>* bound, double max_probability) override {
    if (full_) return inner_->extend(parent, s, c);
    ++calls;
    const std::uint32_t a = inner_->extend_within(parent, s, c, bound, max_probability);
    rejected += a == kRejected;
    return a;
  }
  bool time_dependent() const override { return inner_->time_dependent(); }
  void extend_hold(std::uint32_t a, const V3& p, double t, SearchCost<double>& c) override { inner_->extend_hold(a, p, t, c); }
  long calls = 0, rejected = 0;

 private:
  EdgeEvaluator<double, 3>* inner_;
  bool full_;
};

// Early rejection (extend_within) is exact: on random worlds of certain and uncertain static
// boxes, moving obstacles (some interactive) and a DSHT, the search gives the same result, the
// same expansion and node counts and the same hit_edges() > 0 as when every edge is evaluated
// in full; and the worlds make it reject edges of both kinds (REACHGOAL, FORWARD / WAIT).
TEST(DynamicObstacleEvaluator, EarlyRejectionLeavesTheSearchUnchanged) {
  Rng rng(2024);
  const V3 half(0.25, 0.25, 0.15);
  StaticObstacleEvaluator<double, 3> statics;
  DynamicObstacleEvaluator<double, 3> dynamic;
  DshtSearchEvaluator<double, 3> dsht;
  CompositeEvaluator<double, 3> composite;
  SpatioTemporalSearch<double, 3> search;
  SearchResult<double, 3> full, within;
  long calls = 0, rejected = 0;
  int reached = 0, partial = 0, shaped = 0;
  for (int world = 0; world < 60; ++world) {
    std::vector<PlanningObstacle<double, 3>> boxes;
    for (int i = static_cast<int>(rng.uniform_int(0, 6)); i > 0; --i) {
      const V3 c(rng.uniform(1, 6), rng.uniform(-3, 3), 1.0);
      PlanningObstacle<double, 3> o;
      o.box = Box3(c - V3(rng.uniform(0.2, 0.8), rng.uniform(0.2, 1.5), 1.5), c + V3(rng.uniform(0.2, 0.8), rng.uniform(0.2, 1.5), 1.5));
      o.probability = rng.bernoulli(0.6) ? 1.0 : rng.uniform(0.1, 0.9);
      boxes.push_back(o);
    }
    std::vector<PredictedObstacle<double, 3>> obs;
    for (int i = static_cast<int>(rng.uniform_int(1, 8)); i > 0; --i) {
      const V3 c(rng.uniform(0.5, 6), rng.uniform(-3, 3), 1.0);
      const V3 v(rng.uniform(-0.8, 0.8), rng.uniform(-0.8, 0.8), 0);
      const B3 pushed(M3::constant_velocity(v), InteractionModel<double, 3>::repulsive(0.3, 2.0, 2.0, 0.5));
      obs.push_back(obstacle(static_cast<std::uint32_t>(i), c, V3::Constant(rng.uniform(0.2, 0.5)),
                             {{rng.bernoulli(0.3) ? pushed : B3(M3::constant_velocity(v)), 0.6},
                              {B3(M3::rotation(c + V3(1, 0, 0), 0.4, rng.bernoulli(0.5))), 0.4}}));
    }
    // A teammate's DSHT: planes x <= 2 + 0.5 t (the own side behind a plane that moves away).
    Dsht<double, 3> d;
    d.window_ns = 50'000'000;
    for (int k = 0; k < 200; ++k) d.planes.emplace_back(V3(1, 0, 0), -(2.0 + 0.5 * 0.05 * k + rng.uniform(0, 0.3)));
    const std::vector<const Dsht<double, 3>*> held{&d};

    SearchRequest<double, 3> rq;
    rq.start = V3(0, 0, 1);
    rq.goal = V3(rng.uniform(4, 7), rng.uniform(-2, 2), 1);
    rq.bounds = Box3(V3(-4, -4, 0.15), V3(8, 4, 2.85));
    rq.speed = 1.0;
    rq.planar = true;
    rq.wait = rng.bernoulli(0.5);
    rq.max_expansions = static_cast<int>(rng.uniform_int(50, 600));
    rq.max_collision_probability = 0.999;
    rq.partial = true;
    statics.reset(boxes, half);
    dynamic.reset(&statics, obs, rq.start, half, settings());
    dsht.reset(held, 0, half, Box3::empty());
    composite.reset({&dynamic, rng.bernoulli(0.7) ? &dsht : nullptr});

    Forwarding plain(&composite, true);
    search.search(rq, plain, full);
    const bool full_shaped = dynamic.hit_edges() > 0;
    Forwarding counted(&composite, false);
    search.search(rq, counted, within);
    calls += counted.calls;
    rejected += counted.rejected;
    reached += full.status == Status::Ok;
    partial += full.partial;
    shaped += full_shaped;

    EXPECT_EQ(within.status, full.status) << world;
    EXPECT_EQ(within.expansions, full.expansions) << world;
    EXPECT_EQ(within.generated, full.generated) << world;
    EXPECT_EQ(within.partial, full.partial) << world;
    EXPECT_EQ(within.partial_distance_to_goal, full.partial_distance_to_goal) << world;
    EXPECT_TRUE(within.cost == full.cost) << world;
    EXPECT_TRUE(within.held_cost == full.held_cost) << world;
    EXPECT_EQ(dynamic.hit_edges() > 0, full_shaped) << world;
    ASSERT_EQ(within.waypoints.size(), full.waypoints.size()) << world;
    for (std::size_t i = 0; i < full.waypoints.size(); ++i) {
      EXPECT_EQ(within.waypoints[i].position, full.waypoints[i].position) << world << " " << i;
      EXPECT_EQ(within.waypoints[i].time, full.waypoints[i].time) << world << " " << i;
      EXPECT_EQ(within.waypoints[i].action, full.waypoints[i].action) << world << " " << i;
    }
  }
  std::printf("early rejection: %ld of %ld edges; %d reached, %d partial, %d shaped by moving obstacles\n", rejected,
              calls, reached, partial, shaped);
  EXPECT_GT(rejected, calls / 20);
  EXPECT_GT(reached, 5);
  EXPECT_GT(partial, 5);
  EXPECT_GT(shaped, 20);
}

struct CrossingScene {
  PiecewiseCurve<double, 3> desired;
  MediumHorizonInput<double, 3> in;
  std::vector<PredictedObstacle<double, 3>> obs;
  CrossingScene() {
    desired = PiecewiseCurve<double, 3>::piecewise_linear_at_speed({V3(0, 0, 1), V3(8, 0, 1)}, 1.0);
    in.desired = &desired;
    in.position = V3(0, 0, 1);
    in.half_extents = V3(0.25, 0.25, 0.15);
    in.workspace = Box3(V3(-10, -10, 0), V3(10, 10, 3));
  }
};

TEST(MediumHorizonPlanner, AvoidsAMovingObstacle) {
  CrossingScene sc;
  sc.obs.push_back(crossing());
  sc.in.dynamic_obstacles = sc.obs;
  MediumHorizonParams prm;
  prm.lookahead_s = 4.0;
  MediumHorizonPlanner<double, 3> planner(prm);
  MediumHorizonOutput<double, 3> out;
  ASSERT_EQ(planner.plan(sc.in, out), Status::Ok) << to_string(out.failed_stage);
  EXPECT_EQ(out.dynamic.obstacles, 1);
  EXPECT_EQ(out.dynamic.hypotheses_considered, 1);
  EXPECT_EQ(out.dynamic.probability, 0.0);
  EXPECT_GT(out.dynamic.timed_planes, 0);
  EXPECT_GT(out.dynamic.rows, 0);
  EXPECT_FALSE(out.optimization.soft_used);
  // The reference never meets the obstacle's true motion.
  const Box3 shape(-sc.in.half_extents, sc.in.half_extents);
  for (double t = 0; t <= out.reference.duration() + 1.0; t += 0.005) {
    const V3 o = sc.obs[0].position + t * V3(0, 1.0, 0);
    EXPECT_FALSE(shape.translated(out.reference.eval(t)).intersects(Box3(o - sc.obs[0].half_extents, o + sc.obs[0].half_extents))) << t;
  }
  // The same input without the obstacle flies straight through where it would be.
  sc.in.dynamic_obstacles = View<PredictedObstacle<double, 3>>();
  MediumHorizonOutput<double, 3> blind;
  ASSERT_EQ(planner.plan(sc.in, blind), Status::Ok);
  EXPECT_EQ(blind.dynamic.hypotheses_considered, 0);
  EXPECT_TRUE(blind.timed_planes.empty());
}

TEST(MediumHorizonPlanner, UnlikelyHypothesisBelowThresholdIsIgnored) {
  CrossingScene sc;
  sc.obs.push_back(crossing(0.01));  // 1 % crossing, 99 % still far off the path
  sc.in.dynamic_obstacles = sc.obs;
  MediumHorizonParams prm;
  prm.lookahead_s = 4.0;
  MediumHorizonPlanner<double, 3> planner(prm);
  MediumHorizonOutput<double, 3> out;
  ASSERT_EQ(planner.plan(sc.in, out), Status::Ok);
  EXPECT_EQ(out.dynamic.hypotheses_considered, 1);  // only the still one (>= 0.02)
}

// ---- timed planes in the optimiser: random instances ----

struct TimedCase {
  std::vector<PathSegment<double, 3>> segs;
  std::vector<TimedPlane<double, 3>> planes;
  OptimizationRequest<double, 3> rq;
};

void random_case(Rng& rng, TimedCase& c) {
  c.segs.assign(static_cast<std::size_t>(rng.uniform_int(1, 5)), PathSegment<double, 3>{});
  V3 p(0, 0, 1);
  double total = 0;
  for (auto& s : c.segs) {
    s.from = p;
    p += V3(rng.uniform(-1, 1.5), rng.uniform(-1, 1), rng.uniform(-0.2, 0.2));
    s.to = p;
    s.duration = rng.uniform(0.3, 1.5);
    total += s.duration;
  }
  c.rq = OptimizationRequest<double, 3>{};
  c.rq.position = c.segs[0].from;
  c.rq.velocity = V3(rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3), 0);
  c.rq.half_extents = V3(0.25, 0.25, 0.15);
  c.rq.position_bounds = Box3(V3(-10, -10, -10), V3(10, 10, 10));
  c.rq.segments = c.segs;
  c.planes.clear();
  const int np = static_cast<int>(rng.uniform_int(1, 6));
  for (int k = 0; k < np; ++k) {
    TimedPlane<double, 3> tp;
    V3 n(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-0.3, 0.3));
    n.normalize();
    // Through a random point of the segments' hull, oriented so the start is on the own side
    // with room (0.3 m after the robot-box shift).
    const auto& s = c.segs[static_cast<std::size_t>(rng.uniform_int(0, static_cast<std::int64_t>(c.segs.size()) - 1))];
    const V3 q = s.from + rng.uniform(0, 1) * (s.to - s.from);
    tp.plane = Hyperplane<double, 3>::through(q, n);
    if (tp.plane.shifted_for_box(c.rq.half_extents).signed_distance(c.rq.position) > -0.3) {
      tp.plane = tp.plane.flipped();
      if (tp.plane.shifted_for_box(c.rq.half_extents).signed_distance(c.rq.position) > -0.3) continue;
    }
    const int kind = static_cast<int>(rng.uniform_int(0, 3));
    if (kind == 0) {  // short sub-interval of some piece
      tp.t0 = rng.uniform(0, total);
      tp.t1 = tp.t0 + rng.uniform(0, 0.1);
    } else if (kind == 1) {  // spanning pieces
      tp.t0 = rng.uniform(0, total);
      tp.t1 = tp.t0 + rng.uniform(0.5, 2.0);
    } else if (kind == 2) {  // past the end
      tp.t0 = total - rng.uniform(0, 0.3);
      tp.t1 = total + 5;
    } else {  // from the start
      tp.t0 = 0;
      tp.t1 = rng.uniform(0, total);
    }
    tp.source = rng.bernoulli(0.5) ? TimedPlaneSource::Dsht : TimedPlaneSource::DynamicObstacle;
    tp.group = static_cast<std::uint32_t>(k);
    c.planes.push_back(tp);
  }
  c.rq.timed_planes = c.planes;
}

/// Max over dense samples of each window of the shifted plane's signed distance.
double worst(const PiecewiseCurve<double, 3>& ref, const TimedPlane<double, 3>& tp, const V3& half) {
  const auto h = tp.plane.shifted_for_box(half);
  double w = -1e9;
  const double a = std::max(0.0, tp.t0), b = std::min(tp.t1, ref.duration() + 1.0);
  for (int s = 0; s <= 200; ++s) w = std::max(w, h.signed_distance(ref.eval(a + (b - a) * s / 200.0)));
  return w;
}

TEST(TrajectoryOptimizer, TimedPlanesHoldOverTheirWindows) {
  Rng rng(2024);
  MediumHorizonParams params;
  params.corridor_margin_m = 3.0;
  TrajectoryOptimizer<double, 3> opt(params);
  qp::DualActiveSetSolver solver;
  TimedCase c;
  int ok = 0, hard = 0, soft = 0, cases = 0, fixed = 0, binding = 0;
  while (cases < 1200) {
    random_case(rng, c);
    if (c.planes.empty()) continue;
    ++cases;
    PiecewiseCurve<double, 3> ref;
    OptimizationStats st;
    if (opt.optimize(c.rq, solver, ref, st) != Status::Ok) continue;
    ++ok;
    EXPECT_EQ(static_cast<std::size_t>(st.timed_planes), c.planes.size());
    if (st.fixed_row_violations > 0) {
      ++fixed;
      continue;
    }
    soft += st.soft_used;
    hard += !st.soft_used;
    EXPECT_GT(st.dynamic_rows + st.dsht_rows, 0);
    bool tight = false;
    for (const auto& tp : c.planes) tight |= worst(ref, tp, c.rq.half_extents) > -1e-3;
    binding += tight;
    for (const auto& tp : c.planes) {
      if (st.soft_used && tp.softenable()) continue;
      ASSERT_LE(worst(ref, tp, c.rq.half_extents), 1e-6) << "case " << cases << " window [" << tp.t0 << ", " << tp.t1 << "]";
    }
  }
  std::printf("timed planes: %d cases, %d ok (%d hard, %d soft, %d with fixed-row violations), %d with a binding plane\n", cases,
              ok, hard, soft, fixed, binding);
  EXPECT_GT(hard, 600);
  EXPECT_GT(binding, 300);
}

TEST(TrajectoryOptimizer, DshtPlanesAreNeverRelaxed) {
  // Contradictory dynamic-obstacle planes force the soft retry; the DSHT planes still hold, and
  // only the dynamic planes get slack.
  Rng rng(5);
  MediumHorizonParams params;
  params.corridor_margin_m = 3.0;
  TrajectoryOptimizer<double, 3> opt(params);
  qp::DualActiveSetSolver solver;
  int soft_cases = 0;
  for (int rep = 0; rep < 200; ++rep) {
    TimedCase c;
    random_case(rng, c);
    for (auto& tp : c.planes) tp.source = TimedPlaneSource::Dsht;
    // x >= 1.5 and x <= 0.5 over the same window: impossible without slack.
    const double total = [&] { double t = 0; for (auto& s : c.segs) t += s.duration; return t; }();
    TimedPlane<double, 3> a, b;
    a.plane = Hyperplane<double, 3>(V3(-1, 0, 0), 1.5 - 0.25);  // shifted: -x + 1.5 <= 0
    b.plane = Hyperplane<double, 3>(V3(1, 0, 0), -0.5 - 0.25);   // shifted: x - 0.5 <= 0
    a.t0 = b.t0 = 0.5 * total;
    a.t1 = b.t1 = 0.6 * total;
    a.group = 100;
    b.group = 101;
    c.planes.push_back(a);
    c.planes.push_back(b);
    c.rq.timed_planes = c.planes;
    PiecewiseCurve<double, 3> ref;
    OptimizationStats st;
    if (opt.optimize(c.rq, solver, ref, st) != Status::Ok) continue;
    ASSERT_TRUE(st.soft_used);
    ++soft_cases;
    EXPECT_EQ(st.timed_slack_groups, 2);
    if (st.fixed_row_violations > 0) continue;
    for (const auto& tp : c.planes)
      if (tp.source == TimedPlaneSource::Dsht) {
        ASSERT_LE(worst(ref, tp, c.rq.half_extents), 1e-6);
      }
  }
  EXPECT_GT(soft_cases, 50);
  // A DSHT contradiction alone is infeasible: nothing relaxes it.
  TimedCase c;
  random_case(rng, c);
  c.planes.clear();
  TimedPlane<double, 3> a, b;
  a.plane = Hyperplane<double, 3>(V3(-1, 0, 0), 1.5 - 0.25);
  b.plane = Hyperplane<double, 3>(V3(1, 0, 0), -0.5 - 0.25);
  a.t0 = b.t0 = 0.2;
  a.t1 = b.t1 = 0.3;
  a.source = b.source = TimedPlaneSource::Dsht;
  c.planes = {a, b};
  c.rq.timed_planes = c.planes;
  PiecewiseCurve<double, 3> ref;
  OptimizationStats st;
  EXPECT_NE(opt.optimize(c.rq, solver, ref, st), Status::Ok);
}

// Random forests with moving obstacles: hard plans keep every dynamic plane over its window and
// stay clear of every obstacle's prediction under the hypotheses they avoided.
TEST(MediumHorizonPlanner, RandomMovingObstacles) {
  Rng rng(77);
  MediumHorizonParams prm;
  MediumHorizonPlanner<double, 3> planner(prm);
  MediumHorizonOutput<double, 3> out;
  int ok = 0, worlds = 0, with_planes = 0;
  for (; worlds < 150; ++worlds) {
    CrossingScene sc;
    const int n = static_cast<int>(rng.uniform_int(1, 8));
    for (int i = 0; i < n; ++i) {
      const V3 c(rng.uniform(0.8, 6), rng.uniform(-3, 3), 1.0);
      if ((c - sc.in.position).head<2>().norm() < 1.5) continue;
      const double s = rng.uniform(0.2, 0.5);
      const V3 centre = c + V3(rng.uniform(-3, 3), rng.uniform(-3, 3), 0);
      std::vector<std::pair<B3, double>> hyps{{B3(M3::rotation(centre, s, rng.bernoulli(0.5))), 0.7},
                                              {B3(M3::constant_velocity(V3(rng.uniform(-0.4, 0.4), rng.uniform(-0.4, 0.4), 0))), 0.3}};
      sc.obs.push_back(obstacle(static_cast<std::uint32_t>(i), c, V3(0.35, 0.35, 0.35), hyps));
    }
    sc.in.dynamic_obstacles = sc.obs;
    if (planner.plan(sc.in, out) != Status::Ok) continue;
    ++ok;
    with_planes += !out.timed_planes.empty();
    if (out.optimization.soft_used || out.optimization.fixed_row_violations > 0) continue;
    for (const auto& tp : out.timed_planes) ASSERT_LE(worst(out.reference, tp, sc.in.half_extents), 1e-6) << worlds;
  }
  std::printf("moving obstacles: %d worlds, %d ok, %d with dynamic planes\n", worlds, ok, with_planes);
  EXPECT_GT(ok, 100);
  EXPECT_GT(with_planes, 30);
}

}  // namespace
}  // namespace mrnav::mh
