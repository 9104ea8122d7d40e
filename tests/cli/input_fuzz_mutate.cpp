// Seeded mutations of scenario files for the input fuzz test. Every key of ScenarioParams (the
// field list its visit_fields gives, so new keys are fuzzed without a change here) can be given a
// nasty value; keys present in the file can also be deleted, repeated, moved or nested wrongly, and
// the text itself damaged.
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <sstream>
#include <string>
#include <vector>

#include "input_fuzz.hpp"
#include "mrnav/core/fields.hpp"
#include "mrnav/sim/scenario.hpp"

namespace mrnav::fuzz {
namespace {

/// Every key of a scenario and its type, e.g. {"world.dynamic.count", "int"}.
const std::vector<FieldDoc>& schema() {
  static const std::vector<FieldDoc> rows = describe_fields(sim::ScenarioParams{});
  return rows;
}

bool numeric(const std::string& type) { return type == "float" || type.rfind("int", 0) == 0 || type.rfind("uint", 0) == 0; }

/// A value for a number: the edges that break code (0, negative, huge, tiny, NaN, infinite, out of
/// the integer and double ranges) or a random magnitude.
std::string nasty_number(Rng& rng, const std::string& current) {
  static const std::vector<std::string> edges = {
      "0", "-1", "-0.5", "1", "1e300", "-1e300", "1e18", "1e9", "1e6", "2147483647", "2147483648", "-2147483649",
      "9223372036854775807", "18446744073709551615", "1e-300", "5e-324", "1e-9", "1e-5", ".nan", ".inf", "-.inf",
      "1e400", "0x7fffffff", "-0"};
  const double r = rng.uniform01();
  if (r < 0.45) return pick(edges, rng);
  const double base = current.empty() ? 1.0 : std::atof(current.c_str());
  std::ostringstream s;
  s.precision(17);
  if (r < 0.8) {
    static const std::vector<double> factors = {-1.0, 1e-6, 1e-3, 0.5, 2.0, 10.0, 1e3, 1e6};
    s << base * pick(factors, rng);
  } else {
    s << (rng.bernoulli(0.2) ? -1.0 : 1.0) * std::pow(10.0, rng.uniform(-6.0, 9.0));
  }
  return s.str();
}

/// A value of another type (or of the right type in a wrong form).
YAML::Node other_type(Rng& rng) {
  switch (rng.uniform_int(0, 8)) {
    case 0: return YAML::Node("abc");
    case 1: return YAML::Load("[1, 2, 3]");
    case 2: return YAML::Load("{a: 1}");
    case 3: return YAML::Node(YAML::NodeType::Null);
    case 4: return YAML::Node("true");
    case 5: return YAML::Load("[]");
    case 6: return YAML::Load("{}");
    case 7: return YAML::Node(std::string(rng.uniform_int(1, 4000), 'x'));
    default: return YAML::Load("[[1, 2], [3, [4, [5]]]]");
  }
}

/// A value for a key of this type: mostly nasty numbers where numbers go.
YAML::Node nasty_value(const std::string& type, const YAML::Node& current, Rng& rng) {
  const std::string now = current.IsDefined() && current.IsScalar() ? current.Scalar() : "";
  if (numeric(type) && rng.bernoulli(0.85)) return YAML::Node(nasty_number(rng, now));
  if (type.rfind("float[", 0) == 0 && rng.bernoulli(0.85)) {
    const int n = type[6] - '0';
    YAML::Node list(YAML::NodeType::Sequence);
    const int size = rng.bernoulli(0.8) ? n : static_cast<int>(rng.uniform_int(0, 5));
    for (int i = 0; i < size; ++i) list.push_back(rng.bernoulli(0.5) ? nasty_number(rng, "") : std::string("1"));
    return list;
  }
  if (type == "bool" && rng.bernoulli(0.5)) return YAML::Node(rng.bernoulli(0.5) ? "yes" : "false");
  if (type == "enum" && rng.bernoulli(0.5)) return YAML::Node(rng.bernoulli(0.5) ? "maze" : "bogus");
  if (type == "string" && rng.bernoulli(0.5)) {
    static const std::vector<std::string> words = {"", "none", "lh,lh", "mh,,sh", "crazyflie2", "firefly",
                                                   "blimp", "LH,MH,SH", "lh,mh,sh,xx", "\xff\xfe", "two\nlines", "tab\there"};
    return YAML::Node(pick(words, rng));
  }
  return other_type(rng);
}

/// A valid but extreme value of a key: an end of its range (from the reference's range text:
/// "in [0, 1000]", "> 0", ">= 1", "one of: a, b"), just inside it, or a point between.
YAML::Node in_range_value(const FieldDoc& row, Rng& rng) {
  const std::string& r = row.range;
  if (r.rfind("one of: ", 0) == 0) {
    std::vector<std::string> names;
    std::stringstream s(r.substr(8));
    for (std::string n; std::getline(s, n, ',');) names.push_back(n.substr(n.find_first_not_of(' ')));
    return YAML::Node(pick(names, rng));
  }
  if (!numeric(row.type))  // maps, lists, strings, booleans: the default (written out)
    return row.default_value.empty() ? YAML::Node(YAML::NodeType::Map) : YAML::Load(row.default_value);
  double lo = -1e6, hi = 1e6;
  const auto number_after = [&](std::size_t at) { return std::atof(r.c_str() + at); };
  if (r.rfind("in ", 0) == 0) {
    lo = number_after(4);
    hi = number_after(r.find(',') + 1);
  } else if (r.rfind(">", 0) == 0) {
    lo = number_after(r.find(' ') + 1);
    hi = std::max(lo + 1.0, std::fabs(lo) * 1e3);
  } else if (r.rfind("<", 0) == 0) {
    hi = number_after(r.find(' ') + 1);
    lo = hi - 1e3;
  }
  const bool integer = row.type != "float";
  const double u = rng.uniform01();
  double x = u < 0.3 ? lo : u < 0.6 ? hi : u < 0.8 ? lo + (hi - lo) * rng.uniform01()
                                                   : lo + (hi - lo) * std::pow(10.0, rng.uniform(-9.0, 0.0));
  if (!integer && x == lo && r.find('(') != std::string::npos) x = lo + std::max(1e-9, std::fabs(lo) * 1e-9);
  if (!integer && x == hi && r.find(')') != std::string::npos) x = hi - std::max(1e-9, std::fabs(hi) * 1e-9);
  std::ostringstream out;
  out.precision(17);
  if (integer) out << static_cast<long long>(std::round(std::clamp(x, -9.0e18, 9.0e18)));
  else out << x;
  return YAML::Node(out.str());
}

/// The map at `parts` under `root`, made (and made a map) where missing.
YAML::Node map_at(YAML::Node root, const std::vector<std::string>& parts) {
  YAML::Node node;
  node.reset(root);
  for (const std::string& p : parts) {
    YAML::Node child = node[p];
    if (!child.IsMap()) {
      node[p] = YAML::Node(YAML::NodeType::Map);
      child.reset(node[p]);
    }
    node.reset(child);
  }
  return node;
}

std::vector<std::string> split(const std::string& key) {
  std::vector<std::string> out;
  std::stringstream s(key);
  std::string part;
  while (std::getline(s, part, '.')) out.push_back(part);
  return out;
}

/// Sets schema key `row` (items of lists of maps get one to three items) to a nasty value, or with
/// `valid`, to an extreme value inside its range.
std::string set_key(YAML::Node& doc, const FieldDoc& row, Rng& rng, bool valid) {
  const auto value_for = [&](const YAML::Node& current) {
    return valid ? in_range_value(row, rng) : nasty_value(row.type, current, rng);
  };
  const std::size_t list = row.key.find("[]");
  if (list != std::string::npos) {  // "channel.outages[].start_s": a list of items with this field
    const std::vector<std::string> parts = split(row.key.substr(0, list));
    YAML::Node parent = map_at(doc, std::vector<std::string>(parts.begin(), parts.end() - 1));
    YAML::Node items(YAML::NodeType::Sequence);
    const std::string field = row.key.substr(list + 3);
    const int n = static_cast<int>(rng.uniform_int(1, 3));
    for (int i = 0; i < n; ++i) {
      YAML::Node item(YAML::NodeType::Map);
      item[field] = value_for(YAML::Node());
      items.push_back(item);
    }
    parent[parts.back()] = items;
    return "set " + row.key + " (" + std::to_string(n) + " items) = " + YAML::Dump(items[0][field]);
  }
  const std::vector<std::string> parts = split(row.key);
  YAML::Node parent = map_at(doc, std::vector<std::string>(parts.begin(), parts.end() - 1));
  const YAML::Node value = value_for(parent[parts.back()]);
  parent[parts.back()] = value;
  return "set " + row.key + " = " + YAML::Dump(value);
}

/// Every key path present in `node` (maps only), for the structural mutations.
void present_keys(const YAML::Node& node, const std::string& path, std::vector<std::string>& out) {
  if (!node.IsMap()) return;
  for (auto it = node.begin(); it != node.end(); ++it) {
    if (!it->first.IsScalar()) continue;
    const std::string key = path.empty() ? it->first.Scalar() : path + "." + it->first.Scalar();
    out.push_back(key);
    present_keys(it->second, key, out);
  }
}

std::string structural(YAML::Node& doc, Rng& rng) {
  std::vector<std::string> keys;
  present_keys(doc, "", keys);
  if (keys.empty()) return "no keys to change";
  const std::string key = pick(keys, rng);
  std::vector<std::string> parts = split(key);
  const std::string last = parts.back();
  parts.pop_back();
  YAML::Node parent = map_at(doc, parts);
  const YAML::Node value = YAML::Clone(parent[last]);
  switch (rng.uniform_int(0, 3)) {
    case 0:
      parent.remove(last);
      return "delete " + key;
    case 1: {  // misplaced: the same key and value in another map
      parent.remove(last);
      std::vector<std::string> maps{""};
      present_keys(doc, "", maps);
      const std::string where = pick(maps, rng);
      YAML::Node target = where.empty() ? doc : map_at(doc, split(where));
      target[last] = value;
      return "move " + key + " into '" + where + "'";
    }
    case 2: {
      YAML::Node wrapped(YAML::NodeType::Sequence);
      wrapped.push_back(value);
      parent[last] = rng.bernoulli(0.5) ? wrapped : YAML::Load("{" + last + ": 1}");
      return "nest " + key + " wrongly";
    }
    default:
      parent[last] = other_type(rng);
      return "swap the type of " + key;
  }
}

/// Scripted robots, some with points outside the workspace or inside walls.
std::string add_script(YAML::Node& doc, Rng& rng) {
  const int n = static_cast<int>(rng.uniform_int(0, 4));
  YAML::Node script(YAML::NodeType::Sequence);
  auto coord = [&] { return rng.bernoulli(0.2) ? nasty_number(rng, "") : std::to_string(rng.uniform(-20.0, 20.0)); };
  for (int i = 0; i < n; ++i) {
    YAML::Node r(YAML::NodeType::Map);
    YAML::Node start(YAML::NodeType::Sequence);
    start.push_back(coord());
    start.push_back(coord());
    start.push_back(std::to_string(rng.uniform(-2.0, 8.0)));
    r["start"] = start;
    YAML::Node goals(YAML::NodeType::Sequence);
    for (int g = 0, k = static_cast<int>(rng.uniform_int(0, 3)); g < k; ++g) {
      YAML::Node p(YAML::NodeType::Sequence);
      for (int c = 0; c < 3; ++c) p.push_back(c == 2 ? std::to_string(rng.uniform(-6.0, 8.0)) : coord());
      goals.push_back(p);
    }
    r["goals"] = goals;
    script.push_back(r);
  }
  doc["script"] = script;
  if (rng.bernoulli(0.7)) doc["robots"] = std::max(1, n);
  return "script of " + std::to_string(n) + " robots";
}

/// Damage to the text: a repeated key line, a cut, stray bytes.
std::string damage_text(std::string& text, Rng& rng) {
  std::vector<std::size_t> starts{0};
  for (std::size_t i = 0; i + 1 < text.size(); ++i)
    if (text[i] == '\n') starts.push_back(i + 1);
  const std::size_t line = pick(starts, rng);
  const std::size_t end = std::min(text.find('\n', line), text.size());
  switch (rng.uniform_int(0, 3)) {
    case 0:
      text.insert(end, "\n" + text.substr(line, end - line));
      return "repeat the line at byte " + std::to_string(line);
    case 1: {
      const auto at = static_cast<std::size_t>(rng.uniform_int(0, static_cast<std::int64_t>(text.size())));
      text.resize(at);
      return "truncate at byte " + std::to_string(at);
    }
    case 2: {
      static const std::vector<std::string> junk = {"\t", ":", "- ", "&a ", "*a", "{", "]", "\"", "\xff", std::string(1, '\0'),
                                                    "!!binary ", "<<: ", "? ", "%YAML 1.1\n", "---\n"};
      const auto at = static_cast<std::size_t>(rng.uniform_int(0, static_cast<std::int64_t>(text.size())));
      const std::string j = pick(junk, rng);
      text.insert(at, j);
      return "insert " + YAML::Dump(YAML::Node(j)) + " at byte " + std::to_string(at);
    }
    default:
      text.insert(line, "  ");
      return "indent the line at byte " + std::to_string(line);
  }
}

}  // namespace

Mutant mutate_scenario(const std::string& text, Rng& rng) {
  YAML::Node doc = YAML::Load(text);
  if (!doc.IsMap()) doc = YAML::Node(YAML::NodeType::Map);
  Mutant m;
  const int edits = rng.bernoulli(0.7) ? 1 : rng.bernoulli(0.66) ? 2 : 3;
  std::vector<std::string> described;
  bool damage = false;
  for (int e = 0; e < edits; ++e) {
    const double r = rng.uniform01();
    if (r < 0.35) described.push_back(set_key(doc, pick(schema(), rng), rng, false));
    else if (r < 0.7) described.push_back(set_key(doc, pick(schema(), rng), rng, true));
    else if (r < 0.88) described.push_back(structural(doc, rng));
    else if (r < 0.93) described.push_back(add_script(doc, rng));
    else damage = true;
  }
  YAML::Emitter out;
  out << doc;
  m.text = std::string(out.c_str()) + "\n";
  if (damage) described.push_back(damage_text(m.text, rng));
  for (const std::string& d : described) m.description += (m.description.empty() ? "" : "; ") + d;
  return m;
}

}  // namespace mrnav::fuzz
