// MH discrete search: the cost algebra's order and probability combination; A* against a
// breadth-first oracle on the same lattice (a collision-free path is found whenever one exists
// within the budget, and a returned free path really is free); probabilities of uncertain
// obstacles (counted once); forced failures (budget, enclosed goal).
#include <algorithm>
#include <cmath>
#include <deque>
#include <vector>

#include <gtest/gtest.h>

#include "mrnav/core/rng.hpp"
#include "mrnav/mh/cost.hpp"
#include "mrnav/mh/search.hpp"

namespace mrnav::mh {
namespace {

using V2 = Eigen::Vector2d;
using Box2 = AlignedBox<double, 2>;
using V3 = Eigen::Vector3d;
using Box3 = AlignedBox<double, 3>;

TEST(SearchCost, LexicographicOrderAndCombination) {
  SearchCost<double> a, b;
  a.static_probability = 0.1;
  b.distance_nm = 1'000'000'000'000;
  EXPECT_LT(b, a);  // any probability outweighs any distance
  b.dynamic_probability = 0.01;
  EXPECT_LT(a, b);  // dynamic probability first
  SearchCost<double> c, d;
  c.dsht_violations = 1;
  d.static_probability = 1e-9;
  EXPECT_LT(c, d);  // violations behind the static probability
  c = d = SearchCost<double>{};
  c.distance_nm = d.distance_nm = 5;
  c.duration_ns = 3;
  d.rotations = 7;
  EXPECT_LT(d, c);  // duration before rotations
  EXPECT_DOUBLE_EQ(combine_probability(0.5, 0.5), 0.75);
  EXPECT_DOUBLE_EQ(combine_probability(0.0, 0.3), 0.3);
  EXPECT_DOUBLE_EQ(combine_probability(1.0, 0.3), 1.0);
  Rng rng(1);
  for (int i = 0; i < 1000; ++i) {
    const double p = rng.uniform01(), q = rng.uniform01(), r = rng.uniform01();
    EXPECT_NEAR(combine_probability(combine_probability(p, q), r), combine_probability(p, combine_probability(q, r)), 1e-15);
    EXPECT_GE(combine_probability(p, q), std::max(p, q) - 1e-15);
  }
}

template <unsigned DIM>
std::vector<PlanningObstacle<double, DIM>> make_obstacles(const std::vector<AlignedBox<double, DIM>>& boxes, double p = 1.0) {
  std::vector<PlanningObstacle<double, DIM>> o;
  for (std::size_t i = 0; i < boxes.size(); ++i) {
    PlanningObstacle<double, DIM> ob;
    ob.box = boxes[i];
    ob.probability = p;
    ob.source_index = static_cast<std::uint32_t>(i);
    o.push_back(ob);
  }
  return o;
}

// Breadth-first search over the lattice cells (moves as the A*'s): is there a collision-free path
// (lattice moves, then a straight reach-goal move) from the start to the goal?
bool oracle_free_path(const SearchRequest<double, 2>& rq, const StaticObstacleEvaluator<double, 2>& ev) {
  const int R = 60;
  auto id = [&](int x, int y) { return (x + R) * (2 * R + 1) + (y + R); };
  std::vector<char> seen((2 * R + 1) * (2 * R + 1), 0);
  std::deque<std::pair<int, int>> q{{0, 0}};
  seen[static_cast<std::size_t>(id(0, 0))] = 1;
  std::vector<std::uint32_t> hits;
  while (!q.empty()) {
    const auto [x, y] = q.front();
    q.pop_front();
    const V2 p = rq.start + rq.step * V2(x, y);
    ev.hits(p, rq.goal, hits);
    if (hits.empty()) return true;
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy) {
        if (!dx && !dy) continue;
        const int nx = x + dx, ny = y + dy;
        if (std::abs(nx) > R || std::abs(ny) > R || seen[static_cast<std::size_t>(id(nx, ny))]) continue;
        const V2 np = rq.start + rq.step * V2(nx, ny);
        if (!rq.bounds.contains(np)) continue;
        ev.hits(p, np, hits);
        if (!hits.empty()) continue;
        seen[static_cast<std::size_t>(id(nx, ny))] = 1;
        q.push_back({nx, ny});
      }
  }
  return false;
}

TEST(SpatioTemporalSearch, OpenSpaceIsOneStraightMove) {
  SpatioTemporalSearch<double, 3> s;
  StaticObstacleEvaluator<double, 3> ev;
  std::vector<PlanningObstacle<double, 3>> none;
  ev.reset(none, V3(0.25, 0.25, 0.15));
  SearchRequest<double, 3> rq;
  rq.start = V3(0, 0, 1);
  rq.goal = V3(2.3, 1.1, 1.4);
  rq.bounds = Box3(V3(-5, -5, 0), V3(5, 5, 3));
  rq.speed = 1.0;
  SearchResult<double, 3> r;
  ASSERT_EQ(s.search(rq, ev, r), Status::Ok);
  ASSERT_EQ(r.waypoints.size(), 2u);
  EXPECT_EQ(r.waypoints.back().action, SearchAction::ReachGoal);
  EXPECT_EQ(r.cost.rotations, 0);
  EXPECT_NEAR(r.cost.distance_m(), (rq.goal - rq.start).norm(), 1e-9);
  EXPECT_NEAR(r.waypoints.back().time, (rq.goal - rq.start).norm(), 1e-12);
  EXPECT_EQ(r.expansions, 1u);
  EXPECT_EQ(s.num_directions(), 26u);
  rq.planar = true;
  ASSERT_EQ(s.search(rq, ev, r), Status::Ok);
  EXPECT_EQ(s.num_directions(), 8u);
}

TEST(SpatioTemporalSearch, GoesAroundAWall) {
  SpatioTemporalSearch<double, 2> s;
  StaticObstacleEvaluator<double, 2> ev;
  const auto obs = make_obstacles<2>({Box2(V2(1.0, -1.5), V2(1.4, 1.5))});
  ev.reset(obs, V2(0.25, 0.25));
  SearchRequest<double, 2> rq;
  rq.start = V2(0, 0);
  rq.goal = V2(3, 0);
  rq.bounds = Box2(V2(-5, -5), V2(5, 5));
  SearchResult<double, 2> r;
  ASSERT_EQ(s.search(rq, ev, r), Status::Ok);
  EXPECT_EQ(r.cost.static_probability, 0.0);
  std::vector<PathSegment<double, 2>> segs;
  std::vector<std::uint32_t> a, b;
  merge_segments<double, 2>(r.waypoints, ev, segs, a, b);
  ASSERT_GE(segs.size(), 2u);
  double total = 0;
  for (const auto& sg : segs) {
    EXPECT_TRUE(sg.hits.empty());
    total += sg.duration;
  }
  EXPECT_NEAR(total, r.waypoints.back().time, 1e-9);
  EXPECT_LT((segs.back().to - rq.goal).norm(), 1e-12);
  EXPECT_LT((segs.front().from - rq.start).norm(), 1e-12);
}

TEST(SpatioTemporalSearch, UncertainObstaclesCountOnce) {
  // A wall of probability 0.5 that cannot be avoided within the bounds: crossed once.
  SpatioTemporalSearch<double, 2> s;
  StaticObstacleEvaluator<double, 2> ev;
  const auto obs = make_obstacles<2>({Box2(V2(1.0, -10), V2(1.4, 10))}, 0.5);
  ev.reset(obs, V2(0.25, 0.25));
  SearchRequest<double, 2> rq;
  rq.start = V2(0, 0);
  rq.goal = V2(3, 0);
  rq.bounds = Box2(V2(-3, -3), V2(4, 3));
  rq.max_expansions = 20000;
  SearchResult<double, 2> r;
  ASSERT_EQ(s.search(rq, ev, r), Status::Ok);
  EXPECT_DOUBLE_EQ(r.cost.static_probability, 0.5);
  // Two walls: 1 - 0.5 · 0.5.
  const auto obs2 = make_obstacles<2>({Box2(V2(1.0, -10), V2(1.4, 10)), Box2(V2(2.0, -10), V2(2.2, 10))}, 0.5);
  ev.reset(obs2, V2(0.25, 0.25));
  ASSERT_EQ(s.search(rq, ev, r), Status::Ok);
  EXPECT_DOUBLE_EQ(r.cost.static_probability, 0.75);
  // A certain wall with a gap vs. an uncertain one without: the gap wins even if longer.
  std::vector<PlanningObstacle<double, 2>> mixed = make_obstacles<2>({Box2(V2(1.0, -10), V2(1.4, 2.0)),
                                                                     Box2(V2(1.0, 2.0), V2(1.4, 10))});
  mixed[1].probability = 0.0;  // the gap region y > 2 is free
  ev.reset(mixed, V2(0.25, 0.25));
  ASSERT_EQ(s.search(rq, ev, r), Status::Ok);
  EXPECT_EQ(r.cost.static_probability, 0.0);
}

TEST(SpatioTemporalSearch, ForcedFailures) {
  SpatioTemporalSearch<double, 2> s;
  StaticObstacleEvaluator<double, 2> ev;
  const auto wall = make_obstacles<2>({Box2(V2(1.0, -1.5), V2(1.4, 1.5))});
  ev.reset(wall, V2(0.25, 0.25));
  SearchRequest<double, 2> rq;
  rq.start = V2(0, 0);
  rq.goal = V2(3, 0);
  rq.bounds = Box2(V2(-5, -5), V2(5, 5));
  rq.max_expansions = 1;
  SearchResult<double, 2> r;
  EXPECT_EQ(s.search(rq, ev, r), Status::IterationLimit);
  EXPECT_TRUE(r.waypoints.empty());
  // Goal enclosed by a ring of certain boxes: the only paths cross them (probability 1).
  const auto ring = make_obstacles<2>({Box2(V2(2, -1), V2(4, -0.8)), Box2(V2(2, 0.8), V2(4, 1)),
                                       Box2(V2(2, -1), V2(2.2, 1)), Box2(V2(3.8, -1), V2(4, 1))});
  ev.reset(ring, V2(0.25, 0.25));
  rq.max_expansions = 100000;
  const Status st = s.search(rq, ev, r);
  EXPECT_TRUE(st != Status::Ok || r.cost.static_probability == 1.0);
  rq.max_expansions = 0;
  EXPECT_EQ(s.search(rq, ev, r), Status::InvalidInput);
}

// ≥ 10³ seeded random 2-D worlds: whenever the oracle finds a free path (and the budget covers
// the whole lattice), the search returns a path of probability 0 whose every segment is free.
TEST(SpatioTemporalSearch, FindsAFreePathWheneverOneExists) {
  Rng rng(2024);
  SpatioTemporalSearch<double, 2> s;
  StaticObstacleEvaluator<double, 2> ev;
  SearchResult<double, 2> r;
  std::vector<PathSegment<double, 2>> segs;
  std::vector<std::uint32_t> a, b;
  int with_path = 0, without = 0;
  for (int world = 0; world < 1200; ++world) {
    std::vector<Box2> boxes;
    const int nb = static_cast<int>(rng.uniform_int(0, 14));
    for (int i = 0; i < nb; ++i) {
      const V2 c(rng.uniform(-4, 4), rng.uniform(-4, 4)), size(rng.uniform(0.2, 2.5), rng.uniform(0.2, 2.5));
      boxes.push_back(Box2::from_center_size(c, size));
    }
    const auto obs = make_obstacles<2>(boxes);
    const V2 h(0.25, 0.25);
    ev.reset(obs, h);
    SearchRequest<double, 2> rq;
    rq.bounds = Box2(V2(-4.5, -4.5), V2(4.5, 4.5));
    auto free_point = [&](V2& p) {
      for (int t = 0; t < 100; ++t) {
        p = V2(rng.uniform(-4.4, 4.4), rng.uniform(-4.4, 4.4));
        std::vector<std::uint32_t> hh;
        ev.hits(p, p, hh);
        if (hh.empty()) return true;
      }
      return false;
    };
    if (!free_point(rq.start) || !free_point(rq.goal)) continue;
    rq.step = rng.uniform(0.3, 0.6);
    rq.speed = 1.0;
    rq.max_expansions = 40000;  // more than the lattice's states: exhaustive
    const bool exists = oracle_free_path(rq, ev);
    const Status st = s.search(rq, ev, r);
    if (exists) {
      ++with_path;
      ASSERT_EQ(st, Status::Ok) << "world " << world;
      ASSERT_EQ(r.cost.static_probability, 0.0) << "world " << world;
    } else {
      ++without;
      EXPECT_TRUE(st != Status::Ok || r.cost.static_probability == 1.0) << "world " << world;
    }
    if (st == Status::Ok && r.cost.static_probability == 0.0) {
      merge_segments<double, 2>(r.waypoints, ev, segs, a, b);
      for (const auto& sg : segs) {
        ASSERT_TRUE(sg.hits.empty());
        for (const auto& o : obs) ASSERT_FALSE(boxes_touch(ev.swept(sg.from, sg.to), o.box));
        ASSERT_TRUE(rq.bounds.contains(sg.to) || (sg.to - rq.goal).norm() < 1e-12);
      }
    }
  }
  EXPECT_GT(with_path, 800);
  EXPECT_GT(without, 10);
}

// The same in 3-D with all 26 directions (fewer worlds: the lattice is larger), against a
// breadth-first oracle over cells.
TEST(SpatioTemporalSearch, FindsAFreePathWheneverOneExists3D) {
  Rng rng(77);
  SpatioTemporalSearch<double, 3> s;
  StaticObstacleEvaluator<double, 3> ev;
  SearchResult<double, 3> r;
  int with_path = 0, checked = 0;
  for (int world = 0; world < 200; ++world) {
    std::vector<Box3> boxes;
    const int nb = static_cast<int>(rng.uniform_int(0, 12));
    for (int i = 0; i < nb; ++i)
      boxes.push_back(Box3::from_center_size(V3(rng.uniform(-2.5, 2.5), rng.uniform(-2.5, 2.5), rng.uniform(0, 2)),
                                             V3(rng.uniform(0.3, 2.5), rng.uniform(0.3, 2.5), rng.uniform(0.3, 3))));
    const auto obs = make_obstacles<3>(boxes);
    ev.reset(obs, V3(0.25, 0.25, 0.15));
    SearchRequest<double, 3> rq;
    rq.bounds = Box3(V3(-3, -3, 0.2), V3(3, 3, 1.8));
    rq.step = 0.5;
    rq.max_expansions = 60000;
    std::vector<std::uint32_t> hh;
    auto free_point = [&](V3& p) {
      for (int t = 0; t < 100; ++t) {
        p = V3(rng.uniform(-2.9, 2.9), rng.uniform(-2.9, 2.9), rng.uniform(0.3, 1.7));
        ev.hits(p, p, hh);
        if (hh.empty()) return true;
      }
      return false;
    };
    if (!free_point(rq.start) || !free_point(rq.goal)) continue;
    // Oracle: BFS over cells.
    const int R = 14;  // the lattice spans at most 6 m / 0.5 m = 12 cells from the start
    auto id = [&](const Eigen::Vector3i& c) { return ((c.x() + R) * (2 * R + 1) + (c.y() + R)) * (2 * R + 1) + (c.z() + R); };
    std::vector<char> seen(static_cast<std::size_t>((2 * R + 1) * (2 * R + 1) * (2 * R + 1)), 0);
    std::deque<Eigen::Vector3i> q{Eigen::Vector3i::Zero()};
    seen[static_cast<std::size_t>(id(Eigen::Vector3i::Zero()))] = 1;
    bool exists = false;
    while (!q.empty() && !exists) {
      const Eigen::Vector3i c = q.front();
      q.pop_front();
      const V3 p = rq.start + rq.step * c.cast<double>();
      ev.hits(p, rq.goal, hh);
      if (hh.empty()) exists = true;
      for (int dx = -1; dx <= 1; ++dx)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dz = -1; dz <= 1; ++dz) {
            const Eigen::Vector3i n = c + Eigen::Vector3i(dx, dy, dz);
            if (n == c || n.cwiseAbs().maxCoeff() > R || seen[static_cast<std::size_t>(id(n))]) continue;
            const V3 np = rq.start + rq.step * n.cast<double>();
            if (!rq.bounds.contains(np)) continue;
            ev.hits(p, np, hh);
            if (!hh.empty()) continue;
            seen[static_cast<std::size_t>(id(n))] = 1;
            q.push_back(n);
          }
    }
    const Status st = s.search(rq, ev, r);
    ++checked;
    if (exists) {
      ++with_path;
      ASSERT_EQ(st, Status::Ok) << "world " << world;
      ASSERT_EQ(r.cost.static_probability, 0.0) << "world " << world;
    } else {
      EXPECT_TRUE(st != Status::Ok || r.cost.static_probability == 1.0) << "world " << world;
    }
  }
  EXPECT_GT(with_path, 100);
  EXPECT_GT(checked, 150);
}

