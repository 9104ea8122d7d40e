// Property tests of sh::SafetyFilter on seeded random scenes: rows and bounds hold or a fallback
// is reported, a safe desired acceleration comes back bit-exact, the QP solution is the oracle's
// minimiser, counters add up, static box selection, and backends agree.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <vector>

#include "mrnav/core/rng.hpp"
#include "mrnav/qp/dual_active_set.hpp"
#include "mrnav/qp/enumeration.hpp"
#include "mrnav/qp/nlopt_slsqp.hpp"
#include "mrnav/sh/safety_filter.hpp"
#include "support/random.hpp"

namespace {

using mrnav::Rng;
using Vec = Eigen::Vector3d;
using Box = mrnav::AlignedBox<double, 3>;
using Agent = mrnav::sh::Agent<double, 3>;
using Filter = mrnav::sh::SafetyFilter<double, 3>;
using Input = mrnav::sh::SafetyFilterInput<double, 3>;
using mrnav::sh::Outcome;
using mrnav::sh::RowKind;


struct Scene {
  std::vector<Agent> teammates, dynamics;
  std::vector<Box> statics;
  Input in;
  void bind() {
    in.teammates = teammates;
    in.dynamic_obstacles = dynamics;
    in.static_boxes = statics;
  }
};

// Ego near the origin, agents and boxes within a few metres, mostly outside the margin.
Scene random_scene(Rng& rng, double spread = 4.0) {
  Scene s;
  s.in.position = mrnav::test::random_vector<3>(rng, -0.5, 0.5);
  s.in.velocity = mrnav::test::random_vector<3>(rng, -2.0, 2.0);
  s.in.half_extents = Vec(0.25, 0.25, 0.15);
  s.in.desired_acceleration = mrnav::test::random_vector<3>(rng, -5.0, 5.0);
  const int nt = static_cast<int>(rng.uniform_int(0, 8));
  const int nd = static_cast<int>(rng.uniform_int(0, 10));
  const int ns = static_cast<int>(rng.uniform_int(0, 24));
  // Mostly clear of the ego box; sometimes within the margin D_s (undefined rows).
  auto place = [&](const Vec& half_extents) {
    const double half = half_extents.maxCoeff();
    const double clearance = rng.bernoulli(0.005) ? rng.uniform(0.0, 0.13) : 0.5;
    Vec p;
    do {
      p = mrnav::test::random_vector<3>(rng, -spread, spread);
      if (clearance < 0.5) {  // just outside the ego box along one axis
        const int k = static_cast<int>(rng.uniform_int(0, 2));
        p = s.in.position + mrnav::test::random_vector<3>(rng, -0.2, 0.2);
        p[k] = s.in.position[k] + (rng.bernoulli(0.5) ? 1 : -1) * (half_extents[k] + s.in.half_extents[k] + clearance);
        return p;
      }
    } while ((p - s.in.position).lpNorm<Eigen::Infinity>() < half + 0.5 + 0.25);
    return p;
  };
  for (int j = 0; j < nt; ++j) {
    Agent a;
    a.half_extents = s.in.half_extents;
    a.position = place(a.half_extents);
    a.velocity = mrnav::test::random_vector<3>(rng, -2.0, 2.0);
    a.max_accel = rng.bernoulli(0.85) ? rng.uniform(2.0, 4.0) : 0.0;
    s.teammates.push_back(a);
  }
  for (int j = 0; j < nd; ++j) {
    Agent a;
    a.half_extents = mrnav::test::random_vector<3>(rng, 0.2, 0.6);
    a.position = place(a.half_extents);
    a.velocity = mrnav::test::random_vector<3>(rng, -0.5, 0.5);
    a.max_accel = rng.bernoulli(0.3) ? rng.uniform(0.0, 0.5) : 0.0;
    s.dynamics.push_back(a);
  }
  for (int j = 0; j < ns; ++j) {
    const Vec half = mrnav::test::random_vector<3>(rng, 0.05, 0.5);
    const Vec c = place(half);
    s.statics.push_back(Box(c - half, c + half));
  }
  s.bind();
  return s;
}

double max_abs(const Vec& u) { return u.lpNorm<Eigen::Infinity>(); }

TEST(SafetyFilter, RowsAndBoundsHoldOrFallbackReported) {
  Rng rng = Rng(101).stream("sh_filter_property");
  mrnav::sh::SafetyFilterParams params;
  Filter f(params);
  const double tol = params.row_tolerance_mps2;
  int counts[6] = {0, 0, 0, 0, 0, 0};
  for (int c = 0; c < 20000; ++c) {
    const Scene s = random_scene(rng);
    const auto out = f.filter(s.in);
    ++counts[static_cast<int>(out.outcome)];
    const Vec& u = out.safe_acceleration;
    ASSERT_TRUE(u.allFinite());
    EXPECT_LE(max_abs(u), params.max_accel_mps2 + tol) << "case " << c;
    ASSERT_EQ(out.rows, static_cast<int>(f.rows().size()));
    double worst_hard = 0.0, worst_all = 0.0;
    for (const auto& r : f.rows()) {
      const double v = r.a.dot(u) - r.rhs;
      worst_all = std::max(worst_all, v);
      if (r.kind != RowKind::Teammate) worst_hard = std::max(worst_hard, v);
    }
    EXPECT_DOUBLE_EQ(out.max_row_violation, worst_all);
    switch (out.outcome) {
      case Outcome::Unchanged:
        EXPECT_EQ(u, s.in.desired_acceleration);
        EXPECT_LE(worst_all, 0.0);
        break;
      case Outcome::Modified:
        EXPECT_LE(worst_all, tol) << "case " << c;
        break;
      case Outcome::SoftenedTeammates:
      case Outcome::Recovering:  // hard or soft QP with recovery rows
        EXPECT_LE(worst_hard, tol) << "case " << c;
        break;
      case Outcome::Braking:
      case Outcome::LeastViolation:
        break;  // reported fallbacks (within the bounds, checked above)
    }
  }
  const auto& k = f.counters();
  EXPECT_EQ(k.calls, 20000u);
  EXPECT_EQ(k.interventions, static_cast<std::uint64_t>(counts[1] + counts[2] + counts[3] + counts[4] + counts[5]));
  EXPECT_EQ(k.softened, static_cast<std::uint64_t>(counts[2]));
  EXPECT_EQ(k.recovering, static_cast<std::uint64_t>(counts[3]));
  EXPECT_EQ(k.braking, static_cast<std::uint64_t>(counts[4]));
  EXPECT_EQ(k.least_violation, static_cast<std::uint64_t>(counts[5]));
  EXPECT_EQ(k.fallbacks(), k.softened + k.recovering + k.least_violation + k.braking);
  EXPECT_GE(k.infeasible, k.softened);
  // The random scenes exercise every branch.
  // every branch but braking, which the least-violation fallback replaces (braking stays for
  // invalid input and for the fallback switched off: UndefinedRowRecovers).
  for (int o = 0; o < 6; ++o) {
    if (static_cast<Outcome>(o) == Outcome::Braking) continue;
    EXPECT_GT(counts[o], 20) << mrnav::sh::to_string(static_cast<Outcome>(o));
  }
  std::printf("outcomes: unchanged %d modified %d softened %d recovering %d least_violation %d braking %d (undefined %llu)\n",
              counts[0], counts[1], counts[2], counts[3], counts[5], counts[4], static_cast<unsigned long long>(k.undefined));
}

TEST(SafetyFilter, SafeDesiredAccelerationIsReturnedBitExact) {
  Rng rng = Rng(102).stream("sh_filter_unchanged");
  Filter f;
  int checked = 0;
  for (int c = 0; c < 40000 && checked < 10000; ++c) {
    Scene s = random_scene(rng);
    f.filter(s.in);  // builds the rows for this state
    // Look for a desired acceleration that meets every row and bound.
    bool found = false;
    for (int t = 0; t < 40 && !found; ++t) {
      const Vec u = mrnav::test::random_vector<3>(rng, -3.0, 3.0);
      bool ok = true;
      for (const auto& r : f.rows()) ok = ok && r.a.dot(u) <= r.rhs;
      if (ok) {
        s.in.desired_acceleration = u;
        found = true;
      }
    }
    if (!found) continue;
    const auto out = f.filter(s.in);
    EXPECT_EQ(out.outcome, Outcome::Unchanged) << "case " << c;
    // Bit-exact: compare the representation, not just the value.
    for (int k = 0; k < 3; ++k)
      EXPECT_EQ(std::memcmp(&out.safe_acceleration[k], &s.in.desired_acceleration[k], sizeof(double)), 0);
    ++checked;
  }
  EXPECT_GE(checked, 10000);
}

TEST(SafetyFilter, ModifiedIsTheMinimiserOfTheQp) {
  Rng rng = Rng(103).stream("sh_filter_oracle");
  Filter f;
  int checked = 0;
  for (int c = 0; c < 40000 && checked < 3000; ++c) {
    const Scene s = random_scene(rng, 3.0);
    const auto out = f.filter(s.in);
    if (out.outcome != Outcome::Modified) continue;
    const int m = out.rows;
    if (m > 10) continue;  // keeps the oracle cheap (rows + 6 bounds <= 24 is its limit)
    mrnav::qp::Problem p;
    p.H = Eigen::MatrixXd::Identity(3, 3);
    p.g = -s.in.desired_acceleration;
    p.A_in.resize(m, 3);
    p.b_in.resize(m);
    for (int i = 0; i < m; ++i) {
      p.A_in.row(i) = f.rows()[i].a.transpose();
      p.b_in[i] = f.rows()[i].rhs;
    }
    p.lb = Vec::Constant(-f.params().max_accel_mps2);
    p.ub = Vec::Constant(f.params().max_accel_mps2);
    const auto oracle = mrnav::qp::solve_by_enumeration(p);
    ASSERT_EQ(oracle.status, mrnav::qp::Status::Optimal) << "case " << c;
    EXPECT_LE((oracle.x - out.safe_acceleration).lpNorm<Eigen::Infinity>(), 1e-7) << "case " << c;
    ++checked;
  }
  EXPECT_GE(checked, 3000);
}

TEST(SafetyFilter, BackendsAgree) {
  // The project's Goldfarb–Idnani backend behind the same filter gives the same accelerations.
  Rng rng = Rng(104).stream("sh_filter_backends");
  mrnav::qp::DualActiveSetSolver das;
  Filter ours, theirs({}, &das);
  EXPECT_STREQ(ours.solver_name(), "sh_small_qp");
  EXPECT_STREQ(theirs.solver_name(), "dual_active_set");
  int compared = 0;
  for (int c = 0; c < 5000; ++c) {
    const Scene s = random_scene(rng);
    const auto a = ours.filter(s.in);
    const auto b = theirs.filter(s.in);
    if (a.outcome == Outcome::Modified && b.outcome == Outcome::Modified) {
      EXPECT_LE((a.safe_acceleration - b.safe_acceleration).lpNorm<Eigen::Infinity>(), 1e-6) << "case " << c;
      ++compared;
    }
  }
  EXPECT_GT(compared, 1000);
}

TEST(SafetyFilter, NloptBackendAgreesWhereItSucceeds) {
  // NLopt SLSQP (the DESIGN §6.4 baseline) behind the filter: where both return the hard QP's
  // solution they agree to SLSQP's accuracy; a failed or rejected SLSQP solve becomes a counted
  // fallback, never an unchecked acceleration.
  Rng rng = Rng(105).stream("sh_filter_nlopt");
  mrnav::qp::NloptSlsqpSolver slsqp;
  Filter ours, theirs({}, &slsqp);
  int compared = 0;
  for (int c = 0; c < 2000; ++c) {
    const Scene s = random_scene(rng);
    const auto a = ours.filter(s.in);
    const auto b = theirs.filter(s.in);
    EXPECT_LE(b.safe_acceleration.lpNorm<Eigen::Infinity>(), theirs.params().max_accel_mps2 + 1e-6);
    if (b.outcome == Outcome::Modified) {
      EXPECT_LE(b.max_row_violation, theirs.params().row_tolerance_mps2);
    }
    if (a.outcome == Outcome::Modified && b.outcome == Outcome::Modified) {
      EXPECT_LE((a.safe_acceleration - b.safe_acceleration).lpNorm<Eigen::Infinity>(), 1e-4) << "case " << c;
      ++compared;
    }
  }
  EXPECT_GT(compared, 500);
  std::printf("nlopt backend: compared %d, rejected %llu, infeasible %llu (built-in: infeasible %llu)\n", compared,
              static_cast<unsigned long long>(theirs.counters().rejected),
              static_cast<unsigned long long>(theirs.counters().infeasible),
              static_cast<unsigned long long>(ours.counters().infeasible));
}

TEST(SafetyFilter, StaticBoxSelectionKeepsTheKNearestInRange) {
  mrnav::sh::SafetyFilterParams params;
  params.max_static_boxes = 4;
  Filter f(params);
  Scene s;
  s.in.half_extents = Vec(0.25, 0.25, 0.15);
  s.in.velocity = Vec(1.0, 0, 0);
  const double radius = mrnav::sh::influence_radius(params, 1.0);
  // Ten unit-ish boxes along +y at increasing distance; only those in range, nearest first.
  for (int j = 0; j < 10; ++j) {
    const double gap = 0.3 + 0.1 * j;  // distance from the ego box to box j
    const double y0 = 0.25 + gap;
    s.statics.push_back(Box(Vec(-0.2, y0, -0.2), Vec(0.2, y0 + 0.4, 0.2)));
  }
  std::swap(s.statics[1], s.statics[7]);  // selection must not depend on the input order
  s.bind();
  f.filter(s.in);
  ASSERT_EQ(f.rows().size(), 4u);
  std::vector<int> expected = {0, 7, 2, 3};  // indices after the swap
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(f.rows()[i].source, expected[i]);
    EXPECT_EQ(f.rows()[i].kind, RowKind::StaticObstacle);
    EXPECT_LE(f.rows()[i].distance, radius);
  }
  // At rest and without the extra margin the radius (D_s) is below the nearest gap: no rows.
  params.static_influence_margin_m = 0.0;
  params.max_static_boxes = 16;
  Filter g(params);
  s.in.velocity.setZero();
  s.statics.erase(s.statics.begin(), s.statics.begin() + 1);
  s.bind();
  g.filter(s.in);
  EXPECT_TRUE(g.rows().empty());
}

