// mrnav run SCENARIO.yaml [--modules lh,mh,sh|none] [--seed N] [--duration S] [--robots N] [--out DIR]:
// one scenario headless; its summary printed and, with --out, written to DIR/summary.json beside
// DIR/scenario.yaml, DIR/events.log and the picture DIR/render.png.
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>

#include "commands.hpp"
#include "mrnav/sim/progress.hpp"
#include "mrnav/sim/simulation.hpp"
#include "mrnav/sim/worker_pool.hpp"
#include "output_files.hpp"
#include "render.hpp"
#include "scenario_input.hpp"

namespace mrnav::cli {

namespace {

struct RunArgs {
  std::string scenario;
  mrnav::cli::ScenarioArgs overrides;
  std::string out;
  bool quiet = false;
  bool no_log = false;
  std::string mh_record;
  int mh_record_every = 10;
  int mh_record_first = 0;
  int threads = mrnav::sim::WorkerPool::hardware_threads();
};

int run_command(const RunArgs& args) {
  const mrnav::cli::CheckedScenario checked = mrnav::cli::load_checked_scenario(args.scenario, args.overrides);
  const mrnav::sim::ScenarioParams& sc = checked.scenario;

  mrnav::sim::RunOptions options;
  options.out_dir = args.out;
  options.write_log = !args.no_log;
  options.mh_record_path = args.mh_record;
  options.mh_record_every = args.mh_record_every;
  options.mh_record_first = args.mh_record_first;
  options.threads = args.threads;
  if (!args.mh_record.empty()) mrnav::cli::require_writable_file(args.mh_record, "--mh-record");
  if (!args.out.empty()) mrnav::cli::prepare_run_dir(args.out, sc);
  mrnav::sim::Simulation sim(sc, options);
  mrnav::sim::ProgressReporter progress(sc.name + " [" + sc.modules + "]", !args.quiet);
  sim.run([&](double done, double total) { progress.update(done, total); });
  progress.finish();
  const mrnav::sim::RunSummary summary = sim.summary();
  if (!args.quiet) std::cout << summary.to_text();
  if (!args.out.empty()) {
    const auto path = std::filesystem::path(args.out) / "summary.json";
    write_file_atomic(path.string(), summary.to_json());
    if (!args.quiet) std::cout << "wrote " << path.string() << "\n";
    mrnav::cli::render_run_dir(args.out);  // DIR/render.png, when the run wrote its event log
  }
  return 0;
}

}  // namespace

Command add_run_command(CLI::App& app) {
  auto run = std::make_shared<RunArgs>();
  CLI::App* run_cmd = app.add_subcommand("run", "run one scenario headless and print its summary");
  run_cmd->add_option("scenario", run->scenario, "scenario file (YAML), e.g. scenarios/demo.yaml")->required();
  mrnav::cli::add_scenario_options(run_cmd, run->overrides);
  run_cmd->add_option("--out", run->out, "directory for summary.json, events.log and scenario.yaml");
  mrnav::cli::add_threads_option(run_cmd, run->threads);
  run_cmd->add_flag("--quiet", run->quiet, "print nothing but errors");
  run_cmd->add_flag("--no-log", run->no_log, "do not write events.log (its hash is still computed)");
  run_cmd->add_option("--mh-record", run->mh_record,
                      "write MH plan inputs (moving obstacles, DSHTs and planner parameters included) to this file, "
                      "for benchmarks/mh_plan_bench (format: include/mrnav/mh/recording.hpp)");
  run_cmd->add_option("--mh-record-every", run->mh_record_every, "record every n-th MH plan of each robot (default 10)")
      ->check(CLI::PositiveNumber);
  run_cmd->add_option("--mh-record-first", run->mh_record_first,
                      "the first MH plan of each robot to record, counting from 0 (default 0)")
      ->check(CLI::NonNegativeNumber);
  return {run_cmd, [run] { return run_command(*run); }};
}

}  // namespace mrnav::cli
