// ScratchRelease (mrnav/core/scratch.hpp): buffers above the cap are freed and counted, the
// others kept and counted, nested vectors visited inner first, Eigen matrices freed too.
#include <cstddef>
#include <limits>
#include <vector>

#include <Eigen/Core>
#include <gtest/gtest.h>

#include "mrnav/core/scratch.hpp"

namespace mrnav {
namespace {

TEST(ScratchRelease, FreesOnlyBuffersAboveTheCap) {
  std::vector<double> big(1000, 1.0), small(10, 2.0), empty;
  ScratchRelease r(100 * sizeof(double));
  r.all(big, small, empty);
  EXPECT_EQ(big.capacity(), 0u);
  EXPECT_EQ(small.size(), 10u);  // kept with its contents
  EXPECT_EQ(small[9], 2.0);
  EXPECT_EQ(r.released, 1u);
  EXPECT_EQ(r.released_bytes, 1000 * sizeof(double));
  EXPECT_EQ(r.kept_bytes, small.capacity() * sizeof(double));
}

TEST(ScratchRelease, CapOfZeroFreesEveryNonEmptyBufferAndAnInfiniteCapNone) {
  std::vector<int> a(3), b;
  b.reserve(5);
  ScratchRelease none(std::numeric_limits<std::size_t>::max());
  none.all(a, b);
  EXPECT_EQ(none.released, 0u);
  EXPECT_EQ(none.kept_bytes, (a.capacity() + b.capacity()) * sizeof(int));
  ScratchRelease every(0);
  every.all(a, b);
  EXPECT_EQ(every.released, 2u);
  EXPECT_EQ(a.capacity() + b.capacity(), 0u);
  EXPECT_EQ(every.kept_bytes, 0u);
}

TEST(ScratchRelease, NestedVectorsAreVisitedInnerFirst) {
  std::vector<std::vector<float>> v(3);
  v[0].assign(200, 1.0f);  // above the cap
  v[1].assign(4, 1.0f);    // below
  ScratchRelease r(64 * sizeof(float));
  r(v);
  ASSERT_EQ(v.size(), 3u);  // the outer vector itself is small: kept
  EXPECT_EQ(v[0].capacity(), 0u);
  EXPECT_EQ(v[1].size(), 4u);
  EXPECT_EQ(r.released, 1u);
  EXPECT_EQ(r.kept_bytes, v[1].capacity() * sizeof(float) + v.capacity() * sizeof(std::vector<float>));
}

TEST(ScratchRelease, EigenMatricesAndVectorsAreFreed) {
  Eigen::MatrixXd m = Eigen::MatrixXd::Ones(50, 40);
  Eigen::VectorXd x = Eigen::VectorXd::Ones(3);
  ScratchRelease r(1000 * sizeof(double));
  r.all(m, x);
  EXPECT_EQ(m.size(), 0);
  EXPECT_EQ(x.size(), 3);
  EXPECT_EQ(r.released, 1u);
  EXPECT_EQ(r.released_bytes, 2000 * sizeof(double));
  EXPECT_EQ(r.kept_bytes, 3 * sizeof(double));
}

}  // namespace
}  // namespace mrnav
