// Version string of the simulator library.
#include "mrnav/sim/version.hpp"

namespace mrnav::sim {
const char* version() { return "0.1.0"; }
}  // namespace mrnav::sim
