// mrnav bench: the peer planners' circle benchmarks (bench.hpp), one scenario per channel (each
// fixed delay, and optionally our lossy channel) written into DIR/scenarios/, every trial a
// `mrnav run` child process, resumable like the ablation; DIR/bench.md and DIR/bench.csv.
//   mrnav bench rmader-circle|mader-circle --trials N [--delays 0,50,100,200,300] [--lossy]
//               [--combinations LIST] [--scenario FILE] [-j J] [--log] [--quiet] --out DIR
#include <sys/utsname.h>

#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <set>
#include <sstream>
#include <thread>

#include "batch.hpp"
#include "bench.hpp"
#include "commands.hpp"
#include "output_files.hpp"
#include "mrnav/sim/config.hpp"
#include "mrnav/sim/scenario.hpp"

namespace mrnav::cli {

namespace {

namespace fs = std::filesystem;
using namespace mrnav::cli::ablation;
using namespace mrnav::cli::bench;

struct BenchArgs {
  std::string benchmark;
  int trials = 0;
  std::string delays = "0,50,100,200,300";
  bool lossy = false;
  std::string combinations = "LH+MH+SH";
  std::optional<std::string> scenario;
  int jobs = 1;
  std::string out;
  bool log = false;
  bool quiet = false;
};

constexpr int kMaxTrials = 10000;
constexpr int kMaxDelayMs = 60000;

/// "0,50,100": delays in ms, distinct, each in [0, kMaxDelayMs]. @throws std::invalid_argument.
std::vector<int> parse_delays(const std::string& text) {
  std::vector<int> out;
  for (const std::uint64_t d : parse_seeds(text)) {
    if (d > static_cast<std::uint64_t>(kMaxDelayMs))
      throw std::invalid_argument("--delays: " + std::to_string(d) + " ms is above " + std::to_string(kMaxDelayMs) + " ms");
    out.push_back(static_cast<int>(d));
  }
  return out;
}

std::string scenario_file(const BenchArgs& a, const BenchSpec& spec) {
  if (a.scenario) {
    if (!fs::is_regular_file(*a.scenario))
      throw std::invalid_argument("--scenario: '" + *a.scenario + "' does not exist or is not a file");
    return fs::weakly_canonical(fs::absolute(*a.scenario)).string();
  }
  for (const fs::path d : scenario_dirs())
    if (fs::is_regular_file(d / spec.scenario_file)) return fs::weakly_canonical(d / spec.scenario_file).string();
  throw std::invalid_argument("bench: scenarios/" + spec.scenario_file +
                              " is neither in ./scenarios nor next to the program; give it with --scenario");
}

/// The scenario of one channel: a fixed delay on every message (none lost), or the lossy channel
/// of forest_400_faulty.yaml (half the messages dropped, delays uniform in [0, 1] s).
sim::ScenarioParams channel_scenario(const sim::ScenarioParams& base, const ChannelVariant& c) {
  sim::ScenarioParams sc = base;
  sc.channel.delay_distribution = sim::DelayDistribution::Uniform;
  if (c.delay_ms >= 0) {
    char suffix[16];
    std::snprintf(suffix, sizeof suffix, "_d%03d", c.delay_ms);
    sc.name = base.name + suffix;
    sc.channel.drop_probability = 0.0;
    sc.channel.delay_min_s = sc.channel.delay_max_s = c.delay_ms / 1000.0;
  } else {
    sc.name = base.name + "_lossy";
    sc.channel.drop_probability = 0.5;
    sc.channel.delay_min_s = 0.0;
    sc.channel.delay_max_s = 1.0;
  }
  sc.validate();
  return sc;
}

std::vector<ChannelVariant> channel_variants(const BenchArgs& a) {
  std::vector<ChannelVariant> out;
  for (const int d : parse_delays(a.delays)) out.push_back({std::to_string(d) + " ms", d});
  if (a.lossy) out.push_back({"lossy (50 % drops, U[0, 1] s)", -1});
  return out;
}

/// One trial per seed 1..trials, per channel and combination; each channel's scenario written to
/// DIR/scenarios/<name>.yaml (the same text every time, so resumption finds its runs).
std::vector<PlannedRun> plan_bench(const BenchArgs& a, const sim::ScenarioParams& base,
                                   const std::vector<ChannelVariant>& channels, const std::vector<robot::Modules>& combos,
                                   const fs::path& out, std::vector<ChannelVariant>& run_channels) {
  std::vector<PlannedRun> plan;
  fs::create_directories(out / "scenarios");
  for (const auto& c : channels) {
    const sim::ScenarioParams channel_sc = channel_scenario(base, c);
    const std::string yaml_path = (out / "scenarios" / (safe_dir_name(channel_sc.name) + ".yaml")).string();
    write_file_atomic(yaml_path, sim::to_yaml(channel_sc, true) + "\n");
    for (const auto& m : combos) {
      for (int seed = 1; seed <= a.trials; ++seed) {
        sim::ScenarioParams sc = channel_sc;
        sc.modules = m.to_string();
        sc.seed = static_cast<std::uint64_t>(seed);
        PlannedRun p;
        p.record = {sc.name, m, sc.seed, sc.duration_s, sc.robots, RunStatus::Ok, {}};
        p.args = {"run", yaml_path, "--modules", m.to_string(), "--seed", std::to_string(seed)};
        p.run_dir = (out / "runs" / safe_dir_name(sc.name) / combination_dir(m) / ("seed" + std::to_string(seed))).string();
        p.expected_yaml = sim::to_yaml(sc, true) + "\n";
        plan.push_back(std::move(p));
        run_channels.push_back(c);
      }
    }
  }
  return plan;
}

/// The machine the wall times were measured on: kernel, cores, load when the report was written.
std::string machine_text() {
  struct utsname u {};
  uname(&u);
  std::ifstream load("/proc/loadavg");
  std::string l1, l5, l15;
  load >> l1 >> l5 >> l15;
  return std::string(u.sysname) + " " + u.release + " " + u.machine + ", " +
         std::to_string(std::thread::hardware_concurrency()) + " hardware threads, load average " + l1 + " / " + l5 +
         " / " + l15 + " (1 / 5 / 15 min) at the end";
}

int bench_command(const BenchArgs& a) {
  const BenchSpec& spec = find_bench(a.benchmark);
  if (a.trials < 1 || a.trials > kMaxTrials)
    throw std::invalid_argument("--trials: expected a number in [1, " + std::to_string(kMaxTrials) + "]");
  if (a.jobs < 1 || a.jobs > 256) throw std::invalid_argument("--jobs: expected a number in [1, 256]");
  const auto combos = parse_combinations(a.combinations);
  const auto channels = channel_variants(a);
  const sim::ScenarioParams base = sim::load_scenario(scenario_file(a, spec));
  const fs::path out = fs::absolute(a.out).lexically_normal();
  require_writable_dir(out.string(), "--out");

  std::vector<ChannelVariant> run_channels;
  std::vector<PlannedRun> plan = plan_bench(a, base, channels, combos, out, run_channels);
  const int skipped = mark_done(plan, "bench");
  std::cerr << "bench " << spec.name << ": " << plan.size() << " run(s) (" << channels.size() << " channel(s) x "
            << combos.size() << " combination(s) x " << a.trials << " trial(s)); skipped " << skipped
            << " already finished; running the rest with up to " << a.jobs << " at once\n";
  const BatchResult r = run_batch(plan, "bench", a.jobs, a.log, a.quiet);
  if (r.signal != 0) {
    std::cerr << "bench: interrupted (signal " << r.signal << "); the finished runs are kept: run the same command "
              << "again to resume\n";
    return 128 + r.signal;
  }
  std::vector<BenchRecord> records;
  for (std::size_t i = 0; i < plan.size(); ++i) records.push_back({run_channels[i], plan[i].record});
  write_file_atomic((out / "bench.md").string(), render_bench_markdown(spec, records, machine_text()));
  write_file_atomic((out / "bench.csv").string(), render_bench_csv(records));
  std::cerr << "bench: " << plan.size() << " run(s): " << skipped + r.ok_now << " ok, " << r.failed << " failed, "
            << r.unavailable << " n/a; wrote " << (out / "bench.md").string() << " and " << (out / "bench.csv").string()
            << "\n";
  return r.failed > 0 || skipped + r.ok_now == 0 ? 1 : 0;
}

}  // namespace

Command add_bench_command(CLI::App& app) {
  auto a = std::make_shared<BenchArgs>();
  CLI::App* cmd = app.add_subcommand(
      "bench",
      "the peer planners' circle benchmarks (rmader-circle: RMADER's 10-robot swap with 10 trefoil cubes and fixed "
      "message delays; mader-circle: MADER's 32 robots, 25 pillars, 25 trefoil cubes), every trial a run; writes "
      "DIR/bench.md (ours beside the published numbers) and DIR/bench.csv; resumes like ablation. Exit 1 if a run "
      "failed");
  cmd->add_option("benchmark", a->benchmark, "rmader-circle or mader-circle")->required();
  cmd->add_option("--trials", a->trials, "trials per channel and combination (seeds 1..N)")->required();
  cmd->add_option("--delays", a->delays, "fixed message delays [ms], e.g. 0,50,100 or 0-10")->capture_default_str();
  cmd->add_flag("--lossy", a->lossy, "also run over our lossy channel: 50 % of the messages dropped, delays U[0, 1] s");
  cmd->add_option("--combinations", a->combinations,
                  "module combinations, ',' between them, '+' inside one (e.g. LH+MH+SH,MH+SH,SH)")
      ->capture_default_str();
  cmd->add_option("--scenario", a->scenario, "scenario file (default: the benchmark's file in scenarios/)");
  cmd->add_option("--jobs,-j", a->jobs, "runs at once (processes)")->capture_default_str();
  cmd->add_option("--out", a->out, "output directory (scenarios/, runs/, bench.md, bench.csv)")->required();
  cmd->add_flag("--log", a->log, "keep each run's events.log");
  cmd->add_flag("--quiet", a->quiet, "no progress lines (failures and the final line are still printed)");
  return {cmd, [a] { return bench_command(*a); }};
}

}  // namespace mrnav::cli
