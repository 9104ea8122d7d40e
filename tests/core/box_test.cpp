// Tests of core/box.hpp: point/box and box/box signed distance against brute force (sampled
// surfaces) and closed forms, gradients against finite differences, Minkowski sums and the
// containment / intersection predicates.
#include "mrnav/core/box.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <type_traits>

#include "mrnav/core/rng.hpp"
#include "support/eigen_matchers.hpp"
#include "support/random.hpp"

namespace mrnav {
namespace {

using test::random_vector;

template <unsigned DIM>
AlignedBox<double, DIM> random_box(Rng& rng) {
  return AlignedBox<double, DIM>::from_center_size(random_vector<DIM>(rng, -3, 3), random_vector<DIM>(rng, 0.2, 3));
}

/// Points on the surface of a box: a regular grid of `g` points per edge on every face.
/// (Into a reused buffer: repeated large allocations are slow on this kind of VM.)
template <unsigned DIM>
const std::vector<VectorDIM<double, DIM>>& surface_samples(const AlignedBox<double, DIM>& b, int g,
                                                           std::vector<VectorDIM<double, DIM>>& out) {
  out.clear();
  for (unsigned face_axis = 0; face_axis < DIM; ++face_axis) {
    for (int side = 0; side < 2; ++side) {
      int count = 1;
      for (unsigned k = 0; k + 1 < DIM; ++k) count *= g;
      for (int idx = 0; idx < count; ++idx) {
        VectorDIM<double, DIM> p;
        int rest = idx;
        for (unsigned k = 0; k < DIM; ++k) {
          if (k == face_axis) {
            p[k] = side ? b.max[k] : b.min[k];
          } else {
            const double f = static_cast<double>(rest % g) / (g - 1);
            rest /= g;
            p[k] = b.min[k] + f * (b.max[k] - b.min[k]);
          }
        }
        out.push_back(p);
      }
    }
  }
  return out;
}

template <typename D>
class BoxTest : public ::testing::Test {};
using Dims = ::testing::Types<std::integral_constant<unsigned, 3>, std::integral_constant<unsigned, 2>>;
TYPED_TEST_SUITE(BoxTest, Dims);

TYPED_TEST(BoxTest, BasicAccessors) {
  constexpr unsigned D = TypeParam::value;
  using V = VectorDIM<double, D>;
  using Box = AlignedBox<double, D>;
  const Box b = Box::from_center_size(V::Constant(1.0), V::Constant(4.0));
  EXPECT_VEC_EQ(b.min, V::Constant(-1.0));
  EXPECT_VEC_EQ(b.max, V::Constant(3.0));
  EXPECT_VEC_EQ(b.center(), V::Constant(1.0));
  EXPECT_VEC_EQ(b.size(), V::Constant(4.0));
  EXPECT_VEC_EQ(b.half_extents(), V::Constant(2.0));
  EXPECT_DOUBLE_EQ(b.volume(), std::pow(4.0, D));
  EXPECT_FALSE(b.is_empty());
  EXPECT_VEC_EQ(b.inflated(0.5).min, V::Constant(-1.5));
  EXPECT_VEC_EQ(b.inflated(-0.5).max, V::Constant(2.5));
  EXPECT_VEC_EQ(b.inflated(V::Constant(1.0)).max, V::Constant(4.0));
  EXPECT_VEC_EQ(b.translated(V::Constant(2.0)).min, V::Constant(1.0));
  EXPECT_TRUE(b == Box(V::Constant(-1.0), V::Constant(3.0)));
  EXPECT_TRUE(b != b.translated(V::Constant(1e-9)));

  Box e = Box::empty();
  EXPECT_TRUE(e.is_empty());
  EXPECT_DOUBLE_EQ(e.volume(), 0.0);
  e.extend(V::Constant(2.0));
  EXPECT_FALSE(e.is_empty());
  EXPECT_TRUE(e == Box(V::Constant(2.0), V::Constant(2.0)));
  e.extend(V::Constant(-1.0)).extend(b);
  EXPECT_TRUE(e == Box(V::Constant(-1.0), V::Constant(3.0)));
  EXPECT_TRUE(Box::empty().extend(b) == b);
}

TYPED_TEST(BoxTest, PointDistanceMatchesBruteForce) {
  constexpr unsigned D = TypeParam::value;
  using V = VectorDIM<double, D>;
  Rng rng = Rng(21).stream("point_box", D);
  const int g = D == 3 ? 25 : 401;
  std::vector<V> buffer;
  for (int trial = 0; trial < 300; ++trial) {
    const auto b = random_box<D>(rng);
    // Inside, near the surface and outside.
    const V p = b.center() + (random_vector<D>(rng, -1.5, 1.5).array() * b.size().array()).matrix();
    const auto r = point_box_distance(p, b);
    // Closed form: the clamped point is the closest point of the box.
    const V clamped = p.cwiseMax(b.min).cwiseMin(b.max);
    const bool inside = b.contains(p);
    double depth = std::numeric_limits<double>::infinity();
    for (unsigned k = 0; k < D; ++k) depth = std::min({depth, p[k] - b.min[k], b.max[k] - p[k]});
    EXPECT_NEAR(r.distance, inside ? -depth : (p - clamped).norm(), 1e-12);
    // Brute force: |distance| is the distance to the surface.
    double best = std::numeric_limits<double>::infinity();
    for (const V& s : surface_samples<D>(b, g, buffer)) best = std::min(best, (p - s).norm());
    const double spacing = b.size().maxCoeff() / (g - 1);
    EXPECT_GE(best, std::abs(r.distance) - 1e-12);
    EXPECT_LE(best, std::abs(r.distance) + spacing * std::sqrt(double(D - 1)) / 2 + 1e-12);
    EXPECT_NEAR(r.gradient.norm(), 1.0, 1e-12);
  }
}

TYPED_TEST(BoxTest, PointDistanceGradientMatchesFiniteDifferences) {
  constexpr unsigned D = TypeParam::value;
  using V = VectorDIM<double, D>;
  Rng rng = Rng(22).stream("point_box_grad", D);
  const double h = 1e-6;
  int checked_inside = 0, checked_outside = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    const auto b = random_box<D>(rng);
    const double spread = trial % 2 ? 0.5 : 1.5;  // half the points inside
    const V p = b.center() + (random_vector<D>(rng, -spread, spread).array() * b.size().array()).matrix();
    const auto r = point_box_distance(p, b);
    // Stay away from the non-smooth set: the surface, and inside the ridges where two faces tie.
    if (std::abs(r.distance) < 1e-3) continue;
    if (r.distance < 0) {
      std::vector<double> depths;
      for (unsigned k = 0; k < D; ++k) {
        depths.push_back(p[k] - b.min[k]);
        depths.push_back(b.max[k] - p[k]);
      }
      std::sort(depths.begin(), depths.end());
      if (depths[1] - depths[0] < 1e-3) continue;
      ++checked_inside;
    } else {
      ++checked_outside;
    }
    V fd;
    for (unsigned k = 0; k < D; ++k) {
      V e = V::Zero();
      e[k] = h;
      fd[k] = (point_box_distance<double, D>(p + e, b).distance - point_box_distance<double, D>(p - e, b).distance) /
              (2 * h);
    }
    EXPECT_VEC_NEAR(r.gradient, fd, 1e-6);
  }
  EXPECT_GT(checked_inside, 300);
  EXPECT_GT(checked_outside, 300);
}

TYPED_TEST(BoxTest, BoxDistanceMatchesClosedFormAndBruteForce) {
  constexpr unsigned D = TypeParam::value;
  using V = VectorDIM<double, D>;
  Rng rng = Rng(23).stream("box_box", D);
  const int g = D == 3 ? 12 : 201;
  std::vector<V> buffer;
  int separated = 0, overlapping = 0;
  for (int trial = 0; trial < 1000; ++trial) {
    const auto a = random_box<D>(rng);
    const auto b = random_box<D>(rng);
    const auto r = box_box_distance(a, b);
    // Closed form: per-axis gaps (outside) or the smallest per-axis penetration (inside).
    double gap2 = 0, penetration = std::numeric_limits<double>::infinity();
    for (unsigned k = 0; k < D; ++k) {
      const double gap = std::max({0.0, b.min[k] - a.max[k], a.min[k] - b.max[k]});
      gap2 += gap * gap;
      penetration = std::min(penetration, std::min(a.max[k] - b.min[k], b.max[k] - a.min[k]));
    }
    if (gap2 > 0) {
      ++separated;
      EXPECT_NEAR(r.distance, std::sqrt(gap2), 1e-12);
      EXPECT_FALSE(a.intersects(b));
      // Brute force: the closest sampled pair of surface points (a's surface to b's box).
      double best = std::numeric_limits<double>::infinity();
      for (const V& s : surface_samples<D>(a, g, buffer)) best = std::min(best, point_box_distance(s, b).distance);
      EXPECT_GE(best, r.distance - 1e-12);
      EXPECT_LE(best, r.distance + a.size().maxCoeff() / (g - 1) * std::sqrt(double(D - 1)) + 1e-12);
    } else {
      ++overlapping;
      EXPECT_NEAR(r.distance, -penetration, 1e-12);
      EXPECT_TRUE(a.intersects(b));
      // Translating a by the penetration depth along the gradient just separates the boxes.
      const auto moved = a.translated(r.gradient * (-r.distance + 1e-9));
      EXPECT_FALSE(moved.intersects(b));
      EXPECT_TRUE(a.translated(r.gradient * (-r.distance - 1e-6)).intersects(b));
    }
  }
  EXPECT_GT(separated, 50);
  EXPECT_GT(overlapping, 50);
}

TYPED_TEST(BoxTest, BoxDistanceGradientMatchesFiniteDifferences) {
  constexpr unsigned D = TypeParam::value;
  using V = VectorDIM<double, D>;
  Rng rng = Rng(24).stream("box_box_grad", D);
  const double h = 1e-6;
  int checked = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    const auto a = random_box<D>(rng);
    const auto b = random_box<D>(rng);
    const auto r = box_box_distance(a, b);
    if (std::abs(r.distance) < 1e-3) continue;
    if (r.distance < 0) {  // skip ties between the two smallest penetrations
      std::vector<double> pen;
      for (unsigned k = 0; k < D; ++k) {
        pen.push_back(a.max[k] - b.min[k]);
        pen.push_back(b.max[k] - a.min[k]);
      }
      std::sort(pen.begin(), pen.end());
      if (pen[1] - pen[0] < 1e-3) continue;
    }
    ++checked;
    V fd;
    for (unsigned k = 0; k < D; ++k) {
      V e = V::Zero();
      e[k] = h;
      fd[k] = (box_box_distance(a.translated(e), b).distance - box_box_distance(a.translated(-e), b).distance) / (2 * h);
    }
    EXPECT_VEC_NEAR(r.gradient, fd, 1e-6);
  }
  EXPECT_GT(checked, 1000);
}

