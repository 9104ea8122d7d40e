// Unit tests of the DSHT computation (grid, horizon, continuous-time separation, bit-exact
// antisymmetry), the satisfaction check, the TimedPlane conversion, the search's DshtEvaluator
// and the protocol agent's basic behaviour (include/mrnav/mh/dsht.hpp, dsht_agent.hpp).
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "mrnav/core/rng.hpp"
#include "mrnav/mh/dsht.hpp"
#include "mrnav/mh/dsht_agent.hpp"
#include "support/eigen_matchers.hpp"
#include "support/units.hpp"

namespace mrnav::mh {
namespace {

using V3 = Eigen::Vector3d;
using V2 = Eigen::Vector2d;
using test::kMs;

template <unsigned DIM>
PiecewiseCurve<double, DIM> random_curve(Rng& rng, const VectorDIM<double, DIM>& start, double spread) {
  PiecewiseCurve<double, DIM> c;
  VectorDIM<double, DIM> p = start;
  const int pieces = static_cast<int>(rng.uniform_int(1, 4));
  for (int i = 0; i < pieces; ++i) {
    const int degree = static_cast<int>(rng.uniform_int(1, 7));
    typename BezierCurve<double, DIM>::ControlPoints cps(static_cast<int>(DIM), degree + 1);
    cps.col(0) = p;
    for (int k = 1; k <= degree; ++k)
      for (unsigned d = 0; d < DIM; ++d) cps(static_cast<int>(d), k) = cps(static_cast<int>(d), k - 1) + rng.uniform(-spread, spread);
    p = cps.col(degree);
    c.append(BezierCurve<double, DIM>(rng.uniform(0.05, 1.5), cps));
  }
  return c;
}

template <unsigned DIM>
AlignedBox<double, DIM> box_at(const VectorDIM<double, DIM>& p, const VectorDIM<double, DIM>& half) {
  return AlignedBox<double, DIM>(p - half, p + half);
}

TEST(DshtCompute, AntisymmetricBitForBit) {
  Rng rng(11);
  DshtParams params;
  int formed = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    const V3 ha(rng.uniform(0.1, 0.3), rng.uniform(0.1, 0.3), rng.uniform(0.1, 0.3));
    const V3 hb(rng.uniform(0.1, 0.3), rng.uniform(0.1, 0.3), rng.uniform(0.1, 0.3));
    const TimedTrajectory<double, 3> a{random_curve<3>(rng, V3::Zero(), 0.3), rng.uniform_int(0, 900) * kMs + rng.uniform_int(0, 999)};
    const TimedTrajectory<double, 3> b{random_curve<3>(rng, V3(rng.uniform(-3, 3), rng.uniform(-3, 3), 0), 0.3),
                                       rng.uniform_int(0, 900) * kMs};
    Dsht<double, 3> ab, ba;
    const DshtBuild r1 = compute_dsht(a, ha, b, hb, params, ab);
    const DshtBuild r2 = compute_dsht(b, hb, a, ha, params, ba);
    ASSERT_EQ(r1, r2);
    if (r1 != DshtBuild::Ok) continue;
    ++formed;
    ASSERT_EQ(ab.first_ns, ba.first_ns);
    ASSERT_EQ(ab.size(), ba.size());
    for (std::size_t k = 0; k < ab.size(); ++k) {
      const auto f = ba.planes[k].flipped();
      ASSERT_VEC_BITEQ(ab.planes[k].normal, f.normal);
      ASSERT_BITEQ(ab.planes[k].offset, f.offset);
    }
  }
  EXPECT_GT(formed, 500);
}

TEST(DshtCompute, GridHorizonAndPersistentLastPlane) {
  DshtParams params;  // 20 Hz: δ = 50 ms
  ASSERT_EQ(params.window_ns(), 50 * kMs);
  const V2 h(0.2, 0.2);
  // a: from (0,0) to (1,0) in 1 s, starting at 0.123 s; b: hovering at (0, 3) from 0.5 s for 0.2 s.
  const TimedTrajectory<double, 2> a{PiecewiseCurve<double, 2>::piecewise_linear({V2(0, 0), V2(1, 0)}, {1.0}), 123 * kMs};
  const TimedTrajectory<double, 2> b{PiecewiseCurve<double, 2>::piecewise_linear({V2(0, 3), V2(0, 3)}, {0.2}), 510 * kMs};
  Dsht<double, 2> d;
  ASSERT_EQ(compute_dsht(a, h, b, h, params, d), DshtBuild::Ok);
  EXPECT_EQ(d.first_ns, 500 * kMs);  // the later start, rounded down to the grid
  // a ends at 1.123 s (+1 µs): the last window starts at the first grid time after, 1.15 s.
  EXPECT_EQ(d.window_begin(d.size() - 1), 1150 * kMs);
  EXPECT_EQ(d.size(), 14u);
  EXPECT_EQ(d.window_end(d.size() - 1), std::numeric_limits<TimeNs>::max());
  EXPECT_EQ(d.window_index(0), 0u);
  EXPECT_EQ(d.window_index(100 * kNsPerSecond), d.size() - 1);
  // The last plane separates the final points' boxes (a at (1, 0), b at (0, 3)).
  const auto last = separating_hyperplane<double, 2>(box_at<2>(V2(1, 0), h), box_at<2>(V2(0, 3), h), params.min_gap_m);
  ASSERT_TRUE(last.has_value());
  EXPECT_VEC_EQ(d.planes.back().normal, last->normal);
  EXPECT_EQ(d.planes.back().offset, last->offset);
  // Window 0 [0.5, 0.55] s: b before its start (0.51 s) sits at its first point.
  EXPECT_LE(d.planes[0].max_signed_distance(box_at<2>(a.position(500 * kMs), h)), 0.0);
  EXPECT_GE(d.planes[0].min_signed_distance(box_at<2>(V2(0, 3), h)), 0.0);
}

TEST(DshtCompute, SeparatesInContinuousTime) {
  Rng rng(5);
  DshtParams params;
  SatisfactionScratch<double, 2> scratch;
  int formed = 0;
  for (int trial = 0; trial < 500; ++trial) {
    const V2 ha(rng.uniform(0.1, 0.3), rng.uniform(0.1, 0.3)), hb(rng.uniform(0.1, 0.3), rng.uniform(0.1, 0.3));
    const TimedTrajectory<double, 2> a{random_curve<2>(rng, V2::Zero(), 0.4), rng.uniform_int(0, 500) * kMs};
    const TimedTrajectory<double, 2> b{random_curve<2>(rng, V2(rng.uniform(-2, 2), rng.uniform(-2, 2)), 0.4),
                                       rng.uniform_int(0, 500) * kMs};
    Dsht<double, 2> ab, ba;
    if (compute_dsht(a, ha, b, hb, params, ab) != DshtBuild::Ok) continue;
    ASSERT_EQ(compute_dsht(b, hb, a, ha, params, ba), DshtBuild::Ok);
    ++formed;
    const TimeNs from = ab.first_ns + 13 * kMs;
    EXPECT_TRUE(trajectory_satisfies(ab, a, ha, from, params.check_tolerance_m, scratch));
    EXPECT_TRUE(trajectory_satisfies(ba, b, hb, from, params.check_tolerance_m, scratch));
    const TimeNs end = std::max(a.end_ns(), b.end_ns()) + 500 * kMs;
    for (TimeNs t = std::max(a.start_ns, b.start_ns); t <= end; t += 997'000) {
      const auto pa = box_at<2>(a.position(t), ha), pb = box_at<2>(b.position(t), hb);
      ASSERT_LE(ab.plane_at(t).max_signed_distance(pa), 0.0);
      ASSERT_GE(ab.plane_at(t).min_signed_distance(pb), 0.0);
      ASSERT_FALSE(pa.overlaps_interior(pb));
    }
  }
  EXPECT_GT(formed, 100);
}

TEST(DshtCompute, NotFormedWhenTooCloseOrTooLong) {
  DshtParams params;
  const V2 h(0.25, 0.25);
  const TimedTrajectory<double, 2> a{PiecewiseCurve<double, 2>::piecewise_linear({V2(0, 0), V2(2, 0)}, {1.0}), 0};
  const TimedTrajectory<double, 2> b{PiecewiseCurve<double, 2>::piecewise_linear({V2(2, 0), V2(0, 0)}, {1.0}), 0};
  Dsht<double, 2> d;
  EXPECT_EQ(compute_dsht(a, h, b, h, params, d), DshtBuild::TooClose);  // head-on swap
  EXPECT_TRUE(d.planes.empty());
  const TimedTrajectory<double, 2> far{PiecewiseCurve<double, 2>::piecewise_linear({V2(0, 5), V2(0, 5)}, {40.0}), 0};
  EXPECT_EQ(compute_dsht(a, h, far, h, params, d), DshtBuild::TooLong);
  params.max_windows = 1000;
  EXPECT_EQ(compute_dsht(a, h, far, h, params, d), DshtBuild::Ok);
}

// Far plans get one plane for all time: the same verdict and the flipped plane on both sides,
// the plane keeps both boxes apart at every time (also before the starts and after the ends),
// and plans that are not far get exactly the DSHT they get with far_gap_m off.
TEST(DshtCompute, FarPlansGetOnePlaneAndNearOnesTheWindows) {
  Rng rng(17);
  DshtParams params, off;
  params.far_gap_m = 2.0;
  off.far_gap_m = 0.0;
  SatisfactionScratch<double, 2> scratch;
  int far = 0, near = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    const V2 ha(rng.uniform(0.1, 0.3), rng.uniform(0.1, 0.3)), hb(rng.uniform(0.1, 0.3), rng.uniform(0.1, 0.3));
    const TimedTrajectory<double, 2> a{random_curve<2>(rng, V2::Zero(), 0.4), rng.uniform_int(0, 900) * kMs};
    const TimedTrajectory<double, 2> b{random_curve<2>(rng, V2(rng.uniform(-8, 8), rng.uniform(-8, 8)), 0.4),
                                       rng.uniform_int(0, 900) * kMs};
    Dsht<double, 2> ab, ba, unbounded;
    const DshtBuild r = compute_dsht(a, ha, b, hb, params, ab);
    ASSERT_EQ(compute_dsht(b, hb, a, ha, params, ba), r);
    const DshtBuild r_off = compute_dsht(a, ha, b, hb, off, unbounded);
    const auto gap = separating_hyperplane_with_margin<double, 2>(plan_sweep(a, ha), plan_sweep(b, hb));
    const bool is_far = gap && 2 * gap->margin > params.far_gap_m;
    ASSERT_EQ(ab.far, is_far);
    ASSERT_EQ(ba.far, is_far);
    if (!is_far) {
      ++near;
      ASSERT_EQ(r, r_off);
      ASSERT_EQ(ab.first_ns, unbounded.first_ns);
      ASSERT_EQ(ab.size(), unbounded.size());
      for (std::size_t k = 0; k < ab.size(); ++k) {
        ASSERT_VEC_BITEQ(ab.planes[k].normal, unbounded.planes[k].normal);
        ASSERT_BITEQ(ab.planes[k].offset, unbounded.planes[k].offset);
      }
      continue;
    }
    ++far;
    ASSERT_EQ(r, DshtBuild::Ok);
    ASSERT_EQ(ab.size(), 1u);
    ASSERT_EQ(ab.first_ns, unbounded.first_ns);
    ASSERT_VEC_BITEQ(ab.planes[0].normal, ba.planes[0].flipped().normal);
    ASSERT_BITEQ(ab.planes[0].offset, ba.planes[0].flipped().offset);
    EXPECT_TRUE(trajectory_satisfies(ab, a, ha, ab.first_ns, params.check_tolerance_m, scratch));
    EXPECT_TRUE(trajectory_satisfies(ba, b, hb, ab.first_ns, params.check_tolerance_m, scratch));
    for (TimeNs t = 0; t <= std::max(a.end_ns(), b.end_ns()) + 500 * kMs; t += 9'973'000) {
      ASSERT_LE(ab.plane_at(t).max_signed_distance(box_at<2>(a.position(t), ha)), -params.far_gap_m / 2 + 1e-9);
      ASSERT_GE(ab.plane_at(t).min_signed_distance(box_at<2>(b.position(t), hb)), params.far_gap_m / 2 - 1e-9);
    }
  }
  EXPECT_GT(far, 300);
  EXPECT_GT(near, 300);
}

