// Umbrella header of the mrnav core.
#pragma once

#include "mrnav/core/bezier.hpp"
#include "mrnav/core/box.hpp"
#include "mrnav/core/hyperplane.hpp"
#include "mrnav/core/piecewise_curve.hpp"
#include "mrnav/core/rng.hpp"
#include "mrnav/core/status.hpp"
#include "mrnav/core/time.hpp"
#include "mrnav/core/types.hpp"
