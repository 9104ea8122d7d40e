// Escaping moving obstacles in the MH planner (docs/mh-planner.md, "Squeezes"): the vertical
// escape when extruded static obstacles make the search planar but a moving obstacle blocks the
// planar corridor; the dodge (a partial path without progress that is safer than hovering);
// the static evaluator's local obstacle lists giving the same search as the full scan; and
// determinism of whole plans with moving obstacles.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "mrnav/core/rng.hpp"
#include "mrnav/mh/dynamic_obstacles.hpp"
#include "mrnav/mh/planner.hpp"

namespace mrnav::mh {
namespace {

using V3 = Eigen::Vector3d;
using Box3 = AlignedBox<double, 3>;
using B3 = BehaviorModel<double, 3>;
using M3 = MovementModel<double, 3>;

PredictedObstacle<double, 3> moving(std::uint32_t id, const V3& p, const V3& half, const V3& v) {
  PredictedObstacle<double, 3> o;
  o.id = id;
  o.position = p;
  o.velocity = v;
  o.half_extents = half;
  o.hypotheses[0].model = B3(M3::constant_velocity(v));
  o.hypotheses[0].probability = 1.0;
  o.num_hypotheses = 1;
  return o;
}

// A corridor along +x between two full-height walls (so the planner's search is planar), the
// robot at its entrance, the desired line through it, and a box coming head-on down the corridor
// at the robot's height that fills its width.
struct Corridor {
  PiecewiseCurve<double, 3> desired;
  std::vector<Box3> walls;
  std::vector<PredictedObstacle<double, 3>> obs;
  MediumHorizonInput<double, 3> in;
  Corridor() {
    desired = PiecewiseCurve<double, 3>::piecewise_linear_at_speed({V3(0, 0, 2), V3(8, 0, 2)}, 1.0);
    walls.push_back(Box3(V3(0.5, 0.45, 0), V3(7, 1.0, 4)));
    walls.push_back(Box3(V3(0.5, -1.0, 0), V3(7, -0.45, 4)));
    obs.push_back(moving(3, V3(5, 0, 2), V3(0.3, 0.3, 0.3), V3(-0.5, 0, 0)));
    in.desired = &desired;
    in.position = V3(0, 0, 2);
    in.half_extents = V3(0.25, 0.25, 0.15);
    in.workspace = Box3(V3(-10, -10, 0), V3(10, 10, 4));
    in.static_boxes = walls;
    in.dynamic_obstacles = obs;
  }
};

bool meets(const PiecewiseCurve<double, 3>& ref, const V3& half, const PredictedObstacle<double, 3>& o, double until) {
  const Box3 shape(-half, half);
  for (double t = 0; t <= until; t += 0.005) {
    const V3 c = o.position + t * o.velocity;
    if (shape.translated(ref.eval(t)).intersects(Box3(c - o.half_extents, c + o.half_extents))) return true;
  }
  return false;
}

TEST(VerticalEscape, ClimbsOverABoxComingDownAPlanarCorridor) {
  Corridor sc;
  MediumHorizonParams prm;
  prm.lookahead_s = 4.0;
  MediumHorizonPlanner<double, 3> planner(prm);
  MediumHorizonOutput<double, 3> out;
  ASSERT_EQ(planner.plan(sc.in, out), Status::Ok) << to_string(out.failed_stage) << " " << to_string(out.status);
  EXPECT_TRUE(out.search.escape_searched);
  EXPECT_TRUE(out.search.escaped);
  EXPECT_FALSE(out.search.planar);
  EXPECT_FALSE(out.search.partial);
  EXPECT_EQ(out.dynamic.probability, 0.0);
  double z_max = 0, z_min = 10;
  for (double t = 0; t <= out.reference.duration(); t += 0.01) {
    z_max = std::max(z_max, out.reference.eval(t)[2]);
    z_min = std::min(z_min, out.reference.eval(t)[2]);
  }
  EXPECT_GT(z_max - z_min, 0.4);  // it left the obstacle's height band
  EXPECT_FALSE(meets(out.reference, sc.in.half_extents, sc.obs[0], out.reference.duration() + prm.dynamic_hold_s));

  // Without the escape the search stays planar and cannot avoid the box.
  MediumHorizonParams flat = prm;
  flat.dynamic_vertical_escape = false;
  MediumHorizonPlanner<double, 3> planar(flat);
  MediumHorizonOutput<double, 3> po;
  planar.plan(sc.in, po);
  EXPECT_TRUE(po.search.planar);
  EXPECT_FALSE(po.search.escape_searched);
  // (It dodges at best: a partial path out of the box's way, or it fails, or it is hit.)
  EXPECT_TRUE(po.status != Status::Ok || po.search.partial || po.dynamic.probability > 0);
}

TEST(VerticalEscape, NotSearchedWhenThePlanarPathIsClear) {
  Corridor sc;
  sc.obs[0] = moving(3, V3(5, 6, 2), V3(0.3, 0.3, 0.3), V3(0, 0.5, 0));  // moving away, outside
  MediumHorizonParams prm;
  prm.lookahead_s = 4.0;
  MediumHorizonPlanner<double, 3> planner(prm);
  MediumHorizonOutput<double, 3> out;
  ASSERT_EQ(planner.plan(sc.in, out), Status::Ok);
  EXPECT_TRUE(out.search.planar);
  EXPECT_FALSE(out.search.escape_searched);
}

TEST(Dodge, HoveringRobotGetsOutOfTheWayOfAnIncomingBox) {
  // The desired trajectory has ended where the robot hovers; a large slow box comes straight at
  // it and reaches it at t = 1.8 s, within the 2 s hold at the goal: staying is not an option.
  PiecewiseCurve<double, 3> desired = PiecewiseCurve<double, 3>::piecewise_linear_at_speed({V3(-2, 0, 2), V3(0, 0, 2)}, 1.0);
  std::vector<PredictedObstacle<double, 3>> obs{moving(1, V3(1.5, 0, 2), V3(0.6, 0.6, 0.5), V3(-0.3, 0, 0))};
  MediumHorizonInput<double, 3> in;
  in.desired = &desired;
  in.desired_time = desired.duration() + 1.0;
  in.position = V3(0, 0, 2);
  in.half_extents = V3(0.25, 0.25, 0.15);
  in.workspace = Box3(V3(-10, -10, 0), V3(10, 10, 4));
  in.dynamic_obstacles = obs;

  // The hold term and the hover probability.
  StaticObstacleEvaluator<double, 3> statics;
  std::vector<PlanningObstacle<double, 3>> none;
  statics.reset(none, in.half_extents);
  DynamicObstacleSettings ds;
  ds.min_probability = 0.01;
  ds.interactive_max_speed_mps = 3.0;
  ds.horizon_s = 10.0;
  ds.hold_s = 2.0;
  ds.goal_hold_s = 1.0;
  DynamicObstacleEvaluator<double, 3> ev;
  ev.reset(&statics, obs, in.position, in.half_extents, ds);
  ev.set_goal(V3(5, 5, 2));
  const auto root = ev.begin_search();
  SearchCost<double> c;
  ev.extend_hold(root, in.position, 0.0, c);
  EXPECT_EQ(c.dynamic_probability, 1.0);  // hit within 2 s
  ev.set_goal(in.position);
  SearchCost<double> g;
  ev.extend_hold(root, in.position, 0.0, g);
  EXPECT_EQ(g.dynamic_probability, 0.0);  // at the goal the 1 s hold ends before contact
  EXPECT_EQ(ev.hover_probability(in.position, 3.0), 1.0);
  EXPECT_EQ(ev.hover_probability(in.position, 1.0), 0.0);

  MediumHorizonParams prm;
  MediumHorizonPlanner<double, 3> planner(prm);
  MediumHorizonOutput<double, 3> out;
  ASSERT_EQ(planner.plan(in, out), Status::Ok) << to_string(out.failed_stage) << " " << to_string(out.status);
  EXPECT_EQ(out.dynamic.probability, 0.0);
  EXPECT_FALSE(meets(out.reference, in.half_extents, obs[0], 3.0));
  // Without the hold the robot would stay: the goal path (zero length) is clear until the end.
  MediumHorizonParams no_hold = prm;
  no_hold.dynamic_hold_s = 0;
  MediumHorizonPlanner<double, 3> stay(no_hold);
  ASSERT_EQ(stay.plan(in, out), Status::Ok);
  EXPECT_TRUE(meets(out.reference, in.half_extents, obs[0], 3.0));
}

TEST(StaticObstacleEvaluator, LocalListsGiveTheSameSearch) {
  Rng rng(11);
  for (int rep = 0; rep < 30; ++rep) {
    std::vector<PlanningObstacle<double, 3>> obs;
    for (int i = 0; i < 40; ++i) {
      PlanningObstacle<double, 3> o;
      const V3 c(rng.uniform(-5, 5), rng.uniform(-5, 5), rng.uniform(0, 4));
      o.box = Box3::from_center_size(c, V3(rng.uniform(0.2, 1), rng.uniform(0.2, 1), rng.uniform(0.2, 4)));
      o.probability = rng.bernoulli(0.2) ? 0.3 : 1.0;
      if (o.box.inflated(0.4).contains(V3(0, 0, 2))) continue;
      obs.push_back(o);
    }
    SearchRequest<double, 3> rq;
    rq.start = V3(0, 0, 2);
    rq.goal = V3(rng.uniform(-5, 5), rng.uniform(-5, 5), rng.uniform(0.5, 3.5));
    rq.bounds = Box3(V3(-5, -5, 0.15), V3(5, 5, 3.85));
    rq.max_expansions = 2000;
    rq.partial = true;
    rq.max_collision_probability = 0.999;
    const V3 half(0.25, 0.25, 0.15);
    StaticObstacleEvaluator<double, 3> full, local;
    full.reset(obs, half);
    local.reset(obs, half);
    local.set_local_radius(rq.step * std::sqrt(3.0));
    SpatioTemporalSearch<double, 3> s1, s2;
    SearchResult<double, 3> r1, r2;
    s1.search(rq, full, r1);
    s2.search(rq, local, r2);
    ASSERT_EQ(r1.status, r2.status) << rep;
    EXPECT_EQ(r1.cost, r2.cost) << rep;
    EXPECT_EQ(r1.expansions, r2.expansions) << rep;
    ASSERT_EQ(r1.waypoints.size(), r2.waypoints.size()) << rep;
    for (std::size_t i = 0; i < r1.waypoints.size(); ++i) EXPECT_EQ(r1.waypoints[i].position, r2.waypoints[i].position);
  }
}

// Whole plans with moving obstacles (and the escape) are bit-for-bit repeatable, on one planner
// instance (scratch reused) and across instances.
TEST(MediumHorizonPlanner, DeterministicWithMovingObstacles) {
  Rng rng(5);
  std::vector<Corridor> scenes(1);
  std::vector<std::vector<PredictedObstacle<double, 3>>> rot(12);
  MediumHorizonParams prm;
  prm.lookahead_s = 4.0;
  MediumHorizonPlanner<double, 3> a(prm), b(prm);
  MediumHorizonOutput<double, 3> oa, ob, oc;
  auto same = [](const MediumHorizonOutput<double, 3>& x, const MediumHorizonOutput<double, 3>& y) {
    if (x.status != y.status || x.search.expansions != y.search.expansions || x.search.escaped != y.search.escaped ||
        x.dynamic.probability != y.dynamic.probability || x.reference.num_pieces() != y.reference.num_pieces())
      return false;
    for (double t = 0; t <= x.reference.duration(); t += 0.05)
      if (x.reference.eval(t) != y.reference.eval(t)) return false;
    return true;
  };
  for (auto& sc : scenes) {
    a.plan(sc.in, oa);
    b.plan(sc.in, ob);
    a.plan(sc.in, oc);
    EXPECT_TRUE(same(oa, ob));
    EXPECT_TRUE(same(oa, oc));
  }
  // Rotating boxes around a pillar field.
  std::vector<Box3> pillars;
  for (int i = 0; i < 15; ++i) {
    const V3 c(rng.uniform(-5, 5), rng.uniform(-5, 5), 2);
    if (c.head<2>().norm() < 1.0) continue;
    pillars.push_back(Box3::from_center_size(c, V3(0.4, 0.4, 4)));
  }
  PiecewiseCurve<double, 3> desired = PiecewiseCurve<double, 3>::piecewise_linear_at_speed({V3(0, 0, 2), V3(7, 1, 2)}, 1.0);
  for (auto& obs : rot) {
    obs.clear();
    for (int i = 0; i < 20; ++i) {
      PredictedObstacle<double, 3> o;
      o.id = static_cast<std::uint32_t>(i);
      o.position = V3(rng.uniform(-5, 5), rng.uniform(-5, 5), rng.uniform(0.5, 3.5));
      if ((o.position - V3(0, 0, 2)).norm() < 1.2) continue;
      o.half_extents = V3::Constant(0.35);
      const B3 r(M3::rotation(V3(1, 1, 0), 0.3, rng.bernoulli(0.5)));
      o.velocity = r.velocity(o.position);
      o.hypotheses[0] = {r, 0.8};
      o.hypotheses[1] = {B3(M3::constant_velocity(o.velocity)), 0.2};
      o.num_hypotheses = 2;
      obs.push_back(o);
    }
    MediumHorizonInput<double, 3> in;
    in.desired = &desired;
    in.position = V3(0, 0, 2);
    in.half_extents = V3(0.25, 0.25, 0.15);
    in.workspace = Box3(V3(-10, -10, 0), V3(10, 10, 4));
    in.static_boxes = pillars;
    in.dynamic_obstacles = obs;
    a.plan(in, oa);
    b.plan(in, ob);
    a.plan(in, oc);
    EXPECT_TRUE(same(oa, ob));
    EXPECT_TRUE(same(oa, oc));
  }
}

}  // namespace
}  // namespace mrnav::mh
