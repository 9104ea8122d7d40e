// Tests of summary.hpp: summary.json carries every counter the robots' modules declare (SH filter,
// MH planner, DSHT agent, LH coordinator), under its module's key, with the value it was given.
#include "mrnav/sim/summary.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <string>
#include <vector>

namespace mrnav::sim {
namespace {

/// Gives each number of a struct its own value: first, first + 1, ...
struct Numbering {
  std::uint64_t next;
  template <class T, class Spec = NoSpec>
  void field(std::string_view, T& value, std::string_view, const Spec& = Spec{}) {
    value = static_cast<T>(next++);
  }
};

/// The `"key": value` texts of a struct's numbers, as summary.json writes them.
struct JsonPairs {
  std::vector<std::string>* out;
  template <class T, class Spec = NoSpec>
  void field(std::string_view name, T& value, std::string_view, const Spec& spec = Spec{}) {
    out->push_back(fields::quote(name) + ": " + fields::format_value(value, spec));
  }
};

template <class S>
void number(S& s, std::uint64_t first) {
  Numbering n{first};
  s.visit_fields(n);
}

template <class S>
std::vector<std::string> json_pairs(S& s) {
  std::vector<std::string> out;
  JsonPairs p{&out};
  s.visit_fields(p);
  return out;
}

template <class S>
void expect_keys_under(const std::vector<FieldDoc>& rows, const std::string& section, const S& s) {
  for (std::string_view name : fields::field_names(s)) {
    const std::string key = section + "." + std::string(name);
    EXPECT_TRUE(std::any_of(rows.begin(), rows.end(), [&](const FieldDoc& r) { return r.key == key; }))
        << key << " is missing from summary.json";
  }
}

TEST(Summary, EveryRobotCounterHasItsKeyUnderItsModule) {
  const std::vector<FieldDoc> rows = describe_fields(RunSummary{});
  expect_keys_under(rows, "sh", sh::SafetyFilterCounters{});
  expect_keys_under(rows, "mh", robot::MhCounters{});
  expect_keys_under(rows, "mh", mh::DshtCounters{});
  expect_keys_under(rows, "lh", lh::CoordinatorStats{});
}

TEST(Summary, JsonCarriesTheValueOfEveryRobotCounter) {
  RunSummary s;
  // Values far apart, so that one counter's text cannot stand for another's.
  number(s.sh.counters, 1000);
  number(s.mh.counters, 2000);
  number(s.mh.dsht, 3000);
  number(s.lh.coordinator, 4000);
  const std::string json = s.to_json();
  std::vector<std::string> expected;
  for (auto&& pairs : {json_pairs(s.sh.counters), json_pairs(s.mh.counters), json_pairs(s.mh.dsht),
                       json_pairs(s.lh.coordinator)})
    expected.insert(expected.end(), pairs.begin(), pairs.end());
  for (const std::string& pair : expected) EXPECT_NE(json.find(pair), std::string::npos) << pair;
}

}  // namespace
}  // namespace mrnav::sim
