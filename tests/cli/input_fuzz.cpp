// The input fuzz test of the mrnav program: no input crashes it, hangs it or eats the machine.
//
//   mrnav_input_fuzz --mrnav build/bin/mrnav --source . [--seed 1] [--mutations N] [--damaged-dirs N]
//                    [--run-every K] [--jobs 2] [--case I] [--work DIR] [--keep]
//
// Three parts, every case a child process under a time and a memory bound (input_fuzz_process.cpp):
//  1. the hand-written nasty files of tests/cli/fuzz_corpus/ through `check` and a short `run`;
//  2. N seeded mutations of the shipped scenarios (input_fuzz_mutate.cpp) through `check`, and
//     each (every K-th) through a short `run`, which must agree with it;
//  3. damaged run directories given to render, replay, plot and merge, and bad command lines
//     (input_fuzz_commands.cpp); runs killed at moments from 20 ms on, whose directories merge
//     and render must read as finished or unfinished, never as a broken result.
// Each case must exit with status 0 or 2, a 2 with a message (naming the scenario file, for
// scenarios), never a signal, within the bounds. Prints the counts, the exit-status histogram and
// the slowest case; a failing case is printed with the seed and index that re-create it (--case)
// and its file is kept.
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "input_fuzz.hpp"
#include "support/volume.hpp"

namespace fs = std::filesystem;
using mrnav::Rng;
using namespace mrnav::fuzz;

