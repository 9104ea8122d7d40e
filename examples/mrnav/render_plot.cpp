// Plots of a run (issue 10): per-robot speed, clearance and SH intervention |a_safe − a_des| over
// time, the plan/task/collision events per robot; and the ablation CSV's four metrics (paper §VI:
// deadlock, collision and completion rate, average navigation duration) as bar charts.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>
#include <stdexcept>

#include "render.hpp"
#include "render_log.hpp"

namespace mrnav::render {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// (t, y) samples with a bounded count: when full, neighbours are merged keeping the extreme (the
/// larger for `keep_max`, else the smaller), so peaks and dips survive.
class Series {
 public:
  explicit Series(bool keep_max = true, std::size_t cap = 20000) : keep_max_(keep_max), cap_(cap) {}
  void add(double t, double y) {
    pts_.emplace_back(t, y);
    if (pts_.size() >= 2 * cap_) {
      std::size_t k = 0;
      for (std::size_t i = 0; i + 1 < pts_.size(); i += 2) {
        const auto& a = pts_[i];
        const auto& b = pts_[i + 1];
        const bool take_b = keep_max_ ? b.second > a.second : b.second < a.second;
        pts_[k++] = take_b ? b : a;
      }
      if (pts_.size() % 2) pts_[k++] = pts_.back();
      pts_.resize(k);
    }
  }
  const std::vector<std::pair<double, double>>& points() const { return pts_; }

 private:
  bool keep_max_;
  std::size_t cap_;
  std::vector<std::pair<double, double>> pts_;
};

struct Event {
  double t;
  int robot;
  std::string what;  ///< "assigned", "reached", "abandoned", "collision", "lh accepted", ...
};

struct PlotData : LogVisitor {
  LogHeader h;
  std::vector<Box> statics;
  std::vector<Series> speed, clearance, intervention;
  std::vector<Series> clear_static, clear_team, clear_dyn;
  struct Obstacle {
    double t = -1, t_prev = -1;
    V3 c, c_prev, size;
  };
  std::vector<Obstacle> obstacles;
  std::vector<StateRecord> frame;  ///< the states of the current time stamp
  std::int64_t frame_t = -1;
  std::vector<Event> events;
  std::vector<std::pair<double, double>> plan_durations;  ///< (t, desired trajectory duration)
  double t_end = 0;

