// Both QP backends against the enumeration oracle on thousands of seeded random small QPs
// (feasible, infeasible, equality-constrained, bounds with ±inf), plus targeted cases: SLSQP's
// false success on infeasible problems, InvalidInput, iteration limits, determinism.
#include <algorithm>
#include <cstdio>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/LU>
#include <gtest/gtest.h>
#include <nlopt.hpp>

#include "mrnav/core/rng.hpp"
#include "mrnav/qp/dual_active_set.hpp"
#include "mrnav/qp/enumeration.hpp"
#include "mrnav/qp/generators.hpp"
#include "mrnav/qp/nlopt_slsqp.hpp"
#include "support/eigen_matchers.hpp"
#include "mrnav/core/math.hpp"

namespace mrnav::qp {
namespace {


Eigen::MatrixXd normal_matrix(Rng& rng, int rows, int cols, double stddev = 1.0) {
  Eigen::MatrixXd m(rows, cols);
  for (int j = 0; j < cols; ++j)
    for (int i = 0; i < rows; ++i) m(i, j) = rng.normal(0.0, stddev);
  return m;
}

enum class Kind { Feasible, RandomRhs, ConflictingRows, InconsistentEqualities, Count };
const char* kind_name(Kind k) {
  switch (k) {
    case Kind::Feasible: return "feasible";
    case Kind::RandomRhs: return "random_rhs";
    case Kind::ConflictingRows: return "conflicting_rows";
    case Kind::InconsistentEqualities: return "inconsistent_eq";
    case Kind::Count: break;
  }
  return "?";
}

// n <= 4, at most 14 inequality rows including finite bounds; H PD, or PSD of rank n - 1 when
// there are equalities (PD on null(A_eq) almost surely).
Problem random_small_problem(Rng& rng, Kind kind) {
  Problem p;
  const int n = static_cast<int>(rng.uniform_int(1, 4));
  int m_eq = 0;
  if (n > 1 && rng.bernoulli(0.4)) m_eq = static_cast<int>(rng.uniform_int(1, std::min(2, n - 1)));
  if (kind == Kind::InconsistentEqualities) m_eq = std::max(m_eq, 1);
  const bool psd = m_eq > 0 && rng.bernoulli(0.3);
  const Eigen::MatrixXd F = normal_matrix(rng, psd ? n - 1 : n, n);
  p.H = F.transpose() * F;
  if (!psd) p.H.diagonal().array() += rng.uniform(0.05, 1.0);
  p.g = normal_matrix(rng, n, 1, 2.0);
  const Eigen::VectorXd x0 = normal_matrix(rng, n, 1);

  p.A_eq = normal_matrix(rng, m_eq, n);
  p.b_eq = p.A_eq * x0;
  if (kind == Kind::InconsistentEqualities) {
    p.A_eq.conservativeResize(m_eq + 1, n);
    p.b_eq.conservativeResize(m_eq + 1);
    const double f = rng.uniform(0.5, 2.0);
    p.A_eq.row(m_eq) = f * p.A_eq.row(0);
    p.b_eq[m_eq] = f * p.b_eq[0] + rng.uniform(0.05, 1.0) * (rng.bernoulli(0.5) ? 1 : -1);
  }

  // Bounds: none, all finite, or a mix with ±infinity.
  int bound_rows = 0;
  const double bound_mode = rng.uniform01();
  if (bound_mode > 0.3) {
    p.lb.resize(n);
    p.ub.resize(n);
    for (int j = 0; j < n; ++j) {
      if (kind == Kind::RandomRhs) {
        p.lb[j] = rng.normal(0.0, 1.0);
        p.ub[j] = p.lb[j] + rng.uniform(-0.2, 3.0);
      } else {
        p.lb[j] = x0[j] - rng.uniform(0.1, 2.0);
        p.ub[j] = x0[j] + rng.uniform(0.1, 2.0);
      }
      if (bound_mode > 0.65 && rng.bernoulli(0.4)) p.lb[j] = -kInf;
      if (bound_mode > 0.65 && rng.bernoulli(0.4)) p.ub[j] = kInf;
      bound_rows += std::isfinite(p.lb[j]) + std::isfinite(p.ub[j]);
    }
  }
  const int min_rows = kind == Kind::ConflictingRows ? 2 : 0;
  const int m_in = static_cast<int>(rng.uniform_int(min_rows, std::min(10, 14 - bound_rows)));
  p.A_in = normal_matrix(rng, m_in, n);
  p.b_in.resize(m_in);
  for (int i = 0; i < m_in; ++i) {
    if (kind == Kind::RandomRhs)
      p.b_in[i] = rng.normal(0.0, 1.0);
    else
      p.b_in[i] = p.A_in.row(i).dot(x0) + rng.uniform(0.0, 1.0);
  }
  if (kind == Kind::ConflictingRows) {
    // a x <= b0 and -a x <= b1 with b0 + b1 < 0.
    const double scale = rng.uniform(0.5, 2.0);
    p.A_in.row(1) = -scale * p.A_in.row(0);
    p.b_in[1] = -scale * (p.b_in[0] + rng.uniform(0.05, 1.0));
  }
  return p;
}

bool close(const Result& r, const Result& ref, double tol) {
  const double xs = std::max(1.0, ref.x.lpNorm<Eigen::Infinity>());
  const double fs = std::max(1.0, std::abs(ref.objective));
  return r.x.size() == ref.x.size() && (r.x - ref.x).lpNorm<Eigen::Infinity>() <= tol * xs &&
         std::abs(r.objective - ref.objective) <= tol * fs;
}

TEST(QpBackends, MatchEnumerationOnRandomSmallQps) {
  Rng rng = Rng(20240601).stream("qp_small");
  DualActiveSetSolver das;
  NloptSlsqpSolver slsqp;
  Solver* solvers[] = {&das, &slsqp};
  const Options o;
  constexpr int kPerKind[] = {1200, 600, 300, 200};
  int oracle_counts[3] = {0, 0, 0};  // optimal, infeasible, other
  int failures[2] = {0, 0}, total = 0;
  double worst_dx[2] = {0, 0};
  for (int kind = 0; kind < static_cast<int>(Kind::Count); ++kind) {
    for (int t = 0; t < kPerKind[kind]; ++t, ++total) {
      const Problem p = random_small_problem(rng, static_cast<Kind>(kind));
      const Result ref = solve_by_enumeration(p, o);
      ++oracle_counts[ref.status == Status::Optimal ? 0 : ref.status == Status::Infeasible ? 1 : 2];
      const Kind k = static_cast<Kind>(kind);
      if (k == Kind::ConflictingRows || k == Kind::InconsistentEqualities) {
        EXPECT_EQ(ref.status, Status::Infeasible) << kind_name(k) << " " << t;
      } else if (k == Kind::Feasible) {
        EXPECT_EQ(ref.status, Status::Optimal) << "feasible " << t;
      }
      for (int s = 0; s < 2; ++s) {
        const Result r = solvers[s]->solve(p, o);
        bool ok = r.status == ref.status;
        if (ok && ref.status == Status::Optimal) {
          ok = close(r, ref, 1e-6) && r.max_violation <= violation_threshold(o, r.x);
          worst_dx[s] = std::max(worst_dx[s], (r.x - ref.x).lpNorm<Eigen::Infinity>());
        }
        if (!ok && ++failures[s] <= 5)
          ADD_FAILURE() << solvers[s]->name() << " on " << kind_name(static_cast<Kind>(kind))
                        << " #" << t << " (n=" << p.num_variables() << ", m_eq=" << p.A_eq.rows()
                        << ", m_in=" << p.A_in.rows() << "): " << to_string(r.status)
                        << " vs oracle " << to_string(ref.status) << ", |dx| = "
                        << (r.x.size() == ref.x.size() ? (r.x - ref.x).lpNorm<Eigen::Infinity>()
                                                       : kInf)
                        << ", violation " << r.max_violation;
      }
    }
  }
  EXPECT_EQ(failures[0], 0);
  EXPECT_EQ(failures[1], 0);
  EXPECT_EQ(oracle_counts[2], 0);
  EXPECT_GT(oracle_counts[1], 600);  // a good share of infeasible problems
  std::printf("[ info ] %d random QPs: oracle %d optimal / %d infeasible; max |dx| dual_active_set "
              "%.1e, nlopt_slsqp %.1e\n",
              total, oracle_counts[0], oracle_counts[1], worst_dx[0], worst_dx[1]);
}

TEST(QpBackends, DegenerateRowsLeaveTheOptimumUnchanged) {
  // Duplicated rows (exact and scaled), rows that copy a bound, and rows through the optimum
  // (active with a zero multiplier): the optimum stays x*, the solvers must not cycle or fail.
  Rng rng = Rng(20240602).stream("qp_degenerate");
  DualActiveSetSolver das;
  NloptSlsqpSolver slsqp;
  int failures[2] = {0, 0}, tested = 0;
  for (int t = 0; t < 400; ++t) {
    Problem p = random_small_problem(rng, Kind::Feasible);
    const Result ref = solve_by_enumeration(p);
    ASSERT_EQ(ref.status, Status::Optimal);
    const int n = p.num_variables(), m = static_cast<int>(p.A_in.rows());
    std::vector<Eigen::RowVectorXd> rows;
    std::vector<double> rhs;
    for (int i = 0; i < m; ++i) {
      rows.push_back(p.A_in.row(i));
      rhs.push_back(p.b_in[i]);
    }
    if (m > 0) {
      const int i = static_cast<int>(rng.uniform_int(0, m - 1));
      rows.push_back(p.A_in.row(i));
      rhs.push_back(p.b_in[i]);
      rows.push_back(2.0 * p.A_in.row(i));
      rhs.push_back(2.0 * p.b_in[i]);
    }
    if (p.ub.size() == n && std::isfinite(p.ub[0])) {
      rows.push_back(Eigen::RowVectorXd::Unit(n, 0));
      rhs.push_back(p.ub[0]);
    }
    for (int k = 0; k < 2; ++k) {
      const Eigen::RowVectorXd a = normal_matrix(rng, 1, n);
      rows.push_back(a);
      rhs.push_back(a.dot(ref.x));
    }
    p.A_in.resize(static_cast<Eigen::Index>(rows.size()), n);
    p.b_in.resize(static_cast<Eigen::Index>(rows.size()));
    for (std::size_t i = 0; i < rows.size(); ++i) {
      p.A_in.row(static_cast<Eigen::Index>(i)) = rows[i];
      p.b_in[static_cast<Eigen::Index>(i)] = rhs[i];
    }
    ++tested;
    Solver* solvers[] = {&das, &slsqp};
    for (int s = 0; s < 2; ++s) {
      const Result r = solvers[s]->solve(p);
      const bool ok = r.status == Status::Optimal && close(r, ref, 1e-6);
      if (!ok && ++failures[s] <= 5)
        ADD_FAILURE() << solvers[s]->name() << " #" << t << ": " << to_string(r.status)
                      << ", |dx| = " << (r.x.size() == ref.x.size()
                                             ? (r.x - ref.x).lpNorm<Eigen::Infinity>()
                                             : kInf);
    }
  }
  EXPECT_EQ(failures[0], 0);
  EXPECT_EQ(failures[1], 0);
  EXPECT_EQ(tested, 400);
}

TEST(QpBackends, MatchEnumerationOnShLikeHalfspaceQps) {
  // The SH shape: 3 variables, 40 halfspaces, |u_k| <= 8 (16,262 candidate active sets each).
  Rng rng = Rng(7).stream("qp_halfspace");
  DualActiveSetSolver das;
  NloptSlsqpSolver slsqp;
  for (int t = 0; t < 12; ++t) {
    const Problem p = halfspace_problem(rng);
    const Result ref = solve_by_enumeration(p);
    ASSERT_EQ(ref.status, Status::Optimal);
    for (Solver* s : {static_cast<Solver*>(&das), static_cast<Solver*>(&slsqp)}) {
      const Result r = s->solve(p);
      ASSERT_EQ(r.status, Status::Optimal) << s->name() << " #" << t;
      EXPECT_TRUE(close(r, ref, 1e-8)) << s->name() << " #" << t;
    }
  }
}

// ---- targeted cases, for each backend ----------------------------------------------------

std::unique_ptr<Solver> make_solver(const std::string& name) {
  if (name == "nlopt_slsqp") return std::make_unique<NloptSlsqpSolver>();
  return std::make_unique<DualActiveSetSolver>();
}

class QpBackend : public ::testing::TestWithParam<std::string> {
 protected:
  std::unique_ptr<Solver> solver_ = make_solver(GetParam());
};

TEST_P(QpBackend, Name) { EXPECT_EQ(std::string(solver_->name()), GetParam()); }

TEST_P(QpBackend, UnconstrainedAndEqualityOnly) {
  Rng rng = Rng(11).stream("qp_equality");
  for (int t = 0; t < 50; ++t) {
    const int n = static_cast<int>(rng.uniform_int(2, 12));
    const int m = static_cast<int>(rng.uniform_int(0, n - 1));
    Problem p;
    const Eigen::MatrixXd F = normal_matrix(rng, n, n);
    p.H = F.transpose() * F + 0.1 * Eigen::MatrixXd::Identity(n, n);
    p.g = normal_matrix(rng, n, 1);
    p.A_eq = normal_matrix(rng, m, n);
    p.b_eq = normal_matrix(rng, m, 1);
    // KKT system [H Aᵀ; A 0] [x; λ] = [-g; b].
    Eigen::MatrixXd K = Eigen::MatrixXd::Zero(n + m, n + m);
    K.topLeftCorner(n, n) = p.H;
    K.topRightCorner(n, m) = p.A_eq.transpose();
    K.bottomLeftCorner(m, n) = p.A_eq;
    Eigen::VectorXd rhs(n + m);
    rhs << -p.g, p.b_eq;
    const Eigen::VectorXd x = K.fullPivLu().solve(rhs).head(n);
    const Result r = solver_->solve(p);
    ASSERT_EQ(r.status, Status::Optimal) << t;
    EXPECT_VEC_NEAR(r.x, x, 1e-7 * std::max(1.0, x.lpNorm<Eigen::Infinity>()));
    EXPECT_LE(r.max_violation, 1e-9);
  }
}

TEST_P(QpBackend, BoundsOnlyWithInfiniteBounds) {
  // min ½|x - c|²_D over a box with some infinite sides: x = clamp(c).
  Rng rng = Rng(12).stream("qp_bounds");
  for (int t = 0; t < 100; ++t) {
    const int n = static_cast<int>(rng.uniform_int(1, 10));
    Problem p;
    Eigen::VectorXd d(n), c(n);
    p.lb.resize(n);
    p.ub.resize(n);
    for (int j = 0; j < n; ++j) {
      d[j] = rng.uniform(0.1, 10.0);
      c[j] = rng.normal(0.0, 3.0);
      p.lb[j] = rng.bernoulli(0.3) ? -kInf : rng.uniform(-2.0, 0.0);
      p.ub[j] = rng.bernoulli(0.3) ? kInf : rng.uniform(0.0, 2.0);
    }
    p.H = d.asDiagonal();
    p.g = -d.cwiseProduct(c);
    const Result r = solver_->solve(p);
    ASSERT_EQ(r.status, Status::Optimal) << t;
    EXPECT_VEC_NEAR(r.x, c.cwiseMax(p.lb).cwiseMin(p.ub), 1e-9);
  }
}

TEST_P(QpBackend, InfiniteRightHandSideIsIgnored) {
  Problem p;
  p.H = Eigen::MatrixXd::Identity(2, 2);
  p.g = Eigen::Vector2d(-1, -1);
  p.A_in = (Eigen::MatrixXd(2, 2) << 1, 0, 0, 1).finished();
  p.b_in = Eigen::Vector2d(kInf, 0.5);
  const Result r = solver_->solve(p);
  ASSERT_EQ(r.status, Status::Optimal);
  EXPECT_VEC_NEAR(r.x, Eigen::Vector2d(1.0, 0.5), 1e-10);
}

TEST_P(QpBackend, FullyDeterminedByEqualities) {
  Problem p;
  p.H = Eigen::MatrixXd::Zero(2, 2);  // PD on null(A_eq) = {0}
  p.g = Eigen::Vector2d(1, 1);
  p.A_eq = (Eigen::MatrixXd(2, 2) << 1, 1, 1, -1).finished();
  p.b_eq = Eigen::Vector2d(2, 0);
  Result r = solver_->solve(p);
  ASSERT_EQ(r.status, Status::Optimal);
  EXPECT_VEC_NEAR(r.x, Eigen::Vector2d(1, 1), 1e-12);
  p.ub = Eigen::Vector2d(0.5, kInf);
  r = solver_->solve(p);
  EXPECT_EQ(r.status, Status::Infeasible);
}

TEST_P(QpBackend, InfeasibleCases) {
  Problem p;
  p.H = Eigen::MatrixXd::Identity(3, 3);
  p.g = Eigen::Vector3d(1, 2, 3);
  p.lb = Eigen::Vector3d(0, 1, 0);
  p.ub = Eigen::Vector3d(1, 0.5, 1);  // lb > ub on x1
  EXPECT_EQ(solver_->solve(p).status, Status::Infeasible);
  p.lb.resize(0);
  p.ub.resize(0);
  p.A_eq = (Eigen::MatrixXd(2, 3) << 1, 1, 0, 2, 2, 0).finished();
  p.b_eq = Eigen::Vector2d(1, 1);  // inconsistent
  EXPECT_EQ(solver_->solve(p).status, Status::Infeasible);
  p.b_eq = Eigen::Vector2d(1, 2);  // now redundant but consistent
  EXPECT_EQ(solver_->solve(p).status, Status::Optimal);
  p.A_in = Eigen::RowVector3d(1, 1, 0);
  p.b_in = Eigen::VectorXd::Constant(1, 0.5);  // contradicts x0 + x1 = 1
  EXPECT_EQ(solver_->solve(p).status, Status::Infeasible);
}

TEST_P(QpBackend, InvalidInput) {
  Problem p;
  p.H = Eigen::MatrixXd::Identity(3, 3);
  p.g = Eigen::Vector2d(1, 2);
  EXPECT_EQ(solver_->solve(p).status, Status::InvalidInput);
  p.g = Eigen::Vector3d(1, 2, 3);
  p.A_in = Eigen::MatrixXd::Ones(2, 3);
  p.b_in = Eigen::VectorXd::Ones(3);
  EXPECT_EQ(solver_->solve(p).status, Status::InvalidInput);
  p.b_in = Eigen::VectorXd::Ones(2);
  p.lb = Eigen::VectorXd::Zero(2);
  EXPECT_EQ(solver_->solve(p).status, Status::InvalidInput);
  p.lb.resize(0);
  p.H(2, 2) = 0;  // singular H and no equalities: not strictly convex
  EXPECT_EQ(solver_->solve(p).status, Status::InvalidInput);
  p.H(2, 2) = 1;
  EXPECT_EQ(solver_->solve(p).status, Status::Optimal);  // and the solver recovers
}

TEST_P(QpBackend, IterationLimit) {
  Rng rng = Rng(13).stream("qp_limit");
  Problem p = halfspace_problem(rng);
  DualActiveSetSolver reference;
  while (reference.solve(p).iterations < 3) p = halfspace_problem(rng);
  Options o;
  o.max_iterations = 1;
  const Result r = solver_->solve(p, o);
  EXPECT_EQ(r.status, Status::IterationLimit);
  EXPECT_LE(r.iterations, 2);  // SLSQP: the limit applies per run (main run and phase 1)
}

TEST_P(QpBackend, RepeatedSolvesAreBitIdentical) {
  Rng rng = Rng(14).stream("qp_repeat");
  const Problem a = halfspace_problem(rng), b = halfspace_problem(rng);
  const Result first = solver_->solve(a);
  solver_->solve(b);
  const Result again = solver_->solve(a);
  ASSERT_EQ(first.status, Status::Optimal);
  EXPECT_VEC_BITEQ(first.x, again.x);
  Result into;
  solver_->solve_into(a, Options{}, into);
  EXPECT_VEC_BITEQ(first.x, into.x);
  EXPECT_EQ(into.status, Status::Optimal);
}

INSTANTIATE_TEST_SUITE_P(Backends, QpBackend,
                         ::testing::Values(std::string("dual_active_set"),
                                           std::string("nlopt_slsqp")),
                         [](const ::testing::TestParamInfo<std::string>& info) {
                           return info.param;
                         });

// ---- SLSQP's false success ------------------------------------------------------------------

struct RawRows {
  const Problem* p;
};
double raw_objective(unsigned n, const double* x, double* grad, void* data) {
  const Problem& p = *static_cast<RawRows*>(data)->p;
  const Eigen::Map<const Eigen::VectorXd> xv(x, n);
  if (grad) Eigen::Map<Eigen::VectorXd>(grad, n) = p.H * xv + p.g;
  return 0.5 * xv.dot(p.H * xv) + p.g.dot(xv);
}
void raw_rows(unsigned m, double* result, unsigned n, const double* x, double* grad, void* data) {
  const Problem& p = *static_cast<RawRows*>(data)->p;
  const Eigen::Map<const Eigen::VectorXd> xv(x, n);
  Eigen::Map<Eigen::VectorXd>(result, m) = p.A_in * xv - p.b_in;
  if (grad)
    for (unsigned i = 0; i < m; ++i)
      for (unsigned j = 0; j < n; ++j) grad[i * n + j] = p.A_in(i, j);
}

TEST(QpNloptSlsqp, RawSlsqpClaimsSuccessOnInfeasibleProblemsButTheBackendDoesNot) {
  // Infeasible SH-like problems: 40 halfspaces whose intersection is empty.
  Rng rng = Rng(15).stream("qp_false_success");
  NloptSlsqpSolver slsqp;
  DualActiveSetSolver das;
  int raw_false_successes = 0;
  constexpr int kProblems = 40;
  for (int t = 0; t < kProblems; ++t) {
    Problem p = halfspace_problem(rng);
    p.lb.resize(0);
    p.ub.resize(0);
    // Add a halfspace far on the other side of one row: a x <= b and -a x <= -b - 2.
    p.A_in.conservativeResize(41, 3);
    p.b_in.conservativeResize(41);
    p.A_in.row(40) = -p.A_in.row(0);
    p.b_in[40] = -p.b_in[0] - rng.uniform(0.5, 2.0);
    if (t < 5) {  // the oracle is slow on 41 rows; the construction is infeasible anyway
      ASSERT_EQ(solve_by_enumeration(p).status, Status::Infeasible);
    }

    nlopt::opt raw(nlopt::LD_SLSQP, 3);
    RawRows data{&p};
    raw.set_min_objective(raw_objective, &data);
    raw.add_inequality_mconstraint(raw_rows, &data, std::vector<double>(41, 1e-8));
    raw.set_xtol_rel(1e-8);
    raw.set_maxeval(200);
    std::vector<double> x(3, 0.0);
    double f = 0;
    try {
      raw.optimize(x, f);
    } catch (const std::exception&) {
    }
    const Eigen::Vector3d xr(x[0], x[1], x[2]);
    if (raw.last_optimize_result() > 0 && max_violation(p, xr) > 1e-3) ++raw_false_successes;

    EXPECT_EQ(slsqp.solve(p).status, Status::Infeasible) << t;
    EXPECT_EQ(das.solve(p).status, Status::Infeasible) << t;
  }
  std::printf("[ info ] raw SLSQP reported success on %d of %d infeasible problems\n",
              raw_false_successes, kProblems);
  EXPECT_GT(raw_false_successes, 0);  // the reason for the phase-1 check
}

}  // namespace
}  // namespace mrnav::qp
