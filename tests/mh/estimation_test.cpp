// Tests of the behaviour estimator (mrnav/mh/estimation.hpp): obstacles moved by the simulator's
// own DynamicObstacleSet and sensed by its Sensor (default noise, and a noisy variant), observed
// for 2 s; the fitted hypotheses' probabilities and parameters; rollouts of fitted models against
// the simulator's integration; bounded memory and forgetting.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "mrnav/core/rng.hpp"
#include "mrnav/mh/estimation.hpp"
#include "mrnav/sim/sensing.hpp"
#include "mrnav/sim/world.hpp"

namespace mrnav::mh {
namespace {

using V3 = Eigen::Vector3d;
using B3 = BehaviorModel<double, 3>;
using M3 = MovementModel<double, 3>;
using I3 = InteractionModel<double, 3>;

struct ObservedScene {
  std::vector<sim::DynamicObstacle> obstacles;
  std::vector<V3> robot_positions;  ///< robot 0 is the observer
  std::vector<V3> robot_velocities;
  std::vector<V3> robot_path_velocity;  ///< each robot moves at this constant velocity
};

/// Runs the simulator's obstacles for `duration` s at a 1 ms physics step, senses every 50 ms
/// from robot 0 and feeds the estimator. Returns the simulator's set at the end.
sim::DynamicObstacleSet run(const ObservedScene& sc, double duration, const sim::SensingParams& sp, BehaviorEstimator<double, 3>& est,
                            std::uint64_t seed = 1) {
  sim::DynamicObstacleSet set(sc.obstacles);
  sim::Sensor sensor(sp, sc.robot_positions.size(), Rng(seed));
  std::vector<V3> rp = sc.robot_positions, rv = sc.robot_path_velocity;
  std::vector<sim::RobotKinematics> robots(rp.size());
  sim::SensedScene scene;
  const double dt = 1e-3;
  const int steps = static_cast<int>(std::lround(duration / dt));
  for (int k = 0; k <= steps; ++k) {
    const double t = k * dt;
    if (k % 50 == 0) {
      for (std::size_t r = 0; r < rp.size(); ++r) {
        robots[r].position = rp[r];
        robots[r].velocity = rv[r];
      }
      sensor.sense(0, robots, set, scene);
      for (const auto& o : scene.obstacles)
        est.observe(o.id, t, o.position, o.velocity, o.box.half_extents(), View<V3>(rp), View<V3>(rv));
      est.update(t);
    }
    if (k == steps) break;
    set.step(dt, rp, rv);
    for (std::size_t r = 0; r < rp.size(); ++r) rp[r] += dt * rv[r];
  }
  return set;
}

ObservedScene single(const B3& model, const V3& start, const V3& robot = V3(30, 30, 1), const V3& robot_v = V3::Zero()) {
  ObservedScene sc;
  sim::DynamicObstacle o;
  o.box = AlignedBox<double, 3>::from_center_size(start, V3(0.8, 0.8, 0.8));
  o.behavior = model;
  sc.obstacles.push_back(o);
  sc.robot_positions.push_back(robot);
  sc.robot_path_velocity.push_back(robot_v);
  return sc;
}

sim::SensingParams noisy() {
  sim::SensingParams sp;
  sp.range_m = 100;
  sp.position_noise_std_m = 0.02;
  sp.velocity_noise_std_mps = 0.02;
  return sp;
}
/// The estimator's likelihood noise for a sensor: its velocity noise, with the default floor.
EstimatorParams for_sensor(const sim::SensingParams& sp) {
  EstimatorParams p;
  p.velocity_sigma_mps = std::max(p.velocity_sigma_mps, 1.25 * sp.velocity_noise_std_mps);
  return p;
}
sim::SensingParams exact() {
  sim::SensingParams sp;  // the default noise (none)
  sp.range_m = 100;
  return sp;
}

/// Prints an obstacle's hypotheses (for failure messages).
std::string describe(const BehaviorEstimator<double, 3>& est, std::uint32_t id) {
  std::string r;
  int n = 0;
  const auto* h = est.hypotheses(id, n);
  char buf[256];
  for (int k = 0; k < n; ++k) {
    const auto& m = h[k].model;
    std::snprintf(buf, sizeof buf, "  %s/%s p=%.3f v=(%.2f %.2f) c=(%.2f %.2f) g=(%.2f %.2f) s=%.3f f=%.3f\n",
                  to_string(m.movement.kind), to_string(m.interaction.kind), h[k].probability, m.movement.velocity.x(),
                  m.movement.velocity.y(), m.movement.center.x(), m.movement.center.y(), m.movement.goal.x(),
                  m.movement.goal.y(), m.movement.speed, m.interaction.strength);
    r += buf;
  }
  return r;
}

const BehaviorHypothesis<double, 3>* find(const BehaviorEstimator<double, 3>& est, std::uint32_t id, MovementKind m, InteractionKind i) {
  int n = 0;
  const auto* h = est.hypotheses(id, n);
  for (int k = 0; k < n; ++k)
    if (h[k].model.movement.kind == m && h[k].model.interaction.kind == i) return h + k;
  return nullptr;
}

TEST(BehaviorEstimator, RotatingObstacleAtDefaultNoise) {
  // The paper's obstacles: rotation about a vertical axis at 0.25-0.35 m/s, several radii.
  for (double radius : {1.5, 3.0, 5.0}) {
    for (bool cw : {false, true}) {
      const V3 c(1.0, -2.0, 0.0);
      BehaviorEstimator<double, 3> est;
      run(single(B3(M3::rotation(c, 0.3, cw)), c + V3(radius, 0, 2.0)), 2.0, exact(), est);
      const auto* rot = find(est, 0, MovementKind::Rotation, InteractionKind::None);
      ASSERT_NE(rot, nullptr) << radius;
      EXPECT_GE(rot->probability, 0.9) << radius;
      EXPECT_GE(est.movement_probability(0, MovementKind::Rotation), 0.9);
      EXPECT_LT((rot->model.movement.center.head<2>() - c.head<2>()).norm(), 0.2) << radius;
      EXPECT_NEAR(rot->model.movement.speed, 0.3, 0.01);
      EXPECT_EQ(rot->model.movement.clockwise, cw);
    }
  }
}

TEST(BehaviorEstimator, RotatingObstacleWithSensorNoise) {
  int good = 0, runs = 0;
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    const V3 c(0, 0, 0);
    BehaviorEstimator<double, 3> est(for_sensor(noisy()));
    run(single(B3(M3::rotation(c, 0.3)), V3(2.5, 0, 2.0)), 2.0, noisy(), est, seed);
    const auto* rot = find(est, 0, MovementKind::Rotation, InteractionKind::None);
    ++runs;
    if (rot && rot->probability >= 0.9 && (rot->model.movement.center.head<2>() - c.head<2>()).norm() < 1.0) ++good;
  }
  EXPECT_GE(good, 8) << good << " of " << runs;
}

TEST(BehaviorEstimator, ConstantVelocityObstacle) {
  for (const auto& sp : {exact(), noisy()}) {
    for (std::uint64_t seed = 1; seed <= 5; ++seed) {
      const V3 v(0.25, -0.15, 0.0);
      BehaviorEstimator<double, 3> est(for_sensor(sp));
      run(single(B3(M3::constant_velocity(v)), V3(0, 0, 2)), 2.0, sp, est, seed);
      EXPECT_GE(est.movement_probability(0, MovementKind::ConstantVelocity), 0.9) << seed;
      const auto* cv = find(est, 0, MovementKind::ConstantVelocity, InteractionKind::None);
      ASSERT_NE(cv, nullptr);
      EXPECT_GE(cv->probability, 0.9);
      EXPECT_LT((cv->model.movement.velocity - v).norm(), 0.02);
    }
  }
}

TEST(BehaviorEstimator, StillObstacleIsZero) {
  BehaviorEstimator<double, 3> est(for_sensor(noisy()));
  run(single(B3(M3::zero()), V3(0, 0, 2)), 2.0, noisy(), est);
  EXPECT_GE(est.movement_probability(0, MovementKind::Zero), 0.9);
}

TEST(BehaviorEstimator, RepulsiveObstacleInScriptedScene) {
  // A still obstacle pushed away by a robot that flies past it at 1 m/s, 1 m to the side.
  const B3 truth(M3::zero(), I3::repulsive(0.3, 2.0, 4.0, 2.0));
  ObservedScene sc = single(truth, V3(0, 0, 1), V3(-2.0, -1.0, 1.0), V3(1.0, 0, 0));
  for (const auto& sp : {exact(), noisy()}) {
    BehaviorEstimator<double, 3> est(for_sensor(sp));
    run(sc, 2.0, sp, est);
    const auto* b = est.best(0);
    ASSERT_NE(b, nullptr);
    EXPECT_EQ(b->model.interaction.kind, InteractionKind::Repulsive);
    EXPECT_GE(b->probability, 0.9) << describe(est, 0);
    EXPECT_NEAR(b->model.interaction.strength, 0.3, 0.05);
  }
  // A constant-velocity obstacle pushed by the robot: (constant velocity, repulsive).
  const B3 moving(M3::constant_velocity(V3(0, 0.2, 0)), I3::repulsive(0.3, 2.0, 4.0, 2.0));
  BehaviorEstimator<double, 3> est(for_sensor(noisy()));
  run(single(moving, V3(0, 0, 1), V3(-2.0, -1.0, 1.0), V3(1.0, 0, 0)), 2.0, noisy(), est);
  const auto* b = est.best(0);
  ASSERT_NE(b, nullptr);
  EXPECT_EQ(b->model.movement.kind, MovementKind::ConstantVelocity);
  EXPECT_EQ(b->model.interaction.kind, InteractionKind::Repulsive);
  // The same obstacle with no robot near: no interaction is identified.
  BehaviorEstimator<double, 3> far(for_sensor(noisy()));
  run(single(moving, V3(0, 0, 1)), 2.0, noisy(), far);
  EXPECT_EQ(far.best(0)->model.interaction.kind, InteractionKind::None);
  EXPECT_GE(far.movement_probability(0, MovementKind::ConstantVelocity), 0.9);
}

TEST(BehaviorEstimator, GoalAttractiveOnAStraightLineIsConstantVelocity) {
  // Undisturbed, a goal-attractive obstacle moves straight at constant speed: its velocity rays
  // are parallel and the goal is not identifiable, so it is reported as constant velocity (which
  // predicts the same until it arrives).
  const V3 g(6, 3, 1);
  const B3 truth(M3::goal_attractive(g, 0.4));
  BehaviorEstimator<double, 3> est;
  sim::DynamicObstacleSet set = run(single(truth, V3(0, 0, 1)), 2.0, exact(), est);
  const auto* b = est.best(0);
  ASSERT_NE(b, nullptr);
  EXPECT_EQ(b->model.movement.kind, MovementKind::ConstantVelocity) << describe(est, 0);
  const V3 p0 = set.positions()[0];
  for (int k = 0; k < 3000; ++k) set.step(1e-3);
  EXPECT_LT((b->model.rollout(p0, 3.0, 1e-3) - set.positions()[0]).norm(), 1e-6);
}

TEST(BehaviorEstimator, FittedRolloutsMatchTheSimulator) {
  // The fitted model, rolled out with the simulator's physics step, reproduces the simulator's
  // obstacle over the next 3 s (the planning horizon).
  struct Case {
    B3 model;
    V3 start;
    double tol;
  };
  const std::vector<Case> cases = {
      {B3(M3::rotation(V3(0, 0, 0), 0.3)), V3(3, 0, 2), 0.02},
      {B3(M3::rotation(V3(1, 1, 0), 0.25, true)), V3(1, 3, 2), 0.02},
      {B3(M3::constant_velocity(V3(0.2, 0.1, 0))), V3(0, 0, 2), 1e-9},
  };
  for (const auto& c : cases) {
    BehaviorEstimator<double, 3> est;
    sim::DynamicObstacleSet set = run(single(c.model, c.start), 2.0, exact(), est);
    const auto* b = est.best(0);
    ASSERT_NE(b, nullptr);
    ASSERT_EQ(b->model.movement.kind, c.model.movement.kind);
    const V3 p0 = set.positions()[0];
    for (int k = 0; k < 3000; ++k) set.step(1e-3);
    const V3 predicted = b->model.rollout(p0, 3.0, 1e-3);
    EXPECT_LT((predicted - set.positions()[0]).norm(), c.tol) << to_string(c.model.movement.kind);
    // With the true model the rollout is the simulator's integration exactly.
    EXPECT_EQ(c.model.rollout(p0, 3.0, 1e-3), set.positions()[0]);
  }
  // An interactive model: the rollout with the robot's path reproduces the simulator's
  // interactive step exactly.
  const B3 rep(M3::constant_velocity(V3(0, 0.2, 0)), I3::repulsive(0.3, 2.0, 4.0, 2.0));
  ObservedScene sc = single(rep, V3(0, 0, 1), V3(-2, -1, 1), V3(1, 0, 0));
  sim::DynamicObstacleSet set(sc.obstacles);
  std::vector<V3> rp = sc.robot_positions, rv = sc.robot_path_velocity;
  for (int k = 0; k < 3000; ++k) {
    set.step(1e-3, rp, rv);
    rp[0] += 1e-3 * rv[0];
  }
  const V3 r0 = sc.robot_positions[0], vel = sc.robot_path_velocity[0];
  const V3 p = rep.rollout(sc.obstacles[0].box.center(), 3.0, 1e-3, [&](double t, V3& robot_p, V3& robot_v) {
    robot_p = r0;
    for (int k = 0; k < static_cast<int>(std::lround(t / 1e-3)); ++k) robot_p += 1e-3 * vel;
    robot_v = vel;
  });
  EXPECT_LT((p - set.positions()[0]).norm(), 1e-12);
}

TEST(BehaviorEstimator, MemoryIsBoundedAndOldObstaclesAreForgotten) {
  EstimatorParams p;
  BehaviorEstimator<double, 3> est(p);
  const V3 nan = V3::Constant(std::nan(""));
  for (int k = 0; k < 20000; ++k) {
    const double t = 0.01 * k;
    // Obstacle 1 always seen; obstacle 2 only during the first 10 s.
    est.observe(1, t, V3(0.1 * t, 0, 1), V3(0.1, 0, 0), V3::Constant(0.4), nan, nan);
    if (t < 10) est.observe(2, t, V3(0, 0, 1), V3::Zero(), V3::Constant(0.4), nan, nan);
    if (k % 20 == 0) est.update(t);
  }
  EXPECT_EQ(est.size(), 1u);
  std::vector<PredictedObstacle<double, 3>> out;
  est.predictions(200.0, out);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].id, 1u);
  double sum = 0;
  for (int h = 0; h < out[0].num_hypotheses; ++h) sum += out[0].hypotheses[static_cast<std::size_t>(h)].probability;
  EXPECT_NEAR(sum, 1.0, 1e-12);
}