  void header(const LogHeader& hd) override {
    h = hd;
    const auto n = static_cast<std::size_t>(h.robots);
    speed.assign(n, Series(true));
    intervention.assign(n, Series(true));
    clearance.assign(n, Series(false));
  }
  void static_box(int, const Box& b) override { statics.push_back(b); }
  void obstacle(std::int64_t t, int id, V3 c, V3 size) override {
    const auto j = static_cast<std::size_t>(id);
    if (j >= obstacles.size()) obstacles.resize(j + 1);
    Obstacle& o = obstacles[j];
    o.t_prev = o.t;
    o.c_prev = o.c;
    o.t = seconds(t);
    o.c = c;
    o.size = size;
  }
  void state(const StateRecord& s) override {
    if (s.t_ns != frame_t) flush();
    frame_t = s.t_ns;
    frame.push_back(s);
    const double t = seconds(s.t_ns);
    speed[static_cast<std::size_t>(s.robot)].add(t, norm(s.v));
    intervention[static_cast<std::size_t>(s.robot)].add(t, norm(s.a_safe - s.a_des));
    t_end = std::max(t_end, t);
  }
  /// Clearances of the robots of one time stamp: robot box (axis-aligned, attitude ignored) to the
  /// nearest static box, teammate and dynamic obstacle (extrapolated from its last two O lines).
  void flush() {
    if (frame.empty()) return;
    const double t = seconds(frame_t);
    std::vector<Box> dyn;
    dyn.reserve(obstacles.size());
    for (const Obstacle& o : obstacles) {
      if (o.t < 0) continue;
      V3 c = o.c;
      if (o.t_prev >= 0 && o.t > o.t_prev && t > o.t) c = o.c + ((t - o.t) / (o.t - o.t_prev)) * (o.c - o.c_prev);
      dyn.push_back(box_around(c, o.size));
    }
    for (const StateRecord& s : frame) {
      const Box rb = box_around(s.p, h.robot_size);
      double d = std::numeric_limits<double>::infinity();
      for (const Box& b : statics) d = std::min(d, box_distance(rb, b));
      for (const StateRecord& q : frame)
        if (q.robot != s.robot) d = std::min(d, box_distance(rb, box_around(q.p, h.robot_size)));
      for (const Box& b : dyn) d = std::min(d, box_distance(rb, b));
      clearance[static_cast<std::size_t>(s.robot)].add(t, std::isfinite(d) ? d : kNaN);
    }
    frame.clear();
  }
  void task(std::int64_t t, int robot, std::int64_t, std::string_view what, bool, V3) override {
    events.push_back({seconds(t), robot, std::string(what)});
  }
  void collision(std::int64_t t, int robot, std::string_view kind, std::int64_t, V3) override {
    events.push_back({seconds(t), robot, "collision " + std::string(kind)});
  }
  void plan(std::int64_t t, int robot, std::string_view module, std::string_view what,
            std::string_view details) override {
    events.push_back({seconds(t), robot, std::string(module) + " " + std::string(what)});
    if (module == "lh" && what == "accepted") {
      // details: task plan duration
      std::istringstream in{std::string(details)};
      long task = 0, plan_id = 0;
      double duration = kNaN;
      if (in >> task >> plan_id >> duration) plan_durations.emplace_back(seconds(t), duration);
    }
  }
};

struct Page {
  int width = 1100, height = 520;
  double left = 80, top = 50, right = 190, bottom = 60;
  Axes axes() const { return {left, top, width - left - right, height - top - bottom}; }
};

std::string title_of(const LogHeader& h, const std::string& what) {
  return what + " — " + h.scenario + " [" + h.modules + "], seed " + h.seed;
}

void robot_legend(cairo_t* cr, const Axes& a, int n) {
  std::vector<std::pair<std::string, Rgb>> entries;
  for (int i = 0; i < std::min(n, 24); ++i) entries.push_back({"robot " + std::to_string(i), robot_colour(i)});
  legend(cr, a.x0 + a.w + 180, a.y0 - 6, entries);
}

std::string series_plot(const std::string& path, Format format, const PlotData& d,
                        const std::vector<Series>& series, const std::string& what, const std::string& ylabel,
                        const std::string& note, bool from_zero, double ycap = kNaN) {
  Page page;
  Canvas canvas(path, format, page.width, page.height);
  cairo_t* cr = canvas.cr();
  Axes a = page.axes();
  a.xmin = 0;
  a.xmax = std::max(d.t_end, 1e-3);
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const Series& s : series)
    for (const auto& p : s.points())
      if (std::isfinite(p.second)) lo = std::min(lo, p.second), hi = std::max(hi, p.second);
  if (std::isfinite(ycap)) hi = std::min(hi, ycap);
  a.fit_y(std::isfinite(lo) ? lo : 0, std::isfinite(hi) ? hi : 1, from_zero);
  a.frame(cr, title_of(d.h, what), "time [s]", ylabel);
  for (std::size_t i = 0; i < series.size(); ++i)
    a.line(cr, series[i].points(), robot_colour(static_cast<int>(i)), 1.3);
  robot_legend(cr, a, static_cast<int>(series.size()));
  if (!note.empty()) {
    cairo_set_source_rgb(cr, 0.35, 0.35, 0.35);
    text(cr, a.x0, page.height - 8, note, 11);
  }
  canvas.finish();
  return path;
}

