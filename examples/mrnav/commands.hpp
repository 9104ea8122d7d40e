// Sub-commands of the mrnav program. Each command file adds its sub-commands to the CLI11 app and
// registers a runner that main() calls when that sub-command was given.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "mrnav/sim/scenario.hpp"
#include "mrnav/sim/scenario_check.hpp"

namespace mrnav::cli {

/// A parsed sub-command and what to do when it is chosen (returns the exit status).
struct Command {
  CLI::App* app = nullptr;
  std::function<int()> run;
};
using Commands = std::vector<Command>;

void add_run_commands(CLI::App& app, Commands& commands);       ///< run, reference (main.cpp)
void add_check_command(CLI::App& app, Commands& commands);      ///< check (cmd_check.cpp)
void add_ablation_commands(CLI::App& app, Commands& commands);  ///< ablation, merge (cmd_ablation.cpp)
void add_render_commands(CLI::App& app, Commands& commands);    ///< render, replay, plot (cmd_render.cpp)
void add_stress_command(CLI::App& app, Commands& commands);     ///< stress (cmd_stress.cpp)

/// The command-line options that change a scenario or limit what it may take (run, check).
struct ScenarioArgs {
  std::optional<std::string> modules;
  std::optional<std::uint64_t> seed;
  std::optional<double> duration_s;
  std::optional<int> robots;
  sim::ResourceLimits limits;
};
void add_scenario_options(CLI::App* cmd, ScenarioArgs& args);

/// A scenario file loaded, overridden by `args` and passed through every check of a run.
struct CheckedScenario {
  sim::ScenarioParams scenario;
  sim::ScenarioCheck check;
};
/// @throws mrnav::ConfigError located at the key (or naming the flag) to change.
CheckedScenario load_checked_scenario(const std::string& path, const ScenarioArgs& args);

/// Creates `dir` if missing and makes sure this process can write in it, or throws ConfigError
/// naming `flag` (an unwritable output is bad input: exit status 2, before any work is done).
void require_writable_dir(const std::string& dir, const std::string& flag);
/// The same for an output file: not a directory, its directory created and writable.
void require_writable_file(const std::string& path, const std::string& flag);

/// Makes `dir` ready for a run of `sc` and writes DIR/scenario.yaml, or throws ConfigError naming
/// --out (bad input, exit status 2). A summary.json or picture left by an earlier run goes first:
/// the directory holds a summary.json only once this run has finished, so a run killed at any
/// moment leaves it clearly unfinished.
void prepare_run_dir(const std::string& dir, const sim::ScenarioParams& sc);

/// Writes `text` to `path` atomically (temporary file + rename), so a reader never sees half a file.
void write_file_atomic(const std::string& path, const std::string& text);

}  // namespace mrnav::cli
