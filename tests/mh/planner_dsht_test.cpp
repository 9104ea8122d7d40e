// MH planner: teammates through DSHTs (docs/mh-planner.md, "Teammates through DSHTs").
//  - the composite search evaluator (obstacles + DshtEvaluator) counts DSHT violations, including
//    the rest at the path's end, and prefers paths that respect the DSHTs;
//  - the optimiser refuses attempts whose DSHT rows the initial state breaks (fixed control
//    points), and keeps skipping (counting) other fixed rows;
//  - a plan without teammates in its input has no teammate obstacles (the DSHT mode);
//  - closed loop over the real planner with ideal tracking (each new plan starts at the
//    executing reference's state at `now`) and the DSHT protocol over a faulty channel: every
//    accepted plan satisfies every held DSHT at 5 ms samples, the agent accepts every plan the
//    planner returns, and the robots' boxes never overlap.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <queue>
#include <vector>

#include <gtest/gtest.h>

#include "mrnav/core/rng.hpp"
#include "mrnav/mh/dsht.hpp"
#include "mrnav/mh/dsht_agent.hpp"
#include "mrnav/mh/planner.hpp"
#include "support/volume.hpp"
#include "support/units.hpp"

namespace mrnav::mh {
namespace {

using V3 = Eigen::Vector3d;
using Box = AlignedBox<double, 3>;
using Curve3 = PiecewiseCurve<double, 3>;
using test::kMs;

const V3 kRobotHalf(0.25, 0.25, 0.15);

Curve3 hover(const V3& p) {
  Curve3 c;
  c.append(BezierCurve<double, 3>::constant(p, 0.0));
  return c;
}

// Largest signed distance of the robot's box beyond its side of `d` (plane of the window holding
// t) over [from, to] at `step` samples; <= 0 means satisfied at every sample.
double worst_side_distance(const Dsht<double, 3>& d, const TimedTrajectory<double, 3>& traj, const V3& half, TimeNs from,
                           TimeNs to, TimeNs step) {
  double worst = -1e9;
  for (TimeNs t = from; t <= to; t += step)
    worst = std::max(worst, d.plane_at(t).shifted_for_box(half).signed_distance(traj.position(t)));
  return worst;
}

// ---------------------------------------------------------------------------------------------
// Sidestep

TEST(PlannerDsht, TheSidestepEndsAtTheFirstWallRightOfTheGoal) {
  // Goal at the origin, right = −y. A wall across y = −1.2 .. −1.0 (grown by the robot's half
  // extents: its face at y = −0.75) stops the 3 m step there; a teammate's box does not, nor a
  // wall on the left or behind.
  using Obstacle = PlanningObstacle<double, 3>;
  const V3 goal(0, 0, 1), right(0, -1, 0);
  std::vector<Obstacle> obstacles;
  const auto length = [&] { return sidestep_length<double, 3>(goal, right, kRobotHalf, obstacles, 3.0); };
  EXPECT_DOUBLE_EQ(length(), 3.0);
  obstacles.push_back({Box(V3(-5, 0.5, 0), V3(5, 0.7, 3))});  // left of the goal
  obstacles.push_back({Box(V3(-3, -5, 0), V3(-2.5, 5, 3))});  // behind
  Obstacle mate{Box(V3(-0.3, -0.6, 0.8), V3(0.3, -0.2, 1.2))};
  mate.source = ObstacleSource::Teammate;
  obstacles.push_back(mate);
  EXPECT_DOUBLE_EQ(length(), 3.0);
  obstacles.push_back({Box(V3(-5, -1.2, 0), V3(5, -1.0, 3))});
  EXPECT_NEAR(length(), 0.75, 1e-12);
}

// ---------------------------------------------------------------------------------------------
// Search

TEST(PlannerDsht, CompositeSearchCountsViolationsLikeTheEvaluator) {
  // Own robot hovers at the origin, the teammate at (2, 0): the DSHT is a fixed plane between
  // them. The composite (static obstacles + DSHTs) fills each term from its own part, keeps the
  // static part's hit set in its annotation tuple, and counts the rest at the path's end.
  DshtParams dp;
  Dsht<double, 3> d;
  ASSERT_EQ(compute_dsht(TimedTrajectory<double, 3>{hover(V3(0, 0, 1)), 0}, kRobotHalf,
                         TimedTrajectory<double, 3>{hover(V3(2, 0, 1)), 0}, kRobotHalf, dp, d),
            DshtBuild::Ok);
  const TimeNs now = 500 * kMs;
  const std::vector<const Dsht<double, 3>*> held{&d};
  const Box ws(V3(-10, -10, 0), V3(10, 10, 2));
  DshtSearchEvaluator<double, 3> dsht;
  dsht.reset(held, now, kRobotHalf, ws);
  ASSERT_EQ(dsht.num_relevant(), 1u);
  StaticObstacleEvaluator<double, 3> statics;
  std::vector<PlanningObstacle<double, 3>> obstacles(1);
  obstacles[0].box = Box(V3(2.5, -2, 0), V3(3, 2, 2));
  obstacles[0].probability = 0.5;
  statics.reset(obstacles, kRobotHalf);
  CompositeEvaluator<double, 3> composite;
  composite.reset({&statics, &dsht});
  EXPECT_TRUE(composite.time_dependent());

  const SearchSegment<double, 3> s1{V3(0, 0, 1), V3(3, 0, 1), 0.0, 3.0}, s2{V3(3, 0, 1), V3(3, 1, 1), 3.0, 4.0};
  SearchCost<double> c;
  const std::uint32_t a0 = composite.begin_search();
  const std::uint32_t a1 = composite.extend(a0, s1, c);
  EXPECT_DOUBLE_EQ(c.static_probability, 0.5);
  EXPECT_EQ(c.dsht_violations, dsht.violations(s1));
  EXPECT_GT(c.dsht_violations, 0);
  const std::uint32_t a2 = composite.extend(a1, s2, c);
  EXPECT_DOUBLE_EQ(c.static_probability, 0.5);  // the same obstacle again: not counted twice
  EXPECT_EQ(c.dsht_violations, dsht.violations(s1) + dsht.violations(s2));
  const std::int64_t before = c.dsht_violations;
  composite.extend_hold(a2, s2.to, s2.t1, c);
  EXPECT_GT(c.dsht_violations, before);  // resting beyond the persistent plane

  // Every path to (4, 0) ends beyond the plane; the search spends its budget on the paths that
  // respect it and, with partial paths, returns the best of them: no violation, on its side.
  SearchRequest<double, 3> rq;
  rq.start = V3(0, 0, 1);
  rq.goal = V3(4, 0, 1);
  rq.bounds = Box(V3(-9, -9, 1), V3(9, 9, 1));
  rq.planar = true;
  rq.speed = 1.0;
  rq.max_expansions = 3000;
  rq.partial = true;
  statics.reset({}, kRobotHalf);
  SpatioTemporalSearch<double, 3> search;
  SearchResult<double, 3> res;
  EXPECT_EQ(search.search(rq, composite, res), Status::IterationLimit);
  ASSERT_TRUE(res.partial);
  EXPECT_EQ(res.cost.dsht_violations, 0);
  const V3 end = res.waypoints.back().position;
  EXPECT_LE(d.planes.back().shifted_for_box(kRobotHalf).signed_distance(end), 0.0);
  EXPECT_GT(end.x(), 0.4);  // it got as close as the plane allows
  // The static evaluator alone flies straight to the goal.
  ASSERT_EQ(search.search(rq, statics, res), Status::Ok);
  EXPECT_EQ(res.cost.dsht_violations, 0);
  EXPECT_EQ(res.waypoints.back().position, rq.goal);
}

TEST(PlannerDsht, SearchPrefersAPathThatRespectsTheDsht) {
  // The teammate hovers at (2, 0) until t = 1.5 s and then leaves along +y; our robot hovers at
  // the origin. Flying straight to (3, 0) crosses the early planes; the composite search waits
  // for the teammate to leave (a detour in space-time) and finds a path without violations.
  DshtParams dp;
  Curve3 other = Curve3::piecewise_linear({V3(2, 0, 1), V3(2, 0, 1), V3(2, 6, 1)}, {1.5, 2.0});
  Dsht<double, 3> d;
  ASSERT_EQ(compute_dsht(TimedTrajectory<double, 3>{hover(V3(0, 0, 1)), 0}, kRobotHalf, TimedTrajectory<double, 3>{other, 0},
                         kRobotHalf, dp, d),
            DshtBuild::Ok);
  const std::vector<const Dsht<double, 3>*> held{&d};
  const Box ws(V3(-10, -10, 0), V3(10, 10, 2));
  DshtSearchEvaluator<double, 3> dsht;
  dsht.reset(held, 0, kRobotHalf, ws);
  StaticObstacleEvaluator<double, 3> statics;
  std::vector<PlanningObstacle<double, 3>> none;
  statics.reset(none, kRobotHalf);
  CompositeEvaluator<double, 3> composite;
  composite.reset({&statics, &dsht});

  SearchRequest<double, 3> rq;
  rq.start = V3(0, 0, 1);
  rq.goal = V3(3, 0, 1);
  rq.bounds = Box(V3(-9, -9, 1), V3(9, 9, 1));
  rq.planar = true;
  rq.speed = 1.0;
  rq.max_expansions = 20000;
  SpatioTemporalSearch<double, 3> search;
  SearchResult<double, 3> straight, respectful;
  ASSERT_EQ(search.search(rq, statics, straight), Status::Ok);
  std::int64_t straight_violations = 0;
  for (std::size_t i = 1; i < straight.waypoints.size(); ++i)
    straight_violations += dsht.violations({straight.waypoints[i - 1].position, straight.waypoints[i].position,
                                            straight.waypoints[i - 1].time, straight.waypoints[i].time});
  EXPECT_GT(straight_violations, 0);
  ASSERT_EQ(search.search(rq, composite, respectful), Status::Ok);
  EXPECT_EQ(respectful.cost.dsht_violations, 0);
  EXPECT_GT(respectful.cost.distance_nm, straight.cost.distance_nm);  // the price: a longer path
  std::printf("[dsht search] straight %.2f m with %lld violations; respecting %.2f m, %.2f s, %zu expansions\n",
              straight.cost.distance_m(), static_cast<long long>(straight_violations), respectful.cost.distance_m(),
              respectful.cost.duration_s(), respectful.expansions);
}

// ---------------------------------------------------------------------------------------------
// Optimiser

TEST(PlannerDsht, DshtRowOnAFixedControlPointRefusesTheAttempt) {
  MediumHorizonParams prm;
  TrajectoryOptimizer<double, 3> opt(prm);
  qp::DualActiveSetSolver solver;
  std::vector<PathSegment<double, 3>> segs(2);
  segs[0].from = V3(0, 0, 1);
  segs[0].to = V3(1, 0, 1);
  segs[0].duration = 1.0;
  segs[1].from = V3(1, 0, 1);
  segs[1].to = V3(2, 0, 1);
  segs[1].duration = 1.0;
  OptimizationRequest<double, 3> rq;
  rq.position = V3(0, 0, 1);
  rq.velocity = V3(1, 0, 0);
  rq.half_extents = kRobotHalf;
  rq.position_bounds = Box(V3(-9, -9, 0.15), V3(9, 9, 1.85));
  rq.segments = segs;
  // The robot's box must stay in y >= 0.1 over [0, 0.5] s: its current box (y in ±0.25) breaks
  // that at P0, which no plan can move.
  TimedPlane<double, 3> tp;
  tp.plane = Hyperplane<double, 3>(V3(0, -1, 0), 0.1);  // -y + 0.1 <= 0
  tp.t0 = 0;
  tp.t1 = 0.5;
  tp.source = TimedPlaneSource::Dsht;
  std::vector<TimedPlane<double, 3>> planes{tp};
  rq.timed_planes = planes;
  PiecewiseCurve<double, 3> out;
  OptimizationStats st;
  EXPECT_EQ(opt.optimize(rq, solver, out, st), Status::Infeasible);
  EXPECT_GT(st.dsht_fixed_violations, 0);
  EXPECT_EQ(st.attempts, prm.max_duration_rescales + 1 + 2);
  EXPECT_EQ(st.dsht_refused_attempts, st.attempts);
  EXPECT_EQ(st.solves, 0);
  EXPECT_TRUE(out.empty());

  // The same plane from a moving obstacle: the fixed points' rows are skipped and counted, the
  // rest of the curve is optimised (the soft retry may be needed).
  planes[0].source = TimedPlaneSource::DynamicObstacle;
  EXPECT_EQ(opt.optimize(rq, solver, out, st), Status::Ok);
  EXPECT_GT(st.fixed_row_violations, 0);
  EXPECT_EQ(st.dsht_refused_attempts, 0);

  // A DSHT row broken by less than dsht_fixed_row_tolerance_m (inside the rows' 1 mm margin over
  // the DSHT itself) does not refuse the attempt.
  planes[0].source = TimedPlaneSource::Dsht;
  planes[0].plane = Hyperplane<double, 3>(V3(0, -1, 0), -0.25 + 0.2e-3);  // the box's edge 0.2 mm beyond
  EXPECT_EQ(opt.optimize(rq, solver, out, st), Status::Ok);
  EXPECT_EQ(st.dsht_refused_attempts, 0);
}

// ---------------------------------------------------------------------------------------------
// Planner inputs

struct DshtScene {
  Curve3 desired;
  std::vector<Teammate<double, 3>> teammates;
  MediumHorizonInput<double, 3> in;
};

void scene(DshtScene& s) {
  s.desired = Curve3::piecewise_linear_at_speed({V3(0, 0, 1), V3(6, 0, 1)}, 1.0);
  Teammate<double, 3> tm;
  tm.position = V3(1.5, 0.2, 1);
  tm.half_extents = kRobotHalf;
  s.teammates = {tm};
  s.in = MediumHorizonInput<double, 3>{};
  s.in.desired = &s.desired;
  s.in.position = V3(0, 0, 1);
  s.in.half_extents = kRobotHalf;
  s.in.workspace = Box(V3(-10, -10, 0), V3(10, 10, 2));
  s.in.teammates = s.teammates;
}

TEST(PlannerDsht, TeammatesAsObstaclesSwitch) {
  DshtScene s;
  scene(s);
  MediumHorizonOutput<double, 3> out;
  {
    MediumHorizonPlanner<double, 3> planner(MediumHorizonParams{});
    planner.plan(s.in, out);
    int teammates = 0;
    for (const auto& o : out.obstacles) teammates += o.source == ObstacleSource::Teammate;
    EXPECT_EQ(teammates, 1);
  }
  s.in.teammates = {};
  MediumHorizonPlanner<double, 3> planner(MediumHorizonParams{});
  ASSERT_EQ(planner.plan(s.in, out), Status::Ok);
  for (const auto& o : out.obstacles) EXPECT_NE(o.source, ObstacleSource::Teammate);
  EXPECT_EQ(out.dsht.held, 0);
  EXPECT_FALSE(out.search.cost.dsht_violations != 0);
}

TEST(PlannerDsht, PlanHonoursHeldDshtsThroughSearchAndRows) {
  // The teammate sits across the straight path (hovering, plan 0); the team's initial DSHT
  // separates the two. Without DSHT inputs (and without teammate boxes) the plan flies through
  // the teammate; with them, the plan satisfies the DSHT and the agent accepts it.
  std::vector<TeamMember<double, 3>> team(2);
  team[0].start_position = V3(0, 0, 1);
  team[1].start_position = V3(1.5, 0.2, 1);
  team[0].half_extents = team[1].half_extents = kRobotHalf;
  DshtAgent<double, 3> agent(DshtParams{}, 0, team, 0);
  DshtScene s;
  scene(s);
  s.in.teammates = {};
  MediumHorizonPlanner<double, 3> planner(MediumHorizonParams{});
  const TimeNs now = 100 * kMs;
  std::vector<TimedPlane<double, 3>> rows;
  std::vector<const Dsht<double, 3>*> held;
  agent.constraints_for_new_plan(now, rows);
  agent.held_dshts(held);
  s.in.desired_time = 0.1;
  s.in.timed_planes = rows;
  s.in.dshts = held;
  s.in.plan_start_ns = now;
  MediumHorizonOutput<double, 3> out;
  ASSERT_EQ(planner.plan(s.in, out), Status::Ok);
  EXPECT_EQ(out.dsht.held, 1);
  EXPECT_EQ(out.dsht.relevant, 1);
  EXPECT_GT(out.dsht.rows, 0);
  EXPECT_EQ(out.dsht.violations, 0);
  const TimedTrajectory<double, 3> traj{out.reference, now};
  EXPECT_LE(worst_side_distance(*held[0], traj, kRobotHalf, now, traj.end_ns() + 1000 * kMs, kMs), 0.0);
  EXPECT_EQ(agent.on_plan_success(out.reference, now), PlanVerdict::Accepted);
}

// ---------------------------------------------------------------------------------------------
// Closed loop: robots on a circle swap to the opposite points through the centre, MH only, ideal
// tracking, DSHT protocol over a channel with drops and delays (re-ordering).

struct TeamRun {
  int robots = 0, arrived = 0;
  double last_arrival_s = 0;
  std::uint64_t plans = 0, ok = 0, accepted = 0, rejected = 0, failures[3] = {0, 0, 0};
  std::uint64_t overlaps = 0, side_violations = 0, samples = 0;
  std::uint64_t refused = 0, timed_planes = 0, rows = 0, violating_paths = 0, relevant = 0;
  std::uint64_t messages = 0, dropped = 0;
};

const Box kTeamWorkspace(V3(-10, -10, 0), V3(10, 10, 2));

/// Robot `agent`'s planning instant at `t` from its executing reference (p, v, a): the plan with
/// its DSHT rows and held DSHTs, every held DSHT checked over the plan, the agent's verdict; all
/// tallied into `res`.
void plan_instant(TimeNs t, const Curve3& desired, const V3& p, const V3& v, const V3& a, DshtAgent<double, 3>& agent,
                  MediumHorizonPlanner<double, 3>& planner, std::vector<TimedPlane<double, 3>>& rows,
                  std::vector<const Dsht<double, 3>*>& held, MediumHorizonOutput<double, 3>& out, TeamRun& res) {
  const V3 half = kRobotHalf;
  const TimeNs sample = 5 * kMs;
  ++res.plans;
  rows.clear();
  agent.constraints_for_new_plan(t, rows);
  agent.held_dshts(held);
  MediumHorizonInput<double, 3> in;
  in.desired = &desired;
  in.desired_time = ns_to_seconds(t);
  in.position = p;
  in.velocity = v;
  in.acceleration = a;
  in.half_extents = half;
  in.workspace = kTeamWorkspace;
  in.timed_planes = rows;
  in.dshts = held;
  in.plan_start_ns = t;
  const Status st = planner.plan(in, out);
  res.timed_planes += rows.size();
  res.rows += static_cast<std::uint64_t>(out.dsht.rows);
  res.refused += out.dsht.refused_attempts > 0 && out.dsht.refused_attempts == out.optimization.attempts;
  res.relevant += static_cast<std::uint64_t>(out.dsht.relevant);
  if (st == Status::Ok) {
    ++res.ok;
    res.violating_paths += out.dsht.violations > 0;
    // Every held DSHT at 5 ms samples over the plan and 1 s of rest after it.
    const TimedTrajectory<double, 3> traj{out.reference, t};
    for (const auto* d : held) {
      const TimeNs to = traj.end_ns() + 1000 * kMs;
      res.samples += static_cast<std::uint64_t>((to - t) / sample + 1);
      res.side_violations += worst_side_distance(*d, traj, half, t, to, sample) > 0.0;
    }
    if (agent.on_plan_success(out.reference, t) == PlanVerdict::Accepted) ++res.accepted;
    else ++res.rejected;
  } else {
    ++res.failures[static_cast<int>(out.failed_stage)];
  }
}

TeamRun run_team(int n, double radius, std::uint64_t seed, double drop_p, TimeNs max_delay, double duration_s) {
  Rng rng = Rng(seed).stream("planner_dsht_swap");
  TeamRun res;
  res.robots = n;
  const V3 half = kRobotHalf;
  std::vector<TeamMember<double, 3>> team(static_cast<std::size_t>(n));
  std::vector<V3> goal(static_cast<std::size_t>(n));
  std::vector<Curve3> desired(static_cast<std::size_t>(n));
  for (int r = 0; r < n; ++r) {
    const double a = 2 * M_PI * r / n + 0.1;
    team[static_cast<std::size_t>(r)].start_position = V3(radius * std::cos(a), radius * std::sin(a), 1.0);
    team[static_cast<std::size_t>(r)].half_extents = half;
    goal[static_cast<std::size_t>(r)] = V3(-radius * std::cos(a), -radius * std::sin(a), 1.0);
    desired[static_cast<std::size_t>(r)] =
        Curve3::piecewise_linear_at_speed({team[static_cast<std::size_t>(r)].start_position, goal[static_cast<std::size_t>(r)]}, 1.0);
  }
  MediumHorizonParams prm;
  std::vector<DshtAgent<double, 3>> agents;
  std::vector<std::unique_ptr<MediumHorizonPlanner<double, 3>>> planners;
  for (int r = 0; r < n; ++r) {
    agents.emplace_back(DshtParams{}, r, team, 0);
    planners.push_back(std::make_unique<MediumHorizonPlanner<double, 3>>(prm));
  }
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
  for (int r = 0; r < n; ++r) q.push({rng.uniform_int(1, period), seq++, r, -1});
  std::vector<comm::PlanBroadcast<double, 3>> msgs;
  std::vector<TimedPlane<double, 3>> rows;
  std::vector<const Dsht<double, 3>*> held;
  std::vector<double> arrival(static_cast<std::size_t>(n), -1);
  MediumHorizonOutput<double, 3> out;
  const TimeNs end = seconds_to_ns(duration_s);
  TimeNs next_sample = 0;
  const TimeNs sample = 5 * kMs;
  auto check_overlaps_until = [&](TimeNs t_end) {
    for (; next_sample <= t_end; next_sample += sample)
      for (int i = 0; i < n; ++i) {
        const V3 pi = agents[static_cast<std::size_t>(i)].executing().position(next_sample);
        for (int j = i + 1; j < n; ++j) {
          const V3 pj = agents[static_cast<std::size_t>(j)].executing().position(next_sample);
          res.overlaps += Box(pi - half, pi + half).overlaps_interior(Box(pj - half, pj + half));
        }
      }
  };
  while (!q.empty() && q.top().t <= end) {
    const Event ev = q.top();
    q.pop();
    check_overlaps_until(ev.t);
    auto& agent = agents[static_cast<std::size_t>(ev.robot)];
    if (ev.msg >= 0) {
      agent.on_message(msgs[static_cast<std::size_t>(ev.msg)], ev.t);
      continue;
    }
    q.push({ev.t + period, seq++, ev.robot, -1});
    const auto& exec = agent.executing();
    const double lt = exec.local_time(ev.t);
    const V3 p = exec.curve.eval(lt), v = exec.curve.eval(lt, 1), a = exec.curve.eval(lt, 2);
    const V3 g = goal[static_cast<std::size_t>(ev.robot)];
    const bool at_goal = (p - g).norm() < 0.1;
    if (at_goal && arrival[static_cast<std::size_t>(ev.robot)] < 0) arrival[static_cast<std::size_t>(ev.robot)] = ns_to_seconds(ev.t);
    if (!at_goal || v.norm() > 0.05) {
      plan_instant(ev.t, desired[static_cast<std::size_t>(ev.robot)], p, v, a, agent,
                   *planners[static_cast<std::size_t>(ev.robot)], rows, held, out, res);
    }
    // Broadcast every period (also after a failure or at the goal: fresh listings let the
    // teammates prune).
    msgs.emplace_back();
    agent.make_broadcast(msgs.back(), ev.t);
    for (int to = 0; to < n; ++to) {
      if (to == ev.robot) continue;
      ++res.messages;
      if (rng.bernoulli(drop_p)) {
        ++res.dropped;
        continue;
      }
      q.push({ev.t + rng.uniform_int(0, max_delay), seq++, to, static_cast<int>(msgs.size() - 1)});
    }
  }
  check_overlaps_until(end);
  for (int r = 0; r < n; ++r) {
    if (arrival[static_cast<std::size_t>(r)] < 0) continue;
    ++res.arrived;
    res.last_arrival_s = std::max(res.last_arrival_s, arrival[static_cast<std::size_t>(r)]);
  }
  return res;
}

void print(const char* name, std::uint64_t seed, const TeamRun& r) {
  std::printf(
      "[%s seed=%llu] arrived %d/%d (last %.1f s), plans %llu: ok %llu (accepted %llu, rejected %llu), failed goal/search/opt "
      "%llu/%llu/%llu (DSHT-refused %llu); paths with violations %llu; TimedPlanes/plan %.0f, DSHT rows/ok plan %.0f, "
      "relevant DSHTs/plan %.1f; messages %llu (dropped %llu); overlaps %llu, side violations %llu\n",
      name, (unsigned long long)seed, r.arrived, r.robots, r.last_arrival_s, (unsigned long long)r.plans,
      (unsigned long long)r.ok, (unsigned long long)r.accepted, (unsigned long long)r.rejected,
      (unsigned long long)r.failures[0], (unsigned long long)r.failures[1], (unsigned long long)r.failures[2],
      (unsigned long long)r.refused, (unsigned long long)r.violating_paths,
      r.plans ? double(r.timed_planes) / double(r.plans) : 0.0, r.ok ? double(r.rows) / double(r.ok) : 0.0,
      r.plans ? double(r.relevant) / double(r.plans) : 0.0, (unsigned long long)r.messages, (unsigned long long)r.dropped,
      (unsigned long long)r.overlaps, (unsigned long long)r.side_violations);
}

TEST(PlannerDsht, TwoRobotsHeadOnEveryAcceptedPlanSatisfiesTheHeldDshts) {
  for (const double drop : {0.0, 0.5}) {
    for (std::uint64_t seed = 1; seed <= test::volume(3, 1); ++seed) {
      const TeamRun r = run_team(2, 3.0, seed, drop, drop > 0 ? 1000 * kMs : 0, 20.0);
      print(drop > 0 ? "head-on faulty" : "head-on", seed, r);
      EXPECT_GT(r.ok, 0u);
      EXPECT_EQ(r.side_violations, 0u);
      EXPECT_EQ(r.rejected, 0u);  // the rows are at least as strict as the agent's check
      EXPECT_EQ(r.overlaps, 0u);
    }
  }
}

TEST(PlannerDsht, ClosedLoopSwapThroughTheCentreUnderAFaultyChannel) {
  int all = 0, arrived = 0, robots = 0;
  const std::uint64_t seeds = test::volume(10, 1);
  for (std::uint64_t seed = 1; seed <= seeds; ++seed) {
    const TeamRun r = run_team(4, 3.0, seed, 0.5, 1000 * kMs, 20.0);
    print("swap n=4 drop=0.5 delay<=1s", seed, r);
    EXPECT_EQ(r.overlaps, 0u);
    EXPECT_EQ(r.side_violations, 0u);
    EXPECT_EQ(r.rejected, 0u);
    all += r.arrived == r.robots;
    arrived += r.arrived;
    robots += r.robots;
  }
  std::printf("[swap n=4] robots arrived %d/%d; all arrived in %d of %llu seeds\n", arrived, robots, all,
              (unsigned long long)seeds);
}

}  // namespace
}  // namespace mrnav::mh
