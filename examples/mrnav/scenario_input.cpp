// The scenario input shared by `mrnav run`, `check` and `long-run`: loading, the command-line
// overrides, every check a run makes before it starts (mrnav/sim/scenario_check.hpp) and the
// resource limits, with each error located at the key to change in its file (or at the flag).
#include "scenario_input.hpp"

#include <filesystem>
#include <string>
#include <system_error>

#include "mrnav/core/error.hpp"
#include "mrnav/robot/modules.hpp"
#include "mrnav/sim/config.hpp"
#include "mrnav/sim/world_files.hpp"
#include "output_files.hpp"

namespace mrnav::cli {

namespace {

/// The flag that set `key`, or "" when the file did.
std::string flag_of(const std::string& key, const ScenarioArgs& args) {
  if (key == "robots" && args.robots) return "--robots";
  if (key == "duration_s" && args.duration_s) return "--duration";
  if (key == "seed" && args.seed) return "--seed";
  if (key == "modules" && args.modules) return "--modules";
  return {};
}

}  // namespace

void add_scenario_options(CLI::App* cmd, ScenarioArgs& args) {
  cmd->add_option("--modules", args.modules, "modules on: any of lh, mh, sh joined by ',' (e.g. lh,sh), or none; "
                                             "overrides the scenario's 'modules'");
  cmd->add_option("--seed", args.seed, "seed of every random stream (overrides the scenario's)");
  cmd->add_option("--duration", args.duration_s, "simulated duration [s] (overrides the scenario's)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--robots", args.robots, "number of robots (overrides the scenario's)")->check(CLI::PositiveNumber);
  cmd->add_option("--max-memory-gb", args.limits.max_memory_gb,
                  "refuse a scenario whose estimated memory exceeds this [GB] (default: half of the machine's memory)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--max-slowdown", args.limits.max_slowdown,
                  "refuse a scenario estimated to need more CPU seconds than this per simulated second (default 100)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--max-startup-s", args.limits.max_startup_s,
                  "refuse a scenario whose world generation and placement may take longer than this at worst [s] "
                  "(default 60)")
      ->check(CLI::PositiveNumber);
}

void add_threads_option(CLI::App* cmd, int& threads) {
  cmd->add_option("--threads", threads,
                  "threads for the robots' work in each control tick (default: the machine's cores); the event log "
                  "is the same for every count")
      ->check(CLI::Range(1, 256))
      ->capture_default_str();
}

CheckedScenario load_checked_scenario(const std::string& path, const ScenarioArgs& args) {
  const YAML::Node doc = sim::parse_yaml_file(path);
  CheckedScenario out;
  sim::load_yaml(doc, out.scenario, path);
  sim::ScenarioParams& sc = out.scenario;
  sim::resolve_world_files(sc.world, path);
  if (args.modules) sc.modules = robot::Modules::parse(*args.modules).to_string();
  if (args.seed) sc.seed = *args.seed;
  if (args.duration_s) sc.duration_s = *args.duration_s;
  if (args.robots) sc.robots = *args.robots;
  try {
    out.check = sim::check_scenario(sc, args.limits);
  } catch (const ConfigError& e) {
    const std::string flag = flag_of(e.key(), args);
    if (!flag.empty()) throw ConfigError(e.message() + " (" + e.key() + " is set by " + flag + ")", path);
    throw sim::locate_error(e, path, doc);
  }
  return out;
}

void prepare_run_dir(const std::string& dir, const sim::ScenarioParams& sc) {
  namespace fs = std::filesystem;
  require_writable_dir(dir, "--out");
  std::error_code ec;
  for (const char* stale : {"summary.json", "render.png"}) {
    fs::remove(fs::path(dir) / stale, ec);
    if (ec) throw ConfigError("--out " + dir + ": cannot remove the old " + stale + ": " + ec.message());
  }
  try {
    write_file_atomic((fs::path(dir) / "scenario.yaml").string(), sim::to_yaml(sc, true) + "\n");
  } catch (const std::exception& e) {
    throw ConfigError("--out " + dir + ": the directory is not writable (" + e.what() + ")");
  }
}

}  // namespace mrnav::cli
