// The ablation study and sweeps (issue 9): not written yet.
#include "commands.hpp"

namespace mrnav::cli {
void add_ablation_commands(CLI::App&, Commands&) {}
}  // namespace mrnav::cli
