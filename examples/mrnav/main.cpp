// The mrnav command-line program: runs scenarios headless and writes their summaries.
//   mrnav run SCENARIO.yaml [--modules lh,mh,sh|none] [--seed N] [--duration S] [--robots N] [--out DIR]
// Exit status: 0 success, 1 run failure, 2 bad input (scenario file, options).
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <optional>
#include <string>

#include <CLI/CLI.hpp>

#include "mrnav/core/error.hpp"
#include "mrnav/robot/modules.hpp"
#include "mrnav/sim/config.hpp"
#include "mrnav/sim/progress.hpp"
#include "mrnav/sim/scenario.hpp"
#include "mrnav/sim/simulation.hpp"
#include "mrnav/sim/version.hpp"

namespace {

/// Writes `text` to `path` atomically (temporary file + rename), so a reader never sees half a file.
void write_file_atomic(const std::filesystem::path& path, const std::string& text) {
  const std::filesystem::path tmp = path.string() + ".tmp";
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    if (!f) throw std::runtime_error("cannot write " + tmp.string());
    f << text;
    f.flush();
    if (!f) throw std::runtime_error("cannot write " + tmp.string());
  }
  std::filesystem::rename(tmp, path);
}

struct RunArgs {
  std::string scenario;
  std::optional<std::string> modules;
  std::optional<std::uint64_t> seed;
  std::optional<double> duration_s;
  std::optional<int> robots;
  std::string out;
  bool quiet = false;
  bool no_log = false;
};

int run_command(const RunArgs& args) {
  mrnav::sim::ScenarioParams sc = mrnav::sim::load_scenario(args.scenario);
  if (args.modules) sc.modules = mrnav::robot::Modules::parse(*args.modules).to_string();
  if (args.seed) sc.seed = *args.seed;
  if (args.duration_s) sc.duration_s = *args.duration_s;
  if (args.robots) sc.robots = *args.robots;
  sc.validate();

  mrnav::sim::RunOptions options;
  options.out_dir = args.out;
  options.write_log = !args.no_log;
  if (!args.out.empty()) {
    std::filesystem::create_directories(args.out);
    write_file_atomic(std::filesystem::path(args.out) / "scenario.yaml", mrnav::sim::to_yaml(sc, true) + "\n");
  }
  mrnav::sim::Simulation sim(sc, options);
  mrnav::sim::ProgressReporter progress(sc.name + " [" + sc.modules + "]", !args.quiet);
  sim.run([&](double done, double total) { progress.update(done, total); });
  progress.finish();
  const mrnav::sim::RunSummary summary = sim.summary();
  if (!args.quiet) std::cout << summary.to_text();
  if (!args.out.empty()) {
    const auto path = std::filesystem::path(args.out) / "summary.json";
    write_file_atomic(path, summary.to_json());
    if (!args.quiet) std::cout << "wrote " << path.string() << "\n";
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"mrnav: multi-robot navigation (LH / MH / SH decision making) in a deterministic simulator"};
  app.set_version_flag("--version", std::string("mrnav ") + mrnav::sim::version());
  app.require_subcommand(1);

  RunArgs run;
  CLI::App* run_cmd = app.add_subcommand("run", "run one scenario headless and print its summary");
  run_cmd->add_option("scenario", run.scenario, "scenario file (YAML), e.g. scenarios/demo.yaml")->required();
  run_cmd->add_option("--modules", run.modules, "modules on: any of lh, mh, sh joined by ',' (e.g. lh,sh), or none; "
                                                "overrides the scenario's 'modules'");
  run_cmd->add_option("--seed", run.seed, "seed of every random stream (overrides the scenario's)");
  run_cmd->add_option("--duration", run.duration_s, "simulated duration [s] (overrides the scenario's)")
      ->check(CLI::PositiveNumber);
  run_cmd->add_option("--robots", run.robots, "number of robots (overrides the scenario's)")->check(CLI::PositiveNumber);
  run_cmd->add_option("--out", run.out, "directory for summary.json, events.log and scenario.yaml");
  run_cmd->add_flag("--quiet", run.quiet, "print nothing but errors");
  run_cmd->add_flag("--no-log", run.no_log, "do not write events.log (its hash is still computed)");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }
  try {
    if (*run_cmd) return run_command(run);
  } catch (const mrnav::ConfigError& e) {
    std::cerr << "mrnav: " << e.what() << "\n";
    return 2;
  } catch (const std::invalid_argument& e) {
    std::cerr << "mrnav: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "mrnav: error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