TEST(SafetyFilter, TeammateShareAndObstacleResponsibility) {
  // Same geometry three ways: a cooperating teammate with α_j = α takes half the row's rhs, an
  // unknown-α teammate and a constant-velocity obstacle take the full row with the ego's α.
  mrnav::sh::SafetyFilterParams params;
  const double a = params.max_accel_mps2, g = params.gamma, ds = mrnav::sh::safety_distance(params);
  Filter f(params);
  Scene s;
  s.in.half_extents = Vec(0.25, 0.25, 0.15);
  s.in.velocity = Vec(1.0, 0, 0);
  Agent other;
  other.position = Vec(2.0, 0, 0);
  other.half_extents = s.in.half_extents;
  other.velocity = Vec(-1.0, 0, 0);
  other.max_accel = a;
  s.teammates = {other};
  other.max_accel = 0;
  s.teammates.push_back(other);
  s.dynamics = {other};
  s.bind();
  f.filter(s.in);
  ASSERT_EQ(f.rows().size(), 3u);
  const double d = 2.0 - 0.5, ddot = -2.0;
  auto rhs = [&](double alpha) {
    const double root = std::sqrt(2 * alpha * (d - ds)), h = root + ddot;
    return g * h * h * h + alpha * ddot / root;
  };
  EXPECT_NEAR(f.rows()[0].rhs, 0.5 * rhs(2 * a), 1e-12);
  EXPECT_NEAR(f.rows()[1].rhs, rhs(a), 1e-12);
  EXPECT_NEAR(f.rows()[2].rhs, rhs(a), 1e-12);
  for (const auto& r : f.rows()) EXPECT_TRUE(r.a.isApprox(Vec(1, 0, 0)));  // −n, n = −x̂
}

