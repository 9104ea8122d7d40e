// Non-template parts of the strict YAML parameter loader: parsing, scalar readers, key checks
// with "did you mean" suggestions, and error formatting.
#include "mrnav/sim/config.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace mrnav::sim {

namespace {

using config_detail::Parse;

std::string describe_node(const YAML::Node& node) {
  if (!node.IsDefined()) return "nothing";
  if (node.IsNull()) return "null";
  if (node.IsScalar()) {
    if (node.Tag() == "!") return "the string \"" + node.Scalar() + "\"";
    return "'" + node.Scalar() + "'";
  }
  if (node.IsSequence()) {
    const std::size_t n = node.size();
    return "a list of " + std::to_string(n) + (n == 1 ? " item" : " items");
  }
  return "a map";
}

/// Plain (unquoted) scalar: only those can be numbers or booleans.
bool is_plain_scalar(const YAML::Node& node) { return node.IsScalar() && node.Tag() != "!"; }

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

/// Optimal-string-alignment edit distance (a swap of neighbours counts as one edit).
std::size_t edit_distance(const std::string& a, const std::string& b) {
  const std::size_t n = a.size(), m = b.size();
  std::vector<std::vector<std::size_t>> d(n + 1, std::vector<std::size_t>(m + 1));
  for (std::size_t i = 0; i <= n; ++i) d[i][0] = i;
  for (std::size_t j = 0; j <= m; ++j) d[0][j] = j;
  for (std::size_t i = 1; i <= n; ++i) {
    for (std::size_t j = 1; j <= m; ++j) {
      const std::size_t cost = a[i - 1] == b[j - 1] ? 0 : 1;
      d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + cost});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1])
        d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
    }
  }
  return d[n][m];
}

/// Integer text in base 10, or 0x.. (hex) / 0o.. (octal) as YAML 1.2 allows; optional sign.
template <class I>
Parse parse_integer_text(std::string_view s, I& out) {
  bool negative = false;
  if (!s.empty() && (s[0] == '+' || s[0] == '-')) {
    negative = s[0] == '-';
    s.remove_prefix(1);
  }
  int base = 10;
  if (s.size() > 2 && s[0] == '0' && (s[1] == 'x' || s[1] == 'X')) {
    base = 16;
    s.remove_prefix(2);
  } else if (s.size() > 2 && s[0] == '0' && (s[1] == 'o' || s[1] == 'O')) {
    base = 8;
    s.remove_prefix(2);
  }
  if (s.empty() || s[0] == '+' || s[0] == '-') return Parse::Malformed;
  std::uint64_t magnitude = 0;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), magnitude, base);
  if (r.ptr != s.data() + s.size()) return Parse::Malformed;
  if (r.ec == std::errc::result_out_of_range) return Parse::OutOfRange;
  if (r.ec != std::errc()) return Parse::Malformed;
  if constexpr (std::is_signed_v<I>) {
    constexpr std::uint64_t max_pos = static_cast<std::uint64_t>(INT64_MAX);
    if (negative) {
      if (magnitude > max_pos + 1) return Parse::OutOfRange;
      out = magnitude == max_pos + 1 ? INT64_MIN : -static_cast<std::int64_t>(magnitude);
    } else {
      if (magnitude > max_pos) return Parse::OutOfRange;
      out = static_cast<std::int64_t>(magnitude);
    }
  } else {
    if (negative && magnitude != 0) return Parse::Malformed;
    out = magnitude;
  }
  return Parse::Ok;
}

}  // namespace

YAML::Node parse_yaml_string(const std::string& text, const std::string& name) {
  std::vector<YAML::Node> docs;
  try {
    docs = YAML::LoadAll(text);
  } catch (const YAML::Exception& e) {
    const int line = e.mark.is_null() ? 0 : e.mark.line + 1;
    const int column = e.mark.is_null() ? 0 : e.mark.column + 1;
    throw ConfigError("YAML syntax error: " + e.msg, name, line, column);
  }
  if (docs.empty()) return YAML::Node();
  if (docs.size() > 1) {
    const YAML::Mark m = docs[1].Mark();
    throw ConfigError("expected one YAML document, found " + std::to_string(docs.size()), name,
                      m.is_null() ? 0 : m.line + 1, m.is_null() ? 0 : m.column + 1);
  }
  return docs[0];
}

