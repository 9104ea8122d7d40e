// Progress under the DSHT protocol (docs/dsht-protocol.md, "Liveness"): robots swapping places
// through a common centre with a goal-seeking sampling planner stand-in, ideal tracking, 50 %
// drops and delays uniform in [0, 1] s. Safety is the invariant test's business; this measures
// whether the constraints the protocol keeps let the robots get past each other, and checks
// that they never overlap on the way.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <queue>
#include <vector>

#include <gtest/gtest.h>

#include "mrnav/core/rng.hpp"
#include "mrnav/mh/dsht.hpp"
#include "mrnav/mh/dsht_agent.hpp"
#include "support/volume.hpp"
#include "support/units.hpp"

namespace mrnav::mh {
namespace {

using test::kMs;
using V2 = Eigen::Vector2d;
using Curve = PiecewiseCurve<double, 2>;

struct SwapResult {
  int robots = 0;
  int arrived = 0;
  double last_arrival_s = 0;
  std::uint64_t plans = 0, failures = 0, overlaps = 0, rejections = 0;
  std::uint64_t held_max = 0;
  DshtCounters totals;
};

bool satisfies_rows(const Curve& c, const std::vector<TimedPlane<double, 2>>& rows, const V2& half) {
  const double duration = c.duration();
  for (const auto& row : rows) {
    const auto plane = row.plane.shifted_for_box(half);
    if (row.t0 >= duration) {
      if (plane.signed_distance(c.eval(duration)) > 0) return false;
      continue;
    }
    for (std::size_t i = 0; i < c.num_pieces(); ++i) {
      const double start = c.piece_start(i), stop = start + c.piece(i).duration();
      if (stop < row.t0) continue;
      if (start > row.t1) break;
      if (plane.max_signed_distance(c.piece(i).bounding_box()) <= 0) continue;  // the whole piece passes
      const auto sub = c.piece(i).sub_curve(std::max(row.t0, start) - start, std::min(row.t1, stop) - start);
      for (int k = 0; k < sub.control_points().cols(); ++k)
        if (plane.signed_distance(sub.control_points().col(k)) > 0) return false;
    }
  }
  return true;
}

// n robots on a circle of radius `radius`, each going to the opposite point.
SwapResult run_swap(int n, double radius, std::uint64_t seed, double drop_p, TimeNs max_delay, double duration_s,
                    int max_held = 8, bool use_filter = false, double far_gap_m = DshtParams{}.far_gap_m) {
  Rng rng(seed);
  DshtParams params;
  params.max_held_per_teammate = max_held;
  params.far_gap_m = far_gap_m;
  const V2 half(0.25, 0.25);
  std::vector<TeamMember<double, 2>> team(static_cast<std::size_t>(n));
  std::vector<V2> goal(static_cast<std::size_t>(n));
  for (int r = 0; r < n; ++r) {
    const double a = 2 * M_PI * r / n + 0.1;
    team[static_cast<std::size_t>(r)].start_position = radius * V2(std::cos(a), std::sin(a));
    team[static_cast<std::size_t>(r)].half_extents = half;
    goal[static_cast<std::size_t>(r)] = -team[static_cast<std::size_t>(r)].start_position;
  }
  std::vector<DshtAgent<double, 2>> agents;
  for (int r = 0; r < n; ++r) agents.emplace_back(params, r, team, 0);
  struct Event {
    TimeNs t;
    std::uint64_t seq;
    int robot;
    int msg;  // -1: plan
    bool operator>(const Event& o) const { return t != o.t ? t > o.t : seq > o.seq; }
  };
  std::priority_queue<Event, std::vector<Event>, std::greater<Event>> q;
  std::uint64_t seq = 0;
  const TimeNs period = 200 * kMs;
  for (int r = 0; r < n; ++r) q.push({rng.uniform_int(0, period), seq++, r, -1});
  std::vector<comm::PlanBroadcast<double, 2>> msgs;
  std::vector<TimedPlane<double, 2>> rows;
  std::vector<double> arrival(static_cast<std::size_t>(n), -1);
  SwapResult res;
  res.robots = n;
  const TimeNs end = seconds_to_ns(duration_s);
  TimeNs last_check = 0;
  while (!q.empty() && q.top().t <= end) {
    const Event ev = q.top();
    q.pop();
    // Overlap check since the previous event (5 ms samples).
    for (TimeNs t = last_check; t <= ev.t; t += 5 * kMs)
      for (int i = 0; i < n; ++i)
        for (int j = i + 1; j < n; ++j) {
          const V2 pi = agents[static_cast<std::size_t>(i)].executing().position(t);
          const V2 pj = agents[static_cast<std::size_t>(j)].executing().position(t);
          if (AlignedBox<double, 2>(pi - half, pi + half).overlaps_interior(AlignedBox<double, 2>(pj - half, pj + half)))
            ++res.overlaps;
        }
    last_check = ev.t;
    auto& agent = agents[static_cast<std::size_t>(ev.robot)];
    if (ev.msg >= 0) {
      agent.on_message(msgs[static_cast<std::size_t>(ev.msg)], ev.t);
      continue;
    }
    q.push({ev.t + period, seq++, ev.robot, -1});
    const V2 p = agent.executing().position(ev.t);
    const V2 g = goal[static_cast<std::size_t>(ev.robot)];
    const auto broadcast = [&] {
      // Every period, planned or not: a re-sent broadcast carries the newest listings, which
      // teammates need to prune (a robot that went quiet would pin its teammates' old DSHTs).
      msgs.emplace_back();
      agent.make_broadcast(msgs.back(), ev.t);
      for (int to = 0; to < n; ++to)
        if (to != ev.robot && !rng.bernoulli(drop_p))
          q.push({ev.t + rng.uniform_int(0, max_delay), seq++, to, static_cast<int>(msgs.size() - 1)});
    };
    if ((p - g).norm() < 0.05) {
      if (arrival[static_cast<std::size_t>(ev.robot)] < 0) arrival[static_cast<std::size_t>(ev.robot)] = ns_to_seconds(ev.t);
      broadcast();
      continue;
    }
    ++res.plans;
    rows.clear();
    // Every plan below moves at <= 1 m/s for <= 1.2 s: planes it cannot reach are left out.
    RowFilter<double, 2> filter;
    filter.position = p;
    filter.max_speed_mps = V2(1, 1);
    filter.max_duration_s = 1.2;
    agent.constraints_for_new_plan(ev.t, rows, use_filter ? &filter : nullptr);
    // Goal-seeking samples with a right-hand rule (symmetric swaps deadlock otherwise): a point in
    // the goal direction turned right by 0, 15, 30, ... degrees (then left), at lengths 1.2, 0.6,
    // 0.3 and 0.1 m; the first whose straight segment (1 m/s) satisfies every row wins.
    bool ok = false;
    const V2 dir = (g - p).normalized();
    for (int attempt = 0; attempt < 96 && !ok; ++attempt) {
      const int turn = attempt % 24;
      const double angle = (turn <= 12 ? -turn : turn - 12) * (M_PI / 12);  // right first
      static constexpr double kLengths[] = {1.2, 0.6, 0.3, 0.1};
      const double length = std::min(kLengths[attempt / 24], (g - p).norm());
      const V2 d(std::cos(angle) * dir.x() - std::sin(angle) * dir.y(), std::sin(angle) * dir.x() + std::cos(angle) * dir.y());
      const V2 mid = p + d * length;
      const Curve c = Curve::piecewise_linear({p, mid}, {std::max(0.05, length)});
      if (!satisfies_rows(c, rows, half)) continue;
      ok = agent.on_plan_success(c, ev.t) == PlanVerdict::Accepted;
      if (!ok) ++res.rejections;
    }
    if (!ok) ++res.failures;
    broadcast();
    std::uint64_t held = 0;
    for (int j = 0; j < n; ++j) held += j == ev.robot ? 0 : agent.store(j).size();
    res.held_max = std::max(res.held_max, held);
  }
  for (int r = 0; r < n; ++r) {
    if (arrival[static_cast<std::size_t>(r)] >= 0) {
      ++res.arrived;
      res.last_arrival_s = std::max(res.last_arrival_s, arrival[static_cast<std::size_t>(r)]);
    }
    const auto& c = agents[static_cast<std::size_t>(r)].counters();
    res.totals.pruned += c.pruned;
    res.totals.released += c.released;
    res.totals.adopted += c.adopted;
    res.totals.refused += c.refused;
    res.totals.timed_planes += c.timed_planes;
    res.totals.check_failed += c.check_failed;
    res.totals.not_formed += c.not_formed;
    res.totals.far += c.far;
  }
  return res;
}

TEST(DshtLiveness, RobotsSwapThroughTheCentreUnderAFaultyChannel) {
  struct Case {
    int n;
    double radius, drop;
    TimeNs delay;
    int max_held = 8;
    bool filter = false;
    double far_gap_m = DshtParams{}.far_gap_m;
  };
  for (const Case c : {Case{2, 3.0, 0.0, 0}, Case{2, 3.0, 0.5, 1000 * kMs}, Case{4, 3.0, 0.0, 0},
                       Case{4, 3.0, 0.5, 1000 * kMs}, Case{8, 4.0, 0.0, 0}, Case{8, 4.0, 0.5, 1000 * kMs},
                       Case{8, 4.0, 0.5, 1000 * kMs, 8, true},
                       // On a wide circle, far pairs hold one-plane DSHTs until they close in.
                       Case{8, 8.0, 0.0, 0, 8, true, 4.0}, Case{8, 8.0, 0.5, 1000 * kMs, 8, true, 4.0}}) {
    int all = 0;
    const std::uint64_t seeds = test::volume(10, 2);
    for (std::uint64_t seed = 1; seed <= seeds; ++seed) {
      const SwapResult r = run_swap(c.n, c.radius, seed, c.drop, c.delay, 60.0, c.max_held, c.filter, c.far_gap_m);
      EXPECT_EQ(r.overlaps, 0u);
      if (c.radius > c.far_gap_m) {
        EXPECT_GT(r.totals.far, 0u);
      }
      EXPECT_EQ(r.rejections, 0u);  // the rows (filtered or not) are at least as strict as the agent's check
      all += r.arrived == r.robots;
      std::printf(
          "[swap n=%d drop=%.1f delay<=%.1fs filter=%d seed=%llu] arrived %d/%d (last %.1f s), plans %llu, failures %llu, "
          "held max %llu, pruned %llu, released %llu, adopted %llu, refused %llu, check_failed %llu, not_formed %llu, one-plane %llu, "
          "rows/plan %.0f\n",
          c.n, c.drop, ns_to_seconds(c.delay), int(c.filter), (unsigned long long)seed, r.arrived, r.robots, r.last_arrival_s,
          (unsigned long long)r.plans, (unsigned long long)r.failures, (unsigned long long)r.held_max,
          (unsigned long long)r.totals.pruned, (unsigned long long)r.totals.released, (unsigned long long)r.totals.adopted,
          (unsigned long long)r.totals.refused, (unsigned long long)r.totals.check_failed,
          (unsigned long long)r.totals.not_formed, (unsigned long long)r.totals.far, r.plans ? double(r.totals.timed_planes) / double(r.plans) : 0.0);
    }
    std::printf("[swap n=%d r=%.0f drop=%.1f filter=%d] all arrived in %d of %llu seeds\n", c.n, c.radius, c.drop, int(c.filter), all,
                (unsigned long long)seeds);
    // A regression guard for the protocol's progress (deterministic seeds): before re-sends and
    // rule (c) the 8-robot faulty case completed in 0 of 10.
    EXPECT_EQ(all, static_cast<int>(seeds));
  }
}

}  // namespace
}  // namespace mrnav::mh
