// Plots of a run: per-robot speed, clearance and SH intervention |a_safe − a_des| over
// time, the plan/task/collision events per robot, MH plan times (summary.json) with MH's failed plans
// over time (P lines); and the ablation CSV's four metrics (paper §VI: deadlock, collision and
// completion rate, average navigation duration) as bar charts.
#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>
#include <stdexcept>

#include "mrnav/sim/scenario.hpp"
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
  std::vector<std::pair<double, std::string>> mh_failures;  ///< (t, failed stage) of each "P … mh failed"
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
    if (module == "mh" && what == "failed") {
      // details: stage status (stage: goal_selection, search, optimization or dsht_check)
      mh_failures.emplace_back(seconds(t), std::string(details.substr(0, details.find(' '))));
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

/// An event style: a vertical offset in the robot's row, a colour and a shape.
struct EventStyle {
  double dy;
  Rgb c;
  int shape;  // 0 tick, 1 circle, 2 triangle, 3 cross, 4 diamond
  std::string label;
};

void event_marker(cairo_t* cr, double x, double y, const EventStyle& s) {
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
}

/// The events panel's frame: time grid, one row per robot, border, title.
void event_rows_frame(cairo_t* cr, const Axes& a, const PlotData& d, int n) {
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
}

/// Every event as a marker in its robot's row, then a legend of the styles that occur.
void event_markers(cairo_t* cr, const Axes& a, const PlotData& d, int n) {
  std::map<std::string, EventStyle> styles = {
      {"assigned", {-0.25, {0.17, 0.63, 0.17}, 2, "task assigned (T)"}},
      {"reached", {-0.25, {0.1, 0.1, 0.1}, 1, "goal reached (T)"}},
      {"abandoned", {-0.25, {0.5, 0.5, 0.5}, 3, "task abandoned (T)"}},
      {"lh accepted", {0.0, {0.12, 0.47, 0.71}, 0, "LH plan accepted (P)"}},
      {"robot deadlock_report", {0.0, {1.0, 0.5, 0.05}, 4, "deadlock report (P)"}},
      {"mh failed", {0.12, {0.45, 0.45, 0.45}, 0, "MH plan failed (P)"}},
      {"collision static", {0.25, {0.85, 0.05, 0.05}, 1, "collision, static (C)"}},
      {"collision dynamic", {0.25, {0.85, 0.05, 0.05}, 4, "collision, dynamic (C)"}},
      {"collision teammate", {0.25, {0.85, 0.05, 0.05}, 3, "collision, teammate (C)"}},
  };
  std::map<std::string, int> counts;
  const double row_h = a.h / n;
  for (const Event& e : d.events) {
    auto it = styles.find(e.what);
    if (it == styles.end()) {  // P lines of kinds not listed above get a grey style of their own
      it = styles.emplace(e.what, EventStyle{0.1, {0.45, 0.45, 0.45}, static_cast<int>(styles.size() % 5),
                                             e.what + " (P)"}).first;
    }
    ++counts[e.what];
    event_marker(cr, a.px(e.t), a.py(n - 1 - e.robot) + it->second.dy * row_h, it->second);
  }
  double ly = a.y0 + 8;
  for (const auto& [what, s] : styles) {
    if (!counts.count(what)) continue;
    event_marker(cr, a.x0 + a.w + 24, ly + 6, s);
    cairo_set_source_rgb(cr, 0, 0, 0);
    text(cr, a.x0 + a.w + 38, ly + 6, s.label + ", " + std::to_string(counts[what]), 12, Align::left, false, true);
    ly += 20;
  }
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
  event_rows_frame(cr, a, d, n);
  event_markers(cr, a, d, n);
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
       "MH writes a P line only for a failed plan (its plan times are in mh_plan_time); other P kinds get grey markers.",
       11);
  canvas.finish();
  return path;
}

/// The re-planning period of MH [s] from RUN_DIR/scenario.yaml (written by mrnav run); NaN when the
/// file is missing or cannot be read (a run directory of another version).
double replan_period_of(const std::filesystem::path& dir) {
  const std::filesystem::path yaml = dir / "scenario.yaml";
  if (!std::filesystem::exists(yaml)) return kNaN;
  try {
    return sim::load_scenario(yaml.string()).robot.mh.replan_period_s;
  } catch (const std::exception&) {
    return kNaN;
  }
}

