// Batches of `mrnav run` child processes (see batch.hpp).
#include "batch.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <set>
#include <sstream>

#include "commands.hpp"
#include "mrnav/sim/worker_pool.hpp"

namespace mrnav::cli::ablation {

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

/// Does summary `s` belong to run `want`? (scenario, modules, seed, duration, robots.)
bool summary_matches(const json& s, const RunRecord& want, std::string* why) {
  try {
    if (s["scenario"].get<std::string>() != want.scenario) {
      *why = "scenario '" + s["scenario"].get<std::string>() + "'";
      return false;
    }
    if (!(robot::Modules::parse(s["modules"].get<std::string>()) == want.modules)) {
      *why = "modules '" + s["modules"].get<std::string>() + "'";
      return false;
    }
    if (s["seed"].get<std::uint64_t>() != want.seed) {
      *why = "seed " + std::to_string(s["seed"].get<std::uint64_t>());
      return false;
    }
    // A benchmark run may end before its duration, when every robot is at its goal.
    const bool early = s.contains("benchmark") && s["benchmark"].value("stopped_early", false) &&
                       s["sim_time_s"].get<double>() <= want.duration_s + 1e-6;
    if (!early && std::abs(s["sim_time_s"].get<double>() - want.duration_s) > 1e-6) {
      *why = "duration " + format_double(s["sim_time_s"].get<double>()) + " s";
      return false;
    }
    if (s["robots"].get<int>() != want.robots) {
      *why = std::to_string(s["robots"].get<int>()) + " robots";
      return false;
    }
  } catch (const std::exception& e) {
    *why = e.what();
    return false;
  }
  return true;
}

std::string read_text(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

void remove_if_empty(const fs::path& p) {
  std::error_code ec;
  if (fs::is_directory(p, ec) && fs::is_empty(p, ec)) fs::remove(p, ec);
}

std::string failure_text(const JobResult& r, const std::string& why) {
  return r.spawn_failed  ? "could not be started"
         : r.signal      ? "was killed by signal " + std::to_string(r.signal)
         : r.exit_code == 0 ? "exited 0 but left no matching summary.json (" + why + ")"
                            : "exited with status " + std::to_string(r.exit_code);
}

}  // namespace

std::vector<std::string> scenario_dirs() {
  const fs::path exe_dir = fs::path(self_exe()).parent_path();
  return {(fs::current_path() / "scenarios").string(), (exe_dir.parent_path().parent_path() / "scenarios").string(),
          (exe_dir.parent_path() / "scenarios").string(),
          (exe_dir.parent_path() / "share" / "mrnav" / "scenarios").string()};
}

std::string run_label(const RunRecord& r) {
  return r.scenario + " " + r.modules.label() + " seed " + std::to_string(r.seed);
}

bool check_done(PlannedRun& p, std::string* why) {
  const fs::path dir(p.run_dir);
  if (!fs::exists(dir / "summary.json")) {
    *why = "";
    return false;
  }
  std::string parse_why;
  const auto s = read_summary((dir / "summary.json").string(), &parse_why);
  if (!s) {
    *why = "summary.json is not a complete summary (" + parse_why + ")";
    return false;
  }
  std::string match_why;
  if (!summary_matches(*s, p.record, &match_why)) {
    *why = "summary.json is for another run (" + match_why + ")";
    return false;
  }
  if (fs::exists(dir / "scenario.yaml") && read_text(dir / "scenario.yaml") != p.expected_yaml) {
    *why = "the scenario changed since it ran (scenario.yaml differs)";
    return false;
  }
  p.record.summary = *s;
  p.record.status = RunStatus::Ok;
  return true;
}

std::vector<std::string> run_argv(const std::string& program, const PlannedRun& p, bool keep_log, int threads) {
  std::vector<std::string> argv = {program};
  argv.insert(argv.end(), p.args.begin(), p.args.end());
  argv.push_back("--threads");
  argv.push_back(std::to_string(threads));
  argv.push_back("--out");
  argv.push_back(p.run_dir);
  argv.push_back("--quiet");
  if (!keep_log) argv.push_back("--no-log");
  return argv;
}

int mark_done(std::vector<PlannedRun>& plan, const std::string& command) {
  int done = 0;
  for (PlannedRun& p : plan) {
    std::string why;
    p.done = check_done(p, &why);
    if (p.done) {
      ++done;
      continue;
    }
    if (!why.empty()) std::cerr << command << ": " << run_label(p.record) << ": " << why << "; running it again\n";
    p.record.status = RunStatus::Failed;  // until its summary is there
  }
  return done;
}

BatchResult run_batch(std::vector<PlannedRun>& plan, const std::string& command, int jobs, bool keep_log,
                      bool quiet) {
  using Clock = std::chrono::steady_clock;
  std::vector<std::size_t> todo;
  for (std::size_t i = 0; i < plan.size(); ++i)
    if (!plan[i].done) todo.push_back(i);
  const int skipped = static_cast<int>(plan.size() - todo.size());
  std::vector<Job> pool_jobs;
  // The cores are shared among the runs at once: a run gets its share as threads.
  const int threads = std::max(1, sim::WorkerPool::hardware_threads() / std::max(1, jobs));
  for (const std::size_t i : todo) {
    const fs::path dir(plan[i].run_dir);
    fs::create_directories(dir);
    std::error_code ec;
    fs::remove(dir / "summary.json", ec);  // a stale summary must not survive a failed re-run
    // This very program (/proc/self/exe stays valid if the file is rebuilt meanwhile), named as itself.
    pool_jobs.push_back({run_argv(self_exe(), plan[i], keep_log, threads), (dir / "run.stderr").string(), "/proc/self/exe"});
  }

  const auto start = Clock::now();
  BatchResult out;
  int finished = 0;
  std::set<std::string> unavailable_combos;
  std::vector<bool> reaped(todo.size(), false);
  out.signal = run_pool(pool_jobs, jobs, [&](std::size_t j, const JobResult& r) {
    PlannedRun& p = plan[todo[j]];
    const fs::path dir(p.run_dir);
    const std::string err_path = (dir / "run.stderr").string();
    if (r.interrupted) return;
    reaped[j] = true;
    ++finished;
    std::string state;
    const std::string err_text = read_text(err_path);
    std::string why;
    if (r.exit_code == 0 && check_done(p, &why)) {
      ++out.ok_now;
      state = "ok";
    } else if (r.exit_code == kExitModuleUnavailable) {
      ++out.unavailable;
      p.record.status = RunStatus::Unavailable;
      unavailable_combos.insert(p.record.modules.to_string());
      state = "n/a";
    } else {
      ++out.failed;
      p.record.status = RunStatus::Failed;
      state = "FAILED";
      std::cerr << command << ": " << run_label(p.record) << " " << failure_text(r, why) << "; stderr (" << err_path
                << "), last lines:\n"
                << file_tail(err_path, 15);
    }
    if (r.exit_code == 0 || p.record.status == RunStatus::Unavailable) {
      std::error_code ec;
      if (p.record.status == RunStatus::Unavailable || err_text.empty()) fs::remove(err_path, ec);
      if (p.record.status == RunStatus::Unavailable) {  // leave no directory behind
        fs::remove(dir / "scenario.yaml", ec);
        remove_if_empty(dir);
        remove_if_empty(dir.parent_path());
      }
    }
    if (!quiet || state == "FAILED") {
      const double elapsed = std::chrono::duration<double>(Clock::now() - start).count();
      const int timed = out.ok_now + out.failed;
      int left = 0;  // runs not reaped yet, less those of a combination found not available
      for (std::size_t k = 0; k < todo.size(); ++k)
        if (!reaped[k] && !unavailable_combos.count(plan[todo[k]].record.modules.to_string())) ++left;
      char buf[512];
      std::snprintf(buf, sizeof buf, "[%d/%zu] %-6s %s (%.1f s) · elapsed %s · ETA %s\n", skipped + finished,
                    plan.size(), state.c_str(), run_label(p.record).c_str(), r.wall_s, format_duration(elapsed).c_str(),
                    timed > 0 ? format_duration(elapsed / timed * left).c_str() : "?");
      std::cerr << buf;
    }
  });
  return out;
}

}  // namespace mrnav::cli::ablation