namespace {

struct Options {
  std::string mrnav, source, work;
  std::uint64_t seed = 1;
  std::uint64_t mutations = mrnav::test::volume(300, 40);
  int damaged_dirs = static_cast<int>(mrnav::test::volume(16, 4));
  std::uint64_t run_every = 1;
  int jobs = 2;
  long only_case = -1;
  bool keep = false;  ///< keep the work directory (the cases' files) even when every case passed
  Bounds bounds;
  std::string run_duration = mrnav::test::kSanitized ? "0.1" : "0.3";
};

/// The limits every scenario command gets: far below the machine, so that an estimate that is too
/// low shows as a case past the bounds.
const std::vector<std::string> kLimits = {"--max-memory-gb", "1", "--max-slowdown", "20", "--max-startup-s", "5"};

struct Tally {
  std::map<std::string, std::map<int, int>> exits;  ///< part -> exit status -> cases (-1: no exit)
  std::map<std::string, int> cases;
  int failures = 0;
  double slowest_s = 0.0, peak_mb = 0.0;
  std::string slowest;
};

std::string read(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
}

/// Why an outcome fails the test, or "".
std::string verdict(const Case& c, const Outcome& o) {
  if (o.timed_out) return "no answer within " + std::to_string(o.wall_s) + " s";
  if (o.over_memory) return "above the memory bound (" + std::to_string(o.peak_rss_mb) + " MB)";
  if (o.signal != 0) return "killed by signal " + std::to_string(o.signal);
  if (o.exit_code != 0 && o.exit_code != 2) return "exit status " + std::to_string(o.exit_code);
  if (o.exit_code == 2 && o.stderr_text.find_first_not_of(" \n") == std::string::npos) return "exit 2 without a message";
  if (o.exit_code == 2 && !c.named_file.empty() && o.stderr_text.find(c.named_file) == std::string::npos)
    return "exit 2 without naming " + c.named_file;
  if (!c.forbidden.empty() && o.stderr_text.find(c.forbidden) != std::string::npos)
    return "'" + c.forbidden + "' in its output";
  return "";
}

void record(Tally& t, const std::string& part, const Case& c, const Outcome& o, const std::string& extra_failure = "") {
  ++t.cases[part];
  ++t.exits[part][o.exit_code];
  t.peak_mb = std::max(t.peak_mb, o.peak_rss_mb);
  if (o.wall_s > t.slowest_s) {
    t.slowest_s = o.wall_s;
    t.slowest = c.label;
  }
  std::string why = verdict(c, o);
  if (why.empty()) why = extra_failure;
  if (why.empty()) return;
  ++t.failures;
  std::cout << "FAIL " << why << ": " << c.label << "\n  command:";
  for (const std::string& a : c.argv) std::cout << " " << a;
  std::cout << "\n  stderr: " << o.stderr_text.substr(0, 2000) << "\n";
}

std::vector<std::string> scenario_command(const Options& o, const std::string& verb, const std::string& file) {
  std::vector<std::string> argv = {o.mrnav, verb, file};
  if (verb == "run") argv.insert(argv.end(), {"--duration", o.run_duration, "--quiet", "--no-log"});
  argv.insert(argv.end(), kLimits.begin(), kLimits.end());
  return argv;
}

/// Check, then run (the cases marked in `try_run`): the run must refuse what the check refused and
/// take what it took.
void check_then_run(const Options& o, const std::string& part, std::vector<Case> checks,
                    const std::vector<bool>& try_run, Tally& t) {
  std::vector<Outcome> checked(checks.size());
  run_cases(checks, o.jobs, o.bounds, o.work, [&](std::size_t i, const Outcome& out) {
    checked[i] = out;
    record(t, part + " check", checks[i], out);
  });
  std::vector<Case> runs;
  std::vector<int> check_exit;
  for (std::size_t i = 0; i < checks.size(); ++i) {
    const int e = checked[i].exit_code;
    if ((e == 0 || e == 2) && try_run[i]) {
      Case r = checks[i];
      r.argv = scenario_command(o, "run", checks[i].named_file);
      runs.push_back(r);
      check_exit.push_back(e);
    }
  }
  run_cases(runs, o.jobs, o.bounds, o.work, [&](std::size_t i, const Outcome& out) {
    const bool disagree = (out.exit_code == 0 || out.exit_code == 2) && out.exit_code != check_exit[i];
    record(t, part + " run", runs[i], out,
           disagree ? "run exited " + std::to_string(out.exit_code) + " where check exited " + std::to_string(check_exit[i])
                    : "");
  });
}

std::string repeat(const std::string& s, int n) {
  std::string out;
  for (int i = 0; i < n; ++i) out += s;
  return out;
}

/// The nasty files too large to keep in the repository, made here.
std::vector<std::pair<std::string, std::string>> large_corpus() {
  std::string block, outages = "duration_s: 1\nrobots: 2\nchannel:\n  outages:\n",
                     goals = "robots: 1\nscript:\n  - start: [0, 0, 1]\n    goals:\n", unknown;
  for (int i = 0; i < 1000; ++i) block += std::string(2 * static_cast<std::size_t>(i), ' ') + "k" + std::to_string(i) + ":\n";
  for (int i = 0; i < 20000; ++i) outages += "    - {start_s: " + std::to_string(i) + ", end_s: " + std::to_string(i) + ".5}\n";
  for (int i = 0; i < 20000; ++i) goals += "      - [" + std::to_string(i % 10) + ", 1, 1]\n";
  for (int i = 0; i < 100000; ++i) unknown += "key" + std::to_string(i) + ": 1\n";
  return {{"deep_flow_nesting.yaml", "world: " + std::string(50000, '[') + std::string(50000, ']') + "\n"},
          {"deep_map_nesting.yaml", "world:\n  forest: " + repeat("{a: ", 20000) + "1" + std::string(20000, '}') + "\n"},
          {"deep_block_nesting.yaml", block},
          {"long_key.yaml", std::string(1000000, 'x') + ": 1\n"},
          {"long_string.yaml", "name: " + std::string(2000000, 'n') + "\n"},
          {"many_unknown_keys.yaml", unknown},
          {"many_outages.yaml", outages},
          {"many_goals.yaml", goals},
          {"oversized.yaml", "robots: 2\n" + repeat("# " + std::string(1022, 'c') + "\n", 20 * 1024)}};
}

void corpus_part(const Options& o, Tally& t) {
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(fs::path(o.source) / "tests/cli/fuzz_corpus")) files.push_back(e.path());
  std::sort(files.begin(), files.end());
  std::vector<Case> checks;
  for (const fs::path& f : files) {
    const std::string copy = (fs::path(o.work) / ("corpus_" + f.filename().string())).string();
    fs::copy_file(f, copy, fs::copy_options::overwrite_existing);
    checks.push_back({"corpus " + f.filename().string(), scenario_command(o, "check", copy), copy});
  }
  for (const auto& [name, text] : large_corpus()) {
    const std::string file = (fs::path(o.work) / ("corpus_" + name)).string();
    std::ofstream(file, std::ios::binary) << text;
    checks.push_back({"corpus " + name + " (made by the test)", scenario_command(o, "check", file), file});
  }
  check_then_run(o, "corpus", checks, std::vector<bool>(checks.size(), true), t);
}