TEST(DshtSatisfies, DetectsALateCrossingAndIgnoresThePast) {
  DshtParams params;
  const V2 h(0.1, 0.1);
  Dsht<double, 2> d;
  d.first_ns = 0;
  d.window_ns = 50 * kMs;
  d.planes.assign(20, Hyperplane<double, 2>(V2(1, 0), -1.0));  // own side x <= 1
  d.planes[10] = Hyperplane<double, 2>(V2(1, 0), -0.5);        // x <= 0.5 during [0.5, 0.55] s
  SatisfactionScratch<double, 2> scratch;
  // x goes 0 -> 0.85 over 1 s: the box (x + 0.1) passes x = 0.5 at 0.47 s.
  const TimedTrajectory<double, 2> t{PiecewiseCurve<double, 2>::piecewise_linear({V2(0, 0), V2(0.85, 0)}, {1.0}), 0};
  EXPECT_FALSE(trajectory_satisfies(d, t, h, 0, 1e-9, scratch));
  EXPECT_TRUE(trajectory_satisfies(d, t, h, 550 * kMs, 1e-9, scratch));  // window 10 is over
  // The final point (0.85 + 0.1 <= 1) satisfies the persistent plane; 0.95 + 0.1 does not.
  const TimedTrajectory<double, 2> u{PiecewiseCurve<double, 2>::piecewise_linear({V2(0, 0), V2(0.95, 0)}, {0.2}), 600 * kMs};
  EXPECT_FALSE(trajectory_satisfies(d, u, h, 600 * kMs, 1e-9, scratch));
  (void)params;
}

