// Status vocabulary shared by the modules: inside the loop nothing throws, every step returns a
// status (an enum with to_string) and, where useful, a value.
#pragma once

#include <optional>
#include <utility>

namespace mrnav {

/// Outcome of a planning, filtering or solving step.
enum class Status {
  Ok,              ///< success
  Infeasible,      ///< the problem has no solution (constraints contradict)
  NoPath,          ///< a search found no path to the goal
  IterationLimit,  ///< an iteration or expansion budget ran out first
  Numerical,       ///< numerical trouble (ill-conditioning, NaN)
  InvalidInput,    ///< the input violated a precondition
  Skipped,         ///< the module is switched off or had nothing to do
};

constexpr const char* to_string(Status s) {
  switch (s) {
    case Status::Ok: return "ok";
    case Status::Infeasible: return "infeasible";
    case Status::NoPath: return "no_path";
    case Status::IterationLimit: return "iteration_limit";
    case Status::Numerical: return "numerical";
    case Status::InvalidInput: return "invalid_input";
    case Status::Skipped: return "skipped";
  }
  return "unknown";
}

/// A value or a failure status (an expected-like result for the loop).
template <typename V>
class Result {
 public:
  Result(V value) : status_(Status::Ok), value_(std::move(value)) {}  // NOLINT: implicit on purpose
  Result(Status failure) : status_(failure) {}                         // NOLINT
  bool ok() const { return status_ == Status::Ok; }
  explicit operator bool() const { return ok(); }
  Status status() const { return status_; }
  const V& value() const { return *value_; }
  V& value() { return *value_; }
  const V& operator*() const { return *value_; }
  const V* operator->() const { return &*value_; }

 private:
  Status status_;
  std::optional<V> value_;
};

}  // namespace mrnav
