// Umbrella header of the mrnav core.
#pragma once

#include "mrnav/core/time.hpp"
#include "mrnav/core/types.hpp"
