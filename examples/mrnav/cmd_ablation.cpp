// The ablation study and sweeps (the paper's "Evaluation" section, Tables I-IV):
//   mrnav ablation [SCENARIO...] [--seeds LIST] [--duration S] [--robots N] [--jobs N]
//                  [--combinations LIST] [--log] [--emit-jobs [--program PATH]] [--quiet] --out DIR
// (the tables of runs made elsewhere: mrnav merge, cmd_merge.cpp).
// Every run is a child process `mrnav run ... --out DIR/runs/<scenario>/<combination>/seed<k>`, whose
// summary.json is written atomically; runs with a matching summary are not run again (resumption).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <sstream>
#include <thread>

#include "ablation_common.hpp"
#include "batch.hpp"
#include "commands.hpp"
#include "output_files.hpp"
#include "mrnav/sim/config.hpp"
#include "mrnav/sim/scenario.hpp"

namespace mrnav::cli {

namespace {

namespace fs = std::filesystem;
using namespace mrnav::cli::ablation;
using nlohmann::json;
using robot::Modules;

std::string paper_combinations_text() {
  std::string s;
  for (const auto& m : paper_combinations()) s += (s.empty() ? "" : ",") + m.label();
  return s;
}

struct AblationArgs {
  std::vector<std::string> scenarios;
  std::optional<std::string> seeds;
  std::optional<double> duration_s;
  std::optional<int> robots;
  int jobs = std::max(1u, std::thread::hardware_concurrency());
  std::string combinations = paper_combinations_text();
  std::string out;
  bool emit_jobs = false;
  std::string program;
  bool log = false;
  bool quiet = false;
};

/// The paper's four scenario files: ./scenarios, else next to the program (build/bin/../../scenarios,
/// <prefix>/bin/../share/mrnav/scenarios).
std::vector<std::string> default_scenarios() {
  for (const fs::path d : scenario_dirs()) {
    std::vector<std::string> files;
    for (const auto& name : paper_scenarios())
      if (fs::is_regular_file(d / (name + ".yaml"))) files.push_back((d / (name + ".yaml")).string());
    if (files.size() == paper_scenarios().size()) return files;
  }
  throw std::invalid_argument(
      "ablation: no SCENARIO given and the paper's scenario files (scenarios/forest_400.yaml, forest_0.yaml, "
      "maze_200.yaml, maze_0.yaml) are not in ./scenarios nor next to the program; give the scenario files");
}

constexpr int kMaxJobs = 256;
constexpr double kMaxRuns = 20000;

/// Every run of the study, in table order: each scenario file loaded (and checked) once, then one
/// run per combination and seed. `names` gets each scenario's name and file; two files of one
/// name are an error, since tables and run directories are per name.
std::vector<PlannedRun> plan_runs(const AblationArgs& a, const std::vector<std::string>& scenario_files,
                                  const std::vector<Modules>& combos, const std::vector<std::uint64_t>& seeds,
                                  const fs::path& out, std::map<std::string, std::string>& names) {
  std::vector<PlannedRun> plan;
  for (const auto& file : scenario_files) {
    if (!fs::is_regular_file(file))
      throw std::invalid_argument("ablation: scenario file '" + file + "' does not exist or is not a file");
    const std::string path = fs::weakly_canonical(fs::absolute(file)).string();
    const sim::ScenarioParams base = sim::load_scenario(path);
    const auto [it, fresh] = names.emplace(base.name, path);
    if (!fresh)
      throw std::invalid_argument("ablation: scenarios '" + it->second + "' and '" + path + "' have the same name '" +
                                  base.name + "'; tables and run directories are per name, give them distinct names");
    for (const auto& m : combos) {
      for (const std::uint64_t seed : seeds.empty() ? std::vector<std::uint64_t>{base.seed} : seeds) {
        sim::ScenarioParams sc = base;
        sc.modules = m.to_string();
        sc.seed = seed;
        if (a.duration_s) sc.duration_s = *a.duration_s;
        if (a.robots) sc.robots = *a.robots;
        sc.validate();
        PlannedRun p;
        p.record.scenario = sc.name;
        p.record.modules = m;
        p.record.seed = seed;
        p.record.duration_s = sc.duration_s;
        p.record.robots = sc.robots;
        p.args = {"run", path, "--modules", m.to_string(), "--seed", std::to_string(seed), "--duration",
                  format_double(sc.duration_s)};
        if (a.robots) {
          p.args.push_back("--robots");
          p.args.push_back(std::to_string(*a.robots));
        }
        p.run_dir = (out / "runs" / safe_dir_name(sc.name) / combination_dir(m) / ("seed" + std::to_string(seed))).string();
        p.expected_yaml = sim::to_yaml(sc, true) + "\n";
        plan.push_back(std::move(p));
      }
    }
  }
  std::stable_sort(plan.begin(), plan.end(),
                   [](const PlannedRun& x, const PlannedRun& y) { return record_less(x.record, y.record); });
  return plan;
}

int ablation_command(const AblationArgs& a) {
  const auto combos = parse_combinations(a.combinations);
  // Empty: each scenario's own seed (parse_seeds never returns an empty list).
  const std::vector<std::uint64_t> seeds = a.seeds ? parse_seeds(*a.seeds) : std::vector<std::uint64_t>{};
  // Each job is a process of its own, and the plan keeps each run's scenario text: both are bounded.
  if (a.jobs < 1 || a.jobs > kMaxJobs)
    throw std::invalid_argument("--jobs: expected a number in [1, " + std::to_string(kMaxJobs) + "]");
  const fs::path out = fs::absolute(a.out).lexically_normal();
  const std::vector<std::string> scenario_files = a.scenarios.empty() ? default_scenarios() : a.scenarios;
  const double runs = static_cast<double>(scenario_files.size()) * static_cast<double>(combos.size()) *
                      static_cast<double>(std::max<std::size_t>(1, seeds.size()));
  if (runs > kMaxRuns)
    throw std::invalid_argument("ablation: " + format_double(runs) + " runs (scenarios x combinations x seeds); at most " +
                                format_double(kMaxRuns) + " in one study: split it (--seeds, or --emit-jobs and merge)");

  // Load every scenario first: bad input stops everything before anything runs.
  std::map<std::string, std::string> names;  // scenario name -> file
  std::vector<PlannedRun> plan = plan_runs(a, scenario_files, combos, seeds, out, names);

  // Resumption: a run with a matching summary.json is done.
  const int skipped = mark_done(plan, "ablation");
  std::vector<std::size_t> todo;
  for (std::size_t i = 0; i < plan.size(); ++i)
    if (!plan[i].done) todo.push_back(i);

  const std::string program = a.program.empty() ? self_exe() : a.program;
  if (a.emit_jobs) {
    for (const std::size_t i : todo) {
      std::string line;
      for (const auto& w : run_argv(program, plan[i], a.log, 1)) line += (line.empty() ? "" : " ") + shell_quote(w);
      std::cout << line << "\n";
    }
    std::cerr << "ablation: " << todo.size() << " job(s) to run, " << skipped
              << " finished run(s) skipped; then: mrnav merge " << shell_quote(out.string()) << "\n";
    return 0;
  }
  require_writable_dir(out.string(), "--out");

  std::cerr << "ablation: " << plan.size() << " run(s) (" << names.size() << " scenario(s) x " << combos.size()
            << " combination(s) x " << (plan.size() / std::max<std::size_t>(1, names.size() * combos.size()))
            << " seed(s)); skipped " << skipped << " already finished; running " << todo.size() << " with up to "
            << a.jobs << " at once\n";

  const BatchResult r = run_batch(plan, "ablation", a.jobs, a.log, a.quiet);
  if (r.signal != 0) {
    std::cerr << "ablation: interrupted (signal " << r.signal << ") after " << (r.ok_now + r.failed + r.unavailable)
              << " run(s); the finished ones are kept: run the same command again to resume\n";
    return 128 + r.signal;
  }
  const int ok_now = r.ok_now, failed = r.failed, unavailable = r.unavailable;

  std::vector<RunRecord> records;
  for (const auto& p : plan) records.push_back(p.record);
  write_reports(out.string(), records);
  const int ok = skipped + ok_now;
  if (failed > 0) {
    std::cerr << "ablation: failed:";
    for (const auto& p : plan)
      if (p.record.status == RunStatus::Failed) std::cerr << " [" << run_label(p.record) << "]";
    std::cerr << " (their stderr: run.stderr in the run directory; run the same command again to retry them)\n";
  }
  std::cerr << "ablation: " << plan.size() << " run(s): " << ok << " ok (" << skipped << " skipped, " << ok_now
            << " run now), " << failed << " failed, " << unavailable << " n/a (module not available); wrote "
            << (out / "ablation.md").string() << " and " << (out / "ablation.csv").string() << "\n";
  if (failed > 0) return 1;
  if (ok == 0) {
    std::cerr << "ablation: no run could be done\n";
    return 1;
  }
  return 0;
}

}  // namespace

Command add_ablation_command(CLI::App& app) {
  auto a = std::make_shared<AblationArgs>();
  CLI::App* cmd = app.add_subcommand(
      "ablation",
      "the paper's ablation study: every module combination on each scenario and seed, in parallel processes; "
      "writes DIR/ablation.md (one table per environment, the paper's format) and DIR/ablation.csv (one row per "
      "run); resumes: runs whose summary.json matches are not run again. Exit 1 if a run failed or none could run");
  cmd->add_option("scenarios", a->scenarios,
                  "scenario files (default: the paper's four, scenarios/{forest_400,forest_0,maze_200,maze_0}.yaml)");
  cmd->add_option("--seeds", a->seeds, "seeds, e.g. 1,2,3 or 1-5 (default: each scenario file's seed)");
  cmd->add_option("--duration", a->duration_s, "simulated duration of every run [s] (default: the scenario's)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--robots", a->robots, "number of robots of every run (default: the scenario's)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--jobs,-j", a->jobs, "runs at once (processes)")->capture_default_str()->check(CLI::PositiveNumber);
  cmd->add_option("--combinations", a->combinations,
                  "module combinations, ',' between them, '+' inside one (default: the paper's seven)")
      ->capture_default_str();
  cmd->add_option("--out", a->out, "output directory (runs/<scenario>/<combination>/seed<k>/, ablation.md, ablation.csv)")
      ->required();
  cmd->add_flag("--log", a->log, "keep each run's events.log (default: --no-log; the log hash is computed anyway)");
  cmd->add_flag("--emit-jobs", a->emit_jobs,
                "print one self-contained 'mrnav run ...' command per unfinished run (for GNU parallel or a SLURM "
                "array) and write nothing; then 'mrnav merge DIR'");
  cmd->add_option("--program", a->program, "with --emit-jobs: path of the mrnav program in the commands "
                                           "(default: this program's absolute path)");
  cmd->add_flag("--quiet", a->quiet, "no progress lines (failures and the final line are still printed)");
  return {cmd, [a] { return ablation_command(*a); }};
}

}  // namespace mrnav::cli
