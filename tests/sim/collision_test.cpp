// Tests of the ground-truth collision checker (mrnav/sim/collision.hpp): contact episodes,
// oriented vs axis-aligned boxes, FCL octree/box results against a brute-force separating-axis
// oracle over the original boxes on random poses, certificates on/off agreement, clearances
// against analytic box distances.
#include <gtest/gtest.h>
#include <octomap/OcTree.h>

#include <algorithm>
#include <cmath>
#include <memory>

#include "mrnav/core/rng.hpp"
#include "mrnav/map/static_map.hpp"
#include "mrnav/sim/collision.hpp"
#include "mrnav/sim/world.hpp"

namespace mrnav::sim {
namespace {

using V3 = Eigen::Vector3d;
using M3 = Eigen::Matrix3d;

/// An octree holding the voxels whose centres lie inside the boxes (exact for grid-aligned boxes).
std::unique_ptr<octomap::OcTree> octree_from_boxes(const std::vector<Box3>& boxes, double res) {
  auto tree = std::make_unique<octomap::OcTree>(res);
  for (const Box3& b : boxes) {
    const V3 lo = (b.min / res).array() - 0.5, hi = (b.max / res).array() - 0.5;
    for (long i = static_cast<long>(std::ceil(lo.x() - 1e-9)); i <= static_cast<long>(std::floor(hi.x() + 1e-9)); ++i)
      for (long j = static_cast<long>(std::ceil(lo.y() - 1e-9)); j <= static_cast<long>(std::floor(hi.y() + 1e-9)); ++j)
        for (long k = static_cast<long>(std::ceil(lo.z() - 1e-9)); k <= static_cast<long>(std::floor(hi.z() + 1e-9)); ++k) {
          const octomap::OcTreeKey key(tree->coordToKey((i + 0.5) * res), tree->coordToKey((j + 0.5) * res),
                                       tree->coordToKey((k + 0.5) * res));
          tree->setNodeValue(key, tree->getClampingThresMaxLog(), true);
        }
  }
  tree->updateInnerOccupancy();
  return tree;
}

/// Separating-axis oracle for two oriented boxes: the largest separation over the 15 axes
/// (> 0: disjoint, <= 0: overlapping).
double sat_separation(const V3& ca, const M3& ra, const V3& ha, const V3& cb, const M3& rb, const V3& hb) {
  V3 axes[15];
  int n = 0;
  for (int i = 0; i < 3; ++i) {
    axes[n++] = ra.col(i);
    axes[n++] = rb.col(i);
  }
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      const V3 c = ra.col(i).cross(rb.col(j));
      if (c.norm() > 1e-9) axes[n++] = c.normalized();
    }
  double sep = -std::numeric_limits<double>::infinity();
  const V3 d = cb - ca;
  for (int k = 0; k < n; ++k) {
    const V3& l = axes[k];
    const double extent = (ra.transpose() * l).cwiseAbs().dot(ha) + (rb.transpose() * l).cwiseAbs().dot(hb);
    sep = std::max(sep, std::fabs(l.dot(d)) - extent);
  }
  return sep;
}
/// The gap between two axis-aligned boxes along the axis that separates them most (<= 0: overlap).
double aabb_separation(const Box3& a, const Box3& b) {
  double sep = -std::numeric_limits<double>::infinity();
  for (int k = 0; k < 3; ++k) sep = std::max({sep, a.min[k] - b.max[k], b.min[k] - a.max[k]});
  return sep;
}
/// Separation of an oriented robot box from an axis-aligned box; the cheap AABB test first (a
/// positive AABB gap is a lower bound of the distance, so such pairs are clearly disjoint).
double sat_vs_aabb(const RobotBody& r, const Box3& b) {
  const double coarse = aabb_separation(r.aabb(), b);
  if (coarse > 1e-6) return coarse;
  return sat_separation(r.position, r.rotation, r.size / 2, b.center(), M3::Identity(), b.half_extents());
}
double sat_robots(const RobotBody& a, const RobotBody& b) {
  const double coarse = aabb_separation(a.aabb(), b.aabb());
  if (coarse > 1e-6) return coarse;
  return sat_separation(a.position, a.rotation, a.size / 2, b.position, b.rotation, b.size / 2);
}

M3 random_rotation(Rng& rng) {
  Eigen::Quaterniond q(rng.normal(0, 1), rng.normal(0, 1), rng.normal(0, 1), rng.normal(0, 1));
  return q.normalized().toRotationMatrix();
}
M3 rot_z(double a) { return Eigen::AngleAxisd(a, V3::UnitZ()).toRotationMatrix(); }

RobotBody body(const V3& p, const M3& r = M3::Identity(), const V3& size = V3(0.5, 0.5, 0.3)) {
  RobotBody b;
  b.position = p;
  b.rotation = r;
  b.size = size;
  return b;
}

TEST(ContactTracker, OneReportPerEpisodeWithItsDuration) {
  ContactTracker t;
  std::vector<Contact> entered;
  std::vector<EndedContact> ended;
  const Contact a{0, ContactKind::Dynamic, 3}, b{1, ContactKind::Static, 0};
  t.update(0, {}, entered, ended);
  EXPECT_TRUE(entered.empty());
  EXPECT_TRUE(ended.empty());
  t.update(10, {a}, entered, ended);
  ASSERT_EQ(entered.size(), 1u);
  EXPECT_EQ(entered[0], a);
  t.update(20, {a}, entered, ended);
  EXPECT_TRUE(entered.empty());
  t.update(30, {a, b}, entered, ended);
  ASSERT_EQ(entered.size(), 1u);
  EXPECT_EQ(entered[0], b);
  EXPECT_TRUE(ended.empty());
  t.update(40, {b}, entered, ended);
  EXPECT_TRUE(entered.empty());
  ASSERT_EQ(ended.size(), 1u);
  EXPECT_EQ(ended[0].contact, a);
  EXPECT_EQ(ended[0].begin_ns, 10);
  EXPECT_EQ(ended[0].end_ns, 40);
  t.update(50, {a, b}, entered, ended);
  EXPECT_EQ(entered.size(), 1u);
  EXPECT_TRUE(ended.empty());
  EXPECT_EQ(t.episodes(), 3u);
  ASSERT_EQ(t.active().size(), 2u);
  EXPECT_EQ(t.active_since()[0], 50);  // a, again
  EXPECT_EQ(t.active_since()[1], 30);  // b, since its first entry
  t.update(60, {}, entered, ended);
  EXPECT_EQ(ended.size(), 2u);
  t.reset();
  EXPECT_EQ(t.episodes(), 0u);
}

TEST(Collision, RobotThroughABoxIsOneEpisodePerEntry) {
  // Enter, stay, leave, re-enter: two episodes, for a dynamic box, the static octree and a teammate.
  const Box3 box(V3(2.0, -0.4, 0.0), V3(3.0, 0.4, 2.0));
  const auto tree = octree_from_boxes({box}, 0.2);
  for (int kind = 0; kind < 3; ++kind) {
    CollisionChecker checker(kind == 1 ? tree.get() : nullptr);
    ContactTracker tracker;
    std::vector<Contact> contacts, entered;
    std::vector<EndedContact> ended;
    std::uint64_t episodes = 0, teammate_episodes = 0;
    // Forward through the box, back out, and in again.
    std::vector<double> xs;
    for (double x = 0.0; x <= 4.0; x += 0.01) xs.push_back(x);
    for (double x = 4.0; x >= 1.0; x -= 0.01) xs.push_back(x);
    std::vector<Box3> obstacles;
    if (kind == 0) obstacles.push_back(box);
    for (double x : xs) {
      std::vector<RobotBody> robots = {body(V3(x, 0, 1))};
      if (kind == 2) robots.push_back(body(box.center(), M3::Identity(), box.size()));
      checker.check(robots, obstacles, contacts);
      tracker.update(0, contacts, entered, ended);
      for (const Contact& c : entered) (c.robot == 0 ? episodes : teammate_episodes) += 1;
      if (kind == 2) {
        ASSERT_EQ(contacts.size() % 2, 0u);
      }
      const bool inside = x + 0.25 >= 2.0 && x - 0.25 <= 3.0;
      if (std::fabs(x + 0.25 - 2.0) > 1e-6 && std::fabs(x - 0.25 - 3.0) > 1e-6) {
        EXPECT_EQ(!contacts.empty(), inside) << "kind " << kind << " x " << x;
      }
    }
    EXPECT_EQ(episodes, 2u) << kind;
    EXPECT_EQ(teammate_episodes, kind == 2 ? 2u : 0u) << kind;  // the teammate reports its side too
    EXPECT_EQ(tracker.episodes(), kind == 2 ? 4u : 2u);
  }
}

TEST(Collision, OrientedBoxDiffersFromItsAabb) {
  CollisionChecker checker(nullptr);
  const V3 size(1.0, 1.0, 0.3);  // a square footprint: its 45-degree turn reaches sqrt(0.5) ~ 0.707
  // An obstacle beyond the axis-aligned half width (0.5) but inside the rotated corner (0.707).
  const Box3 near_corner(V3(0.6, -0.1, -0.5), V3(1.6, 0.1, 0.5));
  EXPECT_TRUE(checker.check({body(V3::Zero(), M3::Identity(), size)}, {near_corner}).empty());
  const auto hit = checker.check({body(V3::Zero(), rot_z(M_PI / 4), size)}, {near_corner});
  ASSERT_EQ(hit.size(), 1u);
  EXPECT_EQ(hit[0].kind, ContactKind::Dynamic);
  EXPECT_EQ(hit[0].other, 0u);
  // Vice versa: a box in the corner of the rotated body's AABB (which the diamond does not cover)
  // is hit by the unrotated body only.
  const Box3 in_aabb_corner(V3(0.45, 0.45, -0.5), V3(0.65, 0.65, 0.5));
  const RobotBody turned = body(V3::Zero(), rot_z(M_PI / 4), size);
  EXPECT_TRUE(turned.aabb().intersects(in_aabb_corner));
  EXPECT_TRUE(checker.check({turned}, {in_aabb_corner}).empty());
  EXPECT_EQ(checker.check({body(V3::Zero(), M3::Identity(), size)}, {in_aabb_corner}).size(), 1u);
  // The same for two teammates.
  const RobotBody a = body(V3::Zero(), M3::Identity(), size);
  const RobotBody b = body(V3(1.15, 0, 0), M3::Identity(), size);
  EXPECT_TRUE(checker.check({a, b}, {}).empty());
  const auto tm = checker.check({body(V3::Zero(), rot_z(M_PI / 4), size), b}, {});
  ASSERT_EQ(tm.size(), 2u);
  EXPECT_EQ(tm[0], (Contact{0, ContactKind::Teammate, 1}));
  EXPECT_EQ(tm[1], (Contact{1, ContactKind::Teammate, 0}));
}

TEST(Collision, TheGroundAndTheWorkspaceFacesAreObstacles) {
  CollisionChecker checker(nullptr);
  const Box3 workspace(V3(-5, -5, 0), V3(5, 5, 3));
  const V3 size(0.5, 0.5, 0.3);
  // Without a workspace nothing is checked against it.
  EXPECT_TRUE(checker.check({body(V3(0, 0, -1), M3::Identity(), size)}, {}).empty());
  checker.set_workspace(workspace);
  EXPECT_TRUE(checker.check({body(V3(0, 0, 1), M3::Identity(), size)}, {}).empty());
  // The underside 1 cm below the ground.
  auto c = checker.check({body(V3(0, 0, 0.14), M3::Identity(), size)}, {});
  ASSERT_EQ(c.size(), 1u);
  EXPECT_EQ(c[0], (Contact{0, ContactKind::Ground, 0}));
  // Level, the centre 0.16 m up is clear; tilted by 30 degrees about x its lower edge reaches
  // 0.16 - (0.25 sin 30° + 0.15 cos 30°) = -0.095 m.
  EXPECT_TRUE(checker.check({body(V3(0, 0, 0.16), M3::Identity(), size)}, {}).empty());
  const M3 tilt = Eigen::AngleAxisd(M_PI / 6, V3::UnitX()).toRotationMatrix();
  c = checker.check({body(V3(0, 0, 0.16), tilt, size)}, {});
  ASSERT_EQ(c.size(), 1u);
  EXPECT_EQ(c[0].kind, ContactKind::Ground);
  // Across the +x face and the top at once, and the -y face.
  c = checker.check({body(V3(4.9, 0, 2.9), M3::Identity(), size), body(V3(0, -5.1, 1), M3::Identity(), size)}, {});
  ASSERT_EQ(c.size(), 3u);
  EXPECT_EQ(c[0], (Contact{0, ContactKind::Boundary, kFaceMaxX}));
  EXPECT_EQ(c[1], (Contact{0, ContactKind::Boundary, kFaceMaxZ}));
  EXPECT_EQ(c[2], (Contact{1, ContactKind::Boundary, kFaceMinY}));
  // Clearances measure the faces too: 0.5 m from the ground is the nearest here.
  std::vector<double> per;
  checker.clearances({body(V3(0, 0, 0.65), M3::Identity(), size)}, {}, 2.0, per);
  ASSERT_EQ(per.size(), 1u);
  EXPECT_NEAR(per[0], 0.5, 1e-12);
  checker.clearances({body(V3(0, 0, 0.1), M3::Identity(), size)}, {}, 2.0, per);
  EXPECT_EQ(per[0], 0.0);
}

TEST(Collision, StaticContactsNameEveryBoxTouched) {
  // Two voxel-aligned pillars 0.4 m apart: a robot between them touches both, one at a time as it
  // slides from one to the other.
  const std::vector<Box3> pillars = {Box3(V3(-1.0, -0.2, 0), V3(-0.2, 0.2, 3)), Box3(V3(0.2, -0.2, 0), V3(1.0, 0.2, 3))};
  const auto tree = octree_from_boxes(pillars, 0.2);
  CollisionChecker checker(tree.get());
  checker.set_static_boxes(pillars);
  const V3 size(0.5, 0.5, 0.3);
  auto c = checker.check({body(V3(0, 0.3, 1), M3::Identity(), size)}, {});
  ASSERT_EQ(c.size(), 2u);
  EXPECT_EQ(c[0], (Contact{0, ContactKind::Static, 0}));
  EXPECT_EQ(c[1], (Contact{0, ContactKind::Static, 1}));
  c = checker.check({body(V3(0.8, 0.3, 1), M3::Identity(), size)}, {});
  ASSERT_EQ(c.size(), 1u);
  EXPECT_EQ(c[0], (Contact{0, ContactKind::Static, 1}));
}

TEST(Collision, MatchesBruteForceOracleOnRandomPoses) {
  Rng rng(31);
  // A small forest of grid-aligned pillars and blocks (so the octree holds them exactly).
  WorldParams wp;
  wp.workspace_min = V3(-6, -6, 0);
  wp.workspace_max = V3(6, 6, 4);
  wp.forest.num_pillars = 14;
  wp.forest.min_gap_m = 0.8;
  wp.dynamic.count = 60;
  wp.dynamic.keep_inside_workspace = false;
  const World w = generate_world(wp, rng);
  std::vector<Box3> statics = w.static_boxes;
  statics.push_back(Box3(V3(-2.0, -2.0, 1.0), V3(-1.0, 2.0, 1.4)));  // a floating slab
  const auto tree = octree_from_boxes(statics, 0.2);
  std::vector<Box3> obstacles;
  for (const auto& o : w.dynamic_obstacles) obstacles.push_back(o.box);

  CollisionParams no_cert;
  no_cert.static_certificates = false;
  CollisionChecker with_cert(tree.get()), without_cert(tree.get(), no_cert);
  const Box3 workspace(wp.workspace_min, wp.workspace_max);
  for (CollisionChecker* c : {&with_cert, &without_cert}) {
    c->set_static_boxes(statics);
    c->set_workspace(workspace);
  }
  std::vector<Contact> c1, c2;
  int static_hits = 0, dynamic_hits = 0, teammate_hits = 0, ground_hits = 0, boundary_hits = 0, compared = 0;
  // Robots random-walking (so certificates are used and invalidated) plus random rotations.
  std::vector<RobotBody> robots(6);
  for (auto& r : robots) r = body(V3(rng.uniform(-6, 6), rng.uniform(-6, 6), rng.uniform(0, 4)));
  for (int step = 0; step < 400; ++step) {
    for (auto& r : robots) {
      if (rng.bernoulli(0.02)) r.position = V3(rng.uniform(-6, 6), rng.uniform(-6, 6), rng.uniform(0, 4));
      r.position += V3(rng.normal(0, 0.05), rng.normal(0, 0.05), rng.normal(0, 0.02));
      r.rotation = random_rotation(rng);
      r.size = V3(rng.uniform(0.2, 0.8), rng.uniform(0.2, 0.8), rng.uniform(0.1, 0.4));
    }
    with_cert.check(robots, obstacles, c1);
    without_cert.check(robots, obstacles, c2);
    // Oracle.
    std::vector<Contact> expected;
    bool ambiguous = false;
    for (std::uint32_t i = 0; i < robots.size(); ++i) {
      for (std::uint32_t k = 0; k < statics.size(); ++k) {
        const double s = sat_vs_aabb(robots[i], statics[k]);
        ambiguous |= std::fabs(s) < 1e-7;
        if (s <= 0) expected.push_back({i, ContactKind::Static, k});
      }
      // The box's corners against the workspace's faces.
      V3 lo = V3::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
      for (int corner = 0; corner < 8; ++corner) {
        const V3 sign((corner & 1) ? 1 : -1, (corner & 2) ? 1 : -1, (corner & 4) ? 1 : -1);
        const V3 p = robots[i].position + robots[i].rotation * sign.cwiseProduct(robots[i].size / 2);
        lo = lo.cwiseMin(p);
        hi = hi.cwiseMax(p);
      }
      ambiguous |= ((lo - workspace.min).cwiseAbs().minCoeff() < 1e-7) || ((hi - workspace.max).cwiseAbs().minCoeff() < 1e-7);
      if (lo.x() < workspace.min.x()) expected.push_back({i, ContactKind::Boundary, kFaceMinX});
      if (hi.x() > workspace.max.x()) expected.push_back({i, ContactKind::Boundary, kFaceMaxX});
      if (lo.y() < workspace.min.y()) expected.push_back({i, ContactKind::Boundary, kFaceMinY});
      if (hi.y() > workspace.max.y()) expected.push_back({i, ContactKind::Boundary, kFaceMaxY});
      if (hi.z() > workspace.max.z()) expected.push_back({i, ContactKind::Boundary, kFaceMaxZ});
      if (lo.z() < workspace.min.z()) expected.push_back({i, ContactKind::Ground, 0});
      for (std::uint32_t k = 0; k < obstacles.size(); ++k) {
        const double s = sat_vs_aabb(robots[i], obstacles[k]);
        ambiguous |= std::fabs(s) < 1e-7;
        if (s <= 0) expected.push_back({i, ContactKind::Dynamic, k});
      }
      for (std::uint32_t j = 0; j < robots.size(); ++j) {
        if (j == i) continue;
        const double s = sat_robots(robots[i], robots[j]);
        ambiguous |= std::fabs(s) < 1e-7;
        if (s <= 0) expected.push_back({i, ContactKind::Teammate, j});
      }
    }
    if (ambiguous) continue;
    ++compared;
    std::sort(expected.begin(), expected.end());
    ASSERT_EQ(c1, expected) << "step " << step;
    ASSERT_EQ(c2, expected) << "step " << step;
    for (const Contact& c : expected) {
      static_hits += c.kind == ContactKind::Static;
      dynamic_hits += c.kind == ContactKind::Dynamic;
      teammate_hits += c.kind == ContactKind::Teammate;
      ground_hits += c.kind == ContactKind::Ground;
      boundary_hits += c.kind == ContactKind::Boundary;
    }
  }
  EXPECT_GT(compared, 370);
  EXPECT_GT(static_hits, 50);
  EXPECT_GT(ground_hits, 10);
  EXPECT_GT(boundary_hits, 10);
  EXPECT_GT(dynamic_hits, 50);
  EXPECT_GE(teammate_hits, 0);
  // Teammates crowded in a small box, against the oracle.
  int crowded_hits = 0;
  for (int step = 0; step < 300; ++step) {
    std::vector<RobotBody> crowd(8);
    for (auto& r : crowd)
      r = body(V3(rng.uniform(0, 2), rng.uniform(0, 2), rng.uniform(0, 1)), random_rotation(rng),
               V3(rng.uniform(0.2, 0.8), rng.uniform(0.2, 0.8), rng.uniform(0.1, 0.4)));
    without_cert.check(crowd, {}, c1);
    std::vector<Contact> expected;
    bool ambiguous = false;
    for (std::uint32_t i = 0; i < crowd.size(); ++i)
      for (std::uint32_t j = 0; j < crowd.size(); ++j) {
        if (j == i) continue;
        const double sep = sat_robots(crowd[i], crowd[j]);
        ambiguous |= std::fabs(sep) < 1e-7;
        if (sep <= 0) expected.push_back({i, ContactKind::Teammate, j});
      }
    // Static contacts of the crowd (the octree is still there) are not the point here.
    std::vector<Contact> got;
    for (const Contact& c : c1)
      if (c.kind == ContactKind::Teammate) got.push_back(c);
    if (ambiguous) continue;
    ASSERT_EQ(got, expected) << "crowd step " << step;
    crowded_hits += static_cast<int>(expected.size());
  }
  EXPECT_GT(crowded_hits, 300);
  // Certificates did skip work.
  EXPECT_GT(with_cert.stats().static_skipped, 250u);
  EXPECT_LT(with_cert.stats().static_queries, without_cert.stats().static_queries);
}

TEST(Collision, ClearancesMatchAnalyticBoxDistances) {
  Rng rng(41);
  std::vector<Box3> statics = {Box3(V3(0, 0, 0), V3(1.0, 1.0, 3.0)), Box3(V3(3.0, -2.0, 0), V3(3.4, 2.0, 3.0))};
  const auto tree = octree_from_boxes(statics, 0.2);
  CollisionChecker checker(tree.get()), with_boxes(tree.get());
  with_boxes.set_static_boxes(statics);
  std::vector<Box3> obstacles = {Box3::from_center_size(V3(-2, 2, 1.5), V3(0.8, 0.8, 0.8)),
                                 Box3::from_center_size(V3(1.5, 3.0, 1.0), V3(0.6, 1.0, 0.8))};
  auto gap = [](const Box3& a, const Box3& b) { return (a.min - b.max).cwiseMax(b.min - a.max).cwiseMax(0.0).norm(); };
  std::vector<double> per;
  int nontrivial = 0;
  for (int k = 0; k < 400; ++k) {
    // Axis-aligned robots, so the analytic AABB gap is the exact distance.
    std::vector<RobotBody> robots = {body(V3(rng.uniform(-3, 4), rng.uniform(-3, 4), rng.uniform(0, 3))),
                                     body(V3(rng.uniform(-3, 4), rng.uniform(-3, 4), rng.uniform(0, 3)))};
    const double cutoff = 1.5;
    std::vector<double> per_boxes;
    checker.clearances(robots, obstacles, cutoff, per);
    with_boxes.clearances(robots, obstacles, cutoff, per_boxes);
    ASSERT_EQ(per.size(), 2u);
    ASSERT_EQ(per_boxes.size(), 2u);
    for (std::size_t i = 0; i < 2; ++i) {
      double expected = cutoff;
      const Box3 ri = robots[i].aabb();
      for (const Box3& b : statics) expected = std::min(expected, gap(ri, b));
      for (const Box3& b : obstacles) expected = std::min(expected, gap(ri, b));
      expected = std::min(expected, gap(ri, robots[1 - i].aabb()));
      EXPECT_NEAR(per[i], expected, 1e-6) << k;
      EXPECT_NEAR(per_boxes[i], expected, 1e-6) << k;
      nontrivial += expected > 0 && expected < cutoff;
    }
  }
  EXPECT_GT(nontrivial, 200);
  // Rotated: the distance of a 45-degree square to a wall face.
  const RobotBody turned = body(V3(2.0, 0.0, 1.5), rot_z(M_PI / 4), V3(0.5, 0.5, 0.3));
  EXPECT_NEAR(checker.min_clearance({turned}, {}, 2.0), 3.0 - 2.0 - 0.25 * std::sqrt(2.0), 1e-6);
  EXPECT_NEAR(with_boxes.min_clearance({turned}, {}, 2.0), 3.0 - 2.0 - 0.25 * std::sqrt(2.0), 1e-6);
  // Rotated robots: the octree and the box paths agree.
  for (int k = 0; k < 200; ++k) {
    const std::vector<RobotBody> robots = {body(V3(rng.uniform(-3, 4), rng.uniform(-3, 4), rng.uniform(0, 3)),
                                                random_rotation(rng))};
    EXPECT_NEAR(checker.min_clearance(robots, obstacles, 1.5), with_boxes.min_clearance(robots, obstacles, 1.5), 1e-6);
  }
  // In contact: 0.
  EXPECT_EQ(checker.min_clearance({body(V3(0.5, 0.5, 1.0))}, {}, 2.0), 0.0);
  EXPECT_EQ(checker.min_clearance({}, {}, 2.0), 2.0);
}

TEST(Collision, WorksOnTheStaticMapOctreeOfAMaze) {
  WorldParams wp;
  wp.kind = WorldKind::Maze;
  const World w = generate_world(wp, Rng(5));
  const auto map = map::StaticMap::from_boxes(w.static_boxes, 0.2);
  ASSERT_EQ(map.known_boxes().size(), w.static_boxes.size());
  for (std::size_t i = 0; i < w.static_boxes.size(); ++i)  // already on the voxel grid: unchanged
    EXPECT_LT((map.known_boxes()[i].min - w.static_boxes[i].min).norm() +
                  (map.known_boxes()[i].max - w.static_boxes[i].max).norm(), 1e-9);
  CollisionChecker checker(&map.octree());
  Rng rng(6);
  std::vector<Contact> contacts;
  int hits = 0, compared = 0;
  for (int k = 0; k < 500; ++k) {
    const RobotBody r = body(V3(rng.uniform(-15, 15), rng.uniform(-15, 15), rng.uniform(0, 6)), random_rotation(rng));
    double best = std::numeric_limits<double>::infinity();
    for (const Box3& b : map.known_boxes()) best = std::min(best, sat_vs_aabb(r, b));
    if (std::fabs(best) < 1e-7) continue;
    checker.check({r}, {}, contacts);
    ++compared;
    EXPECT_EQ(!contacts.empty(), best <= 0) << k;
    hits += best <= 0;
  }
  EXPECT_GT(hits, 15);
  EXPECT_GT(compared, 480);
}

TEST(Collision, NoOctreeMeansNoStaticContacts) {
  CollisionChecker checker(nullptr);
  EXPECT_TRUE(checker.check({body(V3::Zero())}, {}).empty());
  EXPECT_EQ(checker.min_clearance({body(V3::Zero())}, {}, 1.0), 1.0);
}

}  // namespace
}  // namespace mrnav::sim