TEST(SafetyFilter, WorkspaceFacesInReachAreObstacles) {
  // Diving at the ground at 3 m/s from 1 m up, in a 20 m wide workspace: the ground is the only
  // face in reach; its row is the one a static slab under the workspace would give, and the
  // filter pulls up. Without a workspace nothing holds the dive.
  Filter f;
  Scene s;
  s.in.position = Vec(0, 0, 1.0);
  s.in.half_extents = Vec(0.25, 0.25, 0.15);
  s.in.velocity = Vec(0.5, 0, -3.0);
  s.in.desired_acceleration = Vec(0, 0, -2.0);
  s.bind();
  const auto free_fall = f.filter(s.in);
  EXPECT_TRUE(f.rows().empty());
  EXPECT_EQ(free_fall.safe_acceleration.z(), -2.0);

  s.in.workspace = Box(Vec(-10, -10, 0), Vec(10, 10, 6));
  const auto held = f.filter(s.in);
  ASSERT_EQ(f.rows().size(), 1u);
  EXPECT_EQ(f.rows()[0].kind, RowKind::Workspace);
  EXPECT_EQ(f.rows()[0].source, 4);  // min along z
  EXPECT_TRUE(f.rows()[0].a.isApprox(Vec(0, 0, -1)));
  EXPECT_GT(held.safe_acceleration.z(), 0.0);

  // The same row as the ground given as a static box under the workspace.
  const double workspace_rhs = f.rows()[0].rhs;
  s.in.workspace = Box::empty();
  s.statics = {Box(Vec(-40, -40, -40), Vec(40, 40, 0))};
  s.bind();
  f.filter(s.in);
  ASSERT_EQ(f.rows().size(), 1u);
  EXPECT_NEAR(f.rows()[0].rhs, workspace_rhs, 1e-9);
  s.statics.clear();
  s.bind();
  s.in.workspace = Box(Vec(-10, -10, 0), Vec(10, 10, 6));

  // In the middle of the workspace, far from every face, no row.
  s.in.position = Vec(0, 0, 3.0);
  s.in.velocity = Vec(0.5, 0, 0);
  f.filter(s.in);
  EXPECT_TRUE(f.rows().empty());
}

