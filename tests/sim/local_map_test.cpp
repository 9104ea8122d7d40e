// Tests of a robot's local static map (mrnav/sim/local_map.hpp): it only grows, it holds exactly
// the boxes that were in range at some sensing instant, its queries see only those boxes, and
// covers() is the condition under which a query equals the truth's.
#include "mrnav/sim/local_map.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

#include "mrnav/core/rng.hpp"
#include "mrnav/sim/world.hpp"

namespace mrnav::sim {
namespace {

using V3 = Eigen::Vector3d;

map::StaticMap forest_map(std::uint64_t seed) {
  WorldParams wp;
  wp.kind = WorldKind::Forest;
  wp.forest.num_pillars = 80;
  const World w = generate_world(wp, Rng(seed).stream("world"));
  return map::StaticMap::from_boxes(w.static_boxes, 0.2);
}

double distance(const V3& p, const map::Box3& b) { return point_box_distance<double, 3>(p, b).distance; }

TEST(LocalMap, GrowsAndHoldsExactlyTheBoxesSensedInRange) {
  const map::StaticMap truth = forest_map(2);
  const auto& boxes = truth.known_boxes();
  LocalMap local(truth, 5.0);
  EXPECT_EQ(local.size(), 0u);
  Rng rng(4);
  std::vector<V3> sensed_at;
  V3 p(0, 0, 2);
  std::vector<std::uint32_t> before;
  for (int step = 0; step < 60; ++step) {
    p += V3(rng.uniform(-1.5, 1.5), rng.uniform(-1.5, 1.5), 0.0);
    p = p.cwiseMax(V3(-14, -14, 0.5)).cwiseMin(V3(14, 14, 5.5));
    before = local.ids();
    local.sense(p);
    sensed_at.push_back(p);
    // Monotone: the earlier boxes stay, in the same order.
    ASSERT_GE(local.size(), before.size());
    EXPECT_TRUE(std::equal(before.begin(), before.end(), local.ids().begin()));
    for (std::uint32_t id = 0; id < boxes.size(); ++id) {
      const bool in_range_once = std::any_of(sensed_at.begin(), sensed_at.end(),
                                             [&](const V3& q) { return distance(q, boxes[id]) <= 5.0; });
      EXPECT_EQ(local.knows(id), in_range_once) << "box " << id << " step " << step;
    }
  }
  EXPECT_EQ(local.sensings(), 60u);
  EXPECT_GT(local.size(), 0u);
  EXPECT_LT(local.size(), boxes.size());
}

TEST(LocalMap, QueriesSeeOnlySensedBoxes) {
  const map::StaticMap truth = forest_map(3);
  LocalMap local(truth, 4.0);
  const V3 a(-6, 0, 2), b(2, 1, 2);
  local.sense(a);
  std::vector<map::Box3> got, all;
  const map::Box3 region(b - V3::Constant(5.0), b + V3::Constant(5.0));
  local.boxes_in(region, got);
  truth.boxes_in(region, all);
  std::vector<map::Box3> expected;
  for (const auto& box : all)
    if (distance(a, box) <= 4.0) expected.push_back(box);
  EXPECT_EQ(got, expected);
  EXPECT_LT(got.size(), all.size());
  local.nearest_boxes(b, 20.0, 6, got);
  for (const auto& box : got) EXPECT_LE(distance(a, box), 4.0);
  std::vector<map::Box3> nearest_known;
  for (const auto& box : truth.known_boxes())
    if (distance(a, box) <= 4.0) nearest_known.push_back(box);
  std::stable_sort(nearest_known.begin(), nearest_known.end(),
                   [&](const map::Box3& x, const map::Box3& y) { return distance(b, x) < distance(b, y); });
  nearest_known.resize(std::min<std::size_t>(6, nearest_known.size()));
  EXPECT_EQ(got, nearest_known);
}

TEST(LocalMap, CoveredQueriesEqualTheTruths) {
  const map::StaticMap truth = forest_map(5);
  LocalMap local(truth, 5.0);
  EXPECT_FALSE(local.covers(V3(0, 0, 2), 0.0));  // nothing sensed yet
  const V3 p(1, -2, 2);
  local.sense(p);
  EXPECT_TRUE(local.covers(p, 5.0));
  EXPECT_FALSE(local.covers(p, 5.01));
  EXPECT_TRUE(local.covers(p + V3(1.0, 0, 0), 4.0));
  EXPECT_FALSE(local.covers(p + V3(1.0, 0, 0), 4.01));
  Rng rng(8);
  for (int i = 0; i < 200; ++i) {
    const V3 q = p + V3(rng.uniform(-3, 3), rng.uniform(-3, 3), rng.uniform(-1, 1));
    const double r = rng.uniform(0.0, 5.0);
    if (!local.covers(q, r)) continue;
    std::vector<map::Box3> mine, theirs;
    local.nearest_boxes(q, r, 8, mine);
    truth.nearest_boxes(q, r, 8, theirs);
    EXPECT_EQ(mine, theirs) << q.transpose() << " r " << r;
  }
}

TEST(LocalMap, SensingAllocatesNothingAfterWarmUp) {
  const map::StaticMap truth = forest_map(6);
  LocalMap local(truth, 5.0);
  const auto* ids = local.ids().data();
  for (int i = 0; i < 50; ++i) local.sense(V3(-14 + 0.56 * i, 0.3 * i - 7, 2));
  EXPECT_EQ(local.ids().data(), ids);  // reserved for every true box at construction
}

}  // namespace
}  // namespace mrnav::sim
