// The input fuzz test of the mrnav program (tests/cli/input_fuzz.cpp): seeded mutations of the
// shipped scenarios, a corpus of hand-written nasty files, damaged run directories and bad
// command lines, each run as a child process under a time and a memory bound. Every case must end
// with exit status 0 or 2 (2 with a message naming the file), never a signal, never past a bound.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "mrnav/core/rng.hpp"

namespace mrnav::fuzz {

/// One element of `v`, drawn uniformly.
template <class T>
const T& pick(const std::vector<T>& v, Rng& rng) {
  return v[static_cast<std::size_t>(rng.uniform_int(0, static_cast<std::int64_t>(v.size()) - 1))];
}

/// One invocation of the program under test.
struct Case {
  std::string label;              ///< how to reproduce it: "seed 1 case 17: forest_400.yaml: set world.maze..."
  std::vector<std::string> argv;  ///< argv[0] is the program
  std::string named_file;         ///< when set, exit status 2 must print this path (a located message)
  std::string forbidden = {};     ///< when set, standard error must not contain this
};

/// How a child ended.
struct Outcome {
  int exit_code = -1;       ///< exit status, or -1 when it did not exit
  int signal = 0;           ///< the signal that ended it (ours included: SIGKILL for a bound)
  bool timed_out = false;   ///< killed at the time bound
  bool over_memory = false; ///< killed at the memory bound
  double wall_s = 0.0;
  double peak_rss_mb = 0.0;
  std::string stderr_text;  ///< its standard error (the first 64 KiB)
};

struct Bounds {
  double time_s = 20.0;          ///< wall time per case
  double memory_mb = 1536.0;     ///< resident memory per case (polled, and the child's own peak)
  double address_space_mb = 0.0; ///< RLIMIT_AS of the child; 0: none (AddressSanitizer reserves terabytes)
};

/// Runs `cases` with up to `jobs` children at once; `done(index, outcome)` in completion order.
void run_cases(const std::vector<Case>& cases, int jobs, const Bounds& bounds, const std::string& scratch_dir,
               const std::function<void(std::size_t, const Outcome&)>& done);

// ---- generators ----------------------------------------------------------------------------------

/// A scenario file after `mutations` seeded edits (the text, and a description of the edits).
struct Mutant {
  std::string text;
  std::string description;
};
/// Mutates the YAML `text` of a scenario: values of every scenario key (from the parameter
/// structs' field lists) set to 0, negative, huge, tiny, NaN, infinite or values of another type;
/// keys deleted, repeated, misplaced, nested wrongly; scripted robots added; the text damaged.
Mutant mutate_scenario(const std::string& text, Rng& rng);

/// Paths of a finished run directory and a place for damaged copies of it.
struct RunDirs {
  std::string program;  ///< the mrnav binary
  std::string base;     ///< a run directory written by `mrnav run --out`
  std::string work;     ///< where to make damaged copies and outputs
};
/// The cases for the other commands' inputs: damaged events.log and summary.json given to render,
/// replay, plot and merge; bad flags and values of every command; missing or unwritable --out.
std::vector<Case> command_cases(const RunDirs& dirs, const std::string& scenario, Rng& rng, int damaged_dirs);

}  // namespace mrnav::fuzz
