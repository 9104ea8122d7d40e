// Recorded MH problems (benchmarks/data): the text format round-trips QP instances and plan
// inputs exactly, and on every recorded QP the default backend (the dual active-set solver, the
// benchmark's winner) agrees with the NLopt SLSQP baseline: both optimal (feasible), objectives
// within tolerance; replaying the recorded plan inputs gives successful plans.
#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "mrnav/core/rng.hpp"
#include "mrnav/mh/recording.hpp"
#include "mrnav/qp/dual_active_set.hpp"
#include "mrnav/qp/generators.hpp"
#include "mrnav/qp/nlopt_slsqp.hpp"

namespace mrnav::mh {
namespace {

const std::string kData = std::string(MRNAV_SOURCE_DIR) + "/benchmarks/data";

void expect_same(const qp::Problem& a, const qp::Problem& b) {
  EXPECT_EQ(a.H, b.H);
  EXPECT_EQ(a.g, b.g);
  EXPECT_EQ(a.A_eq.rows(), b.A_eq.rows());
  if (a.A_eq.rows() > 0) {
    EXPECT_EQ(a.A_eq, b.A_eq);
  }
  EXPECT_EQ(a.b_eq, b.b_eq);
  EXPECT_EQ(a.A_in.rows(), b.A_in.rows());
  if (a.A_in.rows() > 0) {
    EXPECT_EQ(a.A_in, b.A_in);
  }
  EXPECT_EQ(a.b_in, b.b_in);
  EXPECT_EQ(a.lb, b.lb);
  EXPECT_EQ(a.ub, b.ub);
}

TEST(QpInstances, RoundTripIsExact) {
  Rng rng(3);
  std::stringstream ss;
  std::vector<qp::Problem> ps;
  for (int i = 0; i < 5; ++i) ps.push_back(qp::spline_problem(rng));
  ps.push_back(qp::random_feasible_problem(rng, 7, 2, 9, true));
  ps.back().lb[0] = -std::numeric_limits<double>::infinity();
  ps.back().ub[1] = std::numeric_limits<double>::infinity();
  ps.push_back(qp::halfspace_problem(rng));
  for (std::size_t i = 0; i < ps.size(); ++i) write_qp_instance(ss, ps[i], "p" + std::to_string(i));
  const auto back = read_qp_instances(ss);
  ASSERT_EQ(back.size(), ps.size());
  for (std::size_t i = 0; i < ps.size(); ++i) {
    EXPECT_EQ(back[i].name, "p" + std::to_string(i));
    expect_same(ps[i], back[i].problem);
  }
}

TEST(QpInstances, MalformedInputThrows) {
  std::stringstream ss("mrnav_qp 1 x\nn 2 eq 0 in 0\nH 1\n0 5 1.0\n");
  EXPECT_THROW(read_qp_instances(ss), std::runtime_error);
  std::stringstream s2("garbage");
  EXPECT_THROW(read_qp_instances(s2), std::runtime_error);
  EXPECT_THROW(read_qp_instances(std::string("/nonexistent/file")), std::runtime_error);
}

TEST(QpInstances, PlanInputRoundTrip) {
  RecordedPlanInput r;
  r.desired = PiecewiseCurve<double, 3>::piecewise_linear_at_speed({Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(3, 0.1, 1.2)}, 1.0);
  r.desired_time = 0.3;
  r.position = Eigen::Vector3d(0.1, 0.2, 1.0);
  r.velocity = Eigen::Vector3d(0.5, 0, 0.1);
  r.acceleration = Eigen::Vector3d(0.01, -0.2, 0);
  r.half_extents = Eigen::Vector3d(0.25, 0.25, 0.15);
  r.workspace = AlignedBox<double, 3>(Eigen::Vector3d(-15, -15, 0), Eigen::Vector3d(15, 15, 6));
  r.static_boxes.push_back(AlignedBox<double, 3>(Eigen::Vector3d(1, 1, 0), Eigen::Vector3d(1.2, 1.6, 6)));
  r.static_probabilities.push_back(0.7);
  Teammate<double, 3> tm;
  tm.position = Eigen::Vector3d(2, 2, 1);
  tm.half_extents = Eigen::Vector3d(0.25, 0.25, 0.15);
  r.teammates.push_back(tm);
  std::stringstream ss;
  write_plan_input(ss, r.input(), "x");
  const auto back = read_plan_inputs(ss);
  ASSERT_EQ(back.size(), 1u);
  const auto& b = back[0];
  EXPECT_EQ(b.name, "x");
  ASSERT_EQ(b.desired.num_pieces(), r.desired.num_pieces());
  EXPECT_EQ(b.desired.piece(0).control_points(), r.desired.piece(0).control_points());
  EXPECT_EQ(b.desired.duration(), r.desired.duration());
  EXPECT_EQ(b.desired_time, r.desired_time);
  EXPECT_EQ(b.position, r.position);
  EXPECT_EQ(b.velocity, r.velocity);
  EXPECT_EQ(b.acceleration, r.acceleration);
  EXPECT_EQ(b.workspace, r.workspace);
  ASSERT_EQ(b.static_boxes.size(), 1u);
  EXPECT_EQ(b.static_boxes[0], r.static_boxes[0]);
  EXPECT_EQ(b.static_probabilities, r.static_probabilities);
  ASSERT_EQ(b.teammates.size(), 1u);
  EXPECT_EQ(b.teammates[0].position, tm.position);
  // Same plan from both.
  MediumHorizonPlanner<double, 3> planner(MediumHorizonParams{});
  MediumHorizonOutput<double, 3> o1, o2;
  ASSERT_EQ(planner.plan(r.input(), o1), Status::Ok);
  ASSERT_EQ(planner.plan(b.input(), o2), Status::Ok);
  EXPECT_EQ(o1.reference.piece(0).control_points(), o2.reference.piece(0).control_points());
}

// The winner (default) against the baseline on every recorded instance.
TEST(QpInstances, DualActiveSetMatchesNloptOnRecordedSet) {
  std::vector<RecordedQp> all;
  for (const char* f : {"/mh_qp_forest.txt", "/mh_qp_maze.txt"}) {
    const auto v = read_qp_instances(kData + f);
    all.insert(all.end(), v.begin(), v.end());
  }
  ASSERT_GE(all.size(), 20u);
  qp::DualActiveSetSolver das;
  qp::NloptSlsqpSolver nlopt;
  const MediumHorizonParams params;
  qp::Options o;
  o.feasibility_tol = params.qp_feasibility_tol;
  o.max_iterations = params.qp_max_iterations;
  int optimal = 0;
  for (const auto& r : all) {
    const qp::Result a = das.solve(r.problem, o);
    const qp::Result b = nlopt.solve(r.problem, o);
    // Infeasible instances (hard attempts before a soft retry) are recorded too: both must say so.
    if (a.status != qp::Status::Optimal || b.status != qp::Status::Optimal) {
      EXPECT_EQ(a.status, qp::Status::Infeasible) << r.name;
      EXPECT_EQ(b.status, qp::Status::Infeasible) << r.name;
      continue;
    }
    ++optimal;
    const double thr = qp::violation_threshold(o, a.x);
    EXPECT_LE(qp::max_violation(r.problem, a.x), thr) << r.name;
    EXPECT_LE(qp::max_violation(r.problem, b.x), qp::violation_threshold(o, b.x)) << r.name;
    EXPECT_NEAR(a.objective, b.objective, 1e-6 * std::max(1.0, std::abs(a.objective))) << r.name;
    EXPECT_LE(a.objective, b.objective + 1e-9 * std::max(1.0, std::abs(a.objective))) << r.name;  // exact method
  }
  EXPECT_GE(optimal, 15);
}

TEST(QpInstances, RecordedPlansReplay) {
  for (const char* f : {"/mh_plan_forest.txt", "/mh_plan_maze.txt"}) {
    const auto plans = read_plan_inputs(kData + f);
    ASSERT_GE(plans.size(), 20u) << f;
    MediumHorizonPlanner<double, 3> planner(MediumHorizonParams{});
    MediumHorizonOutput<double, 3> out;
    int ok = 0;
    for (const auto& p : plans) ok += planner.plan(p.input(), out) == Status::Ok;
    EXPECT_GE(ok, static_cast<int>(plans.size()) * 2 / 3) << f;  // the maze set holds stalled (failing) plans too
  }
}

}  // namespace
}  // namespace mrnav::mh