TEST(SafetyFilter, LeanRowsKeepTheTiltedBodyOutOfABoxAbove) {
  // A box 9 cm above the ego's level box, over all of it, and a desired acceleration of 6 m/s²
  // sideways. The body tilts towards its acceleration: its corners rise (|a_x| h_x + |a_y| h_y)/(g + a_z)
  // to first order. With the lean rows, that stays within the gap less 1 cm; without them the
  // filter passes nearly 3 m/s² on both axes, 0.15 m of rise.
  Scene s;
  s.in.position = Vec(0, 0, 0.46);
  s.in.half_extents = Vec(0.25, 0.25, 0.15);
  s.in.velocity = Vec::Zero();
  s.in.desired_acceleration = Vec(-5.6, 2.7, -0.1);
  s.statics = {Box(Vec(-0.8, -0.7, 0.70), Vec(0.9, 0.8, 1.5))};
  s.bind();
  auto rise = [&](const Vec& u) { return (std::abs(u.x()) * 0.25 + std::abs(u.y()) * 0.25) / (9.81 + u.z()); };

  mrnav::sh::SafetyFilterParams params;
  params.lean_rows = false;
  Filter level(params);
  const Vec u_level = level.filter(s.in).safe_acceleration;
  EXPECT_EQ(level.rows().size(), 1u);
  EXPECT_GT(rise(u_level), 0.1);

  Filter leaning;
  const auto out = leaning.filter(s.in);
  int lean = 0;
  for (const auto& r : leaning.rows()) lean += r.kind == RowKind::Lean;
  EXPECT_EQ(lean, 4);
  EXPECT_LE(rise(out.safe_acceleration), 0.09 - 0.01 + 1e-6);
  EXPECT_LT(out.safe_acceleration.z(), 0.0);  // the recovery row still draws it down
  EXPECT_LT(out.safe_acceleration.x(), -1.0);  // and it still moves the way it was asked to

  // Half a metre below the box the lean cannot reach it within the bounds: no lean row.
  s.in.position.z() = 0.70 - 0.15 - 0.5;
  leaning.filter(s.in);
  for (const auto& r : leaning.rows()) EXPECT_NE(r.kind, RowKind::Lean);
}