void mutation_part(const Options& o, Tally& t) {
  std::vector<fs::path> shipped;
  for (const auto& e : fs::directory_iterator(fs::path(o.source) / "scenarios"))
    if (e.path().extension() == ".yaml") shipped.push_back(e.path());
  std::sort(shipped.begin(), shipped.end());
  std::vector<std::string> texts;
  for (const fs::path& p : shipped) texts.push_back(read(p));
  std::vector<Case> checks;
  std::vector<bool> try_run;
  const Rng root(o.seed);
  for (std::uint64_t i = 0; i < o.mutations; ++i) {
    if (o.only_case >= 0 && i != static_cast<std::uint64_t>(o.only_case)) continue;
    Rng rng = root.stream("mutation", i);
    const std::size_t s = static_cast<std::size_t>(rng.uniform_int(0, static_cast<std::int64_t>(shipped.size()) - 1));
    const Mutant m = mutate_scenario(texts[s], rng);
    const std::string file = (fs::path(o.work) / ("mutation_" + std::to_string(i) + ".yaml")).string();
    std::ofstream(file, std::ios::binary) << m.text;
    const std::string label = "seed " + std::to_string(o.seed) + " case " + std::to_string(i) + ": " +
                              shipped[s].filename().string() + ": " + m.description;
    checks.push_back({label, scenario_command(o, "check", file), file});
    try_run.push_back(i % o.run_every == 0);
  }
  check_then_run(o, "mutation", checks, try_run, t);
}

/// Runs killed at moments from 20 ms to 2.6 s: the directory holds a complete summary or none (merge
/// finds nothing broken to skip), and render reads what is there.
void killed_part(const Options& o, const std::string& tiny, Tally& t) {
  std::vector<Case> runs, readers;
  for (int k = 0; k < 8; ++k) {
    const std::string dir = (fs::path(o.work) / ("killed" + std::to_string(k))).string();
    runs.push_back({"killed run " + std::to_string(k), {o.mrnav, "run", tiny, "--duration", "3", "--quiet", "--out", dir}, ""});
    const std::string label = "a run killed after " + std::to_string(20 << k) + " ms (" + dir + ")";
    readers.push_back({"merge of " + label, {o.mrnav, "merge", dir, "--out", dir + "_merge"}, "", "skipping"});
    readers.push_back({"render of " + label, {o.mrnav, "render", dir, "--out", dir + ".png"}, ""});
  }
  for (std::size_t k = 0; k < runs.size(); ++k) {
    Bounds kill_at = o.bounds;
    kill_at.time_s = 0.02 * static_cast<double>(1 << k);
    run_cases({runs[k]}, 1, kill_at, o.work, [](std::size_t, const Outcome&) {});
  }
  run_cases(readers, o.jobs, o.bounds, o.work, [&](std::size_t i, const Outcome& out) { record(t, "killed runs", readers[i], out); });
}

