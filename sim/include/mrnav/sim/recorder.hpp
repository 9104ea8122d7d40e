// The event log of a run: one text line per record, written as the run goes (nothing is kept in
// memory, so a crash loses at most the unflushed tail) and hashed as it is written, so that the
// same scenario and seed give the same `log_hash` on every run and build.
//
// Format (space separated, doubles printed with %.17g so they round-trip exactly; docs/simulator.md
// has the full table):
//   # mrnav event log v1                       header, then the scenario as "# key value" lines
//   W <id> <minx> <miny> <minz> <maxx> <maxy> <maxz>          static box of the world
//   O <t> <id> <x> <y> <z> <sx> <sy> <sz>                     dynamic obstacle position and size
//   S <t> <robot> <px> <py> <pz> <vx> <vy> <vz> <qw> <qx> <qy> <qz> <ades xyz> <asafe xyz>
//   T <t> <robot> <task> assigned <gx> <gy> <gz> <start> <desired_s> | reached <x> <y> <z> | abandoned
//   C <t> <robot> <kind> <other> <x> <y> <z>                  collision episode begins
//   X <t> <robot> <kind> <other> <duration_s>                 collision episode ends
//   P <t> <robot> <module> <status> ...                       plan events
//   M <t> <kind> <from> <to> <fate>                           messages
//   E <t>                                                     the run reached its end (last line)
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>
#include <string_view>

namespace mrnav::sim {

/// 64-bit FNV-1a over bytes, updated incrementally.
class LogHash {
 public:
  void update(std::string_view bytes) {
    for (char c : bytes) {
      h_ ^= static_cast<unsigned char>(c);
      h_ *= 0x100000001b3ULL;
    }
  }
  std::uint64_t value() const { return h_; }
  std::string hex() const;

 private:
  std::uint64_t h_ = 0xcbf29ce484222325ULL;
};

/// Appends records to an event log file (or only hashes them when no path is given).
class Recorder {
 public:
  /// `path` empty: records are hashed but not written.
  explicit Recorder(const std::string& path = {});
  ~Recorder();
  Recorder(const Recorder&) = delete;
  Recorder& operator=(const Recorder&) = delete;

  /// Starts a record with its tag (one letter); follow with add() calls and end().
  Recorder& begin(char tag);
  Recorder& add(double v);
  Recorder& add(std::int64_t v);
  Recorder& add(int v) { return add(static_cast<std::int64_t>(v)); }
  Recorder& add(std::string_view word);
  void end();
  /// A comment line ("# text"), hashed like any other line.
  void comment(std::string_view text);
  void flush();

  /// While `held` is set, records are appended to *held instead of being logged (nullptr: log
  /// again). A caller that lets work run out of order holds each part's records and splices them
  /// into the log in its own order afterwards.
  void hold(std::string* held) { held_ = held; }
  /// Logs records held earlier (whole lines), as if they were written now.
  void splice(std::string_view held);

  std::string hash_hex() const { return hash_.hex(); }
  std::uint64_t lines() const { return lines_; }
  std::uint64_t bytes() const { return bytes_; }

 private:
  void put(std::string_view s);
  std::FILE* file_ = nullptr;
  LogHash hash_;
  std::string line_;
  std::string* held_ = nullptr;
  std::uint64_t lines_ = 0;
  std::uint64_t bytes_ = 0;
};

}  // namespace mrnav::sim
