// Tests of sh::SmallQpSolver (Goldfarb–Idnani for few variables) against the enumeration oracle
// qp::solve_by_enumeration on seeded random problems, feasible and infeasible, with degenerate rows.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "mrnav/core/rng.hpp"
#include "mrnav/qp/enumeration.hpp"
#include "mrnav/sh/small_qp.hpp"
#include "mrnav/core/math.hpp"

namespace {

using mrnav::Rng;
using mrnav::qp::Problem;
using mrnav::qp::Status;
using mrnav::sh::SmallQpSolver;

using mrnav::kInf;

// Random QP: n in [1, 4], rows such that rows + finite bounds <= the oracle's limit.
Problem random_problem(Rng& rng, bool diagonal) {
  Problem p;
  const int n = static_cast<int>(rng.uniform_int(1, 4));
  if (diagonal) {
    p.H = Eigen::MatrixXd::Zero(n, n);
    for (int k = 0; k < n; ++k) p.H(k, k) = rng.uniform(0.1, 10.0);
  } else {
    Eigen::MatrixXd B(n, n);
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) B(i, j) = rng.uniform(-1.0, 1.0);
    p.H = B * B.transpose() + 0.1 * Eigen::MatrixXd::Identity(n, n);
  }
  p.g.resize(n);
  for (int k = 0; k < n; ++k) p.g[k] = rng.uniform(-5.0, 5.0);
  const bool bounds = rng.bernoulli(0.6);
  const int max_rows = 24 - (bounds ? 2 * n : 0);
  const int m = static_cast<int>(rng.uniform_int(0, std::min(max_rows, 8)));
  p.A_in.resize(m, n);
  p.b_in.resize(m);
  Eigen::VectorXd xf(n);
  for (int k = 0; k < n; ++k) xf[k] = rng.uniform(-2.0, 2.0);
  for (int i = 0; i < m; ++i) {
    const double kind = rng.uniform01();
    if (kind < 0.1 && i > 0) {  // duplicate of a previous row
      const int j = static_cast<int>(rng.uniform_int(0, i - 1));
      p.A_in.row(i) = p.A_in.row(j);
      p.b_in[i] = p.b_in[j];
      continue;
    }
    if (kind < 0.2 && i > 0) {  // scaled (parallel) copy with another offset
      const int j = static_cast<int>(rng.uniform_int(0, i - 1));
      const double s = rng.uniform(0.5, 2.0);
      p.A_in.row(i) = s * p.A_in.row(j);
      p.b_in[i] = s * p.b_in[j] + rng.uniform(-0.2, 0.5);
      continue;
    }
    for (int k = 0; k < n; ++k) p.A_in(i, k) = rng.uniform(-1.0, 1.0);
    // Mostly feasible at xf, sometimes not (slack < 0 makes infeasible sets likely).
    p.b_in[i] = p.A_in.row(i).dot(xf) + rng.uniform(-0.3, 1.5);
    if (kind > 0.97) p.b_in[i] = kInf;  // ignored row
  }
  if (bounds) {
    p.lb.resize(n);
    p.ub.resize(n);
    for (int k = 0; k < n; ++k) {
      p.lb[k] = xf[k] - rng.uniform(0.0, 2.0);
      p.ub[k] = xf[k] + rng.uniform(0.0, 2.0);
      if (rng.bernoulli(0.1)) p.lb[k] = -kInf;
      if (rng.bernoulli(0.1)) p.ub[k] = kInf;
    }
  }
  return p;
}

