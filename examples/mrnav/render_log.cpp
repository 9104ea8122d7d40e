// Streaming reader of events.log and summary.json (format: docs/simulator.md, sim/recorder.hpp).
#include "render_log.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

namespace mrnav::render {

double norm(V3 a) { return std::sqrt(a.x * a.x + a.y * a.y + a.z * a.z); }

double box_distance(const Box& a, const Box& b) {
  const double dx = std::max({0.0, a.min.x - b.max.x, b.min.x - a.max.x});
  const double dy = std::max({0.0, a.min.y - b.max.y, b.min.y - a.max.y});
  const double dz = std::max({0.0, a.min.z - b.max.z, b.min.z - a.max.z});
  return std::sqrt(dx * dx + dy * dy + dz * dz);
}

Box box_around(V3 c, V3 s) { return {c - 0.5 * s, c + 0.5 * s}; }

namespace {

/// The fields of one line, split at blanks, and the means to read them with located errors.
class Line {
 public:
  Line(const std::string& file, std::uint64_t number) : file_(file), number_(number) {}

  void split(std::string_view text) {
    fields_.clear();
    std::size_t i = 0;
    while (i < text.size()) {
      while (i < text.size() && (text[i] == ' ' || text[i] == '\t' || text[i] == '\r')) ++i;
      const std::size_t b = i;
      while (i < text.size() && text[i] != ' ' && text[i] != '\t' && text[i] != '\r') ++i;
      if (i > b) fields_.push_back(text.substr(b, i - b));
    }
    text_ = text;
  }
  std::size_t size() const { return fields_.size(); }
  std::string_view word(std::size_t i) const { return fields_[i]; }
  /// Everything after field i (for the free-form details of a P line).
  std::string_view rest(std::size_t i) const {
    if (i >= fields_.size()) return {};
    return text_.substr(static_cast<std::size_t>(fields_[i].data() - text_.data()));
  }

  [[noreturn]] void fail(const std::string& what) const {
    throw std::invalid_argument(file_ + ":" + std::to_string(number_) + ": " + what);
  }
  void need(std::size_t n, const char* name, const char* layout) const {
    if (fields_.size() != n)
      fail(std::string(name) + " record needs " + std::to_string(n) + " fields (" + layout + "), found " +
           std::to_string(fields_.size()));
  }
  void at_least(std::size_t n, const char* name, const char* layout) const {
    if (fields_.size() < n)
      fail(std::string(name) + " record needs at least " + std::to_string(n) + " fields (" + layout + "), found " +
           std::to_string(fields_.size()));
  }
  double num(std::size_t i) const {
    const std::string_view w = fields_[i];
    double v = 0;
    const auto r = std::from_chars(w.data(), w.data() + w.size(), v);
    if (r.ec != std::errc() || r.ptr != w.data() + w.size() || !std::isfinite(v))
      fail(std::string(1, fields_[0][0]) + " record: field " + std::to_string(i + 1) + " '" + std::string(w) +
           "' is not a finite number");
    return v;
  }
  std::int64_t integer(std::size_t i) const {
    const std::string_view w = fields_[i];
    std::int64_t v = 0;
    const auto r = std::from_chars(w.data(), w.data() + w.size(), v);
    if (r.ec != std::errc() || r.ptr != w.data() + w.size())
      fail(std::string(1, fields_[0][0]) + " record: field " + std::to_string(i + 1) + " '" + std::string(w) +
           "' is not an integer");
    return v;
  }
  V3 vec(std::size_t i) const { return {num(i), num(i + 1), num(i + 2)}; }
  int robot(std::size_t i, int robots) const {
    const std::int64_t r = integer(i);
    if (r < 0 || (robots > 0 && r >= robots))
      fail(std::string(1, fields_[0][0]) + " record: robot " + std::to_string(r) + " outside 0.." +
           std::to_string(robots - 1) + " (the header says '# robots " + std::to_string(robots) + "')");
    return static_cast<int>(r);
  }
  std::int64_t time(std::size_t i) const {
    const std::int64_t t = integer(i);
    if (t < 0) fail(std::string(1, fields_[0][0]) + " record: negative time " + std::to_string(t));
    return t;
  }

