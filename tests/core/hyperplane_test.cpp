// Tests of core/hyperplane.hpp: signed distances, flipping, planes through a point, the box
// extremes over corners and shifted_for_box.
#include "mrnav/core/hyperplane.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <limits>
#include <type_traits>

#include "mrnav/core/rng.hpp"
#include "support/eigen_matchers.hpp"
#include "support/random.hpp"

namespace mrnav {
namespace {

using test::random_vector;

template <unsigned DIM>
VectorDIM<double, DIM> random_unit(Rng& rng) {
  VectorDIM<double, DIM> v;
  do {
    for (unsigned k = 0; k < DIM; ++k) v[k] = rng.normal(0, 1);
  } while (v.norm() < 1e-3);
  return v.normalized();
}

template <typename D>
class HyperplaneTest : public ::testing::Test {};
using Dims = ::testing::Types<std::integral_constant<unsigned, 3>, std::integral_constant<unsigned, 2>>;
TYPED_TEST_SUITE(HyperplaneTest, Dims);

TYPED_TEST(HyperplaneTest, ThroughFlippedAndSignedDistance) {
  constexpr unsigned D = TypeParam::value;
  using H = Hyperplane<double, D>;
  Rng rng = Rng(31).stream("plane", D);
  const H def;
  EXPECT_VEC_EQ(def.normal, (VectorDIM<double, D>::UnitX()));
  EXPECT_EQ(def.offset, 0.0);
  for (int trial = 0; trial < 1000; ++trial) {
    const auto n = random_unit<D>(rng);
    const auto p = random_vector<D>(rng, -5, 5);
    const H h = H::through(p, n);
    EXPECT_NEAR(h.signed_distance(p), 0.0, 1e-12);
    const double s = rng.uniform(-3, 3);
    const VectorDIM<double, D> x = p + s * n;
    EXPECT_NEAR(h.signed_distance(x), s, 1e-12);  // Euclidean distance, positive away from own side
    const H f = h.flipped();
    EXPECT_VEC_EQ(f.normal, (-n).eval());
    EXPECT_EQ(f.offset, -h.offset);
    EXPECT_EQ(f.signed_distance(x), -h.signed_distance(x));
    EXPECT_VEC_BITEQ(f.flipped().normal, h.normal);
  }
}

TYPED_TEST(HyperplaneTest, BoxExtremesMatchCorners) {
  constexpr unsigned D = TypeParam::value;
  Rng rng = Rng(32).stream("extremes", D);
  for (int trial = 0; trial < 2000; ++trial) {
    const Hyperplane<double, D> h(random_unit<D>(rng), rng.uniform(-3, 3));
    const auto b = AlignedBox<double, D>::from_center_size(random_vector<D>(rng, -3, 3), random_vector<D>(rng, 0, 2));
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (int c = 0; c < (1 << D); ++c) {
      VectorDIM<double, D> p;
      for (unsigned k = 0; k < D; ++k) p[k] = ((c >> k) & 1) ? b.max[k] : b.min[k];
      lo = std::min(lo, h.signed_distance(p));
      hi = std::max(hi, h.signed_distance(p));
    }
    EXPECT_NEAR(h.max_signed_distance(b), hi, 1e-12);
    EXPECT_NEAR(h.min_signed_distance(b), lo, 1e-12);
  }
}

TYPED_TEST(HyperplaneTest, ShiftedForBoxKeepsTheWholeBoxOnTheOwnSide) {
  constexpr unsigned D = TypeParam::value;
  using V = VectorDIM<double, D>;
  Rng rng = Rng(33).stream("shifted", D);
  for (int trial = 0; trial < 5000; ++trial) {
    const Hyperplane<double, D> h(random_unit<D>(rng), rng.uniform(-3, 3));
    const V half = random_vector<D>(rng, 0, 1.5);
    const auto shifted = h.shifted_for_box(half);
    EXPECT_VEC_EQ(shifted.normal, h.normal);
    // Moved towards the own side, by the box's support along the normal.
    EXPECT_NEAR(shifted.offset - h.offset, h.normal.cwiseAbs().dot(half), 1e-12);
    EXPECT_GE(shifted.offset, h.offset);
    // A centre on the own side of the shifted plane puts every corner on the own side of h.
    V centre = random_vector<D>(rng, -5, 5);
    const double s = shifted.signed_distance(centre);
    if (s > 0) centre -= (s + rng.uniform(0, 1)) * h.normal;
    ASSERT_LE(shifted.signed_distance(centre), 1e-12);
    const auto box = AlignedBox<double, D>(centre - half, centre + half);
    EXPECT_LE(h.max_signed_distance(box), 1e-12);
    for (int c = 0; c < (1 << D); ++c) {
      V p;
      for (unsigned k = 0; k < D; ++k) p[k] = ((c >> k) & 1) ? box.max[k] : box.min[k];
      EXPECT_LE(h.signed_distance(p), 1e-12);
    }
    // Tight: a centre on the shifted plane puts one corner on h.
    const V on = centre - shifted.signed_distance(centre) * h.normal;
    const AlignedBox<double, D> touching(on - half, on + half);
    EXPECT_NEAR(h.max_signed_distance(touching), 0.0, 1e-12);
  }
}

}  // namespace
}  // namespace mrnav
