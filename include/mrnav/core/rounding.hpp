// Rounding to the nearest integer, halves away from zero, without a library call.
#pragma once

#include <cmath>
#include <cstdint>

namespace mrnav {

/// std::llround(x), inline: the same value for every x. The search rounds several lengths,
/// durations and times per edge, where the call into libm shows in profiles.
inline std::int64_t round_to_int64(double x) {
  // Outside ±2^62 (and NaN) the library decides (the cast below would overflow).
  if (!(std::abs(x) < 4611686018427387904.0)) return static_cast<std::int64_t>(std::llround(x));
  const std::int64_t i = static_cast<std::int64_t>(x);  // truncated towards zero
  // Exact: the fractional part of a double is a double (0 from 2^52 on, where x is an integer).
  const double r = x - static_cast<double>(i);
  if (r >= 0.5) return i + 1;
  if (r <= -0.5) return i - 1;
  return i;
}

}  // namespace mrnav
