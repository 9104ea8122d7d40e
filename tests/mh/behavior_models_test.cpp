// Tests of the behaviour models (mrnav/mh/behavior_models.hpp): movement and interaction models
// against their definitions, seeded property tests, rollouts against closed forms and against a
// hand-written Euler loop.
#include <gtest/gtest.h>

#include <cmath>

#include "mrnav/core/rng.hpp"
#include "mrnav/mh/behavior_models.hpp"

namespace mrnav::mh {
namespace {

using V3 = Eigen::Vector3d;
using V2 = Eigen::Vector2d;
using B3 = BehaviorModel<double, 3>;
using B2 = BehaviorModel<double, 2>;
using M3 = MovementModel<double, 3>;
using M2 = MovementModel<double, 2>;
using I3 = InteractionModel<double, 3>;

V3 random_point(Rng& r, double a) { return V3(r.uniform(-a, a), r.uniform(-a, a), r.uniform(-a, a)); }

TEST(BehaviorModels, ZeroAndConstantVelocity) {
  const B3 zero(M3::zero());
  EXPECT_EQ(zero.velocity(V3(1, 2, 3)), V3::Zero());
  EXPECT_FALSE(zero.interactive());
  const V3 v(0.3, -0.1, 0.05);
  const B3 cv(M3::constant_velocity(v));
  Rng r(1);
  for (int k = 0; k < 1000; ++k) EXPECT_EQ(cv.velocity(random_point(r, 20)), v);
  // Constant velocity: Euler is exact up to rounding.
  const V3 p0(1, 2, 3);
  EXPECT_LT((cv.rollout(p0, 7.3, 0.01) - (p0 + 7.3 * v)).norm(), 1e-12);
  EXPECT_LT((cv.rollout(p0, 7.3, 0.3) - (p0 + 7.3 * v)).norm(), 1e-12);  // with a remainder step
  EXPECT_EQ(cv.rollout(p0, 0.0), p0);
}

TEST(BehaviorModels, RotationIsTangentWithConstantSpeed3D) {
  Rng r(2);
  for (int k = 0; k < 5000; ++k) {
    const V3 c = random_point(r, 5);
    const double s = r.uniform(0.0, 2.0);
    const bool cw = r.bernoulli(0.5);
    const B3 m(M3::rotation(c, s, cw));
    const V3 p = random_point(r, 20);
    const V3 v = m.velocity(p);
    V3 radial = p - c;
    radial.z() = 0;
    if (radial.norm() < 1e-9) continue;
    EXPECT_NEAR(v.norm(), s, 1e-12);
    EXPECT_EQ(v.z(), 0.0);
    EXPECT_NEAR(v.dot(radial), 0.0, 1e-12 * radial.norm());
    // Counter-clockwise seen from +z: (radial x v).z > 0.
    const double turn = radial.cross(v).z();
    if (s > 1e-6) {
      EXPECT_EQ(turn > 0, !cw);
    }
  }
  // On the axis: no direction, zero velocity.
  EXPECT_EQ(B3(M3::rotation(V3(1, 1, 0), 0.3)).velocity(V3(1, 1, 4)), V3::Zero());
}

TEST(BehaviorModels, RotationIsTangentWithConstantSpeed2D) {
  Rng r(3);
  for (int k = 0; k < 5000; ++k) {
    const V2 c(r.uniform(-5, 5), r.uniform(-5, 5));
    const double s = r.uniform(0.1, 2.0);
    const bool cw = r.bernoulli(0.5);
    const B2 m(M2::rotation(c, s, cw));
    const V2 p(r.uniform(-20, 20), r.uniform(-20, 20));
    const V2 v = m.velocity(p);
    const V2 radial = p - c;
    EXPECT_NEAR(v.norm(), s, 1e-12);
    EXPECT_NEAR(v.dot(radial), 0.0, 1e-12 * radial.norm());
    EXPECT_EQ(radial.x() * v.y() - radial.y() * v.x() > 0, !cw);
  }
}

/// Closed-form position on a circle about the vertical axis through c at constant speed s.
V3 circle(const V3& c, const V3& p0, double s, bool cw, double t) {
  const V3 d = p0 - c;
  const double r = std::hypot(d.x(), d.y());
  const double th = (cw ? -1 : 1) * s * t / r;
  return V3(c.x() + std::cos(th) * d.x() - std::sin(th) * d.y(), c.y() + std::sin(th) * d.x() + std::cos(th) * d.y(),
            p0.z());
}

TEST(BehaviorModels, RotationRolloutMatchesClosedFormAndKeepsRadius) {
  Rng r(4);
  for (int k = 0; k < 10; ++k) {
    const V3 c(r.uniform(-2, 2), r.uniform(-2, 2), 0);
    const V3 p0 = c + V3(r.uniform(2, 14), 0, r.uniform(0.5, 5.5));
    const double s = r.uniform(0.25, 0.35);
    const bool cw = r.bernoulli(0.5);
    const B3 m(M3::rotation(c, s, cw));
    const double T = 10.0, dt = 1e-3;
    const V3 p = m.rollout(p0, T, dt);
    const V3 exact = circle(c, p0, s, cw, T);
    // Euler on a circle: r^2 grows by (s dt)^2 per step; the position error is O(dt).
    EXPECT_LT((p - exact).norm(), 1e-3) << k;
    const double r0 = std::hypot(p0.x() - c.x(), p0.y() - c.y());
    const double r1 = std::hypot(p.x() - c.x(), p.y() - c.y());
    const double growth = std::sqrt(r0 * r0 + (T / dt) * (s * dt) * (s * dt)) - r0;
    EXPECT_NEAR(r1 - r0, growth, 1e-9);
    EXPECT_EQ(p.z(), p0.z());
  }
}

TEST(BehaviorModels, RolloutConvergesToClosedFormWithTheStep) {
  const V3 c(0, 0, 0), p0(3, 1, 2);
  const B3 m(M3::rotation(c, 0.3));
  const V3 exact = circle(c, p0, 0.3, false, 10.0);
  const double e1 = (m.rollout(p0, 10.0, 0.01) - exact).norm();
  const double e2 = (m.rollout(p0, 10.0, 0.001) - exact).norm();
  EXPECT_LT(e2, e1 / 5);  // first order
}

TEST(BehaviorModels, GoalAttractive) {
  const V3 g(4, -2, 3);
  const B3 m(M3::goal_attractive(g, 0.5));
  Rng r(5);
  for (int k = 0; k < 1000; ++k) {
    const V3 p = random_point(r, 10);
    const V3 v = m.velocity(p);
    EXPECT_NEAR(v.norm(), 0.5, 1e-12);
    EXPECT_NEAR(v.normalized().dot((g - p).normalized()), 1.0, 1e-12);
  }
  EXPECT_EQ(m.velocity(g), V3::Zero());
  // Reaches the goal and chatters at most one step's length around it.
  const V3 p = m.rollout(V3(0, 0, 0), 30.0, 0.01);
  EXPECT_LE((p - g).norm(), 0.5 * 0.01 + 1e-12);
  // With a slowdown radius the speed falls linearly and the rollout settles on the goal.
  const B3 soft(M3::goal_attractive(g, 0.5, 1.0));
  EXPECT_NEAR(soft.velocity(g + V3(0.5, 0, 0)).norm(), 0.25, 1e-12);
  EXPECT_NEAR(soft.velocity(g + V3(3, 0, 0)).norm(), 0.5, 1e-12);
  EXPECT_LT((soft.rollout(V3(0, 0, 0), 60.0, 0.01) - g).norm(), 1e-6);
}

TEST(BehaviorModels, RepulsiveInteraction) {
  const V3 vd(0.2, 0, 0);
  const I3 none = I3::none();
  EXPECT_EQ(none.velocity(V3(1, 1, 1), vd, V3(1.5, 1, 1), V3(1, 0, 0)), vd);
  const I3 rep = I3::repulsive(0.8, 2.0, 3.0, 1.5);
  Rng r(6);
  for (int k = 0; k < 2000; ++k) {
    const V3 p = random_point(r, 5), rp = random_point(r, 5);
    const V3 v = rep.velocity(p, vd, rp, V3::Zero());
    const V3 push = v - vd;
    const double d = (p - rp).norm();
    if (d > 3.0) {
      EXPECT_EQ(push, V3::Zero());
      continue;
    }
    EXPECT_NEAR(push.norm(), std::min(0.8 / (d * d), 1.5), 1e-12);
    EXPECT_GT(push.dot(p - rp), 0.0);  // away from the robot
    EXPECT_NEAR(push.normalized().dot((p - rp).normalized()), 1.0, 1e-12);
  }
  EXPECT_EQ(rep.velocity(V3(1, 1, 1), vd, V3(1, 1, 1), V3::Zero()), vd);  // coincident
  const B3 b(M3::constant_velocity(vd), rep);
  EXPECT_TRUE(b.interactive());
  EXPECT_EQ(b.velocity(V3(0, 0, 0)), vd);  // no robot
}

TEST(BehaviorModels, InteractiveRolloutMatchesHandWrittenEuler) {
  const B3 b(M3::goal_attractive(V3(10, 0, 1), 0.4), I3::repulsive(0.5, 2.0, 4.0, 1.0));
  // The robot moves along a line at 0.5 m/s.
  auto robot = [](double t, V3& rp, V3& rv) {
    rv = V3(0, 0.5, 0);
    rp = V3(3, -2, 1) + t * rv;
  };
  const double dt = 0.01, T = 8.005;
  V3 p(0, 0, 1);
  int n = 0;
  for (; (n + 1) * dt <= T + 1e-12; ++n) {
    V3 rp, rv;
    robot(n * dt, rp, rv);
    p = b.step(p, dt, rp, rv);
  }
  V3 rp, rv;
  robot(n * dt, rp, rv);
  p = b.step(p, T - n * dt, rp, rv);
  const V3 q = b.rollout(V3(0, 0, 1), T, dt, robot);
  EXPECT_LT((p - q).norm(), 1e-12);
  // The robot's presence changes the outcome.
  EXPECT_GT((q - b.rollout(V3(0, 0, 1), T, dt)).norm(), 1e-3);
  // A NaN robot position means "no robot".
  const V3 q2 = b.rollout(V3(0, 0, 1), T, dt, [](double, V3& a, V3& c) {
    a.setConstant(std::nan(""));
    c.setZero();
  });
  EXPECT_EQ(q2, b.rollout(V3(0, 0, 1), T, dt));
}

TEST(BehaviorModels, CheapValueTypes) {
  // Plain values: no heap, no virtual calls, a few cache lines at most.
  static_assert(std::is_copy_constructible_v<B3> && !std::is_polymorphic_v<B3>, "plain value");
  static_assert(sizeof(B3) <= 160 && sizeof(B2) <= 160, "cheap to copy");
  const B3 a(M3::rotation(V3(0, 0, 0), 0.3, true));
  B3 b = a;
  EXPECT_EQ(a, b);
  b.movement.speed = 0.31;
  EXPECT_NE(a, b);
  EXPECT_STREQ(to_string(MovementKind::Rotation), "rotation");
  EXPECT_STREQ(to_string(InteractionKind::Repulsive), "repulsive");
}

}  // namespace
}  // namespace mrnav::mh