std::string events_plot(const std::string& path, Format format, const PlotData& d) {
  const int n = std::max(1, d.h.robots);
  Page page;
  page.height = static_cast<int>(std::clamp(120.0 + 26.0 * n, 300.0, 1400.0)) + 200;
  page.right = 250;
  Canvas canvas(path, format, page.width, page.height);
  cairo_t* cr = canvas.cr();
  // Top: one row per robot with its events; bottom: desired trajectory durations of LH's plans.
  Axes a{page.left, page.top, page.width - page.left - page.right, page.height - page.top - page.bottom - 200};
  a.xmin = 0;
  a.xmax = std::max(d.t_end, 1e-3);
  a.ymin = -0.5;
  a.ymax = n - 0.5;
  cairo_save(cr);
  cairo_set_source_rgb(cr, 0.97, 0.97, 0.97);
  cairo_rectangle(cr, a.x0, a.y0, a.w, a.h);
  cairo_fill(cr);
  const double xs = nice_step(a.xmax - a.xmin, 8);
  for (double x = 0; x <= a.xmax + 1e-9; x += xs) {
    cairo_set_source_rgb(cr, 0.86, 0.86, 0.86);
    cairo_set_line_width(cr, 1);
    cairo_move_to(cr, std::round(a.px(x)) + 0.5, a.y0);
    cairo_line_to(cr, std::round(a.px(x)) + 0.5, a.y0 + a.h);
    cairo_stroke(cr);
    cairo_set_source_rgb(cr, 0.2, 0.2, 0.2);
    text(cr, a.px(x), a.y0 + a.h + 16, fmt(x, xs), 12, Align::centre);
  }
  for (int i = 0; i < n; ++i) {
    set(cr, robot_colour(i));
    text(cr, a.x0 - 8, a.py(n - 1 - i), "robot " + std::to_string(i), 12, Align::right, true, true);
    cairo_set_source_rgb(cr, 0.8, 0.8, 0.8);
    cairo_move_to(cr, a.x0, a.py(n - 1 - i));
    cairo_line_to(cr, a.x0 + a.w, a.py(n - 1 - i));
    cairo_stroke(cr);
  }
  cairo_set_source_rgb(cr, 0.3, 0.3, 0.3);
  cairo_rectangle(cr, a.x0 + 0.5, a.y0 + 0.5, a.w, a.h);
  cairo_stroke(cr);
  cairo_set_source_rgb(cr, 0, 0, 0);
  text(cr, a.x0 + a.w / 2, a.y0 - 10, title_of(d.h, "plan, task and collision events"), 15, Align::centre, true);
  text(cr, a.x0 + a.w / 2, a.y0 + a.h + 34, "time [s]", 13, Align::centre);

  // Event styles: a vertical offset in the robot's row, a colour and a shape.
  struct Style {
    double dy;
    Rgb c;
    int shape;  // 0 tick, 1 circle, 2 triangle, 3 cross, 4 diamond
    std::string label;
  };
  std::map<std::string, Style> styles = {
      {"assigned", {-0.25, {0.17, 0.63, 0.17}, 2, "task assigned (T)"}},
      {"reached", {-0.25, {0.1, 0.1, 0.1}, 1, "goal reached (T)"}},
      {"abandoned", {-0.25, {0.5, 0.5, 0.5}, 3, "task abandoned (T)"}},
      {"lh accepted", {0.0, {0.12, 0.47, 0.71}, 0, "LH plan accepted (P)"}},
      {"robot deadlock_report", {0.0, {1.0, 0.5, 0.05}, 4, "deadlock report (P)"}},
      {"collision static", {0.25, {0.85, 0.05, 0.05}, 1, "collision, static (C)"}},
      {"collision dynamic", {0.25, {0.85, 0.05, 0.05}, 4, "collision, dynamic (C)"}},
      {"collision teammate", {0.25, {0.85, 0.05, 0.05}, 3, "collision, teammate (C)"}},
  };
  std::map<std::string, int> counts;
  auto shape = [&](double x, double y, const Style& s) {
    set(cr, s.c);
    cairo_set_line_width(cr, 1.6);
    const double r = 5;
    switch (s.shape) {
      case 0:
        cairo_move_to(cr, x, y - r - 2);
        cairo_line_to(cr, x, y + r + 2);
        cairo_stroke(cr);
        break;
      case 1:
        cairo_arc(cr, x, y, r - 1, 0, 2 * M_PI);
        cairo_stroke(cr);
        break;
      case 2:
        cairo_move_to(cr, x, y - r);
        cairo_line_to(cr, x + r, y + r * 0.8);
        cairo_line_to(cr, x - r, y + r * 0.8);
        cairo_close_path(cr);
        cairo_fill(cr);
        break;
      case 3:
        cairo_move_to(cr, x - r, y - r);
        cairo_line_to(cr, x + r, y + r);
        cairo_move_to(cr, x - r, y + r);
        cairo_line_to(cr, x + r, y - r);
        cairo_stroke(cr);
        break;
      default:
        cairo_move_to(cr, x, y - r);
        cairo_line_to(cr, x + r, y);
        cairo_line_to(cr, x, y + r);
        cairo_line_to(cr, x - r, y);
        cairo_close_path(cr);
        cairo_fill(cr);
    }
  };
  const double row_h = a.h / n;
  for (const Event& e : d.events) {
    auto it = styles.find(e.what);
    if (it == styles.end()) {  // other modules (e.g. MH) get a grey style of their own
      it = styles.emplace(e.what, Style{0.1, {0.45, 0.45, 0.45}, static_cast<int>(styles.size() % 5),
                                        e.what + " (P)"}).first;
    }
    ++counts[e.what];
    shape(a.px(e.t), a.py(n - 1 - e.robot) + it->second.dy * row_h, it->second);
  }
  // Legend of the styles that occur.
  double ly = a.y0 + 8;
  for (const auto& [what, s] : styles) {
    if (!counts.count(what)) continue;
    shape(a.x0 + a.w + 24, ly + 6, s);
    cairo_set_source_rgb(cr, 0, 0, 0);
    text(cr, a.x0 + a.w + 38, ly + 6, s.label + ", " + std::to_string(counts[what]), 12, Align::left, false, true);
    ly += 20;
  }
  cairo_restore(cr);

  // Bottom panel: duration of the desired trajectory in each accepted LH plan.
  Axes b{page.left, page.height - 190.0 - 20, a.w, 130};
  b.xmin = a.xmin;
  b.xmax = a.xmax;
  double hi = 1;
  for (const auto& p : d.plan_durations) hi = std::max(hi, p.second);
  b.fit_y(0, hi, true);
  b.frame(cr, "", "time [s]", "plan [s]");
  cairo_set_source_rgb(cr, 0, 0, 0);
  text(cr, b.x0, b.y0 - 8, "duration of each accepted LH desired trajectory", 12, Align::left, true);
  for (const auto& p : d.plan_durations) {
    cairo_set_source_rgba(cr, 0.12, 0.47, 0.71, 0.8);
    cairo_arc(cr, b.px(p.first), b.py(p.second), 3, 0, 2 * M_PI);
    cairo_fill(cr);
  }
  cairo_set_source_rgb(cr, 0.35, 0.35, 0.35);
  text(cr, b.x0, page.height - 8,
       "Other P lines (e.g. of the medium-horizon planner, not in this build yet) get grey markers of their own.", 11);
  canvas.finish();
  return path;
}