TEST(SafetyFilter, UndefinedRowRecovers) {
  Filter f;  // recover_inside_margin = true
  Scene s;
  s.in.half_extents = Vec(0.25, 0.25, 0.15);
  s.in.desired_acceleration = Vec(1.0, 0, 0);
  s.statics = {Box(Vec(0.3, -1, -1), Vec(1.0, 1, 1))};  // 0.05 m from the ego box < D_s
  s.bind();
  // At rest inside the margin: pushed out at k_p (D_s − d), not frozen.
  auto out = f.filter(s.in);
  EXPECT_EQ(out.outcome, Outcome::Recovering);
  EXPECT_EQ(out.undefined_rows, 1);
  const double push = f.params().recovery_gain_pos * (f.safety_distance_m() - 0.05);
  EXPECT_NEAR(out.safe_acceleration.x(), -push, 1e-9);
  EXPECT_TRUE(f.rows()[0].recovery);
  // Closing at 2 m/s inside the margin: the row asks for k_v·2 + push > α, no QP can meet it;
  // the least-violation fallback pushes away at the full bound (the row's direction; the escape
  // may aim the free axes along the wall).
  s.in.velocity = Vec(2.0, 0.0, 0.0);
  out = f.filter(s.in);
  EXPECT_EQ(out.outcome, Outcome::LeastViolation);
  EXPECT_NEAR(out.safe_acceleration.x(), -f.params().max_accel_mps2, 1e-6);
  EXPECT_EQ(f.counters().recovering, 1u);
  EXPECT_EQ(f.counters().least_violation, 1u);
  EXPECT_EQ(f.counters().undefined, 2u);
  // With that fallback off (DESIGN §6.3 as written): full braking.
  mrnav::sh::SafetyFilterParams p;
  p.least_violation_fallback = false;
  Filter g(p);
  out = g.filter(s.in);
  EXPECT_EQ(out.outcome, Outcome::Braking);
  EXPECT_TRUE(out.safe_acceleration.isApprox(Vec(-g.params().max_accel_mps2, 0, 0)));
  EXPECT_EQ(g.counters().braking, 1u);
}

TEST(SafetyFilter, LeastViolationMovesAwayFromAnObstacleThatBrakingWouldLetHit) {
  // An obstacle closing at 3 m/s from +x, inside the margin, while the robot flies at it at
  // 1 m/s: no acceleration meets the row. Braking only cancels the robot's own velocity along
  // every axis; the fallback accelerates away along the row's normal at the full bound.
  Filter f;
  Scene s;
  s.in.half_extents = Vec(0.25, 0.25, 0.15);
  s.in.velocity = Vec(1.0, 0.5, 0.0);
  s.in.desired_acceleration = Vec(2.0, 0, 0);
  s.dynamics = {Agent{Vec(0.62, 0, 0), Vec(-3.0, 0, 0), Vec(0.3, 0.3, 0.3), 0.0}};
  s.bind();
  const auto out = f.filter(s.in);
  EXPECT_EQ(out.outcome, Outcome::LeastViolation);
  EXPECT_NEAR(out.safe_acceleration.x(), -f.params().max_accel_mps2, 1e-6);  // away, at the bound
  EXPECT_LT(out.max_row_violation, 1e9);
  EXPECT_TRUE(out.safe_acceleration.allFinite());
}

TEST(SafetyFilter, PinchEscapeAimsAcrossTheConflictTowardsTheNearerOpenEdge) {
  // A box closing at 0.3 m/s from -x on a pillar at +x, the robot in the gap at rest: the two
  // rows conflict along x. The fallback aims at full α along y, towards the nearer edge of the
  // region both grown boxes cover (-y: 0.45 m, against 0.85 m to +y and 1.28 m below the tall
  // box); x is still the fallback's trade between the rows. Off, y stays at the desired 0.
  Scene s;
  s.in.position = Vec(0, 0, 1);
  s.in.half_extents = Vec(0.25, 0.25, 0.15);
  s.statics = {Box(Vec(0.4, -0.1, 0), Vec(0.8, 0.6, 4))};
  s.dynamics = {Agent{Vec(-0.8, 0.1, 1), Vec(0.3, 0, 0), Vec(0.4, 0.4, 2.0), 0.0}};  // tall: the ways out below and above are longer
  s.bind();
  Filter f;
  auto out = f.filter(s.in);
  ASSERT_EQ(out.outcome, Outcome::LeastViolation);
  EXPECT_NEAR(out.safe_acceleration.y(), -f.params().max_accel_mps2, 1e-9);
  EXPECT_EQ(f.counters().pinch_escapes, 1u);
  // A wall just beyond the -y side (nearer than that edge): the escape turns to +y.
  s.statics.push_back(Box(Vec(-3, -0.8, 0), Vec(3, -0.42, 4)));
  s.bind();
  out = f.filter(s.in);
  ASSERT_EQ(out.outcome, Outcome::LeastViolation);
  EXPECT_GT(out.safe_acceleration.y(), 0.5 * f.params().max_accel_mps2);
  EXPECT_EQ(f.counters().pinch_escapes, 2u);
  // Switched off: no aim across the conflict.
  mrnav::sh::SafetyFilterParams p;
  p.pinch_escape = false;
  Filter g(p);
  s.statics.pop_back();
  s.bind();
  out = g.filter(s.in);
  ASSERT_EQ(out.outcome, Outcome::LeastViolation);
  EXPECT_NEAR(out.safe_acceleration.y(), 0.0, 1e-9);
  EXPECT_EQ(g.counters().pinch_escapes, 0u);
}

