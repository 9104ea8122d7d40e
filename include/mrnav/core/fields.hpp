// Parameter field descriptions. A parameter struct lists its fields once, in a member template
// `visit_fields(V& v)`, and visitors use that list to load, check, write and document the struct.
// This header holds the vocabulary (ranges, enum name tables), the in-memory checker, the JSON
// writer and the reference-doc generator; the YAML loader/writer is mrnav/sim/config.hpp (the core
// does not depend on yaml-cpp).
//
//   struct Window {
//     double start_s = 0.0;  ///< start [s], >= 0
//     double end_s = 0.0;    ///< end [s], >= start_s
//     template <class V> void visit_fields(V& v) {
//       v.field("start_s", start_s, "start of the window [s]", range::non_negative());
//       v.field("end_s", end_s, "end of the window [s]", range::non_negative());
//     }
//     void validate() const { if (end_s < start_s) throw std::invalid_argument("end_s < start_s"); }
//   };
//
// `v.field(name, value, description[, spec])`: spec is a Range (numbers, and each component or
// element of vectors and lists of numbers), an EnumNames<E> (required for enums), RunningMax (a
// counter that add_fields combines by taking the larger value), or nothing.
// Field types: bool, integers, float/double, std::string, enums, fixed-size Eigen column vectors,
// std::vector<T>, std::optional<T> (null = empty) and nested structs (having visit_fields), in any
// nesting. An optional `void validate() const` member does cross-field checks by throwing.
#pragma once

#include <Eigen/Core>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <exception>
#include <initializer_list>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <system_error>
#include <type_traits>
#include <utility>
#include <vector>

#include "mrnav/core/error.hpp"

namespace mrnav {

// ---- ranges ---------------------------------------------------------------------------------

/// Valid interval of a number, open or closed at each end; infinite ends mean "unbounded".
/// Numbers are finite: +-inf is accepted only by a range made with or_infinite() (and only where
/// the interval reaches it), since a parameter that is infinite by accident turns into an
/// overflowing time, count or size further on. NaN is in no range.
struct Range {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = false;
  bool hi_open = false;
  bool infinite_ok = false;  ///< +-inf is a valid value (e.g. "no cap")

  bool contains(double x) const {
    if (std::isnan(x)) return false;
    if (std::isinf(x) && !infinite_ok) return false;
    if (lo_open ? !(x > lo) : !(x >= lo)) return false;
    if (hi_open ? !(x < hi) : !(x <= hi)) return false;
    return true;
  }
  /// The same interval, with +-inf accepted where it reaches them.
  Range or_infinite() const {
    Range r = *this;
    r.infinite_ok = true;
    return r;
  }
  bool unbounded() const {
    return std::isinf(lo) && lo < 0 && std::isinf(hi) && hi > 0 && !infinite_ok;
  }
  /// "> 0", ">= 1", "<= 5", "in [0, 1]", "in (0, 1]", ">= 0 or .inf", or "" when unbounded.
  std::string describe() const;
};

namespace range {
inline constexpr double kInf = std::numeric_limits<double>::infinity();
inline Range positive() { return {0.0, kInf, true, false}; }
inline Range non_negative() { return {0.0, kInf, false, false}; }
inline Range at_least(double a) { return {a, kInf, false, false}; }
inline Range greater_than(double a) { return {a, kInf, true, false}; }
inline Range at_most(double b) { return {-kInf, b, false, false}; }
inline Range less_than(double b) { return {-kInf, b, false, true}; }
/// Closed interval [a, b].
inline Range in(double a, double b) { return {a, b, false, false}; }
/// Open interval (a, b).
inline Range in_open(double a, double b) { return {a, b, true, true}; }
/// Half-open intervals (a, b] and [a, b).
inline Range in_open_closed(double a, double b) { return {a, b, true, false}; }
inline Range in_closed_open(double a, double b) { return {a, b, false, true}; }
/// [0, 1].
inline Range probability() { return {0.0, 1.0, false, false}; }
}  // namespace range

// ---- enum name tables -----------------------------------------------------------------------

/// The names of an enum's values, as written in parameter files.
template <class E>
struct EnumNames {
  static_assert(std::is_enum_v<E>, "EnumNames is for enums");
  std::vector<std::pair<E, std::string_view>> entries;