TEST(DshtTimedPlanes, WindowsInPlanTimeMergedAndShifted) {
  Dsht<double, 2> d;
  d.first_ns = 1000 * kMs;
  d.window_ns = 50 * kMs;
  d.planes = {Hyperplane<double, 2>(V2(1, 0), -1.0), Hyperplane<double, 2>(V2(1, 0), -1.1),
              Hyperplane<double, 2>(V2(0, 1), -2.0), Hyperplane<double, 2>(V2(0, 1), -2.0),
              Hyperplane<double, 2>(V2(-1, 0), -3.0)};
  std::vector<TimedPlane<double, 2>> out;
  const V2 h(0.1, 0.1);
  // A plan starting at 1.07 s (inside window 1).
  ASSERT_EQ((append_timed_planes<double, 2>)(d, 1070 * kMs, 0.01, 7, h, nullptr, out), 3u);
  EXPECT_EQ(out[0].t0, 0.0);
  EXPECT_NEAR(out[0].t1, 0.03, 1e-12);
  EXPECT_EQ(out[0].plane.offset, -1.1 + 0.01);
  EXPECT_NEAR(out[1].t0, 0.03, 1e-12);  // windows 2 and 3 have the same plane: one row set
  EXPECT_NEAR(out[1].t1, 0.13, 1e-12);
  EXPECT_VEC_EQ(out[1].plane.normal, V2(0, 1));
  EXPECT_NEAR(out[2].t0, 0.13, 1e-12);
  EXPECT_EQ(out[2].t1, kDshtPersistentWindowEnd_s);
  for (const auto& tp : out) {
    EXPECT_EQ(tp.source, TimedPlaneSource::Dsht);
    EXPECT_FALSE(tp.softenable());
    EXPECT_EQ(tp.group, 7u);
  }
  // A plan starting before the first window: the first run starts at plan time 0.
  out.clear();
  ASSERT_EQ((append_timed_planes<double, 2>)(d, 900 * kMs, 0.0, 0, h, nullptr, out), 4u);
  EXPECT_EQ(out[0].t0, 0.0);
  EXPECT_NEAR(out[0].t1, 0.15, 1e-12);
  // After the last window's start: only the persistent plane.
  out.clear();
  ASSERT_EQ((append_timed_planes<double, 2>)(d, 5000 * kMs, 0.0, 0, h, nullptr, out), 1u);
  EXPECT_EQ(out[0].t0, 0.0);
  // The reach filter drops planes a robot at the origin moving at <= 1 m/s for <= 0.5 s cannot reach.
  out.clear();
  RowFilter<double, 2> f;
  f.position = V2(0, 0);
  f.max_speed_mps = V2(1, 1);
  f.max_duration_s = 5.0;
  (append_timed_planes<double, 2>)(d, 1070 * kMs, 0.0, 0, h, &f, out);
  // x <= 1.1 until 0.03 s and y <= 2 until 0.13 s are out of reach; x >= -3 for ever is not.
  ASSERT_EQ(out.size(), 1u);
  EXPECT_VEC_EQ(out[0].plane.normal, V2(-1, 0));
}

