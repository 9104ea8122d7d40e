// Run records from summary.json files and the ablation report: the paper's Tables I-IV format
// (Modules | Deadl. R. | Coll. R. | Comp. R. | Avg. N. Dur. [s]) in Markdown, and one CSV row per run.
#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string_view>

#include "ablation_common.hpp"
#include "output_files.hpp"

namespace mrnav::cli::ablation {

using nlohmann::json;
using robot::Modules;

// ---- vocabulary ----------------------------------------------------------------------------------

const std::vector<Modules>& paper_combinations() {
  static const std::vector<Modules> c = {
      {false, false, true},  // SH
      {false, true, false},  // MH
      {true, false, false},  // LH
      {false, true, true},   // MH+SH
      {true, false, true},   // LH+SH
      {true, true, false},   // LH+MH
      {true, true, true},    // LH+MH+SH
  };
  return c;
}

const std::vector<std::string>& paper_scenarios() {
  static const std::vector<std::string> s = {"forest_400", "forest_0", "maze_200", "maze_0"};
  return s;
}

int combination_rank(const Modules& m) {
  const auto& c = paper_combinations();
  for (std::size_t i = 0; i < c.size(); ++i)
    if (c[i] == m) return static_cast<int>(i) + 1;
  return 0;  // none
}

std::string combination_dir(const Modules& m) {
  std::string s = m.to_string();
  std::replace(s.begin(), s.end(), ',', '+');
  return s;
}

std::string safe_dir_name(const std::string& name) {
  std::string s = name.empty() ? std::string("scenario") : name;
  for (auto& c : s)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '_' || c == '-')) c = '_';
  if (s == "." || s == "..") s = "_" + s;
  return s;
}

namespace {

std::vector<std::string> split(const std::string& text, char sep) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (true) {
    const std::size_t end = text.find(sep, start);
    out.push_back(text.substr(start, end == std::string::npos ? std::string::npos : end - start));
    if (end == std::string::npos) break;
    start = end + 1;
  }
  return out;
}

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t");
  return s.substr(b, e - b + 1);
}

std::uint64_t parse_u64(const std::string& word, const std::string& text) {
  std::uint64_t v = 0;
  const auto* end = word.data() + word.size();
  const auto r = std::from_chars(word.data(), end, v);
  if (word.empty() || r.ec != std::errc() || r.ptr != end)
    throw std::invalid_argument("--seeds: '" + word + "' in '" + text +
                                "' is not a seed; expected non-negative integers like '1,2,3' or '1-5'");
  return v;
}

}  // namespace

std::vector<std::uint64_t> parse_seeds(const std::string& text) {
  std::vector<std::uint64_t> seeds;
  std::set<std::uint64_t> seen;
  for (const auto& raw : split(text, ',')) {
    const std::string item = trim(raw);
    const auto dash = item.find('-');
    std::uint64_t lo, hi;
    if (dash == std::string::npos) {
      lo = hi = parse_u64(item, text);
    } else {
      lo = parse_u64(trim(item.substr(0, dash)), text);
      hi = parse_u64(trim(item.substr(dash + 1)), text);
      if (hi < lo) throw std::invalid_argument("--seeds: empty range '" + item + "' in '" + text + "'");
      if (hi - lo >= 100000) throw std::invalid_argument("--seeds: range '" + item + "' is too long");
    }
    for (std::uint64_t s = lo;; ++s) {
      if (!seen.insert(s).second)
        throw std::invalid_argument("--seeds: seed " + std::to_string(s) + " is given twice in '" + text + "'");
      seeds.push_back(s);
      if (s == hi) break;
    }
  }
  return seeds;
}

std::vector<Modules> parse_combinations(const std::string& text) {
  std::vector<Modules> out;
  for (const auto& raw : split(text, ',')) {
    const std::string item = trim(raw);
    if (item.empty())
      throw std::invalid_argument("--combinations: empty item in '" + text +
                                  "'; expected e.g. 'SH,LH+SH,LH+MH+SH' (modules joined by '+')");
    Modules m;
    try {
      m = Modules::parse(item);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument("--combinations: '" + item + "': " + e.what());
    }
    for (const auto& o : out)
      if (o == m) throw std::invalid_argument("--combinations: " + m.label() + " is given twice in '" + text + "'");
    out.push_back(m);
  }
  return out;
}