/// A figure of summary.json as a number (NaN when missing or not a number).
double summary_number(const std::map<std::string, std::string>& summary, const std::string& key) {
  const auto it = summary.find(key);
  if (it == summary.end()) return kNaN;
  try {
    return std::stod(it->second);
  } catch (const std::exception&) {
    return kNaN;
  }
}

/// The MH plan-time figure's top panel: wall time per stage (log scale); returns its width.
double plan_time_panel(cairo_t* cr, int width, const PlotData& d, const std::map<std::string, std::string>& summary,
                       double replan_period_s) {
  const bool mh_on = d.h.modules.find("mh") != std::string::npos;
  const double plans = summary_number(summary, "mh.plans"), failures = summary_number(summary, "mh.failures");
  struct Stat {
    const char* key;
    const char* label;
  };
  const Stat stats[] = {{"p50", "median"}, {"mean", "mean"}, {"p99", "99th percentile"}, {"max", "max"}};
  struct Group {
    const char* key;
    const char* label;
  };
  const Group groups[] = {{"mh_plan_ms", "whole plan"},
                          {"mh_goal_ms", "goal selection"},
                          {"mh_search_ms", "discrete search"},
                          {"mh_opt_ms", "Bézier QP"}};
  double v[4][4];
  double lo = std::numeric_limits<double>::infinity(), hi = 0;
  bool any = false;
  for (int g = 0; g < 4; ++g)
    for (int k = 0; k < 4; ++k) {
      v[g][k] = summary_number(summary, std::string("timing.") + groups[g].key + "." + stats[k].key);
      if (std::isfinite(v[g][k]) && v[g][k] > 0) lo = std::min(lo, v[g][k]), hi = std::max(hi, v[g][k]), any = true;
    }
  const double period_ms = replan_period_s * 1000.0;
  if (std::isfinite(period_ms) && period_ms > 0) hi = std::max(hi, period_ms), lo = std::min(lo, period_ms);
  if (!any) lo = 0.01, hi = std::max(hi, 100.0);
  // Decades from below the smallest value to above the largest, at most 7 of them.
  const double dhi = std::ceil(std::log10(hi) + 1e-9);
  const double dlo = std::max(std::floor(std::log10(lo)), dhi - 7);
  Axes a{80, 60, width - 80.0 - 230, 330};
  a.xmin = 0;
  a.xmax = 4;
  a.ymin = dlo;
  a.ymax = std::max(dhi, dlo + 1);
  cairo_set_source_rgb(cr, 0.97, 0.97, 0.97);
  cairo_rectangle(cr, a.x0, a.y0, a.w, a.h);
  cairo_fill(cr);
  cairo_set_line_width(cr, 1);
  for (double e = a.ymin; e <= a.ymax + 1e-9; e += 1) {
    cairo_set_source_rgb(cr, 0.86, 0.86, 0.86);
    cairo_move_to(cr, a.x0, std::round(a.py(e)) + 0.5);
    cairo_line_to(cr, a.x0 + a.w, std::round(a.py(e)) + 0.5);
    cairo_stroke(cr);
    cairo_set_source_rgb(cr, 0.2, 0.2, 0.2);
    const double ms = std::pow(10.0, e);
    text(cr, a.x0 - 6, a.py(e), ms >= 1 ? fmt_fixed(ms, 0) : fmt(ms, ms), 12, Align::right, false, true);
  }
  cairo_set_source_rgb(cr, 0.3, 0.3, 0.3);
  cairo_rectangle(cr, a.x0 + 0.5, a.y0 + 0.5, a.w, a.h);
  cairo_stroke(cr);
  cairo_set_source_rgb(cr, 0, 0, 0);
  text(cr, a.x0 + a.w / 2, a.y0 - 30, title_of(d.h, "MH plan time"), 15, Align::centre, true);
  text(cr, a.x0 + a.w / 2, a.y0 - 10, "wall time per call, this machine (summary.json timing; log scale)", 12,
       Align::centre);
  cairo_save(cr);
  cairo_translate(cr, a.x0 - 56, a.y0 + a.h / 2);
  cairo_rotate(cr, -M_PI / 2);
  text(cr, 0, 0, "plan time [ms]", 13, Align::centre);
  cairo_restore(cr);
  if (!any) {
    cairo_set_source_rgb(cr, 0.35, 0.35, 0.35);
    text(cr, a.x0 + a.w / 2, a.y0 + a.h / 2,
         !mh_on ? "MH is off in this run [" + d.h.modules + "]: no plans"
                : summary.empty() ? "no summary.json in the run directory: plan times unknown"
                                  : "no MH plan times in summary.json",
         14, Align::centre, false, true);
  }
  const double bw = std::min(36.0, (a.w / 4 - 30) / 4);
  for (int g = 0; g < 4; ++g) {
    const double gx = a.px(g) + (a.w / 4 - 4 * bw) / 2;
    for (int k = 0; k < 4 && any; ++k) {
      const double x = gx + bw * k;
      if (!std::isfinite(v[g][k]) || v[g][k] <= 0) continue;
      const double y = std::max(a.ymin, std::log10(v[g][k]));
      set(cr, robot_colour(k));
      cairo_rectangle(cr, x + 1, a.py(y), bw - 2, a.py(a.ymin) - a.py(y));
      cairo_fill(cr);
      cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
      // Three significant digits from 1 ms on, two below.
      const int decimals = v[g][k] >= 100 ? 0
                           : v[g][k] >= 1 ? 2 - static_cast<int>(std::floor(std::log10(v[g][k])))
                                          : std::min(7, 1 - static_cast<int>(std::floor(std::log10(v[g][k]))));
      const std::string label = fmt_fixed(v[g][k], decimals);
      text(cr, x + bw / 2, a.py(y) - 4, label, text_width(cr, label, 10) > bw ? 8 : 10, Align::centre);
    }
    cairo_set_source_rgb(cr, 0, 0, 0);
    text(cr, a.px(g + 0.5), a.y0 + a.h + 18, groups[g].label, 12, Align::centre, true);
    const double n = summary_number(summary, std::string("timing.") + groups[g].key + ".count");
    cairo_set_source_rgb(cr, 0.35, 0.35, 0.35);
    text(cr, a.px(g + 0.5), a.y0 + a.h + 34, std::isfinite(n) ? fmt_fixed(n, 0) + " calls" : "", 11, Align::centre);
  }
  if (std::isfinite(period_ms) && period_ms > 0) {
    cairo_set_source_rgb(cr, 0.85, 0.05, 0.05);
    cairo_set_line_width(cr, 2);  // on whole pixel rows: crisp in the PNG
    const double dash[] = {6, 4};
    cairo_set_dash(cr, dash, 2, 0);
    const double yp = std::round(a.py(std::log10(period_ms)));
    cairo_move_to(cr, a.x0, yp);
    cairo_line_to(cr, a.x0 + a.w, yp);
    cairo_stroke(cr);
    cairo_set_dash(cr, nullptr, 0, 0);
    text(cr, a.x0 + a.w - 4, a.py(std::log10(period_ms)) - 5,
         "re-planning period " + fmt_fixed(period_ms, 0) + " ms", 11, Align::right);
  }
  double ly = a.y0 + 4;
  for (int k = 0; k < 4; ++k) {
    set(cr, robot_colour(k));
    cairo_rectangle(cr, a.x0 + a.w + 20, ly, 14, 14);
    cairo_fill(cr);
    cairo_set_source_rgb(cr, 0, 0, 0);
    text(cr, a.x0 + a.w + 40, ly + 7, stats[k].label, 12, Align::left, false, true);
    ly += 22;
  }
  cairo_set_source_rgb(cr, 0.2, 0.2, 0.2);
  if (std::isfinite(plans)) {
    text(cr, a.x0 + a.w + 20, ly + 16, fmt_fixed(plans, 0) + " plans", 12, Align::left, true);
    text(cr, a.x0 + a.w + 20, ly + 34,
         (std::isfinite(failures) ? fmt_fixed(failures, 0) : std::string("?")) + " failed", 12, Align::left, true);
  }
  return a.w;
}

