// Units the tests share.
#pragma once

#include "mrnav/core/time.hpp"

namespace mrnav::test {

inline constexpr TimeNs kMs = 1'000'000;  ///< one millisecond [ns]

}  // namespace mrnav::test