TEST(SmallQp, MatchesEnumerationOracle) {
  Rng rng = Rng(20240501).stream("sh_small_qp_oracle");
  SmallQpSolver solver;
  int optimal = 0, infeasible = 0;
  for (int c = 0; c < 10000; ++c) {
    const Problem p = random_problem(rng, c % 2 == 0);
    const mrnav::qp::Result oracle = mrnav::qp::solve_by_enumeration(p);
    const mrnav::qp::Result r = solver.solve(p);
    ASSERT_TRUE(oracle.status == Status::Optimal || oracle.status == Status::Infeasible)
        << "case " << c << " oracle " << mrnav::qp::to_string(oracle.status);
    if (oracle.status == Status::Optimal) {
      ++optimal;
      ASSERT_EQ(r.status, Status::Optimal) << "case " << c << " got " << mrnav::qp::to_string(r.status);
      const double scale = std::max(1.0, oracle.x.lpNorm<Eigen::Infinity>());
      EXPECT_LE((r.x - oracle.x).lpNorm<Eigen::Infinity>(), 1e-6 * scale) << "case " << c;
      EXPECT_LE(r.max_violation, 1e-7 * std::max(1.0, r.x.lpNorm<Eigen::Infinity>())) << "case " << c;
      EXPECT_NEAR(r.objective, oracle.objective, 1e-7 * std::max(1.0, std::abs(oracle.objective)));
    } else {
      ++infeasible;
      EXPECT_EQ(r.status, Status::Infeasible) << "case " << c;
    }
  }
  EXPECT_GT(optimal, 5000);
  EXPECT_GT(infeasible, 300);
}

TEST(SmallQp, FilterShapedProjections) {
  // n = 3, H = I, unit-normal rows and a symmetric box: the filter's hard QP.
  Rng rng = Rng(7).stream("sh_small_qp_filter_shape");
  SmallQpSolver solver;
  for (int c = 0; c < 10000; ++c) {
    Problem p;
    p.H = Eigen::MatrixXd::Identity(3, 3);
    p.g = Eigen::Vector3d(rng.uniform(-8, 8), rng.uniform(-8, 8), rng.uniform(-8, 8));
    const int m = static_cast<int>(rng.uniform_int(1, 9));
    p.A_in.resize(m, 3);
    p.b_in.resize(m);
    for (int i = 0; i < m; ++i) {
      Eigen::Vector3d a(rng.normal(0, 1), rng.normal(0, 1), rng.normal(0, 1));
      if (rng.bernoulli(0.3)) a[static_cast<int>(rng.uniform_int(0, 2))] = 0.0;  // edge/face normals
      p.A_in.row(i) = a.normalized().transpose();
      p.b_in[i] = rng.uniform(-4.0, 6.0);
    }
    p.lb = Eigen::Vector3d::Constant(-3.0);
    p.ub = Eigen::Vector3d::Constant(3.0);
    const auto oracle = mrnav::qp::solve_by_enumeration(p);
    const auto r = solver.solve(p);
    ASSERT_EQ(r.status, oracle.status) << "case " << c;
    if (oracle.status == Status::Optimal) {
      EXPECT_LE((r.x - oracle.x).lpNorm<Eigen::Infinity>(), 1e-7) << "case " << c;
    }
  }
}

TEST(SmallQp, RejectsEqualitiesAndBadSizes) {
  SmallQpSolver solver;
  Problem p;
  p.H = Eigen::MatrixXd::Identity(2, 2);
  p.g = Eigen::Vector2d(1, 1);
  p.A_eq = Eigen::MatrixXd::Ones(1, 2);
  p.b_eq = Eigen::VectorXd::Zero(1);
  EXPECT_EQ(solver.solve(p).status, Status::InvalidInput);
  p.A_eq.resize(0, 0);
  p.b_eq.resize(0);
  EXPECT_EQ(solver.solve(p).status, Status::Optimal);
  p.H(0, 0) = -1.0;
  EXPECT_EQ(solver.solve(p).status, Status::InvalidInput);
  p.H(0, 0) = 1.0;
  p.A_in = Eigen::MatrixXd::Ones(1, 3);
  p.b_in = Eigen::VectorXd::Zero(1);
  EXPECT_EQ(solver.solve(p).status, Status::InvalidInput);
}

TEST(SmallQp, ContradictoryBoundsAreInfeasible) {
  SmallQpSolver solver;
  Problem p;
  p.H = Eigen::MatrixXd::Identity(1, 1);
  p.g = Eigen::VectorXd::Zero(1);
  p.lb = Eigen::VectorXd::Constant(1, 1.0);
  p.ub = Eigen::VectorXd::Constant(1, 0.0);
  EXPECT_EQ(solver.solve(p).status, Status::Infeasible);
  // 0·x <= -1
  p.lb.resize(0);
  p.ub.resize(0);
  p.A_in = Eigen::MatrixXd::Zero(1, 1);
  p.b_in = Eigen::VectorXd::Constant(1, -1.0);
  EXPECT_EQ(solver.solve(p).status, Status::Infeasible);
}

}  // namespace
