// Reading a run's summary.json for the experiment commands: a summary counts as a result only when
// it is a complete summary as `mrnav run` writes it, with every figure the reports add up present,
// of its type and in its range. Anything else (a truncated file from a killed run, a hand edit, a
// file from another program) is named with the reason and never counted.
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <optional>
#include <string>
#include <system_error>

#include "ablation_common.hpp"

namespace mrnav::cli::ablation {

using nlohmann::json;

namespace {

/// Counts the reports add up over many runs: integers far from any overflow of their sums.
constexpr double kMaxCount = 1e12;
/// No summary is anywhere near this large; a larger file is not one (and is not read whole).
constexpr std::uintmax_t kMaxSummaryBytes = 16u << 20;

bool fail(std::string* why, const std::string& text) {
  if (why) *why = text;
  return false;
}

bool is_count(const json& v) {
  if (!v.is_number_integer()) return false;
  if (v.is_number_unsigned()) return v.get<std::uint64_t>() <= static_cast<std::uint64_t>(kMaxCount);
  const std::int64_t x = v.get<std::int64_t>();
  return x >= 0 && static_cast<double>(x) <= kMaxCount;
}

bool is_finite_non_negative(const json& v) { return v.is_number() && std::isfinite(v.get<double>()) && v.get<double>() >= 0; }

/// The keys every report reads, with their types and ranges.
bool check_fields(const json& j, std::string* why) {
  static const char* const kRequired[] = {"scenario", "seed", "modules", "sim_time_s", "robots", "tasks",
                                          "tasks_collided", "tasks_completed", "tasks_abandoned",
                                          "robots_deadlocked", "avg_navigation_duration_s", "collisions",
                                          "finished", "clean", "log_hash"};
  for (const char* k : kRequired)
    if (!j.contains(k)) return fail(why, std::string("no key '") + k + "'");
  if (!j["scenario"].is_string()) return fail(why, "'scenario' is not a string");
  if (!j["modules"].is_string()) return fail(why, "'modules' is not a string");
  try {
    robot::Modules::parse(j["modules"].get<std::string>());
  } catch (const std::invalid_argument& e) {
    return fail(why, std::string("'modules': ") + e.what());
  }
  if (!j["seed"].is_number_unsigned()) return fail(why, "'seed' is not a non-negative integer");
  if (!j["log_hash"].is_string()) return fail(why, "'log_hash' is not a string");
  if (!j["collisions"].is_object()) return fail(why, "'collisions' is not an object");
  for (const char* k : {"finished", "clean"})
    if (!j[k].is_boolean()) return fail(why, std::string("'") + k + "' is not true or false");
  if (!is_finite_non_negative(j["sim_time_s"])) return fail(why, "'sim_time_s' is not a number >= 0");
  if (!is_finite_non_negative(j["avg_navigation_duration_s"]))
    return fail(why, "'avg_navigation_duration_s' is not a number >= 0");
  for (const char* k : {"robots", "tasks", "tasks_collided", "tasks_completed", "tasks_abandoned", "robots_deadlocked"})
    if (!is_count(j[k])) return fail(why, std::string("'") + k + "' is not a count (an integer in [0, 1e12])");
  const auto robots = j["robots"].get<std::int64_t>(), tasks = j["tasks"].get<std::int64_t>();
  if (robots < 1 || robots > std::numeric_limits<int>::max()) return fail(why, "'robots' is not a robot count >= 1");
  if (j["robots_deadlocked"].get<std::int64_t>() > robots) return fail(why, "'robots_deadlocked' exceeds 'robots'");
  if (j["tasks_collided"].get<std::int64_t>() > tasks || j["tasks_completed"].get<std::int64_t>() > tasks)
    return fail(why, "'tasks_collided' or 'tasks_completed' exceeds 'tasks'");
  return true;
}

}  // namespace

std::optional<json> parse_summary(const std::string& text, std::string* why) {
  json j = json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded() || !j.is_object()) {
    fail(why, text.empty() ? "empty" : "not a JSON object (truncated or corrupt)");
    return std::nullopt;
  }
  if (!check_fields(j, why)) return std::nullopt;
  return j;
}

std::optional<json> read_summary(const std::string& path, std::string* why) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    fail(why, std::filesystem::exists(path, ec) ? "not a regular file" : "missing");
    return std::nullopt;
  }
  if (std::filesystem::file_size(path, ec) > kMaxSummaryBytes || ec) {
    fail(why, ec ? "unreadable size" : "larger than any run summary");
    return std::nullopt;
  }
  std::ifstream f(path, std::ios::binary);
  const std::string text((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  if (!f && !f.eof()) {
    fail(why, "unreadable");
    return std::nullopt;
  }
  return parse_summary(text, why);
}

}  // namespace mrnav::cli::ablation
