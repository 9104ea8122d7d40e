// How much work a heavy test does in this build.
//
// CI builds and runs the tests twice: optimised (Release, the full counts) and under
// AddressSanitizer + UndefinedBehaviorSanitizer (Debug at -O1, several times slower). The
// sanitizer stage is there to find memory and UB errors on every code path, which a few cases
// reach as well as thousands do, so the heavy property and closed-loop tests run fewer cases there:
//
//   for (std::uint64_t seed = 1; seed <= test::volume(10, 2); ++seed) ...
//
// A test whose claim is about volume (e.g. "no violation in 10^5 random schedules") states the
// Release count in its name or comment; the Release stage is the one that shows it.
#pragma once

#include <cstdint>

namespace mrnav::test {

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_UNDEFINED__)
inline constexpr bool kSanitized = true;
#else
inline constexpr bool kSanitized = false;
#endif

/// `release` in optimised builds, `sanitized` in the sanitizer build.
constexpr std::uint64_t volume(std::uint64_t release, std::uint64_t sanitized) {
  return kSanitized ? sanitized : release;
}

}  // namespace mrnav::test