// ---- ablation CSV ----

std::vector<std::string> split_csv(const std::string& line) {
  std::vector<std::string> out;
  std::string cur;
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
        cur += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        cur += c;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      out.push_back(cur);
      cur.clear();
    } else if (c != '\r') {
      cur += c;
    }
  }
  out.push_back(cur);
  for (auto& s : out) {
    while (!s.empty() && s.front() == ' ') s.erase(s.begin());
    while (!s.empty() && s.back() == ' ') s.pop_back();
  }
  return out;
}

struct Group {
  double tasks = 0, collided = 0, completed = 0, robots = 0, deadlocked = 0;
  double nav_weighted = 0, nav_weight = 0;
  int runs = 0;
};

}  // namespace

std::vector<std::string> plot_run(const std::string& run_dir, const std::string& out_dir, Format format) {
  const std::filesystem::path dir(run_dir);
  PlotData d;
  read_event_log((dir / "events.log").string(), d);
  d.flush();
  std::filesystem::create_directories(out_dir);
  const std::filesystem::path out(out_dir);
  const char* ext = format == Format::png ? ".png" : ".svg";
  std::vector<std::string> written;
  written.push_back(series_plot((out / (std::string("speed") + ext)).string(), format, d, d.speed, "robot speed",
                                "speed |v| [m/s]", "from the S lines (every recorder.state_period_s)", true));
  written.push_back(series_plot(
      (out / (std::string("clearance") + ext)).string(), format, d, d.clearance, "clearance", "clearance [m]",
      "distance of each robot's axis-aligned box to the nearest static box, teammate or dynamic obstacle (obstacles "
      "extrapolated from their last O lines); 0 = contact",
      true, 3.0));
  const bool sh_on = d.h.modules.find("sh") != std::string::npos;
  written.push_back(series_plot((out / (std::string("sh_intervention") + ext)).string(), format, d, d.intervention,
                                "SH intervention |a_safe − a_des|", "|a_safe − a_des| [m/s²]",
                                sh_on ? "from the S lines: how much the safety filter changed the desired acceleration"
                                      : "SH is off in this run: the safe acceleration is the desired one",
                                true));
  written.push_back(events_plot((out / (std::string("plan_events") + ext)).string(), format, d));
  return written;
}