 private:
  const std::string& file_;
  std::uint64_t number_;
  std::string_view text_;
  std::vector<std::string_view> fields_;
};

void header_line(Line& line, LogHeader& h) {
  if (line.size() < 2) return;
  const std::string_view key = line.word(1);
  auto joined = [&] {
    std::string s;
    for (std::size_t i = 2; i < line.size(); ++i) s += (i > 2 ? " " : "") + std::string(line.word(i));
    return s;
  };
  if (key == "scenario") {
    h.scenario = joined();
  } else if (key == "seed") {
    h.seed = joined();
  } else if (key == "modules") {
    h.modules = joined();
  } else if (key == "robots") {
    if (line.size() != 3) line.fail("header '# robots N' needs one integer");
    const std::int64_t n = line.integer(2);
    if (n < 0 || n > 1000000) line.fail("header '# robots': bad robot count " + std::to_string(n));
    h.robots = static_cast<int>(n);
  } else if (key == "workspace") {
    if (line.size() != 8) line.fail("header '# workspace' needs six numbers (min xyz, max xyz)");
    h.workspace = {line.vec(2), line.vec(5)};
    h.has_workspace = true;
  } else if (key == "robot_size") {
    if (line.size() != 5) line.fail("header '# robot_size' needs three numbers");
    h.robot_size = line.vec(2);
  }
}

/// One record line (not a comment) to the visitor.
void record_line(Line& line, const LogHeader& header, LogVisitor& v) {
  const std::string_view tag = line.word(0);
  switch (tag[0]) {
    case 'W': {
      line.need(8, "W", "W id minx miny minz maxx maxy maxz");
      const Box b{line.vec(2), line.vec(5)};
      if (b.max.x < b.min.x || b.max.y < b.min.y || b.max.z < b.min.z)
        line.fail("W record: box max is below its min");
      v.static_box(static_cast<int>(line.integer(1)), b);
      break;
    }
    case 'O': {
      line.need(9, "O", "O t id x y z sx sy sz");
      const std::int64_t id = line.integer(2);
      if (id < 0) line.fail("O record: negative obstacle id");
      // Readers keep a slot per id; no scenario has more obstacles (world.dynamic.count).
      if (id >= 1000000) line.fail("O record: obstacle id " + std::to_string(id) + " above 999999");
      v.obstacle(line.time(1), static_cast<int>(id), line.vec(3), line.vec(6));
      break;
    }
    case 'S': {
      line.need(19, "S", "S t robot p xyz v xyz q wxyz a_des xyz a_safe xyz");
      StateRecord s;
      s.t_ns = line.time(1);
      s.robot = line.robot(2, header.robots);
      s.p = line.vec(3);
      s.v = line.vec(6);
      s.qw = line.num(9);
      s.qx = line.num(10);
      s.qy = line.num(11);
      s.qz = line.num(12);
      s.a_des = line.vec(13);
      s.a_safe = line.vec(16);
      v.state(s);
      break;
    }
    case 'T': {
      line.at_least(5, "T", "T t robot task assigned|reached gx gy gz, or T t robot task abandoned");
      const std::string_view what = line.word(4);
      const bool has_p = line.size() >= 8;
      if (what == "assigned") line.at_least(8, "T", "T t robot task assigned gx gy gz [start_ns desired_duration_s]");
      if (what == "reached") line.need(8, "T", "T t robot task reached x y z");
      v.task(line.time(1), line.robot(2, header.robots), line.integer(3), what, has_p, has_p ? line.vec(5) : V3{});
      break;
    }
    case 'C': {
      line.need(8, "C", "C t robot static|dynamic|teammate|ground|boundary other x y z");
      v.collision(line.time(1), line.robot(2, header.robots), line.word(3), line.integer(4), line.vec(5));
      break;
    }
    case 'X': {
      line.need(6, "X", "X t robot kind other duration_s");
      v.collision_end(line.time(1), line.robot(2, header.robots), line.word(3), line.integer(4), line.num(5));
      break;
    }
    case 'E': {
      line.need(2, "E", "E t");
      v.end(line.time(1));
      break;
    }
    case 'P': {
      line.at_least(5, "P", "P t robot module what [details]");
      v.plan(line.time(1), line.robot(2, header.robots), line.word(3), line.word(4), line.rest(5));
      break;
    }
    case 'M': {
      line.need(6, "M", "M t kind from to fate");
      v.message(line.time(1), line.word(2), static_cast<int>(line.integer(3)), static_cast<int>(line.integer(4)),
                line.word(5));
      break;
    }
    default:
      line.fail("unknown record tag '" + std::string(tag) + "' (expected W, O, S, T, C, X, P, M or E)");
  }
}

}  // namespace

std::uint64_t read_event_log(const std::string& path, LogVisitor& v) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) throw std::invalid_argument(path + ": cannot open the event log (is this a run directory written by "
                                             "'mrnav run ... --out DIR'?)");
  std::setvbuf(f, nullptr, _IOFBF, 1 << 20);
  struct Closer {
    std::FILE* f;
    char* buf = nullptr;
    ~Closer() {
      std::fclose(f);
      std::free(buf);
    }
  } closer{f};

  LogHeader header;
  bool header_sent = false;
  std::uint64_t number = 0;
  std::size_t cap = 0;
  ssize_t n = 0;
  while ((n = ::getline(&closer.buf, &cap, f)) > 0) {
    ++number;
    std::string_view text(closer.buf, static_cast<std::size_t>(n));
    Line line(path, number);
    if (text.back() != '\n') {
      // A run that was killed mid-line: the tail is incomplete.
      std::cerr << "mrnav: warning: " << path << ":" << number << ": last line has no newline (the run was cut "
                << "short?); ignoring it\n";
      break;
    }
    text.remove_suffix(1);
    line.split(text);
    if (number == 1 && (text.rfind("# mrnav event log", 0) != 0))
      line.fail("not an mrnav event log: the first line should be '# mrnav event log v1'");
    if (line.size() == 0) continue;
    const std::string_view tag = line.word(0);
    if (tag[0] == '#') {
      if (!header_sent) header_line(line, header);
      continue;
    }
    if (!header_sent) {
      v.header(header);
      header_sent = true;
    }
    if (tag.size() != 1) line.fail("unknown record tag '" + std::string(tag) + "' (expected W, O, S, T, C, X, P, M or E)");
    record_line(line, header, v);
  }
  if (std::ferror(f)) throw std::invalid_argument(path + ": read error");
  if (number == 0) throw std::invalid_argument(path + ": the event log is empty");
  if (!header_sent) v.header(header);
  return number;
}

