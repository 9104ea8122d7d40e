// Pictures, replay and plots of a run (issue 10): not written yet.
#include "commands.hpp"

namespace mrnav::cli {
void add_render_commands(CLI::App&, Commands&) {}
}  // namespace mrnav::cli
