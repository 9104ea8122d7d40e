// Sub-commands of the mrnav program. Each command file adds its sub-commands to the CLI11 app and
// registers a runner that main() calls when that sub-command was given.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

namespace mrnav::cli {

/// A parsed sub-command and what to do when it is chosen (returns the exit status).
struct Command {
  CLI::App* app = nullptr;
  std::function<int()> run;
};
using Commands = std::vector<Command>;

void add_run_commands(CLI::App& app, Commands& commands);       ///< run, reference (main.cpp)
void add_ablation_commands(CLI::App& app, Commands& commands);  ///< ablation, merge (cmd_ablation.cpp)
void add_render_commands(CLI::App& app, Commands& commands);    ///< render, replay, plot (cmd_render.cpp)
void add_stress_command(CLI::App& app, Commands& commands);     ///< stress (cmd_stress.cpp)

/// Writes `text` to `path` atomically (temporary file + rename), so a reader never sees half a file.
void write_file_atomic(const std::string& path, const std::string& text);

}  // namespace mrnav::cli
