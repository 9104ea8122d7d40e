// The replay page of a run: the run's data, thinned to a bounded number of samples, in a
// self-contained HTML page (replay_template.html with three.js inlined, embedded at build time) that
// plays it in a browser in a 2-D and a 3-D view.
#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <map>
#include <sstream>
#include <stdexcept>

#include "output_files.hpp"
#include "render.hpp"
#include "render_log.hpp"

namespace mrnav::render {

/// The page (replay_template.html), generated into the build tree by render.cmake.
extern const char* const kReplayTemplate;

namespace {

/// Integer centimetres / milliseconds / thousandths (of a unit quaternion) keep the page small.
long cm(double m) { return std::lround(m * 100.0); }
long ms(std::int64_t t_ns) { return static_cast<long>((t_ns + 500000) / 1000000); }
long milli(double v) { return std::lround(v * 1000.0); }

/// A robot's share of a frame: position [cm], then attitude quaternion wxyz [1/1000].
constexpr std::size_t kRobotWidth = 7;
constexpr std::size_t kPositionWidth = 3;

/// Frames of one kind (robot states or obstacles) sampled at a period that doubles when there are
/// too many of them, so the page stays small however long the run.
struct Frames {
  std::size_t cap = 1000;
  std::int64_t period_ns = 0;  ///< keep frames at least this far apart (0: all)
  std::vector<std::int64_t> t;
  std::vector<std::vector<long>> rows;
  std::int64_t current_t = -1;
  std::vector<long> current;
  bool current_kept = false;

  /// Starts or continues the frame at time `tt`; returns the row to fill, or nullptr if skipped.
  std::vector<long>* at(std::int64_t tt, std::size_t width) {
    if (tt != current_t) {
      close();
      current_t = tt;
      current_kept = t.empty() || tt - t.back() >= period_ns;
      current.assign(width, 0);
    }
    if (!current_kept) return nullptr;
    if (current.size() < width) current.resize(width, 0);
    return &current;
  }
  void close() {
    if (current_t >= 0 && current_kept) {
      t.push_back(current_t);
      rows.push_back(current);
      if (t.size() > cap) thin();
    }
    current_kept = false;
    current_t = -1;
  }
  void thin() {
    period_ns = std::max<std::int64_t>(2 * period_ns, t.size() > 1 ? 2 * (t[1] - t[0]) : 1);
    std::size_t k = 1;
    for (std::size_t i = 1; i < t.size(); ++i) {
      if (t[i] - t[k - 1] >= period_ns) {
        t[k] = t[i];
        rows[k] = std::move(rows[i]);
        ++k;
      }
    }
    t.resize(k);
    rows.resize(k);
  }
};

struct ReplayData : LogVisitor {
  LogHeader h;
  std::size_t budget = 400000;
  std::vector<Box> statics;
  Frames robots, obstacles;
  std::size_t n_obstacles = 0;
  std::vector<std::array<long, 5>> goals, reached;  // t_ms robot x y z
  struct Coll {
    long t;
    int robot;
    std::string kind;
    long x, y, z;
  };
  std::vector<Coll> collisions;
  std::int64_t t_end = 0;
  std::vector<long> last_robot_row;