/// The MH plan-time figure's bottom panel, `w` wide: failed plans per time bin, stacked by stage;
/// and the figure's footnote, at the bottom of the `height` pixels.
void plan_failure_panel(cairo_t* cr, double w, int height, const PlotData& d) {
  const bool mh_on = d.h.modules.find("mh") != std::string::npos;
  const std::pair<const char*, Rgb> stages[] = {{"goal", {0.549, 0.337, 0.294}},
                                                {"search", {0.890, 0.467, 0.761}},
                                                {"optimize", {0.090, 0.745, 0.812}},
                                                {"dsht_check", {0.737, 0.741, 0.133}}};
  Axes b{80, 470, w, 210};
  b.xmin = 0;
  b.xmax = std::max(d.t_end, 1e-3);
  const double bin = std::max(nice_step(b.xmax, 60), 0.2);
  const auto bins = static_cast<std::size_t>(std::ceil(b.xmax / bin - 1e-9)) + 1;
  std::vector<std::array<int, 5>> count(bins, std::array<int, 5>{});
  std::array<int, 5> total{};
  for (const auto& [t, stage] : d.mh_failures) {
    int k = 4;  // a stage this plot does not know
    for (int j = 0; j < 4; ++j)
      if (stage == stages[j].first) k = j;
    const auto i = std::min(bins - 1, static_cast<std::size_t>(std::max(0.0, t) / bin));
    ++count[i][static_cast<std::size_t>(k)];
    ++total[static_cast<std::size_t>(k)];
  }
  int peak = 1;
  for (const auto& c : count) peak = std::max(peak, c[0] + c[1] + c[2] + c[3] + c[4]);
  b.fit_y(0, peak, true);
  b.frame(cr, "", "simulated time [s]", "failed plans");
  cairo_set_source_rgb(cr, 0, 0, 0);
  text(cr, b.x0, b.y0 - 10,
       "MH plans that failed per " + fmt(bin, bin) + " s (\"P … mh failed\" lines), by the stage that failed", 12,
       Align::left, true);
  for (std::size_t i = 0; i < bins; ++i) {
    double base = 0;
    for (int k = 0; k < 5; ++k) {
      const int c = count[i][static_cast<std::size_t>(k)];
      if (!c) continue;
      if (k < 4) set(cr, stages[k].second);
      else cairo_set_source_rgb(cr, 0.45, 0.45, 0.45);
      const double x0 = b.px(static_cast<double>(i) * bin), x1 = std::min(b.px((static_cast<double>(i) + 1) * bin), b.x0 + b.w);
      cairo_rectangle(cr, x0 + 0.5, b.py(base + c), std::max(1.0, x1 - x0 - 1), b.py(base) - b.py(base + c));
      cairo_fill(cr);
      base += c;
    }
  }
  if (d.mh_failures.empty()) {
    cairo_set_source_rgb(cr, 0.35, 0.35, 0.35);
    text(cr, b.x0 + b.w / 2, b.y0 + b.h / 2, mh_on ? "no MH plan failed" : "MH is off in this run", 14, Align::centre,
         false, true);
  }
  double ly = b.y0 + 4;
  for (int k = 0; k < 5; ++k) {
    if (k == 4 && !total[4]) continue;
    if (k < 4) set(cr, stages[k].second);
    else cairo_set_source_rgb(cr, 0.45, 0.45, 0.45);
    cairo_rectangle(cr, b.x0 + b.w + 20, ly, 14, 14);
    cairo_fill(cr);
    cairo_set_source_rgb(cr, 0, 0, 0);
    text(cr, b.x0 + b.w + 40, ly + 7, std::string(k < 4 ? stages[k].first : "other") + ", " + std::to_string(total[static_cast<std::size_t>(k)]),
         12, Align::left, false, true);
    ly += 22;
  }
  cairo_set_source_rgb(cr, 0.35, 0.35, 0.35);
  text(cr, b.x0, height - 12,
       "Plan times are wall-clock, so they are not in the hashed event log: summary.json keeps their histogram "
       "(p50/p99/max/mean), not one value per plan.",
       11);
}