TEST(DshtEvaluator, CountsCrossedPlanesAtTheirTimes) {
  Dsht<double, 2> d;
  d.first_ns = 0;
  d.window_ns = 50 * kMs;
  d.planes.assign(10, Hyperplane<double, 2>(V2(1, 0), -1.0));  // x <= 1 ...
  for (int k = 0; k < 4; ++k) d.planes[static_cast<std::size_t>(k)] = Hyperplane<double, 2>(V2(1, 0), -0.22);  // ... but x <= 0.22 during [0, 0.2) s
  std::vector<const Dsht<double, 2>*> held{&d};
  DshtEvaluator<double, 2> ev;
  ev.reset(held, 0, V2(0.1, 0.1), AlignedBox<double, 2>::empty());
  EXPECT_TRUE(ev.time_dependent());
  SearchSegment<double, 2> s;
  s.from = V2(0, 0);
  s.to = V2(0.5, 0);
  s.t0 = 0;
  s.t1 = 0.5;  // x = t: the box passes 0.22 at t = 0.12 s (windows 2 and 3), 1 never
  EXPECT_EQ(ev.violations(s), 2);
  s.t0 = 0.25;
  s.t1 = 0.75;  // the same path flown later violates nothing
  EXPECT_EQ(ev.violations(s), 0);
  SearchCost<double> cost;
  s.t0 = 0;
  s.t1 = 0.5;
  EXPECT_EQ(ev.extend(ev.begin_search(), s, cost), 0u);
  EXPECT_EQ(cost.dsht_violations, 2);
  // A region far from the planes makes the DSHT irrelevant.
  ev.reset(held, 0, V2(0.1, 0.1), AlignedBox<double, 2>(V2(-5, -5), V2(-3, -3)));
  EXPECT_EQ(ev.num_relevant(), 0u);
  EXPECT_FALSE(ev.time_dependent());
}