void command_part(const Options& o, Tally& t) {
  const std::string tiny = (fs::path(o.work) / "tiny.yaml").string();
  std::ofstream(tiny) << "name: tiny\nduration_s: 0.5\nrobots: 2\nworld:\n  workspace_min: [-8, -8, 0]\n"
                         "  workspace_max: [8, 8, 4]\n  forest: {num_pillars: 8}\n  dynamic: {count: 4}\n";
  const std::string base = (fs::path(o.work) / "base_run").string();
  const Case make_base{"the base run", {o.mrnav, "run", tiny, "--duration", "2", "--quiet", "--out", base}, tiny};
  bool made = false;
  run_cases({make_base}, 1, o.bounds, o.work, [&](std::size_t, const Outcome& out) {
    record(t, "commands", make_base, out);
    made = out.exit_code == 0;
  });
  if (!made) return;
  Rng rng = Rng(o.seed).stream("commands");
  const std::vector<Case> cases = command_cases({o.mrnav, base, o.work}, tiny, rng, o.damaged_dirs);
  run_cases(cases, o.jobs, o.bounds, o.work, [&](std::size_t i, const Outcome& out) { record(t, "commands", cases[i], out); });
  killed_part(o, tiny, t);
}

Options parse(int argc, char** argv) {
  Options o;
  if (mrnav::test::kSanitized) {
    o.bounds = Bounds{90.0, 3072.0, 0.0};
  } else {
    o.bounds = Bounds{20.0, 1536.0, 6144.0};
  }
  for (int i = 1; i < argc; i += 2) {
    const std::string k = argv[i];
    if (k == "--keep") {
      o.keep = true;
      --i;
      continue;
    }
    if (i + 1 >= argc) throw std::invalid_argument(k + " needs a value");
    const std::string v = argv[i + 1];
    if (k == "--mrnav") o.mrnav = fs::absolute(v).string();
    else if (k == "--source") o.source = v;
    else if (k == "--work") o.work = v;
    else if (k == "--seed") o.seed = std::stoull(v);
    else if (k == "--mutations") o.mutations = std::stoull(v);
    else if (k == "--damaged-dirs") o.damaged_dirs = std::stoi(v);
    else if (k == "--run-every") o.run_every = std::max<std::uint64_t>(1, std::stoull(v));
    else if (k == "--jobs") o.jobs = std::stoi(v);
    else if (k == "--case") o.only_case = std::stol(v);
    else throw std::invalid_argument("unknown option " + k);
  }
  if (o.mrnav.empty() || o.source.empty()) throw std::invalid_argument("--mrnav and --source are required");
  if (o.work.empty()) o.work = (fs::temp_directory_path() / ("mrnav_input_fuzz." + std::to_string(::getpid()))).string();
  fs::remove_all(o.work);
  fs::create_directories(o.work);
  return o;
}

void report(const Options& o, const Tally& t) {
  std::cout << "\ninput fuzz, seed " << o.seed << ", bounds " << o.bounds.time_s << " s and " << o.bounds.memory_mb
            << " MB per case:\n";
  int total = 0;
  for (const auto& [part, n] : t.cases) {
    total += n;
    std::cout << "  " << part << ": " << n << " cases, exit status";
    for (const auto& [code, k] : t.exits.at(part)) std::cout << " " << (code < 0 ? "none" : std::to_string(code)) << ": " << k;
    std::cout << "\n";
  }
  std::cout << "  " << total << " cases, " << t.failures << " failed; slowest " << t.slowest_s << " s (" << t.slowest
            << "); largest peak RSS " << t.peak_mb << " MB\n";
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  try {
    o = parse(argc, argv);
  } catch (const std::exception& e) {
    std::cerr << "mrnav_input_fuzz: " << e.what() << "\n";
    return 2;
  }
  Tally t;
  if (o.only_case < 0) corpus_part(o, t);
  mutation_part(o, t);
  if (o.only_case < 0) command_part(o, t);
  report(o, t);
  if (t.failures == 0 && !o.keep) fs::remove_all(o.work);
  else std::cout << "inputs of the failed cases are in " << o.work << "\n";
  return t.failures == 0 ? 0 : 1;
}