  const std::string_view* name_of(E e) const {
    for (const auto& [value, name] : entries)
      if (value == e) return &name;
    return nullptr;
  }
  const E* value_of(std::string_view s) const {
    for (const auto& [value, name] : entries)
      if (name == s) return &value;
    return nullptr;
  }
  /// "fast, slow"
  std::string list() const {
    std::string out;
    for (const auto& entry : entries) {
      if (!out.empty()) out += ", ";
      out += entry.second;
    }
    return out;
  }
};

/// `enum_names<Mode>({{Mode::Fast, "fast"}, {Mode::Slow, "slow"}})`
template <class E>
EnumNames<E> enum_names(std::initializer_list<std::pair<E, std::string_view>> entries) {
  return EnumNames<E>{std::vector<std::pair<E, std::string_view>>(entries)};
}

/// The name of `e` in `names`, or "?" when it has none.
template <class E>
std::string_view enum_to_string(const EnumNames<E>& names, E e) {
  const std::string_view* n = names.name_of(e);
  return n ? *n : std::string_view("?");
}

/// No spec given for a field.
struct NoSpec {};

/// Spec of a counter that holds the largest value seen rather than a total: add_fields keeps the
/// larger of two such values where it adds every other field.
struct RunningMax {};

// ---- type traits ----------------------------------------------------------------------------

namespace fields {

/// A visitor that accepts every field (used to detect visit_fields).
struct AnyVisitor {
  template <class... A>
  void field(A&&...) {}
};

template <class T>
struct is_std_vector : std::false_type {};
template <class T, class A>
struct is_std_vector<std::vector<T, A>> : std::true_type {};

template <class T>
struct is_optional : std::false_type {};
template <class T>
struct is_optional<std::optional<T>> : std::true_type {};

/// Fixed-size Eigen column vector (Vector3d, Vector2d, Matrix<double, 6, 1>, ...).
template <class T>
struct is_fixed_vector : std::false_type {};
template <class S, int N, int O, int MR, int MC>
struct is_fixed_vector<Eigen::Matrix<S, N, 1, O, MR, MC>> : std::bool_constant<(N > 0)> {};

template <class T, class = void>
struct has_visit_fields : std::false_type {};
template <class T>
struct has_visit_fields<T, std::void_t<decltype(std::declval<T&>().visit_fields(
                               std::declval<AnyVisitor&>()))>> : std::true_type {};

template <class T, class = void>
struct has_validate : std::false_type {};
template <class T>
struct has_validate<T, std::void_t<decltype(std::declval<const T&>().validate())>>
    : std::true_type {};

/// std::vector / std::optional of a struct with visit_fields.
template <class T, class = void>
struct is_struct_list : std::false_type {};
template <class T>
struct is_struct_list<T, std::enable_if_t<is_std_vector<T>::value>>
    : has_visit_fields<typename T::value_type> {};
template <class T, class = void>
struct is_struct_optional : std::false_type {};
template <class T>
struct is_struct_optional<T, std::enable_if_t<is_optional<T>::value>>
    : has_visit_fields<typename T::value_type> {};

template <class T>
constexpr bool is_number_v = std::is_arithmetic_v<T> && !std::is_same_v<T, bool>;

/// The scalar at the bottom of vectors/optionals (double for std::vector<Eigen::Vector3d>).
template <class T, class = void>
struct leaf {
  using type = T;
};
template <class T>
struct leaf<T, std::enable_if_t<is_std_vector<T>::value || is_optional<T>::value>> {
  using type = typename leaf<typename T::value_type>::type;
};
template <class T>
struct leaf<T, std::enable_if_t<is_fixed_vector<T>::value>> {
  using type = typename leaf<typename T::Scalar>::type;
};
template <class T>
using leaf_t = typename leaf<T>::type;

/// Compile-time check that a field's type is supported and its spec fits it.
template <class T, class Spec>
constexpr void check_spec() {
  using L = leaf_t<T>;
  static_assert(std::is_arithmetic_v<L> || std::is_enum_v<L> || std::is_same_v<L, std::string> ||
                    has_visit_fields<L>::value,
                "unsupported field type: use bool, integers, floating point, std::string, enums, "
                "fixed-size Eigen vectors, std::vector, std::optional or a struct with "
                "visit_fields");
  if constexpr (std::is_enum_v<L>) {
    static_assert(std::is_same_v<Spec, EnumNames<L>>,
                  "an enum field needs its name table: v.field(name, value, doc, "
                  "enum_names<E>({...}))");
  } else if constexpr (std::is_same_v<Spec, Range>) {
    static_assert(is_number_v<L>, "a Range applies to numbers (and vectors/lists of numbers)");
  } else if constexpr (std::is_same_v<Spec, RunningMax>) {
    static_assert(is_number_v<T>, "RunningMax applies to a single number");
  } else {
    static_assert(std::is_same_v<Spec, NoSpec>, "a field spec is a Range, an EnumNames table or RunningMax");
  }
}

// ---- text helpers ---------------------------------------------------------------------------

/// Shortest text that reads back as exactly `x` (fixed notation for ordinary magnitudes);
/// YAML spellings .inf, -.inf, .nan for the non-finite values.
inline std::string format_number(double x) {
  if (std::isnan(x)) return ".nan";
  if (std::isinf(x)) return x > 0 ? ".inf" : "-.inf";
  char buf[400];
  const double a = std::fabs(x);
  const bool fixed = a == 0.0 || (a >= 1e-5 && a < 1e16);
  const auto r = fixed ? std::to_chars(buf, buf + sizeof buf, x, std::chars_format::fixed)
                       : std::to_chars(buf, buf + sizeof buf, x);
  return std::string(buf, r.ptr);
}

template <class T>
std::string format_integer(T x) {
  if constexpr (std::is_signed_v<T>)
    return std::to_string(static_cast<long long>(x));
  else
    return std::to_string(static_cast<unsigned long long>(x));
}

/// JSON string literal (also a valid YAML double-quoted scalar).
inline std::string quote(std::string_view s) {
  std::string out = "\"";
  for (char c : s) {
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\t': out += "\\t"; break;
      case '\r': out += "\\r"; break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          const char* hex = "0123456789abcdef";
          out += "\\u00";
          out += hex[(c >> 4) & 0xf];
          out += hex[c & 0xf];
        } else {
          out += c;
        }
    }
  }
  return out + "\"";
}

