// DualActiveSet against NLopt SLSQP on larger QPs: random dense feasible problems (n = 60–150,
// 30–50 equalities, 300+ rows) and the MH-shaped Bézier spline QP; infeasible large problems;
// the (H, A_eq) factorisation cache gives bit-identical results.
#include <algorithm>
#include <cstdio>

#include <gtest/gtest.h>

#include "mrnav/core/rng.hpp"
#include "mrnav/qp/dual_active_set.hpp"
#include "mrnav/qp/generators.hpp"
#include "mrnav/qp/nlopt_slsqp.hpp"
#include "support/eigen_matchers.hpp"

namespace mrnav::qp {
namespace {

void expect_same_optimum(const Problem& p, const Result& a, const Result& b, double tol,
                         const char* what) {
  ASSERT_EQ(a.status, Status::Optimal) << what;
  ASSERT_EQ(b.status, Status::Optimal) << what;
  const Options o;
  EXPECT_LE(a.max_violation, violation_threshold(o, a.x)) << what;
  EXPECT_LE(b.max_violation, violation_threshold(o, b.x)) << what;
  const double xs = std::max(1.0, b.x.lpNorm<Eigen::Infinity>());
  EXPECT_LE((a.x - b.x).lpNorm<Eigen::Infinity>(), tol * xs) << what;
  EXPECT_NEAR(a.objective, b.objective, tol * std::max(1.0, std::abs(b.objective))) << what;
  EXPECT_NEAR(a.objective, objective(p, a.x), 1e-9 * std::max(1.0, std::abs(a.objective)));
}

TEST(QpLarge, DualActiveSetMatchesSlsqpOnRandomFeasibleProblems) {
  Rng rng = Rng(31).stream("qp_large");
  DualActiveSetSolver das;
  NloptSlsqpSolver slsqp;
  for (int t = 0; t < 6; ++t) {
    const int n = static_cast<int>(rng.uniform_int(60, 150));
    const int m_eq = static_cast<int>(rng.uniform_int(30, 50));
    const int m_in = static_cast<int>(rng.uniform_int(300, 400));
    const bool psd = t % 3 == 2;
    const Problem p = random_feasible_problem(rng, n, m_eq, m_in, t % 2 == 1, psd);
    const Result a = das.solve(p), b = slsqp.solve(p);
    expect_same_optimum(p, a, b, 1e-6, "random large");
    std::printf("[ info ] n=%d m_eq=%d m_in=%d%s: %d active, das %d iterations, slsqp %d "
                "evaluations, |dx| %.1e\n",
                n, m_eq, m_in, psd ? " (PSD H)" : "", das.num_active(), a.iterations,
                b.iterations, (a.x - b.x).lpNorm<Eigen::Infinity>());
  }
}

TEST(QpLarge, DualActiveSetMatchesSlsqpOnSplineProblems) {
  Rng rng = Rng(32).stream("qp_spline");
  DualActiveSetSolver das;
  NloptSlsqpSolver slsqp;
  for (int t = 0; t < 4; ++t) {
    const Problem p = spline_problem(rng);
    ASSERT_EQ(p.num_variables(), 144);
    ASSERT_EQ(p.A_eq.rows(), 51);
    ASSERT_EQ(p.A_in.rows(), 624);
    const Result a = das.solve(p), b = slsqp.solve(p);
    expect_same_optimum(p, a, b, 1e-6, "spline");
    if (t > 0) {
      EXPECT_TRUE(das.last_factorization_reused());  // same H and A_eq every time
    }
  }
}

TEST(QpLarge, InfeasibleLargeProblems) {
  Rng rng = Rng(33).stream("qp_large_infeasible");
  DualActiveSetSolver das;
  NloptSlsqpSolver slsqp;
  for (int t = 0; t < 3; ++t) {
    Problem p = random_feasible_problem(rng, 80, 30, 300, true);
    // Two rows that cannot both hold: a x <= b and -a x <= -b - 1.
    const int m = static_cast<int>(p.A_in.rows());
    p.A_in.conservativeResize(m + 1, Eigen::NoChange);
    p.b_in.conservativeResize(m + 1);
    p.A_in.row(m) = -p.A_in.row(7);
    p.b_in[m] = -p.b_in[7] - 1.0;
    EXPECT_EQ(das.solve(p).status, Status::Infeasible) << t;
    EXPECT_EQ(slsqp.solve(p).status, Status::Infeasible) << t;
  }
}

TEST(QpLarge, CachedFactorisationGivesBitIdenticalResults) {
  Rng rng = Rng(34).stream("qp_cache");
  const Problem a = spline_problem(rng), b = spline_problem(rng);
  DualActiveSetSolver warm, fresh;
  warm.solve(a);
  const Result rw = warm.solve(b);
  EXPECT_TRUE(warm.last_factorization_reused());
  const Result rf = fresh.solve(b);
  EXPECT_FALSE(fresh.last_factorization_reused());
  ASSERT_EQ(rw.status, Status::Optimal);
  EXPECT_VEC_BITEQ(rw.x, rf.x);
  EXPECT_EQ(rw.iterations, rf.iterations);
  // A different H is detected and refactorised.
  Problem c = b;
  c.H *= 2.0;
  const Result rc = warm.solve(c);
  EXPECT_FALSE(warm.last_factorization_reused());
  EXPECT_EQ(rc.status, Status::Optimal);
}

}  // namespace
}  // namespace mrnav::qp