YAML::Node parse_yaml_file(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw ConfigError("file not found", path);
  if (std::filesystem::is_directory(path, ec))
    throw ConfigError("is a directory, not a YAML file", path);
  // A device or a pipe could block the reader or never end.
  if (!std::filesystem::is_regular_file(path, ec)) throw ConfigError("not a regular file", path);
  const std::uintmax_t size = std::filesystem::file_size(path, ec);
  if (ec || size > kMaxYamlFileBytes)
    throw ConfigError("larger than " + std::to_string(kMaxYamlFileBytes >> 20) + " MiB; a parameter file is far smaller",
                      path);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError("cannot open file for reading", path);
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw ConfigError("error while reading the file", path);
  return parse_yaml_string(text.str(), path);
}

void write_text_file(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) throw ConfigError("cannot open file for writing", path);
  out << text;
  out.close();
  if (!out) throw ConfigError("error while writing the file", path);
}

namespace config_detail {

YAML::Mark mark_of(const YAML::Node& node, const YAML::Mark& fallback) {
  if (!node.IsDefined() || node.IsNull()) return fallback;
  const YAML::Mark m = node.Mark();
  return m.is_null() ? fallback : m;
}

void fail(const std::string& file, const YAML::Mark& mark, const std::string& key,
          const std::string& message) {
  const bool known = !mark.is_null() && mark.line >= 0;
  throw ConfigError(message, file, known ? mark.line + 1 : 0, known ? mark.column + 1 : 0, key);
}

void fail_expected(const std::string& file, const YAML::Node& node, const YAML::Mark& fallback,
                   const std::string& key, const std::string& expected) {
  fail(file, mark_of(node, fallback), key,
       fields::key_prefix(key) + "expected " + expected + ", got " + describe_node(node));
}

YAML::Mark find_key_mark(const YAML::Node& root, const std::string& key, const YAML::Mark& fallback) {
  // Node::reset rebinds a handle; Node::operator= would overwrite the document's node instead.
  YAML::Node node;
  node.reset(root);
  YAML::Mark mark = fallback;
  std::size_t i = 0;
  while (i < key.size()) {
    YAML::Node next;
    bool found = false;
    if (key[i] == '[') {  // list item "[n]"
      const std::size_t close = key.find(']', i);
      if (close == std::string::npos || !node.IsSequence()) break;
      std::size_t index = 0;
      const auto r = std::from_chars(key.data() + i + 1, key.data() + close, index);
      if (r.ec != std::errc() || index >= node.size()) break;
      next.reset(node[index]);
      mark = mark_of(next, mark);
      found = true;
      i = close + 1;
    } else {  // map key up to the next '.' or '['
      const std::size_t end = std::min(key.find('.', i), key.find('[', i));
      const std::string name = key.substr(i, end == std::string::npos ? std::string::npos : end - i);
      if (!node.IsMap()) break;
      for (auto it = node.begin(); it != node.end() && !found; ++it) {
        if (it->first.IsScalar() && it->first.Scalar() == name) {
          next.reset(it->second);
          mark = mark_of(it->first, mark);
          found = true;
        }
      }
      i = end == std::string::npos ? key.size() : end;
    }
    if (!found) break;
    node.reset(next);
    if (i < key.size() && key[i] == '.') ++i;
  }
  return mark;
}

std::string suggest(std::string_view word, const std::vector<std::string_view>& candidates) {
  const std::string w = lower(word);
  const std::size_t limit = w.size() <= 3 ? 1 : w.size() <= 6 ? 2 : 3;
  std::size_t best = limit + 1;
  std::string_view best_name;
  for (std::string_view c : candidates) {
    const std::size_t d = edit_distance(w, lower(c));
    if (d < best) {
      best = d;
      best_name = c;
    }
  }
  return std::string(best_name);
}

std::vector<Entry> map_entries(const std::string& file, const YAML::Node& map,
                               const YAML::Mark& fallback, const std::string& path,
                               const std::vector<std::string_view>& valid) {
  std::vector<Entry> entries;
  entries.reserve(map.size());
  for (auto it = map.begin(); it != map.end(); ++it) {
    const YAML::Node key_node = it->first;
    if (!key_node.IsScalar())
      fail_expected(file, key_node, mark_of(map, fallback), path, "a string key");
    const std::string key = key_node.Scalar();
    const std::string full = fields::join_key(path, key);
    for (const Entry& e : entries) {
      if (e.key == key) {
        const YAML::Mark first = e.key_node.Mark();
        fail(file, key_node.Mark(), full,
             "duplicate key '" + key + "'" +
                 (first.is_null() ? "" : " (first given at line " + std::to_string(first.line + 1) + ")"));
      }
    }
    if (std::find(valid.begin(), valid.end(), key) == valid.end()) {
      std::string message = "unknown key '" + key + "'";
      if (!path.empty()) message += " in '" + path + "'";
      if (valid.empty()) {
        message += " (this map takes no keys)";
      } else {
        message += " (valid keys: ";
        for (std::size_t i = 0; i < valid.size(); ++i)
          message += (i ? ", " : "") + std::string(valid[i]);
        const std::string s = suggest(key, valid);
        if (!s.empty()) message += "; did you mean '" + s + "'?";
        message += ")";
      }
      fail(file, key_node.Mark(), full, message);
    }
    entries.push_back(Entry{key, key_node, it->second});
  }
  return entries;
}

Parse parse_bool(const YAML::Node& node, bool& out) {
  if (!is_plain_scalar(node)) return Parse::Malformed;
  const std::string& s = node.Scalar();
  if (s == "true" || s == "True" || s == "TRUE") {
    out = true;
    return Parse::Ok;
  }
  if (s == "false" || s == "False" || s == "FALSE") {
    out = false;
    return Parse::Ok;
  }
  return Parse::Malformed;
}

Parse parse_int64(const YAML::Node& node, std::int64_t& out) {
  if (!is_plain_scalar(node)) return Parse::Malformed;
  return parse_integer_text(node.Scalar(), out);
}

Parse parse_uint64(const YAML::Node& node, std::uint64_t& out) {
  if (!is_plain_scalar(node)) return Parse::Malformed;
  return parse_integer_text(node.Scalar(), out);
}

Parse parse_double(const YAML::Node& node, double& out) {
  if (!is_plain_scalar(node)) return Parse::Malformed;
  std::string_view s = node.Scalar();
  if (s == ".inf" || s == ".Inf" || s == ".INF" || s == "+.inf" || s == "+.Inf" || s == "+.INF") {
    out = std::numeric_limits<double>::infinity();
    return Parse::Ok;
  }
  if (s == "-.inf" || s == "-.Inf" || s == "-.INF") {
    out = -std::numeric_limits<double>::infinity();
    return Parse::Ok;
  }
  if (s == ".nan" || s == ".NaN" || s == ".NAN") {
    out = std::numeric_limits<double>::quiet_NaN();
    return Parse::Ok;
  }
  // YAML 1.2 core schema: [-+]?(\.[0-9]+|[0-9]+(\.[0-9]*)?)([eE][-+]?[0-9]+)?
  if (!s.empty() && s[0] == '+') s.remove_prefix(1);
  const std::size_t start = !s.empty() && s[0] == '-' ? 1 : 0;
  bool digit = false;
  for (std::size_t i = start; i < s.size(); ++i) {
    const char c = s[i];
    if (c >= '0' && c <= '9') digit = true;
    else if (c != '.' && c != 'e' && c != 'E' && !((c == '+' || c == '-') && i > start))
      return Parse::Malformed;
  }
  if (!digit) return Parse::Malformed;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), out, std::chars_format::general);
  if (r.ptr != s.data() + s.size()) return Parse::Malformed;
  if (r.ec == std::errc::result_out_of_range) return Parse::OutOfRange;
  if (r.ec != std::errc()) return Parse::Malformed;
  return Parse::Ok;
}

}  // namespace config_detail
}  // namespace mrnav::sim
