// mrnav stress: the full stack on scenario variants drawn from documented ranges (sim/variants.hpp,
// docs/stress.md), in parallel processes and resumable like the ablation; a report with the
// failures first, each with the command that reproduces and renders it.
#include <filesystem>
#include <iostream>
#include <memory>
#include <sstream>
#include <thread>

#include "ablation_common.hpp"
#include "batch.hpp"
#include "commands.hpp"
#include "output_files.hpp"
#include "mrnav/sim/config.hpp"
#include "mrnav/sim/variants.hpp"

namespace mrnav::cli {

namespace {

namespace fs = std::filesystem;
using namespace mrnav::cli::ablation;
using nlohmann::json;

struct StressArgs {
  std::uint64_t seed = 1;
  int count = 100;
  int first = 1;
  double duration_s = 300.0;
  int jobs = std::max(1u, std::thread::hardware_concurrency());
  std::string out;
  bool log = false;
  bool quiet = false;
};

struct Draw {
  sim::ScenarioParams scenario;
  std::string yaml_path;
};

std::vector<Draw> plan_draws(const StressArgs& a, const fs::path& out, std::vector<PlannedRun>& plan) {
  std::vector<Draw> draws;
  fs::create_directories(out / "variants");
  for (int k = a.first; k < a.first + a.count; ++k) {
    Draw d;
    d.scenario = sim::draw_variant(a.seed, k, a.duration_s);
    d.scenario.validate();
    d.yaml_path = (out / "variants" / (d.scenario.name + ".yaml")).string();
    const std::string yaml = sim::to_yaml(d.scenario, true) + "\n";
    write_file_atomic(d.yaml_path, yaml);
    PlannedRun p;
    p.record.scenario = d.scenario.name;
    p.record.modules = robot::Modules::parse(d.scenario.modules);
    p.record.seed = d.scenario.seed;
    p.record.duration_s = d.scenario.duration_s;
    p.record.robots = d.scenario.robots;
    p.args = {"run", d.yaml_path};
    p.run_dir = (out / "runs" / d.scenario.name).string();
    p.expected_yaml = yaml;
    plan.push_back(std::move(p));
    draws.push_back(std::move(d));
  }
  return draws;
}

double num(const json& j, const char* key) {
  const auto it = j.find(key);
  return it != j.end() && it->is_number() ? it->get<double>() : 0.0;
}

/// What went wrong in a finished run, one clause per failure ("" when it is clean).
std::string failures_of(const json& s) {
  std::ostringstream out;
  const json& c = s["collisions"];
  if (c.contains("first"))
    for (const json& e : c["first"]) {
      char buf[160];
      std::snprintf(buf, sizeof buf, "%s%s (robot %d, other %lld) at %.1f s", out.tellp() > 0 ? "; " : "",
                    e["kind"].get<std::string>().c_str(), e["robot"].get<int>(),
                    static_cast<long long>(e["other"].get<std::int64_t>()), e["t_s"].get<double>());
      out << buf;
    }
  const int episodes = static_cast<int>(num(c, "episodes"));
  if (c.contains("first") && episodes > static_cast<int>(c["first"].size()))
    out << "; " << episodes - static_cast<int>(c["first"].size()) << " more episodes";
  if (s.contains("per_robot"))
    for (const json& r : s["per_robot"])
      if (r["deadlocked"].get<bool>()) {
        char buf[160];
        std::snprintf(buf, sizeof buf, "%srobot %d %s (%.0f s)", out.tellp() > 0 ? "; " : "", r["robot"].get<int>(),
                      r["starved"].get<bool>() ? "starved" : "deadlocked",
                      r["starved"].get<bool>() ? r["idle_s"].get<double>() : r["task_age_s"].get<double>());
        out << buf;
      }
  if (num(s, "tasks_abandoned") > 0) out << (out.tellp() > 0 ? "; " : "") << num(s, "tasks_abandoned") << " abandoned";
  return out.str();
}

std::string reproduce(const Draw& d, const fs::path& out) {
  const std::string dir = (out / "replay" / d.scenario.name).string();
  return "mrnav run " + shell_quote(d.yaml_path) + " --out " + shell_quote(dir) + " && mrnav render " + shell_quote(dir);
}

std::string render_report(const StressArgs& a, const std::vector<Draw>& draws, const std::vector<PlannedRun>& plan,
                          const fs::path& out) {
  std::ostringstream md, fails, all;
  int clean = 0, ran = 0;
  for (std::size_t i = 0; i < plan.size(); ++i) {
    const Draw& d = draws[i];
    const RunRecord& r = plan[i].record;
    const std::string what = sim::describe_variant(d.scenario);
    if (r.status != RunStatus::Ok) {
      fails << "| " << d.scenario.name << " | " << what << " | run failed (see " << plan[i].run_dir
            << "/run.stderr) | `" << reproduce(d, out) << "` |\n";
      continue;
    }
    ++ran;
    const json& s = r.summary;
    const bool ok = s["clean"].get<bool>();
    clean += ok ? 1 : 0;
    if (!ok) fails << "| " << d.scenario.name << " | " << what << " | " << failures_of(s) << " | `" << reproduce(d, out) << "` |\n";
    char row[256];
    std::snprintf(row, sizeof row, "| %s | %s | %d / %d | %d | %d | %.3f | %s |\n", d.scenario.name.c_str(), what.c_str(),
                  static_cast<int>(num(s, "tasks_completed")), static_cast<int>(num(s, "tasks")),
                  static_cast<int>(num(s["collisions"], "episodes")), static_cast<int>(num(s, "robots_deadlocked")),
                  num(s, "min_clearance_m"), ok ? "clean" : "**failed**");
    all << row;
  }
  md << "# Stress batch: seed " << a.seed << ", draws " << a.first << "-" << a.first + a.count - 1 << ", "
     << format_double(a.duration_s) << " s each\n\n"
     << "The full stack with every robot parameter at its default, on variants drawn from the ranges in\n"
     << "docs/stress.md. Clean: no collision episode of any kind, no deadlocked robot, no abandoned task.\n\n"
     << "**" << clean << " of " << plan.size() << " clean** (" << ran << " ran to the end).\n\n"
     << "## Failures\n\n";
  if (fails.tellp() > 0)
    md << "| draw | variant | what failed | reproduce and render |\n|---|---|---|---|\n" << fails.str();
  else
    md << "None.\n";
  md << "\n## Every draw\n\n| draw | variant | completed / tasks | episodes | deadlocked | min clearance [m] | |\n"
     << "|---|---|---|---|---|---|---|\n"
     << all.str();
  return md.str();
}

int stress_command(const StressArgs& a) {
  if (a.count < 1) throw std::invalid_argument("--count: expected a number >= 1");
  const fs::path out = fs::absolute(a.out).lexically_normal();
  std::vector<PlannedRun> plan;
  const std::vector<Draw> draws = plan_draws(a, out, plan);
  const int skipped = mark_done(plan, "stress");
  std::cerr << "stress: " << plan.size() << " draw(s) of batch seed " << a.seed << "; skipped " << skipped
            << " already finished; running " << plan.size() - static_cast<std::size_t>(skipped) << " with up to " << a.jobs
            << " at once\n";
  const BatchResult r = run_batch(plan, "stress", a.jobs, a.log, a.quiet);
  if (r.signal != 0) {
    std::cerr << "stress: interrupted (signal " << r.signal << "); the finished runs are kept: run the same command "
              << "again to resume\n";
    return 128 + r.signal;
  }
  std::vector<RunRecord> records;
  for (const auto& p : plan) records.push_back(p.record);
  write_file_atomic((out / "stress.md").string(), render_report(a, draws, plan, out));
  write_file_atomic((out / "stress.csv").string(), render_csv(records));
  int clean = 0;
  for (const auto& p : plan)
    if (p.record.status == RunStatus::Ok && p.record.summary["clean"].get<bool>()) ++clean;
  std::cerr << "stress: " << clean << " of " << plan.size() << " draw(s) clean, " << r.failed
            << " run(s) failed; wrote " << (out / "stress.md").string() << " and " << (out / "stress.csv").string()
            << "\n";
  return r.failed > 0 ? 1 : 0;
}

}  // namespace

Command add_stress_command(CLI::App& app) {
  auto a = std::make_shared<StressArgs>();
  CLI::App* cmd = app.add_subcommand(
      "stress",
      "the full stack on COUNT scenario variants drawn from documented ranges (worlds, teams, vehicles, sensing "
      "noise, lossy channels; docs/stress.md), in parallel processes; writes DIR/stress.md (failures first, each "
      "with the command that reproduces it) and DIR/stress.csv; resumes like 'ablation'. Exit 1 if a run failed "
      "to run (an unclean run is a result, not a failure of the command)");
  cmd->add_option("--seed", a->seed, "batch seed: the same seed draws the same variants")->required();
  cmd->add_option("--count", a->count, "number of variants")->capture_default_str()->check(CLI::PositiveNumber);
  cmd->add_option("--first", a->first, "index of the first variant (variants are numbered from 1)")
      ->capture_default_str()->check(CLI::PositiveNumber);
  cmd->add_option("--duration", a->duration_s, "simulated duration of every run [s]")
      ->capture_default_str()->check(CLI::PositiveNumber);
  cmd->add_option("--jobs,-j", a->jobs, "runs at once (processes)")->capture_default_str()->check(CLI::PositiveNumber);
  cmd->add_option("--out", a->out, "output directory (variants/, runs/, stress.md, stress.csv)")->required();
  cmd->add_flag("--log", a->log, "keep each run's events.log (default: --no-log; the log hash is computed anyway)");
  cmd->add_flag("--quiet", a->quiet, "no progress lines (failures and the final line are still printed)");
  return {cmd, [a] { return stress_command(*a); }};
}

}  // namespace mrnav::cli