TYPED_TEST(BoxTest, MinkowskiSum) {
  constexpr unsigned D = TypeParam::value;
  using V = VectorDIM<double, D>;
  Rng rng = Rng(25).stream("minkowski", D);
  for (int trial = 0; trial < 500; ++trial) {
    const auto a = random_box<D>(rng);
    const auto b = random_box<D>(rng);
    const auto s = minkowski_sum(a, b);
    EXPECT_VEC_NEAR(s.size(), (a.size() + b.size()).eval(), 1e-12);
    EXPECT_VEC_NEAR(s.center(), (a.center() + b.center()).eval(), 1e-12);
    const auto grown = s.inflated(1e-12);
    for (int k = 0; k < 10; ++k) {
      const V x = a.min + (random_vector<D>(rng, 0, 1).array() * a.size().array()).matrix();
      const V y = b.min + (random_vector<D>(rng, 0, 1).array() * b.size().array()).matrix();
      EXPECT_TRUE(grown.contains(V(x + y)));
    }
    // The sum's corners are sums of corners; a box centred at the origin inflates.
    EXPECT_VEC_EQ(s.min, (a.min + b.min).eval());
    EXPECT_VEC_EQ(s.max, (a.max + b.max).eval());
    const auto centred = AlignedBox<double, D>::from_center_size(V::Zero(), b.size());
    const auto m = minkowski_sum(a, centred);
    const auto i = a.inflated(b.half_extents());
    EXPECT_VEC_NEAR(m.min, i.min, 1e-12);
    EXPECT_VEC_NEAR(m.max, i.max, 1e-12);
    // Box distance is the point distance to the Minkowski difference.
    const auto diff = minkowski_sum(b, AlignedBox<double, D>(-a.max, -a.min));
    if (!a.intersects(b)) {
      const double via_difference = point_box_distance<double, D>(V::Zero(), diff).distance;
      EXPECT_NEAR(box_box_distance(a, b).distance, via_difference, 1e-12);
    }
  }
}