  void header(const LogHeader& hd) override {
    h = hd;
    robots.cap = std::max<std::size_t>(100, budget / 2 / std::max(1, h.robots));
  }
  void static_box(int, const Box& b) override { statics.push_back(b); }
  void obstacle(std::int64_t t, int id, V3 c, V3 s) override {
    const auto j = static_cast<std::size_t>(id);
    n_obstacles = std::max(n_obstacles, j + 1);
    obstacles.cap = std::max<std::size_t>(20, budget / 2 / std::max<std::size_t>(1, n_obstacles));
    if (auto* row = obstacles.at(t, 6 * n_obstacles)) {
      long* o = row->data() + 6 * j;
      o[0] = cm(c.x), o[1] = cm(c.y), o[2] = cm(c.z), o[3] = cm(s.x), o[4] = cm(s.y), o[5] = cm(s.z);
    }
    t_end = std::max(t_end, t);
  }
  void state(const StateRecord& s) override {
    const std::size_t w = kRobotWidth * static_cast<std::size_t>(h.robots);
    if (last_robot_row.size() != w) last_robot_row.assign(w, 0);
    const auto j = kRobotWidth * static_cast<std::size_t>(s.robot);
    const long sample[kRobotWidth] = {cm(s.p.x),   cm(s.p.y),   cm(s.p.z),  milli(s.qw),
                                      milli(s.qx), milli(s.qy), milli(s.qz)};
    std::copy(sample, sample + kRobotWidth, last_robot_row.begin() + static_cast<std::ptrdiff_t>(j));
    const bool fresh = robots.current_t != s.t_ns;
    if (auto* row = robots.at(s.t_ns, w)) {
      if (fresh) *row = last_robot_row;  // a robot missing from this frame keeps its last state
      std::copy(sample, sample + kRobotWidth, row->begin() + static_cast<std::ptrdiff_t>(j));
    }
    t_end = std::max(t_end, s.t_ns);
  }
  void task(std::int64_t t, int robot, std::int64_t, std::string_view what, bool has_p, V3 p) override {
    if (what == "assigned" && has_p) goals.push_back({ms(t), robot, cm(p.x), cm(p.y), cm(p.z)});
    if (what == "reached" && has_p) reached.push_back({ms(t), robot, cm(p.x), cm(p.y), cm(p.z)});
    t_end = std::max(t_end, t);
  }
  void collision(std::int64_t t, int robot, std::string_view kind, std::int64_t, V3 p) override {
    collisions.push_back({ms(t), robot, std::string(kind), cm(p.x), cm(p.y), cm(p.z)});
  }
};

std::string json_string(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    const auto u = static_cast<unsigned char>(c);
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (c == '<' || c == '>' || c == '&' || u < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", u);
      out += buf;
    } else {
      out += c;
    }
  }
  return out + "\"";
}

template <typename V>
void json_array(std::ostringstream& o, const V& v) {
  o << '[';
  for (std::size_t i = 0; i < v.size(); ++i) o << (i ? "," : "") << v[i];
  o << ']';
}

/// Per frame, the columns [first, first + count) of every robot's share of the row: positions (rp)
/// or attitudes (rq), so the 2-D view reads positions without skipping attitudes.
void write_robot_columns(std::ostringstream& o, const std::vector<std::vector<long>>& rows, std::size_t first,
                         std::size_t count) {
  std::vector<long> out;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    out.clear();
    for (std::size_t k = 0; k + kRobotWidth <= rows[i].size(); k += kRobotWidth)
      out.insert(out.end(), rows[i].begin() + static_cast<std::ptrdiff_t>(k + first),
                 rows[i].begin() + static_cast<std::ptrdiff_t>(k + first + count));
    o << (i ? ",\n" : "");
    json_array(o, out);
  }
}

/// Per frame time [ms] of a kind of frames (rt, ot).
void write_times(std::ostringstream& o, const std::vector<std::int64_t>& t) {
  for (std::size_t i = 0; i < t.size(); ++i) o << (i ? "," : "") << ms(t[i]);
}

template <typename Row>
void write_rows(std::ostringstream& o, const std::vector<Row>& rows) {
  for (std::size_t i = 0; i < rows.size(); ++i) {
    o << (i ? "," : "");
    json_array(o, rows[i]);
  }
}

/// The workspace of the log's header; for a log without one, a box around the robots' positions.
Box replay_workspace(const ReplayData& d) {
  if (d.h.has_workspace) return d.h.workspace;
  Box ws = {{-1, -1, 0}, {1, 1, 1}};
  for (const auto& r : d.robots.rows)
    for (std::size_t k = 0; k + kRobotWidth <= r.size(); k += kRobotWidth) {
      ws.min = {std::min(ws.min.x, r[k] / 100.0), std::min(ws.min.y, r[k + 1] / 100.0), std::min(ws.min.z, r[k + 2] / 100.0)};
      ws.max = {std::max(ws.max.x, r[k] / 100.0), std::max(ws.max.y, r[k + 1] / 100.0), std::max(ws.max.z, r[k + 2] / 100.0)};
    }
  return ws;
}

using Metrics = std::vector<std::pair<std::string, std::string>>;

/// The figures the page lists beside the views: the log header's, and summary.json's when there is one.
Metrics replay_metrics(const LogHeader& h, const std::map<std::string, std::string>& summary) {
  auto value = [&](const char* k, const std::string& dflt = "–") {
    const auto it = summary.find(k);
    return it == summary.end() ? dflt : it->second;
  };
  Metrics metrics = {{"scenario", h.scenario}, {"modules", h.modules}, {"seed", h.seed}, {"robots", std::to_string(h.robots)}};
  if (summary.empty()) return metrics;
  metrics.push_back({"tasks", value("tasks")});
  metrics.push_back({"completed", value("tasks_completed")});
  metrics.push_back({"collided", value("tasks_collided")});
  metrics.push_back({"abandoned", value("tasks_abandoned", "0")});
  metrics.push_back({"unfinished", value("tasks_unfinished")});
  metrics.push_back({"deadlocked robots", value("robots_deadlocked")});
  metrics.push_back({"collision episodes", value("collisions.episodes", "0")});
  metrics.push_back({"  by kind", value("collisions.static", "0") + " static, " + value("collisions.dynamic", "0") +
                                      " dyn., " + value("collisions.teammate", "0") + " team, " +
                                      value("collisions.ground", "0") + " ground, " +
                                      value("collisions.boundary", "0") + " boundary"});
  return metrics;
}

/// The sample period of a kind of frames [s], as the page's note gives it.
std::string period_text(const Frames& f) {
  return f.t.size() > 1 ? fmt_fixed(seconds(f.t[1] - f.t[0]), 2) : std::string("?");
}