std::vector<TeamMember<double, 2>> two_robots() {
  TeamMember<double, 2> a, b;
  a.start_position = V2(0, 0);
  b.start_position = V2(2, 0);
  a.half_extents = b.half_extents = V2(0.25, 0.25);
  return {a, b};
}

TEST(DshtAgent, BootstrapPlanCheckAndBroadcast) {
  DshtParams params;
  DshtAgent<double, 2> a(params, 0, two_robots()), b(params, 1, two_robots());
  ASSERT_EQ(a.store(1).size(), 1u);
  EXPECT_TRUE(a.store(1).entry(0).confirmed);
  EXPECT_EQ(a.store(1).entry(0).dsht.planes.back().normal, b.store(0).entry(0).dsht.planes.back().flipped().normal);
  EXPECT_EQ(a.executing_id(), 0u);
  // Crossing the initial plane (x = 1) is refused; staying on the own side is accepted.
  const auto cross = PiecewiseCurve<double, 2>::piecewise_linear({V2(0, 0), V2(1.5, 0)}, {1.0});
  EXPECT_EQ(a.on_plan_success(cross, 100 * kMs), PlanVerdict::ViolatesDsht);
  EXPECT_EQ(a.executing_id(), 0u);
  std::vector<TimedPlane<double, 2>> rows;
  EXPECT_GT(a.constraints_for_new_plan(100 * kMs, rows), 0u);
  const auto stay = PiecewiseCurve<double, 2>::piecewise_linear({V2(0, 0), V2(0.5, 1)}, {1.0});
  ASSERT_EQ(a.on_plan_success(stay, 100 * kMs), PlanVerdict::Accepted);
  EXPECT_EQ(a.executing_id(), 1u);
  EXPECT_EQ(a.store(1).size(), 2u);  // + (plan 1, b's plan 0), computed from the new plan
  comm::PlanBroadcast<double, 2> m;
  a.make_broadcast(m, 100 * kMs);
  EXPECT_EQ(m.sender, 0);
  EXPECT_EQ(m.plan_id, 1u);
  EXPECT_EQ(m.start_ns, 100 * kMs);
  EXPECT_EQ(m.held.size(), 2u);
  EXPECT_EQ(a.counters().messages_made, 1u);
  // b adopts (1, 0): it can compute it and its hover satisfies it; that confirms it, and the
  // initial DSHT (0, 0) below it is pruned.
  ASSERT_TRUE(b.on_message(m, 300 * kMs));
  EXPECT_EQ(b.counters().adopted, 1u);
  EXPECT_EQ(b.counters().pruned, 1u);
  ASSERT_TRUE(b.store(0).holds(0, 1));
  EXPECT_FALSE(b.store(0).holds(0, 0));
  // A duplicate changes nothing.
  const auto before = b.store(0).size();
  b.on_message(m, 350 * kMs);
  EXPECT_EQ(b.store(0).size(), before);
  EXPECT_EQ(b.counters().adopted, 1u);
  // b's next plan adds (b's 1, a's 1). a's copy of (1, 0) is confirmed by b's broadcast, and a
  // adopts (1, 1), which prunes (0, 0) and (1, 0): (1, 1) is then common.
  const auto b_plan = PiecewiseCurve<double, 2>::piecewise_linear({V2(2, 0), V2(2, -1)}, {1.0});
  ASSERT_EQ(b.on_plan_success(b_plan, 400 * kMs), PlanVerdict::Accepted);
  comm::PlanBroadcast<double, 2> mb;
  b.make_broadcast(mb, 400 * kMs);
  a.on_message(mb, 500 * kMs);
  EXPECT_FALSE(a.store(1).holds(0, 0));
  EXPECT_FALSE(a.store(1).holds(1, 0));
  EXPECT_TRUE(a.store(1).holds(1, 1));
  EXPECT_TRUE(b.store(0).holds(1, 1));  // the common DSHT
  EXPECT_TRUE(b.store(0).holds(0, 1));  // b keeps (0, 1) until a lists (1, 1)
  EXPECT_EQ(a.counters().adopted, 1u);
  EXPECT_EQ(a.counters().pruned, 2u);
  // Messages from unknown senders or from itself are ignored.
  mb.sender = 5;
  EXPECT_FALSE(a.on_message(mb, 600 * kMs));
}