inline std::string join_key(const std::string& path, std::string_view name) {
  return path.empty() ? std::string(name) : path + "." + std::string(name);
}
inline std::string index_key(const std::string& path, std::size_t i) {
  return path + "[" + std::to_string(i) + "]";
}

/// "key 'a.b': " or "" for the whole document.
inline std::string key_prefix(const std::string& key) {
  return key.empty() ? std::string() : "key '" + key + "': ";
}

/// The message for a failed validate() of the struct at `key`.
inline std::string invalid_message(const std::string& key, const char* what) {
  return key_prefix(key) + "invalid parameters: " + what;
}

/// False for +-inf unless `spec` is a Range that accepts it (NaN is left to the range check).
template <class Spec>
bool finite_allowed(double x, const Spec& spec) {
  if (!std::isinf(x)) return true;
  if constexpr (std::is_same_v<Spec, Range>) return spec.infinite_ok;
  (void)spec;
  return false;
}

template <class Spec>
std::string range_suffix(const Spec& spec) {
  if constexpr (std::is_same_v<Spec, Range>) {
    if (!spec.unbounded()) return " " + spec.describe();
  }
  (void)spec;
  return {};
}

/// What a field of type T accepts, for error messages: "a number > 0", "one of: fast, slow".
template <class T, class Spec>
std::string expected_phrase(const Spec& spec) {
  if constexpr (std::is_same_v<T, bool>) {
    return "true or false";
  } else if constexpr (std::is_enum_v<T>) {
    return "one of: " + spec.list();
  } else if constexpr (std::is_integral_v<T>) {
    return std::string(std::is_signed_v<T> ? "an integer" : "a non-negative integer") +
           range_suffix(spec);
  } else if constexpr (std::is_floating_point_v<T>) {
    return "a number" + range_suffix(spec);
  } else if constexpr (std::is_same_v<T, std::string>) {
    return "a string";
  } else if constexpr (is_fixed_vector<T>::value) {
    return "a list of " + std::to_string(T::RowsAtCompileTime) +
           (std::is_integral_v<typename T::Scalar> ? " integers" : " numbers");
  } else if constexpr (is_std_vector<T>::value) {
    return "a list";
  } else if constexpr (is_optional<T>::value) {
    return expected_phrase<typename T::value_type>(spec) + " or null";
  } else {
    return "a map";
  }
}

