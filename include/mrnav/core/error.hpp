// Exception types of the configuration stage: parameter loading and checking (see fields.hpp and
// mrnav/sim/config.hpp). Inside the simulation loop nothing throws (status codes instead).
#pragma once

#include <stdexcept>
#include <string>
#include <utility>

namespace mrnav {

/// A configuration error that knows where it happened: file, line, column (1-based, 0 when
/// unknown) and the dotted key path (`mh.replan_period_s`, `outages[2].start_s`; empty for the
/// whole document). what() is "file:line:column: message", with the parts that are known.
class ConfigError : public std::runtime_error {
 public:
  explicit ConfigError(std::string message, std::string file = {}, int line = 0, int column = 0,
                       std::string key = {})
      : std::runtime_error(format(message, file, line, column)),
        message_(std::move(message)),
        file_(std::move(file)),
        key_(std::move(key)),
        line_(line),
        column_(column) {}

  /// The message without the location prefix.
  const std::string& message() const noexcept { return message_; }
  const std::string& file() const noexcept { return file_; }
  int line() const noexcept { return line_; }
  int column() const noexcept { return column_; }
  const std::string& key() const noexcept { return key_; }

 private:
  static std::string format(const std::string& message, const std::string& file, int line,
                            int column) {
    std::string where = file;
    if (line > 0) {
      where += (where.empty() ? "" : ":") + std::to_string(line);
      if (column > 0) where += ":" + std::to_string(column);
    }
    return where.empty() ? message : where + ": " + message;
  }

  std::string message_;
  std::string file_;
  std::string key_;
  int line_;
  int column_;
};

/// A scenario asks for a module that this build does not have. what() names the module and says
/// it is "not available". `mrnav run` exits with a status of its own for it (3), which the
/// experiment commands report as "n/a" rather than as a failure.
class ModuleUnavailable : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

}  // namespace mrnav