/// MH plan times: per stage the p50, mean, p99 and max wall time of summary.json's `timing` (a log
/// scale, with the re-planning period as the real-time limit), and below it the failed plans (the
/// "P … mh failed" lines) per time bin of simulated time, stacked by the stage that failed. Plan
/// times are wall-clock figures and so are kept out of the hashed event log: summary.json holds their
/// histogram, not one value per plan.
std::string mh_plan_time_plot(const std::string& path, Format format, const PlotData& d,
                              const std::map<std::string, std::string>& summary, double replan_period_s) {
  const int width = 1100, height = 760;
  Canvas canvas(path, format, width, height);
  cairo_t* cr = canvas.cr();
  const double w = plan_time_panel(cr, width, d, summary, replan_period_s);
  plan_failure_panel(cr, w, height, d);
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
  written.push_back(mh_plan_time_plot((out / (std::string("mh_plan_time") + ext)).string(), format, d,
                                      read_summary((dir / "summary.json").string()), replan_period_of(dir)));
  return written;
}

namespace {

/// The ablation CSV's rows with status ok, grouped by (scenario, combination) in first-seen order.
struct AblationTable {
  std::vector<std::string> scenarios, combos;
  std::map<std::pair<std::string, std::string>, Group> groups;
  int skipped = 0;  ///< rows with another status (failed, n/a)
};

/// The columns plot_ablation reads, by index into the header (-1: absent and optional).
struct AblationColumns {
  int scen, comb, tasks, coll, comp, rob, dead, nav, status;
};

AblationColumns ablation_columns(const std::string& csv, const std::vector<std::string>& head) {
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
  AblationColumns c;
  c.scen = col({"scenario"}, false);
  c.comb = col({"combination", "modules"}, true);
  c.tasks = col({"tasks"}, true);
  c.coll = col({"tasks_collided"}, true);
  c.comp = col({"tasks_completed"}, true);
  c.rob = col({"robots"}, true);
  c.dead = col({"robots_deadlocked"}, true);
  c.nav = col({"avg_navigation_duration_s"}, false);
  c.status = col({"status"}, false);  // mrnav ablation: ok, failed or n/a (module not in the build)
  return c;
}

/// One data row (line `number` of the file) added to its group.
void add_ablation_row(const std::string& csv, int number, const std::vector<std::string>& head,
                      const std::vector<std::string>& v, const AblationColumns& c, AblationTable& t) {
  auto num = [&](int k) {
    if (k < 0) return kNaN;
    const std::string& s = v[static_cast<std::size_t>(k)];
    if (s.empty() || s == "nan" || s == "NaN" || s == "-") return kNaN;
    try {
      std::size_t used = 0;
      const double x = std::stod(s, &used);
      if (used != s.size()) throw std::invalid_argument(s);
      return x;
    } catch (const std::exception&) {
      throw std::invalid_argument(csv + ":" + std::to_string(number) + ": column '" + head[static_cast<std::size_t>(k)] +
                                  "': '" + s + "' is not a number");
    }
  };
  if (c.status >= 0 && v[static_cast<std::size_t>(c.status)] != "ok") {
    ++t.skipped;
    return;
  }
  const std::string scen = c.scen >= 0 ? v[static_cast<std::size_t>(c.scen)] : "";
  const std::string comb = v[static_cast<std::size_t>(c.comb)];
  if (std::find(t.scenarios.begin(), t.scenarios.end(), scen) == t.scenarios.end()) t.scenarios.push_back(scen);
  if (std::find(t.combos.begin(), t.combos.end(), comb) == t.combos.end()) t.combos.push_back(comb);
  Group& g = t.groups[{scen, comb}];
  const double tasks = num(c.tasks), completed = num(c.comp);
  g.tasks += std::isfinite(tasks) ? tasks : 0;
  g.collided += std::isfinite(num(c.coll)) ? num(c.coll) : 0;
  g.completed += std::isfinite(completed) ? completed : 0;
  g.robots += std::isfinite(num(c.rob)) ? num(c.rob) : 0;
  g.deadlocked += std::isfinite(num(c.dead)) ? num(c.dead) : 0;
  const double nav = num(c.nav);
  if (std::isfinite(nav) && std::isfinite(completed) && completed > 0) {
    g.nav_weighted += nav * completed;
    g.nav_weight += completed;
  }
  ++g.runs;
}

AblationTable read_ablation_csv(const std::string& csv) {
  std::ifstream f(csv);
  if (!f) throw std::invalid_argument(csv + ": cannot open the ablation CSV");
  std::string line;
  if (!std::getline(f, line)) throw std::invalid_argument(csv + ":1: empty file, expected a header row");
  const std::vector<std::string> head = split_csv(line);
  const AblationColumns columns = ablation_columns(csv, head);
  AblationTable t;
  int number = 1;
  while (std::getline(f, line)) {
    ++number;
    if (line.empty() || line == "\r") continue;
    const std::vector<std::string> v = split_csv(line);
    if (v.size() != head.size())
      throw std::invalid_argument(csv + ":" + std::to_string(number) + ": " + std::to_string(v.size()) +
                                  " columns, the header has " + std::to_string(head.size()));
    add_ablation_row(csv, number, head, v, columns, t);
  }
  if (t.groups.empty())
    throw std::invalid_argument(csv + ": no data rows below the header" +
                                (t.skipped ? " with status 'ok' (" + std::to_string(t.skipped) + " others)" : std::string()));
  return t;
}

/// A panel's metric of a group.
struct AblationMetric {
  const char* title;
  const char* unit;
  bool percent;
  double (*value)(const Group&);
};

/// A panel's frame: background, y grid with labels, border, title and unit (no x ticks: the
/// x axis holds categories).
void ablation_frame(cairo_t* cr, const Axes& a, const AblationMetric& mt) {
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
}

/// One panel: per scenario a group of bars, one per module combination.
void ablation_panel(cairo_t* cr, Axes a, const AblationMetric& mt, const AblationTable& t) {
  a.xmin = 0;
  a.xmax = static_cast<double>(t.scenarios.size());
  double hi = 0;
  for (const auto& [k, g] : t.groups) {
    const double v = mt.value(g) * (mt.percent ? 100 : 1);
    if (std::isfinite(v)) hi = std::max(hi, v);
  }
  if (mt.percent) hi = std::max(hi, 1.0);
  a.fit_y(0, mt.percent ? std::min(100.0, hi * 1.12) : hi * 1.12, true);
  ablation_frame(cr, a, mt);
  const double gw = a.w / static_cast<double>(t.scenarios.size());
  const double bw = std::min(40.0, (gw - 20) / static_cast<double>(t.combos.size()));
  for (std::size_t s = 0; s < t.scenarios.size(); ++s) {
    const double gx = a.x0 + gw * static_cast<double>(s) + (gw - bw * static_cast<double>(t.combos.size())) / 2;
    for (std::size_t c = 0; c < t.combos.size(); ++c) {
      const auto it = t.groups.find({t.scenarios[s], t.combos[c]});
      if (it == t.groups.end()) continue;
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
         t.scenarios[s].empty() ? "(all)" : t.scenarios[s], 12, Align::centre, true);
  }
}

}  // namespace