/// What the run is (names, sizes, colours, metrics) and how it was sampled: the data's first keys.
void write_description(std::ostringstream& o, const ReplayData& d, const Box& ws, const Metrics& metrics) {
  o << "\"scenario\":" << json_string(d.h.scenario) << ",\"modules\":" << json_string(d.h.modules)
    << ",\"robots\":" << d.h.robots << ",\"obstacles\":" << d.n_obstacles
    << ",\"duration\":" << fmt_fixed(seconds(d.t_end), 3) << ",\"workspace\":[" << ws.min.x << ',' << ws.min.y << ','
    << ws.min.z << ',' << ws.max.x << ',' << ws.max.y << ',' << ws.max.z << "],\"robot_size\":[" << d.h.robot_size.x
    << ',' << d.h.robot_size.y << ',' << d.h.robot_size.z << "],\"colours\":[";
  for (int i = 0; i < d.h.robots; ++i) o << (i ? "," : "") << json_string(robot_colour_hex(i));
  o << "],\"metrics\":[";
  for (std::size_t i = 0; i < metrics.size(); ++i)
    o << (i ? "," : "") << '[' << json_string(metrics[i].first) << ',' << json_string(metrics[i].second) << ']';
  o << "],\"note\":"
    << json_string("robot states every " + period_text(d.robots) + " s, obstacles every " + period_text(d.obstacles) +
                   " s (interpolated in between)");
}

/// The static boxes [cm].
void write_statics(std::ostringstream& o, const std::vector<Box>& statics) {
  o << ",\"statics\":[";
  for (std::size_t i = 0; i < statics.size(); ++i) {
    const Box& b = statics[i];
    o << (i ? "," : "") << '[' << cm(b.min.x) << ',' << cm(b.min.y) << ',' << cm(b.min.z) << ',' << cm(b.max.x) << ','
      << cm(b.max.y) << ',' << cm(b.max.z) << ']';
  }
  o << ']';
}

/// The robots' frames: times (rt), positions (rp) and attitudes (rq).
void write_robot_frames(std::ostringstream& o, const Frames& robots) {
  o << ",\n\"rt\":[";
  write_times(o, robots.t);
  o << "],\n\"rp\":[";
  write_robot_columns(o, robots.rows, 0, kPositionWidth);
  o << "],\n\"rq\":[";
  write_robot_columns(o, robots.rows, kPositionWidth, kRobotWidth - kPositionWidth);
  o << ']';
}

/// The obstacles' frames: times (ot) and every obstacle's centre and size (op), one row per frame
/// padded to all the obstacles of the run.
void write_obstacle_frames(std::ostringstream& o, const Frames& obstacles, std::size_t n_obstacles) {
  o << ",\n\"ot\":[";
  write_times(o, obstacles.t);
  o << "],\n\"op\":[";
  for (std::size_t i = 0; i < obstacles.rows.size(); ++i) {
    auto row = obstacles.rows[i];
    row.resize(6 * n_obstacles, 0);
    o << (i ? ",\n" : "");
    json_array(o, row);
  }
  o << ']';
}

/// The events drawn over the views: goals assigned, goals reached, collisions.
void write_events(std::ostringstream& o, const ReplayData& d) {
  o << ",\n\"goals\":[";
  write_rows(o, d.goals);
  o << "],\n\"reached\":[";
  write_rows(o, d.reached);
  o << "],\n\"collisions\":[";
  for (std::size_t i = 0; i < d.collisions.size(); ++i) {
    const auto& c = d.collisions[i];
    o << (i ? "," : "") << '[' << c.t << ',' << c.robot << ',' << json_string(c.kind) << ',' << c.x << ',' << c.y << ','
      << c.z << ']';
  }
  o << ']';
}

/// The page: the template with `data` in place of its marker.
std::string replay_page(const std::string& data) {
  std::string page = kReplayTemplate;
  const std::string marker = "/*MRNAV_DATA*/null";
  const std::size_t at = page.find(marker);
  if (at == std::string::npos) throw std::runtime_error("replay template has no data marker");
  page.replace(at, marker.size(), data);
  return page;
}

}  // namespace

std::size_t write_replay(const std::string& run_dir, const std::string& out, const ReplayOptions& options) {
  const std::filesystem::path dir(run_dir);
  const auto summary = read_summary((dir / "summary.json").string());
  ReplayData d;
  d.budget = std::max<std::size_t>(options.max_samples, 100);
  read_event_log((dir / "events.log").string(), d);
  d.robots.close();
  d.obstacles.close();

  std::ostringstream o;
  o << '{';
  write_description(o, d, replay_workspace(d), replay_metrics(d.h, summary));
  write_statics(o, d.statics);
  write_robot_frames(o, d.robots);
  write_obstacle_frames(o, d.obstacles, d.n_obstacles);
  write_events(o, d);
  o << '}';
  cli::write_file_atomic(out, replay_page(o.str()));
  return d.robots.t.size();
}

}  // namespace mrnav::render
