// Tests of core/bezier.hpp: evaluation against the Bernstein formula, derivatives against finite
// differences and the closed form, splitting, degree elevation and the convex-hull bound.
#include "mrnav/core/bezier.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <type_traits>

#include "mrnav/core/rng.hpp"
#include "support/eigen_matchers.hpp"
#include "support/random.hpp"

namespace mrnav {
namespace {

using test::random_vector;

template <unsigned DIM>
BezierCurve<double, DIM> random_curve(Rng& rng, unsigned degree, double duration) {
  typename BezierCurve<double, DIM>::ControlPoints cps(static_cast<int>(DIM), static_cast<int>(degree) + 1);
  for (unsigned i = 0; i <= degree; ++i) cps.col(i) = random_vector<DIM>(rng, -10.0, 10.0);
  return BezierCurve<double, DIM>(duration, cps);
}

/// Σ B_{i,n}(t / T) P_i, straight from the definition.
template <unsigned DIM>
VectorDIM<double, DIM> bernstein_eval(const BezierCurve<double, DIM>& c, double t) {
  const double u = c.duration() > 0 ? std::clamp(t / c.duration(), 0.0, 1.0) : 0.0;
  VectorDIM<double, DIM> p = VectorDIM<double, DIM>::Zero();
  for (unsigned i = 0; i <= c.degree(); ++i) p += bernstein(i, c.degree(), u) * c.control_point(i);
  return p;
}

double binomial(unsigned n, unsigned k) {
  double c = 1;
  for (unsigned j = 1; j <= k; ++j) c = c * (n - k + j) / j;
  return c;
}

template <typename D>
class BezierTest : public ::testing::Test {};
using Dims = ::testing::Types<std::integral_constant<unsigned, 3>, std::integral_constant<unsigned, 2>>;
TYPED_TEST_SUITE(BezierTest, Dims);

TEST(Bernstein, BinomialsPartitionOfUnityAndSymmetry) {
  EXPECT_DOUBLE_EQ(bernstein(0u, 0u, 0.3), 1.0);
  EXPECT_DOUBLE_EQ(bernstein(2u, 4u, 0.5), 6.0 / 16.0);
  EXPECT_DOUBLE_EQ(bernstein(5u, 4u, 0.5), 0.0);
  Rng rng(1);
  for (int trial = 0; trial < 1000; ++trial) {
    const unsigned n = static_cast<unsigned>(rng.uniform_int(0, 20));
    const double u = rng.uniform01();
    double sum = 0;
    for (unsigned i = 0; i <= n; ++i) {
      const double b = bernstein(i, n, u);
      EXPECT_GE(b, 0.0);
      EXPECT_NEAR(b, binomial(n, i) * std::pow(u, i) * std::pow(1 - u, n - i), 1e-12);
      EXPECT_NEAR(b, bernstein(n - i, n, 1 - u), 1e-12);
      sum += b;
    }
    EXPECT_NEAR(sum, 1.0, 1e-12);
  }
}

TYPED_TEST(BezierTest, EvalMatchesBernsteinFormula) {
  constexpr unsigned D = TypeParam::value;
  Rng rng = Rng(2).stream("bezier_eval", D);
  for (int trial = 0; trial < 2000; ++trial) {
    const unsigned degree = 1 + trial % 9;
    const auto c = random_curve<D>(rng, degree, rng.uniform(0.1, 5.0));
    for (int s = 0; s < 10; ++s) {
      const double t = s == 0 ? 0.0 : s == 1 ? c.duration() : rng.uniform(0.0, c.duration());
      EXPECT_VEC_NEAR(c.eval(t), bernstein_eval(c, t), 1e-11);
      EXPECT_VEC_EQ(c.eval(t, 0), c.eval(t));
    }
    // Exact end points, clamping outside [0, duration].
    EXPECT_VEC_EQ(c.eval(0.0), c.control_point(0));
    EXPECT_VEC_EQ(c.eval(c.duration()), c.control_point(degree));
    EXPECT_VEC_EQ(c.eval(-1.0), c.control_point(0));
    EXPECT_VEC_EQ(c.eval(c.duration() + 1.0), c.control_point(degree));
  }
}

TYPED_TEST(BezierTest, FactoriesAndDegenerateCurves) {
  constexpr unsigned D = TypeParam::value;
  using V = VectorDIM<double, D>;
  const V a = V::Constant(1.0), b = V::Constant(3.0);
  const auto seg = BezierCurve<double, D>::segment(a, b, 2.0);
  EXPECT_EQ(seg.degree(), 1u);
  EXPECT_DOUBLE_EQ(seg.duration(), 2.0);
  EXPECT_VEC_NEAR(seg.eval(1.0), V::Constant(2.0), 1e-15);
  EXPECT_VEC_NEAR(seg.eval(0.5, 1), V::Constant(1.0), 1e-15);
  EXPECT_VEC_EQ(seg.eval(0.5, 2), V::Zero());
  const auto k = BezierCurve<double, D>::constant(a, 1.5);
  EXPECT_EQ(k.degree(), 0u);
  EXPECT_VEC_EQ(k.eval(0.7), a);
  EXPECT_VEC_EQ(k.eval(0.7, 1), V::Zero());
  EXPECT_VEC_EQ(k.derivative().eval(0.2), V::Zero());
  const BezierCurve<double, D> def;
  EXPECT_EQ(def.degree(), 0u);
  EXPECT_VEC_EQ(def.eval(3.0), V::Zero());
  // A zero-duration curve evaluates to its first point.
  const auto zero = BezierCurve<double, D>::segment(a, b, 0.0);
  EXPECT_VEC_EQ(zero.eval(0.0), a);
  EXPECT_VEC_EQ(zero.eval(1.0), a);
}

TYPED_TEST(BezierTest, DerivativesMatchCentralFiniteDifferences) {
  constexpr unsigned D = TypeParam::value;
  Rng rng = Rng(3).stream("bezier_fd", D);
  for (int trial = 0; trial < 1000; ++trial) {
    const unsigned degree = 1 + trial % 9;
    const auto c = random_curve<D>(rng, degree, rng.uniform(0.5, 5.0));
    const double h = 1e-5 * c.duration();
    for (unsigned order = 1; order <= std::min(3u, degree); ++order) {
      for (int s = 0; s < 5; ++s) {
        const double t = rng.uniform(h, c.duration() - h);
        const auto analytic = c.eval(t, order);
        const auto fd = ((c.eval(t + h, order - 1) - c.eval(t - h, order - 1)) / (2 * h)).eval();
        // Truncation O(h² |f'''|) plus rounding O(eps |f| / h), both relative to the magnitudes.
        const double scale = 1.0 + c.eval(t, order - 1).norm() / c.duration() + analytic.norm();
        EXPECT_VEC_NEAR(analytic, fd, 2e-6 * scale) << "degree " << degree << " order " << order;
      }
    }
    EXPECT_VEC_EQ(c.eval(0.5 * c.duration(), degree + 1), (VectorDIM<double, D>::Zero()));
  }
}

TYPED_TEST(BezierTest, DerivativeControlPointsMatchClosedForm) {
  constexpr unsigned D = TypeParam::value;
  using Curve = BezierCurve<double, D>;
  Rng rng = Rng(4).stream("bezier_dcp", D);
  for (int trial = 0; trial < 500; ++trial) {
    const unsigned n = 1 + trial % 9;
    const auto c = random_curve<D>(rng, n, rng.uniform(0.2, 4.0));
    const double T = c.duration();
    for (unsigned k = 1; k <= n; ++k) {
      const auto d = Curve::derivative_control_points(c.control_points(), T, k);
      ASSERT_EQ(d.cols(), static_cast<int>(n - k + 1));
      // Q_i = n! / (n-k)! / T^k Σ_j (-1)^(k-j) C(k, j) P_{i+j}.
      double falling = 1;
      for (unsigned j = 0; j < k; ++j) falling *= (n - j);
      for (unsigned i = 0; i + k <= n; ++i) {
        VectorDIM<double, D> q = VectorDIM<double, D>::Zero();
        for (unsigned j = 0; j <= k; ++j)
          q += (((k - j) % 2) ? -1.0 : 1.0) * binomial(k, j) * c.control_point(i + j);
        q *= falling / std::pow(T, k);
        EXPECT_VEC_NEAR(d.col(i), q, 1e-9 * (1 + q.norm()));
      }
      // The derivative curve evaluates to the derivative.
      const auto dc = c.derivative(k);
      EXPECT_EQ(dc.degree(), n - k);
      EXPECT_DOUBLE_EQ(dc.duration(), T);
      const double t = rng.uniform(0.0, T);
      EXPECT_VEC_NEAR(dc.eval(t), c.eval(t, k), 1e-9 * (1 + dc.eval(t).norm()));
    }
    const auto beyond = c.derivative(n + 1);
    EXPECT_EQ(beyond.degree(), 0u);
    EXPECT_VEC_EQ(beyond.eval(0.1), (VectorDIM<double, D>::Zero()));
  }
}

TYPED_TEST(BezierTest, SplitReproducesTheCurve) {
  constexpr unsigned D = TypeParam::value;
  Rng rng = Rng(5).stream("bezier_split", D);
  for (int trial = 0; trial < 1000; ++trial) {
    const unsigned degree = 1 + trial % 9;
    const auto c = random_curve<D>(rng, degree, rng.uniform(0.1, 5.0));
    const double ts = rng.uniform(0.0, c.duration());
    const auto [left, right] = c.split(ts);
    EXPECT_EQ(left.degree(), degree);
    EXPECT_EQ(right.degree(), degree);
    EXPECT_NEAR(left.duration(), ts, 1e-12);
    EXPECT_NEAR(left.duration() + right.duration(), c.duration(), 1e-12);
    EXPECT_VEC_EQ(left.control_point(0), c.control_point(0));
    EXPECT_VEC_EQ(right.control_point(degree), c.control_point(degree));
    EXPECT_VEC_EQ(left.control_point(degree), right.control_point(0));
    for (int s = 0; s < 8; ++s) {
      const double tl = rng.uniform(0.0, left.duration());
      EXPECT_VEC_NEAR(left.eval(tl), c.eval(tl), 1e-9);
      const double tr = rng.uniform(0.0, right.duration());
      EXPECT_VEC_NEAR(right.eval(tr), c.eval(left.duration() + tr), 1e-9);
    }
  }
}

TYPED_TEST(BezierTest, SubCurveReproducesTheCurve) {
  constexpr unsigned D = TypeParam::value;
  Rng rng = Rng(6).stream("bezier_sub", D);
  for (int trial = 0; trial < 1000; ++trial) {
    const unsigned degree = 1 + trial % 9;
    const auto c = random_curve<D>(rng, degree, rng.uniform(0.1, 5.0));
    double t0 = rng.uniform(0.0, c.duration()), t1 = rng.uniform(0.0, c.duration());
    if (t0 > t1) std::swap(t0, t1);
    const auto sub = c.sub_curve(t0, t1);
    EXPECT_EQ(sub.degree(), degree);
    EXPECT_NEAR(sub.duration(), t1 - t0, 1e-12);
    EXPECT_VEC_NEAR(sub.eval(0.0), c.eval(t0), 1e-9);
    EXPECT_VEC_NEAR(sub.eval(sub.duration()), c.eval(t1), 1e-9);
    for (int s = 0; s < 8; ++s) {
      const double t = rng.uniform(0.0, sub.duration());
      EXPECT_VEC_NEAR(sub.eval(t), c.eval(t0 + t), 1e-9);
    }
  }
  // Whole curve, clamped windows, empty window.
  const auto c = random_curve<D>(rng, 5, 2.0);
  const auto whole = c.sub_curve(0.0, 2.0);
  EXPECT_DOUBLE_EQ(whole.duration(), 2.0);
  EXPECT_MAT_NEAR(whole.control_points(), c.control_points(), 0.0);
  const auto clamped = c.sub_curve(-1.0, 5.0);
  EXPECT_DOUBLE_EQ(clamped.duration(), 2.0);
  EXPECT_MAT_NEAR(clamped.control_points(), c.control_points(), 0.0);
  const auto tail = c.sub_curve(1.5, 9.0);
  EXPECT_NEAR(tail.duration(), 0.5, 1e-15);
  EXPECT_VEC_NEAR(tail.eval(0.25), c.eval(1.75), 1e-9);
  const auto point = c.sub_curve(0.7, 0.7);
  EXPECT_DOUBLE_EQ(point.duration(), 0.0);
  EXPECT_VEC_NEAR(point.eval(0.0), c.eval(0.7), 1e-9);
}

TYPED_TEST(BezierTest, ElevationKeepsTheCurve) {
  constexpr unsigned D = TypeParam::value;
  Rng rng = Rng(7).stream("bezier_elevate", D);
  for (int trial = 0; trial < 1000; ++trial) {
    const unsigned degree = trial % 10;  // includes degree 0
    const auto c = random_curve<D>(rng, degree, rng.uniform(0.1, 5.0));
    auto e = c.elevated();
    EXPECT_EQ(e.degree(), degree + 1);
    EXPECT_DOUBLE_EQ(e.duration(), c.duration());
    EXPECT_VEC_EQ(e.control_point(0), c.control_point(0));
    EXPECT_VEC_EQ(e.control_point(degree + 1), c.control_point(degree));
    e = e.elevated().elevated();
    for (int s = 0; s < 8; ++s) {
      const double t = rng.uniform(0.0, c.duration());
      EXPECT_VEC_NEAR(e.eval(t), c.eval(t), 1e-10);
      if (degree >= 1) {
        EXPECT_VEC_NEAR(e.eval(t, 1), c.eval(t, 1), 1e-8 * (1 + c.eval(t, 1).norm()));
      }
    }
  }
}

TYPED_TEST(BezierTest, ConvexHullPropertySamplesLieInBoundingBox) {
  constexpr unsigned D = TypeParam::value;
  Rng rng = Rng(8).stream("bezier_hull", D);
  for (int trial = 0; trial < 10000; ++trial) {
    const unsigned degree = trial % 10;
    const auto c = random_curve<D>(rng, degree, rng.uniform(0.1, 5.0));
    const auto box = c.bounding_box();
    ASSERT_FALSE(box.is_empty());
    for (unsigned i = 0; i <= degree; ++i) ASSERT_TRUE(box.contains(c.control_point(i)));
    // Tight: every face of the box holds a control point.
    for (unsigned k = 0; k < D; ++k) {
      EXPECT_EQ(box.min[k], c.control_points().row(k).minCoeff());
      EXPECT_EQ(box.max[k], c.control_points().row(k).maxCoeff());
    }
    const auto grown = box.inflated(1e-12);  // evaluation rounds; the hull property is exact
    for (int s = 0; s < 16; ++s) {
      const double t = rng.uniform(0.0, c.duration());
      ASSERT_TRUE(grown.contains(c.eval(t))) << "trial " << trial << " t " << t;
    }
  }
}

}  // namespace
}  // namespace mrnav
