// Tests of the QP problem helpers: to_string, objective, max_violation (with ±inf bounds),
// violation_threshold and validate (InvalidInput on mismatched sizes and bad values).
#include <limits>

#include <gtest/gtest.h>

#include "mrnav/qp/problem.hpp"
#include "mrnav/core/math.hpp"

namespace mrnav::qp {
namespace {


Problem small_problem() {
  Problem p;
  p.H = Eigen::Matrix2d(Eigen::Matrix2d::Identity() * 2.0);
  p.g = Eigen::Vector2d(1.0, -1.0);
  p.A_eq = Eigen::RowVector2d(1.0, 1.0);
  p.b_eq = Eigen::VectorXd::Constant(1, 1.0);
  p.A_in = Eigen::RowVector2d(1.0, -1.0);
  p.b_in = Eigen::VectorXd::Constant(1, 0.5);
  p.lb = Eigen::Vector2d(-kInf, 0.0);
  p.ub = Eigen::Vector2d(2.0, kInf);
  return p;
}

TEST(QpProblem, StatusNames) {
  EXPECT_STREQ(to_string(Status::Optimal), "optimal");
  EXPECT_STREQ(to_string(Status::Infeasible), "infeasible");
  EXPECT_STREQ(to_string(Status::IterationLimit), "iteration_limit");
  EXPECT_STREQ(to_string(Status::Numerical), "numerical");
  EXPECT_STREQ(to_string(Status::InvalidInput), "invalid_input");
}

TEST(QpProblem, ObjectiveAndViolation) {
  const Problem p = small_problem();
  EXPECT_EQ(p.num_variables(), 2);
  const Eigen::Vector2d x(0.5, 0.5);
  EXPECT_DOUBLE_EQ(objective(p, x), 0.5 * (2 * 0.25 + 2 * 0.25) + 0.5 - 0.5);
  EXPECT_EQ(max_violation(p, x), 0.0);
  // Equality violated by 1 (both directions count), row by 0.5 - 0.5 = 0.
  EXPECT_DOUBLE_EQ(max_violation(p, Eigen::Vector2d(1.0, 1.0)), 1.0);
  EXPECT_DOUBLE_EQ(max_violation(p, Eigen::Vector2d(0.0, 0.0)), 1.0);
  // Row violated: x0 - x1 = 2 > 0.5; ub on x0 violated by 0.5; lb on x1 by 0.5.
  EXPECT_DOUBLE_EQ(max_violation(p, Eigen::Vector2d(2.5, -0.5)), 2.5);
  // Infinite bounds never count; a finite one does.
  EXPECT_DOUBLE_EQ(max_violation(p, Eigen::Vector2d(-1e6, 1e6 + 1.0)), 0.0);
  EXPECT_EQ(max_violation(p, Eigen::Vector3d(0, 0, 0)), kInf);
  EXPECT_EQ(max_violation(p, Eigen::Vector2d(std::nan(""), 0.0)), kInf);
}

TEST(QpProblem, ViolationOfManyRowsUsesEveryRow) {
  // More rows than the internal block size: the worst row is the last one.
  Problem p;
  p.H = Eigen::MatrixXd::Identity(3, 3);
  p.g = Eigen::VectorXd::Zero(3);
  p.A_in = Eigen::MatrixXd::Ones(700, 3);
  p.b_in = Eigen::VectorXd::Constant(700, 10.0);
  p.b_in[699] = 1.0;
  p.b_in[100] = kInf;
  EXPECT_DOUBLE_EQ(max_violation(p, Eigen::Vector3d(1, 1, 1)), 2.0);
}

TEST(QpProblem, ViolationThresholdScalesWithX) {
  Options o;
  o.feasibility_tol = 1e-6;
  EXPECT_DOUBLE_EQ(violation_threshold(o, Eigen::Vector2d(0.1, -0.5)), 1e-6);
  EXPECT_DOUBLE_EQ(violation_threshold(o, Eigen::Vector2d(0.1, -50.0)), 5e-5);
  EXPECT_DOUBLE_EQ(violation_threshold(o, Eigen::VectorXd()), 1e-6);
}

TEST(QpProblem, ValidateAcceptsGoodAndEmptyRowBlocks) {
  EXPECT_EQ(validate(small_problem()), Status::Optimal);
  Problem p = small_problem();
  p.A_eq.resize(0, 0);
  p.b_eq.resize(0);
  p.A_in.resize(0, 2);
  p.b_in.resize(0);
  p.lb.resize(0);
  p.ub.resize(0);
  EXPECT_EQ(validate(p), Status::Optimal);
  p.lb = Eigen::Vector2d(1.0, 1.0);
  p.ub = Eigen::Vector2d(0.0, 0.0);  // lb > ub: infeasible, not invalid
  EXPECT_EQ(validate(p), Status::Optimal);
  p.b_in = Eigen::VectorXd();
  p.A_in = Eigen::MatrixXd(1, 2);
  p.A_in << 1, 1;
  p.b_in = Eigen::VectorXd::Constant(1, kInf);  // +inf row: ignored
  EXPECT_EQ(validate(p), Status::Optimal);
}

TEST(QpProblem, ValidateRejectsMismatchedSizes) {
  auto expect_invalid = [](auto&& mutate) {
    Problem p = small_problem();
    mutate(p);
    EXPECT_EQ(validate(p), Status::InvalidInput);
  };
  expect_invalid([](Problem& p) { p.H = Eigen::MatrixXd::Identity(3, 3); });
  expect_invalid([](Problem& p) { p.H = Eigen::MatrixXd::Identity(2, 3); });
  expect_invalid([](Problem& p) { p.g = Eigen::Vector3d::Zero(); });
  expect_invalid([](Problem& p) { p.A_eq = Eigen::RowVector3d(1, 1, 1); });
  expect_invalid([](Problem& p) { p.b_eq = Eigen::Vector2d(1, 1); });
  expect_invalid([](Problem& p) { p.A_in = Eigen::MatrixXd::Ones(2, 2); });
  expect_invalid([](Problem& p) { p.b_in = Eigen::VectorXd(); });
  expect_invalid([](Problem& p) { p.A_in = Eigen::MatrixXd(0, 3); p.b_in = Eigen::VectorXd(); });
  expect_invalid([](Problem& p) { p.lb = Eigen::Vector3d::Zero(); });
  expect_invalid([](Problem& p) { p.ub = Eigen::VectorXd::Zero(1); });
}

TEST(QpProblem, ValidateRejectsBadValues) {
  auto expect_invalid = [](auto&& mutate) {
    Problem p = small_problem();
    mutate(p);
    EXPECT_EQ(validate(p), Status::InvalidInput);
  };
  const double nan = std::numeric_limits<double>::quiet_NaN();
  expect_invalid([&](Problem& p) { p.H(0, 0) = nan; });
  expect_invalid([&](Problem& p) { p.g[1] = kInf; });
  expect_invalid([&](Problem& p) { p.A_eq(0, 1) = nan; });
  expect_invalid([&](Problem& p) { p.b_eq[0] = kInf; });
  expect_invalid([&](Problem& p) { p.A_in(0, 0) = kInf; });
  expect_invalid([&](Problem& p) { p.b_in[0] = -kInf; });
  expect_invalid([&](Problem& p) { p.b_in[0] = nan; });
  expect_invalid([&](Problem& p) { p.lb[1] = kInf; });
  expect_invalid([&](Problem& p) { p.ub[0] = -kInf; });
  expect_invalid([&](Problem& p) { p.ub[0] = nan; });
  expect_invalid([&](Problem& p) { p.H(0, 1) = 0.5; });  // not symmetric
}

}  // namespace
}  // namespace mrnav::qp
