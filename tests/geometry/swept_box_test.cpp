// Tests of geometry/swept_box.hpp: every sampled position of the moving box lies in its swept box
// (segments, Bézier pieces and windows of them, piecewise curves, constant velocity), windows are
// tighter than whole pieces, and the DREAM use — separate the swept box from an obstacle, shift
// the plane by the robot shape, constrain the control points — keeps the robot box clear.
#include "mrnav/geometry/swept_box.hpp"

#include <gtest/gtest.h>

#include <type_traits>
#include <vector>

#include "mrnav/core/rng.hpp"
#include "mrnav/geometry/separator.hpp"
#include "support/eigen_matchers.hpp"
#include "support/random.hpp"

namespace mrnav {
namespace {

using test::random_vector;

template <unsigned DIM>
AlignedBox<double, DIM> random_shape(Rng& rng) {
  // Not necessarily centred on the reference point.
  return AlignedBox<double, DIM>::from_center_size(random_vector<DIM>(rng, -0.2, 0.2), random_vector<DIM>(rng, 0, 1));
}

template <unsigned DIM>
BezierCurve<double, DIM> random_curve(Rng& rng) {
  const int degree = static_cast<int>(rng.uniform_int(1, 8));
  typename BezierCurve<double, DIM>::ControlPoints cps(static_cast<int>(DIM), degree + 1);
  for (int i = 0; i <= degree; ++i) cps.col(i) = random_vector<DIM>(rng, -5, 5);
  return BezierCurve<double, DIM>(rng.uniform(0.2, 3), cps);
}

template <unsigned DIM>
bool contains_placed(const AlignedBox<double, DIM>& swept, const AlignedBox<double, DIM>& shape,
                     const VectorDIM<double, DIM>& p) {
  return swept.inflated(1e-9).contains(shape.translated(p));
}

template <typename D>
class SweptBoxTest : public ::testing::Test {};
using Dims = ::testing::Types<std::integral_constant<unsigned, 3>, std::integral_constant<unsigned, 2>>;
TYPED_TEST_SUITE(SweptBoxTest, Dims);

TYPED_TEST(SweptBoxTest, Segment) {
  constexpr unsigned D = TypeParam::value;
  using V = VectorDIM<double, D>;
  Rng rng = Rng(61).stream("segment", D);
  for (int trial = 0; trial < 1000; ++trial) {
    const auto shape = random_shape<D>(rng);
    const V p0 = random_vector<D>(rng, -5, 5), p1 = random_vector<D>(rng, -5, 5);
    const auto s = swept_box(shape, p0, p1);
    // Exactly the hull of the two end boxes.
    auto hull = shape.translated(p0);
    hull.extend(shape.translated(p1));
    EXPECT_VEC_NEAR(s.min, hull.min, 1e-12);
    EXPECT_VEC_NEAR(s.max, hull.max, 1e-12);
    for (int k = 0; k < 20; ++k) {
      const double f = rng.uniform01();
      EXPECT_TRUE(contains_placed<D>(s, shape, V(p0 + f * (p1 - p0))));
    }
    // Same as the Bézier segment; a point shape gives the positions' box; expressions bind.
    const auto seg = BezierCurve<double, D>::segment(p0, p1, 1.0);
    EXPECT_VEC_NEAR(swept_box(shape, seg).min, s.min, 1e-12);
    EXPECT_VEC_NEAR(swept_box(shape, seg).max, s.max, 1e-12);
    const auto pts = swept_box(AlignedBox<double, D>(), p0, p0 + (p1 - p0));
    EXPECT_VEC_NEAR(pts.min, p0.cwiseMin(p1), 1e-12);
  }
}

TYPED_TEST(SweptBoxTest, BezierPieceAndWindows) {
  constexpr unsigned D = TypeParam::value;
  Rng rng = Rng(62).stream("bezier", D);
  for (int trial = 0; trial < 2000; ++trial) {
    const auto shape = random_shape<D>(rng);
    const auto c = random_curve<D>(rng);
    const auto whole = swept_box(shape, c);
    EXPECT_TRUE(whole == minkowski_sum(c.bounding_box(), shape));
    for (int k = 0; k < 20; ++k) ASSERT_TRUE(contains_placed<D>(whole, shape, c.eval(rng.uniform(0, c.duration()))));
    double t0 = rng.uniform(0, c.duration()), t1 = rng.uniform(0, c.duration());
    if (t0 > t1) std::swap(t0, t1);
    const auto window = swept_box(shape, c, t0, t1);
    EXPECT_TRUE(whole.inflated(1e-9).contains(window));  // a window is never larger
    for (int k = 0; k < 20; ++k) ASSERT_TRUE(contains_placed<D>(window, shape, c.eval(rng.uniform(t0, t1))));
    ASSERT_TRUE(contains_placed<D>(window, shape, c.eval(t0)));
    ASSERT_TRUE(contains_placed<D>(window, shape, c.eval(t1)));
    // Clamped to the piece, integer literals bind.
    const auto clamped = swept_box(shape, c, -1, 100);
    EXPECT_VEC_NEAR(clamped.min, whole.min, 1e-12);
    EXPECT_VEC_NEAR(clamped.max, whole.max, 1e-12);
  }
  // A short window of a long curve is much tighter than the whole piece.
  using V = VectorDIM<double, D>;
  const auto line = BezierCurve<double, D>::segment(V::Zero(), V::Constant(10.0), 10.0);
  const auto w = swept_box(AlignedBox<double, D>(), line, 4.0, 5.0);
  EXPECT_VEC_NEAR(w.min, V::Constant(4.0), 1e-12);
  EXPECT_VEC_NEAR(w.max, V::Constant(5.0), 1e-12);
}

TYPED_TEST(SweptBoxTest, PiecewiseCurveWindows) {
  constexpr unsigned D = TypeParam::value;
  Rng rng = Rng(63).stream("piecewise", D);
  for (int trial = 0; trial < 500; ++trial) {
    std::vector<BezierCurve<double, D>> pieces;
    const int n = static_cast<int>(rng.uniform_int(1, 5));
    for (int i = 0; i < n; ++i) pieces.push_back(random_curve<D>(rng));  // not even continuous
    const PiecewiseCurve<double, D> curve(pieces);
    const auto shape = random_shape<D>(rng);
    const double T = curve.duration();
    double t0 = rng.uniform(-1, T + 1), t1 = rng.uniform(-1, T + 1);
    if (t0 > t1) std::swap(t0, t1);
    const auto s = swept_box(shape, curve, t0, t1);
    for (int k = 0; k < 50; ++k) ASSERT_TRUE(contains_placed<D>(s, shape, curve.eval(rng.uniform(t0, t1))));
    for (std::size_t i = 0; i < curve.num_pieces(); ++i) {  // boundaries inside the window
      const double tb = curve.piece_start(i);
      if (tb >= t0 && tb <= t1) {
        ASSERT_TRUE(contains_placed<D>(s, shape, curve.eval(tb)));
      }
    }
    ASSERT_TRUE(contains_placed<D>(s, shape, curve.eval(t0)));
    ASSERT_TRUE(contains_placed<D>(s, shape, curve.eval(t1)));
    // Never larger than the whole curve's bound.
    EXPECT_TRUE(minkowski_sum(curve.bounding_box(), shape).inflated(1e-9).contains(s));
    // Windows wholly before the start or after the end hold the end points.
    const auto before = swept_box(shape, curve, -3.0, -1.0);
    EXPECT_TRUE(before == shape.translated(curve.eval(0.0)));
    const auto after = swept_box(shape, curve, T + 1, T + 2);
    EXPECT_TRUE(after == shape.translated(curve.eval(T)));
  }
}

TYPED_TEST(SweptBoxTest, ConstantVelocity) {
  constexpr unsigned D = TypeParam::value;
  using V = VectorDIM<double, D>;
  Rng rng = Rng(64).stream("constant_velocity", D);
  for (int trial = 0; trial < 1000; ++trial) {
    const auto box = AlignedBox<double, D>::from_center_size(random_vector<D>(rng, -5, 5), random_vector<D>(rng, 0.1, 2));
    const V v = random_vector<D>(rng, -1, 1);
    double t0 = rng.uniform(-2, 5), t1 = rng.uniform(-2, 5);
    if (t0 > t1) std::swap(t0, t1);
    const auto s = swept_box_constant_velocity(box, v, t0, t1);
    for (int k = 0; k < 20; ++k) {
      const double t = rng.uniform(t0, t1);
      ASSERT_TRUE(s.inflated(1e-9).contains(box.translated(v * t)));
    }
    // Tight: the end boxes touch the bound's faces; equals the shape swept along the segment.
    auto hull = box.translated(v * t0);
    hull.extend(box.translated(v * t1));
    EXPECT_VEC_NEAR(s.min, hull.min, 1e-12);
    EXPECT_VEC_NEAR(s.max, hull.max, 1e-12);
    const auto seg = swept_box(box, V(v * t0), V(v * t1));
    EXPECT_VEC_NEAR(seg.min, s.min, 1e-12);
    EXPECT_VEC_NEAR(seg.max, s.max, 1e-12);
  }
}

TYPED_TEST(SweptBoxTest, SeparatedSweptBoxKeepsTheRobotClearThroughShiftedControlPointRows) {
  // DREAM's obstacle rows: plane = SVM(robot swept box, obstacle), shifted by the robot's half
  // extents; a piece whose control points all satisfy the shifted plane keeps the robot box on
  // the own side at every instant (convex-hull property).
  constexpr unsigned D = TypeParam::value;
  using V = VectorDIM<double, D>;
  Rng rng = Rng(65).stream("dream_rows", D);
  int checked = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    const V half = random_vector<D>(rng, 0.1, 0.4);
    const auto shape = AlignedBox<double, D>(-half, half);
    const auto c = random_curve<D>(rng);
    const auto swept = swept_box(shape, c);
    const auto obstacle = AlignedBox<double, D>::from_center_size(random_vector<D>(rng, -8, 8), random_vector<D>(rng, 0.2, 2));
    const auto plane = separating_hyperplane(swept, obstacle);
    if (!plane) continue;
    ++checked;
    const auto row = plane->shifted_for_box(half);
    for (unsigned i = 0; i <= c.degree(); ++i) ASSERT_LE(row.signed_distance(c.control_point(i)), 1e-9);
    for (int k = 0; k < 20; ++k) {
      const auto robot = shape.translated(c.eval(rng.uniform(0, c.duration())));
      ASSERT_LE(plane->max_signed_distance(robot), 1e-9);
      ASSERT_FALSE(robot.overlaps_interior(obstacle));
    }
  }
  EXPECT_GT(checked, 500);
}

}  // namespace
}  // namespace mrnav