TYPED_TEST(BoxTest, ContainsIntersectsMatchPerAxisIntervals) {
  constexpr unsigned D = TypeParam::value;
  using V = VectorDIM<double, D>;
  using Box = AlignedBox<double, D>;
  Rng rng = Rng(26).stream("predicates", D);
  // Integer coordinates make touching and shared faces common.
  auto int_box = [&]() {
    V lo, hi;
    for (unsigned k = 0; k < D; ++k) {
      const double x = static_cast<double>(rng.uniform_int(-3, 3)), y = static_cast<double>(rng.uniform_int(-3, 3));
      lo[k] = std::min(x, y);
      hi[k] = std::max(x, y);
    }
    return Box(lo, hi);
  };
  int touching = 0;
  for (int trial = 0; trial < 5000; ++trial) {
    const Box a = int_box(), b = int_box();
    bool inter = true, interior = true, contains = true;
    for (unsigned k = 0; k < D; ++k) {
      inter = inter && a.min[k] <= b.max[k] && b.min[k] <= a.max[k];
      interior = interior && a.min[k] < b.max[k] && b.min[k] < a.max[k];
      contains = contains && a.min[k] <= b.min[k] && b.max[k] <= a.max[k];
    }
    EXPECT_EQ(a.intersects(b), inter);
    EXPECT_EQ(b.intersects(a), inter);
    EXPECT_EQ(a.overlaps_interior(b), interior);
    EXPECT_EQ(a.contains(b), contains);
    if (inter && !interior) ++touching;
    // contains(box) iff it contains every corner.
    bool all_corners = true;
    for (int c = 0; c < (1 << D); ++c) {
      V p;
      for (unsigned k = 0; k < D; ++k) p[k] = ((c >> k) & 1) ? b.max[k] : b.min[k];
      all_corners = all_corners && a.contains(p);
    }
    EXPECT_EQ(a.contains(b), all_corners);
    // Closed boxes intersect iff the signed distance is <= 0 (exact on integer coordinates).
    EXPECT_EQ(a.intersects(b), box_box_distance(a, b).distance <= 0.0);
    const V p = random_vector<D>(rng, -4, 4);
    EXPECT_EQ(a.contains(p), point_box_distance(p, a).distance <= 0.0);
  }
  EXPECT_GT(touching, 100);
}

