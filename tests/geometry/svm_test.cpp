// Tests of geometry/svm.hpp, the SVM oracle itself: the active-set solver against exhaustive
// enumeration on random point sets, feasibility and optimality certificates that need neither,
// invariances, and non-separable or invalid input.
#include "mrnav/geometry/svm.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <type_traits>

#include "mrnav/core/rng.hpp"
#include "support/eigen_matchers.hpp"

namespace mrnav {
namespace {

template <unsigned DIM>
VectorDIM<double, DIM> random_unit(Rng& rng) {
  VectorDIM<double, DIM> v;
  do {
    for (unsigned k = 0; k < DIM; ++k) v[k] = rng.normal(0, 1);
  } while (v.norm() < 1e-3);
  return v.normalized();
}

/// Two random point clouds, pushed apart along a random direction until strictly separable
/// (at least `gap` apart along it).
template <unsigned DIM>
std::pair<PointSet<double, DIM>, PointSet<double, DIM>> random_separable_sets(Rng& rng, int na, int nb, double gap) {
  PointSet<double, DIM> a(static_cast<int>(DIM), na), b(static_cast<int>(DIM), nb);
  for (int i = 0; i < na; ++i)
    for (unsigned k = 0; k < DIM; ++k) a(static_cast<int>(k), i) = rng.uniform(-2, 2);
  for (int i = 0; i < nb; ++i)
    for (unsigned k = 0; k < DIM; ++k) b(static_cast<int>(k), i) = rng.uniform(-2, 2);
  const VectorDIM<double, DIM> u = random_unit<DIM>(rng);
  const double shift = gap + (u.transpose() * a).maxCoeff() - (u.transpose() * b).minCoeff();
  b.colwise() += shift * u;
  return {a, b};
}

/// Largest wᵀa + b over A and smallest over B for a plane.
template <unsigned DIM>
std::pair<double, double> extremes(const Hyperplane<double, DIM>& h, const PointSet<double, DIM>& a,
                                   const PointSet<double, DIM>& b) {
  return {((h.normal.transpose() * a).array() + h.offset).maxCoeff(),
          ((h.normal.transpose() * b).array() + h.offset).minCoeff()};
}

template <typename D>
class SvmTest : public ::testing::Test {};
using Dims = ::testing::Types<std::integral_constant<unsigned, 3>, std::integral_constant<unsigned, 2>>;
TYPED_TEST_SUITE(SvmTest, Dims);

TEST(Svm, TwoPointsGiveTheirBisector) {
  PointSet<double, 3> a(3, 1), b(3, 1);
  a << 1, 2, 3;
  b << 3, 2, 3;
  for (const auto& r : {hard_margin_svm<double, 3>(a, b), hard_margin_svm_by_enumeration<double, 3>(a, b)}) {
    ASSERT_TRUE(r.has_value());
    EXPECT_NEAR(r->margin, 1.0, 1e-12);
    EXPECT_VEC_NEAR(r->plane.normal, (VectorDIM<double, 3>(1, 0, 0)), 1e-12);
    EXPECT_NEAR(r->plane.offset, -2.0, 1e-12);
    EXPECT_VEC_NEAR(r->w, (VectorDIM<double, 3>(1, 0, 0)), 1e-12);
    EXPECT_NEAR(r->bias, -2.0, 1e-12);
  }
}

TEST(Svm, HandWorkedTriangle) {
  // A = {(0,0), (0,2)}, B = {(2,1)}: the optimum is x = 1 (support: all three points).
  PointSet<double, 2> a(2, 2), b(2, 1);
  a << 0, 0, 0, 2;
  b << 2, 1;
  for (const auto& r : {hard_margin_svm<double, 2>(a, b), hard_margin_svm_by_enumeration<double, 2>(a, b)}) {
    ASSERT_TRUE(r.has_value());
    EXPECT_NEAR(r->margin, 1.0, 1e-12);
    EXPECT_VEC_NEAR(r->plane.normal, (VectorDIM<double, 2>(1, 0)), 1e-12);
    EXPECT_NEAR(r->plane.offset, -1.0, 1e-12);
  }
}

TYPED_TEST(SvmTest, ActiveSetMatchesEnumerationOnRandomPointSets) {
  constexpr unsigned D = TypeParam::value;
  Rng rng = Rng(51).stream("svm_random", D);
  const int trials = D == 3 ? 1500 : 3000;
  for (int trial = 0; trial < trials; ++trial) {
    const int na = static_cast<int>(rng.uniform_int(1, 7)), nb = static_cast<int>(rng.uniform_int(1, 7));
    const double gap = std::exp(rng.uniform(std::log(1e-3), std::log(3.0)));
    const auto [a, b] = random_separable_sets<D>(rng, na, nb, gap);
    const auto fast = hard_margin_svm<double, D>(a, b);
    const auto slow = hard_margin_svm_by_enumeration<double, D>(a, b);
    ASSERT_TRUE(fast.has_value()) << "trial " << trial;
    ASSERT_TRUE(slow.has_value()) << "trial " << trial;
    ASSERT_NEAR(fast->margin, slow->margin, 1e-7 * (1 + slow->margin)) << "trial " << trial;
    ASSERT_VEC_NEAR(fast->plane.normal, slow->plane.normal, 1e-7) << "trial " << trial;
    ASSERT_NEAR(fast->plane.offset, slow->plane.offset, 1e-7 * (1 + std::abs(slow->plane.offset)))
        << "trial " << trial;
    EXPECT_GE(fast->margin, gap / 2 - 1e-12);  // the construction guarantees this much
  }
}

TYPED_TEST(SvmTest, FeasibleAndNoDirectionDoesBetter) {
  // Certificates that rely on neither solver: the result separates with its margin, both sides
  // hold support points, and no other direction u gives a larger margin
  // (min_B uᵀp - max_A uᵀa) / 2.
  constexpr unsigned D = TypeParam::value;
  Rng rng = Rng(52).stream("svm_certificate", D);
  for (int trial = 0; trial < 1000; ++trial) {
    const int na = static_cast<int>(rng.uniform_int(1, 12)), nb = static_cast<int>(rng.uniform_int(1, 12));
    const auto [a, b] = random_separable_sets<D>(rng, na, nb, rng.uniform(0.01, 2));
    const auto r = hard_margin_svm<double, D>(a, b);
    ASSERT_TRUE(r.has_value());
    EXPECT_NEAR(r->plane.normal.norm(), 1.0, 1e-12);
    EXPECT_NEAR(r->margin, 1.0 / r->w.norm(), 1e-12);
    const auto [top_a, bottom_b] = extremes<D>(r->plane, a, b);
    EXPECT_NEAR(top_a, -r->margin, 1e-9);
    EXPECT_NEAR(bottom_b, r->margin, 1e-9);
    // Canonical form: wᵀx + b = -1 / +1 on the support points.
    EXPECT_NEAR(((r->w.transpose() * a).array() + r->bias).maxCoeff(), -1.0, 1e-9);
    EXPECT_NEAR(((r->w.transpose() * b).array() + r->bias).minCoeff(), 1.0, 1e-9);
    for (int s = 0; s < 200; ++s) {
      const auto u = random_unit<D>(rng);
      const double m = ((u.transpose() * b).minCoeff() - (u.transpose() * a).maxCoeff()) / 2;
      ASSERT_LE(m, r->margin + 1e-12);
    }
  }
}

TYPED_TEST(SvmTest, TranslationAndScaleEquivariance) {
  constexpr unsigned D = TypeParam::value;
  Rng rng = Rng(53).stream("svm_invariance", D);
  for (int trial = 0; trial < 500; ++trial) {
    const auto [a, b] = random_separable_sets<D>(rng, 5, 4, rng.uniform(0.01, 2));
    const auto r = hard_margin_svm<double, D>(a, b);
    ASSERT_TRUE(r.has_value());
    VectorDIM<double, D> c;
    for (unsigned k = 0; k < D; ++k) c[k] = rng.uniform(-100, 100);
    const PointSet<double, D> at = a.colwise() + c, bt = b.colwise() + c;
    const auto t = hard_margin_svm<double, D>(at, bt);
    ASSERT_TRUE(t.has_value());
    EXPECT_NEAR(t->margin, r->margin, 1e-9);
    EXPECT_VEC_NEAR(t->plane.normal, r->plane.normal, 1e-9);
    EXPECT_NEAR(t->plane.offset, r->plane.offset - r->plane.normal.dot(c), 1e-8);
    const double scale = rng.uniform(0.1, 10);
    const auto s = hard_margin_svm<double, D>(a * scale, b * scale);
    ASSERT_TRUE(s.has_value());
    EXPECT_NEAR(s->margin, r->margin * scale, 1e-9 * scale);
    EXPECT_VEC_NEAR(s->plane.normal, r->plane.normal, 1e-9);
    // Swapping the sets flips the plane.
    const auto f = hard_margin_svm<double, D>(b, a);
    ASSERT_TRUE(f.has_value());
    EXPECT_NEAR(f->margin, r->margin, 1e-9);
    EXPECT_VEC_NEAR(f->plane.normal, (-r->plane.normal).eval(), 1e-9);
    EXPECT_NEAR(f->plane.offset, -r->plane.offset, 1e-9);
  }
}

TYPED_TEST(SvmTest, DuplicatedAndDegeneratePoints) {
  constexpr unsigned D = TypeParam::value;
  Rng rng = Rng(54).stream("svm_degenerate", D);
  const int trials = D == 3 ? 150 : 500;  // the 16-point enumeration is slow in 3-D
  for (int trial = 0; trial < trials; ++trial) {
    auto [a, b] = random_separable_sets<D>(rng, 4, 4, rng.uniform(0.01, 2));
    // Duplicate columns and collapse some points onto each other.
    PointSet<double, D> a2(static_cast<int>(D), 8), b2(static_cast<int>(D), 8);
    a2 << a, a;
    b2 << b, b.col(0), b.col(0), b.col(0), b.col(1);
    const auto r = hard_margin_svm<double, D>(a, b);
    const auto r2 = hard_margin_svm<double, D>(a2, b2);
    const auto e2 = hard_margin_svm_by_enumeration<double, D>(a2, b2);
    ASSERT_TRUE(r && r2 && e2);
    EXPECT_NEAR(r2->margin, r->margin, 1e-9);
    EXPECT_NEAR(e2->margin, r->margin, 1e-9);
    EXPECT_VEC_NEAR(r2->plane.normal, r->plane.normal, 1e-9);
  }
  // Flat boxes: many coplanar, even coincident corners.
  using V = VectorDIM<double, D>;
  const AlignedBox<double, D> flat(V::Zero(), V::Unit(D - 1));
  const AlignedBox<double, D> point(V::Constant(2.0), V::Constant(2.0));
  const auto r = hard_margin_svm(flat, point);
  ASSERT_TRUE(r.has_value());
  const auto e = hard_margin_svm_by_enumeration<double, D>(box_corners(flat), box_corners(point));
  ASSERT_TRUE(e.has_value());
  EXPECT_NEAR(r->margin, e->margin, 1e-9);
  // Closest pair: (0, .., 0, 1) to (2, .., 2).
  V diff = V::Constant(2.0);
  diff[D - 1] = 1.0;
  EXPECT_NEAR(r->margin, diff.norm() / 2, 1e-9);
}

TYPED_TEST(SvmTest, NonSeparableAndInvalidInputGiveNone) {
  constexpr unsigned D = TypeParam::value;
  Rng rng = Rng(55).stream("svm_infeasible", D);
  for (int trial = 0; trial < 300; ++trial) {
    // B holds a convex combination of A's points (or a point of A itself): not separable.
    // Integer points and dyadic weights keep the combination exact.
    const int na = static_cast<int>(rng.uniform_int(1, 6));
    PointSet<double, D> a(static_cast<int>(D), na);
    for (int i = 0; i < na; ++i)
      for (unsigned k = 0; k < D; ++k) a(static_cast<int>(k), i) = static_cast<double>(rng.uniform_int(-4, 4));
    Eigen::VectorXd lambda = Eigen::VectorXd::Zero(na);
    const double weights[3][3] = {{1, 0, 0}, {0.5, 0.5, 0}, {0.5, 0.25, 0.25}};
    const auto& w = weights[trial % 3];
    for (int j = 0; j < 3; ++j) lambda[rng.uniform_int(0, na - 1)] += w[j];
    PointSet<double, D> b(static_cast<int>(D), 3);
    b.col(0) = a * lambda;
    for (int j = 1; j < 3; ++j)
      for (unsigned k = 0; k < D; ++k) b(static_cast<int>(k), j) = rng.uniform(-2, 2);
    EXPECT_FALSE((hard_margin_svm<double, D>(a, b).has_value())) << "trial " << trial;
    EXPECT_FALSE((hard_margin_svm_by_enumeration<double, D>(a, b).has_value())) << "trial " << trial;
  }
  // Overlapping and touching boxes.
  using V = VectorDIM<double, D>;
  const AlignedBox<double, D> unit(V::Zero(), V::Ones());
  EXPECT_FALSE(hard_margin_svm(unit, unit.translated(V::Constant(0.5))).has_value());
  EXPECT_FALSE(hard_margin_svm(unit, unit.translated(V::Unit(0))).has_value());
  // Empty sets and non-finite coordinates.
  const PointSet<double, D> empty(static_cast<int>(D), 0);
  const PointSet<double, D> one = PointSet<double, D>::Zero(static_cast<int>(D), 1);
  EXPECT_FALSE((hard_margin_svm<double, D>(empty, one).has_value()));
  EXPECT_FALSE((hard_margin_svm_by_enumeration<double, D>(one, empty).has_value()));
  PointSet<double, D> bad = PointSet<double, D>::Ones(static_cast<int>(D), 1);
  bad(0, 0) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE((hard_margin_svm<double, D>(one, bad).has_value()));
  bad(0, 0) = std::numeric_limits<double>::infinity();
  EXPECT_FALSE((hard_margin_svm_by_enumeration<double, D>(bad, one).has_value()));
}

TYPED_TEST(SvmTest, BoxCorners) {
  constexpr unsigned D = TypeParam::value;
  using V = VectorDIM<double, D>;
  const AlignedBox<double, D> box(V::LinSpaced(1.0, static_cast<double>(D)), V::LinSpaced(10.0, 10.0 + D));
  const auto c = box_corners(box);
  ASSERT_EQ(c.cols(), 1 << D);
  for (int i = 0; i < c.cols(); ++i) {
    EXPECT_TRUE(box.contains(V(c.col(i))));
    for (int j = 0; j < i; ++j) EXPECT_FALSE(c.col(i) == c.col(j));
    for (unsigned k = 0; k < D; ++k) EXPECT_TRUE(c(static_cast<int>(k), i) == box.min[k] || c(static_cast<int>(k), i) == box.max[k]);
  }
}

}  // namespace
}  // namespace mrnav
