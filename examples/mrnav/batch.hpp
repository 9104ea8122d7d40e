// Batches of `mrnav run` child processes, shared by the experiment commands (ablation, stress):
// which runs are already done (resumption), running the rest in parallel with progress lines, and
// reading their summaries. A run is done when its summary.json is complete, belongs to it, and the
// scenario.yaml beside it is the effective scenario that would run now.
#pragma once

#include <string>
#include <vector>

#include "ablation_common.hpp"

namespace mrnav::cli::ablation {

/// One run of a batch.
struct PlannedRun {
  RunRecord record;               ///< what it is (status and summary filled in when known)
  std::vector<std::string> args;  ///< `mrnav` arguments up to --out: "run", the scenario file, overrides
  std::string run_dir;            ///< absolute
  std::string expected_yaml;      ///< the scenario.yaml `mrnav run` writes for it
  bool done = false;              ///< a matching summary.json exists
};

/// Where the shipped scenario files are looked for, in order: ./scenarios, then next to the
/// program (build/bin/../../scenarios, <prefix>/bin/../scenarios, <prefix>/share/mrnav/scenarios).
std::vector<std::string> scenario_dirs();

/// "forest_400 LH+SH seed 2"
std::string run_label(const RunRecord& r);

/// Is the run in `p.run_dir` finished and the one asked for? Sets p.record.summary and status
/// when it is; otherwise `why` says what is wrong ("" when there is no summary at all).
bool check_done(PlannedRun& p, std::string* why);

/// The full command line of `p` for `program`.
std::vector<std::string> run_argv(const std::string& program, const PlannedRun& p, bool keep_log, int threads);

/// Marks the runs that are done (resumption); says on stderr why a run that has a summary.json
/// will run again. Returns how many are done.
int mark_done(std::vector<PlannedRun>& plan, const std::string& command);

struct BatchResult {
  int ok_now = 0, failed = 0, unavailable = 0;
  int signal = 0;  ///< the signal that interrupted the batch, or 0
};

/// Runs the runs not done with at most `jobs` at once (this very program, as its children),
/// printing a progress line per finished run to stderr (unless `quiet`; failures always),
/// prefixed by `command`. Records get status Ok (with their summary), Failed or Unavailable (a
/// module not in this build: the child exited kExitModuleUnavailable, commands.hpp).
BatchResult run_batch(std::vector<PlannedRun>& plan, const std::string& command, int jobs, bool keep_log, bool quiet);

}  // namespace mrnav::cli::ablation