TEST(BehaviorEstimator, DeterministicAndFieldsDescribed) {
  auto once = [] {
    BehaviorEstimator<double, 3> est(for_sensor(noisy()));
    run(single(B3(M3::rotation(V3(0, 0, 0), 0.3)), V3(2.5, 0, 2.0)), 2.0, noisy(), est, 7);
    std::vector<PredictedObstacle<double, 3>> out;
    est.predictions(2.0, out);
    return out;
  };
  const auto a = once(), b = once();
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a[i].num_hypotheses, b[i].num_hypotheses);
    for (int h = 0; h < a[i].num_hypotheses; ++h) {
      EXPECT_EQ(a[i].hypotheses[static_cast<std::size_t>(h)].probability, b[i].hypotheses[static_cast<std::size_t>(h)].probability);
      EXPECT_EQ(a[i].hypotheses[static_cast<std::size_t>(h)].model, b[i].hypotheses[static_cast<std::size_t>(h)].model);
    }
  }
  EXPECT_NO_THROW(check_fields(EstimatorParams{}, "mh.estimation"));
  EstimatorParams bad;
  bad.max_rotation_radius_m = 0.1;
  EXPECT_THROW((BehaviorEstimator<double, 3>(bad)), std::exception);
  EXPECT_NE(fields_markdown(EstimatorParams{}, "mh.estimation").find("velocity_sigma_mps"), std::string::npos);
  BehaviorEstimator<double, 2> planar;  // the 2-D instantiation works too
  planar.observe(3, 0.0, Eigen::Vector2d(1, 0), Eigen::Vector2d(0, 0.3), Eigen::Vector2d(0.4, 0.4), Eigen::Vector2d::Constant(std::nan("")),
                 Eigen::Vector2d::Constant(std::nan("")));
  planar.update(0.0);
  EXPECT_EQ(planar.size(), 1u);
}

}  // namespace
}  // namespace mrnav::mh