TEST(SafetyFilter, AnEscapeUnderWayGoesOnThroughATickWhereTheQpSolves) {
  // The pinch of PinchEscapeAimsAcrossTheConflictTowardsTheNearerOpenEdge with the robot 0.1 m
  // from the pillar, inside D_s. Once the box stops, the hard QP (its recovery row) solves, and a
  // filter with no escape under way answers with it; the filter escaping since the previous call
  // goes on along its way out, which still passes within D_s of the pillar.
  Scene s;
  s.in.position = Vec(0.05, 0, 1);
  s.in.half_extents = Vec(0.25, 0.25, 0.15);
  s.statics = {Box(Vec(0.4, -0.1, 0), Vec(0.8, 0.6, 4))};
  const Agent closing{Vec(-0.8, 0.1, 1), Vec(0.3, 0, 0), Vec(0.4, 0.4, 2.0), 0.0};
  Agent stopped = closing;
  stopped.velocity = Vec::Zero();
  s.dynamics = {closing};
  s.bind();
  Filter f;
  auto out = f.filter(s.in);
  ASSERT_EQ(out.outcome, Outcome::LeastViolation);
  const double way_out = out.safe_acceleration.y();
  EXPECT_NEAR(std::abs(way_out), f.params().max_accel_mps2, 1e-9);
  s.dynamics = {stopped};
  s.bind();
  Filter fresh;
  const auto qp = fresh.filter(s.in);
  EXPECT_NE(qp.outcome, Outcome::LeastViolation);
  EXPECT_EQ(fresh.counters().pinch_escapes, 0u);
  out = f.filter(s.in);
  EXPECT_EQ(out.outcome, Outcome::LeastViolation);
  EXPECT_EQ(f.counters().pinch_escapes, 2u);
  EXPECT_NEAR(out.safe_acceleration.y(), way_out, 1e-9);
  // Once the hard QP has solved for one response time (⌈τ/Δt⌉ calls in a row), the conflict is
  // gone and the QP answers again.
  const auto& p = f.params();
  const int release = static_cast<int>(std::ceil(p.horizontal_response_s / p.control_period_s));
  ASSERT_GT(release, 2);
  int escaping = 1;  // the call above
  for (int call = 2; call <= release + 5; ++call)
    if (f.filter(s.in).outcome == Outcome::LeastViolation) ++escaping;
  EXPECT_EQ(escaping, release - 1);
  EXPECT_EQ(f.filter(s.in).outcome, qp.outcome);
  // A new conflict starts a new escape; far from everything it ends at once.
  s.dynamics = {closing};
  s.bind();
  EXPECT_EQ(f.filter(s.in).outcome, Outcome::LeastViolation);
  s.in.position = Vec(0, -2, 1);
  out = f.filter(s.in);
  EXPECT_NE(out.outcome, Outcome::LeastViolation);
}

TEST(SafetyFilter, PinchEscapeRollsEachExitOutAgainstTheMovingBoxes) {
  // The pinch of PinchEscapeAimsAcrossTheConflictTowardsTheNearerOpenEdge (exits 0.45 m to -y,
  // 0.85 m to +y, 1.28 m below), with a third box 0.75 m beyond -y. Coming at 1 m/s, it meets the
  // robot on the way out to -y, so the escape takes +y. Leaving at 1.5 m/s, it is gone before the
  // robot gets there, so the escape takes the nearer -y although the box is nearer than that exit.
  // The exits are timed for a vehicle that answers the command at once (no response lag).
  mrnav::sh::SafetyFilterParams p;
  p.horizontal_response_s = p.vertical_response_s = 0.0;
  const double alpha = p.max_accel_mps2;
  Scene s;
  s.in.position = Vec(0, 0, 1);
  s.in.half_extents = Vec(0.25, 0.25, 0.15);
  s.statics = {Box(Vec(0.4, -0.1, 0), Vec(0.8, 0.6, 4))};
  const Agent closer{Vec(-0.8, 0.1, 1), Vec(0.3, 0, 0), Vec(0.4, 0.4, 2.0), 0.0};
  const Agent coming{Vec(0, -1.3, 1), Vec(0, 1.0, 0), Vec(0.3, 0.3, 0.3), 0.0};
  const Agent leaving{Vec(0, -0.9, 1), Vec(0, -1.5, 0), Vec(0.1, 0.1, 0.1), 0.0};
  auto escape_y = [&](Filter& f, const Agent& third) {
    s.dynamics = {closer, third};
    s.bind();
    const std::uint64_t before = f.counters().pinch_escapes;
    const auto out = f.filter(s.in);
    EXPECT_EQ(out.outcome, Outcome::LeastViolation);
    EXPECT_EQ(f.counters().pinch_escapes, before + 1);
    return out.safe_acceleration.y();
  };
  Filter f(p), g(p);
  EXPECT_NEAR(escape_y(f, coming), alpha, 1e-9);
  EXPECT_NEAR(escape_y(g, leaving), -alpha, 1e-9);
  // An escape under way keeps its exit while that exit stays clear: f, escaping to +y on its
  // previous call, does not turn back for the nearer -y.
  EXPECT_NEAR(escape_y(f, leaving), alpha, 1e-9);
  // A call without a pinch ends the escape.
  s.dynamics.clear();
  s.bind();
  EXPECT_EQ(f.filter(s.in).outcome, Outcome::Unchanged);
  EXPECT_NEAR(escape_y(f, leaving), -alpha, 1e-9);
}

