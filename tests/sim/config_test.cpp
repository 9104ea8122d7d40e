// Tests of parameter field descriptions (core/fields.hpp) and the strict YAML loader/writer
// (sim/config.hpp): round trips, defaults, every error kind with its location, docs.
#include "mrnav/sim/config.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "mrnav/core/error.hpp"
#include "mrnav/core/fields.hpp"
#include "mrnav/core/rng.hpp"

namespace {

using mrnav::ConfigError;
namespace range = mrnav::range;
using mrnav::sim::load_yaml_string;
using mrnav::sim::to_yaml;

enum class Mode { Fast, Slow };
const mrnav::EnumNames<Mode>& mode_names() {
  static const auto names = mrnav::enum_names<Mode>({{Mode::Fast, "fast"}, {Mode::Slow, "slow"}});
  return names;
}

bool same_double(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0 || (a != a && b != b); }

struct Window {
  double start_s = 0.0;  ///< [s], >= 0
  double end_s = 1.0;    ///< [s], >= start_s
  int link = -1;         ///< link index, -1 = all
  template <class V>
  void visit_fields(V& v) {
    v.field("start_s", start_s, "window start [s]", range::non_negative());
    v.field("end_s", end_s, "window end [s]", range::non_negative());
    v.field("link", link, "link index, -1 = every link", range::at_least(-1));
  }
  void validate() const {
    if (end_s < start_s) throw std::invalid_argument("end_s must be >= start_s");
  }
  bool operator==(const Window& o) const {
    return same_double(start_s, o.start_s) && same_double(end_s, o.end_s) && link == o.link;
  }
};

struct Sub {
  double gain = 2.5;          ///< > 0
  bool enabled = true;
  std::string name = "sub";
  template <class V>
  void visit_fields(V& v) {
    v.field("gain", gain, "a gain [1/s]", range::positive());
    v.field("enabled", enabled, "switch");
    v.field("name", name, "a name");
  }
  bool operator==(const Sub& o) const {
    return same_double(gain, o.gain) && enabled == o.enabled && name == o.name;
  }
};

struct Thing {
  double replan_period_s = 0.2;
  int robots = 8;
  std::int64_t offset_ns = -5;
  std::uint64_t seed = 42;
  double any = 1.5;
  double probability = 0.5;
  Eigen::Vector3d box_size{0.5, 0.5, 0.3};
  Eigen::Vector2d xy{1.0, 2.0};
  std::vector<double> weights{1.0, 2.0};
  std::vector<std::string> tags{"a", "b"};
  std::vector<Window> outages;
  Mode mode = Mode::Fast;
  Sub sub;
  std::optional<double> cap;
  template <class V>
  void visit_fields(V& v) {
    v.field("replan_period_s", replan_period_s, "MH re-planning period [s]", range::positive());
    v.field("robots", robots, "number of robots", range::at_least(1));
    v.field("offset_ns", offset_ns, "an offset [ns]");
    v.field("seed", seed, "scenario seed");
    v.field("any", any, "any number", mrnav::Range{}.or_infinite());
    v.field("probability", probability, "a probability", range::probability());
    v.field("box_size", box_size, "robot box edge lengths [m]", range::positive());
    v.field("xy", xy, "a 2-D point [m]");
    v.field("weights", weights, "weights", range::non_negative().or_infinite());
    v.field("tags", tags, "tags");
    v.field("outages", outages, "outage windows");
    v.field("mode", mode, "planner mode", mode_names());
    v.field("sub", sub, "a nested struct");
    v.field("cap", cap, "optional cap [s]", range::positive());
  }
  void validate() const {
    if (cap && *cap < replan_period_s)
      throw std::invalid_argument("cap must be >= replan_period_s");
  }
  bool operator==(const Thing& o) const {
    return same_double(replan_period_s, o.replan_period_s) && robots == o.robots &&
           offset_ns == o.offset_ns && seed == o.seed && same_double(any, o.any) &&
           same_double(probability, o.probability) && box_size == o.box_size && xy == o.xy &&
           weights.size() == o.weights.size() &&
           std::equal(weights.begin(), weights.end(), o.weights.begin(), same_double) &&
           tags == o.tags && outages == o.outages && mode == o.mode && sub == o.sub &&
           cap.has_value() == o.cap.has_value() && (!cap || same_double(*cap, *o.cap));
  }
};

/// Runs `f`, expects a ConfigError and returns it.
template <class F>
ConfigError config_error(F&& f) {
  try {
    f();
  } catch (const ConfigError& e) {
    return e;
  }
  ADD_FAILURE() << "no ConfigError thrown";
  return ConfigError("none");
}

ConfigError load_error(const std::string& text) {
  return config_error([&] { load_yaml_string<Thing>(text, "scenarios/x.yaml"); });
}

Thing non_default_thing() {
  Thing t;
  t.replan_period_s = 0.1;
  t.robots = 3;
  t.offset_ns = std::numeric_limits<std::int64_t>::min();
  t.seed = std::numeric_limits<std::uint64_t>::max();
  t.any = -0.0;
  t.probability = 1.0 / 3.0;
  t.box_size = {1e-300, 1e300, 5e-324};
  t.xy = {-1e300, 123456789.123456789};
  t.weights = {0.0, 0.30000000000000004, std::numeric_limits<double>::infinity()};
  t.tags = {"", "with \"quotes\"", "colon: value", "~", "true", "123", "line\nbreak", "#hash"};
  t.outages = {Window{1.0, 2.0, 3}, Window{0.25, 0.5, -1}};
  t.mode = Mode::Slow;
  t.sub = Sub{7.0, false, "null"};
  t.cap = 3.5;
  return t;
}

// ---- loading and round trips --------------------------------------------------------------

TEST(Config, MissingKeysKeepDefaults) {
  const Thing t = load_yaml_string<Thing>("robots: 3\nsub:\n  gain: 4\n");
  Thing expected;
  expected.robots = 3;
  expected.sub.gain = 4.0;
  EXPECT_EQ(t, expected);
}

TEST(Config, EmptyDocumentAndNullMapKeepDefaults) {
  EXPECT_EQ(load_yaml_string<Thing>(""), Thing{});
  EXPECT_EQ(load_yaml_string<Thing>("# only a comment\n"), Thing{});
  EXPECT_EQ(load_yaml_string<Thing>("sub:\n"), Thing{});
}

TEST(Config, ReadsEveryFieldType) {
  const Thing t = load_yaml_string<Thing>(
      "replan_period_s: 0.5\nrobots: 0x10\noffset_ns: -7\nseed: 18446744073709551615\n"
      "any: -.inf\nprobability: 1\nbox_size: [1, 2.5, 3e-1]\nxy: [-1, +2]\n"
      "weights: []\ntags: [x, 'y z']\n"
      "outages:\n  - {start_s: 1, end_s: 2}\n  - start_s: 3\n    end_s: 4\n    link: 2\n"
      "mode: slow\nsub: {gain: 1.5, enabled: false, name: hello}\ncap: 2\n");
  EXPECT_EQ(t.replan_period_s, 0.5);
  EXPECT_EQ(t.robots, 16);
  EXPECT_EQ(t.offset_ns, -7);
  EXPECT_EQ(t.seed, std::numeric_limits<std::uint64_t>::max());
  EXPECT_EQ(t.any, -std::numeric_limits<double>::infinity());
  EXPECT_EQ(t.probability, 1.0);
  EXPECT_EQ(t.box_size, Eigen::Vector3d(1.0, 2.5, 0.3));
  EXPECT_EQ(t.xy, Eigen::Vector2d(-1.0, 2.0));
  EXPECT_TRUE(t.weights.empty());
  EXPECT_EQ(t.tags, (std::vector<std::string>{"x", "y z"}));
  ASSERT_EQ(t.outages.size(), 2u);
  EXPECT_EQ(t.outages[0], (Window{1.0, 2.0, -1}));  // link keeps the item default
  EXPECT_EQ(t.outages[1], (Window{3.0, 4.0, 2}));
  EXPECT_EQ(t.mode, Mode::Slow);
  EXPECT_EQ(t.sub, (Sub{1.5, false, "hello"}));
  ASSERT_TRUE(t.cap.has_value());
  EXPECT_EQ(*t.cap, 2.0);
}

TEST(Config, OptionalNullClearsIt) {
  Thing base;
  base.cap = 4.0;
  mrnav::sim::load_yaml(mrnav::sim::parse_yaml_string("cap: ~\n"), base);
  EXPECT_FALSE(base.cap.has_value());
  mrnav::sim::load_yaml(mrnav::sim::parse_yaml_string("cap: 5\n"), base);
  EXPECT_EQ(base.cap, std::optional<double>(5.0));
}

TEST(Config, YamlRoundTripIsExact) {
  const Thing t = non_default_thing();
  const std::string text = to_yaml(t);
  EXPECT_EQ(load_yaml_string<Thing>(text), t) << text;
  EXPECT_EQ(to_yaml(load_yaml_string<Thing>(text)), text);  // writing is a fixed point
  EXPECT_EQ(load_yaml_string<Thing>(to_yaml(t, /*comments=*/true)), t) << to_yaml(t, true);
  EXPECT_EQ(load_yaml_string<Thing>(to_yaml(Thing{})), Thing{});
}

TEST(Config, ShortestExactNumbers) {
  Thing t;
  t.any = 0.1;
  t.replan_period_s = 0.2;
  const std::string text = to_yaml(t);
  EXPECT_NE(text.find("any: 0.1\n"), std::string::npos) << text;
  EXPECT_NE(text.find("replan_period_s: 0.2\n"), std::string::npos) << text;
  EXPECT_NE(text.find("box_size: [0.5, 0.5, 0.3]"), std::string::npos) << text;
}

TEST(Config, RandomDoublesRoundTripBitExact) {
  mrnav::Rng rng(20240601);
  for (int i = 0; i < 1000; ++i) {
    Thing t;
    std::uint64_t bits = rng.next_u64();
    double x;
    std::memcpy(&x, &bits, sizeof x);
    if (!std::isfinite(x)) continue;
    t.any = x;
    t.xy = {rng.normal(0.0, 1e6), rng.uniform(-1e-9, 1e-9)};
    t.weights = {rng.uniform01(), std::ldexp(rng.uniform01(), static_cast<int>(rng.uniform_int(-1070, 1020)))};
    t.offset_ns = static_cast<std::int64_t>(rng.next_u64());
    const Thing back = load_yaml_string<Thing>(to_yaml(t));
    ASSERT_EQ(back, t) << to_yaml(t);
    ASSERT_EQ(load_yaml_string<Thing>(mrnav::to_json(t)), t) << mrnav::to_json(t);
  }
}

TEST(Config, JsonIsValidYamlAndRoundTrips) {
  Thing t = non_default_thing();
  t.weights.back() = 7.0;
  const std::string json = mrnav::to_json(t);
  EXPECT_EQ(json.front(), '{');
  EXPECT_NE(json.find("\"mode\": \"slow\""), std::string::npos) << json;
  EXPECT_NE(json.find("\"cap\": 3.5"), std::string::npos) << json;
  EXPECT_EQ(load_yaml_string<Thing>(json), t) << json;
  Thing inf;
  inf.any = std::numeric_limits<double>::infinity();
  EXPECT_NE(mrnav::to_json(inf).find("\"any\": \"inf\""), std::string::npos);
  EXPECT_NE(mrnav::to_json(Thing{}).find("\"cap\": null"), std::string::npos);
}

TEST(Config, FileRoundTrip) {
  const std::string path = std::string(MRNAV_BINARY_DIR) + "/config_test_roundtrip.yaml";
  const Thing t = non_default_thing();
  mrnav::sim::save_yaml_file(path, t, true);
  EXPECT_EQ(mrnav::sim::load_yaml_file<Thing>(path), t);
}

TEST(Config, LoadSectionWithRootPath) {
  const YAML::Node doc = mrnav::sim::parse_yaml_string("world:\n  sub:\n    gain: -2\n", "s.yaml");
  Thing t;
  const ConfigError e = config_error([&] { mrnav::sim::load_yaml(doc["world"], t, "s.yaml", "world"); });
  EXPECT_EQ(e.key(), "world.sub.gain");
  EXPECT_STREQ(e.what(), "s.yaml:3:11: key 'world.sub.gain': expected a number > 0, got '-2'");
}

// ---- errors -------------------------------------------------------------------------------

TEST(ConfigErrors, OutOfRangeNamesFileLineKeyAndExpectation) {
  const ConfigError e = load_error("robots: 2\nsub:\n  gain: -1\n");
  EXPECT_STREQ(e.what(), "scenarios/x.yaml:3:9: key 'sub.gain': expected a number > 0, got '-1'");
  EXPECT_EQ(e.file(), "scenarios/x.yaml");
  EXPECT_EQ(e.line(), 3);
  EXPECT_EQ(e.column(), 9);
  EXPECT_EQ(e.key(), "sub.gain");
  EXPECT_EQ(e.message(), "key 'sub.gain': expected a number > 0, got '-1'");

  EXPECT_STREQ(load_error("robots: 0\n").what(),
               "scenarios/x.yaml:1:9: key 'robots': expected an integer >= 1, got '0'");
  EXPECT_STREQ(load_error("probability: 1.5\n").what(),
               "scenarios/x.yaml:1:14: key 'probability': expected a number in [0, 1], got '1.5'");
  EXPECT_STREQ(load_error("replan_period_s: .nan\n").what(),
               "scenarios/x.yaml:1:18: key 'replan_period_s': expected a finite number > 0, got '.nan'");
}

TEST(ConfigErrors, NumbersAreFiniteUnlessTheRangeSaysSo) {
  EXPECT_STREQ(load_error("xy: [.inf, 0]\n").what(),
               "scenarios/x.yaml:1:6: key 'xy[0]': expected a finite number, got '.inf'");
  EXPECT_STREQ(load_error("xy: [0, .nan]\n").what(),
               "scenarios/x.yaml:1:9: key 'xy[1]': expected a finite number, got '.nan'");
  EXPECT_STREQ(load_error("replan_period_s: .inf\n").what(),
               "scenarios/x.yaml:1:18: key 'replan_period_s': expected a finite number > 0, got '.inf'");
  EXPECT_STREQ(load_error("weights: [1, -.inf]\n").what(),
               "scenarios/x.yaml:1:14: key 'weights[1]': expected a number >= 0 or .inf, got '-.inf'");
  EXPECT_EQ(load_yaml_string<Thing>("weights: [.inf]\nany: -.inf\n").weights.front(),
            std::numeric_limits<double>::infinity());
  Thing t;
  t.xy.x() = std::numeric_limits<double>::infinity();
  EXPECT_EQ(config_error([&] { mrnav::check_fields(t); }).message(),
            "key 'xy[0]': expected a finite number, got '.inf'");
}

/// A struct whose cross-field rule names the field that breaks it.
struct Ranged {
  double lo = 0.0;
  double hi = 1.0;
  template <class V>
  void visit_fields(V& v) {
    v.field("lo", lo, "lower end");
    v.field("hi", hi, "upper end");
  }
  void validate() const {
    if (hi < lo) throw ConfigError("hi must be >= lo", {}, 0, 0, "hi");
  }
};
struct Outer {
  std::vector<Ranged> spans;
  template <class V>
  void visit_fields(V& v) {
    v.field("spans", spans, "spans");
  }
};

TEST(ConfigErrors, ValidateNamingAKeyPointsAtItsLine) {
  const ConfigError e = config_error(
      [] { load_yaml_string<Outer>("spans:\n  - {lo: 0, hi: 1}\n  - lo: 5\n    hi: 2\n", "s.yaml"); });
  EXPECT_STREQ(e.what(), "s.yaml:4:5: key 'spans[1].hi': invalid parameters: hi must be >= lo");
  EXPECT_EQ(e.key(), "spans[1].hi");
  // The key is not written: the item that would hold it.
  const ConfigError d = config_error([] { load_yaml_string<Outer>("spans:\n  - {lo: 2}\n", "s.yaml"); });
  EXPECT_STREQ(d.what(), "s.yaml:2:5: key 'spans[0].hi': invalid parameters: hi must be >= lo");
}

TEST(Config, FindKeyMark) {
  const YAML::Node doc =
      mrnav::sim::parse_yaml_string("a:\n  b: 1\n  c:\n    - x: 1\n    - y: [1, 2]\nd: 2\n");
  using mrnav::sim::config_detail::find_key_mark;
  const YAML::Mark none = YAML::Mark::null_mark();
  EXPECT_EQ(find_key_mark(doc, "a.b", none).line, 1);
  EXPECT_EQ(find_key_mark(doc, "a.c[1].y", none).line, 4);
  EXPECT_EQ(find_key_mark(doc, "a.c[1].y[1]", none).column, 13);
  EXPECT_EQ(find_key_mark(doc, "d", none).line, 5);
  EXPECT_EQ(find_key_mark(doc, "a.zz.q", none).line, 0);  // the deepest part present: 'a'
  EXPECT_EQ(find_key_mark(doc, "a.c[7]", none).line, 2);
  EXPECT_TRUE(find_key_mark(doc, "zz", none).is_null());
  EXPECT_EQ(YAML::Dump(doc), "a:\n  b: 1\n  c:\n    - x: 1\n    - y: [1, 2]\nd: 2");  // the document is unchanged
}

TEST(ConfigErrors, FilesThatAreNotParameterFiles) {
  EXPECT_EQ(config_error([] { mrnav::sim::parse_yaml_file("/dev/zero"); }).message(), "not a regular file");
  const std::string big = std::string(MRNAV_BINARY_DIR) + "/config_test_big.yaml";
  mrnav::sim::write_text_file(big, std::string(mrnav::sim::kMaxYamlFileBytes + 1, '#'));
  EXPECT_NE(config_error([&] { mrnav::sim::parse_yaml_file(big); }).message().find("larger than 16 MiB"),
            std::string::npos);
}

TEST(ConfigErrors, UnknownKeyWithSuggestion) {
  EXPECT_STREQ(load_error("robts: 3\n").what(),
               "scenarios/x.yaml:1:1: unknown key 'robts' (valid keys: replan_period_s, robots, "
               "offset_ns, seed, any, probability, box_size, xy, weights, tags, outages, mode, "
               "sub, cap; did you mean 'robots'?)");
  const ConfigError nested = load_error("robots: 3\nsub:\n  gian: 3\n");
  EXPECT_STREQ(nested.what(),
               "scenarios/x.yaml:3:3: unknown key 'gian' in 'sub' (valid keys: gain, enabled, "
               "name; did you mean 'gain'?)");
  EXPECT_EQ(nested.key(), "sub.gian");
  // Nothing close: no suggestion.
  EXPECT_STREQ(load_error("sub:\n  zzzzzz: 1\n").what(),
               "scenarios/x.yaml:2:3: unknown key 'zzzzzz' in 'sub' (valid keys: gain, enabled, "
               "name)");
  // Case slips are suggested too.
  EXPECT_NE(std::string(load_error("Robots: 1\n").what()).find("did you mean 'robots'?"),
            std::string::npos);
}

TEST(ConfigErrors, UnknownKeyInListItem) {
  const ConfigError e = load_error("outages:\n  - start_s: 1\n  - strat_s: 2\n");
  EXPECT_STREQ(e.what(),
               "scenarios/x.yaml:3:5: unknown key 'strat_s' in 'outages[1]' (valid keys: start_s, "
               "end_s, link; did you mean 'start_s'?)");
  EXPECT_EQ(e.key(), "outages[1].strat_s");
}

TEST(ConfigErrors, ListItemPaths) {
  const ConfigError e = load_error("outages:\n  - {start_s: 1, end_s: 2}\n  - {start_s: -1}\n");
  EXPECT_STREQ(e.what(),
               "scenarios/x.yaml:3:15: key 'outages[1].start_s': expected a number >= 0, got '-1'");
  EXPECT_STREQ(load_error("weights: [1, -2]\n").what(),
               "scenarios/x.yaml:1:14: key 'weights[1]': expected a number >= 0 or .inf, got '-2'");
  EXPECT_STREQ(load_error("tags: [a, [b]]\n").what(),
               "scenarios/x.yaml:1:11: key 'tags[1]': expected a string, got a list of 1 item");
  EXPECT_STREQ(load_error("outages: [3]\n").what(),
               "scenarios/x.yaml:1:11: key 'outages[0]': expected a map, got '3'");
}

TEST(ConfigErrors, VectorShapeAndComponentRanges) {
  EXPECT_STREQ(load_error("box_size: [1, 2]\n").what(),
               "scenarios/x.yaml:1:11: key 'box_size': expected a list of 3 numbers, got a list "
               "of 2 items");
  EXPECT_STREQ(load_error("box_size: 1\n").what(),
               "scenarios/x.yaml:1:11: key 'box_size': expected a list of 3 numbers, got '1'");
  EXPECT_STREQ(load_error("box_size:\n  - 1\n  - -0.5\n  - 1\n").what(),
               "scenarios/x.yaml:3:5: key 'box_size[1]': expected a number > 0, got '-0.5'");
  EXPECT_STREQ(load_error("xy: [1, abc]\n").what(),
               "scenarios/x.yaml:1:9: key 'xy[1]': expected a number, got 'abc'");
}

TEST(ConfigErrors, WrongScalarTypes) {
  EXPECT_STREQ(load_error("robots: 2.5\n").what(),
               "scenarios/x.yaml:1:9: key 'robots': expected an integer >= 1, got '2.5'");
  EXPECT_STREQ(load_error("robots: \"8\"\n").what(),
               "scenarios/x.yaml:1:9: key 'robots': expected an integer >= 1, got the string \"8\"");
  EXPECT_STREQ(load_error("robots: 99999999999\n").what(),
               "scenarios/x.yaml:1:9: key 'robots': expected an integer >= 1 that fits in int, got "
               "'99999999999'");
  EXPECT_STREQ(load_error("seed: -1\n").what(),
               "scenarios/x.yaml:1:7: key 'seed': expected a non-negative integer, got '-1'");
  EXPECT_STREQ(load_error("seed: 18446744073709551616\n").what(),
               "scenarios/x.yaml:1:7: key 'seed': expected a non-negative integer that fits in "
               "uint64, got '18446744073709551616'");
  EXPECT_STREQ(load_error("sub:\n  enabled: yes\n").what(),
               "scenarios/x.yaml:2:12: key 'sub.enabled': expected true or false, got 'yes'");
  EXPECT_STREQ(load_error("sub:\n  name:\n").what(),
               "scenarios/x.yaml:2:3: key 'sub.name': expected a string, got null");
  EXPECT_STREQ(load_error("any: [1]\n").what(),
               "scenarios/x.yaml:1:6: key 'any': expected a number (.inf and -.inf allowed), got a list of 1 item");
  EXPECT_STREQ(load_error("any: 1e999\n").what(),
               "scenarios/x.yaml:1:6: key 'any': expected a number (.inf and -.inf allowed) (out of double range), got "
               "'1e999'");
  EXPECT_STREQ(load_error("sub: 3\n").what(),
               "scenarios/x.yaml:1:6: key 'sub': expected a map, got '3'");
  EXPECT_STREQ(load_error("weights: {a: 1}\n").what(),
               "scenarios/x.yaml:1:10: key 'weights': expected a list, got a map");
  EXPECT_STREQ(load_error("cap: -1\n").what(),
               "scenarios/x.yaml:1:6: key 'cap': expected a number > 0, got '-1'");
  EXPECT_STREQ(load_error("cap: [1]\n").what(),
               "scenarios/x.yaml:1:6: key 'cap': expected a number > 0, got a list of 1 item");
}

TEST(ConfigErrors, EnumNames) {
  EXPECT_STREQ(load_error("mode: medium\n").what(),
               "scenarios/x.yaml:1:7: key 'mode': expected one of: fast, slow, got 'medium'");
  EXPECT_STREQ(load_error("mode: fsat\n").what(),
               "scenarios/x.yaml:1:7: key 'mode': expected one of: fast, slow (did you mean "
               "'fast'?), got 'fsat'");
  EXPECT_EQ(load_yaml_string<Thing>("mode: \"slow\"\n").mode, Mode::Slow);
}

TEST(ConfigErrors, ValidateCrossChecks) {
  const ConfigError item = load_error("outages:\n  - start_s: 2\n    end_s: 1\n");
  EXPECT_STREQ(item.what(),
               "scenarios/x.yaml:2:5: key 'outages[0]': invalid parameters: end_s must be >= "
               "start_s");
  EXPECT_EQ(item.key(), "outages[0]");
  const ConfigError top = load_error("replan_period_s: 1\ncap: 0.5\n");
  EXPECT_STREQ(top.what(),
               "scenarios/x.yaml:1:1: invalid parameters: cap must be >= replan_period_s");
  EXPECT_EQ(top.key(), "");
}

TEST(ConfigErrors, DuplicateKey) {
  EXPECT_STREQ(load_error("robots: 1\nseed: 2\nrobots: 3\n").what(),
               "scenarios/x.yaml:3:1: duplicate key 'robots' (first given at line 1)");
}

TEST(ConfigErrors, DocumentShape) {
  EXPECT_STREQ(load_error("- 1\n- 2\n").what(),
               "scenarios/x.yaml:1:1: expected a map, got a list of 2 items");
  EXPECT_STREQ(load_error("[1, 2]: 3\n").what(),
               "scenarios/x.yaml:1:1: expected a string key, got a list of 2 items");
  const ConfigError two = load_error("robots: 1\n---\nrobots: 2\n");
  EXPECT_EQ(two.message(), "expected one YAML document, found 2");
  EXPECT_EQ(two.line(), 3);
}

TEST(ConfigErrors, YamlSyntaxErrorHasItsLine) {
  const ConfigError e = load_error("robots: 3\nweights: [1, 2\nseed: 4\n");
  EXPECT_EQ(e.file(), "scenarios/x.yaml");
  EXPECT_GE(e.line(), 2);
  EXPECT_GT(e.column(), 0);
  EXPECT_EQ(e.message().rfind("YAML syntax error: ", 0), 0u) << e.what();
  const ConfigError tab = load_error("sub:\n\tgain: 1\n");
  EXPECT_EQ(tab.line(), 2) << tab.what();
}

TEST(ConfigErrors, MissingFile) {
  const ConfigError e = config_error([] { mrnav::sim::load_yaml_file<Thing>("/nonexistent/x.yaml"); });
  EXPECT_STREQ(e.what(), "/nonexistent/x.yaml: file not found");
  EXPECT_EQ(e.file(), "/nonexistent/x.yaml");
  EXPECT_EQ(e.line(), 0);
}

TEST(ConfigErrors, ErrorsFromFilesNameThePath) {
  const std::string path = std::string(MRNAV_BINARY_DIR) + "/config_test_bad.yaml";
  mrnav::sim::write_text_file(path, "robots: 2\n\nsub:\n  gain: 0\n");
  const ConfigError e = config_error([&] { mrnav::sim::load_yaml_file<Thing>(path); });
  EXPECT_EQ(std::string(e.what()), path + ":4:9: key 'sub.gain': expected a number > 0, got '0'");
}

TEST(ConfigErrors, FailedLoadLeavesParamsUnchanged) {
  Thing t;
  t.robots = 5;
  const YAML::Node doc = mrnav::sim::parse_yaml_string("robots: 7\nsub: {gain: -1}\n");
  EXPECT_THROW(mrnav::sim::load_yaml(doc, t), ConfigError);
  EXPECT_EQ(t.robots, 5);
}

// ---- in-memory checks, ranges and docs ----------------------------------------------------

TEST(Fields, CheckFieldsInMemory) {
  Thing t;
  EXPECT_NO_THROW(mrnav::check_fields(t));
  t.box_size.z() = -1.0;
  ConfigError e = config_error([&] { mrnav::check_fields(t, "world"); });
  EXPECT_EQ(e.key(), "world.box_size[2]");
  EXPECT_EQ(e.message(), "key 'world.box_size[2]': expected a number > 0, got '-1'");
  t = Thing{};
  t.outages = {Window{3.0, 1.0, -1}};
  e = config_error([&] { mrnav::check_fields(t); });
  EXPECT_EQ(e.message(), "key 'outages[0]': invalid parameters: end_s must be >= start_s");
  t = Thing{};
  t.mode = static_cast<Mode>(7);
  e = config_error([&] { mrnav::check_fields(t); });
  EXPECT_EQ(e.message(), "key 'mode': expected one of: fast, slow, got <invalid 7>");
  EXPECT_THROW(to_yaml(t), std::invalid_argument);
}

TEST(Fields, RangeDescriptions) {
  EXPECT_EQ(range::positive().describe(), "> 0");
  EXPECT_EQ(range::non_negative().describe(), ">= 0");
  EXPECT_EQ(range::at_least(1).describe(), ">= 1");
  EXPECT_EQ(range::greater_than(-2.5).describe(), "> -2.5");
  EXPECT_EQ(range::at_most(3).describe(), "<= 3");
  EXPECT_EQ(range::less_than(3).describe(), "< 3");
  EXPECT_EQ(range::in(0, 2).describe(), "in [0, 2]");
  EXPECT_EQ(range::in_open(0, 2).describe(), "in (0, 2)");
  EXPECT_EQ(range::in_open_closed(0, 2).describe(), "in (0, 2]");
  EXPECT_EQ(range::in_closed_open(0, 2).describe(), "in [0, 2)");
  EXPECT_EQ(range::probability().describe(), "in [0, 1]");
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(range::positive().contains(inf));  // numbers are finite unless a range says otherwise
  EXPECT_FALSE(mrnav::Range{}.contains(-inf));
  EXPECT_TRUE(range::positive().or_infinite().contains(inf));
  EXPECT_FALSE(range::positive().or_infinite().contains(-inf));
  EXPECT_FALSE(range::positive().or_infinite().contains(std::nan("")));
  EXPECT_EQ(range::non_negative().or_infinite().describe(), ">= 0 or .inf");
  EXPECT_EQ(range::at_most(2).or_infinite().describe(), "<= 2 or -.inf");
  EXPECT_EQ(mrnav::Range{}.or_infinite().describe(), "(.inf and -.inf allowed)");
  EXPECT_EQ(range::in(0, 1).or_infinite().describe(), "in [0, 1]");
  EXPECT_FALSE(range::positive().contains(0.0));
  EXPECT_FALSE(range::in_open(0, 1).contains(1.0));
  EXPECT_TRUE(range::in(0, 1).contains(1.0));
  EXPECT_FALSE(range::in(0, 1).contains(std::nan("")));
  EXPECT_TRUE(mrnav::Range{}.unbounded());
}

TEST(Fields, NamesAndTypes) {
  const std::vector<std::string_view> names = mrnav::fields::field_names(Sub{});
  EXPECT_EQ(names, (std::vector<std::string_view>{"gain", "enabled", "name"}));
  EXPECT_EQ(mrnav::fields::type_name<Eigen::Vector3d>(), "float[3]");
  EXPECT_EQ(mrnav::fields::type_name<std::vector<Window>>(), "list of map");
  EXPECT_EQ(mrnav::fields::type_name<std::int64_t>(), "int64");
  EXPECT_EQ(mrnav::fields::type_name<std::uint64_t>(), "uint64");
  EXPECT_EQ(mrnav::fields::type_name<std::optional<double>>(), "float or null");
  EXPECT_EQ(mrnav::enum_to_string(mode_names(), Mode::Slow), "slow");
}

TEST(Fields, MarkdownReference) {
  Thing t;
  t.outages = {Window{}, Window{}};
  const std::string md = mrnav::fields_markdown(t, "planner");
  EXPECT_EQ(md.rfind("| key | type | default | range | description |\n|---|---|---|---|---|\n", 0), 0u);
  EXPECT_NE(md.find("| `planner.replan_period_s` | float | `0.2` | > 0 | MH re-planning period [s] |\n"),
            std::string::npos) << md;
  EXPECT_NE(md.find("| `planner.robots` | int | `8` | >= 1 | number of robots |\n"), std::string::npos);
  EXPECT_NE(md.find("| `planner.box_size` | float[3] | `[0.5, 0.5, 0.3]` | > 0 | robot box edge "
                    "lengths [m] |\n"), std::string::npos) << md;
  EXPECT_NE(md.find("| `planner.outages` | list of map | `[2 items]` |  | outage windows |\n"),
            std::string::npos) << md;
  EXPECT_NE(md.find("| `planner.outages[].end_s` | float | `1` | >= 0 | window end [s] |\n"),
            std::string::npos) << md;
  EXPECT_NE(md.find("| `planner.mode` | enum | `fast` | one of: fast, slow | planner mode |\n"),
            std::string::npos) << md;
  EXPECT_NE(md.find("| `planner.sub` | map |  |  | a nested struct |\n"), std::string::npos) << md;
  EXPECT_NE(md.find("| `planner.sub.name` | string | `\"sub\"` |  | a name |\n"), std::string::npos) << md;
  EXPECT_NE(md.find("| `planner.cap` | float or null | `null` | > 0 | optional cap [s] |\n"),
            std::string::npos) << md;
  const std::vector<mrnav::FieldDoc> rows = mrnav::describe_fields(Thing{});
  EXPECT_EQ(rows.size(), 14u + 3u + 3u);  // 14 fields, 3 per outage item, 3 in sub
}

}  // namespace