/// Type column of the reference doc: "float", "int", "float[3]", "list of map", ...
template <class T>
std::string type_name() {
  if constexpr (std::is_same_v<T, bool>) {
    return "bool";
  } else if constexpr (std::is_enum_v<T>) {
    return "enum";
  } else if constexpr (std::is_integral_v<T>) {
    std::string base = std::is_signed_v<T> ? "int" : "uint";
    return sizeof(T) == 4 ? base : base + std::to_string(8 * sizeof(T));
  } else if constexpr (std::is_floating_point_v<T>) {
    return "float";
  } else if constexpr (std::is_same_v<T, std::string>) {
    return "string";
  } else if constexpr (is_fixed_vector<T>::value) {
    return type_name<typename T::Scalar>() + "[" + std::to_string(T::RowsAtCompileTime) + "]";
  } else if constexpr (is_std_vector<T>::value) {
    return "list of " + type_name<typename T::value_type>();
  } else if constexpr (is_optional<T>::value) {
    return type_name<typename T::value_type>() + " or null";
  } else {
    return "map";
  }
}

/// A value as flow-style text (the reference doc's default column and error messages).
template <class T, class Spec>
std::string format_value(const T& v, const Spec& spec) {
  if constexpr (std::is_same_v<T, bool>) {
    return v ? "true" : "false";
  } else if constexpr (std::is_enum_v<T>) {
    const std::string_view* n = spec.name_of(v);
    return n ? std::string(*n)
             : "<invalid " + format_integer(static_cast<std::underlying_type_t<T>>(v)) + ">";
  } else if constexpr (std::is_integral_v<T>) {
    return format_integer(v);
  } else if constexpr (std::is_floating_point_v<T>) {
    return format_number(static_cast<double>(v));
  } else if constexpr (std::is_same_v<T, std::string>) {
    return quote(v);
  } else if constexpr (is_fixed_vector<T>::value) {
    std::string out = "[";
    for (int i = 0; i < T::RowsAtCompileTime; ++i)
      out += (i ? ", " : "") + format_value(v(i), spec);
    return out + "]";
  } else if constexpr (is_std_vector<T>::value) {
    if constexpr (has_visit_fields<typename T::value_type>::value) {
      return v.empty() ? "[]" : "[" + std::to_string(v.size()) + " items]";
    } else {
      std::string out = "[";
      for (std::size_t i = 0; i < v.size(); ++i) out += (i ? ", " : "") + format_value(v[i], spec);
      return out + "]";
    }
  } else if constexpr (is_optional<T>::value) {
    return v ? format_value(*v, spec) : "null";
  } else {
    return "{...}";
  }
}

// ---- visitors -------------------------------------------------------------------------------

/// Collects the field names of a struct, in declaration order.
struct NameCollector {
  std::vector<std::string_view>* names;
  template <class T, class Spec = NoSpec>
  void field(std::string_view name, T&, std::string_view, const Spec& = Spec{}) {
    check_spec<T, Spec>();
    for (std::string_view n : *names)
      if (n == name)
        throw std::logic_error("visit_fields lists the field '" + std::string(name) + "' twice");
    names->push_back(name);
  }
};

template <class S>
std::vector<std::string_view> field_names(const S& s) {
  std::vector<std::string_view> names;
  NameCollector c{&names};
  // Visitors only read: visit_fields is non-const so that loaders can share it.
  const_cast<S&>(s).visit_fields(c);
  return names;
}

template <class S>
void check_struct(const std::string& path, const S& s);

