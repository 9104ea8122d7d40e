// Shared pieces of the experiment commands (the paper's "Evaluation" section): run records
// read from summary.json files, the ablation tables (Markdown, the paper's Tables I-IV) and the CSV,
// the process pool that runs `mrnav run` jobs, and small parsing and formatting helpers.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "mrnav/robot/modules.hpp"

namespace mrnav::cli::ablation {

// ---- vocabulary ----------------------------------------------------------------------------------

/// The paper's seven module combinations, in the row order of its tables.
const std::vector<robot::Modules>& paper_combinations();
/// The paper's four environments (scenario names), in the order of its Tables I-IV.
const std::vector<std::string>& paper_scenarios();
/// Row rank of a combination: "none" first, then the paper's order.
int combination_rank(const robot::Modules& m);
/// Directory name of a combination: "lh+mh+sh", "sh", "none".
std::string combination_dir(const robot::Modules& m);
/// A scenario name made safe as a directory name (characters other than [A-Za-z0-9._-] become '_').
std::string safe_dir_name(const std::string& name);

/// "1,2,3", "1-5" or a mix ("1,4-6"); no duplicates. @throws std::invalid_argument.
std::vector<std::uint64_t> parse_seeds(const std::string& text);
/// "SH,LH+SH,lh+mh+sh": combinations separated by ',', modules inside one joined by '+'; no
/// duplicates. @throws std::invalid_argument.
std::vector<robot::Modules> parse_combinations(const std::string& text);

/// Shortest text that reads back as exactly `v` ("300", "0.1").
std::string format_double(double v);
/// `word` quoted for a POSIX shell when it needs it.
std::string shell_quote(const std::string& word);
/// The last `lines` lines of a text file ("" if unreadable).
std::string file_tail(const std::string& path, int lines);
/// "1h02m", "3m05s", "12s".
std::string format_duration(double s);

// ---- run records and reports ---------------------------------------------------------------------

enum class RunStatus { Ok, Failed, Unavailable };

/// One run of the study: which one it is and, when it finished, its summary.json.
struct RunRecord {
  std::string scenario;  ///< scenario name (the summary's "scenario")
  robot::Modules modules;
  std::uint64_t seed = 0;
  double duration_s = 0;  ///< requested, or the summary's sim_time_s
  int robots = 0;         ///< requested, or the summary's robots
  RunStatus status = RunStatus::Ok;
  nlohmann::json summary;  ///< the parsed summary.json when status is Ok
};

/// Parses summary.json text; nullopt (with `why` set) if it is not a complete run summary: every
/// key the reports read present, of its type and in its range (counts non-negative integers, no
/// more deadlocked robots than robots, ...). Every command that counts run results (ablation,
/// merge, stress) reads summaries through this, so a broken one is named, never counted.
std::optional<nlohmann::json> parse_summary(const std::string& text, std::string* why = nullptr);
/// Reads and parses a summary.json file; nullopt (with `why`) if missing, not a regular file, far
/// larger than a summary, or not a complete summary.
std::optional<nlohmann::json> read_summary(const std::string& path, std::string* why = nullptr);
/// A record made from a parsed summary (scenario, modules, seed, duration, robots read from it).
/// @throws std::invalid_argument when its modules text does not parse.
RunRecord record_from_summary(const nlohmann::json& summary);

/// Table order: scenarios (paper order, then by name), combinations (paper order), seeds ascending.
bool record_less(const RunRecord& a, const RunRecord& b);
/// Sorts records into table order: scenarios (paper order, then by name), combinations (paper
/// order), seeds ascending.
void sort_records(std::vector<RunRecord>& records);
/// ablation.md: one table per scenario in the paper's format, fractions summed over seeds.
std::string render_markdown(std::vector<RunRecord> records);
/// ablation.csv: one row per run; the last three columns (wall_time_s, real_time_factor,
/// peak_rss_mb) are the only ones that depend on the machine.
std::string render_csv(std::vector<RunRecord> records);
/// Writes DIR/ablation.md and DIR/ablation.csv of `records` (atomically; `out` created if missing).
void write_reports(const std::string& out, const std::vector<RunRecord>& records);
/// `s` as one CSV field: quoted (quotes doubled) when it holds a comma, quote or line break.
std::string csv_field(const std::string& s);
/// Number of CSV columns and of trailing machine-dependent ones.
int csv_columns();
constexpr int kCsvMachineColumns = 5;

// ---- process pool --------------------------------------------------------------------------------

/// One child process: `path` (or `argv[0]` when empty) is executed (execv) with `argv`, stdout to
/// /dev/null and stderr to `stderr_path`.
struct Job {
  std::vector<std::string> argv;
  std::string stderr_path;
  std::string path;
};
struct JobResult {
  int exit_code = -1;   ///< exit status, or -1 when killed by a signal
  int signal = 0;       ///< the signal that ended it, or 0
  double wall_s = 0;    ///< wall time from spawn to exit
  bool spawn_failed = false;
  bool interrupted = false;  ///< it ended after this process was told to stop (SIGINT, ...)
};

/// Runs `jobs` with at most `max_parallel` children at once, calling `on_done(index, result)` in
/// completion order. SIGINT, SIGTERM and SIGHUP are forwarded to the running children (which then
/// end), no further job is started, and the signal number is returned; otherwise 0. Children
/// also get SIGKILL if this process dies (PR_SET_PDEATHSIG), so no orphan keeps writing.
int run_pool(const std::vector<Job>& jobs, int max_parallel,
             const std::function<void(std::size_t, const JobResult&)>& on_done);

/// Absolute path of the running program (/proc/self/exe resolved).
std::string self_exe();

}  // namespace mrnav::cli::ablation
