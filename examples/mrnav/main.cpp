// The mrnav command-line program: runs scenarios headless and writes their summaries.
//   mrnav run SCENARIO.yaml [--modules lh,mh,sh|none] [--seed N] [--duration S] [--robots N] [--out DIR]
//   mrnav check SCENARIO.yaml... (the checks run makes before it starts; cmd_check.cpp)
// Exit status: 0 success, 1 run failure, 2 bad input (scenario file, options).
#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <new>
#include <optional>
#include <string>

#include <CLI/CLI.hpp>

#include "commands.hpp"
#include "render.hpp"
#include "mrnav/core/error.hpp"
#include "mrnav/robot/modules.hpp"
#include "mrnav/sim/config.hpp"
#include "mrnav/sim/progress.hpp"
#include "mrnav/sim/scenario.hpp"
#include "mrnav/sim/simulation.hpp"
#include "mrnav/sim/version.hpp"

namespace mrnav::cli {

using mrnav::ConfigError;

void write_file_atomic(const std::string& path, const std::string& text) {
  // A temporary file per process, synced before the rename: whoever reads `path` (a resumed
  // ablation, merge, render) sees the old file or the whole new one, even after a crash.
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  const auto fail = [&](const std::string& what) {
    const std::string why = std::strerror(errno);
    ::unlink(tmp.c_str());
    throw std::runtime_error("cannot " + what + " " + path + ": " + why);
  };
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) fail("write");
  for (std::size_t done = 0; done < text.size();) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      ::close(fd);
      fail("write");
    }
    done += static_cast<std::size_t>(n);
  }
  if (::fsync(fd) != 0) {
    ::close(fd);
    fail("write");
  }
  if (::close(fd) != 0) fail("write");
  if (::rename(tmp.c_str(), path.c_str()) != 0) fail("replace");
}

namespace {

/// Creates and removes a file in `dir`: whether this process may write there.
std::string write_probe(const std::filesystem::path& dir) {
  const std::string probe = (dir / (".mrnav_probe." + std::to_string(::getpid()))).string();
  const int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd < 0) return std::strerror(errno);
  ::close(fd);
  ::unlink(probe.c_str());
  return {};
}

}  // namespace

void require_writable_dir(const std::string& dir, const std::string& flag) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec || !std::filesystem::is_directory(dir, ec))
    throw ConfigError(flag + " " + dir + ": cannot create the directory" + (ec ? ": " + ec.message() : ""));
  const std::string why = write_probe(dir);
  if (!why.empty()) throw ConfigError(flag + " " + dir + ": the directory is not writable: " + why);
}

void require_writable_file(const std::string& path, const std::string& flag) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::is_directory(path, ec)) throw ConfigError(flag + " " + path + ": is a directory, not a file");
  const fs::path parent = fs::path(path).parent_path();
  fs::create_directories(parent.empty() ? fs::path(".") : parent, ec);
  if (ec) throw ConfigError(flag + " " + path + ": cannot create its directory: " + ec.message());
  const std::string why = write_probe(parent.empty() ? fs::path(".") : parent);
  if (!why.empty()) throw ConfigError(flag + " " + path + ": its directory is not writable: " + why);
}

}  // namespace mrnav::cli

namespace {

using mrnav::cli::write_file_atomic;

struct RunArgs {
  std::string scenario;
  mrnav::cli::ScenarioArgs overrides;
  std::string out;
  bool quiet = false;
  bool no_log = false;
  std::string mh_record;
  int mh_record_every = 10;
  int mh_record_first = 0;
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

/// The scenario-file reference (docs/scenario-reference.md is this output).
std::string scenario_reference() {
  std::string out =
      "# Scenario file reference\n\n"
      "Every key of a scenario file (YAML), with its type, default, valid range and meaning. All keys are\n"
      "optional; a missing key keeps its default. Unknown keys, wrong types and out-of-range values are\n"
      "errors that name the file, line and key (exit status 2). Numbers are finite: `.inf` only where the\n"
      "range says so. Beyond the ranges, a run checks the rules between keys, what the run would cost\n"
      "(memory, CPU time) and that the world can be built: `mrnav check FILE` makes every check and runs\n"
      "nothing (docs/simulator.md, \"Checks before a run\"). Nested keys are written here as dotted\n"
      "paths: `world.dynamic.count` is\n\n"
      "```yaml\nworld:\n  dynamic:\n    count: 400\n```\n\n"
      "List items are written `key[].field`. Generated by `mrnav reference`; a test keeps this file in\n"
      "step with the code.\n\n";
  out += mrnav::fields_markdown(mrnav::sim::ScenarioParams{});
  return out;
}

/// The summary.json reference (docs/summary-reference.md is this output).
std::string summary_reference() {
  std::string out =
      "# summary.json reference\n\n"
      "Every key `mrnav run --out DIR` writes to DIR/summary.json, with its meaning. The task, collision and\n"
      "deadlock metrics follow DESIGN §5; docs/simulator.md (\"Tasks and metrics\") gives each definition beside\n"
      "the paper's wording. Nested keys are dotted paths; `per_robot[]` is a list with one entry per robot.\n"
      "Generated by `mrnav reference --summary`; a test keeps this file in step with the code.\n\n"
      "| key | type | meaning |\n|---|---|---|\n";
  for (const mrnav::FieldDoc& f : mrnav::describe_fields(mrnav::sim::RunSummary{}))
    out += "| `" + f.key + "` | " + f.type + " | " + mrnav::fields::markdown_cell(f.description) + " |\n";
  return out;
}

}  // namespace

namespace mrnav::cli {

void add_run_commands(CLI::App& app, Commands& commands) {
  auto run = std::make_shared<RunArgs>();
  CLI::App* run_cmd = app.add_subcommand("run", "run one scenario headless and print its summary");
  run_cmd->add_option("scenario", run->scenario, "scenario file (YAML), e.g. scenarios/demo.yaml")->required();
  mrnav::cli::add_scenario_options(run_cmd, run->overrides);
  run_cmd->add_option("--out", run->out, "directory for summary.json, events.log and scenario.yaml");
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
  commands.push_back({run_cmd, [run] { return run_command(*run); }});
  add_check_command(app, commands);

  CLI::App* ref_cmd =
      app.add_subcommand("reference", "print the scenario-file reference (every key, default, range) as Markdown");
  auto summary = std::make_shared<bool>(false);
  ref_cmd->add_flag("--summary", *summary, "print the summary.json reference instead (every key and its meaning)");
  commands.push_back({ref_cmd, [summary] {
                        std::cout << (*summary ? summary_reference() : scenario_reference());
                        return 0;
                      }});
}

}  // namespace mrnav::cli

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
  std::_Exit(1);
}

}  // namespace

int main(int argc, char** argv) {
  std::set_new_handler(out_of_memory);
  CLI::App app{"mrnav: multi-robot navigation (LH / MH / SH decision making) in a deterministic simulator.\n"
               "Exit status: 0 success, 1 run failure, 2 bad input (scenario file, options)."};
  app.set_version_flag("--version", std::string("mrnav ") + mrnav::sim::version());
  app.require_subcommand(1);
  mrnav::cli::Commands commands;
  mrnav::cli::add_run_commands(app, commands);
  mrnav::cli::add_ablation_commands(app, commands);
  mrnav::cli::add_render_commands(app, commands);
  mrnav::cli::add_stress_command(app, commands);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }
  try {
    for (const auto& c : commands)
      if (c.app->parsed()) return c.run();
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
