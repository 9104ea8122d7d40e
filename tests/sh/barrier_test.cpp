// Tests of the SBC barrier on boxes (sh/barrier.hpp): the analytic ḣ against central finite
// differences of h along double-integrator motion, κ >= 0, and the row implying ḣ >= −γh³.
#include <gtest/gtest.h>

#include <cmath>

#include "mrnav/core/rng.hpp"
#include "mrnav/sh/barrier.hpp"
#include "support/random.hpp"

namespace {

using mrnav::AlignedBox;
using mrnav::Rng;
using Vec = Eigen::Vector3d;
using Box = AlignedBox<double, 3>;
using State = mrnav::sh::BarrierState<double, 3>;


struct Pair {
  Vec p_i, v_i, u_i;  // ego
  Vec c, v_j, u_j;    // other centre
  Vec e;              // folded half extents
  double alpha, ds;
  Vec p_at(double t) const { return p_i + v_i * t + 0.5 * u_i * t * t; }
  Vec c_at(double t) const { return c + v_j * t + 0.5 * u_j * t * t; }
  Vec dv_at(double t) const { return (v_i + u_i * t) - (v_j + u_j * t); }
  Box box_at(double t) const { return Box(c_at(t) - e, c_at(t) + e); }
  State state_at(double t) const {
    return mrnav::sh::evaluate_barrier<double, 3>(p_at(t), box_at(t), dv_at(t), alpha, ds);
  }
  // Which side of each slab the ego centre is on: -1, 0 (inside the slab), +1.
  Eigen::Vector3i region_at(double t) const {
    const Vec d = p_at(t) - c_at(t);
    Eigen::Vector3i r;
    for (int k = 0; k < 3; ++k) r[k] = d[k] > e[k] ? 1 : (d[k] < -e[k] ? -1 : 0);
    return r;
  }
  double slab_margin(double t) const {
    const Vec d = p_at(t) - c_at(t);
    return ((d.cwiseAbs() - e).cwiseAbs()).minCoeff();
  }
};

Pair random_pair(Rng& rng) {
  Pair q;
  q.e = mrnav::test::random_vector<3>(rng, 0.1, 1.0);
  q.c = mrnav::test::random_vector<3>(rng, -1.0, 1.0);
  q.p_i = q.c + mrnav::test::random_vector<3>(rng, -4.0, 4.0);
  q.v_i = mrnav::test::random_vector<3>(rng, -3.0, 3.0);
  q.v_j = mrnav::test::random_vector<3>(rng, -3.0, 3.0);
  q.u_i = mrnav::test::random_vector<3>(rng, -3.0, 3.0);
  q.u_j = mrnav::test::random_vector<3>(rng, -3.0, 3.0);
  q.alpha = rng.uniform(1.0, 6.0);
  q.ds = rng.uniform(0.0, 0.3);
  return q;
}

TEST(Barrier, RateMatchesFiniteDifferences) {
  Rng rng = Rng(11).stream("sh_barrier_fd");
  const double eps = 1e-5;
  int checked = 0;
  for (int c = 0; c < 30000 && checked < 12000; ++c) {
    const Pair q = random_pair(rng);
    const State s = q.state_at(0.0);
    // Away from the undefined set and from region boundaries (κ jumps there).
    if (!s.defined || s.distance - q.ds < 0.05 || q.slab_margin(0.0) < 1e-3) continue;
    if (q.region_at(-eps) != q.region_at(0.0) || q.region_at(eps) != q.region_at(0.0)) continue;
    const State sp = q.state_at(eps), sm = q.state_at(-eps);
    ASSERT_TRUE(sp.defined && sm.defined);
    const double fd = (sp.h - sm.h) / (2 * eps);
    const double analytic =
        mrnav::sh::barrier_rate<double, 3>(s, q.p_i, q.box_at(0.0), q.v_i - q.v_j, q.u_i - q.u_j, q.alpha);
    EXPECT_NEAR(fd, analytic, 1e-5 * std::max(1.0, std::abs(analytic))) << "case " << c;
    ++checked;
  }
  EXPECT_GE(checked, 10000);
}

TEST(Barrier, CurvatureIsNonNegativeAndZeroOnFaces) {
  Rng rng = Rng(12).stream("sh_barrier_kappa");
  int faces = 0;
  for (int c = 0; c < 20000; ++c) {
    const Pair q = random_pair(rng);
    const State s = q.state_at(0.0);
    if (!(s.distance > 0)) continue;
    const double kappa = mrnav::sh::barrier_curvature<double, 3>(s, q.p_i, q.box_at(0.0), q.v_i - q.v_j);
    EXPECT_GE(kappa, -1e-12) << "case " << c;
    if ((q.region_at(0.0).array() != 0).count() == 1) {
      EXPECT_NEAR(kappa, 0.0, 1e-12);
      ++faces;
    }
  }
  EXPECT_GT(faces, 100);
}

TEST(Barrier, RowImpliesBarrierCondition) {
  // Any relative acceleration meeting −nᵀΔu <= b gives ḣ >= −γh³ (κ >= 0 is dropped).
  Rng rng = Rng(13).stream("sh_barrier_row");
  int checked = 0;
  for (int c = 0; c < 20000; ++c) {
    const Pair q = random_pair(rng);
    const State s = q.state_at(0.0);
    if (!s.defined) continue;
    const double gamma = rng.uniform(0.1, 5.0);
    const double b = mrnav::sh::barrier_row_rhs<double, 3>(s, q.alpha, gamma);
    Vec du = q.u_i - q.u_j;
    const double lhs = -s.normal.dot(du);
    if (lhs > b) du += (lhs - b) * s.normal;  // move onto the row's boundary
    const double hdot = mrnav::sh::barrier_rate<double, 3>(s, q.p_i, q.box_at(0.0), q.v_i - q.v_j, du, q.alpha);
    const double bound = -gamma * s.h * s.h * s.h;
    EXPECT_GE(hdot, bound - 1e-9 * std::max(1.0, std::abs(bound))) << "case " << c;
    ++checked;
  }
  EXPECT_GT(checked, 10000);
}

TEST(Barrier, CentredDistanceMatchesPointBoxDistance) {
  Rng rng = Rng(14).stream("sh_barrier_centred");
  for (int c = 0; c < 10000; ++c) {
    const Vec e = mrnav::test::random_vector<3>(rng, 0.05, 1.0), centre = mrnav::test::random_vector<3>(rng, -2, 2), p = mrnav::test::random_vector<3>(rng, -3, 3);
    Vec grad;
    const double d = mrnav::sh::centred_box_distance<double, 3>(p - centre, e, grad);
    const auto ref = mrnav::point_box_distance<double, 3>(p, Box(centre - e, centre + e));
    EXPECT_NEAR(d, ref.distance, 1e-12);
    EXPECT_LE((grad - ref.gradient).lpNorm<Eigen::Infinity>(), 1e-9);
  }
}

TEST(Barrier, UndefinedInsideTheMargin) {
  const Box b(Vec(-1, -1, -1), Vec(1, 1, 1));
  const State s = mrnav::sh::evaluate_barrier<double, 3>(Vec(1.1, 0, 0), b, Vec(-1, 0, 0), 3.0, 0.2);
  EXPECT_FALSE(s.defined);
  EXPECT_NEAR(s.distance, 0.1, 1e-15);
  const State t = mrnav::sh::evaluate_barrier<double, 3>(Vec(1.5, 0, 0), b, Vec(-1, 0, 0), 3.0, 0.2);
  EXPECT_TRUE(t.defined);
  EXPECT_NEAR(t.h, std::sqrt(2 * 3.0 * 0.3) - 1.0, 1e-14);
}

}  // namespace