template <class T, class Spec>
void check_value(const std::string& key, const T& v, const Spec& spec) {
  if constexpr (std::is_enum_v<T>) {
    if (!spec.name_of(v))
      throw ConfigError(key_prefix(key) + "expected " + expected_phrase<T>(spec) + ", got " +
                            format_value(v, spec),
                        {}, 0, 0, key);
  } else if constexpr (is_number_v<T>) {
    if (std::is_floating_point_v<T> &&
        (!finite_allowed(static_cast<double>(v), spec) || std::isnan(static_cast<double>(v))))
      throw ConfigError(key_prefix(key) + "expected a finite number" + range_suffix(spec) +
                            ", got '" + format_value(v, spec) + "'",
                        {}, 0, 0, key);
    if constexpr (std::is_same_v<Spec, Range>) {
      if (!spec.contains(static_cast<double>(v)))
        throw ConfigError(key_prefix(key) + "expected " + expected_phrase<T>(spec) + ", got '" +
                              format_value(v, spec) + "'",
                          {}, 0, 0, key);
    }
  } else if constexpr (is_fixed_vector<T>::value) {
    for (int i = 0; i < T::RowsAtCompileTime; ++i)
      check_value(index_key(key, static_cast<std::size_t>(i)), v(i), spec);
  } else if constexpr (is_std_vector<T>::value) {
    for (std::size_t i = 0; i < v.size(); ++i) check_value(index_key(key, i), v[i], spec);
  } else if constexpr (is_optional<T>::value) {
    if (v) check_value(key, *v, spec);
  } else if constexpr (has_visit_fields<T>::value) {
    check_struct(key, v);
  }
  (void)key, (void)v, (void)spec;
}

struct Checker {
  std::string path;
  template <class T, class Spec = NoSpec>
  void field(std::string_view name, T& value, std::string_view, const Spec& spec = Spec{}) {
    check_spec<T, Spec>();
    check_value(join_key(path, name), value, spec);
  }
};

/// Calls s.validate() if it exists and turns its exception into a ConfigError for `key`. A
/// validate() that throws a ConfigError naming a key (relative to the struct, e.g. a field that
/// breaks a cross-field rule) gets that key, joined to `key`, in the error.
template <class S>
void run_validate(const S& s, const std::string& key, std::string file = {}, int line = 0,
                  int column = 0) {
  if constexpr (has_validate<S>::value) {
    try {
      s.validate();
    } catch (const ConfigError& e) {
      const std::string inner = e.key().empty() ? key : join_key(key, e.key());
      throw ConfigError(invalid_message(inner, e.message().c_str()), std::move(file), line, column,
                        inner);
    } catch (const std::exception& e) {
      throw ConfigError(invalid_message(key, e.what()), std::move(file), line, column, key);
    }
  }
  (void)s, (void)key, (void)line, (void)column;
}

template <class S>
void check_struct(const std::string& path, const S& s) {
  Checker c{path};
  const_cast<S&>(s).visit_fields(c);
  run_validate(s, path);
}

}  // namespace fields

/// Checks an in-memory parameter struct: every range, enum value and validate(), recursively.
/// Throws ConfigError naming the key path (prefixed by `root`). Use it where parameters are
/// built in code rather than loaded.
template <class S>
void check_fields(const S& s, const std::string& root = {}) {
  fields::check_struct(root, s);
}

// ---- summing counters -----------------------------------------------------------------------

namespace fields {

/// Records where each field of a struct is, in visit order (the source side of add_fields).
struct FieldAddresses {
  std::vector<const void*>* addresses;
  template <class T, class Spec = NoSpec>
  void field(std::string_view, T& value, std::string_view, const Spec& = Spec{}) {
    addresses->push_back(&value);
  }
};

template <class S>
void add_struct(S& into, const S& from);

/// Adds the recorded fields of the source, in visit order, into the fields of the visited struct.
struct FieldAdder {
  const std::vector<const void*>* from;
  std::size_t next = 0;
  template <class T, class Spec = NoSpec>
  void field(std::string_view, T& into, std::string_view, const Spec& = Spec{}) {
    check_spec<T, Spec>();
    // Source and target are of one type, so the n-th field of each has the same type.
    const T& value = *static_cast<const T*>((*from)[next++]);
    if constexpr (has_visit_fields<T>::value) {
      add_struct(into, value);
    } else {
      static_assert(is_number_v<T>, "add_fields adds numbers and structs of numbers");
      if constexpr (std::is_same_v<Spec, RunningMax>) {
        if (into < value) into = value;
      } else {
        into += value;
      }
    }
  }
};

template <class S>
void add_struct(S& into, const S& from) {
  std::vector<const void*> addresses;
  FieldAddresses collect{&addresses};
  const_cast<S&>(from).visit_fields(collect);
  FieldAdder add{&addresses};
  into.visit_fields(add);
}

}  // namespace fields

