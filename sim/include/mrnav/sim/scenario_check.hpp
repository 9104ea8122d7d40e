// Everything a run checks before it builds its simulation, shared by `mrnav check` and `mrnav run`:
// ranges and cross-field rules, the resource estimate against the limits, then the world generated
// and the robots placed exactly as the run will (same seed, same streams), so that a scenario that
// passes the check gets past the simulation's start.
#pragma once

#include <cstddef>
#include <string>

#include <yaml-cpp/yaml.h>

#include "mrnav/core/error.hpp"
#include "mrnav/sim/resources.hpp"
#include "mrnav/sim/scenario.hpp"
#include "mrnav/sim/world.hpp"

namespace mrnav::sim {

/// What check_scenario found.
struct ScenarioCheck {
  ResourceEstimate estimate;
  World world;
  std::size_t starts_placed = 0;  ///< drawn starts (0 with a script)
};

/// Checks `sc` as loaded and overridden: every range and validate(), the resource limits (before
/// anything large is built), world generation, scripted points against the world, start placement,
/// LH's prior map (world.prior) when LH is on.
/// @throws mrnav::ConfigError naming the key to change (not yet located in a file: see
/// locate_error).
ScenarioCheck check_scenario(const ScenarioParams& sc, const ResourceLimits& limits);

/// `e` with the file, line and column of its key in `doc` (the document `file` was loaded from)
/// when it has a key and no line yet; otherwise `e` with the file filled in.
ConfigError locate_error(const ConfigError& e, const std::string& file, const YAML::Node& doc);

}  // namespace mrnav::sim
