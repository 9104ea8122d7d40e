// GoogleTest helpers to compare Eigen vectors and matrices: with an absolute tolerance, exactly,
// or bit for bit. On failure they print both values and the worst entry.
//
//   EXPECT_VEC_NEAR(a, b, tol)   |a_i - b_i| <= tol for every entry (NaN never passes)
//   EXPECT_MAT_NEAR(a, b, tol)   the same, for matrices
//   EXPECT_VEC_EQ(a, b)          a_i == b_i for every entry (so -0 == +0)
//   EXPECT_VEC_BITEQ(a, b)       identical bit patterns (tells -0 from +0, equal NaNs pass)
//   EXPECT_BITEQ(x, y)           identical bit patterns of two scalars
// and ASSERT_ variants of each. Sizes must match (a mismatch fails). Arguments are any Eigen
// expressions (e.g. `v.head<2>()`, `a - b`); wrap arguments containing top-level commas
// (template argument lists) in parentheses.
#pragma once

#include <cmath>
#include <cstdint>
#include <cstring>
#include <iomanip>
#include <limits>
#include <sstream>
#include <string>
#include <type_traits>

#include <Eigen/Core>
#include <gtest/gtest.h>

namespace mrnav::testing {

/// Bit pattern of a float or double, for exact comparisons that tell -0 from +0.
template <typename S>
auto bits_of(S x) {
  static_assert(std::is_floating_point_v<S>, "bits_of: floating point only");
  using U = std::conditional_t<sizeof(S) == 8, std::uint64_t, std::uint32_t>;
  U u;
  std::memcpy(&u, &x, sizeof(S));
  return u;
}

namespace detail {

template <typename Derived>
std::string format_matrix(const Eigen::DenseBase<Derived>& m) {
  std::ostringstream os;
  os << std::setprecision(17);
  if (m.cols() == 1) {
    os << "[";
    for (Eigen::Index i = 0; i < m.rows(); ++i) os << (i ? ", " : "") << m(i, 0);
    os << "]";
  } else {
    os << "\n" << m.derived().eval();
  }
  return os.str();
}

enum class Mode { Near, Equal, Bitwise };

template <typename DA, typename DB>
::testing::AssertionResult compare(const char* a_expr, const char* b_expr, const Eigen::DenseBase<DA>& a_in,
                                   const Eigen::DenseBase<DB>& b_in, double tol, Mode mode) {
  const auto a = a_in.derived().eval();
  const auto b = b_in.derived().eval();
  if (a.rows() != b.rows() || a.cols() != b.cols()) {
    return ::testing::AssertionFailure() << a_expr << " is " << a.rows() << "x" << a.cols() << " but " << b_expr
                                         << " is " << b.rows() << "x" << b.cols();
  }
  Eigen::Index worst_i = -1, worst_j = -1;
  double worst = -1.0;
  for (Eigen::Index j = 0; j < a.cols(); ++j) {
    for (Eigen::Index i = 0; i < a.rows(); ++i) {
      const double x = static_cast<double>(a(i, j)), y = static_cast<double>(b(i, j));
      bool ok = false;
      double diff = std::abs(x - y);
      switch (mode) {
        case Mode::Near: ok = diff <= tol; break;  // false for NaN
        case Mode::Equal: ok = x == y; break;
        case Mode::Bitwise:
          if constexpr (std::is_floating_point_v<typename DA::Scalar> &&
                        std::is_same_v<typename DA::Scalar, typename DB::Scalar>)
            ok = bits_of(a(i, j)) == bits_of(b(i, j));
          else
            ok = a(i, j) == b(i, j);
          break;
      }
      if (!ok) {
        if (std::isnan(diff)) diff = std::numeric_limits<double>::infinity();
        if (worst_i < 0 || diff > worst) {
          worst = diff;
          worst_i = i;
          worst_j = j;
        }
      }
    }
  }
  if (worst_i < 0) return ::testing::AssertionSuccess();
  auto f = ::testing::AssertionFailure();
  f << std::setprecision(17) << a_expr << " and " << b_expr;
  switch (mode) {
    case Mode::Near: f << " differ by more than " << tol; break;
    case Mode::Equal: f << " are not equal"; break;
    case Mode::Bitwise: f << " are not bitwise equal"; break;
  }
  f << ": worst entry (" << worst_i << ", " << worst_j << ") " << a(worst_i, worst_j) << " vs " << b(worst_i, worst_j)
    << " (|diff| " << worst << ")\n  " << a_expr << " = " << format_matrix(a) << "\n  " << b_expr << " = "
    << format_matrix(b);
  return f;
}

}  // namespace detail

template <typename DA, typename DB>
::testing::AssertionResult eigen_near(const char* a_expr, const char* b_expr, const char* /*tol_expr*/,
                                      const Eigen::DenseBase<DA>& a, const Eigen::DenseBase<DB>& b, double tol) {
  return detail::compare(a_expr, b_expr, a, b, tol, detail::Mode::Near);
}

template <typename DA, typename DB>
::testing::AssertionResult eigen_equal(const char* a_expr, const char* b_expr, const Eigen::DenseBase<DA>& a,
                                       const Eigen::DenseBase<DB>& b) {
  return detail::compare(a_expr, b_expr, a, b, 0.0, detail::Mode::Equal);
}

template <typename DA, typename DB>
::testing::AssertionResult eigen_bit_equal(const char* a_expr, const char* b_expr, const Eigen::DenseBase<DA>& a,
                                           const Eigen::DenseBase<DB>& b) {
  return detail::compare(a_expr, b_expr, a, b, 0.0, detail::Mode::Bitwise);
}

template <typename S>
::testing::AssertionResult scalar_bit_equal(const char* x_expr, const char* y_expr, S x, S y) {
  if (bits_of(x) == bits_of(y)) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << std::setprecision(17) << x_expr << " = " << x << " and " << y_expr << " = "
                                       << y << " are not bitwise equal";
}

}  // namespace mrnav::testing

#define EXPECT_VEC_NEAR(a, b, tol) EXPECT_PRED_FORMAT3(::mrnav::testing::eigen_near, a, b, tol)
#define ASSERT_VEC_NEAR(a, b, tol) ASSERT_PRED_FORMAT3(::mrnav::testing::eigen_near, a, b, tol)
#define EXPECT_MAT_NEAR(a, b, tol) EXPECT_PRED_FORMAT3(::mrnav::testing::eigen_near, a, b, tol)
#define ASSERT_MAT_NEAR(a, b, tol) ASSERT_PRED_FORMAT3(::mrnav::testing::eigen_near, a, b, tol)
#define EXPECT_VEC_EQ(a, b) EXPECT_PRED_FORMAT2(::mrnav::testing::eigen_equal, a, b)
#define ASSERT_VEC_EQ(a, b) ASSERT_PRED_FORMAT2(::mrnav::testing::eigen_equal, a, b)
#define EXPECT_VEC_BITEQ(a, b) EXPECT_PRED_FORMAT2(::mrnav::testing::eigen_bit_equal, a, b)
#define ASSERT_VEC_BITEQ(a, b) ASSERT_PRED_FORMAT2(::mrnav::testing::eigen_bit_equal, a, b)
#define EXPECT_BITEQ(x, y) EXPECT_PRED_FORMAT2(::mrnav::testing::scalar_bit_equal, x, y)
#define ASSERT_BITEQ(x, y) ASSERT_PRED_FORMAT2(::mrnav::testing::scalar_bit_equal, x, y)
