// Tests of simulated sensing (mrnav/sim/sensing.hpp): range semantics, creation order, exact
// values without noise, noise statistics and determinism, no allocation once reserved.
#include <gtest/gtest.h>

#include <cmath>

#include "mrnav/sim/sensing.hpp"

namespace mrnav::sim {
namespace {

using V3 = Eigen::Vector3d;

RobotKinematics robot(const V3& p, const V3& v = V3::Zero()) {
  RobotKinematics r;
  r.position = p;
  r.velocity = v;
  return r;
}

TEST(Sensing, RangeOrderAndExactValues) {
  Sensor sensor(SensingParams{}, 3, Rng(1));
  const std::vector<RobotKinematics> robots = {robot(V3(0, 0, 1)), robot(V3(4.9, 0, 1), V3(1, 0, 0)),
                                               robot(V3(0, 5.5, 1), V3(0, 1, 0))};
  // Box distance from the robot's centre: robot 2's box (0.5 wide) reaches 5.25 from robot 0.
  std::vector<Box3> boxes = {Box3::from_center_size(V3(5.3, 0, 1), V3(1, 1, 1)),   // near face at 4.8: in
                             Box3::from_center_size(V3(-6.0, 0, 1), V3(1, 1, 1)),  // 5.5: out
                             Box3::from_center_size(V3(3, 3, 1), V3(1, 1, 1)),     // corner at 2.5,2.5: in
                             Box3::from_center_size(V3(0, 0, 1), V3(1, 1, 1))};    // contains the robot: in
  const std::vector<V3> vels = {V3(0.3, 0, 0), V3(0, 0.3, 0), V3(0, 0, 0.1), V3(0.1, 0.1, 0)};
  SensedScene s;
  sensor.sense(0, robots, boxes, vels, s);
  ASSERT_EQ(s.teammates.size(), 1u);
  EXPECT_EQ(s.teammates[0].id, 1u);
  EXPECT_EQ(s.teammates[0].position, robots[1].position);
  EXPECT_EQ(s.teammates[0].velocity, robots[1].velocity);
  EXPECT_EQ(s.teammates[0].box, Box3::from_center_size(robots[1].position, robots[1].size));
  ASSERT_EQ(s.obstacles.size(), 3u);
  EXPECT_EQ(s.obstacles[0].id, 0u);
  EXPECT_EQ(s.obstacles[1].id, 2u);
  EXPECT_EQ(s.obstacles[2].id, 3u);
  EXPECT_EQ(s.obstacles[1].position, boxes[2].center());
  EXPECT_EQ(s.obstacles[1].velocity, vels[2]);
  EXPECT_LT((s.obstacles[1].box.size() - boxes[2].size()).norm(), 1e-12);
  // Robot 2 sees neither teammate: robot 0's box is 5.5 - 0.25 = 5.25 m away, robot 1's farther.
  sensor.sense(2, robots, boxes, vels, s);
  EXPECT_TRUE(s.teammates.empty());
  // Through the obstacle set.
  std::vector<DynamicObstacle> obs(1);
  obs[0].box = boxes[0];
  obs[0].behavior = BehaviorModel3(mh::MovementModel<double, 3>::constant_velocity(V3(0.2, 0, 0)));
  const DynamicObstacleSet set(obs);
  sensor.sense(0, robots, set, s);
  ASSERT_EQ(s.obstacles.size(), 1u);
  EXPECT_EQ(s.obstacles[0].velocity, V3(0.2, 0, 0));
}

TEST(Sensing, PropertyInRangeIffBoxDistanceAtMostRange) {
  Rng rng(2);
  SensingParams p;
  p.range_m = 4.0;
  Sensor sensor(p, 1, Rng(3));
  SensedScene s;
  for (int k = 0; k < 200; ++k) {
    const std::vector<RobotKinematics> robots = {robot(V3(rng.uniform(-5, 5), rng.uniform(-5, 5), rng.uniform(0, 5)))};
    std::vector<Box3> boxes;
    std::vector<V3> vels;
    for (int i = 0; i < 50; ++i) {
      boxes.push_back(Box3::from_center_size(V3(rng.uniform(-10, 10), rng.uniform(-10, 10), rng.uniform(0, 6)),
                                             V3(rng.uniform(0.5, 1.5), rng.uniform(0.5, 1.5), rng.uniform(0.5, 1.5))));
      vels.push_back(V3::Zero());
    }
    sensor.sense(0, robots, boxes, vels, s);
    std::vector<std::uint32_t> expected;
    for (std::uint32_t i = 0; i < boxes.size(); ++i)
      if (point_box_distance<double, 3>(robots[0].position, boxes[i]).distance <= 4.0) expected.push_back(i);
    std::vector<std::uint32_t> got;
    for (const auto& o : s.obstacles) got.push_back(o.id);
    EXPECT_EQ(got, expected);
  }
}

TEST(Sensing, NoiseStatisticsAndDeterminism) {
  SensingParams p;
  p.position_noise_std_m = 0.05;
  p.velocity_noise_std_mps = 0.2;
  const std::vector<RobotKinematics> robots = {robot(V3(0, 0, 1)), robot(V3(1, 0, 1), V3(0.5, 0, 0))};
  const std::vector<Box3> boxes = {Box3::from_center_size(V3(2, 1, 1), V3(1, 1, 1))};
  const std::vector<V3> vels = {V3(0.3, -0.1, 0)};
  Sensor a(p, 2, Rng(7)), b(p, 2, Rng(7)), c(p, 2, Rng(8));
  SensedScene sa, sb, sc;
  const int n = 20000;
  V3 sum_p = V3::Zero(), sum_p2 = V3::Zero(), sum_v = V3::Zero(), sum_v2 = V3::Zero();
  bool all_same = true, any_diff = false;
  sa.reserve(2, 1);
  for (int k = 0; k < n; ++k) {
    a.sense(0, robots, boxes, vels, sa);
    b.sense(0, robots, boxes, vels, sb);
    c.sense(0, robots, boxes, vels, sc);
    ASSERT_EQ(sa.obstacles.size(), 1u);
    all_same &= sa.obstacles[0].position == sb.obstacles[0].position && sa.teammates[0].velocity == sb.teammates[0].velocity;
    any_diff |= sa.obstacles[0].position != sc.obstacles[0].position;
    const V3 ep = sa.obstacles[0].position - boxes[0].center();
    const V3 ev = sa.teammates[0].velocity - robots[1].velocity;
    sum_p += ep;
    sum_p2 += ep.cwiseProduct(ep);
    sum_v += ev;
    sum_v2 += ev.cwiseProduct(ev);
    // The sensed box follows the sensed position.
    EXPECT_LT((sa.obstacles[0].box.center() - sa.obstacles[0].position).norm(), 1e-12);
  }
  EXPECT_TRUE(all_same);
  EXPECT_TRUE(any_diff);
  for (int k = 0; k < 3; ++k) {
    // Mean within 5 standard errors, std within 3 %.
    EXPECT_NEAR(sum_p[k] / n, 0.0, 5 * 0.05 / std::sqrt(n));
    EXPECT_NEAR(std::sqrt(sum_p2[k] / n), 0.05, 0.05 * 0.03);
    EXPECT_NEAR(sum_v[k] / n, 0.0, 5 * 0.2 / std::sqrt(n));
    EXPECT_NEAR(std::sqrt(sum_v2[k] / n), 0.2, 0.2 * 0.03);
  }
  // One robot's draws do not shift another's.
  Sensor d(p, 2, Rng(7));
  SensedScene sd;
  d.sense(1, robots, boxes, vels, sd);
  Sensor e(p, 2, Rng(7));
  SensedScene se;
  e.sense(0, robots, boxes, vels, se);
  e.sense(1, robots, boxes, vels, se);
  EXPECT_EQ(sd.obstacles[0].position, se.obstacles[0].position);
  // No reallocation once the buffers have grown.
  const auto* data = sa.obstacles.data();
  a.sense(0, robots, boxes, vels, sa);
  EXPECT_EQ(data, sa.obstacles.data());
}

// The grid index (index_obstacles) changes which boxes a robot tests, never what it senses: the
// same objects in the same order with the same noise as the full scan, for robots inside, at the
// edge of and outside the boxes' spread, with boxes of every size (some spanning many cells).
TEST(Sensing, TheObstacleIndexSensesWhatTheFullScanSenses) {
  SensingParams p;
  p.position_noise_std_m = 0.05;
  p.velocity_noise_std_mps = 0.1;
  Rng draw(11);
  std::vector<Box3> boxes;
  std::vector<V3> vels;
  for (int i = 0; i < 300; ++i) {
    const V3 c(draw.uniform(-30, 30), draw.uniform(-30, 30), draw.uniform(0, 6));
    const V3 size = V3::Constant(i % 50 == 0 ? 12.0 : draw.uniform(0.1, 1.6));
    boxes.push_back(Box3::from_center_size(c, size));
    vels.push_back(V3(draw.uniform(-1, 1), draw.uniform(-1, 1), 0));
  }
  std::vector<RobotKinematics> robots;
  for (int i = 0; i < 12; ++i) robots.push_back(robot(V3(draw.uniform(-40, 40), draw.uniform(-40, 40), 1)));
  robots.push_back(robot(V3(30, 30, 1)));
  for (double range : {0.5, 5.0, 200.0}) {
    p.range_m = range;
    Sensor indexed(p, robots.size(), Rng(5)), scanned(p, robots.size(), Rng(5));
    for (int tick = 0; tick < 3; ++tick) {
      indexed.index_obstacles(boxes);
      for (std::size_t r = 0; r < robots.size(); ++r) {
        SensedScene a, b;
        indexed.sense(r, robots, boxes, vels, a);
        scanned.sense(r, robots, boxes, vels, b);
        ASSERT_EQ(a.obstacles.size(), b.obstacles.size()) << "range " << range << " robot " << r;
        for (std::size_t k = 0; k < a.obstacles.size(); ++k) {
          EXPECT_EQ(a.obstacles[k].id, b.obstacles[k].id);
          EXPECT_EQ(a.obstacles[k].position, b.obstacles[k].position);
          EXPECT_EQ(a.obstacles[k].velocity, b.obstacles[k].velocity);
        }
      }
      for (auto& b : boxes) b = Box3::from_center_size(b.center() + V3(0.7, -0.4, 0), b.size());
    }
  }
}

}  // namespace
}  // namespace mrnav::sim
