// Tests of core/rng.hpp: reproducibility, named streams independent of draw order, and the
// moments and ranges of the distributions.
#include "mrnav/core/rng.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <set>
#include <vector>

namespace mrnav {
namespace {

std::vector<std::uint64_t> draw(Rng r, int n) {
  std::vector<std::uint64_t> v;
  for (int i = 0; i < n; ++i) v.push_back(r.next_u64());
  return v;
}

TEST(Rng, HashAndSplitMixReferenceValues) {
  EXPECT_EQ(fnv1a64(""), 0xcbf29ce484222325ULL);
  EXPECT_EQ(fnv1a64("a"), 0xaf63dc4c8601ec8cULL);
  EXPECT_EQ(fnv1a64("foobar"), 0x85944171f73967e8ULL);
  std::uint64_t state = 0;
  EXPECT_EQ(splitmix64(state), 0xe220a8397b1dcdafULL);
  static_assert(fnv1a64("a") == 0xaf63dc4c8601ec8cULL, "fnv1a64 is constexpr");
}

TEST(Rng, SameSeedSameStream) {
  EXPECT_EQ(draw(Rng(42), 1000), draw(Rng(42), 1000));
  EXPECT_NE(draw(Rng(42), 10), draw(Rng(43), 10));
  EXPECT_EQ(Rng(42).seed(), 42u);
  Rng a(7), b(7);
  for (int i = 0; i < 1000; ++i) {
    ASSERT_EQ(a.uniform01(), b.uniform01());
    ASSERT_EQ(a.normal(1, 2), b.normal(1, 2));
    ASSERT_EQ(a.uniform_int(-5, 5), b.uniform_int(-5, 5));
  }
}

TEST(Rng, NamedStreamsDifferAndIgnoreDrawOrder) {
  Rng root(2024);
  const Rng s1 = root.stream("obstacles");
  for (int i = 0; i < 100; ++i) root.next_u64();  // drawing from the parent changes nothing
  const Rng s2 = root.stream("obstacles");
  EXPECT_EQ(draw(s1, 100), draw(s2, 100));
  // Creating other streams first changes nothing either.
  Rng root2(2024);
  (void)root2.stream("channel");
  (void)root2.stream("robot", 3);
  EXPECT_EQ(draw(root2.stream("obstacles"), 100), draw(s1, 100));
  // Different names, indices, seeds and the parent itself all give different streams.
  std::set<std::vector<std::uint64_t>> distinct;
  distinct.insert(draw(Rng(2024), 8));
  distinct.insert(draw(Rng(2024).stream("obstacles"), 8));
  distinct.insert(draw(Rng(2024).stream("channel"), 8));
  distinct.insert(draw(Rng(2025).stream("obstacles"), 8));
  distinct.insert(draw(Rng(2024).stream("robot"), 8));
  for (std::uint64_t i = 0; i < 16; ++i) distinct.insert(draw(Rng(2024).stream("robot", i), 8));
  distinct.insert(draw(Rng(2024).stream("obstacles").stream("obstacles"), 8));
  EXPECT_EQ(distinct.size(), 5u + 16u + 1u);
  EXPECT_EQ(draw(Rng(2024).stream("robot", 5), 8), draw(Rng(2024).stream("robot", 5), 8));
}

TEST(Rng, UniformMeanVarianceAndRange) {
  Rng r(1);
  const int n = 200000;
  double sum = 0, sum2 = 0;
  for (int i = 0; i < n; ++i) {
    const double u = r.uniform01();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    sum += u;
    sum2 += u * u;
  }
  const double mean = sum / n, var = sum2 / n - mean * mean;
  // 5 standard errors: sd(mean) = sqrt(1/12/n), sd(var) = sqrt(1/180/n) for U(0,1).
  EXPECT_NEAR(mean, 0.5, 5 * std::sqrt(1.0 / 12 / n));
  EXPECT_NEAR(var, 1.0 / 12, 5 * std::sqrt(1.0 / 180 / n));
  double s = 0;
  for (int i = 0; i < n; ++i) {
    const double u = r.uniform(-2.0, 6.0);
    ASSERT_GE(u, -2.0);
    ASSERT_LT(u, 6.0);
    s += u;
  }
  EXPECT_NEAR(s / n, 2.0, 5 * 8 * std::sqrt(1.0 / 12 / n));
}

TEST(Rng, NormalMeanVarianceAndShape) {
  Rng r(2);
  const int n = 200000;
  const double mu = 1.5, sigma = 0.7;
  double sum = 0, sum2 = 0;
  int within_one = 0;
  for (int i = 0; i < n; ++i) {
    const double x = r.normal(mu, sigma);
    ASSERT_TRUE(std::isfinite(x));
    sum += x;
    sum2 += (x - mu) * (x - mu);
    within_one += std::abs(x - mu) < sigma;
  }
  EXPECT_NEAR(sum / n, mu, 5 * sigma / std::sqrt(n));
  EXPECT_NEAR(sum2 / n, sigma * sigma, 5 * sigma * sigma * std::sqrt(2.0 / n));
  const double p = 0.6826894921370859;
  EXPECT_NEAR(static_cast<double>(within_one) / n, p, 5 * std::sqrt(p * (1 - p) / n));
}

TEST(Rng, UniformIntBoundsAndUniformity) {
  Rng r(3);
  // Every value of a small range appears, nothing outside; counts are uniform (chi-square).
  const int n = 100000;
  std::vector<int> counts(10, 0);
  for (int i = 0; i < n; ++i) {
    const auto v = r.uniform_int(-3, 6);
    ASSERT_GE(v, -3);
    ASSERT_LE(v, 6);
    ++counts[static_cast<std::size_t>(v + 3)];
  }
  double chi2 = 0;
  for (int c : counts) chi2 += (c - n / 10.0) * (c - n / 10.0) / (n / 10.0);
  EXPECT_LT(chi2, 33.7);  // 99.99th percentile of chi-square with 9 degrees of freedom
  for (int i = 0; i < 100; ++i) EXPECT_EQ(r.uniform_int(5, 5), 5);
  for (int i = 0; i < 1000; ++i) {
    const auto v = r.uniform_int(-1000000000000LL, -999999999990LL);
    ASSERT_GE(v, -1000000000000LL);
    ASSERT_LE(v, -999999999990LL);
  }
  // The full 64-bit range and a range wider than 2^63 are handled (no overflow, no hang).
  bool negative = false, positive = false;
  constexpr std::int64_t big = (1LL << 62) + (1LL << 61);  // span 1.5 * 2^63
  for (int i = 0; i < 1000; ++i) {
    const auto v = r.uniform_int(std::numeric_limits<std::int64_t>::min(), std::numeric_limits<std::int64_t>::max());
    negative = negative || v < 0;
    positive = positive || v > 0;
    const auto w = r.uniform_int(-big, big);
    ASSERT_GE(w, -big);
    ASSERT_LE(w, big);
  }
  EXPECT_TRUE(negative && positive);
}

TEST(Rng, BernoulliAndExponential) {
  Rng r(4);
  const int n = 100000;
  int hits = 0;
  double sum = 0;
  for (int i = 0; i < n; ++i) {
    hits += r.bernoulli(0.3);
    const double e = r.exponential(2.0);
    ASSERT_GE(e, 0.0);
    ASSERT_TRUE(std::isfinite(e));
    sum += e;
  }
  EXPECT_NEAR(static_cast<double>(hits) / n, 0.3, 5 * std::sqrt(0.3 * 0.7 / n));
  EXPECT_NEAR(sum / n, 2.0, 5 * 2.0 / std::sqrt(n));
  EXPECT_FALSE(Rng(5).bernoulli(0.0));
  EXPECT_TRUE(Rng(5).bernoulli(1.0));
}

}  // namespace
}  // namespace mrnav
