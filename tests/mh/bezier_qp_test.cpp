// MH spline QP pieces: closed-form Gram matrices against numerical integration, and the
// optimiser's equalities, bounds and rows on hand-made cases in both equality modes.
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "mrnav/core/rng.hpp"
#include "mrnav/mh/bezier_qp.hpp"
#include "mrnav/qp/dual_active_set.hpp"
#include "mrnav/qp/nlopt_slsqp.hpp"

namespace mrnav::mh {
namespace {

using V3 = Eigen::Vector3d;
using Box3 = AlignedBox<double, 3>;

// ∫₀ᵀ |f⁽ᵈ⁾|² by composite Simpson on 2000 intervals (exact enough for polynomials of degree <= 24).
double numeric_energy(const BezierCurve<double, 2>& c, unsigned d) {
  const int m = 2000;
  const double T = c.duration(), h = T / m;
  double s = 0;
  for (int i = 0; i <= m; ++i) {
    const double v = c.eval(i * h, d)[0];
    const double w = (i == 0 || i == m) ? 1 : (i % 2 ? 4 : 2);
    s += w * v * v;
  }
  return s * h / 3;
}

TEST(BezierGram, MatchesNumericalIntegration) {
  Rng rng(7);
  for (int n = 4; n <= 10; ++n)
    for (int d = 1; d <= 4; ++d)
      for (int rep = 0; rep < 5; ++rep) {
        const double T = rng.uniform(0.1, 3.0);
        BezierCurve<double, 2>::ControlPoints P(2, n + 1);  // second axis zero (1-D curves are not supported)
        Eigen::VectorXd p(n + 1);
        for (int j = 0; j <= n; ++j) {
          P(0, j) = p[j] = rng.uniform(-2, 2);
          P(1, j) = 0.0;
        }
        const BezierCurve<double, 2> c(T, P);
        const double closed = std::pow(T, 1 - 2 * d) * p.dot(derivative_energy_matrix(n, d) * p);
        const double numeric = numeric_energy(c, static_cast<unsigned>(d));
        EXPECT_NEAR(closed, numeric, 1e-7 * std::max(1.0, std::abs(numeric))) << "n=" << n << " d=" << d;
      }
}

TEST(BezierGram, GramIsSymmetricAndSumsToOne) {
  for (int m = 0; m <= 12; ++m) {
    const Eigen::MatrixXd G = bernstein_gram(m);
    EXPECT_LT((G - G.transpose()).cwiseAbs().maxCoeff(), 1e-15);
    EXPECT_NEAR(G.sum(), 1.0, 1e-12);  // ∫ (Σ B_i)² = 1
  }
}

struct Fixture {
  std::vector<PathSegment<double, 3>> segments;
  std::vector<PlanningObstacle<double, 3>> obstacles;
  OptimizationRequest<double, 3> rq;
};

void expect_initial_state_and_continuity(const PiecewiseCurve<double, 3>& c, const V3& p, const V3& v, const V3& a) {
  EXPECT_LT((c.eval(0.0, 0) - p).norm(), 1e-9);
  EXPECT_LT((c.eval(0.0, 1) - v).norm(), 1e-8);
  EXPECT_LT((c.eval(0.0, 2) - a).norm(), 1e-7);
  for (std::size_t i = 0; i + 1 < c.num_pieces(); ++i)
    for (unsigned d = 0; d <= 2; ++d) {
      const V3 end = c.piece(i).eval(c.piece(i).duration(), d), start = c.piece(i + 1).eval(0.0, d);
      EXPECT_LT((end - start).norm(), 1e-7 * std::max(1.0, end.norm())) << "junction " << i << " order " << d;
    }
}

TEST(TrajectoryOptimizer, StraightLineWithObstacleBothModes) {
  for (bool elim : {true, false}) {
    MediumHorizonParams params;
    params.eliminate_equalities = elim;
    TrajectoryOptimizer<double, 3> opt(params);
    qp::DualActiveSetSolver solver;
    std::vector<PathSegment<double, 3>> segs(2);
    segs[0].from = V3(0, 0, 1);
    segs[0].to = V3(1, 0, 1);
    segs[0].duration = 1.0;
    segs[1].from = V3(1, 0, 1);
    segs[1].to = V3(2, 0.5, 1);
    segs[1].duration = 1.2;
    std::vector<PlanningObstacle<double, 3>> obs(1);
    obs[0].box = Box3(V3(0.3, 0.6, 0), V3(0.8, 1.2, 3));
    OptimizationRequest<double, 3> rq;
    rq.position = V3(0, 0, 1);
    rq.velocity = V3(0.3, 0.2, 0.0);
    rq.acceleration = V3(0.1, -0.2, 0.05);
    rq.half_extents = V3(0.25, 0.25, 0.15);
    rq.position_bounds = Box3(V3(-5, -5, 0.15), V3(5, 5, 3));
    rq.segments = segs;
    rq.obstacles = obs;
    PiecewiseCurve<double, 3> out;
    OptimizationStats st;
    ASSERT_EQ(opt.optimize(rq, solver, out, st), Status::Ok) << qp::to_string(st.qp_status);
    EXPECT_FALSE(st.soft_used);
    EXPECT_EQ(out.num_pieces(), 2u);
    EXPECT_EQ(st.equalities, elim ? 0 : 3 * 3 * 2);
    expect_initial_state_and_continuity(out, rq.position, rq.velocity, rq.acceleration);
    ASSERT_FALSE(opt.planes().empty());
    for (const auto& pp : opt.planes())
      for (unsigned j = 0; j <= out.piece(static_cast<std::size_t>(pp.piece)).degree(); ++j)
        EXPECT_LE(pp.plane.signed_distance(out.piece(static_cast<std::size_t>(pp.piece)).control_point(j)), 1e-7);
    EXPECT_LT((out.eval(out.duration()) - V3(2, 0.5, 1)).norm(), 0.3);
  }
}

TEST(TrajectoryOptimizer, ModesAgree) {
  Rng rng(11);
  for (int rep = 0; rep < 50; ++rep) {
    std::vector<PathSegment<double, 3>> segs(static_cast<std::size_t>(rng.uniform_int(1, 4)));
    V3 p(0, 0, 1);
    for (auto& s : segs) {
      s.from = p;
      p += V3(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-0.2, 0.2));
      s.to = p;
      s.duration = rng.uniform(0.5, 1.5);
    }
    OptimizationRequest<double, 3> rq;
    rq.position = segs[0].from;
    rq.velocity = V3(rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5), 0);
    rq.half_extents = V3(0.25, 0.25, 0.15);
    rq.position_bounds = Box3(V3(-10, -10, -10), V3(10, 10, 10));
    rq.segments = segs;
    double obj[2];
    PiecewiseCurve<double, 3> c[2];
    for (int m = 0; m < 2; ++m) {
      MediumHorizonParams params;
      params.eliminate_equalities = m == 0;
      TrajectoryOptimizer<double, 3> opt(params);
      qp::DualActiveSetSolver solver;
      OptimizationStats st;
      ASSERT_EQ(opt.optimize(rq, solver, c[m], st), Status::Ok);
      obj[m] = st.objective;
      expect_initial_state_and_continuity(c[m], rq.position, rq.velocity, rq.acceleration);
    }
    for (double t = 0; t <= c[0].duration(); t += 0.05) EXPECT_LT((c[0].eval(t) - c[1].eval(t)).norm(), 1e-5);
    (void)obj;  // objectives differ by constants between the formulations
  }
}

}  // namespace
}  // namespace mrnav::mh
