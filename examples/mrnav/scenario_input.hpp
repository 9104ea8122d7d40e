// The scenario input shared by `mrnav run`, `check` and `long-run` (scenario_input.cpp).
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include <CLI/CLI.hpp>

#include "mrnav/sim/scenario.hpp"
#include "mrnav/sim/scenario_check.hpp"

namespace mrnav::cli {

/// The command-line options that change a scenario or limit what it may take (run, check).
struct ScenarioArgs {
  std::optional<std::string> modules;
  std::optional<std::uint64_t> seed;
  std::optional<double> duration_s;
  std::optional<int> robots;
  sim::ResourceLimits limits;
};
void add_scenario_options(CLI::App* cmd, ScenarioArgs& args);
/// --threads (the simulator's worker threads; `threads` holds the default on entry).
void add_threads_option(CLI::App* cmd, int& threads);

/// A scenario file loaded, overridden by `args` and passed through every check of a run.
struct CheckedScenario {
  sim::ScenarioParams scenario;
  sim::ScenarioCheck check;
};
/// @throws mrnav::ConfigError located at the key (or naming the flag) to change.
CheckedScenario load_checked_scenario(const std::string& path, const ScenarioArgs& args);

/// Makes `dir` ready for a run of `sc` and writes DIR/scenario.yaml, or throws ConfigError naming
/// --out (bad input, exit status 2). A summary.json or picture left by an earlier run goes first:
/// the directory holds a summary.json only once this run has finished, so a run killed at any
/// moment leaves it clearly unfinished.
void prepare_run_dir(const std::string& dir, const sim::ScenarioParams& sc);

}  // namespace mrnav::cli