using Agent2 = DshtAgent<double, 2>;

// Two robots 20 m apart fly past each other (3 m apart sideways, 1 m/s, a 1.2 s plan every
// 0.2 s, messages delivered at once). While their plans are far apart they hold one-plane DSHTs
// that give no row and no search term; as they close in they get per-window DSHTs, before a far
// plane could reach a plan; apart again, they are back to one plane.
TEST(DshtAgent, FarTeammateGivesNoRowsUntilThePlansComeNear) {
  DshtParams params;
  params.far_gap_m = 5.0;
  auto team = two_robots();
  team[1].start_position = V2(20, 3);
  std::vector<Agent2> agents{Agent2(params, 0, team), Agent2(params, 1, team)};
  ASSERT_TRUE(agents[0].store(1).entry(0).dsht.far);
  const V2 half = team[0].half_extents;
  const V2 dir[2] = {V2(1, 0), V2(-1, 0)};
  std::vector<TimedPlane<double, 2>> rows, far_rows;
  std::vector<const Dsht<double, 2>*> held;
  DshtEvaluator<double, 2> ev;
  bool near = false, far_again = false;
  int near_plans_with_rows = 0;
  for (TimeNs t = 200 * kMs; t <= 16'000 * kMs; t += 200 * kMs) {
    for (int r = 0; r < 2; ++r) {
      Agent2& agent = agents[static_cast<std::size_t>(r)];
      Agent2& other = agents[static_cast<std::size_t>(1 - r)];
      const V2 p = agent.executing().position(t);
      RowFilter<double, 2> filter;
      filter.position = p;
      filter.max_speed_mps = V2(1, 1);
      filter.max_duration_s = 1.2;
      rows.clear();
      const std::size_t n_rows = agent.constraints_for_new_plan(t, rows, &filter);
      agent.held_dshts(held);
      ev.reset(held, t, half, AlignedBox<double, 2>(p - V2(1.2, 1.2), p + V2(1.2, 1.2)));
      bool all_far = true;
      for (const auto* d : held) {
        all_far &= d->far;
        far_rows.clear();
        if (d->far) {
          EXPECT_EQ(append_timed_planes(*d, t, params.plane_margin_m, 0, half, &filter, far_rows), 0u) << t;
        }
      }
      if (all_far) {
        far_again |= near;
        EXPECT_EQ(n_rows, 0u) << t;
        EXPECT_EQ(ev.num_relevant(), 0u) << t;
      } else {
        near = true;
        near_plans_with_rows += n_rows > 0;
      }
      const auto plan = PiecewiseCurve<double, 2>::piecewise_linear({p, p + 1.2 * dir[r]}, {1.2});
      agent.on_plan_success(plan, t);
      comm::PlanBroadcast<double, 2> m;
      agent.make_broadcast(m, t);
      other.on_message(m, t);
    }
    const V2 a = agents[0].executing().position(t), b = agents[1].executing().position(t);
    ASSERT_FALSE(box_at<2>(a, half).overlaps_interior(box_at<2>(b, half))) << t;
  }
  EXPECT_TRUE(near);
  EXPECT_TRUE(far_again);  // apart again, they are back to one plane
  EXPECT_GT(near_plans_with_rows, 0);
  EXPECT_GT(agents[0].counters().far, 0u);
  EXPECT_GT(agents[0].executing().position(16'000 * kMs).x(), 12.0);  // they got past each other
}


TEST(DshtAgent, RejectsOverlappingStartsAndBadParameters) {
  auto team = two_robots();
  team[1].start_position = V2(0.4, 0);
  EXPECT_THROW(Agent2(DshtParams{}, 0, team), std::invalid_argument);
  DshtParams slow;
  slow.rate_hz = 10;
  EXPECT_THROW(Agent2(slow, 0, two_robots()), std::invalid_argument);
  DshtParams tiny_far_gap;
  tiny_far_gap.far_gap_m = tiny_far_gap.min_gap_m / 2;  // one-plane DSHTs closer than any other
  EXPECT_THROW(Agent2(tiny_far_gap, 0, two_robots()), std::invalid_argument);
  EXPECT_THROW(Agent2(DshtParams{}, 2, two_robots()), std::invalid_argument);
}

TEST(DshtAgent, ThreeDimensionalRowsAndEvaluator) {
  TeamMember<double, 3> a, b;
  a.start_position = V3(0, 0, 1);
  b.start_position = V3(0, 3, 1);
  a.half_extents = b.half_extents = V3(0.25, 0.25, 0.15);
  DshtAgent<double, 3> agent(DshtParams{}, 0, {a, b}, 0);
  std::vector<TimedPlane<double, 3>> rows;
  ASSERT_EQ(agent.constraints_for_new_plan(0, rows), 1u);  // two hover points: one persistent plane
  EXPECT_EQ(rows[0].t0, 0.0);
  EXPECT_VEC_EQ(rows[0].plane.normal, V3(0, 1, 0));
  EXPECT_NEAR(rows[0].plane.offset, -1.5 + 0.001, 1e-12);
  std::vector<const Dsht<double, 3>*> held;
  agent.held_dshts(held);
  ASSERT_EQ(held.size(), 1u);
  DshtEvaluator<double, 3> ev;
  ev.reset(held, 0, a.half_extents, AlignedBox<double, 3>::empty());
  SearchSegment<double, 3> s;
  s.from = V3(0, 0, 1);
  s.to = V3(0, 2, 1);
  s.t1 = 1.0;
  EXPECT_GT(ev.violations(s), 0);
  EXPECT_EQ(agent.counters().timed_planes, 1u);
}

}  // namespace
}  // namespace mrnav::mh
