// mrnav check FILE...: every check `mrnav run` makes before it starts (scenario_input.hpp), and
// nothing run; what each file makes and its resource estimate.
#include <iostream>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "commands.hpp"
#include "mrnav/core/error.hpp"
#include "mrnav/sim/config.hpp"
#include "scenario_input.hpp"

namespace mrnav::cli {

namespace {

struct CheckArgs {
  std::vector<std::string> files;
  ScenarioArgs scenario;
  bool quiet = false;
};

std::string world_text(const sim::ScenarioParams& sc, const sim::World& w) {
  return std::string(sim::to_string(w.kind)) + ", " + std::to_string(w.static_boxes.size()) + " static boxes, " +
         std::to_string(w.dynamic_obstacles.size()) + " dynamic obstacles, " + std::to_string(sc.robots) + " robots (" +
         (sc.script.empty() ? "drawn starts" : "scripted") + "), " + sc.modules;
}

int check_command(const CheckArgs& args) {
  int failed = 0;
  for (const std::string& file : args.files) {
    try {
      const CheckedScenario c = load_checked_scenario(file, args.scenario);
      if (!args.quiet) {
        std::cout << "ok " << file << ": " << c.scenario.name << ": " << world_text(c.scenario, c.check.world) << "\n"
                  << c.check.estimate.to_text(c.scenario.duration_s);
      }
    } catch (const ConfigError& e) {
      std::cerr << "mrnav: " << e.what() << "\n";
      ++failed;
    } catch (const std::invalid_argument& e) {
      std::cerr << "mrnav: " << file << ": " << e.what() << "\n";
      ++failed;
    }
  }
  if (failed > 0 && args.files.size() > 1)
    std::cerr << "mrnav: " << failed << " of " << args.files.size() << " scenario files failed the check\n";
  return failed > 0 ? 2 : 0;
}

}  // namespace

Command add_check_command(CLI::App& app) {
  auto args = std::make_shared<CheckArgs>();
  CLI::App* cmd = app.add_subcommand(
      "check",
      "check scenario files as 'run' would, and run nothing: keys, ranges and cross-field rules, a resource "
      "estimate (memory, CPU per simulated second, start-up) against the limits, world generation and robot "
      "placement. Prints what each file makes and its estimate. Exit 0 when every file passes, 2 otherwise");
  cmd->add_option("files", args->files, "scenario files (YAML)")->required();
  add_scenario_options(cmd, args->scenario);
  cmd->add_flag("--quiet", args->quiet, "print nothing but errors");
  return {cmd, [args] { return check_command(*args); }};
}

}  // namespace mrnav::cli
