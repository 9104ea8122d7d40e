// WallDistance (the partial-path measure around static obstacles): the lattice length in open
// space, the way round a wall, walled-off cells, the vertical leg in 3-D; and the search's partial
// path with it: the gap round a wall instead of the dead end nearest the goal.
#include <algorithm>
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "mrnav/mh/search.hpp"
#include "mrnav/mh/wall_distance.hpp"

namespace mrnav::mh {
namespace {

using V2 = Eigen::Vector2d;
using Box2 = AlignedBox<double, 2>;
using V3 = Eigen::Vector3d;
using Box3 = AlignedBox<double, 3>;

template <unsigned DIM>
std::vector<PlanningObstacle<double, DIM>> statics(const std::vector<AlignedBox<double, DIM>>& boxes) {
  std::vector<PlanningObstacle<double, DIM>> o;
  for (std::size_t i = 0; i < boxes.size(); ++i) {
    PlanningObstacle<double, DIM> ob;
    ob.box = boxes[i];
    ob.source_index = static_cast<std::uint32_t>(i);
    o.push_back(ob);
  }
  return o;
}

const Box2 kRegion(V2(-5, -5), V2(5, 5));
const V2 kHalf(0.25, 0.25);
constexpr double kUnreached = WallDistance<double, 2>::kUnreached;

TEST(WallDistance, OpenSpaceIsTheOctileLatticeLength) {
  WallDistance<double, 2> f;
  const std::vector<PlanningObstacle<double, 2>> none;
  const V2 goal(3.0, 1.0);  // on the lattice: the seed cell itself is at distance 0
  f.build(V2::Zero(), 0.5, kRegion, goal, kHalf, View<PlanningObstacle<double, 2>>(none));
  EXPECT_NEAR(f(goal), 0.0, 1e-12);
  for (int i = -10; i <= 10; ++i)
    for (int j = -10; j <= 10; ++j) {
      const V2 p(0.5 * i, 0.5 * j);
      // From the seeds (the 4 x 4 cells round the goal, at their straight-line distances) on by
      // octile steps.
      double expected = 1e9;
      for (int si = 5; si <= 8; ++si)
        for (int sj = 1; sj <= 4; ++sj) {
          const V2 seed(0.5 * si, 0.5 * sj);
          const V2 d = (seed - p).cwiseAbs();
          expected = std::min(expected, (seed - goal).norm() + std::sqrt(2.0) * d.minCoeff() + (d.maxCoeff() - d.minCoeff()));
        }
      EXPECT_NEAR(f(p), expected, 1e-9) << p.transpose();
      EXPECT_GE(f(p), (goal - p).norm() - 1e-9);
      EXPECT_LE(f(p), (goal - p).norm() * 1.0824 + 1e-9);  // octile / Euclid <= 2 sqrt(2 - sqrt 2)
    }
  // Outside the region: the straight line plus the penalty.
  EXPECT_NEAR(f(V2(8, 0)), (goal - V2(8, 0)).norm() + kUnreached, 1e-9);
}

TEST(WallDistance, GoesRoundAWallAndLeavesWalledOffCellsUnreached) {
  // A wall at x in [1, 1.4] from y = -5 up to y = 2; the goal behind it at (3, 0).
  const auto obs = statics<2>({Box2(V2(1.0, -5.0), V2(1.4, 2.0))});
  WallDistance<double, 2> f;
  const V2 goal(3.0, 0.0);
  f.build(V2::Zero(), 0.5, kRegion, goal, kHalf, View<PlanningObstacle<double, 2>>(obs));
  // The robot's box overlaps the wall from the cells at x = 1 (0.75 < x < 1.65): blocked.
  EXPECT_TRUE(f.blocked(2, 0));
  EXPECT_TRUE(f.blocked(3, 0));
  EXPECT_FALSE(f.blocked(1, 0));
  EXPECT_FALSE(f.blocked(2, 5));  // (1, 2.5): above the wall's end (2 + 0.25 < 2.5)
  // Right behind the wall (0.5, 0) is nearest the goal as the crow flies, but the way round the
  // wall's end is at least (0.5, 0) -> (1.2, 2.25) -> (3, 0) long.
  const V2 behind(0.5, 0.0), round_end(0.5, 2.5);
  const double lower = (V2(1.2, 2.25) - behind).norm() + (goal - V2(1.2, 2.25)).norm();
  EXPECT_GE(f(behind), lower - 1e-9);
  EXPECT_LT(f(behind), lower * 1.25);  // lattice steps cannot cut the corner
  EXPECT_LT(f(round_end), f(behind));
  EXPECT_LT((goal - behind).norm(), (goal - round_end).norm());  // the straight line says otherwise
  // A blocked cell next to free ones gets a distance (a robot hugging the wall is measured).
  EXPECT_LT(f(V2(1.0, 0.0)), kUnreached);

  // Close the way round: the region's left part is walled off from the goal.
  const auto closed = statics<2>({Box2(V2(1.0, -5.0), V2(1.4, 5.0))});
  f.build(V2::Zero(), 0.5, kRegion, goal, kHalf, View<PlanningObstacle<double, 2>>(closed));
  EXPECT_NEAR(f(behind), (goal - behind).norm() + kUnreached, 1e-9);
  EXPECT_LT(f(V2(2.5, 0.0)), kUnreached);
}

TEST(WallDistance, ThreeDimensionsAddTheVerticalLegAtRightAngles) {
  // A full-height wall (extruded) in 3-D: the horizontal field of the 2-D case, at every height.
  const auto obs = statics<3>({Box3(V3(1.0, -5.0, 0.0), V3(1.4, 2.0, 6.0))});
  WallDistance<double, 3> f3;
  const V3 goal(3.0, 0.0, 2.0);
  f3.build(V3(0, 0, 1), 0.5, Box3(V3(-5, -5, 0.5), V3(5, 5, 3)), goal, V3(0.25, 0.25, 0.15),
           View<PlanningObstacle<double, 3>>(obs));
  const auto obs2 = statics<2>({Box2(V2(1.0, -5.0), V2(1.4, 2.0))});
  WallDistance<double, 2> f2;
  f2.build(V2::Zero(), 0.5, kRegion, V2(3.0, 0.0), kHalf, View<PlanningObstacle<double, 2>>(obs2));
  for (const double z : {1.0, 2.0, 3.0}) {
    const double h = f2(V2(0.5, 0.0));
    EXPECT_NEAR(f3(V3(0.5, 0.0, z)), std::sqrt(h * h + (2.0 - z) * (2.0 - z)), 1e-9) << z;
  }
}

// The search's partial path in a dead end: a wall between the robot and the goal that ends above
// the robot, and a budget too small to get round. Ranked straight, the partial path ends against
// the wall (nearest the goal as the crow flies, no way on); ranked round the wall, it heads up
// towards the wall's end.
TEST(WallDistance, PartialPathsHeadForTheWayRoundTheWall) {
  const auto obs = statics<2>({Box2(V2(1.0, -5.0), V2(1.4, 3.0))});
  StaticObstacleEvaluator<double, 2> ev;
  ev.reset(obs, kHalf);
  SearchRequest<double, 2> rq;
  rq.start = V2(0, 0);
  rq.goal = V2(3, 0);
  rq.bounds = Box2(V2(-4.75, -4.75), V2(4.75, 4.75));
  rq.partial = true;
  rq.max_expansions = 12;
  SpatioTemporalSearch<double, 2> s;
  SearchResult<double, 2> straight, round;
  ASSERT_EQ(s.search(rq, ev, straight), Status::IterationLimit);
  ASSERT_TRUE(straight.partial);
  WallDistance<double, 2> f;
  f.build(rq.start, rq.step, rq.bounds, rq.goal, kHalf, View<PlanningObstacle<double, 2>>(obs));
  rq.partial_distance = &f;
  ASSERT_EQ(s.search(rq, ev, round), Status::IterationLimit);
  ASSERT_TRUE(round.partial);
  const V2 end_straight = straight.waypoints.back().position, end_round = round.waypoints.back().position;
  EXPECT_GT(end_straight.x(), 0.2);          // pressed against the wall
  EXPECT_LT(end_straight.y(), 1.0);
  EXPECT_GT(end_round.y(), end_straight.y() + 0.4);  // on the way to the wall's end
  EXPECT_NEAR(round.partial_distance_to_goal, f(end_round), 1e-9);
  EXPECT_LT(round.partial_distance_to_goal, f(rq.start) - 0.4);  // real progress round the wall
}

}  // namespace
}  // namespace mrnav::mh
