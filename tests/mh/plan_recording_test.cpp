// The plan record format, version 3 (mrnav/mh/recording.hpp): moving obstacles with their
// behaviour hypotheses (a repulsive one among them), DSHT rows and held DSHTs and the planner's
// parameters round-trip exactly (write -> read -> write gives the same text), replaying a record
// gives the same plan as the original call, version 1 and 2 records are still read and malformed input
// is reported with its source, line, record and what was expected.
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "mrnav/mh/recording.hpp"

namespace mrnav::mh {
namespace {

using V = Eigen::Vector3d;
using B = AlignedBox<double, 3>;

// A plan input with everything the planner reads, and its storage.
struct RecordingScene {
  PiecewiseCurve<double, 3> desired;
  std::vector<B> boxes;
  std::vector<double> probabilities;
  std::vector<Teammate<double, 3>> teammates;
  std::vector<PredictedObstacle<double, 3>> obstacles;
  std::vector<TimedPlane<double, 3>> rows;
  std::vector<Dsht<double, 3>> dshts;
  std::vector<const Dsht<double, 3>*> held;
  MediumHorizonParams params;
  MediumHorizonInput<double, 3> in;

  RecordingScene() {
    const V half(0.25, 0.25, 0.15);
    desired = PiecewiseCurve<double, 3>::piecewise_linear_at_speed({V(0, 0, 1), V(8, 0.3, 1.1)}, 1.0);
    boxes = {B(V(1.6, 0.7, 0), V(2.1, 1.3, 6)), B(V(3.4, -1.4, 0), V(3.9, -0.8, 6)), B(V(5.5, 0.9, 0), V(6.1, 1.4, 6))};
    probabilities = {1.0, 0.9, 0.75};
    teammates.push_back({V(5, -2.5, 1), half});

    // Moving obstacles: several hypotheses each, a repulsive one (interactive) among them.
    PredictedObstacle<double, 3> a;
    a.id = 7;
    a.position = V(2.6, 1.6, 1.0);
    a.velocity = V(0.02, -0.3, 0);
    a.half_extents = V(0.35, 0.35, 0.35);
    a.hypotheses[0] = {BehaviorModel<double, 3>(MovementModel<double, 3>::constant_velocity(a.velocity)), 0.55};
    a.hypotheses[1] = {BehaviorModel<double, 3>(MovementModel<double, 3>::constant_velocity(a.velocity),
                                                InteractionModel<double, 3>::repulsive(0.4, 2.0, 4.0, 2.0)),
                       0.35};
    // Fields of other kinds set too (not read by the planner, but the record keeps the whole model).
    BehaviorModel<double, 3> odd(MovementModel<double, 3>::zero());
    odd.movement.velocity = V(0.1, -0.0, 0.2);
    odd.movement.clockwise = true;
    odd.movement.slowdown_radius_m = 0.25;
    odd.interaction.exponent = 3;
    odd.interaction.cutoff_m = 2.5;
    a.hypotheses[2] = {odd, 0.1};
    a.num_hypotheses = 3;
    PredictedObstacle<double, 3> b;
    b.id = 12;
    b.position = V(4.2, -1.2, 1.1);
    b.half_extents = V(0.4, 0.4, 0.4);
    const BehaviorModel<double, 3> rot(MovementModel<double, 3>::rotation(V(0.5, -4, 0), 0.3, true));
    b.velocity = rot.velocity(b.position);
    b.hypotheses[0] = {rot, 0.6};
    b.hypotheses[1] = {BehaviorModel<double, 3>(MovementModel<double, 3>::goal_attractive(V(4, 2, 1.1), 0.3, 0.5)), 0.25};
    b.hypotheses[2] = {BehaviorModel<double, 3>(MovementModel<double, 3>::goal_attractive(V(4, 2, 1.1), 0.3, 0.5),
                                                InteractionModel<double, 3>::repulsive(0.3, 1.5)),
                       0.15};
    b.num_hypotheses = 3;
    obstacles = {a, b};

    // DSHTs with a teammate crossing ahead: the own previous plan along the desired line, the
    // teammate's from (5, -2.5) to (5, 3) at 1 m/s, both from t = 0; the new plan starts at 1 s.
    TimedTrajectory<double, 3> own, other;
    own.curve = PiecewiseCurve<double, 3>::piecewise_linear_at_speed({V(0, 0, 1), V(8, 0.3, 1.1)}, 1.0);
    other.curve = PiecewiseCurve<double, 3>::piecewise_linear_at_speed({V(5, -2.5, 1), V(5, 3, 1)}, 1.0);
    const DshtParams dp;
    Dsht<double, 3> d;
    EXPECT_EQ((compute_dsht<double, 3>(own, half, other, half, dp, d)), DshtBuild::Ok);
    d.own_plan = 3;
    d.other_plan = 41;
    dshts.push_back(d);
    Dsht<double, 3> hover;  // an older one: both hovering apart (a single run of equal planes)
    TimedTrajectory<double, 3> h0, h1;
    h0.curve = PiecewiseCurve<double, 3>::piecewise_linear({V(0, 0, 1)}, {});
    h1.curve = PiecewiseCurve<double, 3>::piecewise_linear({V(0, 3, 1)}, {});
    EXPECT_EQ((compute_dsht<double, 3>(h0, half, h1, half, dp, hover)), DshtBuild::Ok);
    hover.own_plan = 2;
    hover.other_plan = 40;
    dshts.push_back(hover);
    const TimeNs start = 1'000'000'000;
    for (std::size_t k = 0; k < dshts.size(); ++k) {
      append_timed_planes<double, 3>(dshts[k], start, dp.plane_margin_m, 1, half, nullptr, rows);
      held.push_back(&dshts[k]);
    }

    params.dynamic_wait = true;             // not the default: the replay must use the recorded params
    in.desired = &desired;
    in.desired_time = 1.0;
    in.position = own.curve.eval(1.0);
    in.velocity = own.curve.eval(1.0, 1);
    in.acceleration = V(0.01, -0.02, 0);
    in.half_extents = half;
    in.workspace = B(V(-15, -15, 0), V(15, 15, 6));
    in.static_boxes = boxes;
    in.static_probabilities = probabilities;
    in.teammates = teammates;
    in.dynamic_obstacles = obstacles;
    in.timed_planes = rows;
    in.dshts = held;
    in.plan_start_ns = start;
  }
};

std::string text_of(const MediumHorizonInput<double, 3>& in, const MediumHorizonParams* params) {
  std::ostringstream ss;
  write_plan_input(ss, in, "scene_r0_t1000", params);
  return ss.str();
}

void expect_same_plan(const MediumHorizonOutput<double, 3>& a, const MediumHorizonOutput<double, 3>& b) {
  EXPECT_EQ(a.status, b.status);
  EXPECT_EQ(a.failed_stage, b.failed_stage);
  ASSERT_EQ(a.reference.num_pieces(), b.reference.num_pieces());
  for (std::size_t i = 0; i < a.reference.num_pieces(); ++i) {
    EXPECT_EQ(a.reference.piece(i).duration(), b.reference.piece(i).duration()) << i;
    EXPECT_EQ(a.reference.piece(i).control_points(), b.reference.piece(i).control_points()) << i;
  }
  EXPECT_EQ(a.goal, b.goal);
  EXPECT_EQ(a.search.expansions, b.search.expansions);
  EXPECT_EQ(a.dynamic.hypotheses_considered, b.dynamic.hypotheses_considered);
  EXPECT_EQ(a.dynamic.interactive_hypotheses, b.dynamic.interactive_hypotheses);
  EXPECT_EQ(a.dynamic.rows, b.dynamic.rows);
  EXPECT_EQ(a.dynamic.probability, b.dynamic.probability);
  EXPECT_EQ(a.dsht.held, b.dsht.held);
  EXPECT_EQ(a.dsht.relevant, b.dsht.relevant);
  EXPECT_EQ(a.dsht.timed_planes, b.dsht.timed_planes);
  EXPECT_EQ(a.dsht.violations, b.dsht.violations);
  EXPECT_EQ(a.dsht.rows, b.dsht.rows);
  EXPECT_EQ(a.optimization.inequalities, b.optimization.inequalities);
}

TEST(PlanRecording, RoundTripWithMovingObstaclesAndDshtsIsExact) {
  const RecordingScene s;
  const std::string first = text_of(s.in, &s.params);
  std::istringstream is(first);
  const auto back = read_plan_inputs(is);
  ASSERT_EQ(back.size(), 1u);
  const RecordedPlanInput& r = back[0];
  EXPECT_EQ(r.version, 3);
  EXPECT_EQ(r.name, "scene_r0_t1000");
  // Field by field.
  ASSERT_EQ(r.dynamic_obstacles.size(), s.obstacles.size());
  for (std::size_t i = 0; i < s.obstacles.size(); ++i) {
    const auto& a = s.obstacles[i];
    const auto& b = r.dynamic_obstacles[i];
    EXPECT_EQ(a.id, b.id);
    EXPECT_EQ(a.position, b.position);
    EXPECT_EQ(a.velocity, b.velocity);
    EXPECT_EQ(a.half_extents, b.half_extents);
    ASSERT_EQ(a.num_hypotheses, b.num_hypotheses);
    for (int h = 0; h < a.num_hypotheses; ++h) {
      EXPECT_EQ(a.hypotheses[h].probability, b.hypotheses[h].probability);
      EXPECT_TRUE(a.hypotheses[h].model == b.hypotheses[h].model) << i << " " << h;
    }
  }
  ASSERT_EQ(r.timed_planes.size(), s.rows.size());
  for (std::size_t i = 0; i < s.rows.size(); ++i) {
    EXPECT_EQ(r.timed_planes[i].plane.normal, s.rows[i].plane.normal);
    EXPECT_EQ(r.timed_planes[i].plane.offset, s.rows[i].plane.offset);
    EXPECT_EQ(r.timed_planes[i].t0, s.rows[i].t0);
    EXPECT_EQ(r.timed_planes[i].t1, s.rows[i].t1);
    EXPECT_EQ(r.timed_planes[i].source, s.rows[i].source);
    EXPECT_EQ(r.timed_planes[i].group, s.rows[i].group);
  }
  ASSERT_EQ(r.dshts.size(), s.dshts.size());
  for (std::size_t i = 0; i < s.dshts.size(); ++i) {
    EXPECT_EQ(r.dshts[i].own_plan, s.dshts[i].own_plan);
    EXPECT_EQ(r.dshts[i].other_plan, s.dshts[i].other_plan);
    EXPECT_EQ(r.dshts[i].first_ns, s.dshts[i].first_ns);
    EXPECT_EQ(r.dshts[i].window_ns, s.dshts[i].window_ns);
    ASSERT_EQ(r.dshts[i].planes.size(), s.dshts[i].planes.size());
    for (std::size_t k = 0; k < s.dshts[i].planes.size(); ++k) {
      EXPECT_EQ(r.dshts[i].planes[k].normal, s.dshts[i].planes[k].normal);
      EXPECT_EQ(r.dshts[i].planes[k].offset, s.dshts[i].planes[k].offset);
    }
  }
  EXPECT_EQ(r.plan_start_ns, s.in.plan_start_ns);
  EXPECT_EQ(r.static_probabilities, s.probabilities);
  ASSERT_TRUE(r.params.has_value());
  EXPECT_EQ(params_to_text(*r.params), params_to_text(s.params));
  EXPECT_TRUE(r.params->dynamic_wait);
  // write -> read -> write: the same text (also through the RecordedPlanInput overload).
  EXPECT_EQ(text_of(r.input(), &*r.params), first);
  std::ostringstream again;
  write_plan_input(again, r);
  EXPECT_EQ(again.str(), first);
  // Without params: "params 0", read back as none.
  std::istringstream no_params(text_of(s.in, nullptr));
  const auto np = read_plan_inputs(no_params);
  ASSERT_EQ(np.size(), 1u);
  EXPECT_FALSE(np[0].params.has_value());
}

TEST(PlanRecording, ReplayGivesTheSamePlan) {
  const RecordingScene s;
  MediumHorizonPlanner<double, 3> original(s.params);
  MediumHorizonOutput<double, 3> o1;
  original.plan(s.in, o1);
  // The scene exercises what the record must carry.
  EXPECT_EQ(o1.status, Status::Ok);
  EXPECT_GT(o1.dynamic.hypotheses_considered, 2);
  EXPECT_GT(o1.dynamic.interactive_hypotheses, 0);
  EXPECT_EQ(o1.dsht.held, 2);
  EXPECT_GT(o1.dsht.relevant, 0);
  EXPECT_GT(o1.dsht.timed_planes, 0);
  EXPECT_GT(o1.dsht.rows, 0);

  std::istringstream is(text_of(s.in, &s.params));
  const auto back = read_plan_inputs(is);
  ASSERT_EQ(back.size(), 1u);
  ASSERT_TRUE(back[0].params.has_value());
  MediumHorizonPlanner<double, 3> replay(*back[0].params);
  MediumHorizonOutput<double, 3> o2;
  replay.plan(back[0].input(), o2);
  expect_same_plan(o1, o2);
  // A copy of the record views its own DSHTs.
  const RecordedPlanInput copy = back[0];
  MediumHorizonOutput<double, 3> o3;
  replay.plan(copy.input(), o3);
  expect_same_plan(o1, o3);
}

TEST(PlanRecording, ReadsVersion1) {
  std::istringstream is(
      "mrnav_plan 1 old\n"
      "desired 1\n4 2 0 0 1 4 0 1\n"
      "desired_time 0.5\nposition 0.5 0 1\nvelocity 1 0 0\nacceleration 0 0 0\nhalf_extents 0.25 0.25 0.15\n"
      "workspace -15 -15 0 15 15 6\nstatic_boxes 1\n 2 -0.5 0 2.5 0.5 6\nprobabilities 0\nteammates 0\nend\n");
  const auto v = read_plan_inputs(is);
  ASSERT_EQ(v.size(), 1u);
  EXPECT_EQ(v[0].version, 1);
  EXPECT_EQ(v[0].name, "old");
  EXPECT_TRUE(v[0].dynamic_obstacles.empty());
  EXPECT_TRUE(v[0].dshts.empty());
  EXPECT_FALSE(v[0].params.has_value());
  MediumHorizonPlanner<double, 3> planner(MediumHorizonParams{});
  MediumHorizonOutput<double, 3> out;
  EXPECT_EQ(planner.plan(v[0].input(), out), Status::Ok);
  // Written again it is a version 3 record with empty sections.
  std::ostringstream os;
  write_plan_input(os, v[0]);
  EXPECT_NE(os.str().find("mrnav_plan 3 old\n"), std::string::npos);
  EXPECT_NE(os.str().find("dynamic_obstacles 0\n"), std::string::npos);
}

TEST(PlanRecording, ReadsVersion2) {
  // Version 2 teammate lines carry a velocity, which is skipped. A record whose planner ignored its
  // teammates (the retired param teammates_as_obstacles false) reads back without them.
  const std::string head =
      "mrnav_plan 2 old\ndesired 1\n4 2 0 0 1 4 0 1\ndesired_time 0\nposition 0 0 1\nvelocity 0 0 0\n"
      "acceleration 0 0 0\nhalf_extents 0.25 0.25 0.15\nworkspace -15 -15 0 15 15 6\nstatic_boxes 0\n"
      "probabilities 0\nteammates 1\n 2 0 1 0.5 0 0 0.25 0.25 0.15\ndynamic_obstacles 0\ntimed_planes 0\n"
      "plan_start_ns 0\ndshts 0\n";
  for (const char* flag : {"true", "false"}) {
    std::istringstream is(head + "params 2\nteammates_as_obstacles " + flag + "\nmax_pieces 4\nend\n");
    const auto v = read_plan_inputs(is);
    ASSERT_EQ(v.size(), 1u);
    EXPECT_EQ(v[0].version, 2);
    ASSERT_TRUE(v[0].params.has_value());
    EXPECT_EQ(v[0].params->max_pieces, 4);
    if (std::string(flag) == "true") {
      ASSERT_EQ(v[0].teammates.size(), 1u);
      EXPECT_EQ(v[0].teammates[0].position, V(2, 0, 1));
      EXPECT_EQ(v[0].teammates[0].half_extents, V(0.25, 0.25, 0.15));
    } else {
      EXPECT_TRUE(v[0].teammates.empty());
    }
  }
  // In version 3 the retired key is an unknown key.
  std::string v3 = head + "params 1\nteammates_as_obstacles false\nend\n";
  v3.replace(v3.find("mrnav_plan 2"), 12, "mrnav_plan 3");
  v3.replace(v3.find(" 2 0 1 0.5 0 0 "), 15, " 2 0 1 ");
  std::istringstream is(v3);
  EXPECT_THROW(read_plan_inputs(is), std::runtime_error);
}

std::string error_of(const std::string& text) {
  std::istringstream is(text);
  try {
    read_plan_inputs(is, "rec.txt");
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(PlanRecording, MalformedInputNamesSourceLineRecordAndExpectation) {
  const RecordingScene s;
  const std::string good = text_of(s.in, &s.params);
  // Two records; break the second one's first interaction kind.
  const std::string two = good + good;
  std::string bad = two;
  const std::size_t at = bad.find("repulsive", good.size());
  ASSERT_NE(at, std::string::npos);
  bad.replace(at, 9, "repulsve");
  const long line = 1 + static_cast<long>(std::count(bad.begin(), bad.begin() + static_cast<std::ptrdiff_t>(at), '\n'));
  const std::string e = error_of(bad);
  EXPECT_NE(e.find("rec.txt:" + std::to_string(line) + " "), std::string::npos) << e;
  EXPECT_NE(e.find("record 2 'scene_r0_t1000'"), std::string::npos) << e;
  EXPECT_NE(e.find("expected a movement parameter name or an interaction kind (none, repulsive)"), std::string::npos) << e;
  EXPECT_NE(e.find("'repulsve'"), std::string::npos) << e;
  // Truncated: the end of input is named.
  const std::string t = error_of(good.substr(0, good.find("params")));
  EXPECT_NE(t.find("expected 'params', got end of input"), std::string::npos) << t;
  // A bad number, an unknown params key, a wrong version.
  std::string n = good;
  n.replace(n.find("plan_start_ns ") + 14, 1, "x");
  EXPECT_NE(error_of(n).find("expected plan_start_ns (an integer"), std::string::npos) << error_of(n);
  std::string k = good;
  k.replace(k.find("lookahead_s"), 11, "lookahead_x");
  EXPECT_NE(error_of(k).find("expected a MediumHorizonParams key, got 'lookahead_x'"), std::string::npos) << error_of(k);
  std::string ver = good;
  ver.replace(ver.find("mrnav_plan 3"), 12, "mrnav_plan 4");
  EXPECT_NE(error_of(ver).find("rec.txt:1 (record 1): expected the plan record version"), std::string::npos) << error_of(ver);
  // A missing file names the file.
  try {
    read_plan_inputs(std::string("/nonexistent/plans.txt"));
    ADD_FAILURE();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/plans.txt"), std::string::npos);
  }
}

}  // namespace
}  // namespace mrnav::mh
