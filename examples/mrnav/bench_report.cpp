// The peer benchmarks' specifications with their published numbers, and the bench report: our
// runs aggregated per channel and module combination (Markdown), beside the published rows, and
// one CSV row per run.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <stdexcept>

#include "bench.hpp"

namespace mrnav::cli::bench {

using nlohmann::json;

const std::vector<BenchSpec>& bench_specs() {
  // RMADER's plotting script (commit b38aa19, the set whose MADER row averages the abstract's
  // 83 %), read as research/peer-benchmarks.md records it.
  static const std::vector<BenchSpec> specs = {
      {"rmader-circle",
       "rmader_circle.yaml",
       "Kondo et al., \"Robust MADER\", RA-L 2023 (set-up from the mit-acl/rmader run and plotting scripts)",
       {0, 50, 100, 200, 300},
       {{"RMADER", {100, 100, 100, 100, 100}, {10.62, 11.3, 12.68, 10.77, 15.23}},
        {"MADER", {95, 92, 86, 72, 70}, {8.19, 9.09, 9.18, 9.25, 8.64}},
        {"EGO-Swarm", {34, 27, 27, 48, 29}, {5.31, 5.34, 5.44, 5.37, 5.34}},
        {"EDG-Team", {100, 100, 99, 99, 99}, {13.57, 13.91, 15.15, 15.19, 15.4}}},
       "RMADER, MADER, EGO-Swarm, EDG-Team: point-like agents (collision = centres within 0.25 m in L∞), "
       "v_max 10 m/s, a_max 20 m/s², j_max 30 m/s³ per axis in the parameter file (its history also holds "
       "3/4/5, 5/7/10, 7/10/12), ideal trajectory tracking"},
      {"mader-circle",
       "mader_circle.yaml",
       "Tordesillas & How, \"MADER\", T-RO 2021, Fig. 1(a) (set-up from the mit-acl/mader code history)",
       {},
       {},
       "MADER: v_max 2.5 m/s, a_max (30, 30, 9.6) m/s², drone radius 0.05 m, planning radius 4.5 m, ideal "
       "trajectory tracking; the paper's figures for this configuration were not read, so no published row"},
  };
  return specs;
}

const BenchSpec& find_bench(const std::string& name) {
  std::string names;
  for (const auto& s : bench_specs()) {
    if (s.name == name) return s;
    names += (names.empty() ? "" : ", ") + s.name;
  }
  throw std::invalid_argument("bench: unknown benchmark '" + name + "'; known: " + names);
}

bool collision_free(const json& s) {
  return s.at("benchmark").at("linf_violations").get<int>() == 0 && s.at("collisions").at("episodes").get<int>() == 0;
}

namespace {

/// Sums over the runs of one channel and combination.
struct Aggregate {
  int runs = 0, failed = 0, collision_free = 0, linf_runs = 0, contact_runs = 0, arrived = 0;
  double min_linf_m = INFINITY;
  std::vector<double> travel_s;
  double distance = 0, stops = 0, accel = 0, jerk = 0, wall = 0;
};

void add(Aggregate& a, const BenchRecord& r) {
  if (r.run.status != ablation::RunStatus::Ok) {
    ++a.failed;
    return;
  }
  const json& s = r.run.summary;
  const json& b = s.at("benchmark");
  ++a.runs;
  a.collision_free += collision_free(s);
  a.linf_runs += b.at("linf_violations").get<int>() > 0;
  a.contact_runs += s.at("collisions").at("episodes").get<int>() > 0;
  a.min_linf_m = std::min(a.min_linf_m, b.at("min_linf_m").get<double>());
  if (b.at("all_arrived").get<bool>()) {
    ++a.arrived;
    a.travel_s.push_back(b.at("travel_time_s").get<double>());
  }
  a.distance += b.at("distance_mean_m").get<double>();
  a.stops += b.at("stops_mean").get<double>();
  a.accel += b.at("accel_sq_mean").get<double>();
  a.jerk += b.at("jerk_sq_mean").get<double>();
  a.wall += s.at("wall_time_s").get<double>();
}

std::string fixed(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

std::string pct(int a, int b) { return b > 0 ? fixed(100.0 * a / b, 0) + " % (" + std::to_string(a) + "/" + std::to_string(b) + ")" : "–"; }

std::string travel_text(const std::vector<double>& t) {
  if (t.empty()) return "–";
  double sum = 0;
  for (double x : t) sum += x;
  const auto [lo, hi] = std::minmax_element(t.begin(), t.end());
  return fixed(sum / static_cast<double>(t.size()), 2) + " (" + fixed(*lo, 1) + "–" + fixed(*hi, 1) + ")";
}

std::string mean_text(double sum, int n, int digits) { return n > 0 ? fixed(sum / n, digits) : "–"; }

std::string our_table(const std::vector<BenchRecord>& records) {
  // Rows in the order the records come (channel, then combination).
  std::vector<std::pair<std::string, std::string>> keys;
  std::map<std::pair<std::string, std::string>, Aggregate> agg;
  for (const auto& r : records) {
    const auto key = std::make_pair(r.channel.label, r.run.modules.label());
    if (!agg.count(key)) keys.push_back(key);
    add(agg[key], r);
  }
  std::string md =
      "| channel | modules | runs | collision-free | L∞ < 0.25 m | contact | all arrived | travel time [s] mean (min–max) "
      "| min L∞ [m] | distance/agent [m] | stops/agent | ∫‖a‖² [m²/s³] | ∫‖j‖² [m²/s⁵] | wall/run [s] |\n"
      "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& k : keys) {
    const Aggregate& a = agg[k];
    md += "| " + k.first + " | " + k.second + " | " + std::to_string(a.runs) +
          (a.failed ? " (+" + std::to_string(a.failed) + " failed)" : "") + " | " + pct(a.collision_free, a.runs) +
          " | " + std::to_string(a.linf_runs) + " | " + std::to_string(a.contact_runs) + " | " + pct(a.arrived, a.runs) +
          " | " + travel_text(a.travel_s) + " | " + (a.runs ? fixed(a.min_linf_m, 2) : "–") + " | " +
          mean_text(a.distance, a.runs, 1) + " | " + mean_text(a.stops, a.runs, 2) + " | " +
          mean_text(a.accel, a.runs, 1) + " | " + mean_text(a.jerk, a.runs, 0) + " | " + mean_text(a.wall, a.runs, 1) +
          " |\n";
  }
  return md;
}

/// Collision-free share and mean travel time of the full-stack runs at a fixed delay.
std::string side_by_side(const BenchSpec& spec, const std::vector<BenchRecord>& records) {
  std::string md = "| method | δ [ms] |";
  for (int d : spec.published_delays_ms) md += " " + std::to_string(d) + " |";
  md += "\n|---|---|";
  for (std::size_t i = 0; i < spec.published_delays_ms.size(); ++i) md += "---|";
  md += "\n";
  std::map<std::string, std::map<int, Aggregate>> ours;  // combination -> delay
  for (const auto& r : records)
    if (r.channel.delay_ms >= 0) add(ours[r.run.modules.label()][r.channel.delay_ms], r);
  for (const auto& [combo, by_delay] : ours) {
    std::string cf = "| mrnav " + combo + " | collision-free [%] |", tt = "| mrnav " + combo + " | travel time [s] |";
    for (int d : spec.published_delays_ms) {
      const auto it = by_delay.find(d);
      const bool has = it != by_delay.end() && it->second.runs > 0;
      cf += " " + (has ? fixed(100.0 * it->second.collision_free / it->second.runs, 0) : std::string("–")) + " |";
      tt += " " + (has ? travel_text(it->second.travel_s) : std::string("–")) + " |";
    }
    md += cf + "\n" + tt + "\n";
  }
  for (const auto& p : spec.published) {
    std::string cf = "| " + p.method + " (published) | collision-free [%] |", tt = "| " + p.method + " (published) | travel time [s] |";
    for (std::size_t i = 0; i < spec.published_delays_ms.size(); ++i) {
      cf += " " + fixed(p.collision_free_pct[i], 0) + " |";
      tt += " " + fixed(p.travel_time_s[i], 2) + " |";
    }
    md += cf + "\n" + tt + "\n";
  }
  return md;
}

}  // namespace

std::string render_bench_markdown(const BenchSpec& spec, const std::vector<BenchRecord>& records,
                                  const std::string& machine) {
  std::string md = "# mrnav bench " + spec.name + "\n\nSet-up: " + spec.source + "; scenarios/" + spec.scenario_file +
                   ".\n\n";
  md += "Ours: the Hummingbird (0.5 × 0.5 × 0.3 m box, 3 m/s, 3 m/s² per axis, real dynamics and tracking "
        "error); collision-free = no two robot centres closer than 0.25 m in L∞ at any physics step **and** no "
        "contact of any kind (teammate, obstacle, ground, boundary). Theirs: " + spec.their_limits + ".\n\n";
  md += "Travel time: from the first robot's start until every robot is within 0.15 m of its goal, over the runs "
        "where that happened (\"all arrived\"). Distance, stops and the integrals are per robot, from 100 Hz samples "
        "of the true state; the wall time is per run.\n\nMachine: " + machine + "\n\n## Our runs\n\n";
  md += our_table(records);
  if (!spec.published.empty()) md += "\n## Beside the published numbers\n\n" + side_by_side(spec, records);
  return md;
}

namespace {

/// A bench CSV column read from a run's summary.json: its name, JSON pointer and kind.
struct BenchColumn {
  enum Kind { Count, Real, Flag, Text };
  const char* name;
  const char* pointer;
  Kind kind;
};

/// The columns after channel, delay_ms, combination, seed and status; collision_free is computed.
const std::vector<BenchColumn>& bench_columns() {
  static const std::vector<BenchColumn> c = {
      {"collision_free", "", BenchColumn::Flag},
      {"linf_violations", "/benchmark/linf_violations", BenchColumn::Count},
      {"min_linf_m", "/benchmark/min_linf_m", BenchColumn::Real},
      {"collision_episodes", "/collisions/episodes", BenchColumn::Count},
      {"all_arrived", "/benchmark/all_arrived", BenchColumn::Flag},
      {"robots_arrived", "/benchmark/robots_arrived", BenchColumn::Count},
      {"travel_time_s", "/benchmark/travel_time_s", BenchColumn::Real},
      {"distance_mean_m", "/benchmark/distance_mean_m", BenchColumn::Real},
      {"stops_mean", "/benchmark/stops_mean", BenchColumn::Real},
      {"accel_sq_mean", "/benchmark/accel_sq_mean", BenchColumn::Real},
      {"jerk_sq_mean", "/benchmark/jerk_sq_mean", BenchColumn::Real},
      {"sim_time_s", "/sim_time_s", BenchColumn::Real},
      {"log_hash", "/log_hash", BenchColumn::Text},
      {"wall_time_s", "/wall_time_s", BenchColumn::Real},
  };
  return c;
}

std::string bench_cell(const json& s, const BenchColumn& c) {
  if (!*c.pointer) return collision_free(s) ? "1" : "0";
  const json& v = s.at(json::json_pointer(c.pointer));
  switch (c.kind) {
    case BenchColumn::Count: return std::to_string(v.get<int>());
    case BenchColumn::Real: return ablation::format_double(v.get<double>());
    case BenchColumn::Flag: return v.get<bool>() ? "1" : "0";
    case BenchColumn::Text: return v.get<std::string>();
  }
  return "";
}

}  // namespace

std::string render_bench_csv(const std::vector<BenchRecord>& records) {
  std::string out = "channel,delay_ms,combination,seed,status";
  for (const auto& c : bench_columns()) out += std::string(",") + c.name;
  out += "\n";
  for (const auto& r : records) {
    out += ablation::csv_field(r.channel.label) + "," + std::to_string(r.channel.delay_ms) + "," + r.run.modules.label() + "," +
           std::to_string(r.run.seed) + ",";
    if (r.run.status != ablation::RunStatus::Ok) {
      out += "failed" + std::string(bench_columns().size(), ',') + "\n";
      continue;
    }
    out += "ok";
    for (const auto& c : bench_columns()) out += "," + bench_cell(r.run.summary, c);
    out += "\n";
  }
  return out;
}

}  // namespace mrnav::cli::bench
