// Goal sampler: goals are always free with clearance, inside the region, apart from other goals,
// seeded; bounded attempts give a status.
#include "mrnav/lh/goal_sampler.hpp"

#include <gtest/gtest.h>

#include "mrnav/map/test_worlds.hpp"
#include "lh/scene.hpp"

namespace mrnav::lh {
namespace {

using V = Eigen::Vector3d;
using map::Box3;
using map::StaticMap;

const Box3 kRegion(V(-15, -15, 0), V(15, 15, 6));
using test::kRobot;

TEST(GoalSampler, GoalsAreFreeWithClearanceAndApart) {
  Rng world(1);
  for (const auto& boxes : {map::make_maze_world(world), map::make_forest_world(world)}) {
    const StaticMap m = StaticMap::from_boxes(boxes, 0.2);
    GoalSamplerParams p;
    p.clearance_m = 0.4;
    p.min_separation_m = 2.0;
    p.min_travel_m = 5.0;
    GoalSampler sampler(m, kRegion, p);
    Rng rng(2);
    std::vector<V> goals;
    const V from(0, 0, 3);
    for (int i = 0; i < 60; ++i) {
      V g;
      ASSERT_EQ(sampler.sample(rng, kRobot, goals, &from, g), Status::Ok);
      const Box3 grown = kRobot.translated(g).inflated(p.clearance_m);
      EXPECT_TRUE(kRegion.contains(grown));
      for (const Box3& o : m.known_boxes()) ASSERT_FALSE(o.overlaps_interior(grown));
      EXPECT_FALSE(m.occupied(g));
      for (const V& other : goals) EXPECT_GE((other - g).norm(), 2.0);
      EXPECT_GE((g - from).norm(), 5.0);
      goals.push_back(g);
    }
  }
}

TEST(GoalSampler, SeededAndUniform) {
  const StaticMap empty(0.2);
  GoalSampler sampler(empty, kRegion, GoalSamplerParams{});
  Rng a(7), b(7), c(8);
  const std::vector<V> none;
  V ga, gb, gc;
  V mean = V::Zero();
  const int n = 4000;
  for (int i = 0; i < n; ++i) {
    ASSERT_EQ(sampler.sample(a, kRobot, none, nullptr, ga), Status::Ok);
    ASSERT_EQ(sampler.sample(b, kRobot, none, nullptr, gb), Status::Ok);
    ASSERT_EQ(sampler.sample(c, kRobot, none, nullptr, gc), Status::Ok);
    EXPECT_EQ(ga, gb);
    mean += ga / n;
  }
  EXPECT_NE(ga, gc);
  EXPECT_NEAR(mean.x(), 0.0, 0.5);
  EXPECT_NEAR(mean.y(), 0.0, 0.5);
  EXPECT_NEAR(mean.z(), 3.0, 0.1);
}

TEST(GoalSampler, GivesUpWithAStatus) {
  // Everything occupied: bounded attempts, then IterationLimit.
  const Box3 region(V::Zero(), V(3, 3, 2));
  const StaticMap full = StaticMap::from_boxes({region}, 0.2);
  GoalSamplerParams p;
  p.max_attempts = 100;
  GoalSampler sampler(full, region, p);
  Rng rng(3);
  V g(1, 2, 3);
  EXPECT_EQ(sampler.sample(rng, kRobot, {}, nullptr, g), Status::IterationLimit);
  EXPECT_EQ(g, V(1, 2, 3));
  // A robot bigger than the region.
  const StaticMap empty(0.2);
  GoalSampler tiny(empty, Box3(V::Zero(), V::Constant(0.5)), p);
  EXPECT_EQ(tiny.sample(rng, kRobot, {}, nullptr, g), Status::InvalidInput);
}

}  // namespace
}  // namespace mrnav::lh