std::string plot_ablation(const std::string& csv, const std::string& out, Format format) {
  std::ifstream f(csv);
  if (!f) throw std::invalid_argument(csv + ": cannot open the ablation CSV");
  std::string line;
  if (!std::getline(f, line)) throw std::invalid_argument(csv + ":1: empty file, expected a header row");
  const std::vector<std::string> head = split_csv(line);
  auto col = [&](std::initializer_list<const char*> names, bool required) -> int {
    for (const char* name : names)
      for (std::size_t i = 0; i < head.size(); ++i)
        if (head[i] == name) return static_cast<int>(i);
    if (required) {
      std::string list;
      for (const char* name : names) list += (list.empty() ? "'" : " or '") + std::string(name) + "'";
      throw std::invalid_argument(csv + ":1: the header has no column " + list);
    }
    return -1;
  };
  const int c_scen = col({"scenario"}, false);
  const int c_comb = col({"combination", "modules"}, true);
  const int c_tasks = col({"tasks"}, true);
  const int c_coll = col({"tasks_collided"}, true);
  const int c_comp = col({"tasks_completed"}, true);
  const int c_rob = col({"robots"}, true);
  const int c_dead = col({"robots_deadlocked"}, true);
  const int c_nav = col({"avg_navigation_duration_s"}, false);
  const int c_status = col({"status"}, false);  // mrnav ablation: ok, failed or n/a (module not in the build)
  int skipped = 0;

  std::vector<std::string> scenarios, combos;
  std::map<std::pair<std::string, std::string>, Group> groups;
  int number = 1;
  while (std::getline(f, line)) {
    ++number;
    if (line.empty() || line == "\r") continue;
    const std::vector<std::string> v = split_csv(line);
    if (v.size() != head.size())
      throw std::invalid_argument(csv + ":" + std::to_string(number) + ": " + std::to_string(v.size()) +
                                  " columns, the header has " + std::to_string(head.size()));
    auto num = [&](int c) {
      if (c < 0) return kNaN;
      const std::string& s = v[static_cast<std::size_t>(c)];
      if (s.empty() || s == "nan" || s == "NaN" || s == "-") return kNaN;
      try {
        std::size_t used = 0;
        const double x = std::stod(s, &used);
        if (used != s.size()) throw std::invalid_argument(s);
        return x;
      } catch (const std::exception&) {
        throw std::invalid_argument(csv + ":" + std::to_string(number) + ": column '" + head[static_cast<std::size_t>(c)] +
                                    "': '" + s + "' is not a number");
      }
    };
    if (c_status >= 0 && v[static_cast<std::size_t>(c_status)] != "ok") {
      ++skipped;
      continue;
    }
    const std::string scen = c_scen >= 0 ? v[static_cast<std::size_t>(c_scen)] : "";
    const std::string comb = v[static_cast<std::size_t>(c_comb)];
    if (std::find(scenarios.begin(), scenarios.end(), scen) == scenarios.end()) scenarios.push_back(scen);
    if (std::find(combos.begin(), combos.end(), comb) == combos.end()) combos.push_back(comb);
    Group& g = groups[{scen, comb}];
    const double tasks = num(c_tasks), completed = num(c_comp);
    g.tasks += std::isfinite(tasks) ? tasks : 0;
    g.collided += std::isfinite(num(c_coll)) ? num(c_coll) : 0;
    g.completed += std::isfinite(completed) ? completed : 0;
    g.robots += std::isfinite(num(c_rob)) ? num(c_rob) : 0;
    g.deadlocked += std::isfinite(num(c_dead)) ? num(c_dead) : 0;
    const double nav = num(c_nav);
    if (std::isfinite(nav) && std::isfinite(completed) && completed > 0) {
      g.nav_weighted += nav * completed;
      g.nav_weight += completed;
    }
    ++g.runs;
  }
  if (groups.empty())
    throw std::invalid_argument(csv + ": no data rows below the header" +
                                (skipped ? " with status 'ok' (" + std::to_string(skipped) + " others)" : std::string()));

  // Four panels (2 × 2); in each, per scenario a group of bars, one per module combination.
  struct Metric {
    const char* title;
    const char* unit;
    bool percent;
    double (*value)(const Group&);
  };
  const Metric metrics[] = {
      {"deadlock rate (robots deadlocked / robots)", "%", true,
       [](const Group& g) { return g.robots > 0 ? g.deadlocked / g.robots : kNaN; }},
      {"collision rate (tasks collided / tasks)", "%", true,
       [](const Group& g) { return g.tasks > 0 ? g.collided / g.tasks : kNaN; }},
      {"completion rate (tasks completed / tasks)", "%", true,
       [](const Group& g) { return g.tasks > 0 ? g.completed / g.tasks : kNaN; }},
      {"average navigation duration", "s", false,
       [](const Group& g) { return g.nav_weight > 0 ? g.nav_weighted / g.nav_weight : kNaN; }},
  };
  const int pw = std::max(560, static_cast<int>(120 + scenarios.size() * (combos.size() * 26 + 30)));
  const int ph = 380;
  const int width = 2 * pw, height = 2 * ph + 90;
  Canvas canvas(out, format, width, height);
  cairo_t* cr = canvas.cr();
  cairo_set_source_rgb(cr, 0, 0, 0);
  int runs = 0;
  for (const auto& [k, g] : groups) runs += g.runs;
  text(cr, 20, 28, "ablation: " + std::filesystem::path(csv).filename().string() + " — " + std::to_string(runs) +
                       " runs" + (skipped ? " (" + std::to_string(skipped) + " failed or n/a left out)" : std::string()) +
                       ", rates pooled over seeds (Σ numerator / Σ denominator)",
       16, Align::left, true);
  for (int p = 0; p < 4; ++p) {
    const Metric& mt = metrics[p];
    Axes a{static_cast<double>((p % 2) * pw + 80), static_cast<double>((p / 2) * ph + 80), pw - 110.0, ph - 130.0};
    a.xmin = 0;
    a.xmax = static_cast<double>(scenarios.size());
    double hi = 0;
    for (const auto& [k, g] : groups) {
      const double v = mt.value(g) * (mt.percent ? 100 : 1);
      if (std::isfinite(v)) hi = std::max(hi, v);
    }
    if (mt.percent) hi = std::max(hi, 1.0);
    a.fit_y(0, mt.percent ? std::min(100.0, hi * 1.12) : hi * 1.12, true);
    // Frame without x ticks (categories).
    cairo_set_source_rgb(cr, 0.97, 0.97, 0.97);
    cairo_rectangle(cr, a.x0, a.y0, a.w, a.h);
    cairo_fill(cr);
    const double ys = nice_step(a.ymax - a.ymin, 5);
    cairo_set_line_width(cr, 1);
    for (double y = a.ymin; y <= a.ymax + 1e-9; y += ys) {
      cairo_set_source_rgb(cr, 0.86, 0.86, 0.86);
      cairo_move_to(cr, a.x0, std::round(a.py(y)) + 0.5);
      cairo_line_to(cr, a.x0 + a.w, std::round(a.py(y)) + 0.5);
      cairo_stroke(cr);
      cairo_set_source_rgb(cr, 0.2, 0.2, 0.2);
      text(cr, a.x0 - 6, a.py(y), fmt(y, ys), 12, Align::right, false, true);
    }
    cairo_set_source_rgb(cr, 0.3, 0.3, 0.3);
    cairo_rectangle(cr, a.x0 + 0.5, a.y0 + 0.5, a.w, a.h);
    cairo_stroke(cr);
    cairo_set_source_rgb(cr, 0, 0, 0);
    text(cr, a.x0 + a.w / 2, a.y0 - 10, mt.title, 14, Align::centre, true);
    cairo_save(cr);
    cairo_translate(cr, a.x0 - 50, a.y0 + a.h / 2);
    cairo_rotate(cr, -M_PI / 2);
    text(cr, 0, 0, mt.unit, 13, Align::centre);
    cairo_restore(cr);
    const double gw = a.w / static_cast<double>(scenarios.size());
    const double bw = std::min(40.0, (gw - 20) / static_cast<double>(combos.size()));
    for (std::size_t s = 0; s < scenarios.size(); ++s) {
      const double gx = a.x0 + gw * static_cast<double>(s) + (gw - bw * static_cast<double>(combos.size())) / 2;
      for (std::size_t c = 0; c < combos.size(); ++c) {
        const auto it = groups.find({scenarios[s], combos[c]});
        if (it == groups.end()) continue;
        const double v = mt.value(it->second) * (mt.percent ? 100 : 1);
        const double x = gx + bw * static_cast<double>(c);
        if (!std::isfinite(v)) {
          cairo_set_source_rgb(cr, 0.5, 0.5, 0.5);
          text(cr, x + bw / 2, a.py(0) - 4, "–", 11, Align::centre);
          continue;
        }
        set(cr, robot_colour(static_cast<int>(c)));
        cairo_rectangle(cr, x + 1, a.py(v), bw - 2, a.py(0) - a.py(v));
        cairo_fill(cr);
        cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
        text(cr, x + bw / 2, a.py(v) - 4, fmt_fixed(v, mt.percent ? (v < 10 ? 1 : 0) : 1), 10, Align::centre);
      }
      cairo_set_source_rgb(cr, 0, 0, 0);
      text(cr, a.x0 + gw * (static_cast<double>(s) + 0.5), a.y0 + a.h + 18,
           scenarios[s].empty() ? "(all)" : scenarios[s], 12, Align::centre, true);
    }
  }
  // Legend of the module combinations.
  double lx = 20;
  const double ly = height - 24.0;
  for (std::size_t c = 0; c < combos.size(); ++c) {
    set(cr, robot_colour(static_cast<int>(c)));
    cairo_rectangle(cr, lx, ly - 11, 14, 14);
    cairo_fill(cr);
    cairo_set_source_rgb(cr, 0, 0, 0);
    text(cr, lx + 20, ly, combos[c], 13);
    lx += 40 + text_width(cr, combos[c], 13);
  }
  canvas.finish();
  return out;
}

}  // namespace mrnav::render
