// What a scenario will ask of the machine, estimated from its parameters before anything is built:
// memory, CPU time per simulated second and start-up time, each broken down by the key that
// drives it, so that a run that would exhaust the machine is refused with the figure and the key
// (or the limit) to change. The figures are rough upper bounds made of per-item costs measured on
// Release builds (resources.cpp); all arithmetic is in double, so no size can overflow.
#pragma once

#include <string>
#include <vector>

#include "mrnav/sim/scenario.hpp"

namespace mrnav::sim {

/// One part of the estimate.
struct ResourceItem {
  std::string key;               ///< the scenario key that drives it ("world.dynamic.count")
  std::string what;              ///< what takes the resource ("dynamic obstacles seen by the robots")
  double bytes = 0.0;            ///< resident memory [bytes]
  double cpu_s_per_sim_s = 0.0;  ///< CPU time per simulated second [s]
  double startup_s = 0.0;        ///< CPU time before the first step, at worst [s]
};

struct ResourceEstimate {
  std::vector<ResourceItem> items;
  double log_bytes_per_sim_s = 0.0;  ///< events.log written per simulated second (on disk) [bytes]

  double memory_bytes() const;
  double cpu_s_per_sim_s() const;
  double startup_s() const;
  /// Lines for `mrnav check`: the totals and the largest items.
  std::string to_text(double duration_s) const;
};

/// The estimate for `sc` (its vehicle and modules as given; sc need not have been validated, but
/// its numbers must be finite).
ResourceEstimate estimate_resources(const ScenarioParams& sc);

/// What a run may take. The flag names are those of the mrnav program.
struct ResourceLimits {
  double max_memory_gb = 0.0;   ///< --max-memory-gb; <= 0: default_memory_limit_gb()
  double max_slowdown = 100.0;  ///< --max-slowdown: CPU seconds per simulated second
  double max_startup_s = 60.0;  ///< --max-startup-s: CPU seconds before the first step
};

/// Half of the machine's memory (MemTotal), and at most half of this process's address-space
/// limit when it has one (ulimit -v) [GB].
double default_memory_limit_gb();

/// Throws ConfigError (keyed by the item that weighs most) when the estimate exceeds a limit; the
/// message gives the figure, the limit, the key and the flag that raises the limit.
void check_resources(const ResourceEstimate& estimate, const ResourceLimits& limits);

}  // namespace mrnav::sim
