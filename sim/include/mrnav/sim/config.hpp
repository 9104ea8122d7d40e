// Strict YAML loading and writing of parameter structs described by visit_fields
// (mrnav/core/fields.hpp): unknown keys, duplicate keys, wrong types and out-of-range values are
// ConfigErrors that name the file, line, column, key path and what was expected.
#pragma once

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

#include "mrnav/core/error.hpp"
#include "mrnav/core/fields.hpp"

namespace mrnav::sim {

/// Largest parameter file read [bytes]: its parse takes about ten times this in memory.
inline constexpr std::uintmax_t kMaxYamlFileBytes = std::uintmax_t{16} << 20;

/// Parses a YAML file (one document; an empty file is a null node). Throws ConfigError for a
/// missing, unreadable, not regular (a device, a pipe) or oversized file and for YAML syntax
/// errors (with their line and column).
YAML::Node parse_yaml_file(const std::string& path);
/// Parses YAML text; `name` stands for the file in error messages.
YAML::Node parse_yaml_string(const std::string& text, const std::string& name = "<string>");

namespace config_detail {

/// One key of a YAML map, in document order.
struct Entry {
  std::string key;
  YAML::Node key_node;
  YAML::Node value;
};

/// The node's own mark, or `fallback` when it has none (null values).
YAML::Mark mark_of(const YAML::Node& node, const YAML::Mark& fallback);
[[noreturn]] void fail(const std::string& file, const YAML::Mark& mark, const std::string& key,
                       const std::string& message);
/// "key 'k': expected <expected>, got <what the node is>".
[[noreturn]] void fail_expected(const std::string& file, const YAML::Node& node,
                                const YAML::Mark& fallback, const std::string& key,
                                const std::string& expected);
/// The entries of a map, after rejecting non-string keys, duplicates and keys not in `valid`.
std::vector<Entry> map_entries(const std::string& file, const YAML::Node& map,
                               const YAML::Mark& fallback, const std::string& path,
                               const std::vector<std::string_view>& valid);
/// Where `key` (a dotted path relative to `root`: "maze.cell_size_m", "script[2].goals[0]") is
/// written under `root`: the mark of the deepest part of the path present in the document (the
/// key itself, or the key of the map that would hold it), or `fallback` when not even its first
/// part is.
YAML::Mark find_key_mark(const YAML::Node& root, const std::string& key, const YAML::Mark& fallback);
/// The closest candidate to `word` if it is close enough to be a likely typo, else "".
std::string suggest(std::string_view word, const std::vector<std::string_view>& candidates);

enum class Parse { Ok, Malformed, OutOfRange };
/// Scalar readers (plain scalars only: a quoted "8" is a string, not a number).
Parse parse_bool(const YAML::Node& node, bool& out);
Parse parse_int64(const YAML::Node& node, std::int64_t& out);
Parse parse_uint64(const YAML::Node& node, std::uint64_t& out);
Parse parse_double(const YAML::Node& node, double& out);

template <class S>
void read_struct(const std::string& file, const YAML::Node& node, const YAML::Mark& fallback,
                 const std::string& path, S& s);

template <class T, class Spec>
void read_value(const std::string& file, const YAML::Node& node, const YAML::Mark& fallback,
                const std::string& key, T& out, const Spec& spec) {
  using namespace mrnav::fields;
  const auto expected = [&] { return expected_phrase<T>(spec); };
  if constexpr (is_optional<T>::value) {
    if (node.IsNull()) {
      out.reset();
      return;
    }
    typename T::value_type v = out ? *out : typename T::value_type{};
    read_value(file, node, fallback, key, v, spec);
    out = std::move(v);
  } else if constexpr (std::is_same_v<T, bool>) {
    if (parse_bool(node, out) != Parse::Ok) fail_expected(file, node, fallback, key, expected());
  } else if constexpr (std::is_enum_v<T>) {
    const T* e = node.IsScalar() ? spec.value_of(node.Scalar()) : nullptr;
    if (!e) {
      std::string hint;
      if (node.IsScalar()) {
        std::vector<std::string_view> names;
        for (const auto& entry : spec.entries) names.push_back(entry.second);
        const std::string s = suggest(node.Scalar(), names);
        if (!s.empty()) hint = " (did you mean '" + s + "'?)";
      }
      fail_expected(file, node, fallback, key, expected() + hint);
    }
    out = *e;
  } else if constexpr (std::is_integral_v<T>) {
    using Wide = std::conditional_t<std::is_signed_v<T>, std::int64_t, std::uint64_t>;
    Wide v{};
    Parse p;
    if constexpr (std::is_signed_v<T>) p = parse_int64(node, v);
    else p = parse_uint64(node, v);
    if constexpr (sizeof(T) < sizeof(Wide)) {  // narrower than 64 bits: check its limits
      if (p == Parse::Ok && v > static_cast<Wide>(std::numeric_limits<T>::max()))
        p = Parse::OutOfRange;
      if constexpr (std::is_signed_v<T>) {
        if (p == Parse::Ok && v < static_cast<Wide>(std::numeric_limits<T>::min()))
          p = Parse::OutOfRange;
      }
    }
    if (p == Parse::OutOfRange)
      fail_expected(file, node, fallback, key, expected() + " that fits in " + type_name<T>());
    if (p != Parse::Ok) fail_expected(file, node, fallback, key, expected());
    if constexpr (std::is_same_v<Spec, Range>) {
      if (!spec.contains(static_cast<double>(v)))
        fail_expected(file, node, fallback, key, expected());
    }
    out = static_cast<T>(v);
  } else if constexpr (std::is_floating_point_v<T>) {
    double v = 0.0;
    const Parse p = parse_double(node, v);
    if (p == Parse::OutOfRange)
      fail_expected(file, node, fallback, key, expected() + " (out of double range)");
    if (p != Parse::Ok) fail_expected(file, node, fallback, key, expected());
    if (std::isnan(v) || !finite_allowed(v, spec))
      fail_expected(file, node, fallback, key, "a finite number" + range_suffix(spec));
    if constexpr (std::is_same_v<Spec, Range>) {
      if (!spec.contains(v)) fail_expected(file, node, fallback, key, expected());
    }
    out = static_cast<T>(v);
  } else if constexpr (std::is_same_v<T, std::string>) {
    if (!node.IsScalar()) fail_expected(file, node, fallback, key, expected());
    out = node.Scalar();
  } else if constexpr (is_fixed_vector<T>::value) {
    constexpr int n = T::RowsAtCompileTime;
    if (!node.IsSequence() || node.size() != static_cast<std::size_t>(n))
      fail_expected(file, node, fallback, key, expected());
    const YAML::Mark here = mark_of(node, fallback);
    T v = out;
    for (int i = 0; i < n; ++i) {
      typename T::Scalar c = v(i);
      read_value(file, node[static_cast<std::size_t>(i)], here,
                 index_key(key, static_cast<std::size_t>(i)), c, spec);
      v(i) = c;
    }
    out = v;
  } else if constexpr (is_std_vector<T>::value) {
    if (!node.IsSequence()) fail_expected(file, node, fallback, key, expected());
    const YAML::Mark here = mark_of(node, fallback);
    T items;
    items.reserve(node.size());
    for (std::size_t i = 0; i < node.size(); ++i) {
      typename T::value_type item{};
      read_value(file, node[i], here, index_key(key, i), item, spec);
      items.push_back(std::move(item));
    }
    out = std::move(items);
  } else {
    read_struct(file, node, fallback, key, out);
  }
}

/// Visitor that reads the present keys of one map into a struct.
struct Reader {
  const std::string* file;
  const std::vector<Entry>* entries;
  std::string path;
  template <class T, class Spec = NoSpec>
  void field(std::string_view name, T& value, std::string_view, const Spec& spec = Spec{}) {
    fields::check_spec<T, Spec>();
    for (const Entry& e : *entries) {
      if (e.key == name) {
        read_value(*file, e.value, e.key_node.Mark(), fields::join_key(path, name), value, spec);
        return;
      }
    }
  }
};

/// A null node (nothing written under the key, or an empty document) keeps every default.
template <class S>
void read_struct(const std::string& file, const YAML::Node& node, const YAML::Mark& fallback,
                 const std::string& path, S& s) {
  const YAML::Mark here = node.IsDefined() ? mark_of(node, fallback) : fallback;
  if (node.IsDefined() && !node.IsNull()) {
    const std::vector<std::string_view> names = fields::field_names(s);
    if (!node.IsMap()) fail_expected(file, node, fallback, path, "a map");
    const std::vector<Entry> entries = map_entries(file, node, fallback, path, names);
    Reader reader{&file, &entries, path};
    s.visit_fields(reader);
  }
  try {
    fields::run_validate(s, path, file, here.line + 1, here.column + 1);
  } catch (const ConfigError& e) {
    // A check that names a key inside this map points at the line of that key.
    if (e.key().size() <= path.size() || !node.IsDefined()) throw;
    const std::string inner = e.key().substr(path.empty() ? 0 : path.size() + 1);
    fail(file, find_key_mark(node, inner, here), e.key(), e.message());
  }
}

template <class S>
void write_struct(YAML::Emitter& out, const S& s, bool comments);

template <class T, class Spec>
void write_value(YAML::Emitter& out, const T& v, const Spec& spec, bool comments) {
  using namespace mrnav::fields;
  if constexpr (std::is_same_v<T, bool>) {
    out << v;
  } else if constexpr (std::is_enum_v<T>) {
    const std::string_view* name = spec.name_of(v);
    if (!name)
      throw std::invalid_argument("to_yaml: enum value " +
                                  format_integer(static_cast<std::underlying_type_t<T>>(v)) +
                                  " has no name (valid: " + spec.list() + ")");
    out << std::string(*name);
  } else if constexpr (std::is_integral_v<T>) {
    if constexpr (std::is_signed_v<T>) out << static_cast<long long>(v);
    else out << static_cast<unsigned long long>(v);
  } else if constexpr (std::is_floating_point_v<T>) {
    out << format_number(static_cast<double>(v));
  } else if constexpr (std::is_same_v<T, std::string>) {
    out << YAML::DoubleQuoted << v;
  } else if constexpr (is_fixed_vector<T>::value) {
    out << YAML::Flow << YAML::BeginSeq;
    for (int i = 0; i < T::RowsAtCompileTime; ++i) write_value(out, v(i), spec, comments);
    out << YAML::EndSeq;
  } else if constexpr (is_std_vector<T>::value) {
    if (v.empty() || !has_visit_fields<typename T::value_type>::value) out << YAML::Flow;
    out << YAML::BeginSeq;
    for (const auto& item : v) write_value(out, item, spec, comments);
    out << YAML::EndSeq;
  } else if constexpr (is_optional<T>::value) {
    if (v) write_value(out, *v, spec, comments);
    else out << YAML::Null;
  } else {
    write_struct(out, v, comments);
  }
}

/// Visitor that writes one map.
struct Writer {
  YAML::Emitter* out;
  bool comments;
  template <class T, class Spec = NoSpec>
  void field(std::string_view name, T& value, std::string_view doc, const Spec& spec = Spec{}) {
    fields::check_spec<T, Spec>();
    *out << YAML::Key << std::string(name) << YAML::Value;
    write_value(*out, value, spec, comments);
    if (comments && !doc.empty() && !fields::has_visit_fields<T>::value &&
        !fields::is_struct_list<T>::value && !fields::is_struct_optional<T>::value)
      *out << YAML::Comment(std::string(doc));
  }
};

template <class S>
void write_struct(YAML::Emitter& out, const S& s, bool comments) {
  out << YAML::BeginMap;
  Writer w{&out, comments};
  const_cast<S&>(s).visit_fields(w);
  out << YAML::EndMap;
}

}  // namespace config_detail

/// Overrides the fields of `params` given in `node` (a map; null keeps everything), checking
/// keys, types, ranges and validate(). `file` names the source in errors; `root` is the key path
/// of `node` within its document ("" for the whole document, "channel" for a section). Strong
/// guarantee: on error `params` is unchanged.
template <class S>
void load_yaml(const YAML::Node& node, S& params, const std::string& file = "<yaml>",
               const std::string& root = {}) {
  S loaded = params;
  config_detail::read_struct(file, node, YAML::Mark::null_mark(), root, loaded);
  params = std::move(loaded);
}

/// Default parameters overridden by the keys present in a YAML text.
template <class S>
S load_yaml_string(const std::string& text, const std::string& name = "<string>") {
  S params{};
  load_yaml(parse_yaml_string(text, name), params, name);
  return params;
}

/// Default parameters overridden by the keys present in a YAML file.
template <class S>
S load_yaml_file(const std::string& path) {
  S params{};
  load_yaml(parse_yaml_file(path), params, path);
  return params;
}

/// The parameters as YAML that loads back to exactly the same values (numbers are written in
/// their shortest exact form). With `comments`, each scalar field carries its description.
template <class S>
std::string to_yaml(const S& params, bool comments = false) {
  YAML::Emitter out;
  config_detail::write_struct(out, params, comments);
  if (!out.good()) throw std::logic_error("to_yaml: " + out.GetLastError());
  return std::string(out.c_str()) + "\n";
}

/// Writes `text` to `path`; throws ConfigError when the file cannot be written.
void write_text_file(const std::string& path, const std::string& text);

/// to_yaml(params) into a file (the effective parameters of a run).
template <class S>
void save_yaml_file(const std::string& path, const S& params, bool comments = false) {
  write_text_file(path, to_yaml(params, comments));
}

}  // namespace mrnav::sim
