// The list of the mrnav program's sub-commands: one cmd_<name>.cpp each, in the order of `mrnav --help`.
#include "commands.hpp"

namespace mrnav::cli {

Command add_run_command(CLI::App& app);            // cmd_run.cpp
Command add_check_command(CLI::App& app);          // cmd_check.cpp
Command add_export_map_command(CLI::App& app);     // cmd_export_map.cpp
Command add_reference_command(CLI::App& app);      // cmd_reference.cpp
Command add_ablation_command(CLI::App& app);       // cmd_ablation.cpp
Command add_merge_command(CLI::App& app);          // cmd_merge.cpp
Command add_long_run_command(CLI::App& app);       // cmd_long_run.cpp
Command add_render_command(CLI::App& app);         // cmd_render.cpp
Command add_replay_command(CLI::App& app);         // cmd_replay.cpp
Command add_plot_command(CLI::App& app);           // cmd_plot.cpp
Command add_plot_ablation_command(CLI::App& app);  // cmd_plot_ablation.cpp
Command add_stress_command(CLI::App& app);         // cmd_stress.cpp
Command add_bench_command(CLI::App& app);          // cmd_bench.cpp

const std::vector<AddCommand>& all_commands() {
  static const std::vector<AddCommand> commands = {
      add_run_command,    add_check_command,  add_export_map_command, add_reference_command, add_ablation_command,
      add_merge_command,  add_long_run_command, add_render_command,  add_replay_command,
      add_plot_command,   add_plot_ablation_command, add_stress_command, add_bench_command,
  };
  return commands;
}

}  // namespace mrnav::cli
