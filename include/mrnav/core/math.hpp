// Numeric constants and small functions the library's sources share.
#pragma once

#include <limits>

namespace mrnav {

inline constexpr double kPi = 3.14159265358979323846;
inline constexpr double kInf = std::numeric_limits<double>::infinity();

/// The binomial coefficient C(n, k) as a double (0 unless 0 <= k <= n), by the product formula.
inline double binomial(int n, int k) {
  if (k < 0 || k > n) return 0.0;
  double c = 1.0;
  for (int i = 1; i <= k; ++i) c = c * (n - k + i) / i;
  return c;
}

}  // namespace mrnav