/// Adds every field of `from` into the same field of `into` (a RunningMax field keeps the larger
/// value), recursively: how counters kept per robot become the team's.
template <class S>
void add_fields(S& into, const S& from) {
  fields::add_struct(into, from);
}

// ---- reference documentation ----------------------------------------------------------------

/// One row of the reference table.
struct FieldDoc {
  std::string key;            ///< dotted path; list items as `outages[].start_s`
  std::string type;           ///< "float", "int", "float[3]", "list of map", "enum", ...
  std::string default_value;  ///< flow-style text; empty for a nested map
  std::string range;          ///< "> 0", "in [0, 1]", "one of: fast, slow", or empty
  std::string description;
};

namespace fields {

template <class S>
void describe_struct(std::vector<FieldDoc>& rows, const std::string& path, const S& s);

template <class T, class Spec>
std::string range_text(const Spec& spec) {
  if constexpr (std::is_same_v<Spec, Range>) {
    return spec.unbounded() ? std::string() : spec.describe();
  } else if constexpr (std::is_same_v<Spec, NoSpec> || std::is_same_v<Spec, RunningMax>) {
    return {};
  } else {
    return "one of: " + spec.list();
  }
}

template <class T, class Spec>
void describe_value(std::vector<FieldDoc>& rows, const std::string& key, const T& v,
                    std::string_view doc, const Spec& spec) {
  FieldDoc row{key, type_name<T>(), {}, range_text<T>(spec), std::string(doc)};
  if constexpr (has_visit_fields<T>::value) {
    rows.push_back(std::move(row));
    describe_struct(rows, key, v);
  } else if constexpr (is_struct_list<T>::value) {
    row.default_value = format_value(v, spec);
    rows.push_back(std::move(row));
    describe_struct(rows, key + "[]", typename T::value_type{});
  } else if constexpr (is_struct_optional<T>::value) {
    row.default_value = v ? "{...}" : "null";
    rows.push_back(std::move(row));
    describe_struct(rows, key, v ? *v : typename T::value_type{});
  } else {
    row.default_value = format_value(v, spec);
    rows.push_back(std::move(row));
  }
}

struct DocCollector {
  std::vector<FieldDoc>* rows;
  std::string path;
  template <class T, class Spec = NoSpec>
  void field(std::string_view name, T& value, std::string_view doc, const Spec& spec = Spec{}) {
    check_spec<T, Spec>();
    describe_value(*rows, join_key(path, name), value, doc, spec);
  }
};

template <class S>
void describe_struct(std::vector<FieldDoc>& rows, const std::string& path, const S& s) {
  DocCollector c{&rows, path};
  const_cast<S&>(s).visit_fields(c);
}

inline std::string markdown_cell(std::string_view s) {
  std::string out;
  for (char c : s) {
    if (c == '|') out += "\\|";
    else if (c == '\n') out += ' ';
    else out += c;
  }
  return out;
}

}  // namespace fields

/// The reference rows of every field of `s` (its values are the defaults shown), depth first in
/// declaration order; keys prefixed by `root`.
template <class S>
std::vector<FieldDoc> describe_fields(const S& s, const std::string& root = {}) {
  std::vector<FieldDoc> rows;
  fields::describe_struct(rows, root, s);
  return rows;
}

/// A Markdown table | key | type | default | range | description | of every field of `s`.
template <class S>
std::string fields_markdown(const S& s, const std::string& root = {}) {
  std::string out = "| key | type | default | range | description |\n|---|---|---|---|---|\n";
  for (const FieldDoc& r : describe_fields(s, root)) {
    out += "| `" + fields::markdown_cell(r.key) + "` | " + fields::markdown_cell(r.type) + " | " +
           (r.default_value.empty() ? "" : "`" + fields::markdown_cell(r.default_value) + "`") +
           " | " + fields::markdown_cell(r.range) + " | " + fields::markdown_cell(r.description) +
           " |\n";
  }
  return out;
}

