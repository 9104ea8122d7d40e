// The checks a run makes before it starts (scenario_check.hpp).
#include "mrnav/sim/scenario_check.hpp"

#include "mrnav/core/fields.hpp"
#include "mrnav/core/rng.hpp"
#include "mrnav/model/vehicle.hpp"
#include "mrnav/robot/modules.hpp"
#include "mrnav/sim/config.hpp"
#include "mrnav/sim/world_prior.hpp"

namespace mrnav::sim {

namespace {

/// Runs `f`; a ConfigError keyed relative to `prefix` ("world", or "" for the root) comes out keyed
/// from the root, its message starting with the key.
template <class F>
auto keyed(const std::string& prefix, F&& f) {
  try {
    return f();
  } catch (const ConfigError& e) {
    const std::string key = e.key().empty() ? prefix : prefix.empty() ? e.key() : fields::join_key(prefix, e.key());
    const std::string message = e.message().rfind("key '", 0) == 0 ? e.message() : fields::key_prefix(key) + e.message();
    throw ConfigError(message, e.file(), e.line(), e.column(), key);
  }
}

}  // namespace

ScenarioCheck check_scenario(const ScenarioParams& sc, const ResourceLimits& limits) {
  check_fields(sc);
  ScenarioCheck out;
  out.estimate = estimate_resources(sc);
  check_resources(out.estimate, limits);
  // The streams and the order of Simulation's constructor.
  const Rng rng(sc.seed);
  out.world = keyed("world", [&] { return generate_world(sc.world, rng.stream("world")); });
  keyed("", [&] { validate_script(sc, out.world); });
  const Eigen::Vector3d robot_size = model::preset(sc.vehicle).box_size_m;
  std::vector<Eigen::Vector3d> starts;
  if (sc.script.empty()) {
    PlacementParams placement = sc.placement;
    placement.robot_size_m = robot_size;
    starts = keyed("robots", [&] {
      return sample_starts(out.world, static_cast<std::size_t>(sc.robots), placement, rng.stream("placement"));
    });
    out.starts_placed = starts.size();
  } else {
    for (const auto& r : sc.script) starts.push_back(r.start);
  }
  if (robot::Modules::parse(sc.modules).lh)
    keyed("world", [&] {
      return make_prior_world(sc.world, out.world, prior_keep_clear(sc, robot_size, starts), rng.stream("world"));
    });
  return out;
}

ConfigError locate_error(const ConfigError& e, const std::string& file, const YAML::Node& doc) {
  if (e.line() > 0 && !e.file().empty()) return e;
  YAML::Mark mark = YAML::Mark::null_mark();
  if (!e.key().empty()) mark = config_detail::find_key_mark(doc, e.key(), YAML::Mark::null_mark());
  const bool known = !mark.is_null() && mark.line >= 0;
  return ConfigError(e.message(), file, known ? mark.line + 1 : 0, known ? mark.column + 1 : 0, e.key());
}

}  // namespace mrnav::sim
