// The peer benchmarks of `mrnav bench` (the circle swaps MADER and RMADER report on): what each
// one runs, the numbers its authors published, and the report of our runs beside them
// (bench_report.cpp; docs/results/peers.md).
#pragma once

#include <string>
#include <vector>

#include "ablation_common.hpp"

namespace mrnav::cli::bench {

/// One method's published results at the benchmark's delays.
struct PublishedRow {
  std::string method;
  std::vector<double> collision_free_pct;  ///< per delay
  std::vector<double> travel_time_s;       ///< per delay
};

/// A benchmark: its scenario file and what its authors published.
struct BenchSpec {
  std::string name;           ///< command-line name, "rmader-circle"
  std::string scenario_file;  ///< file name in scenarios/, "rmader_circle.yaml"
  std::string source;         ///< the paper and where the set-up was read
  std::vector<int> published_delays_ms;  ///< the delays the published rows are at
  std::vector<PublishedRow> published;
  std::string their_limits;   ///< the compared planners' vehicles and limits
};

/// The benchmarks `mrnav bench` knows, by name.
const std::vector<BenchSpec>& bench_specs();
/// The spec named `name`. @throws std::invalid_argument listing the names.
const BenchSpec& find_bench(const std::string& name);

/// How a run's messages travel: a fixed delay, or our lossy channel.
struct ChannelVariant {
  std::string label;  ///< "50 ms", "lossy"
  int delay_ms = 0;   ///< fixed delay, or -1 for the lossy channel
};

/// One run of the benchmark, with the channel it had.
struct BenchRecord {
  ChannelVariant channel;
  ablation::RunRecord run;
};

/// DIR/bench.md: our rows per channel and combination, then the published rows beside ours.
std::string render_bench_markdown(const BenchSpec& spec, const std::vector<BenchRecord>& records,
                                  const std::string& machine);
/// DIR/bench.csv: one row per run.
std::string render_bench_csv(const std::vector<BenchRecord>& records);

/// Our "collision-free" of one summary: no L∞ centre violation and no contact of any kind.
bool collision_free(const nlohmann::json& summary);

}  // namespace mrnav::cli::bench