std::string plot_ablation(const std::string& csv, const std::string& out, Format format) {
  const AblationTable t = read_ablation_csv(csv);
  // Four panels (2 × 2); in each, per scenario a group of bars, one per module combination.
  const AblationMetric metrics[] = {
      {"deadlock rate (robots deadlocked / robots)", "%", true,
       [](const Group& g) { return g.robots > 0 ? g.deadlocked / g.robots : kNaN; }},
      {"collision rate (tasks collided / tasks)", "%", true,
       [](const Group& g) { return g.tasks > 0 ? g.collided / g.tasks : kNaN; }},
      {"completion rate (tasks completed / tasks)", "%", true,
       [](const Group& g) { return g.tasks > 0 ? g.completed / g.tasks : kNaN; }},
      {"average navigation duration", "s", false,
       [](const Group& g) { return g.nav_weight > 0 ? g.nav_weighted / g.nav_weight : kNaN; }},
  };
  const int pw = std::max(560, static_cast<int>(120 + t.scenarios.size() * (t.combos.size() * 26 + 30)));
  const int ph = 380;
  const int width = 2 * pw, height = 2 * ph + 90;
  Canvas canvas(out, format, width, height);
  cairo_t* cr = canvas.cr();
  cairo_set_source_rgb(cr, 0, 0, 0);
  int runs = 0;
  for (const auto& [k, g] : t.groups) runs += g.runs;
  text(cr, 20, 28, "ablation: " + std::filesystem::path(csv).filename().string() + " — " + std::to_string(runs) +
                       " runs" + (t.skipped ? " (" + std::to_string(t.skipped) + " failed or n/a left out)" : std::string()) +
                       ", rates pooled over seeds (Σ numerator / Σ denominator)",
       16, Align::left, true);
  for (int p = 0; p < 4; ++p)
    ablation_panel(cr, Axes{static_cast<double>((p % 2) * pw + 80), static_cast<double>((p / 2) * ph + 80), pw - 110.0, ph - 130.0},
                   metrics[p], t);
  // Legend of the module combinations.
  double lx = 20;
  const double ly = height - 24.0;
  for (std::size_t c = 0; c < t.combos.size(); ++c) {
    set(cr, robot_colour(static_cast<int>(c)));
    cairo_rectangle(cr, lx, ly - 11, 14, 14);
    cairo_fill(cr);
    cairo_set_source_rgb(cr, 0, 0, 0);
    text(cr, lx + 20, ly, t.combos[c], 13);
    lx += 40 + text_width(cr, t.combos[c], 13);
  }
  canvas.finish();
  return out;
}

}  // namespace mrnav::render
