// Version of the mrnav simulator library.
#pragma once

namespace mrnav::sim {
/// The library version, "MAJOR.MINOR.PATCH".
const char* version();
}  // namespace mrnav::sim
