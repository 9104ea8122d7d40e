// The mrnav command-line program: builds the app from the sub-commands of commands.cpp (one
// cmd_<name>.cpp each), runs the one given, and maps errors to the exit statuses of commands.hpp.
#include <unistd.h>

#include <cstdlib>
#include <exception>
#include <iostream>
#include <new>
#include <stdexcept>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "commands.hpp"
#include "mrnav/core/error.hpp"
#include "mrnav/sim/version.hpp"

namespace {

/// Ends the process at the first failed allocation, before any unwinding: a container caught in the
/// middle of a resize may not survive its destructor (Eigen frees, then allocates), which would
/// turn a clean error into a crash. `mrnav check` estimates what a scenario needs beforehand.
[[noreturn]] void out_of_memory() {
  static const char message[] =
      "mrnav: out of memory: an allocation failed; the scenario needs more memory than this process may use "
      "(see 'mrnav check FILE' for its estimate)\n";
  const ssize_t ignored = ::write(2, message, sizeof message - 1);
  (void)ignored;
  std::_Exit(mrnav::cli::kExitFailure);
}

}  // namespace

int main(int argc, char** argv) {
  using namespace mrnav::cli;
  std::set_new_handler(out_of_memory);
  CLI::App app{"mrnav: multi-robot navigation (LH / MH / SH decision making) in a deterministic simulator.\n"
               "Exit status: 0 success, 1 run failure, 2 bad input (scenario file, options), 3 a module not in "
               "this build."};
  app.set_version_flag("--version", std::string("mrnav ") + mrnav::sim::version());
  app.require_subcommand(1);
  std::vector<Command> commands;
  for (const AddCommand add : all_commands()) commands.push_back(add(app));

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? kExitOk : kExitBadInput;
  }
  try {
    for (const Command& c : commands)
      if (c.app->parsed()) return c.run();
  } catch (const mrnav::ModuleUnavailable& e) {
    std::cerr << "mrnav: " << e.what() << "\n";
    return kExitModuleUnavailable;
  } catch (const mrnav::ConfigError& e) {
    std::cerr << "mrnav: " << e.what() << "\n";
    return kExitBadInput;
  } catch (const std::invalid_argument& e) {
    std::cerr << "mrnav: " << e.what() << "\n";
    return kExitBadInput;
  } catch (const std::exception& e) {
    std::cerr << "mrnav: error: " << e.what() << "\n";
    return kExitFailure;
  }
  return kExitOk;
}
