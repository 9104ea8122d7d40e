// StaticMap queries against brute force over the boxes, and the octree against the boxes.
#include "mrnav/map/static_map.hpp"

#include <gtest/gtest.h>
#include <octomap/OcTree.h>

#include <algorithm>
#include <cmath>
#include <iterator>
#include <set>
#include <tuple>

#include "mrnav/core/rng.hpp"
#include "mrnav/map/test_worlds.hpp"

namespace mrnav::map {
namespace {

using V = Eigen::Vector3d;

Box3 random_box(Rng& rng, double extent, double max_size) {
  const V c(rng.uniform(-extent, extent), rng.uniform(-extent, extent), rng.uniform(0.0, 4.0));
  const V s(rng.uniform(0.05, max_size), rng.uniform(0.05, max_size), rng.uniform(0.05, max_size));
  return Box3::from_center_size(c, s);
}

std::vector<Box3> random_boxes(Rng& rng, int n, double extent = 8.0, double max_size = 2.0) {
  std::vector<Box3> b;
  for (int i = 0; i < n; ++i) b.push_back(random_box(rng, extent, max_size));
  return b;
}

V random_point(Rng& rng, double extent = 10.0) {
  return V(rng.uniform(-extent, extent), rng.uniform(-extent, extent), rng.uniform(-1.0, 5.0));
}

// Oracle: the times t in [0, 1] at which the moving box overlaps o's interior form an interval;
// computed per axis from |a + t d - c| < h + e.
bool oracle_segment_hits(const V& a, const V& b, const V& half, const Box3& o) {
  const V d = b - a;
  double lo = 0.0, hi = 1.0;
  bool lo_open = false, hi_open = false;
  for (int k = 0; k < 3; ++k) {
    const double c = o.center()[k], r = o.half_extents()[k] + half[k];
    if (d[k] == 0.0) {
      if (!(std::abs(a[k] - c) < r)) return false;
      continue;
    }
    double t0 = (c - r - a[k]) / d[k], t1 = (c + r - a[k]) / d[k];
    if (t0 > t1) std::swap(t0, t1);
    if (t0 >= lo) { lo = t0; lo_open = true; }
    if (t1 <= hi) { hi = t1; hi_open = true; }
  }
  return lo < hi || (lo == hi && !lo_open && !hi_open);
}

TEST(StaticMap, EmptyMapIsValidAndFree) {
  StaticMap m(0.2);
  EXPECT_TRUE(m.empty());
  EXPECT_DOUBLE_EQ(m.resolution(), 0.2);
  Rng rng(1);
  std::vector<Box3> out;
  for (int i = 0; i < 100; ++i) {
    const V p = random_point(rng);
    EXPECT_FALSE(m.occupied(p));
    EXPECT_TRUE(m.box_free(Box3(p, p).inflated(1.0)));
    EXPECT_TRUE(m.segment_free(p, random_point(rng), V::Constant(0.3)));
    m.boxes_in(Box3(p, p).inflated(5.0), out);
    EXPECT_TRUE(out.empty());
    m.nearest_boxes(p, 10.0, 4, out);
    EXPECT_TRUE(out.empty());
    EXPECT_TRUE(std::isinf(m.distance(p, 10.0)));
  }
  EXPECT_EQ(m.octree().size(), 0u);
}

TEST(StaticMap, SnapsOutwardsToVoxels) {
  StaticMap m(0.2);
  Rng rng(2);
  for (int i = 0; i < 1000; ++i) {
    const Box3 b = random_box(rng, 5.0, 2.0);
    const Box3 s = m.snapped(b);
    EXPECT_TRUE(s.inflated(1e-9).contains(b));
    EXPECT_TRUE(b.inflated(0.2 + 1e-9).contains(s));
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(s.min[k] / 0.2, std::round(s.min[k] / 0.2), 1e-9);
      EXPECT_NEAR(s.max[k] / 0.2, std::round(s.max[k] / 0.2), 1e-9);
    }
  }
  // Aligned boxes stay as they are, thin ones get their voxel.
  const Box3 aligned(V(0.0, 0.2, 0.4), V(1.0, 1.4, 2.0));
  EXPECT_TRUE(m.snapped(aligned).min.isApprox(aligned.min) && m.snapped(aligned).max.isApprox(aligned.max));
  const Box3 thin(V(0.3, 0.3, 0.3), V(0.3, 0.3, 0.3));
  EXPECT_TRUE(m.snapped(thin).size().isApprox(V::Constant(0.2)));
  EXPECT_THROW(m.insert_box(Box3(V(1, 0, 0), V(0, 1, 1))), std::invalid_argument);
  EXPECT_THROW(m.insert_box(Box3(V(0, 0, 0), V(std::nan(""), 1, 1))), std::invalid_argument);
  EXPECT_THROW(StaticMap(0.0), std::invalid_argument);
}

TEST(StaticMap, OctreeVoxelsAreTheSnappedBoxes) {
  Rng rng(3);
  const auto boxes = random_boxes(rng, 25, 4.0, 1.5);
  const StaticMap m = StaticMap::from_boxes(boxes, 0.2);
  // Voxel keys covered by the snapped boxes.
  std::set<std::tuple<int, int, int>> want;
  for (const Box3& s : m.known_boxes()) {
    const Eigen::Vector3i lo = (s.min / 0.2).array().round().cast<int>();
    const Eigen::Vector3i hi = (s.max / 0.2).array().round().cast<int>();
    for (int z = lo.z(); z < hi.z(); ++z)
      for (int y = lo.y(); y < hi.y(); ++y)
        for (int x = lo.x(); x < hi.x(); ++x) want.insert({x, y, z});
  }
  std::size_t got_voxels = 0;
  const octomap::OcTree& tree = m.octree();
  for (auto it = tree.begin_leafs(); it != tree.end_leafs(); ++it) {
    ASSERT_TRUE(tree.isNodeOccupied(*it));
    const double size = it.getSize();
    const int n = static_cast<int>(std::lround(size / 0.2));
    got_voxels += static_cast<std::size_t>(n) * n * n;
    // Every voxel of the leaf is wanted.
    const V lo = V(it.getX(), it.getY(), it.getZ()).array() - size / 2;
    for (int dz = 0; dz < n; ++dz)
      for (int dy = 0; dy < n; ++dy)
        for (int dx = 0; dx < n; ++dx) {
          const Eigen::Vector3i key = ((lo / 0.2).array().round()).cast<int>() + Eigen::Vector3i(dx, dy, dz).array();
          EXPECT_TRUE(want.count({key.x(), key.y(), key.z()}));
        }
  }
  EXPECT_EQ(got_voxels, want.size());
  // Inner nodes are up to date: the root is occupied.
  ASSERT_NE(tree.getRoot(), nullptr);
  EXPECT_TRUE(tree.isNodeOccupied(tree.getRoot()));
}

class StaticMapQueries : public ::testing::Test {
 protected:
  void SetUp() override {
    Rng rng(4);
    raw = random_boxes(rng, 60);
    map = StaticMap::from_boxes(raw, 0.2);
    snapped = map.known_boxes();
  }
  std::vector<Box3> raw, snapped;
  StaticMap map{0.2};
};

TEST_F(StaticMapQueries, KnownBoxesAreTheSnappedInputsInOrder) {
  ASSERT_EQ(snapped.size(), raw.size());
  for (std::size_t i = 0; i < raw.size(); ++i) EXPECT_EQ(snapped[i], map.snapped(raw[i]));
}

TEST_F(StaticMapQueries, OccupiedMatchesBoxes) {
  Rng rng(5);
  for (int i = 0; i < 20000; ++i) {
    const V p = random_point(rng);
    bool want = false;
    for (const Box3& s : snapped)
      want = want || ((p.array() >= s.min.array()).all() && (p.array() < s.max.array()).all());
    ASSERT_EQ(map.occupied(p), want) << p.transpose();
    // And the octree agrees through its own key computation.
    const octomap::OcTreeNode* node = map.octree().search(p.x(), p.y(), p.z());
    EXPECT_EQ(node != nullptr && map.octree().isNodeOccupied(node), want);
  }
}

TEST_F(StaticMapQueries, BoxFreeMatchesBruteForce) {
  Rng rng(6);
  for (int i = 0; i < 5000; ++i) {
    const Box3 q = Box3::from_center_size(random_point(rng), V(rng.uniform(0.01, 3), rng.uniform(0.01, 3), rng.uniform(0.01, 3)));
    bool want = true;
    for (const Box3& s : snapped) want = want && !s.overlaps_interior(q);
    ASSERT_EQ(map.box_free(q), want);
  }
  // Touching a face is free.
  const Box3& s = snapped.front();
  Box3 touching(V(s.max.x(), s.min.y(), s.min.z()), V(s.max.x() + 0.5, s.max.y(), s.max.z()));
  bool others = true;
  for (std::size_t i = 1; i < snapped.size(); ++i) others = others && !snapped[i].overlaps_interior(touching);
  if (others) {
    EXPECT_TRUE(map.box_free(touching));
  }
}

TEST_F(StaticMapQueries, SegmentFreeMatchesBruteForce) {
  Rng rng(7);
  int blocked = 0;
  for (int i = 0; i < 5000; ++i) {
    const V a = random_point(rng);
    const V b = (i % 3 == 0) ? a + V(rng.uniform(-1, 1), rng.uniform(-1, 1), 0.0) : random_point(rng);
    const V half(rng.uniform(0.0, 0.4), rng.uniform(0.0, 0.4), rng.uniform(0.0, 0.3));
    bool want = true;
    for (const Box3& s : snapped) want = want && !oracle_segment_hits(a, b, half, s);
    ASSERT_EQ(map.segment_free(a, b, half), want) << a.transpose() << " -> " << b.transpose();
    blocked += !want;
    if (want) {
      // Dense samples of a free sweep are free.
      for (int k = 0; k <= 50; ++k) {
        const V p = a + (b - a) * (k / 50.0);
        EXPECT_TRUE(map.box_free(Box3(p - half, p + half)));
      }
    }
  }
  EXPECT_GT(blocked, 500);
  EXPECT_LT(blocked, 4900);
}

TEST_F(StaticMapQueries, BoxesInMatchesBruteForceWithoutDuplicates) {
  Rng rng(8);
  std::vector<Box3> out;
  for (int i = 0; i < 3000; ++i) {
    const Box3 q = Box3::from_center_size(random_point(rng), V::Constant(rng.uniform(0.1, 12.0)));
    map.boxes_in(q, out);
    std::vector<std::size_t> want;
    for (std::size_t k = 0; k < snapped.size(); ++k)
      if (snapped[k].intersects(q)) want.push_back(k);
    ASSERT_EQ(out.size(), want.size());
    for (std::size_t k : want) EXPECT_EQ(std::count(out.begin(), out.end(), snapped[k]), 1);
    // Deterministic: the same query gives the same order.
    std::vector<Box3> again;
    map.boxes_in(q, again);
    EXPECT_EQ(out, again);
  }
}

TEST_F(StaticMapQueries, NearestBoxesMatchBruteForce) {
  Rng rng(9);
  std::vector<Box3> out;
  for (int i = 0; i < 3000; ++i) {
    const V p = random_point(rng, 12.0);
    const double radius = i % 10 == 0 ? std::numeric_limits<double>::infinity() : rng.uniform(0.0, 6.0);
    const std::size_t k = static_cast<std::size_t>(rng.uniform_int(1, 8));
    map.nearest_boxes(p, radius, k, out);
    std::vector<std::pair<double, std::size_t>> all;
    for (std::size_t j = 0; j < snapped.size(); ++j) {
      const double d = point_box_distance<double, 3>(p, snapped[j]).distance;
      if (d <= radius) all.emplace_back(d, j);
    }
    std::sort(all.begin(), all.end());
    ASSERT_EQ(out.size(), std::min(k, all.size()));
    for (std::size_t j = 0; j < out.size(); ++j) EXPECT_EQ(out[j], snapped[all[j].second]);
    const double dist = map.distance(p, radius);
    if (all.empty()) {
      EXPECT_TRUE(std::isinf(dist));
    } else {
      EXPECT_DOUBLE_EQ(dist, all.front().first);
    }
  }
}

TEST_F(StaticMapQueries, IncrementalInsertionAndCopiesAnswerTheSame) {
  StaticMap inc(0.2, 0.7);  // a different index cell, grown box by box
  for (const Box3& b : raw) inc.insert_box(b);
  EXPECT_EQ(inc.known_boxes(), snapped);
  EXPECT_EQ(inc.revision(), raw.size());
  const StaticMap copy = inc;
  StaticMap assigned(0.5);
  assigned = inc;
  Rng rng(10);
  std::vector<Box3> a, b;
  for (int i = 0; i < 2000; ++i) {
    const V p = random_point(rng), q = random_point(rng);
    const V half = V::Constant(0.25);
    EXPECT_EQ(inc.occupied(p), map.occupied(p));
    EXPECT_EQ(copy.occupied(p), map.occupied(p));
    EXPECT_EQ(assigned.occupied(p), map.occupied(p));
    EXPECT_EQ(inc.segment_free(p, q, half), map.segment_free(p, q, half));
    EXPECT_EQ(copy.box_free(Box3(p - half, p + half)), map.box_free(Box3(p - half, p + half)));
    inc.nearest_boxes(p, 4.0, 3, a);
    map.nearest_boxes(p, 4.0, 3, b);
    EXPECT_EQ(a, b);
    inc.boxes_in(Box3(p - 2 * half, p + 8 * half), a);
    map.boxes_in(Box3(p - 2 * half, p + 8 * half), b);
    std::sort(a.begin(), a.end(), [](const Box3& x, const Box3& y) { return std::lexicographical_compare(x.min.data(), x.min.data() + 3, y.min.data(), y.min.data() + 3); });
    std::sort(b.begin(), b.end(), [](const Box3& x, const Box3& y) { return std::lexicographical_compare(x.min.data(), x.min.data() + 3, y.min.data(), y.min.data() + 3); });
    EXPECT_EQ(a, b);
  }
}

TEST(StaticMap, FarApartBoxesAndHugeQueries) {
  StaticMap m(0.2);
  m.insert_box(Box3(V(0, 0, 0), V(1, 1, 1)));
  m.insert_box(Box3(V(3000, 3000, 0), V(3001, 3001, 1)));  // grows the index cell
  EXPECT_TRUE(m.occupied(V(3000.5, 3000.5, 0.5)));
  EXPECT_TRUE(m.occupied(V(0.5, 0.5, 0.5)));
  std::vector<Box3> out;
  const double inf = std::numeric_limits<double>::infinity();
  m.boxes_in(Box3(V::Constant(-inf), V::Constant(inf)), out);
  EXPECT_EQ(out.size(), 2u);
  m.nearest_boxes(V(2999, 2999, 0.5), inf, 5, out);
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(out[0], m.known_boxes()[1]);
  EXPECT_FALSE(m.segment_free(V(-5, -5, 0.5), V(3005, 3005, 0.5), V::Zero()));
  EXPECT_FALSE(m.segment_free(V(2990, 2990, 0.5), V(3005, 3005, 0.5), V::Zero()));
  EXPECT_TRUE(m.segment_free(V(-5, 5, 0.5), V(-5, 10, 0.5), V::Zero()));
}

TEST(StaticMap, MazeWorldQueriesMatchBruteForce) {
  Rng rng(11);
  const auto walls = make_maze_world(rng);
  const StaticMap m = StaticMap::from_boxes(walls, 0.2);
  Rng q(12);
  std::vector<Box3> out;
  for (int i = 0; i < 1000; ++i) {
    const V p(q.uniform(-15, 15), q.uniform(-15, 15), q.uniform(0, 6));
    const V r(q.uniform(-15, 15), q.uniform(-15, 15), q.uniform(0, 6));
    const V half(0.25, 0.25, 0.15);
    bool want = true;
    for (const Box3& s : m.known_boxes()) want = want && !oracle_segment_hits(p, r, half, s);
    ASSERT_EQ(m.segment_free(p, r, half), want);
    m.nearest_boxes(p, 3.0, 6, out);
    std::size_t within = 0;
    for (const Box3& s : m.known_boxes()) within += point_box_distance<double, 3>(p, s).distance <= 3.0;
    EXPECT_EQ(out.size(), std::min<std::size_t>(6, within));
  }
}

// Masked queries are the unmasked ones with the boxes outside the mask left out (same order), and
// box_ids_near lists the boxes within the radius.
TEST(StaticMap, MaskedQueriesAndIdsNearAgainstBruteForce) {
  Rng rng(21);
  const std::vector<Box3> boxes = random_boxes(rng, 120, 10.0, 1.5);
  const StaticMap map = StaticMap::from_boxes(boxes, 0.1);
  const std::vector<Box3>& snapped = map.known_boxes();
  StaticMap::BoxMask mask(snapped.size() - 5, 0);  // the last ids are past the mask's end: outside
  for (auto& m : mask) m = rng.uniform01() < 0.5 ? 1 : 0;
  auto in_mask = [&](const Box3& b) {
    const auto id = static_cast<std::size_t>(std::find(snapped.begin(), snapped.end(), b) - snapped.begin());
    return id < mask.size() && mask[id] != 0;
  };
  std::vector<Box3> masked, all, filtered;
  std::vector<std::uint32_t> ids;
  for (int i = 0; i < 500; ++i) {
    const V p = random_point(rng, 12.0);
    const double radius = rng.uniform(0.0, 6.0);
    const Box3 region = Box3(p, p).inflated(radius);
    map.boxes_in(region, mask, masked);
    map.boxes_in(region, all);
    filtered.clear();
    std::copy_if(all.begin(), all.end(), std::back_inserter(filtered), in_mask);
    EXPECT_EQ(masked, filtered);
    const std::size_t k = static_cast<std::size_t>(rng.uniform_int(1, 8));
    map.nearest_boxes(p, radius, k, mask, masked);
    map.nearest_boxes(p, radius, snapped.size(), all);
    filtered.clear();
    std::copy_if(all.begin(), all.end(), std::back_inserter(filtered), in_mask);
    if (filtered.size() > k) filtered.resize(k);
    EXPECT_EQ(masked, filtered);
    map.box_ids_near(p, radius, ids);
    std::set<std::uint32_t> expected;
    for (std::uint32_t j = 0; j < snapped.size(); ++j)
      if (point_box_distance<double, 3>(p, snapped[j]).distance <= radius) expected.insert(j);
    EXPECT_EQ(std::set<std::uint32_t>(ids.begin(), ids.end()), expected);
    EXPECT_EQ(ids.size(), expected.size());
  }
}

}  // namespace
}  // namespace mrnav::map