std::string format_double(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

std::string shell_quote(const std::string& word) {
  const bool plain = !word.empty() && std::all_of(word.begin(), word.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || std::string_view("_./,+=:@%-").find(c) != std::string_view::npos;
  });
  if (plain) return word;
  std::string q = "'";
  for (char c : word) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

std::string file_tail(const std::string& path, int lines) {
  std::ifstream f(path);
  std::deque<std::string> last;
  std::string line;
  while (std::getline(f, line)) {
    last.push_back(line);
    if (static_cast<int>(last.size()) > lines) last.pop_front();
  }
  std::string out;
  for (const auto& l : last) out += l + "\n";
  return out;
}

std::string format_duration(double s) {
  if (!(s >= 0) || !std::isfinite(s)) return "?";
  const long t = std::lround(s);
  char buf[64];
  if (t >= 3600) std::snprintf(buf, sizeof buf, "%ldh%02ldm", t / 3600, (t / 60) % 60);
  else if (t >= 60) std::snprintf(buf, sizeof buf, "%ldm%02lds", t / 60, t % 60);
  else std::snprintf(buf, sizeof buf, "%lds", t);
  return buf;
}

// ---- summaries (read and checked in ablation_summary.cpp) ---------------------------------------

RunRecord record_from_summary(const json& s) {
  RunRecord r;
  r.scenario = s["scenario"].get<std::string>();
  r.modules = Modules::parse(s["modules"].get<std::string>());
  r.seed = s["seed"].get<std::uint64_t>();
  r.duration_s = s["sim_time_s"].get<double>();
  r.robots = s["robots"].get<int>();
  r.status = RunStatus::Ok;
  r.summary = s;
  return r;
}

// ---- tables --------------------------------------------------------------------------------------

namespace {

int scenario_rank(const std::string& name) {
  const auto& p = paper_scenarios();
  const auto it = std::find(p.begin(), p.end(), name);
  return it == p.end() ? static_cast<int>(p.size()) : static_cast<int>(it - p.begin());
}

/// The paper's caption of a table, for its four environments.
std::string paper_caption(const std::string& name) {
  if (name == "forest_400") return "Table I: forest environment with 400 dynamic obstacles";
  if (name == "forest_0") return "Table II: forest environment with no dynamic obstacles";
  if (name == "maze_200") return "Table III: maze environment with 200 dynamic obstacles";
  if (name == "maze_0") return "Table IV: maze environment with no dynamic obstacles";
  return "";
}

long long get_int(const json& j, const char* key) {
  const auto it = j.find(key);
  return it != j.end() && it->is_number() ? it->get<long long>() : 0;
}

long long get_int(const json& j, const char* object, const char* key) {
  const auto it = j.find(object);
  return it != j.end() && it->is_object() ? get_int(*it, key) : 0;
}

/// One table row: the runs of one combination, summed over the seeds.
struct RowTotals {
  long long robots = 0, deadlocked = 0, tasks = 0, collided = 0, completed = 0, abandoned = 0, unfinished = 0;
  long long episodes = 0, ground = 0, boundary = 0, outside_tasks = 0;
  double duration_sum = 0;
  bool every_run_clean = true;

  void add(const json& s) {
    robots += get_int(s, "robots");
    deadlocked += get_int(s, "robots_deadlocked");
    tasks += get_int(s, "tasks");
    collided += get_int(s, "tasks_collided");
    abandoned += get_int(s, "tasks_abandoned");
    unfinished += get_int(s, "tasks_unfinished");
    const long long c = get_int(s, "tasks_completed");
    completed += c;
    const auto it = s.find("avg_navigation_duration_s");
    if (it != s.end() && it->is_number()) duration_sum += it->get<double>() * static_cast<double>(c);
    episodes += get_int(s, "collisions", "episodes");
    ground += get_int(s, "collisions", "ground");
    boundary += get_int(s, "collisions", "boundary");
    outside_tasks += get_int(s, "collisions", "outside_tasks");
    const auto clean = s.find("clean");
    every_run_clean = every_run_clean && clean != s.end() && clean->is_boolean() && clean->get<bool>();
  }
  /// The bold row: over the whole of every run, no collision episode of any kind (with or without
  /// a task), no deadlocked robot, no abandoned task.
  bool clean() const {
    return every_run_clean && episodes == 0 && deadlocked == 0 && abandoned == 0 && tasks > 0;
  }
  /// "0", or "5 (2 ground, 1 boundary; 1 without a task)".
  std::string episodes_cell() const {
    std::string detail;
    if (ground) detail += std::to_string(ground) + " ground";
    if (boundary) detail += (detail.empty() ? "" : ", ") + std::to_string(boundary) + " boundary";
    if (outside_tasks) detail += (detail.empty() ? "" : "; ") + std::to_string(outside_tasks) + " without a task";
    return std::to_string(episodes) + (detail.empty() ? "" : " (" + detail + ")");
  }
};

std::string join_seeds(const std::vector<std::uint64_t>& seeds) {
  std::string s;
  for (std::size_t i = 0; i < seeds.size(); ++i) s += (i ? ", " : "") + std::to_string(seeds[i]);
  return s;
}

std::string fraction(long long a, long long b) { return std::to_string(a) + "/" + std::to_string(b); }

}  // namespace

bool record_less(const RunRecord& a, const RunRecord& b) {
  const int sa = scenario_rank(a.scenario), sb = scenario_rank(b.scenario);
  if (sa != sb) return sa < sb;
  if (a.scenario != b.scenario) return a.scenario < b.scenario;
  const int ca = combination_rank(a.modules), cb = combination_rank(b.modules);
  if (ca != cb) return ca < cb;
  return a.seed < b.seed;
}

void sort_records(std::vector<RunRecord>& records) { std::stable_sort(records.begin(), records.end(), record_less); }

std::string render_markdown(std::vector<RunRecord> records) {
  sort_records(records);
  std::string md =
      "# Ablation study\n\n"
      "One table per environment in the format of the paper's Tables I-IV; fractions are summed over the\n"
      "seeds. **Deadl. R.**: robots deadlocked at the end of the run (a task older than the deadlock\n"
      "threshold, or no task for that long) / robots. **Coll. R.**: tasks during which the robot had a\n"
      "collision episode of any kind (the ground and the workspace faces included), reached or not /\n"
      "tasks; **Comp. R.**: tasks reached without a collision / tasks; tasks = collided + completed +\n"
      "abandoned. **Avg. N. Dur.**: mean duration of all completed tasks of all seeds [s]. **Aband.**:\n"
      "tasks whose goal LH replaced before arrival (failures). **Unfin.**: tasks running at the end\n"
      "without a collision (not in the rates). **Episodes**: collision episodes of every kind over the\n"
      "whole run, with or without a task (a teammate contact once per pair). Bold: no collision\n"
      "episode, no deadlocked robot and no abandoned task in any seed. See docs/experiments.md.\n";

  std::size_t i = 0;
  while (i < records.size()) {
    std::size_t end = i;
    while (end < records.size() && records[end].scenario == records[i].scenario) ++end;
    const std::string& name = records[i].scenario;

    std::set<std::uint64_t> seed_set;
    std::set<double> durations;
    std::set<int> robots;
    for (std::size_t k = i; k < end; ++k) {
      seed_set.insert(records[k].seed);
      durations.insert(records[k].duration_s);
      robots.insert(records[k].robots);
    }
    const std::vector<std::uint64_t> seeds(seed_set.begin(), seed_set.end());
    const std::string caption = paper_caption(name);
    md += "\n## " + name + (caption.empty() ? "" : " (" + caption + ")") + "\n\n";
    md += std::string(seeds.size() == 1 ? "Seed " : "Seeds ") + join_seeds(seeds) + "; ";
    if (durations.size() == 1) {
      char buf[64];
      std::snprintf(buf, sizeof buf, "%g s simulated", *durations.begin());
      md += buf;
    } else {
      md += "durations differ between runs";
    }
    md += robots.size() == 1 ? "; " + std::to_string(*robots.begin()) + " robots per run.\n\n"
                             : "; robot counts differ between runs.\n\n";
    md += "| Modules | Deadl. R. | Coll. R. | Comp. R. | Avg. N. Dur. [s] | Aband. | Unfin. | Episodes |\n";
    md += "|---|---|---|---|---|---|---|---|\n";

    std::size_t r = i;
    while (r < end) {
      std::size_t rend = r;
      while (rend < end && records[rend].modules == records[r].modules) ++rend;
      RowTotals row;
      int ok = 0, unavailable = 0;
      std::vector<std::uint64_t> failed_seeds, have_seeds;
      for (std::size_t k = r; k < rend; ++k) {
        const RunRecord& rec = records[k];
        have_seeds.push_back(rec.seed);
        if (rec.status == RunStatus::Unavailable) {
          ++unavailable;
          continue;
        }
        if (rec.status == RunStatus::Failed) {
          failed_seeds.push_back(rec.seed);
          continue;
        }
        ++ok;
        row.add(rec.summary);
      }
      std::vector<std::uint64_t> missing;
      std::set_difference(seeds.begin(), seeds.end(), have_seeds.begin(), have_seeds.end(),
                          std::back_inserter(missing));
      const std::string label = records[r].modules.label();
      if (ok == 0) {
        const std::string why = unavailable > 0 && failed_seeds.empty() ? "n/a (module not available)" : "failed";
        md += "| " + label + " | " + why + " | n/a | n/a | n/a | n/a | n/a | n/a |\n";
      } else {
        const bool complete = failed_seeds.empty() && missing.empty() && unavailable == 0;
        std::string cell = complete && row.clean() ? "**" + label + "**" : label;
        if (!complete) {
          cell += " (" + std::to_string(ok) + " of " + std::to_string(seeds.size()) + " seeds";
          if (!failed_seeds.empty()) cell += "; failed: seed " + join_seeds(failed_seeds);
          if (!missing.empty()) cell += "; missing: seed " + join_seeds(missing);
          if (unavailable) cell += "; " + std::to_string(unavailable) + " not available";
          cell += ")";
        }
        char avg[64];
        if (row.completed > 0) std::snprintf(avg, sizeof avg, "%.2f", row.duration_sum / static_cast<double>(row.completed));
        else std::snprintf(avg, sizeof avg, "–");
        md += "| " + cell + " | " + fraction(row.deadlocked, row.robots) + " | " + fraction(row.collided, row.tasks) +
              " | " + fraction(row.completed, row.tasks) + " | " + avg + " | " + std::to_string(row.abandoned) + " | " +
              std::to_string(row.unfinished) + " | " + row.episodes_cell() + " |\n";
      }
      r = rend;
    }
    i = end;
  }
  if (records.empty()) md += "\nNo runs.\n";
  return md;
}

namespace {

/// A CSV column: name and JSON pointer into summary.json (empty pointer: computed).
struct Column {
  const char* name;
  const char* pointer;
};
const std::vector<Column>& columns() {
  static const std::vector<Column> c = {
      {"scenario", ""},
      {"combination", ""},
      {"modules", ""},
      {"seed", ""},
      {"status", ""},
      {"sim_time_s", "/sim_time_s"},
      {"robots", "/robots"},
      {"finished", "/finished"},
      {"clean", "/clean"},
      {"robots_deadlocked", "/robots_deadlocked"},
      {"robots_starved", "/robots_starved"},
      {"tasks", "/tasks"},
      {"tasks_collided", "/tasks_collided"},
      {"tasks_completed", "/tasks_completed"},
      {"tasks_abandoned", "/tasks_abandoned"},
      {"tasks_unfinished", "/tasks_unfinished"},
      {"tasks_collided_unfinished", "/tasks_collided_unfinished"},
      {"avg_navigation_duration_s", "/avg_navigation_duration_s"},
      {"collision_episodes", "/collisions/episodes"},
      {"collisions_static", "/collisions/static"},
      {"collisions_dynamic", "/collisions/dynamic"},
      {"collisions_teammate", "/collisions/teammate"},
      {"collisions_ground", "/collisions/ground"},
      {"collisions_boundary", "/collisions/boundary"},
      {"collisions_outside_tasks", "/collisions/outside_tasks"},
      {"collision_seconds_ground", "/collisions/seconds/ground"},
      {"collision_seconds_boundary", "/collisions/seconds/boundary"},
      {"min_clearance_m", "/min_clearance_m"},
      {"messages_sent", "/messages/sent"},
      {"messages_dropped", "/messages/dropped"},
      {"lh_tasks_assigned", "/lh/tasks_assigned"},
      {"lh_replans", "/lh/replans"},
      {"lh_replan_failures", "/lh/replan_failures"},
      {"lh_goals_changed", "/lh/goals_changed"},
      {"lh_plan_failures", "/lh/plan_failures"},
      {"deadlock_reports", "/lh/deadlock_reports"},
      {"sh_interventions", "/sh/interventions"},
      {"sh_infeasible", "/sh/infeasible"},
      {"mh_plans", "/mh/plans"},
      {"mh_failures", "/mh/failures"},
      {"mh_soft_used", "/mh/soft_used"},
      {"mh_longest_failure_streak_s", "/mh/longest_failure_streak_s"},
      {"log_lines", "/log_lines"},
      {"log_hash", "/log_hash"},
      // machine-dependent (kCsvMachineColumns): keep these last
      {"wall_time_s", "/wall_time_s"},
      {"real_time_factor", "/real_time_factor"},
      {"peak_rss_mb", "/peak_rss_mb"},
      {"mh_plan_ms_p50", "/timing/mh_plan_ms/p50"},
      {"mh_plan_ms_p99", "/timing/mh_plan_ms/p99"},
  };
  return c;
}

std::string json_scalar(const json& v) {
  if (v.is_string()) return v.get<std::string>();
  if (v.is_number_float()) return format_double(v.get<double>());
  if (v.is_null() || v.is_object() || v.is_array()) return "";
  return v.dump();
}

}  // namespace

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

int csv_columns() { return static_cast<int>(columns().size()); }

std::string render_csv(std::vector<RunRecord> records) {
  sort_records(records);
  std::string out;
  for (const auto& c : columns()) out += std::string(out.empty() ? "" : ",") + c.name;
  out += "\n";
  for (const auto& r : records) {
    std::string row;
    for (const auto& c : columns()) {
      std::string v;
      const std::string name = c.name;
      if (name == "scenario") v = r.scenario;
      else if (name == "combination") v = r.modules.label();
      else if (name == "modules") v = r.modules.to_string();
      else if (name == "seed") v = std::to_string(r.seed);
      else if (name == "status") v = r.status == RunStatus::Ok ? "ok" : r.status == RunStatus::Failed ? "failed" : "n/a";
      else if (r.status == RunStatus::Ok) {
        const json::json_pointer p(c.pointer);
        if (r.summary.contains(p)) v = json_scalar(r.summary.at(p));
      }
      row += (&c == &columns().front() ? "" : ",") + csv_field(v);
    }
    out += row + "\n";
  }
  return out;
}

void write_reports(const std::string& out, const std::vector<RunRecord>& records) {
  std::filesystem::create_directories(out);
  write_file_atomic((std::filesystem::path(out) / "ablation.md").string(), render_markdown(records));
  write_file_atomic((std::filesystem::path(out) / "ablation.csv").string(), render_csv(records));
}

}  // namespace mrnav::cli::ablation
