// The sub-commands of the mrnav program. Each one is a file cmd_<name>.cpp that defines a function
// adding its CLI11 sub-command (options, help) and returning it with its action; commands.cpp lists
// them all, in the order of `mrnav --help`, and main() runs the one given.
#pragma once

#include <functional>
#include <vector>

#include <CLI/CLI.hpp>

namespace mrnav::cli {

/// Exit statuses of the program (given in `mrnav --help`). A run asking for a module this build
/// does not have exits kExitModuleUnavailable, which the experiment commands report as "n/a".
constexpr int kExitOk = 0;
constexpr int kExitFailure = 1;            ///< a run failed (an error while running or writing)
constexpr int kExitBadInput = 2;           ///< bad input: scenario file, options, output path
constexpr int kExitModuleUnavailable = 3;  ///< mrnav::ModuleUnavailable: a module not in this build

/// A sub-command and what to do when it is chosen (returns the exit status).
struct Command {
  CLI::App* app = nullptr;
  std::function<int()> run;
};

/// Adds one sub-command to the app and returns it with its action.
using AddCommand = Command (*)(CLI::App& app);

/// Every sub-command, in the order of `mrnav --help` (commands.cpp).
const std::vector<AddCommand>& all_commands();

}  // namespace mrnav::cli
