// Streaming reader of a run directory's event log (events.log, docs/simulator.md) and summary.json,
// for the pictures, replay and plots (render_*.cpp). Nothing of the log is kept by the reader itself:
// it calls a visitor per record, so memory stays constant however long the run was.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <string_view>
#include <vector>

namespace mrnav::render {

struct V3 {
  double x = 0, y = 0, z = 0;
};
inline V3 operator-(V3 a, V3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
inline V3 operator+(V3 a, V3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
inline V3 operator*(double s, V3 a) { return {s * a.x, s * a.y, s * a.z}; }
double norm(V3 a);

/// Axis-aligned box.
struct Box {
  V3 min, max;
};
/// Euclidean distance between two boxes (0 when they touch or overlap).
double box_distance(const Box& a, const Box& b);
Box box_around(V3 centre, V3 size);

/// The `#` header of the log.
struct LogHeader {
  std::string scenario;
  std::string seed;
  std::string modules;
  int robots = 0;
  bool has_workspace = false;
  Box workspace;
  V3 robot_size{0.5, 0.5, 0.3};
};

/// One `S` line.
struct StateRecord {
  std::int64_t t_ns = 0;
  int robot = 0;
  V3 p, v;
  double qw = 1, qx = 0, qy = 0, qz = 0;
  V3 a_des, a_safe;
};

/// Called by read_event_log() for each record, in file order. header() comes once, before the first
/// record that is not a comment.
class LogVisitor {
 public:
  virtual ~LogVisitor() = default;
  virtual void header(const LogHeader&) {}
  virtual void static_box(int /*id*/, const Box&) {}
  virtual void obstacle(std::int64_t /*t_ns*/, int /*id*/, V3 /*centre*/, V3 /*size*/) {}
  virtual void state(const StateRecord&) {}
  /// `what` is assigned (p = goal), reached (p = position) or abandoned (no p: has_p false).
  virtual void task(std::int64_t /*t_ns*/, int /*robot*/, std::int64_t /*task*/, std::string_view /*what*/,
                    bool /*has_p*/, V3 /*p*/) {}
  /// A collision episode begins (kind: static, dynamic, teammate, ground, boundary).
  virtual void collision(std::int64_t /*t_ns*/, int /*robot*/, std::string_view /*kind*/, std::int64_t /*other*/,
                         V3 /*p*/) {}
  /// A collision episode ends after `duration_s`.
  virtual void collision_end(std::int64_t /*t_ns*/, int /*robot*/, std::string_view /*kind*/, std::int64_t /*other*/,
                             double /*duration_s*/) {}
  /// The run reached its end (the last record of a finished run).
  virtual void end(std::int64_t /*t_ns*/) {}
  /// `details`: the rest of the line after module and what (may be empty).
  virtual void plan(std::int64_t /*t_ns*/, int /*robot*/, std::string_view /*module*/, std::string_view /*what*/,
                    std::string_view /*details*/) {}
  virtual void message(std::int64_t /*t_ns*/, std::string_view /*kind*/, int /*from*/, int /*to*/,
                       std::string_view /*fate*/) {}
};

/// Reads `path` line by line and calls `v`. Throws std::invalid_argument naming the file and line
/// ("events.log:12: S record: field 5 'abc' is not a number") for a missing, empty or malformed log.
/// A last line without its newline (a run that was killed) is skipped with a warning on stderr.
/// Returns the number of lines read.
std::uint64_t read_event_log(const std::string& path, LogVisitor& v);

/// summary.json of a run, flattened: "collisions.static" → "3". Missing file: empty map.
/// Throws std::invalid_argument for a file that is present but not JSON.
std::map<std::string, std::string> read_summary(const std::string& path);

/// Time in seconds of a log time stamp.
inline double seconds(std::int64_t t_ns) { return static_cast<double>(t_ns) * 1e-9; }

/// A polyline that keeps a bounded number of points: a point is kept when it is at least `tol` from
/// the last kept one; when more than `cap` points are kept, `tol` doubles and the line is thinned.
class Polyline {
 public:
  explicit Polyline(double tol = 0.01, std::size_t cap = 200000) : tol_(tol), cap_(cap) {}
  void add(V3 p);
  /// The kept points plus the last point added (so the line ends where the object ended).
  std::vector<V3> points() const;
  bool empty() const { return !has_last_; }
  V3 last() const { return last_; }

 private:
  void thin();
  double tol_;
  std::size_t cap_;
  std::vector<V3> pts_;
  V3 last_;
  bool has_last_ = false;
};

}  // namespace mrnav::render
