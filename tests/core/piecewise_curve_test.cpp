// Tests of core/piecewise_curve.hpp: evaluation across pieces and at their boundaries, before the
// start and after the end, piecewise-linear construction, and the hull / derivative bounds.
#include "mrnav/core/piecewise_curve.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <vector>

#include "mrnav/core/rng.hpp"
#include "support/eigen_matchers.hpp"

namespace mrnav {
namespace {

using V3 = VectorDIM<double, 3>;
using Curve3 = PiecewiseCurve<double, 3>;
using Piece3 = BezierCurve<double, 3>;

V3 random_v3(Rng& rng, double lo, double hi) { return V3(rng.uniform(lo, hi), rng.uniform(lo, hi), rng.uniform(lo, hi)); }

/// Random C0-continuous piecewise Bézier curve: piece i starts where piece i-1 ends.
Curve3 random_continuous_curve(Rng& rng, int pieces) {
  std::vector<Piece3> ps;
  V3 start = random_v3(rng, -5, 5);
  for (int i = 0; i < pieces; ++i) {
    const int degree = static_cast<int>(rng.uniform_int(1, 8));
    Piece3::ControlPoints cps(3, degree + 1);
    cps.col(0) = start;
    for (int j = 1; j <= degree; ++j) cps.col(j) = random_v3(rng, -5, 5);
    ps.emplace_back(rng.uniform(0.2, 3.0), cps);
    start = cps.col(degree);
  }
  return Curve3(ps);
}

TEST(PiecewiseCurve, EvalMatchesThePieceAcrossPieces) {
  Rng rng(11);
  for (int trial = 0; trial < 300; ++trial) {
    const int n = static_cast<int>(rng.uniform_int(1, 6));
    const Curve3 c = random_continuous_curve(rng, n);
    ASSERT_EQ(c.num_pieces(), static_cast<std::size_t>(n));
    double total = 0;
    for (int i = 0; i < n; ++i) {
      EXPECT_NEAR(c.piece_start(static_cast<std::size_t>(i)), total, 1e-12);
      total += c.piece(static_cast<std::size_t>(i)).duration();
    }
    EXPECT_NEAR(c.duration(), total, 1e-12);
    for (int s = 0; s < 30; ++s) {
      const double t = rng.uniform(0.0, c.duration());
      const std::size_t i = c.piece_index(t);
      ASSERT_LT(i, c.num_pieces());
      const double start = c.piece_start(i);
      EXPECT_LE(start, t);
      EXPECT_LE(t, start + c.piece(i).duration());
      for (unsigned order = 0; order <= 2; ++order)
        EXPECT_VEC_EQ(c.eval(t, order), c.piece(i).eval(t - start, order));
    }
  }
}

TEST(PiecewiseCurve, PieceBoundaries) {
  Rng rng(12);
  for (int trial = 0; trial < 200; ++trial) {
    const Curve3 c = random_continuous_curve(rng, 4);
    for (std::size_t i = 1; i < c.num_pieces(); ++i) {
      const double tb = c.piece_start(i);
      // At a boundary the later piece is active, at its own time 0.
      EXPECT_EQ(c.piece_index(tb), i);
      EXPECT_VEC_EQ(c.eval(tb), c.piece(i).eval(0.0));
      EXPECT_VEC_EQ(c.eval(tb, 1), c.piece(i).eval(0.0, 1));
      // Continuous curve: the earlier piece ends there too, and the position is continuous.
      EXPECT_VEC_NEAR(c.piece(i - 1).eval(c.piece(i - 1).duration()), c.eval(tb), 1e-12);
      EXPECT_VEC_NEAR(c.eval(std::nextafter(tb, 0.0)), c.eval(tb), 1e-9);
    }
    EXPECT_EQ(c.piece_index(0.0), 0u);
    EXPECT_EQ(c.piece_index(c.duration()), c.num_pieces() - 1);
    EXPECT_EQ(c.piece_index(-1.0), 0u);
    EXPECT_EQ(c.piece_index(c.duration() + 1.0), c.num_pieces() - 1);
  }
}

TEST(PiecewiseCurve, BeforeStartAndAfterEnd) {
  Rng rng(13);
  for (int trial = 0; trial < 200; ++trial) {
    const Curve3 c = random_continuous_curve(rng, 3);
    const V3 first = c.piece(0).control_point(0);
    const Piece3& last_piece = c.piece(c.num_pieces() - 1);
    const V3 last = last_piece.control_point(last_piece.degree());
    EXPECT_VEC_EQ(c.eval(0.0), first);
    EXPECT_VEC_EQ(c.eval(-0.5), first);
    EXPECT_VEC_EQ(c.eval(-1e9), first);
    // Starting derivatives are the first piece's.
    EXPECT_VEC_EQ(c.eval(0.0, 1), c.piece(0).eval(0.0, 1));
    EXPECT_VEC_EQ(c.eval(c.duration()), last);
    for (double dt : {0.0, 1e-9, 0.5, 1e6}) {
      EXPECT_VEC_EQ(c.eval(c.duration() + dt), last);
      for (unsigned order = 1; order <= 3; ++order) EXPECT_VEC_EQ(c.eval(c.duration() + dt, order), V3::Zero());
    }
  }
}

TEST(PiecewiseCurve, PiecewiseLinearDurationsAndValues) {
  Rng rng(14);
  for (int trial = 0; trial < 200; ++trial) {
    const int n = static_cast<int>(rng.uniform_int(2, 8));
    std::vector<V3> wps;
    std::vector<double> durations;
    for (int i = 0; i < n; ++i) wps.push_back(random_v3(rng, -10, 10));
    for (int i = 0; i + 1 < n; ++i) durations.push_back(rng.uniform(0.1, 4.0));
    const Curve3 c = Curve3::piecewise_linear(wps, durations);
    ASSERT_EQ(c.num_pieces(), static_cast<std::size_t>(n - 1));
    double t = 0;
    for (int i = 0; i + 1 < n; ++i) {
      const std::size_t k = static_cast<std::size_t>(i);
      EXPECT_EQ(c.piece(k).degree(), 1u);
      EXPECT_DOUBLE_EQ(c.piece(k).duration(), durations[k]);
      EXPECT_NEAR(c.piece_start(k), t, 1e-12);
      EXPECT_VEC_NEAR(c.eval(t), wps[k], 1e-12);
      const double f = rng.uniform01();
      EXPECT_VEC_NEAR(c.eval(t + f * durations[k]), (wps[k] + f * (wps[k + 1] - wps[k])).eval(), 1e-9);
      EXPECT_VEC_NEAR(c.eval(t + f * durations[k], 1), ((wps[k + 1] - wps[k]) / durations[k]).eval(), 1e-9);
      EXPECT_VEC_EQ(c.eval(t + f * durations[k], 2), V3::Zero());
      t += durations[k];
    }
    EXPECT_NEAR(c.duration(), t, 1e-12);
    EXPECT_VEC_EQ(c.eval(c.duration()), wps.back());
  }
}

TEST(PiecewiseCurve, PiecewiseLinearAtSpeed) {
  Rng rng(15);
  for (int trial = 0; trial < 100; ++trial) {
    std::vector<V3> wps;
    for (int i = 0; i < 5; ++i) wps.push_back(random_v3(rng, -10, 10));
    const double speed = rng.uniform(0.2, 3.0);
    const Curve3 c = Curve3::piecewise_linear_at_speed(wps, speed);
    double length = 0;
    for (std::size_t i = 0; i + 1 < wps.size(); ++i) {
      const double d = (wps[i + 1] - wps[i]).norm();
      length += d;
      EXPECT_NEAR(c.piece(i).duration(), d / speed, 1e-12);
      EXPECT_NEAR(c.eval(c.piece_start(i) + 0.5 * c.piece(i).duration(), 1).norm(), speed, 1e-9);
    }
    EXPECT_NEAR(c.duration(), length / speed, 1e-9);
  }
}

TEST(PiecewiseCurve, SingleWaypointAndInvalidInput) {
  const V3 p(1, 2, 3);
  const Curve3 c = Curve3::piecewise_linear({p}, {});
  EXPECT_EQ(c.num_pieces(), 1u);
  EXPECT_DOUBLE_EQ(c.duration(), 0.0);
  for (double t : {-1.0, 0.0, 2.0}) {
    EXPECT_VEC_EQ(c.eval(t), p);
    EXPECT_VEC_EQ(c.eval(t, 1), V3::Zero());
  }
  EXPECT_THROW(Curve3::piecewise_linear({}, {}), std::invalid_argument);
  EXPECT_THROW(Curve3::piecewise_linear({p, p}, {}), std::invalid_argument);
  EXPECT_THROW(Curve3::piecewise_linear({p, p}, {1.0, 2.0}), std::invalid_argument);
}

TEST(PiecewiseCurve, RepeatedWaypointsGiveZeroDurationPiecesThatEvalSkips) {
  // An LH path may repeat a waypoint (e.g. the start); the zero-duration piece must not make
  // any evaluation NaN, at the start in particular.
  const V3 a(0, 0, 0), b(2, 0, 0), c(2, 2, 0);
  const Curve3 curve = Curve3::piecewise_linear_at_speed({a, a, b, b, c}, 1.0);
  ASSERT_EQ(curve.num_pieces(), 4u);
  EXPECT_DOUBLE_EQ(curve.duration(), 4.0);
  for (double t : {-1.0, 0.0, 1.0, 2.0, 3.0, 4.0, 5.0}) {
    for (unsigned order = 0; order <= 2; ++order) EXPECT_TRUE(curve.eval(t, order).allFinite()) << t << " " << order;
  }
  EXPECT_VEC_EQ(curve.eval(0.0), a);
  EXPECT_VEC_NEAR(curve.eval(0.0, 1), V3(1, 0, 0), 1e-15);
  EXPECT_VEC_NEAR(curve.eval(1.0), V3(1, 0, 0), 1e-15);
  EXPECT_VEC_NEAR(curve.eval(2.0, 1), V3(0, 1, 0), 1e-15);  // boundary: the next moving piece
  EXPECT_VEC_NEAR(curve.eval(3.0), V3(2, 1, 0), 1e-15);
  EXPECT_VEC_EQ(curve.max_abs_derivative_bound(1), V3(1, 1, 0));
}

TEST(PiecewiseCurve, ConstructionAppendAndClear) {
  Rng rng(16);
  const Curve3 a = random_continuous_curve(rng, 3);
  Curve3 b;
  EXPECT_TRUE(b.empty());
  EXPECT_DOUBLE_EQ(b.duration(), 0.0);
  for (const auto& p : a.pieces()) b.append(p);
  EXPECT_EQ(b.num_pieces(), 3u);
  EXPECT_DOUBLE_EQ(b.duration(), a.duration());
  for (int s = 0; s < 20; ++s) {
    const double t = rng.uniform(-1.0, a.duration() + 1.0);
    EXPECT_VEC_EQ(a.eval(t), b.eval(t));
  }
  b.clear();
  EXPECT_TRUE(b.empty());
  EXPECT_DOUBLE_EQ(b.duration(), 0.0);
}

TEST(PiecewiseCurve, BoundingBoxAndDerivativeBounds) {
  Rng rng(17);
  for (int trial = 0; trial < 300; ++trial) {
    const Curve3 c = random_continuous_curve(rng, 4);
    const auto box = c.bounding_box().inflated(1e-12);
    const V3 vbound = c.max_abs_derivative_bound(1) * (1 + 1e-12);
    const V3 abound = c.max_abs_derivative_bound(2) * (1 + 1e-12);
    for (int s = 0; s < 50; ++s) {
      const double t = rng.uniform(0.0, c.duration());
      ASSERT_TRUE(box.contains(c.eval(t)));
      EXPECT_TRUE((c.eval(t, 1).cwiseAbs().array() <= vbound.array() + 1e-12).all());
      EXPECT_TRUE((c.eval(t, 2).cwiseAbs().array() <= abound.array() + 1e-12).all());
    }
  }
}

TEST(PiecewiseCurve, TwoDimensional) {
  using V2 = VectorDIM<double, 2>;
  const auto c = PiecewiseCurve<double, 2>::piecewise_linear({V2(0, 0), V2(1, 0), V2(1, 1)}, {1.0, 2.0});
  EXPECT_DOUBLE_EQ(c.duration(), 3.0);
  EXPECT_VEC_NEAR(c.eval(2.0), V2(1, 0.5), 1e-15);
  EXPECT_VEC_NEAR(c.eval(2.0, 1), V2(0, 0.5), 1e-15);
  EXPECT_VEC_EQ(c.eval(10.0), V2(1, 1));
}

}  // namespace
}  // namespace mrnav