TEST(SafetyFilter, PinchEscapeLeavesABoxComingDownOnARobotAboveTheGround) {
  // A box falling at 0.8 m/s on a robot whose underside is 0.2 m above the ground: its row and
  // the ground's conflict along z. The way out is horizontal, out of the box's grown footprint:
  // 0.48 m to -x (the box is offset to +x), against 0.68 m to +x and 0.58 m either way along y.
  // A diagonal to -x leaves the footprint as soon as -x alone does, and farther from the box (down
  // too, as far as the face limit lets it).
  Scene s;
  s.in.position = Vec(0, 0, 0.35);
  s.in.half_extents = Vec(0.25, 0.25, 0.15);
  s.in.workspace = Box(Vec(-10, -10, 0), Vec(10, 10, 4));
  s.dynamics = {Agent{Vec(0.1, 0, 0.85), Vec(0, 0, -0.8), Vec(0.2, 0.2, 0.2), 0.0}};
  s.bind();
  Filter f;
  const auto out = f.filter(s.in);
  ASSERT_EQ(out.outcome, Outcome::LeastViolation);
  EXPECT_EQ(f.counters().pinch_escapes, 1u);
  EXPECT_NEAR(out.safe_acceleration.x(), -f.params().max_accel_mps2, 1e-9);
}

// The smallest gap between the robot's box and any of `boxes` or the ground while a double
// integrator starting at (p, v) is held at p under the filter for `duration_s` (zero-order hold
// at the filter period, exact integration at sub-steps) and the moving boxes keep their
// velocities.
double hold_under_filter(Filter& f, Vec p, Vec v, std::vector<Agent> movers, const std::vector<Box>& statics,
                         const Box& workspace, double duration_s) {
  const Vec half(0.25, 0.25, 0.15), hold = p;
  const double dt = f.params().control_period_s;
  double gap = std::numeric_limits<double>::infinity();
  for (int step = 0; step * dt < duration_s; ++step) {
    Input in;
    in.position = p;
    in.velocity = v;
    in.half_extents = half;
    in.desired_acceleration = 5.6 * (hold - p) - 3.1 * v;  // the reference holds the robot where it was
    in.dynamic_obstacles = movers;
    in.static_boxes = statics;
    in.workspace = workspace;
    const Vec u = f.filter(in).safe_acceleration;
    for (int sub = 0; sub < 10; ++sub) {
      const double h = dt / 10;
      p += v * h + 0.5 * u * h * h;
      v += u * h;
      for (Agent& m : movers) m.position += m.velocity * h;
      for (const Agent& m : movers)
        gap = std::min(gap, mrnav::point_box_distance<double, 3>(p, Box(m.position - m.half_extents - half,
                                                                         m.position + m.half_extents + half))
                                .distance);
      for (const Box& b : statics) gap = std::min(gap, mrnav::point_box_distance<double, 3>(p, b.inflated(half)).distance);
      gap = std::min(gap, p.z() - half.z() - workspace.min.z());
    }
  }
  return gap;
}

TEST(SafetyFilter, EscapeLeavesACornerOfThree) {
  // Two rotating boxes close on the robot from -x and from -y while a pillar's corner stands on
  // its +x+y diagonal (the relative state of a robot cornered in the long run), the robot drifting
  // at (0.17, 0.25, 0) m/s towards that corner and held there by its reference. The pair escape
  // (the -x box against the pillar) takes +y along the pillar's face, but the pillar's row,
  // diagonal at its corner, forbids the least-violation answer that acceleration, and the robot
  // stays until the boxes reach it. Rolled forward against all three, (0, +1, -1) gets clear:
  // along the pillar and down, out of both boxes' way, which the filter then follows.
  const Box workspace(Vec(-10, -10, 0.18), Vec(10, 10, 5.8));
  const std::vector<Box> pillar = {Box(Vec(0.5, 0.36, 0), Vec(1.5, 1.36, 6))};
  const std::vector<Agent> movers = {Agent{Vec(-0.83, -0.44, 1.14), Vec(0.24, 0.10, 0), Vec(0.38, 0.38, 0.38), 0.0},
                                     Agent{Vec(-0.09, -0.89, 1.27), Vec(0.27, 0.13, 0), Vec(0.4, 0.4, 0.4), 0.0}};
  const Vec start(0, 0, 0.88), drift(0.17, 0.25, 0);
  Filter f;
  EXPECT_GT(hold_under_filter(f, start, drift, movers, pillar, workspace, 2.5), 0.1);
  EXPECT_GT(f.counters().pinch_escapes, 0u);
  mrnav::sh::SafetyFilterParams off;
  off.pinch_escape = false;
  Filter g(off);
  EXPECT_LT(hold_under_filter(g, start, drift, movers, pillar, workspace, 2.5), 0.0);
}