TEST(Box, SegmentEntryIsWhereTheSegmentFirstTouches) {
  using V = VectorDIM<double, 3>;
  const AlignedBox<double, 3> b(V(1, -1, 0), V(2, 1, 3));
  const auto entry = [&](const V& from, const V& dir, double length) { return segment_entry(b, from, dir, length); };
  const V x(1, 0, 0);
  EXPECT_DOUBLE_EQ(entry(V(0, 0, 1), x, 5.0), 1.0);    // in front
  EXPECT_DOUBLE_EQ(entry(V(0, 0, 1), x, 0.5), 0.5);    // too short to reach
  EXPECT_DOUBLE_EQ(entry(V(0, 2, 1), x, 5.0), 5.0);    // beside (dir 0 on y)
  EXPECT_DOUBLE_EQ(entry(V(3, 0, 1), x, 5.0), 5.0);    // behind
  EXPECT_DOUBLE_EQ(entry(V(1.5, 0, 1), x, 5.0), 0.0);  // inside
  // Along the diagonal from (0, −2): the x slab is entered at s = √2, the y slab at √2 too.
  EXPECT_NEAR(entry(V(0, -2, 1), V(1, 1, 0).normalized(), 10.0), std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(entry(V(0, -3, 1), V(1, 1, 0).normalized(), 10.0), 2 * std::sqrt(2.0), 1e-12);  // the corner
  EXPECT_DOUBLE_EQ(entry(V(0, -3.5, 1), V(1, 1, 0).normalized(), 10.0), 10.0);  // passes below it
}

}  // namespace
}  // namespace mrnav
