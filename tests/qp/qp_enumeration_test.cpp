// Tests of the enumeration oracle on problems with known solutions (it is the reference of the
// backend tests, so it is checked independently here).
#include <limits>

#include <gtest/gtest.h>

#include "mrnav/qp/enumeration.hpp"
#include "support/eigen_matchers.hpp"
#include "mrnav/core/math.hpp"

namespace mrnav::qp {
namespace {


// min ½|x - c|² (H = I, g = -c): the solution is the Euclidean projection of c.
Problem projection(const Eigen::VectorXd& c) {
  Problem p;
  p.H = Eigen::MatrixXd::Identity(c.size(), c.size());
  p.g = -c;
  return p;
}

TEST(QpEnumeration, Unconstrained) {
  Problem p;
  p.H = Eigen::Matrix2d((Eigen::Matrix2d() << 2, 1, 1, 2).finished());
  p.g = Eigen::Vector2d(1, -1);
  const Result r = solve_by_enumeration(p);
  ASSERT_EQ(r.status, Status::Optimal);
  EXPECT_VEC_NEAR(r.x, Eigen::Vector2d(-1, 1), 1e-12);
  EXPECT_NEAR(r.objective, -1.0, 1e-12);
}

TEST(QpEnumeration, BoxProjection) {
  Problem p = projection(Eigen::Vector3d(2.0, -3.0, 0.25));
  p.lb = Eigen::Vector3d(-1, -1, -kInf);
  p.ub = Eigen::Vector3d(1, kInf, kInf);
  const Result r = solve_by_enumeration(p);
  ASSERT_EQ(r.status, Status::Optimal);
  EXPECT_VEC_NEAR(r.x, Eigen::Vector3d(1.0, -1.0, 0.25), 1e-12);
  EXPECT_EQ(r.max_violation, 0.0);
}

TEST(QpEnumeration, HalfspaceAndEquality) {
  // Project (2, 2, 2) onto {x1 + x2 + x3 = 3, x1 <= 0}: x1 = 0, x2 = x3 = 1.5.
  Problem p = projection(Eigen::Vector3d(2, 2, 2));
  p.A_eq = Eigen::RowVector3d(1, 1, 1);
  p.b_eq = Eigen::VectorXd::Constant(1, 3.0);
  p.A_in = Eigen::RowVector3d(1, 0, 0);
  p.b_in = Eigen::VectorXd::Zero(1);
  const Result r = solve_by_enumeration(p);
  ASSERT_EQ(r.status, Status::Optimal);
  EXPECT_VEC_NEAR(r.x, Eigen::Vector3d(0, 1.5, 1.5), 1e-12);
}

TEST(QpEnumeration, RedundantEqualitiesAndSingularHessian) {
  // H = diag(1, 0) is PD on null(A_eq) = span{(1, 0)} once x2 = 1 is imposed (twice).
  Problem p;
  p.H = Eigen::Vector2d(1, 0).asDiagonal();
  p.g = Eigen::Vector2d(-3, 5);
  p.A_eq = (Eigen::MatrixXd(2, 2) << 0, 1, 0, 2).finished();
  p.b_eq = Eigen::Vector2d(1, 2);
  p.ub = Eigen::Vector2d(2, kInf);
  const Result r = solve_by_enumeration(p);
  ASSERT_EQ(r.status, Status::Optimal);
  EXPECT_VEC_NEAR(r.x, Eigen::Vector2d(2, 1), 1e-12);
}

TEST(QpEnumeration, Infeasible) {
  Problem p = projection(Eigen::Vector2d(0, 0));
  p.A_in = (Eigen::MatrixXd(2, 2) << 1, 1, -1, -1).finished();
  p.b_in = Eigen::Vector2d(-1, 0.5);  // x1 + x2 <= -1 and x1 + x2 >= -0.5
  EXPECT_EQ(solve_by_enumeration(p).status, Status::Infeasible);
  Problem q = projection(Eigen::Vector2d(0, 0));
  q.lb = Eigen::Vector2d(0, 1);
  q.ub = Eigen::Vector2d(1, 0);  // lb > ub
  EXPECT_EQ(solve_by_enumeration(q).status, Status::Infeasible);
  Problem e = projection(Eigen::Vector2d(0, 0));
  e.A_eq = (Eigen::MatrixXd(2, 2) << 1, 1, 2, 2).finished();
  e.b_eq = Eigen::Vector2d(1, 3);  // inconsistent
  EXPECT_EQ(solve_by_enumeration(e).status, Status::Infeasible);
}

TEST(QpEnumeration, TooLargeIsInvalidInput) {
  EXPECT_EQ(solve_by_enumeration(projection(Eigen::VectorXd::Zero(9))).status,
            Status::InvalidInput);
  Problem p = projection(Eigen::VectorXd::Zero(8));
  p.A_in = Eigen::MatrixXd::Ones(60, 8);
  p.b_in = Eigen::VectorXd::Ones(60);
  EXPECT_EQ(solve_by_enumeration(p).status, Status::InvalidInput);  // C(60, <=8) subsets
}

}  // namespace
}  // namespace mrnav::qp