TEST(SafetyFilter, EscapeStopsInAPocketOverAClosingBox) {
  // A box closing from -x at 0.3 m/s, 0.15 m away, its top 0.12 m above the robot's underside; a
  // pillar 0.05 m away in +x and a slab 0.3 m above the robot's top; the reference holds the
  // robot where it is. Every full way up runs into the slab and sideways the boxes are 2 m wide:
  // the escape steps up 0.25 m, over the box and under the slab, and stays there as the box
  // passes beneath. Without the escape the box hits the robot.
  const Box workspace(Vec(-10, -10, 0), Vec(10, 10, 6));
  const std::vector<Box> statics = {Box(Vec(0.3, -1, 0), Vec(0.9, 1, 2)),         // the pillar
                                    Box(Vec(-1, -1, 1.45), Vec(1, 1, 1.65))};    // the slab
  const std::vector<Agent> movers = {Agent{Vec(-0.7, 0, 0.57), Vec(0.3, 0, 0), Vec(0.3, 1.0, 0.4), 0.0}};
  Filter f;
  EXPECT_GT(hold_under_filter(f, Vec(0, 0, 1), Vec::Zero(), movers, statics, workspace, 2.5), 0.01);
  EXPECT_GT(f.counters().pinch_escapes, 0u);
  mrnav::sh::SafetyFilterParams off;
  off.pinch_escape = false;
  Filter g(off);
  EXPECT_LT(hold_under_filter(g, Vec(0, 0, 1), Vec::Zero(), movers, statics, workspace, 2.5), 0.0);
}

TEST(SafetyFilter, UndefinedRowAndInvalidInputBrake) {
  mrnav::sh::SafetyFilterParams params;
  params.recover_inside_margin = false;  // DESIGN §6.3 as written
  Filter f(params);
  Scene s;
  s.in.half_extents = Vec(0.25, 0.25, 0.15);
  s.in.velocity = Vec(2.0, 0.0, 0.0);
  s.in.desired_acceleration = Vec(1.0, 0, 0);
  s.statics = {Box(Vec(0.3, -1, -1), Vec(1.0, 1, 1))};  // 0.05 m from the ego box < D_s
  s.bind();
  auto out = f.filter(s.in);
  EXPECT_EQ(out.outcome, Outcome::Braking);
  EXPECT_EQ(out.undefined_rows, 1);
  EXPECT_TRUE(out.safe_acceleration.isApprox(Vec(-f.params().max_accel_mps2, 0, 0)));
  EXPECT_EQ(f.counters().undefined, 1u);
  // Nearly at rest: the braking acceleration stops the robot within one period, no overshoot.
  s.in.velocity = Vec(0.001, 0, 0);
  out = f.filter(s.in);
  EXPECT_TRUE(out.safe_acceleration.isApprox(Vec(-0.001 / f.params().control_period_s, 0, 0)));
  s.statics.clear();
  s.bind();
  s.in.desired_acceleration[1] = std::numeric_limits<double>::quiet_NaN();
  out = f.filter(s.in);
  EXPECT_EQ(out.outcome, Outcome::Braking);
  EXPECT_EQ(f.counters().invalid_input, 1u);
  EXPECT_EQ(f.counters().braking, 3u);
}

TEST(SafetyFilter, BadParametersThrow) {
  mrnav::sh::SafetyFilterParams p;
  p.max_accel_mps2 = 0.0;
  EXPECT_THROW(Filter{p}, mrnav::ConfigError);
  p = {};
  p.control_period_s = 0.0;
  EXPECT_THROW(Filter{p}, mrnav::ConfigError);
  p = {};
  p.max_speed_mps = -1.0;
  EXPECT_THROW(Filter{p}, mrnav::ConfigError);
  p = {};
  p.min_obstacle_alpha_fraction = 0.0;
  EXPECT_THROW(Filter{p}, mrnav::ConfigError);
}

TEST(SafetyFilter, TwoDimensionalInstantiation) {
  using Filter2 = mrnav::sh::SafetyFilter<double, 2>;
  Filter2 f;
  mrnav::sh::SafetyFilterInput<double, 2> in;
  in.half_extents = Eigen::Vector2d(0.25, 0.25);
  in.velocity = Eigen::Vector2d(2.0, 0.0);
  in.desired_acceleration = Eigen::Vector2d(1.0, 0.0);
  std::vector<mrnav::AlignedBox<double, 2>> walls = {
      mrnav::AlignedBox<double, 2>(Eigen::Vector2d(1.2, -2), Eigen::Vector2d(1.6, 2))};
  in.static_boxes = walls;
  const auto out = f.filter(in);
  EXPECT_EQ(out.outcome, Outcome::Modified);
  EXPECT_LT(out.safe_acceleration[0], 0.0);
  EXPECT_LE(out.max_row_violation, 1e-9);
}

}  // namespace
