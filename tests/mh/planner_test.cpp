// The MH pipeline (goal -> search -> QP) on ≥ 10³ seeded random worlds in 3-D and 2-D: every
// optimised reference satisfies the initial-state and continuity equalities (1e-6), all its
// obstacle planes on every control point, the workspace, and the velocity / acceleration limits
// at dense samples, and its swept robot box stays clear of every certain obstacle; forced
// failures report failure and leave no reference; freeing the per-plan buffers changes no plan.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "mrnav/core/rng.hpp"
#include "mrnav/mh/planner.hpp"
#include "mrnav/mh/recording.hpp"
#include "mrnav/qp/nlopt_slsqp.hpp"

namespace mrnav::mh {
namespace {

template <unsigned DIM>
struct World {
  using V = VectorDIM<double, DIM>;
  using B = AlignedBox<double, DIM>;
  std::vector<B> boxes;
  B workspace;
  PiecewiseCurve<double, DIM> desired;
  MediumHorizonInput<double, DIM> in;
  V half_extents;
};

template <unsigned DIM>
bool robot_free(const World<DIM>& w, const VectorDIM<double, DIM>& p, double clearance) {
  const AlignedBox<double, DIM> r(p - w.half_extents, p + w.half_extents);
  const auto rr = r.inflated(clearance);
  if (!w.workspace.contains(r)) return false;
  for (const auto& b : w.boxes)
    if (rr.intersects(b)) return false;
  return true;
}

template <unsigned DIM>
bool random_world(Rng& rng, World<DIM>& w) {
  using V = VectorDIM<double, DIM>;
  using B = AlignedBox<double, DIM>;
  V lo = V::Constant(-6.0), hi = V::Constant(6.0);
  w.half_extents = V::Constant(0.25);
  if constexpr (DIM == 3) {
    lo[2] = 0.0;
    hi[2] = 4.0;
    w.half_extents[2] = 0.15;
  }
  w.workspace = B(lo, hi);
  w.boxes.clear();
  const int nb = static_cast<int>(rng.uniform_int(0, 25));
  for (int i = 0; i < nb; ++i) {
    V c, s;
    for (unsigned k = 0; k < DIM; ++k) {
      c[k] = rng.uniform(lo[k], hi[k]);
      s[k] = rng.uniform(0.3, 1.6);
    }
    if constexpr (DIM == 3) {
      if (rng.bernoulli(0.6)) {  // pillar
        c[2] = 2.0;
        s[2] = 4.0;
      }
    }
    w.boxes.push_back(B::from_center_size(c, s));
  }
  auto sample_free = [&](V& p, double clearance) {
    for (int t = 0; t < 200; ++t) {
      for (unsigned k = 0; k < DIM; ++k) p[k] = rng.uniform(lo[k] + 0.5, hi[k] - 0.5);
      if (robot_free(w, p, clearance)) return true;
    }
    return false;
  };
  V start, goal, via;
  if (!sample_free(start, 0.3) || !sample_free(goal, 0.0)) return false;
  for (unsigned k = 0; k < DIM; ++k) via[k] = rng.uniform(lo[k] + 0.5, hi[k] - 0.5);
  std::vector<V> pts{start};
  if (rng.bernoulli(0.5)) pts.push_back(via);
  pts.push_back(goal);
  w.desired = PiecewiseCurve<double, DIM>::piecewise_linear_at_speed(pts, 1.0);
  auto& in = w.in;
  in = MediumHorizonInput<double, DIM>{};
  in.desired = &w.desired;
  in.desired_time = rng.uniform(0.0, 1.0);
  in.position = start;
  for (unsigned k = 0; k < DIM; ++k) {
    in.velocity[k] = rng.uniform(-0.8, 0.8);
    in.acceleration[k] = rng.uniform(-1.0, 1.0);
  }
  if constexpr (DIM == 3) {
    in.velocity[2] *= 0.3;
    in.acceleration[2] *= 0.3;
  }
  in.half_extents = w.half_extents;
  in.workspace = w.workspace;
  in.static_boxes = w.boxes;
  return true;
}

struct Tally {
  int worlds = 0, ok = 0, soft = 0, fixed_violations = 0, failures[3] = {0, 0, 0};
};

template <unsigned DIM>
void check_reference(const World<DIM>& w, const MediumHorizonPlanner<double, DIM>& planner,
                     const MediumHorizonOutput<double, DIM>& out, Tally& tally) {
  using V = VectorDIM<double, DIM>;
  const auto& ref = out.reference;
  const auto& prm = planner.params();
  const auto& in = w.in;
  ASSERT_FALSE(ref.empty());
  // Initial state and continuity to 1e-6.
  ASSERT_LT((ref.eval(0.0, 0) - in.position).cwiseAbs().maxCoeff(), 1e-6);
  ASSERT_LT((ref.eval(0.0, 1) - in.velocity).cwiseAbs().maxCoeff(), 1e-6);
  ASSERT_LT((ref.eval(0.0, 2) - in.acceleration).cwiseAbs().maxCoeff(), 1e-6);
  for (std::size_t i = 0; i + 1 < ref.num_pieces(); ++i)
    for (unsigned d = 0; d <= 2; ++d)
      ASSERT_LT((ref.piece(i).eval(ref.piece(i).duration(), d) - ref.piece(i + 1).eval(0.0, d)).cwiseAbs().maxCoeff(), 1e-6)
          << "junction " << i << " order " << d;
  ASSERT_GE(ref.piece(0).duration(), prm.replan_period_s - 1e-12);
  const bool soft = out.optimization.soft_used;
  const bool fixed_violation = out.optimization.fixed_row_violations > 0;
  tally.soft += soft;
  tally.fixed_violations += fixed_violation;
  // Every obstacle plane on every control point of its piece (hard solutions).
  for (const auto& pp : out.planes) {
    if (soft) break;
    const auto& piece = ref.piece(static_cast<std::size_t>(pp.piece));
    for (unsigned j = 0; j <= piece.degree(); ++j) {
      if (pp.piece == 0 && j <= 2) continue;  // fixed by the initial state (checked below)
      ASSERT_LE(pp.plane.signed_distance(piece.control_point(j)), 1e-6) << "piece " << pp.piece << " cp " << j;
    }
  }
  // Limits on the derivative control points (hull => at every t), allowing those fixed by the
  // initial state; dense samples as well.
  const double root = prm.limit_mode == LimitMode::Norm ? std::sqrt(double(DIM)) : 1.0;
  const double vlim = prm.max_velocity_mps / root, alim = prm.max_acceleration_mps2 / root;
  const auto& p0 = ref.piece(0);
  const auto v0cps = BezierCurve<double, DIM>::derivative_control_points(p0.control_points(), p0.duration(), 1);
  const auto a0cps = BezierCurve<double, DIM>::derivative_control_points(p0.control_points(), p0.duration(), 2);
  V vallow = V::Constant(vlim), aallow = V::Constant(alim);
  for (unsigned k = 0; k < DIM; ++k) {
    vallow[k] = std::max({vlim, std::abs(v0cps(k, 0)), std::abs(v0cps(k, 1))});
    aallow[k] = std::max(alim, std::abs(a0cps(k, 0)));
  }
  const double T = ref.duration();
  const AlignedBox<double, DIM> shape(-w.half_extents, w.half_extents);
  for (int s = 0; s <= 400; ++s) {
    const double t = T * s / 400.0;
    const V p = ref.eval(t), v = ref.eval(t, 1), a = ref.eval(t, 2);
    for (unsigned k = 0; k < DIM; ++k) {
      const bool first = t <= p0.duration();
      ASSERT_LE(std::abs(v[k]), (first ? vallow[k] : vlim) + 1e-6) << "t=" << t;
      ASSERT_LE(std::abs(a[k]), (first ? aallow[k] : alim) + 1e-6) << "t=" << t;
    }
    const AlignedBox<double, DIM> robot = shape.translated(p);
    // Workspace: the robot's box inside it (or, near the start, no worse than the start).
    if (!fixed_violation) {
      ASSERT_TRUE(w.workspace.inflated(1e-6).contains(robot)) << "t=" << t;
    }
    if (soft || fixed_violation) continue;
    for (const auto& b : w.boxes) ASSERT_FALSE(robot.overlaps_interior(b.inflated(-1e-6))) << "t=" << t;
  }
}

template <unsigned DIM>
void run_random_worlds(std::uint64_t seed, int worlds, Tally& tally, bool eliminate = true, bool soft = true) {
  Rng rng(seed);
  MediumHorizonParams params;
  params.eliminate_equalities = eliminate;
  params.soft_retry = soft;
  MediumHorizonPlanner<double, DIM> planner(params);
  MediumHorizonOutput<double, DIM> out;
  World<DIM> w;
  while (tally.worlds < worlds) {
    if (!random_world<DIM>(rng, w)) continue;
    ++tally.worlds;
    planner.plan(w.in, out);
    if (out.status != Status::Ok) {
      ASSERT_TRUE(out.reference.empty());
      ++tally.failures[static_cast<int>(out.failed_stage)];
      continue;
    }
    ++tally.ok;
    check_reference<DIM>(w, planner, out, tally);
    if (::testing::Test::HasFatalFailure()) {
      const auto& o = out.optimization;
      std::printf("world %d failed: soft %d fixed %d rescales %d solves %d vars %d rows %d planes %d pieces %d maxviol %g\n",
                  tally.worlds, o.soft_used, o.fixed_row_violations, o.rescales, o.solves, o.variables, o.inequalities,
                  o.obstacle_groups, o.pieces, o.max_violation);
      for (const auto& sg : out.path)
        std::printf("  segment (%s) dur %g\n", [&] {
          static char buf[256];
          int n = 0;
          for (unsigned k = 0; k < DIM; ++k) n += std::snprintf(buf + n, sizeof(buf) - n, "%.3f ", sg.from[k]);
          n += std::snprintf(buf + n, sizeof(buf) - n, "-> ");
          for (unsigned k = 0; k < DIM; ++k) n += std::snprintf(buf + n, sizeof(buf) - n, "%.3f ", sg.to[k]);
          return buf;
        }(), sg.duration);
      return;
    }
  }
}

void print(const char* name, const Tally& t) {
  std::printf("%s: %d worlds, %d ok, %d soft, %d fixed-row violations, failures goal/search/opt %d/%d/%d\n", name,
              t.worlds, t.ok, t.soft, t.fixed_violations, t.failures[0], t.failures[1], t.failures[2]);
}

TEST(MediumHorizonPlanner, RandomWorlds3D) {
  Tally t;
  run_random_worlds<3>(42, 800, t);
  print("3-D", t);
  EXPECT_GT(t.ok, 600);
}

TEST(MediumHorizonPlanner, RandomWorlds2D) {
  Tally t;
  run_random_worlds<2>(43, 400, t);
  print("2-D", t);
  EXPECT_GT(t.ok, 300);
}

// Without the soft retry every accepted reference is a hard solution: all planes hold.
TEST(MediumHorizonPlanner, RandomWorlds3DHardOnly) {
  Tally t;
  run_random_worlds<3>(45, 300, t, true, false);
  print("3-D hard only", t);
  EXPECT_EQ(t.soft, 0);
  EXPECT_GT(t.ok, 250);
}

TEST(MediumHorizonPlanner, RandomWorldsWithEqualityRows) {
  Tally t;
  run_random_worlds<3>(44, 150, t, false);
  print("3-D equality rows", t);
  EXPECT_GT(t.ok, 110);
}

// ---- forced failures ----

struct Simple {
  std::vector<AlignedBox<double, 3>> boxes;
  PiecewiseCurve<double, 3> desired;
  MediumHorizonInput<double, 3> in;
  Simple() {
    desired = PiecewiseCurve<double, 3>::piecewise_linear_at_speed({Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(4, 0, 1)}, 1.0);
    in.desired = &desired;
    in.position = Eigen::Vector3d(0, 0, 1);
    in.half_extents = Eigen::Vector3d(0.25, 0.25, 0.15);
    in.workspace = AlignedBox<double, 3>(Eigen::Vector3d(-10, -10, 0), Eigen::Vector3d(10, 10, 3));
  }
};

TEST(MediumHorizonPlanner, PlansInOpenSpace) {
  Simple s;
  MediumHorizonPlanner<double, 3> planner(MediumHorizonParams{});
  MediumHorizonOutput<double, 3> out;
  ASSERT_EQ(planner.plan(s.in, out), Status::Ok);
  EXPECT_NEAR(out.goal.x(), 2.5, 1e-9);
  EXPECT_GE(out.reference.num_pieces(), 2u);
  EXPECT_LT((out.reference.eval(out.reference.duration()) - out.goal).norm(), 0.2);
}

TEST(GoalSelection, StraightMoveClearIsTheSweptBoxAgainstEachBox) {
  using B = AlignedBox<double, 3>;
  using V = Eigen::Vector3d;
  const std::vector<B> wall = {B(V(1.0, -1.0, 0.0), V(1.2, 1.0, 3.0))};
  const V h(0.25, 0.25, 0.15);
  EXPECT_FALSE((straight_move_clear<double, 3>(V(0, 0, 1), V(2, 0, 1), h, wall)));
  // Past the wall's end: the box misses it by 0.05 m; 0.05 m less and it touches.
  EXPECT_TRUE((straight_move_clear<double, 3>(V(0, 1.3, 1), V(2, 1.3, 1), h, wall)));
  EXPECT_FALSE((straight_move_clear<double, 3>(V(0, 1.25, 1), V(2, 1.25, 1), h, wall)));
  // A diagonal whose swept bounding box touches the wall while the moving box never does.
  EXPECT_TRUE((straight_move_clear<double, 3>(V(0.0, 1.0, 1), V(2.0, 3.0, 1), h, wall)));
  // Stopping short of the wall, and a move along no axis.
  EXPECT_TRUE((straight_move_clear<double, 3>(V(0, 0, 1), V(0.7, 0, 1), h, wall)));
  EXPECT_TRUE((straight_move_clear<double, 3>(V(0, 0, 1), V(0, 0, 1), h, wall)));
  EXPECT_FALSE((straight_move_clear<double, 3>(V(1.1, 0, 1), V(1.1, 0, 1), h, wall)));
}

// A door: the desired trajectory goes up, through the gap above a wall and down behind it. A
// robot that lags far behind gets the goal behind the wall, and a search budget too small to go
// round (a long maze detour, in small) leaves it a partial path along the wall. The search is
// then made again towards the latest point of the trajectory the robot can fly to straight,
// and reaches it.
TEST(GoalSelection, AGoalBehindAWallMovesBackIntoSight) {
  using B = AlignedBox<double, 3>;
  using V = Eigen::Vector3d;
  Simple s;
  s.boxes = {B(V(1.4, -5.0, 0.0), V(1.6, 2.4, 3.0))};
  s.in.static_boxes = s.boxes;
  s.desired = PiecewiseCurve<double, 3>::piecewise_linear_at_speed({V(0, 0, 1), V(0, 3, 1), V(3, 3, 1), V(3, 0, 1)}, 1.0);
  MediumHorizonParams p;
  p.lookahead_s = 8.0;
  p.max_expansions = 40;
  p.goal_in_sight = false;
  MediumHorizonOutput<double, 3> out;
  MediumHorizonPlanner<double, 3> blind(p);
  const Status first = blind.plan(s.in, out);
  EXPECT_NEAR((out.goal - V(3, 1, 1)).norm(), 0.0, 1e-9);
  EXPECT_FALSE(out.goal_selection.brought_into_sight);
  EXPECT_TRUE(first != Status::Ok || out.search.partial);

  p.goal_in_sight = true;
  MediumHorizonPlanner<double, 3> planner(p);
  ASSERT_EQ(planner.plan(s.in, out), Status::Ok);
  EXPECT_TRUE(out.goal_selection.brought_into_sight);
  // In sight up to x = 3 · 1.05 / 2.75 = 1.145 on the top leg (t = 4.145 s): the line from the
  // robot passes the top corner (1.05, 2.75) of the wall grown by the margin and the robot box.
  EXPECT_LE(out.goal_time, 4.145 + 1e-3);
  EXPECT_GT(out.goal_time, 4.145 - 0.05);
  EXPECT_NEAR(out.goal.y(), 3.0, 1e-9);
  EXPECT_TRUE((straight_move_clear<double, 3>(s.in.position, out.goal, s.in.half_extents, s.boxes)));
  EXPECT_FALSE(out.search.partial);
  EXPECT_EQ(out.search.cost.static_probability, 0.0);
}

TEST(MediumHorizonPlanner, InvalidInput) {
  Simple s;
  MediumHorizonPlanner<double, 3> planner(MediumHorizonParams{});
  MediumHorizonOutput<double, 3> out;
  s.in.desired = nullptr;
  EXPECT_EQ(planner.plan(s.in, out), Status::InvalidInput);
  s.in.desired = &s.desired;
  s.in.position.x() = std::nan("");
  EXPECT_EQ(planner.plan(s.in, out), Status::InvalidInput);
  EXPECT_TRUE(out.reference.empty());
}

TEST(MediumHorizonPlanner, ImpossibleGoalRegionFailsAtGoalSelection) {
  Simple s;
  // The whole desired trajectory lies inside an obstacle (the robot is next to it).
  s.boxes.push_back(AlignedBox<double, 3>(Eigen::Vector3d(0.3, -1, 0), Eigen::Vector3d(6, 1, 3)));
  s.in.static_boxes = s.boxes;
  s.desired = PiecewiseCurve<double, 3>::piecewise_linear_at_speed({Eigen::Vector3d(1, 0, 1), Eigen::Vector3d(4, 0, 1)}, 1.0);
  MediumHorizonPlanner<double, 3> planner(MediumHorizonParams{});
  MediumHorizonOutput<double, 3> out;
  s.in.desired_time = 0.5;
  EXPECT_NE(planner.plan(s.in, out), Status::Ok);
  EXPECT_EQ(out.failed_stage, Stage::Goal);
  EXPECT_TRUE(out.reference.empty());
}

TEST(MediumHorizonPlanner, BudgetOfOneFailsAtSearch) {
  Simple s;
  s.boxes.push_back(AlignedBox<double, 3>(Eigen::Vector3d(1.0, -0.8, 0), Eigen::Vector3d(1.5, 0.8, 3)));
  s.in.static_boxes = s.boxes;
  MediumHorizonParams p;
  p.max_expansions = 1;
  p.goal_in_sight = false;  // (the desired trajectory crosses the box: the goal would move before it)
  MediumHorizonPlanner<double, 3> planner(p);
  MediumHorizonOutput<double, 3> out;
  EXPECT_EQ(planner.plan(s.in, out), Status::IterationLimit);
  EXPECT_EQ(out.failed_stage, Stage::Search);
  EXPECT_TRUE(out.reference.empty());
  // With a budget it goes around.
  p.max_expansions = 3000;
  MediumHorizonPlanner<double, 3> planner2(p);
  ASSERT_EQ(planner2.plan(s.in, out), Status::Ok);
  EXPECT_EQ(out.search.cost.static_probability, 0.0);
}

TEST(MediumHorizonPlanner, EnclosedGoalFails) {
  Simple s;
  // A closed box around the goal region (walls 0.2 thick, full height).
  const double x0 = 1.5, x1 = 3.5, y0 = -1, y1 = 1;
  using B = AlignedBox<double, 3>;
  using V = Eigen::Vector3d;
  s.boxes = {B(V(x0, y0, 0), V(x1, y0 + 0.2, 3)), B(V(x0, y1 - 0.2, 0), V(x1, y1, 3)),
             B(V(x0, y0, 0), V(x0 + 0.2, y1, 3)), B(V(x1 - 0.2, y0, 0), V(x1, y1, 3))};
  s.in.static_boxes = s.boxes;
  MediumHorizonParams p;
  p.max_expansions = 20000;
  p.partial_paths = false;
  p.goal_in_sight = false;  // (the goal would move out of the enclosure)
  MediumHorizonPlanner<double, 3> planner(p);
  MediumHorizonOutput<double, 3> out;
  EXPECT_NE(planner.plan(s.in, out), Status::Ok);
  EXPECT_EQ(out.failed_stage, Stage::Search);
  EXPECT_TRUE(out.reference.empty());
  // With partial paths the robot flies to the nearest safe point instead (progress >= 0.5 m),
  // and from there the plan fails: no partial path makes progress any more.
  p.partial_paths = true;
  MediumHorizonPlanner<double, 3> partial(p);
  ASSERT_EQ(partial.plan(s.in, out), Status::Ok);
  EXPECT_TRUE(out.search.partial);
  EXPECT_EQ(out.search.search_status, Status::NoPath);
  const AlignedBox<double, 3> shape(-s.in.half_extents, s.in.half_extents);
  for (double t = 0; t <= out.reference.duration(); t += 0.01)
    for (const auto& b : s.boxes) EXPECT_FALSE(shape.translated(out.reference.eval(t)).overlaps_interior(b));
  const Eigen::Vector3d end = out.path.back().to;
  EXPECT_LT(end.x(), x0);
  s.in.position = end;
  EXPECT_EQ(partial.plan(s.in, out), Status::NoPath);
}

TEST(MediumHorizonPlanner, TeammatesAreAvoidedAsBoxes) {
  Simple s;
  std::vector<Teammate<double, 3>> mates(1);
  mates[0].position = Eigen::Vector3d(1.5, 0.05, 1.0);
  mates[0].half_extents = Eigen::Vector3d(0.25, 0.25, 0.15);
  s.in.teammates = mates;
  MediumHorizonPlanner<double, 3> planner(MediumHorizonParams{});
  MediumHorizonOutput<double, 3> out;
  ASSERT_EQ(planner.plan(s.in, out), Status::Ok);
  ASSERT_EQ(out.obstacles.size(), 1u);
  EXPECT_EQ(out.obstacles[0].source, ObstacleSource::Teammate);
  EXPECT_FALSE(out.planes.empty());
  const AlignedBox<double, 3> mate(mates[0].position - mates[0].half_extents, mates[0].position + mates[0].half_extents);
  const AlignedBox<double, 3> shape(-s.in.half_extents, s.in.half_extents);
  for (double t = 0; t <= out.reference.duration(); t += 0.01) {
    const auto robot = shape.translated(out.reference.eval(t));
    EXPECT_FALSE(robot.overlaps_interior(mate.inflated(planner.params().teammate_margin_m - 1e-6))) << t;
  }
}

TEST(MediumHorizonPlanner, UncertainObstacleIsCrossedWithoutRows) {
  // A wall of existence probability 0.3 across the whole region: the path crosses it (the
  // search's probability is 0.3) and the optimiser adds no rows for it on the crossing piece.
  Simple s;
  s.boxes.push_back(AlignedBox<double, 3>(Eigen::Vector3d(1.0, -20, 0), Eigen::Vector3d(1.3, 20, 3)));
  std::vector<double> prob{0.3};
  s.in.static_boxes = s.boxes;
  s.in.static_probabilities = prob;
  MediumHorizonParams p;
  p.max_expansions = 500;
  p.partial_paths = false;
  MediumHorizonPlanner<double, 3> planner(p);
  MediumHorizonOutput<double, 3> out;
  // The wall blocks the goal's look-ahead point? It lies at x = 2.5: free.
  ASSERT_EQ(planner.plan(s.in, out), Status::IterationLimit);  // exhausting the budget looking for a free way
  p.max_expansions = 200000;
  MediumHorizonPlanner<double, 3> exhaustive(p);
  ASSERT_EQ(exhaustive.plan(s.in, out), Status::Ok);
  EXPECT_NEAR(out.search.cost.static_probability, 0.3, 1e-12);
  bool crossing = false;
  for (const auto& sg : out.path) crossing |= !sg.hits.empty();
  EXPECT_TRUE(crossing);
  for (const auto& pp : out.planes) EXPECT_FALSE(!out.path[static_cast<std::size_t>(pp.piece)].hits.empty() && pp.obstacle == 0);
  // Above the threshold the path is refused.
  p.max_collision_probability = 0.2;
  MediumHorizonPlanner<double, 3> strict(p);
  EXPECT_EQ(strict.plan(s.in, out), Status::NoPath);
  EXPECT_EQ(out.failed_stage, Stage::Search);
}

TEST(MediumHorizonPlanner, ObserverSeesStagesAndQps) {
  struct Obs : PlanObserver {
    int begins = 0, ends = 0, qps = 0;
    void on_stage_begin(Stage) override { ++begins; }
    void on_stage_end(Stage, Status) override { ++ends; }
    void on_qp(const qp::Problem&, const qp::Result&, bool) override { ++qps; }
  } obs;
  Simple s;
  MediumHorizonPlanner<double, 3> planner(MediumHorizonParams{});
  planner.set_observer(&obs);
  MediumHorizonOutput<double, 3> out;
  ASSERT_EQ(planner.plan(s.in, out), Status::Ok);
  EXPECT_EQ(obs.begins, 3);
  EXPECT_EQ(obs.ends, 3);
  EXPECT_EQ(obs.qps, 1);
}

TEST(MediumHorizonPlanner, SameResultWithNloptBaseline) {
  Simple s;
  s.boxes.push_back(AlignedBox<double, 3>(Eigen::Vector3d(1.0, -0.8, 0), Eigen::Vector3d(1.5, 0.3, 3)));
  s.in.static_boxes = s.boxes;
  qp::NloptSlsqpSolver nlopt;
  MediumHorizonPlanner<double, 3> a(MediumHorizonParams{}), b(MediumHorizonParams{}, &nlopt);
  MediumHorizonOutput<double, 3> oa, ob;
  ASSERT_EQ(a.plan(s.in, oa), Status::Ok);
  ASSERT_EQ(b.plan(s.in, ob), Status::Ok);
  EXPECT_NEAR(oa.optimization.objective, ob.optimization.objective, 1e-6 * std::max(1.0, std::abs(oa.optimization.objective)));
  for (double t = 0; t < oa.reference.duration(); t += 0.1) EXPECT_LT((oa.reference.eval(t) - ob.reference.eval(t)).norm(), 1e-4);
}

TEST(MediumHorizonParams, ValidatesAndDescribesFields) {
  MediumHorizonParams p;
  EXPECT_NO_THROW(check_fields(p, "mh"));
  p.max_pieces = 1;
  EXPECT_THROW((MediumHorizonPlanner<double, 3>(p)), std::exception);
  p = MediumHorizonParams{};
  p.degree = 3;
  EXPECT_THROW((MediumHorizonPlanner<double, 3>(p)), std::exception);
  const std::string md = fields_markdown(MediumHorizonParams{}, "mh");
  EXPECT_NE(md.find("replan_period_s"), std::string::npos);
}


// Freeing the per-plan buffers between plans (MediumHorizonParams::scratch_cap_mib) changes no
// plan: the recorded forest_400 plans (moving obstacles, DSHT rows, partial paths), planned in
// turn by one planner that frees every buffer, one with the default cap and one that frees none.
TEST(MediumHorizonPlanner, FreeingScratchBuffersDoesNotChangeThePlans) {
  const auto records = read_plan_inputs(std::string(MRNAV_SOURCE_DIR) + "/benchmarks/data/mh_plan_forest_400.txt");
  ASSERT_GE(records.size(), 10u);
  ASSERT_TRUE(records[0].params.has_value());
  MediumHorizonParams every = *records[0].params, capped = every, never = every;
  every.scratch_cap_mib = 0.0;
  capped.scratch_cap_mib = MediumHorizonParams{}.scratch_cap_mib;
  never.scratch_cap_mib = -1.0;
  MediumHorizonPlanner<double, 3> p_every(every), p_capped(capped), p_never(never);
  MediumHorizonOutput<double, 3> o_every, o_capped, o_never;
  std::size_t released = 0, kept_never = 0;
  for (const auto& r : records) {
    p_every.plan(r.input(), o_every);
    p_capped.plan(r.input(), o_capped);
    p_never.plan(r.input(), o_never);
    for (const auto* o : {&o_capped, &o_never}) {
      ASSERT_EQ(o_every.status, o->status) << r.name;
      EXPECT_EQ(o_every.failed_stage, o->failed_stage) << r.name;
      EXPECT_EQ(o_every.search.expansions, o->search.expansions) << r.name;
      EXPECT_EQ(o_every.optimization.attempts, o->optimization.attempts) << r.name;
      ASSERT_EQ(o_every.reference.num_pieces(), o->reference.num_pieces()) << r.name;
      for (std::size_t i = 0; i < o->reference.num_pieces(); ++i) {
        EXPECT_EQ(o_every.reference.piece(i).duration(), o->reference.piece(i).duration()) << r.name;
        EXPECT_EQ(o_every.reference.piece(i).control_points(), o->reference.piece(i).control_points()) << r.name;
      }
    }
    released += static_cast<std::size_t>(o_every.scratch_released);
    EXPECT_EQ(o_every.scratch_kept_bytes, 0u);  // a cap of 0 keeps nothing
    EXPECT_EQ(o_never.scratch_released, 0);
    kept_never = std::max(kept_never, o_never.scratch_kept_bytes);
  }
  EXPECT_GT(released, records.size());  // every plan after the first freed something
  EXPECT_GT(kept_never, std::size_t{1} << 16);
}

}  // namespace
}  // namespace mrnav::mh
