// Closed-loop scenes with filtered double integrators (zero-order hold at the filter period,
// exact integration, contact checked at sub-steps): head-on pair, wall at full speed, a moving
// box crossing, eight robots swapping through the origin (issue 5; the simulator repeats them
// with quadrotors).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <vector>

#include "mrnav/sh/safety_filter.hpp"

namespace {

using Vec = Eigen::Vector3d;
using Box = mrnav::AlignedBox<double, 3>;
using Agent = mrnav::sh::Agent<double, 3>;
using Filter = mrnav::sh::SafetyFilter<double, 3>;

constexpr double kKp = 4.0 / 0.716, kKv = 2.2 / 0.716;  // Lee position gains / mass (DESIGN §4)
const Vec kHalf(0.25, 0.25, 0.15);                        // 0.5 x 0.5 x 0.3 m planning box

struct Robot {
  Vec p, v;
  Vec start, goal;
  double speed = 1.5;
  Filter filter;
  explicit Robot(const mrnav::sh::SafetyFilterParams& params) : filter(params) {}
  // Desired acceleration tracking a straight line at constant speed (the "desired trajectory").
  Vec desired(double t) const {
    const Vec d = goal - start;
    const double len = d.norm(), s = std::min(speed * t, len);
    const Vec dir = d / len;
    const Vec p_ref = start + s * dir;
    const Vec v_ref = s < len ? Vec(speed * dir) : Vec::Zero();
    return kKp * (p_ref - p) + kKv * (v_ref - v);
  }
};

struct Mover {  // non-cooperative box at constant velocity
  Vec c, v, half;
};

double box_gap(const Vec& p, const Vec& half, const Box& other) {
  return mrnav::point_box_distance<double, 3>(p, other.inflated(half)).distance;
}

struct SceneResult {
  double min_gap = std::numeric_limits<double>::infinity();
  std::uint64_t interventions = 0, softened = 0, braking = 0, infeasible = 0;
};

// Runs the closed loop; `filtered = false` passes the desired acceleration through (to show that
// the scene needs the filter).
SceneResult run(std::vector<Robot>& robots, std::vector<Mover> movers, const std::vector<Box>& walls,
                double duration_s, bool filtered = true) {
  SceneResult res;
  const double dt = robots.front().filter.params().control_period_s;
  const int steps = static_cast<int>(std::lround(duration_s / dt));
  const int substeps = 10;
  std::vector<Agent> mates, dyn;
  std::vector<Vec> u(robots.size());
  for (int k = 0; k < steps; ++k) {
    const double t = k * dt;
    for (std::size_t i = 0; i < robots.size(); ++i) {
      Robot& r = robots[i];
      mates.clear();
      dyn.clear();
      for (std::size_t j = 0; j < robots.size(); ++j)
        if (j != i) mates.push_back(Agent{robots[j].p, robots[j].v, kHalf, r.filter.params().max_accel_mps2});
      for (const Mover& m : movers) dyn.push_back(Agent{m.c, m.v, m.half, 0.0});
      mrnav::sh::SafetyFilterInput<double, 3> in;
      in.desired_acceleration = r.desired(t);
      in.position = r.p;
      in.velocity = r.v;
      in.half_extents = kHalf;
      in.teammates = mates;
      in.dynamic_obstacles = dyn;
      in.static_boxes = walls;
      u[i] = filtered ? r.filter.filter(in).safe_acceleration : in.desired_acceleration;
    }
    // Exact double-integrator motion over the period, contact checked at sub-steps.
    for (int s = 1; s <= substeps; ++s) {
      const double tau = dt * s / substeps;
      std::vector<Vec> p(robots.size());
      for (std::size_t i = 0; i < robots.size(); ++i)
        p[i] = robots[i].p + robots[i].v * tau + 0.5 * u[i] * tau * tau;
      for (std::size_t i = 0; i < robots.size(); ++i) {
        for (std::size_t j = i + 1; j < robots.size(); ++j)
          res.min_gap = std::min(res.min_gap, box_gap(p[i], kHalf, Box(p[j] - kHalf, p[j] + kHalf)));
        for (const Mover& m : movers) {
          const Vec c = m.c + m.v * tau;
          res.min_gap = std::min(res.min_gap, box_gap(p[i], kHalf, Box(c - m.half, c + m.half)));
        }
        for (const Box& w : walls) res.min_gap = std::min(res.min_gap, box_gap(p[i], kHalf, w));
      }
    }
    for (std::size_t i = 0; i < robots.size(); ++i) {
      robots[i].p += robots[i].v * dt + 0.5 * u[i] * dt * dt;
      robots[i].v += u[i] * dt;
    }
    for (Mover& m : movers) m.c += m.v * dt;
  }
  for (const Robot& r : robots) {
    res.interventions += r.filter.counters().interventions;
    res.softened += r.filter.counters().softened;
    res.braking += r.filter.counters().braking;
    res.infeasible += r.filter.counters().infeasible;
  }
  return res;
}

void print(const char* name, const SceneResult& r) {
  std::printf("%s: min gap %.4f m, interventions %llu, infeasible %llu, softened %llu, braking %llu\n", name,
              r.min_gap, static_cast<unsigned long long>(r.interventions),
              static_cast<unsigned long long>(r.infeasible), static_cast<unsigned long long>(r.softened),
              static_cast<unsigned long long>(r.braking));
}

Robot make_robot(const mrnav::sh::SafetyFilterParams& params, const Vec& start, const Vec& goal, double speed,
                 bool flying) {
  Robot r(params);
  r.p = r.start = start;
  r.goal = goal;
  r.speed = speed;
  r.v = flying ? Vec(speed * (goal - start).normalized()) : Vec::Zero();
  return r;
}

TEST(Scenes, HeadOnPairNeverTouches) {
  const mrnav::sh::SafetyFilterParams params;
  for (double offset : {0.0, 0.1, 0.3}) {  // exactly head-on, and slightly off axis
    std::vector<Robot> robots;
    robots.push_back(make_robot(params, Vec(-4, 0, 1), Vec(4, offset, 1), 1.5, true));
    robots.push_back(make_robot(params, Vec(4, offset, 1), Vec(-4, 0, 1), 1.5, true));
    std::vector<Robot> unfiltered = robots;
    EXPECT_LT(run(unfiltered, {}, {}, 8.0, false).min_gap, 0.0);  // the scene needs the filter
    const SceneResult r = run(robots, {}, {}, 12.0);
    print(offset == 0.0 ? "head-on" : "head-on (offset)", r);
    EXPECT_GT(r.min_gap, 0.0);
    EXPECT_GT(r.interventions, 0u);
  }
}

TEST(Scenes, WallAtFullSpeedStopsShort) {
  mrnav::sh::SafetyFilterParams params;
  const double v_max = params.max_speed_mps;
  std::vector<Robot> robots;
  robots.push_back(make_robot(params, Vec(0, 0, 1), Vec(20, 0, 1), v_max, true));
  // The wall as a row of map-like boxes (0.4 m cubes), of which the filter keeps the K nearest.
  std::vector<Box> walls;
  for (double y = -3.0; y < 3.0; y += 0.4)
    for (double z = 0.0; z < 2.4; z += 0.4) walls.push_back(Box(Vec(8.0, y, z), Vec(8.4, y + 0.4, z + 0.4)));
  std::vector<Robot> unfiltered = robots;
  EXPECT_LT(run(unfiltered, {}, walls, 6.0, false).min_gap, 0.0);
  const SceneResult r = run(robots, {}, walls, 8.0);
  print("wall", r);
  EXPECT_GT(r.min_gap, 0.0);
  EXPECT_LT(robots[0].p.x() + kHalf.x(), 8.0);
  EXPECT_LT(robots[0].v.norm(), 0.05);  // stopped (pressed against its barrier, not drifting)
}

TEST(Scenes, MovingBoxCrossingIsAvoided) {
  const mrnav::sh::SafetyFilterParams params;
  for (double box_speed : {0.5, 1.0, 1.5}) {
    std::vector<Robot> robots;
    robots.push_back(make_robot(params, Vec(-5, 0, 1), Vec(5, 0, 1), 1.5, true));
    // The box reaches the origin when the robot does (t = 5 / 1.5 s).
    const double t_meet = 5.0 / 1.5;
    std::vector<Mover> movers = {{Vec(0, -box_speed * t_meet, 1), Vec(0, box_speed, 0), Vec(0.6, 0.6, 0.6)}};
    std::vector<Robot> unfiltered = robots;
    EXPECT_LT(run(unfiltered, movers, {}, 8.0, false).min_gap, 0.0);
    const SceneResult r = run(robots, movers, {}, 10.0);
    print("moving box", r);
    EXPECT_GT(r.min_gap, 0.0) << "box speed " << box_speed;
  }
}

TEST(Scenes, EightRobotsSwapThroughTheOriginWithoutTouching) {
  for (bool recover : {true, false}) {
  mrnav::sh::SafetyFilterParams params;
  params.recover_inside_margin = recover;
  std::vector<Robot> robots;
  const double radius = 4.0, pi = 3.14159265358979323846;
  for (int i = 0; i < 8; ++i) {
    const double th = 2 * pi * i / 8;
    const Vec start(radius * std::cos(th), radius * std::sin(th), 1.0);
    const Vec goal(-start.x(), -start.y(), 1.0);
    robots.push_back(make_robot(params, start, goal, 1.5, false));
  }
  std::vector<Robot> unfiltered = robots;
  EXPECT_LT(run(unfiltered, {}, {}, 8.0, false).min_gap, 0.0);
  const SceneResult r = run(robots, {}, {}, 30.0);
  print(recover ? "eight swap (recovery)" : "eight swap (brake only)", r);
  double worst_goal = 0.0;
  for (const Robot& rb : robots) worst_goal = std::max(worst_goal, (rb.p - rb.goal).norm());
  std::printf("  farthest robot from its goal after 30 s: %.3f m\n", worst_goal);
  EXPECT_GT(r.min_gap, 0.0);
  }
}

// A pinch (docs/safety-filter.md, "Pinches"): a box
// moving at 0.3 m/s passes through a pillar (the paper's obstacles ignore static ones) while the
// robot hovers in the gap. The pillar's row and the box's row have opposite normals, so the QP is
// infeasible and no trade between the two moves the robot out; the way out is sideways, past the
// nearer edge of the region both boxes cover, unless a third box is in the way. Offsets put the
// robot near either edge and near the middle, the box comes from either side, and in the last
// case a wall blocks the nearer way out (-y).
TEST(Scenes, PinchBetweenAPillarAndAMovingBoxEscapesSideways) {
  const mrnav::sh::SafetyFilterParams params;
  for (double y0 : {0.0, 0.3, 0.15, -0.01}) {
    for (double side : {1.0, -1.0}) {
      std::vector<Robot> robots;
      const Vec start(0, y0, 1);
      robots.push_back(make_robot(params, start, start + Vec(1e-6, 0, 0), 0.0, false));
      std::vector<Box> pillar = {Box(Vec(side * 0.45, -0.1, 0) - (side < 0 ? Vec(0.4, 0, 0) : Vec::Zero()),
                                     Vec(side * 0.45, 0.6, 4) + (side > 0 ? Vec(0.4, 0, 0) : Vec::Zero()))};
      if (y0 < 0.0) pillar.push_back(Box(Vec(-3, -0.8, 0), Vec(3, -0.42, 4)));
      const std::vector<Mover> movers = {{Vec(-side * 2.0, 0.1, 1.0), Vec(side * 0.3, 0, 0), Vec(0.4, 0.4, 0.4)}};
      std::vector<Robot> unfiltered = robots;
      EXPECT_LT(run(unfiltered, movers, pillar, 14.0, false).min_gap, 0.0);
      const SceneResult r = run(robots, movers, pillar, 16.0);
      print("pinch", r);
      EXPECT_GT(r.infeasible, 0u) << "y0 " << y0 << " side " << side;  // the scene is a pinch
      EXPECT_GT(r.min_gap, 0.0) << "y0 " << y0 << " side " << side;
    }
  }
}

}  // namespace