// ---- JSON writer ----------------------------------------------------------------------------

namespace fields {

template <class S>
void json_struct(std::string& out, const S& s, int depth);

inline void json_newline(std::string& out, int depth) {
  out += '\n';
  out.append(static_cast<std::size_t>(2 * depth), ' ');
}

template <class T, class Spec>
void json_value(std::string& out, const T& v, const Spec& spec, int depth) {
  if constexpr (std::is_floating_point_v<T>) {
    // JSON has no inf/nan: write them as the strings "inf", "-inf", "nan".
    const double x = static_cast<double>(v);
    if (std::isnan(x)) out += "\"nan\"";
    else if (std::isinf(x)) out += x > 0 ? "\"inf\"" : "\"-inf\"";
    else out += format_number(x);
  } else if constexpr (std::is_enum_v<T> || std::is_same_v<T, std::string>) {
    if constexpr (std::is_enum_v<T>) out += quote(format_value(v, spec));
    else out += quote(v);
  } else if constexpr (std::is_arithmetic_v<T>) {
    out += format_value(v, spec);
  } else if constexpr (is_fixed_vector<T>::value) {
    out += '[';
    for (int i = 0; i < T::RowsAtCompileTime; ++i) {
      if (i) out += ", ";
      json_value(out, v(i), spec, depth);
    }
    out += ']';
  } else if constexpr (is_std_vector<T>::value) {
    constexpr bool block = has_visit_fields<typename T::value_type>::value;
    out += '[';
    for (std::size_t i = 0; i < v.size(); ++i) {
      if (i) out += ",";
      if (block) json_newline(out, depth + 1);
      else if (i) out += ' ';
      json_value(out, v[i], spec, depth + 1);
    }
    if (block && !v.empty()) json_newline(out, depth);
    out += ']';
  } else if constexpr (is_optional<T>::value) {
    if (v) json_value(out, *v, spec, depth);
    else out += "null";
  } else {
    json_struct(out, v, depth);
  }
}

struct JsonWriter {
  std::string* out;
  int depth;
  bool first = true;
  template <class T, class Spec = NoSpec>
  void field(std::string_view name, T& value, std::string_view, const Spec& spec = Spec{}) {
    check_spec<T, Spec>();
    if (!first) *out += ',';
    first = false;
    json_newline(*out, depth + 1);
    *out += quote(name) + ": ";
    json_value(*out, value, spec, depth + 1);
  }
};

template <class S>
void json_struct(std::string& out, const S& s, int depth) {
  out += '{';
  JsonWriter w{&out, depth};
  const_cast<S&>(s).visit_fields(w);
  if (!w.first) json_newline(out, depth);
  out += '}';
}

}  // namespace fields

/// The fields of `s` as indented JSON (non-finite numbers as the strings "inf", "-inf", "nan").
/// Finite-valued output is also valid YAML and loads back with mrnav::sim::load_yaml_string.
template <class S>
std::string to_json(const S& s) {
  std::string out;
  fields::json_struct(out, s, 0);
  return out + "\n";
}

// ---- inline definitions -----------------------------------------------------------------------

inline std::string Range::describe() const {
  const bool has_lo = !(std::isinf(lo) && lo < 0);
  const bool has_hi = !(std::isinf(hi) && hi > 0);
  std::string out;
  if (has_lo && has_hi) {
    out = std::string("in ") + (lo_open ? "(" : "[") + fields::format_number(lo) + ", " +
          fields::format_number(hi) + (hi_open ? ")" : "]");
  } else if (has_lo) {
    out = (lo_open ? "> " : ">= ") + fields::format_number(lo);
  } else if (has_hi) {
    out = (hi_open ? "< " : "<= ") + fields::format_number(hi);
  }
  if (infinite_ok && !(has_lo && has_hi)) {
    const char* inf = !has_lo && !has_hi ? "(.inf and -.inf allowed)" : has_hi ? "or -.inf" : "or .inf";
    out += (out.empty() ? "" : " ") + std::string(inf);
  }
  return out;
}

}  // namespace mrnav
