// The paper's long-term execution (its "Evaluation" section): one long run in simulated
// chunks (default 10 min). After each chunk DIR/summary.json is rewritten atomically (a crash loses
// at most one chunk) and a line is appended to DIR/progress.csv (time, real-time factor, memory,
// tasks, collisions, deadlocks), so memory and safety can be followed over hours.
//   mrnav long-run [SCENARIO=scenarios/long_run.yaml] --out DIR [--duration S] [--seed N]
//                  [--modules M] [--robots N] [--threads N] [--chunk S] [--no-log] [--quiet]
#include <malloc.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>

#include "ablation_common.hpp"
#include "commands.hpp"
#include "output_files.hpp"
#include "scenario_input.hpp"
#include "mrnav/robot/modules.hpp"
#include "mrnav/sim/config.hpp"
#include "mrnav/sim/progress.hpp"
#include "mrnav/sim/scenario.hpp"
#include "mrnav/sim/simulation.hpp"
#include "mrnav/sim/worker_pool.hpp"

namespace mrnav::cli {

namespace {

namespace fs = std::filesystem;
using namespace mrnav::cli::ablation;

struct LongRunArgs {
  std::string scenario;
  std::string out;
  ScenarioArgs overrides;
  double chunk_s = 600.0;
  bool no_log = false;
  bool quiet = false;
  int threads = sim::WorkerPool::hardware_threads();
};

/// Heap bytes the program holds now [MB] (glibc's in-use arena bytes plus mmapped blocks): unlike
/// the RSS, it does not count memory the allocator keeps after a free, so a growth in it is the
/// program's own.
double heap_in_use_mb() {
  const struct mallinfo2 mi = mallinfo2();
  return static_cast<double>(mi.uordblks + mi.hblkhd) / (1024.0 * 1024.0);
}

/// scenarios/long_run.yaml in ./ or next to the program (build/bin/../../scenarios).
std::string default_long_run_scenario() {
  const fs::path exe_dir = fs::path(self_exe()).parent_path();
  for (const fs::path& d : {fs::current_path() / "scenarios", exe_dir.parent_path().parent_path() / "scenarios",
                            exe_dir.parent_path() / "share" / "mrnav" / "scenarios"})
    if (fs::is_regular_file(d / "long_run.yaml")) return (d / "long_run.yaml").string();
  throw std::invalid_argument("long-run: no SCENARIO given and scenarios/long_run.yaml is not in ./ nor next to the "
                              "program; give the scenario file");
}

int long_run_command(const LongRunArgs& a) {
  using Clock = std::chrono::steady_clock;
  const std::string path = a.scenario.empty() ? default_long_run_scenario() : a.scenario;
  if (!(a.chunk_s > 0) || !(a.chunk_s <= 1e7)) throw std::invalid_argument("--chunk: expected a number in (0, 1e7]");
  const sim::ScenarioParams sc = load_checked_scenario(path, a.overrides).scenario;

  const fs::path out(a.out);
  prepare_run_dir(out.string(), sc);
  sim::RunOptions options;
  options.out_dir = out.string();
  options.write_log = !a.no_log;
  options.threads = a.threads;
  sim::Simulation sim(sc, options);

  const fs::path csv_path = out / "progress.csv";
  std::ofstream csv(csv_path, std::ios::trunc);
  if (!csv) throw std::runtime_error("cannot write " + csv_path.string());
  csv << "sim_time_s,wall_time_s,real_time_factor,chunk_real_time_factor,peak_rss_mb,rss_mb,tasks,tasks_completed,"
         "tasks_collided,tasks_unfinished,collision_episodes,robots_deadlocked,heap_mb,cpu_time_s,cpu_real_time_factor,"
         "peak_heap_mb\n";
  csv.flush();

  const double total_s = ns_to_seconds(sim.end_time());
  sim::ProgressReporter progress(sc.name + " [" + sc.modules + "]", !a.quiet, 2.0, 5.0);
  const auto start = Clock::now();
  const double cpu_start = sim::process_cpu_s();
  auto chunk_start = start;
  TimeNs chunk_begin_ns = sim.now();
  double peak_heap = heap_in_use_mb();
  const TimeNs chunk_ns = std::max<TimeNs>(1, seconds_to_ns(a.chunk_s));
  if (!a.quiet)
    std::cerr << "long-run: " << sc.name << ", " << sc.robots << " robots, modules " << sc.modules << ", "
              << format_duration(total_s) << " simulated in chunks of " << format_double(a.chunk_s)
              << " s; summary.json and progress.csv in " << out.string() << "\n";
  sim::RunSummary summary;
  while (sim.now() < sim.end_time()) {
    const TimeNs chunk_end = std::min(sim.end_time(), sim.now() + chunk_ns);
    while (sim.now() < chunk_end) {
      sim.run_until(std::min(chunk_end, sim.now() + kNsPerSecond));
      progress.update(ns_to_seconds(sim.now()), total_s);
      // The heap in use, sampled each simulated second (between ticks), beside the peak RSS,
      // which also counts the pages the allocator keeps after frees.
      peak_heap = std::max(peak_heap, heap_in_use_mb());
    }
    summary = sim.summary();
    write_file_atomic((out / "summary.json").string(), summary.to_json());
    // Hand the allocator's free pages back, so that the RSS below follows the heap in use (the
    // planners free their large per-plan buffers, MediumHorizonParams::scratch_cap_mib). Outside
    // the simulation loop: results do not depend on it.
    malloc_trim(0);
    const auto now = Clock::now();
    const double wall = std::chrono::duration<double>(now - start).count();
    const double chunk_wall = std::chrono::duration<double>(now - chunk_start).count();
    const double sim_s = ns_to_seconds(sim.now());
    const double chunk_sim = ns_to_seconds(sim.now() - chunk_begin_ns);
    const double rtf = wall > 0 ? sim_s / wall : 0.0;
    const double chunk_rtf = chunk_wall > 0 ? chunk_sim / chunk_wall : 0.0;
    const int collisions = summary.collisions.episodes;
    const double peak = sim::peak_rss_mb(), rss = sim::current_rss_mb(), heap = heap_in_use_mb();
    const double cpu = sim::process_cpu_s() - cpu_start;
    const double cpu_rtf = cpu > 0 ? sim_s / cpu : 0.0;  // what one unloaded core would reach
    char line[512];
    std::snprintf(line, sizeof line, "%s,%.3f,%.3f,%.3f,%.1f,%.1f,%d,%d,%d,%d,%d,%d,%.1f,%.3f,%.3f,%.1f\n",
                  format_double(sim_s).c_str(), wall, rtf, chunk_rtf, peak, rss, summary.tasks.tasks,
                  summary.tasks.tasks_completed, summary.tasks.tasks_collided, summary.tasks.tasks_unfinished,
                  collisions, summary.tasks.robots_deadlocked, heap, cpu, cpu_rtf, peak_heap);
    csv << line;
    csv.flush();
    if (!a.quiet) {
      progress.finish();
      const double eta = rtf > 0 ? (total_s - sim_s) / rtf : 0.0;
      std::snprintf(line, sizeof line,
                    "long-run: sim %s / %s (%.1f%%) · wall %s · %.1fx real time (chunk %.1fx, per CPU second "
                    "%.1fx) · peak RSS %.1f MB (now %.1f, heap %.1f, peak heap %.1f) · tasks %d · collisions %d · deadlocked %d · "
                    "ETA %s\n",
                    format_duration(sim_s).c_str(), format_duration(total_s).c_str(), 100.0 * sim_s / total_s,
                    format_duration(wall).c_str(), rtf, chunk_rtf, cpu_rtf, peak, rss, heap, peak_heap, summary.tasks.tasks,
                    collisions,
                    summary.tasks.robots_deadlocked, format_duration(eta).c_str());
      std::cerr << line;
    }
    chunk_start = now;
    chunk_begin_ns = sim.now();
  }
  if (!a.quiet) std::cout << summary.to_text() << "wrote " << (out / "summary.json").string() << "\n";
  return 0;
}

}  // namespace

Command add_long_run_command(CLI::App& app) {
  auto a = std::make_shared<LongRunArgs>();
  CLI::App* cmd = app.add_subcommand(
      "long-run", "the paper's long-term execution: one run in simulated chunks; after each chunk DIR/summary.json is "
                  "rewritten atomically and a line appended to DIR/progress.csv (RTF, peak RSS, tasks, collisions, "
                  "deadlocks)");
  cmd->add_option("scenario", a->scenario, "scenario file (default: scenarios/long_run.yaml)");
  cmd->add_option("--out", a->out, "directory for summary.json, progress.csv, events.log, scenario.yaml")->required();
  add_scenario_options(cmd, a->overrides);
  add_threads_option(cmd, a->threads);
  cmd->add_option("--chunk", a->chunk_s, "simulated seconds between summary flushes")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_flag("--no-log", a->no_log, "do not write events.log (its hash is still computed)");
  cmd->add_flag("--quiet", a->quiet, "print nothing but errors");
  return {cmd, [a] { return long_run_command(*a); }};
}

}  // namespace mrnav::cli
