// Tests of geometry/separator.hpp: the closed-form box separator separates random disjoint box
// pairs with the margin and hyperplane of the SVM oracle (svm.hpp), is antisymmetric bit for bit,
// and refuses touching or overlapping boxes. DIM = 3 and DIM = 2.
#include "mrnav/geometry/separator.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <type_traits>
#include <utility>

#include "mrnav/core/rng.hpp"
#include "mrnav/geometry/svm.hpp"
#include "support/eigen_matchers.hpp"

namespace mrnav {
namespace {

template <unsigned DIM>
using Box = AlignedBox<double, DIM>;

/// Random disjoint pair: per axis b is below a, overlaps it, or is above it (at least one gap),
/// with log-uniform gaps in [1e-3, 3], some flat boxes and overlaps that end exactly on a face.
template <unsigned DIM>
std::pair<Box<DIM>, Box<DIM>> random_disjoint_pair(Rng& rng) {
  Box<DIM> a, b;
  for (unsigned k = 0; k < DIM; ++k) {
    const double c = rng.uniform(-5, 5);
    const double size = rng.bernoulli(0.05) ? 0.0 : rng.uniform(0.05, 3);
    a.min[k] = c - size / 2;
    a.max[k] = c + size / 2;
  }
  int relation[DIM];
  bool any_gap = false;
  while (!any_gap) {
    for (unsigned k = 0; k < DIM; ++k) {
      relation[k] = static_cast<int>(rng.uniform_int(-1, 1));
      any_gap = any_gap || relation[k] != 0;
    }
  }
  for (unsigned k = 0; k < DIM; ++k) {
    const double size = rng.bernoulli(0.05) ? 0.0 : rng.uniform(0.05, 3);
    if (relation[k] == 0) {
      double c = rng.uniform(a.min[k], a.max[k]);
      if (rng.bernoulli(0.1)) c = rng.bernoulli(0.5) ? a.min[k] : a.max[k];
      const double below = rng.bernoulli(0.1) ? 0.0 : rng.uniform(0, 3);
      b.min[k] = c - below;
      b.max[k] = c + (rng.bernoulli(0.1) ? 0.0 : rng.uniform(0, 3));
    } else {
      const double gap = std::exp(rng.uniform(std::log(1e-3), std::log(3.0)));
      if (relation[k] > 0) {
        b.min[k] = a.max[k] + gap;
        b.max[k] = b.min[k] + size;
      } else {
        b.max[k] = a.min[k] - gap;
        b.min[k] = b.max[k] - size;
      }
    }
  }
  if (rng.bernoulli(0.5)) std::swap(a, b);
  return {a, b};
}

/// Largest n·x + d over a's corners and smallest over b's.
template <unsigned DIM>
std::pair<double, double> corner_extremes(const Hyperplane<double, DIM>& h, const Box<DIM>& a, const Box<DIM>& b) {
  double top_a = -std::numeric_limits<double>::infinity(), bottom_b = std::numeric_limits<double>::infinity();
  const auto ca = box_corners(a), cb = box_corners(b);
  for (int i = 0; i < ca.cols(); ++i) {
    top_a = std::max(top_a, h.signed_distance(ca.col(i)));
    bottom_b = std::min(bottom_b, h.signed_distance(cb.col(i)));
  }
  return {top_a, bottom_b};
}

template <unsigned DIM>
void expect_bit_flipped(const Separator<double, DIM>& ab, const Separator<double, DIM>& ba) {
  EXPECT_VEC_BITEQ(ba.plane.normal, (-ab.plane.normal).eval());
  EXPECT_BITEQ(ba.plane.offset, -ab.plane.offset);
  EXPECT_BITEQ(ba.margin, ab.margin);
  EXPECT_VEC_BITEQ(ba.plane.normal, ab.plane.flipped().normal);
  EXPECT_BITEQ(ba.plane.offset, ab.plane.flipped().offset);
}

template <typename D>
class SeparatorTest : public ::testing::Test {};
using Dims = ::testing::Types<std::integral_constant<unsigned, 3>, std::integral_constant<unsigned, 2>>;
TYPED_TEST_SUITE(SeparatorTest, Dims);

TEST(Separator, HandWorkedExamples) {
  using V3 = VectorDIM<double, 3>;
  // Face to face along x.
  const Box<3> a(V3(0, 0, 0), V3(1, 1, 1)), b(V3(2, 0.5, -1), V3(3, 4, 0.5));
  const auto s = separating_hyperplane_with_margin(a, b);
  ASSERT_TRUE(s.has_value());
  EXPECT_VEC_EQ(s->plane.normal, V3(1, 0, 0));
  EXPECT_EQ(s->plane.offset, -1.5);
  EXPECT_EQ(s->margin, 0.5);
  // Corner to corner in 2-D: normal (1, 1)/sqrt 2 through (1.5, 1.5).
  using V2 = VectorDIM<double, 2>;
  const auto c = separating_hyperplane(Box<2>(V2(0, 0), V2(1, 1)), Box<2>(V2(2, 2), V2(3, 3)));
  ASSERT_TRUE(c.has_value());
  EXPECT_VEC_NEAR(c->normal, V2(std::sqrt(0.5), std::sqrt(0.5)), 1e-15);
  EXPECT_NEAR(c->signed_distance(V2(1.5, 1.5)), 0.0, 1e-15);
  // Edge to edge in 3-D, b below a in y.
  const auto e = separating_hyperplane_with_margin(a, Box<3>(V3(-3, -5, 0.2), V3(-1, -2, 0.4)));
  ASSERT_TRUE(e.has_value());
  EXPECT_VEC_NEAR(e->plane.normal, (V3(-1, -2, 0) / std::sqrt(5.0)).eval(), 1e-15);
  EXPECT_NEAR(e->margin, std::sqrt(5.0) / 2, 1e-15);
}

TYPED_TEST(SeparatorTest, SeparatesRandomDisjointPairsWithTheSvmOraclesMargin) {
  constexpr unsigned D = TypeParam::value;
  Rng rng = Rng(41).stream("separator_vs_svm", D);
  for (int trial = 0; trial < 10000; ++trial) {
    const auto [a, b] = random_disjoint_pair<D>(rng);
    const auto s = separating_hyperplane_with_margin(a, b);
    ASSERT_TRUE(s.has_value()) << "trial " << trial;
    const auto& h = s->plane;
    ASSERT_NEAR(h.normal.norm(), 1.0, 1e-15);
    const auto cp = closest_points(a, b);
    EXPECT_EQ(s->margin, cp.distance / 2);
    EXPECT_NEAR(cp.distance, box_box_distance(a, b).distance, 1e-12);
    // Every corner of a on the own side at least `margin` away, every corner of b beyond; tight.
    const auto [top_a, bottom_b] = corner_extremes<D>(h, a, b);
    const double tol = 1e-12 * (1 + a.max.cwiseAbs().maxCoeff() + b.max.cwiseAbs().maxCoeff());
    ASSERT_LE(top_a, -s->margin + tol) << "trial " << trial;
    ASSERT_GE(bottom_b, s->margin - tol) << "trial " << trial;
    EXPECT_NEAR(top_a, -s->margin, tol);
    EXPECT_NEAR(bottom_b, s->margin, tol);
    EXPECT_NEAR(h.max_signed_distance(a), -s->margin, tol);
    EXPECT_NEAR(h.min_signed_distance(b), s->margin, tol);
    // The SVM oracle finds the same margin and the same hyperplane (the hard-margin SVM of two
    // strictly separable sets is unique).
    const auto svm = hard_margin_svm(a, b);
    ASSERT_TRUE(svm.has_value()) << "trial " << trial;
    ASSERT_NEAR(svm->margin, s->margin, 1e-6) << "trial " << trial;
    ASSERT_VEC_NEAR(svm->plane.normal, h.normal, 1e-6) << "trial " << trial;
    ASSERT_NEAR(svm->plane.offset, h.offset, 1e-6) << "trial " << trial;
    // The plain variant returns the same plane.
    const auto plain = separating_hyperplane(a, b);
    ASSERT_TRUE(plain.has_value());
    EXPECT_VEC_BITEQ(plain->normal, h.normal);
    EXPECT_BITEQ(plain->offset, h.offset);
  }
}

TYPED_TEST(SeparatorTest, AgreesWithTheEnumerationOracle) {
  // The brute-force oracle is slow in 3-D (2192 supporting sets per pair): fewer pairs.
  constexpr unsigned D = TypeParam::value;
  Rng rng = Rng(42).stream("separator_vs_enumeration", D);
  const int pairs = D == 3 ? 300 : 3000;
  for (int trial = 0; trial < pairs; ++trial) {
    const auto [a, b] = random_disjoint_pair<D>(rng);
    const auto s = separating_hyperplane_with_margin(a, b);
    ASSERT_TRUE(s.has_value());
    const auto svm = hard_margin_svm_by_enumeration<double, D>(box_corners(a), box_corners(b));
    ASSERT_TRUE(svm.has_value()) << "trial " << trial;
    ASSERT_NEAR(svm->margin, s->margin, 1e-6) << "trial " << trial;
    ASSERT_VEC_NEAR(svm->plane.normal, s->plane.normal, 1e-6) << "trial " << trial;
    ASSERT_NEAR(svm->plane.offset, s->plane.offset, 1e-6) << "trial " << trial;
  }
}

TYPED_TEST(SeparatorTest, AntisymmetricBitForBit) {
  constexpr unsigned D = TypeParam::value;
  using V = VectorDIM<double, D>;
  Rng rng = Rng(43).stream("antisymmetry", D);
  for (int trial = 0; trial < 10000; ++trial) {
    const auto [a, b] = random_disjoint_pair<D>(rng);
    const auto ab = separating_hyperplane_with_margin(a, b);
    const auto ba = separating_hyperplane_with_margin(b, a);
    ASSERT_TRUE(ab.has_value() && ba.has_value());
    expect_bit_flipped<D>(*ab, *ba);
    // Deterministic: the same call gives the same bits.
    const auto again = separating_hyperplane_with_margin(a, b);
    EXPECT_VEC_BITEQ(again->plane.normal, ab->plane.normal);
    EXPECT_BITEQ(again->plane.offset, ab->plane.offset);
    // The closest pair swaps exactly.
    const auto p = closest_points(a, b), q = closest_points(b, a);
    EXPECT_VEC_BITEQ(p.on_a, q.on_b);
    EXPECT_VEC_BITEQ(p.on_b, q.on_a);
    EXPECT_BITEQ(p.distance, q.distance);
  }
  // Small-integer boxes: symmetric layouts where the offset cancels to an exact zero and signed
  // zeros appear; every ordered pair of a grid of boxes.
  std::vector<Box<D>> boxes;
  for (int trial = 0; trial < 300; ++trial) {
    V lo, hi;
    for (unsigned k = 0; k < D; ++k) {
      const double x = static_cast<double>(rng.uniform_int(-3, 3)), y = static_cast<double>(rng.uniform_int(-3, 3));
      lo[k] = std::min(x, y);
      hi[k] = std::max(x, y);
    }
    boxes.emplace_back(lo, hi);
  }
  int zero_offsets = 0, separated = 0;
  for (const auto& a : boxes) {
    for (const auto& b : boxes) {
      const auto ab = separating_hyperplane_with_margin(a, b);
      const auto ba = separating_hyperplane_with_margin(b, a);
      ASSERT_EQ(ab.has_value(), ba.has_value());
      ASSERT_EQ(ab.has_value(), !a.intersects(b));
      if (!ab) continue;
      ++separated;
      zero_offsets += ab->plane.offset == 0.0;
      expect_bit_flipped<D>(*ab, *ba);
    }
  }
  EXPECT_GT(separated, 10000);
  EXPECT_GT(zero_offsets, 10);
}

TYPED_TEST(SeparatorTest, NoneForOverlappingOrTouchingBoxes) {
  constexpr unsigned D = TypeParam::value;
  using V = VectorDIM<double, D>;
  Rng rng = Rng(44).stream("no_separator", D);
  for (int trial = 0; trial < 5000; ++trial) {
    auto [a, b] = random_disjoint_pair<D>(rng);
    // Close every gap: the boxes then overlap (gap < 0), touch exactly (gap = 0) or sit closer
    // than the threshold on every separated axis.
    const int mode = trial % 3;
    for (unsigned k = 0; k < D; ++k) {
      const double g = mode == 0 ? -rng.uniform(0.0, 0.05) : mode == 1 ? 0.0 : 1e-10 / D;
      const double size = b.max[k] - b.min[k];
      if (a.max[k] < b.min[k]) {
        b.min[k] = a.max[k] + g;
        b.max[k] = std::max(b.min[k] + size, a.max[k]);  // overlaps even when thinner than -g
      } else if (b.max[k] < a.min[k]) {
        b.max[k] = a.min[k] - g;
        b.min[k] = std::min(b.max[k] - size, a.min[k]);
      }
    }
    EXPECT_FALSE(separating_hyperplane(a, b).has_value()) << "mode " << mode;
    EXPECT_FALSE(separating_hyperplane(b, a).has_value()) << "mode " << mode;
    EXPECT_FALSE(separating_hyperplane_with_margin(a, b).has_value());
    if (mode < 2) {
      const auto cp = closest_points(a, b);
      EXPECT_EQ(cp.distance, 0.0);
      EXPECT_VEC_EQ(cp.on_a, cp.on_b);
      EXPECT_TRUE(a.inflated(1e-12).contains(cp.on_a));
      EXPECT_TRUE(b.inflated(1e-12).contains(cp.on_b));
    }
  }
  // Just above the threshold a separator exists and is right; the threshold is a parameter.
  const Box<D> a(V::Zero(), V::Ones());
  const Box<D> b = a.translated(V::Unit(0) * (1 + 1e-6));
  const auto s = separating_hyperplane_with_margin(a, b);
  ASSERT_TRUE(s.has_value());
  EXPECT_NEAR(s->margin, 0.5e-6, 1e-15);
  EXPECT_VEC_EQ(s->plane.normal, (V::Unit(0)));
  EXPECT_FALSE(separating_hyperplane(a, b, 1e-5).has_value());
  EXPECT_TRUE(separating_hyperplane(a, b, 0.0).has_value());
  EXPECT_FALSE(separating_hyperplane(a, a.translated(V::Unit(0)), 0.0).has_value());  // touching
  // Empty boxes and NaN have no separator.
  EXPECT_FALSE(separating_hyperplane(Box<D>::empty(), b).has_value());
  EXPECT_FALSE(separating_hyperplane(a, Box<D>::empty()).has_value());
  Box<D> nan_box = b;
  nan_box.max[D - 1] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(separating_hyperplane(a, nan_box).has_value());
  EXPECT_FALSE(separating_hyperplane(nan_box, a).has_value());
}

TYPED_TEST(SeparatorTest, ClosestPointsLieInTheBoxesAndAreClosest) {
  constexpr unsigned D = TypeParam::value;
  Rng rng = Rng(45).stream("closest_points", D);
  for (int trial = 0; trial < 2000; ++trial) {
    const auto [a, b] = random_disjoint_pair<D>(rng);
    const auto cp = closest_points(a, b);
    EXPECT_TRUE(a.contains(cp.on_a));
    EXPECT_TRUE(b.contains(cp.on_b));
    EXPECT_NEAR((cp.on_b - cp.on_a).norm(), cp.distance, 1e-12);
    // No sampled pair of points is closer.
    for (int s = 0; s < 20; ++s) {
      VectorDIM<double, D> x, y;
      for (unsigned k = 0; k < D; ++k) {
        x[k] = rng.uniform(a.min[k], a.max[k]);
        y[k] = rng.uniform(b.min[k], b.max[k]);
      }
      EXPECT_GE((y - x).norm(), cp.distance - 1e-12);
    }
  }
}

}  // namespace
}  // namespace mrnav