std::map<std::string, std::string> read_summary(const std::string& path) {
  std::map<std::string, std::string> out;
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return out;
  // A summary is a few kB, two levels deep: anything else is not one (and is not read whole, nor
  // flattened recursively).
  if (!std::filesystem::is_regular_file(path, ec) || std::filesystem::file_size(path, ec) > (16u << 20))
    throw std::invalid_argument(path + ": not a run summary (not a regular file of at most 16 MiB)");
  std::ifstream f(path);
  if (!f) return out;
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(f, [&](int depth, nlohmann::json::parse_event_t, nlohmann::json&) {
      if (depth > 16) throw std::invalid_argument(path + ": not a run summary (nested too deep)");
      return true;
    });
  } catch (const nlohmann::json::exception& e) {
    throw std::invalid_argument(path + ": not valid JSON: " + e.what());
  }
  if (!j.is_object()) throw std::invalid_argument(path + ": expected a JSON object");
  struct Flatten {
    std::map<std::string, std::string>& out;
    void operator()(const std::string& prefix, const nlohmann::json& v) const {
      if (v.is_object()) {
        for (auto it = v.begin(); it != v.end(); ++it) (*this)(prefix.empty() ? it.key() : prefix + "." + it.key(), it.value());
      } else if (v.is_string()) {
        out[prefix] = v.get<std::string>();
      } else {
        out[prefix] = v.dump();
      }
    }
  };
  Flatten{out}("", j);
  return out;
}

void Polyline::add(V3 p) {
  if (!has_last_ || pts_.empty() || norm(p - pts_.back()) >= tol_) {
    pts_.push_back(p);
    if (pts_.size() > cap_) thin();
  }
  last_ = p;
  has_last_ = true;
}

void Polyline::thin() {
  tol_ *= 2;
  std::size_t k = 1;
  for (std::size_t i = 1; i < pts_.size(); ++i) {
    if (norm(pts_[i] - pts_[k - 1]) >= tol_) pts_[k++] = pts_[i];
  }
  pts_.resize(k);
}

std::vector<V3> Polyline::points() const {
  std::vector<V3> out = pts_;
  if (has_last_ && (out.empty() || norm(out.back() - last_) > 0)) out.push_back(last_);
  return out;
}

}  // namespace mrnav::render
