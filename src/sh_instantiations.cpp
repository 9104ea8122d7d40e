// Explicit instantiations of the SH filter (safety barrier certificates, DESIGN §6.3) and of its
// escape search for double in 3-D and 2-D.
#include "mrnav/sh/escape.hpp"
#include "mrnav/sh/safety_filter.hpp"

namespace mrnav::sh {
template class EscapeSearch<double, 3>;
template class EscapeSearch<double, 2>;
template class SafetyFilter<double, 3>;
template class SafetyFilter<double, 2>;
}  // namespace mrnav::sh
