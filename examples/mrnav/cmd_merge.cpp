// mrnav merge DIR... [--out DIR]: ablation.md and ablation.csv from the summary.json files found
// under the given directories (e.g. written by the jobs of `mrnav ablation --emit-jobs`).
#include <algorithm>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "ablation_common.hpp"
#include "batch.hpp"
#include "commands.hpp"
#include "output_files.hpp"

namespace mrnav::cli {

namespace {

namespace fs = std::filesystem;
using namespace mrnav::cli::ablation;
using nlohmann::json;

struct MergeArgs {
  std::vector<std::string> dirs;
  std::string out;
};

int merge_command(const MergeArgs& a) {
  std::vector<fs::path> files;
  for (const auto& d : a.dirs) {
    if (!fs::is_directory(d)) throw std::invalid_argument("merge: '" + d + "' is not a directory");
    for (auto it = fs::recursive_directory_iterator(d, fs::directory_options::skip_permission_denied);
         it != fs::recursive_directory_iterator(); ++it)
      if (it->is_regular_file() && it->path().filename() == "summary.json") files.push_back(it->path());
  }
  std::sort(files.begin(), files.end());
  std::vector<RunRecord> records;
  std::map<std::tuple<std::string, std::string, std::uint64_t>, std::pair<std::size_t, fs::path>> seen;
  int duplicates = 0, unreadable = 0;
  for (const auto& f : files) {
    std::string why;
    const auto s = read_summary(f.string(), &why);
    if (!s) {
      std::cerr << "merge: skipping " << f.string() << ": " << why << "\n";
      ++unreadable;
      continue;
    }
    RunRecord r;
    try {
      r = record_from_summary(*s);
    } catch (const std::exception& e) {
      std::cerr << "merge: skipping " << f.string() << ": " << e.what() << "\n";
      ++unreadable;
      continue;
    }
    const auto key = std::make_tuple(r.scenario, r.modules.to_string(), r.seed);
    const auto it = seen.find(key);
    if (it != seen.end()) {
      const json& o = records[it->second.first].summary;
      if (o["log_hash"] == r.summary["log_hash"] && o["sim_time_s"] == r.summary["sim_time_s"] &&
          o["robots"] == r.summary["robots"]) {
        ++duplicates;
        continue;
      }
      std::cerr << "merge: " << it->second.second.string() << " and " << f.string() << " are both "
                << run_label(r) << " but differ (log_hash, duration or robots); merge them separately\n";
      return 2;
    }
    seen.emplace(key, std::make_pair(records.size(), f));
    records.push_back(std::move(r));
  }
  if (records.empty()) {
    std::cerr << "merge: no complete run summary (summary.json) found under the given directories\n";
    return 2;
  }
  const fs::path out = a.out.empty() ? fs::path(a.dirs.front()) : fs::path(a.out);
  require_writable_dir(out.string(), "--out");
  write_reports(out.string(), records);
  std::cerr << "merge: " << records.size() << " run(s) from " << files.size() << " summary file(s)";
  if (duplicates) std::cerr << " (" << duplicates << " identical duplicate(s) ignored)";
  if (unreadable) std::cerr << " (" << unreadable << " unreadable skipped)";
  std::cerr << "; wrote " << (out / "ablation.md").string() << " and " << (out / "ablation.csv").string() << "\n";
  return 0;
}

}  // namespace

Command add_merge_command(CLI::App& app) {
  auto m = std::make_shared<MergeArgs>();
  CLI::App* merge = app.add_subcommand(
      "merge", "build ablation.md and ablation.csv from the summary.json files under DIR... (e.g. written by the "
               "jobs of 'mrnav ablation --emit-jobs'); scenario, modules and seed are read from the summaries");
  merge->add_option("dirs", m->dirs, "directories searched recursively for summary.json")->required();
  merge->add_option("--out", m->out, "where to write ablation.md and ablation.csv (default: the first DIR)");
  return {merge, [m] { return merge_command(*m); }};
}

}  // namespace mrnav::cli