TEST(SpatioTemporalSearch, DeterministicAndReusable) {
  Rng rng(5);
  SpatioTemporalSearch<double, 3> s1, s2;
  StaticObstacleEvaluator<double, 3> ev;
  std::vector<Box3> boxes;
  for (int i = 0; i < 10; ++i)
    boxes.push_back(Box3::from_center_size(V3(rng.uniform(-3, 3), rng.uniform(-3, 3), 1.5), V3(0.8, 0.8, 3)));
  const auto obs = make_obstacles<3>(boxes);
  ev.reset(obs, V3(0.25, 0.25, 0.15));
  SearchRequest<double, 3> rq;
  rq.start = V3(-4, -4, 1);
  rq.goal = V3(4, 4, 1);
  rq.bounds = Box3(V3(-5, -5, 0.2), V3(5, 5, 2.8));
  rq.planar = true;
  rq.max_expansions = 5000;
  SearchResult<double, 3> r1, r2;
  s1.search(rq, ev, r1);
  for (int k = 0; k < 3; ++k) s2.search(rq, ev, r2);
  ASSERT_EQ(r1.status, r2.status);
  ASSERT_EQ(r1.waypoints.size(), r2.waypoints.size());
  for (std::size_t i = 0; i < r1.waypoints.size(); ++i) EXPECT_EQ(r1.waypoints[i].position, r2.waypoints[i].position);
  EXPECT_EQ(r1.cost, r2.cost);
}

}  // namespace
}  // namespace mrnav::mh
