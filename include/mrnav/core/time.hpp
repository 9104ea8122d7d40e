// Simulated time as an integer count of nanoseconds, so clocks never drift and replays are exact.
#pragma once

#include <cmath>
#include <cstdint>

namespace mrnav {

/// Simulated time or duration [ns]. Integer so that fixed steps add up exactly.
using TimeNs = std::int64_t;

constexpr TimeNs kNsPerSecond = 1'000'000'000;

/// Seconds -> nanoseconds, rounded to the nearest nanosecond.
inline TimeNs seconds_to_ns(double s) { return static_cast<TimeNs>(std::llround(s * 1e9)); }
/// Nanoseconds -> seconds (a division, so whole seconds convert exactly).
constexpr double ns_to_seconds(TimeNs t) { return static_cast<double>(t) / 1e9; }

}  // namespace mrnav
