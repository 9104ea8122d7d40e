// Scenario checks and loading (see scenario.hpp).
#include "mrnav/sim/scenario.hpp"

#include <cmath>
#include <stdexcept>

#include "mrnav/model/vehicle.hpp"
#include "mrnav/robot/modules.hpp"
#include "mrnav/sim/config.hpp"

namespace mrnav::sim {

void ScenarioParams::validate() const {
  robot::Modules::parse(modules);  // throws with the bad word
  model::preset(vehicle);          // throws naming the valid presets
  if (!script.empty() && static_cast<int>(script.size()) != robots)
    throw std::invalid_argument("script: " + std::to_string(script.size()) + " scripted robots for " +
                                std::to_string(robots) + " robots; give one entry per robot");
  const double ratio = timing.control_period_s / timing.physics_step_s;
  if (std::abs(ratio - std::round(ratio)) > 1e-9 || std::round(ratio) < 1)
    throw std::invalid_argument("timing.control_period_s must be a whole multiple of timing.physics_step_s");
  const double state_ratio = recorder.state_period_s / timing.physics_step_s;
  if (std::abs(state_ratio - std::round(state_ratio)) > 1e-9)
    throw std::invalid_argument("recorder.state_period_s must be a whole multiple of timing.physics_step_s");
  const double obstacle_ratio = recorder.obstacle_period_s / timing.physics_step_s;
  if (std::abs(obstacle_ratio - std::round(obstacle_ratio)) > 1e-9)
    throw std::invalid_argument("recorder.obstacle_period_s must be a whole multiple of timing.physics_step_s");
}

ScenarioParams load_scenario(const std::string& path) { return load_yaml_file<ScenarioParams>(path); }

}  // namespace mrnav::sim
