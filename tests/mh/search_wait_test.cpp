// The search's WAIT action (docs/mh-planner.md, "Waiting"): with a time-dependent evaluator the
// robot may hover in its cell, so that a passage blocked for a while is taken once it clears;
// without it (or with a time-independent evaluator) nothing changes; consecutive waits become
// one hover segment; and, in the whole planner, a robot lets an obstacle crossing its corridor
// pass instead of planning through it.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "mrnav/mh/dynamic_obstacles.hpp"
#include "mrnav/mh/planner.hpp"
#include "mrnav/mh/search.hpp"

namespace mrnav::mh {
namespace {

using V2 = Eigen::Vector2d;
using Box2 = AlignedBox<double, 2>;
using V3 = Eigen::Vector3d;
using Box3 = AlignedBox<double, 3>;

// Everything beyond x = gate_x is occupied until t = open_s (a moving obstacle sitting in the
// way for a while): an edge touching that region before open_s gets dynamic probability 1.
class GateEvaluator final : public EdgeEvaluator<double, 2> {
 public:
  double gate_x = 0.25, open_s = 2.0;
  bool timed = true;
  std::uint32_t begin_search() override { return 0; }
  std::uint32_t extend(std::uint32_t parent, const SearchSegment<double, 2>& s, SearchCost<double>& cost) override {
    const bool hit = std::max(s.from[0], s.to[0]) > gate_x && s.t0 < open_s;
    if (hit || parent == 1) cost.dynamic_probability = 1.0;
    return hit || parent == 1 ? 1 : 0;
  }
  bool time_dependent() const override { return timed; }
};

// A one-row lattice from (0, 0) to (3, 0): the robot cannot step aside or back.
SearchRequest<double, 2> corridor_request() {
  SearchRequest<double, 2> rq;
  rq.start = V2(0, 0);
  rq.goal = V2(3, 0);
  rq.bounds = Box2(V2(0, 0), V2(3, 0));
  rq.step = 0.5;
  rq.speed = 1.0;
  rq.max_expansions = 500;
  rq.max_collision_probability = 0.5;
  return rq;
}

TEST(SearchWait, HoversUntilThePassageClears) {
  GateEvaluator ev;
  SpatioTemporalSearch<double, 2> search;
  SearchResult<double, 2> r;
  auto rq = corridor_request();

  // Without WAIT every path enters the blocked region early: all are dropped.
  EXPECT_EQ(search.search(rq, ev, r), Status::NoPath);

  rq.wait = true;
  ASSERT_EQ(search.search(rq, ev, r), Status::Ok);
  EXPECT_EQ(r.cost.dynamic_probability, 0.0);
  // Waits at the start (0.5 s each: step / speed) until t >= 2, then flies straight on.
  int waits = 0;
  double departure = 0;
  for (std::size_t i = 1; i < r.waypoints.size(); ++i) {
    const auto& w = r.waypoints[i];
    if (w.action == SearchAction::Wait) {
      ++waits;
      EXPECT_EQ(w.position, rq.start);
      EXPECT_NEAR(w.time - r.waypoints[i - 1].time, 0.5, 1e-12);
    } else if (departure == 0) {
      departure = r.waypoints[i - 1].time;
    }
  }
  EXPECT_EQ(waits, 4);
  EXPECT_NEAR(departure, 2.0, 1e-9);
  EXPECT_NEAR(r.waypoints.back().time, 5.0, 1e-9);
  EXPECT_EQ(r.waypoints.back().position, rq.goal);
  // A wait costs the distance flown in its time: 3 m of flight + 4 x 0.5 m.
  EXPECT_NEAR(r.cost.distance_m(), 5.0, 1e-6);
  EXPECT_EQ(r.cost.rotations, 0);

  // A wait of its own length (rq.wait_s) gives the same departure here.
  rq.wait_s = 1.0;
  ASSERT_EQ(search.search(rq, ev, r), Status::Ok);
  EXPECT_EQ(r.cost.dynamic_probability, 0.0);
  EXPECT_EQ(r.waypoints[1].action, SearchAction::Wait);
  EXPECT_NEAR(r.waypoints[1].time, 1.0, 1e-12);
}

TEST(SearchWait, NoEffectWithoutTimeOrWhenNotNeeded) {
  GateEvaluator ev;
  SpatioTemporalSearch<double, 2> search;
  SearchResult<double, 2> a, b;
  auto rq = corridor_request();
  // A passage that is open from the start: the same path with or without WAIT.
  ev.open_s = 0.0;
  ASSERT_EQ(search.search(rq, ev, a), Status::Ok);
  rq.wait = true;
  ASSERT_EQ(search.search(rq, ev, b), Status::Ok);
  ASSERT_EQ(a.waypoints.size(), b.waypoints.size());
  for (std::size_t i = 0; i < a.waypoints.size(); ++i) {
    EXPECT_EQ(a.waypoints[i].position, b.waypoints[i].position);
    EXPECT_EQ(a.waypoints[i].action, b.waypoints[i].action);
  }
  EXPECT_TRUE(a.cost == b.cost);
  // A time-independent evaluator: WAIT is never generated (it could not help).
  ev.open_s = 2.0;
  ev.timed = false;
  EXPECT_EQ(search.search(rq, ev, b), Status::NoPath);
}

TEST(SearchWait, ConsecutiveWaitsMergeIntoOneHoverSegment) {
  GateEvaluator ev;
  SpatioTemporalSearch<double, 2> search;
  SearchResult<double, 2> r;
  auto rq = corridor_request();
  rq.wait = true;
  ASSERT_EQ(search.search(rq, ev, r), Status::Ok);
  StaticObstacleEvaluator<double, 2> statics;
  std::vector<PlanningObstacle<double, 2>> none;
  statics.reset(View<PlanningObstacle<double, 2>>(none), V2(0.2, 0.2));
  std::vector<PathSegment<double, 2>> path;
  std::vector<std::uint32_t> sa, sb;
  merge_segments<double, 2>(r.waypoints, statics, path, sa, sb);
  ASSERT_EQ(path.size(), 2u);  // hover 2 s, then one straight piece to the goal
  EXPECT_EQ(path[0].from, rq.start);
  EXPECT_EQ(path[0].to, rq.start);
  EXPECT_NEAR(path[0].duration, 2.0, 1e-12);
  EXPECT_EQ(path[1].from, rq.start);
  EXPECT_EQ(path[1].to, rq.goal);
  EXPECT_NEAR(path[1].duration, 3.0, 1e-12);
}

PredictedObstacle<double, 3> crossing(const V3& p, const V3& half, const V3& v) {
  PredictedObstacle<double, 3> o;
  o.id = 1;
  o.position = p;
  o.velocity = v;
  o.half_extents = half;
  o.hypotheses[0].model = BehaviorModel<double, 3>(MovementModel<double, 3>::constant_velocity(v));
  o.hypotheses[0].probability = 1.0;
  o.num_hypotheses = 1;
  return o;
}

// A dead-end start: the robot sits at the closed end of a corridor along +x (full-height walls:
// the search is planar) and a box crosses the corridor just ahead of it, passing through the
// walls: the first cell ahead is swept for about 4 s and there is no room to step back. Nothing
// but waiting (or planning through the box) gets the robot down the corridor.
TEST(SearchWait, PlannerLetsACrossingObstaclePass) {
  PiecewiseCurve<double, 3> desired = PiecewiseCurve<double, 3>::piecewise_linear_at_speed({V3(0, 0, 2), V3(8, 0, 2)}, 1.0);
  std::vector<Box3> walls{Box3(V3(-0.6, 0.45, 0), V3(7, 1.0, 4)), Box3(V3(-0.6, -1.0, 0), V3(7, -0.45, 4)),
                          Box3(V3(-1.2, -1.0, 0), V3(-0.45, 1.0, 4))};
  std::vector<PredictedObstacle<double, 3>> obs{crossing(V3(0.75, -0.9, 2), V3(0.3, 0.4, 0.4), V3(0, 0.35, 0))};
  MediumHorizonInput<double, 3> in;
  in.desired = &desired;
  in.position = V3(0, 0, 2);
  in.half_extents = V3(0.2, 0.2, 0.15);
  in.workspace = Box3(V3(-10, -10, 0), V3(10, 10, 4));
  in.static_boxes = walls;
  in.dynamic_obstacles = obs;
  MediumHorizonParams prm;
  prm.lookahead_s = 4.0;
  prm.dynamic_vertical_escape = false;

  prm.dynamic_wait = true;
  MediumHorizonPlanner<double, 3> planner(prm);
  MediumHorizonOutput<double, 3> out;
  ASSERT_EQ(planner.plan(in, out), Status::Ok) << to_string(out.failed_stage) << " " << to_string(out.status);
  EXPECT_EQ(out.dynamic.probability, 0.0);
  EXPECT_EQ(out.search.cost.dynamic_probability, 0.0);
  EXPECT_TRUE(out.search.wait_searched);  // the first search (no WAIT) found nothing safe
  EXPECT_TRUE(out.search.waited);
  bool hovers = false;
  for (const auto& s : out.path) hovers |= s.from == s.to;
  EXPECT_TRUE(hovers);

  prm.dynamic_wait = false;
  MediumHorizonPlanner<double, 3> no_wait(prm);
  MediumHorizonOutput<double, 3> out2;
  no_wait.plan(in, out2);
  EXPECT_TRUE(out2.status != Status::Ok || out2.dynamic.probability > 0.0 || out2.search.partial);
}

}  // namespace
}  // namespace mrnav::mh
