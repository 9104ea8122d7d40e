// The picture of a run: world boxes, dynamic obstacles' paths and final positions, the
// robots' flown paths, goals, collisions, a scale bar and a legend with the run's metrics; top (x–y)
// or side (x–z) view, PNG or SVG. The log is streamed; paths are thinned to a bounded size.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <limits>
#include <map>
#include <stdexcept>

#include "render.hpp"
#include "render_log.hpp"

namespace mrnav::render {

View parse_view(const std::string& s) {
  if (s == "top") return View::top;
  if (s == "side") return View::side;
  throw std::invalid_argument("--view: expected top or side, got '" + s + "'");
}

namespace {

struct Goal {
  int robot;
  V3 p;
};
struct Collision {
  double t_s;
  int robot;
  std::string kind;
  V3 p;
};

/// What the picture needs from the log.
struct WorldData : LogVisitor {
  LogHeader h;
  std::vector<Box> statics;
  std::vector<Polyline> robots;
  std::vector<Polyline> obstacles;
  std::vector<V3> obstacle_size;
  std::vector<Goal> goals;
  std::vector<Collision> collisions;
  std::map<std::string, int> collisions_by_kind;
  std::vector<V3> last_position;     ///< per robot, from its latest S line
  std::vector<V3> deadlock_reports;  ///< where robots reported a deadlock (P ... robot deadlock_report)
  int tasks_assigned = 0, tasks_reached = 0, tasks_abandoned = 0;
  double t_end_s = 0;
  Box bounds{{1e300, 1e300, 1e300}, {-1e300, -1e300, -1e300}};
  double robot_tol = 0.01, obstacle_tol = 0.05;

  void grow(V3 p) {
    bounds.min = {std::min(bounds.min.x, p.x), std::min(bounds.min.y, p.y), std::min(bounds.min.z, p.z)};
    bounds.max = {std::max(bounds.max.x, p.x), std::max(bounds.max.y, p.y), std::max(bounds.max.z, p.z)};
  }
  void header(const LogHeader& hd) override {
    h = hd;
    if (h.has_workspace) {
      const V3 d = h.workspace.max - h.workspace.min;
      const double extent = std::max({d.x, d.y, d.z, 1.0});
      robot_tol = extent / 4000;
      obstacle_tol = extent / 800;
    }
    robots.assign(static_cast<std::size_t>(h.robots), Polyline(robot_tol, 100000));
    last_position.assign(static_cast<std::size_t>(h.robots), V3{});
  }
  void static_box(int, const Box& b) override {
    statics.push_back(b);
    grow(b.min);
    grow(b.max);
  }
  void obstacle(std::int64_t t, int id, V3 c, V3 size) override {
    const auto i = static_cast<std::size_t>(id);
    if (i >= obstacles.size()) {
      obstacles.resize(i + 1, Polyline(obstacle_tol, 4000));
      obstacle_size.resize(i + 1);
    }
    obstacles[i].add(c);
    obstacle_size[i] = size;
    t_end_s = std::max(t_end_s, seconds(t));
  }
  void state(const StateRecord& s) override {
    robots[static_cast<std::size_t>(s.robot)].add(s.p);
    last_position[static_cast<std::size_t>(s.robot)] = s.p;
    grow(s.p);
    t_end_s = std::max(t_end_s, seconds(s.t_ns));
  }
  void task(std::int64_t t, int robot, std::int64_t, std::string_view what, bool has_p, V3 p) override {
    if (what == "assigned") {
      ++tasks_assigned;
      if (has_p) goals.push_back({robot, p});
    } else if (what == "reached") {
      ++tasks_reached;
    } else if (what == "abandoned") {
      ++tasks_abandoned;
    }
    t_end_s = std::max(t_end_s, seconds(t));
  }
  void collision(std::int64_t t, int robot, std::string_view kind, std::int64_t, V3 p) override {
    collisions.push_back({seconds(t), robot, std::string(kind), p});
    ++collisions_by_kind[std::string(kind)];
  }
  void plan(std::int64_t, int robot, std::string_view module, std::string_view what, std::string_view) override {
    if (module == "robot" && what == "deadlock_report")
      deadlock_reports.push_back(last_position[static_cast<std::size_t>(robot)]);
  }
};

const Rgb kStatic{0.50, 0.52, 0.56};
const Rgb kObstacle{1.0, 0.50, 0.05};
const Rgb kCollision{0.85, 0.05, 0.05};
const Rgb kDeadlock{1.0, 0.85, 0.0};

/// World → pixel mapping of the map area for one view.
struct Map {
  View view;
  double u0, v0, u1, v1;  ///< world range shown (u = x, v = y or z)
  double ox, oy, s;       ///< pixel origin (top-left of the map area) and pixels per metre
  double px(V3 p) const { return ox + (p.x - u0) * s; }
  double py(V3 p) const { return oy + (v1 - (view == View::top ? p.y : p.z)) * s; }
  double width() const { return (u1 - u0) * s; }
  double height() const { return (v1 - v0) * s; }
};

std::string get(const std::map<std::string, std::string>& m, const std::string& key, const std::string& dflt = "?") {
  const auto it = m.find(key);
  return it == m.end() ? dflt : it->second;
}
double getd(const std::map<std::string, std::string>& m, const std::string& key) {
  const auto it = m.find(key);
  if (it == m.end()) return std::numeric_limits<double>::quiet_NaN();
  try {
    return std::stod(it->second);
  } catch (...) {
    return std::numeric_limits<double>::quiet_NaN();
  }
}
std::string pct(double num, double den) {
  if (!(den > 0)) return "–";
  return fmt_fixed(100.0 * num / den, 1) + " %";
}

void path(cairo_t* cr, const Map& m, const std::vector<V3>& pts) {
  for (std::size_t i = 0; i < pts.size(); ++i) {
    if (i == 0) cairo_move_to(cr, m.px(pts[i]), m.py(pts[i]));
    else cairo_line_to(cr, m.px(pts[i]), m.py(pts[i]));
  }
}

void box(cairo_t* cr, const Map& m, const Box& b) {
  const double x0 = m.px(b.min), x1 = m.px(b.max);
  const double y0 = m.py(b.max), y1 = m.py(b.min);
  cairo_rectangle(cr, x0, y0, x1 - x0, y1 - y0);
}

/// Robot footprint (at least a few pixels so that it shows).
void robot_box(cairo_t* cr, const Map& m, V3 c, V3 size) {
  const double w = std::max(size.x * m.s, 7.0);
  const double h = std::max((m.view == View::top ? size.y : size.z) * m.s, 7.0);
  cairo_rectangle(cr, m.px(c) - w / 2, m.py(c) - h / 2, w, h);
}

void collision_marker(cairo_t* cr, double x, double y, const std::string& kind) {
  const double r = 6.5;
  cairo_new_path(cr);
  if (kind == "static") {
    cairo_arc(cr, x, y, r, 0, 2 * M_PI);
  } else if (kind == "dynamic") {
    cairo_move_to(cr, x, y - r * 1.25);
    cairo_line_to(cr, x + r * 1.25, y);
    cairo_line_to(cr, x, y + r * 1.25);
    cairo_line_to(cr, x - r * 1.25, y);
    cairo_close_path(cr);
  } else {
    cairo_rectangle(cr, x - r, y - r, 2 * r, 2 * r);
  }
  set(cr, kCollision);
  cairo_fill_preserve(cr);
  cairo_set_source_rgb(cr, 0.35, 0, 0);
  cairo_set_line_width(cr, 1.5);
  cairo_stroke(cr);
}

/// A warning triangle where a robot reported a deadlock.
void deadlock_marker(cairo_t* cr, double x, double y) {
  const double r = 7;
  cairo_move_to(cr, x, y - r);
  cairo_line_to(cr, x + r * 0.95, y + r * 0.7);
  cairo_line_to(cr, x - r * 0.95, y + r * 0.7);
  cairo_close_path(cr);
  set(cr, kDeadlock);
  cairo_fill_preserve(cr);
  cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
  cairo_set_line_width(cr, 1.2);
  cairo_stroke(cr);
}

void goal_marker(cairo_t* cr, double x, double y, Rgb c) {
  const double r = 4;
  set(cr, c);
  cairo_set_line_width(cr, 1.8);
  cairo_move_to(cr, x - r, y - r);
  cairo_line_to(cr, x + r, y + r);
  cairo_move_to(cr, x - r, y + r);
  cairo_line_to(cr, x + r, y - r);
  cairo_stroke(cr);
}

/// The workspace, the grid with its labels and the axis titles.
void draw_grid(cairo_t* cr, const Map& m, const WorldData& d) {
  const bool top = m.view == View::top;
  cairo_set_source_rgb(cr, 0.93, 0.93, 0.93);
  cairo_rectangle(cr, m.ox, m.oy, m.width(), m.height());
  cairo_fill(cr);
  if (d.h.has_workspace) {
    cairo_set_source_rgb(cr, 1, 1, 1);
    box(cr, m, d.h.workspace);
    cairo_fill(cr);
  }
  const double step = nice_step(std::max(m.u1 - m.u0, m.v1 - m.v0), 10);
  cairo_set_line_width(cr, 1);
  for (double u = std::ceil(m.u0 / step) * step; u <= m.u1 + 1e-9; u += step) {
    const double x = std::round(m.ox + (u - m.u0) * m.s) + 0.5;
    cairo_set_source_rgb(cr, 0.88, 0.88, 0.88);
    cairo_move_to(cr, x, m.oy);
    cairo_line_to(cr, x, m.oy + m.height());
    cairo_stroke(cr);
    cairo_set_source_rgb(cr, 0.25, 0.25, 0.25);
    text(cr, x, m.oy + m.height() + 15, fmt(u, step), 11, Align::centre);
  }
  for (double v = std::ceil(m.v0 / step) * step; v <= m.v1 + 1e-9; v += step) {
    const double y = std::round(m.oy + (m.v1 - v) * m.s) + 0.5;
    cairo_set_source_rgb(cr, 0.88, 0.88, 0.88);
    cairo_move_to(cr, m.ox, y);
    cairo_line_to(cr, m.ox + m.width(), y);
    cairo_stroke(cr);
    cairo_set_source_rgb(cr, 0.25, 0.25, 0.25);
    text(cr, m.ox - 5, y, fmt(v, step), 11, Align::right, false, true);
  }
  cairo_set_source_rgb(cr, 0.25, 0.25, 0.25);
  text(cr, m.ox + m.width() / 2, m.oy + m.height() + 32, "x [m]", 12, Align::centre);
  text(cr, m.ox - 40, m.oy + m.height() / 2, top ? "y [m]" : "z [m]", 12, Align::centre, false, true);
}

/// Static boxes and dynamic obstacles (paths and where they were at the end).
void draw_obstacles(cairo_t* cr, const Map& m, const WorldData& d) {
  const bool top = m.view == View::top;
  // Static boxes: solid from above; from the side they overlap, so translucent (darker = more boxes).
  for (const Box& b : d.statics) {
    box(cr, m, b);
    set(cr, kStatic, top ? 0.85 : 0.22);
    cairo_fill_preserve(cr);
    set(cr, {0.3, 0.3, 0.33}, top ? 0.9 : 0.35);
    cairo_set_line_width(cr, 0.8);
    cairo_stroke(cr);
  }
  // Dynamic obstacles: paths (light) and where they were at the end.
  // Many obstacles: lighter paths, so that the robots' paths stay readable.
  const double many = std::clamp(std::sqrt(40.0 / std::max<double>(1.0, static_cast<double>(d.obstacles.size()))), 0.4, 1.0);
  cairo_set_line_width(cr, 1.0);
  set(cr, kObstacle, 0.3 * many);
  cairo_set_antialias(cr, CAIRO_ANTIALIAS_NONE);  // crisp hair lines: far smaller PNGs of busy worlds
  for (const Polyline& o : d.obstacles) {
    if (o.empty()) continue;
    path(cr, m, o.points());
    cairo_stroke(cr);
  }
  cairo_set_antialias(cr, CAIRO_ANTIALIAS_DEFAULT);
  for (std::size_t i = 0; i < d.obstacles.size(); ++i) {
    if (d.obstacles[i].empty()) continue;
    box(cr, m, box_around(d.obstacles[i].last(), d.obstacle_size[i]));
    set(cr, kObstacle, 0.45 * many);
    cairo_fill_preserve(cr);
    set(cr, {0.65, 0.3, 0.0}, 0.9);
    cairo_set_line_width(cr, 0.8);
    cairo_stroke(cr);
  }
}

void draw_robots(cairo_t* cr, const Map& m, const WorldData& d) {
  // Goals, then the robots' paths, start and end.
  for (const Goal& g : d.goals) goal_marker(cr, m.px(g.p), m.py(g.p), robot_colour(g.robot));
  for (std::size_t i = 0; i < d.robots.size(); ++i) {
    const Polyline& r = d.robots[i];
    if (r.empty()) continue;
    const Rgb c = robot_colour(static_cast<int>(i));
    const std::vector<V3> pts = r.points();
    path(cr, m, pts);
    set(cr, c, 0.9);
    cairo_set_line_width(cr, 2.0);
    cairo_stroke(cr);
    cairo_arc(cr, m.px(pts.front()), m.py(pts.front()), 4.5, 0, 2 * M_PI);
    cairo_set_source_rgb(cr, 1, 1, 1);
    cairo_fill_preserve(cr);
    set(cr, c);
    cairo_set_line_width(cr, 2);
    cairo_stroke(cr);
  }
  for (std::size_t i = 0; i < d.robots.size(); ++i) {
    if (d.robots[i].empty()) continue;
    const V3 p = d.robots[i].last();
    robot_box(cr, m, p, d.h.robot_size);
    set(cr, robot_colour(static_cast<int>(i)));
    cairo_fill_preserve(cr);
    cairo_set_source_rgb(cr, 0, 0, 0);
    cairo_set_line_width(cr, 1.2);
    cairo_stroke(cr);
    cairo_set_source_rgb(cr, 0, 0, 0);
    text(cr, m.px(p) + 7, m.py(p) - 7, std::to_string(i), 12, Align::left, true);
  }
  for (const V3& p : d.deadlock_reports) deadlock_marker(cr, m.px(p), m.py(p));
}

void draw_collisions(cairo_t* cr, const Map& m, const WorldData& d) {
  // Collisions; repeated contact episodes at one place get a count ("3×") next to their marker.
  struct Cluster {
    double x, y;
    int n;
  };
  std::vector<Cluster> clusters;
  for (const Collision& c : d.collisions) {
    const double x = m.px(c.p), y = m.py(c.p);
    collision_marker(cr, x, y, c.kind);
    auto it = std::find_if(clusters.begin(), clusters.end(),
                           [&](const Cluster& k) { return std::hypot(k.x - x, k.y - y) < 10; });
    if (it == clusters.end()) clusters.push_back({x, y, 1});
    else ++it->n;
  }
  for (const Cluster& k : clusters) {
    if (k.n < 2) continue;
    const std::string label = std::to_string(k.n) + "×";
    const double w = text_width(cr, label, 12, true);
    cairo_set_source_rgba(cr, 1, 1, 1, 0.85);
    cairo_rectangle(cr, k.x + 9, k.y - 2, w + 4, 15);
    cairo_fill(cr);
    set(cr, {0.55, 0.0, 0.0});
    text(cr, k.x + 11, k.y + 10, label, 12, Align::left, true);
  }
}

/// Scale bar, bottom left inside the map.
void draw_scale_bar(cairo_t* cr, const Map& m) {
  const double target = (m.u1 - m.u0) / 6;
  const double len = nice_step(target, 1);
  const double x = m.ox + 14, y = m.oy + m.height() - 16, w = len * m.s;
  cairo_set_source_rgba(cr, 1, 1, 1, 0.85);
  cairo_rectangle(cr, x - 6, y - 20, w + 12, 28);
  cairo_fill(cr);
  cairo_set_source_rgb(cr, 0, 0, 0);
  cairo_rectangle(cr, x, y - 3, w / 2, 6);
  cairo_fill(cr);
  cairo_rectangle(cr, x + 0.5, y - 2.5, w, 6);
  cairo_set_line_width(cr, 1);
  cairo_stroke(cr);
  text(cr, x + w / 2, y - 7, fmt(len, len) + " m", 12, Align::centre, true);
}

/// The legend panel's "Run" rows from y on (the run's metrics); returns the y below them.
double draw_run_rows(cairo_t* cr, const WorldData& d, const std::map<std::string, std::string>& summary,
                     const std::string& scenario, double x, double y) {
  auto row = [&](const std::string& key, const std::string& value) {
    cairo_set_source_rgb(cr, 0.35, 0.35, 0.35);
    text(cr, x, y, key, 12.5);
    cairo_set_source_rgb(cr, 0, 0, 0);
    text(cr, x + 118, y, value, 12.5, Align::left, true);
    y += 19;
  };
  cairo_set_source_rgb(cr, 0, 0, 0);
  text(cr, x, y + 4, "Run", 15, Align::left, true);
  y += 26;
  const bool have_summary = !summary.empty();
  row("scenario", scenario);
  row("modules", have_summary ? get(summary, "modules") : d.h.modules);
  row("seed", have_summary ? get(summary, "seed") : d.h.seed);
  row("robots", std::to_string(d.h.robots));
  row("simulated", fmt_fixed(have_summary ? getd(summary, "sim_time_s") : d.t_end_s, 1) + " s");
  if (have_summary) {
    const double tasks = getd(summary, "tasks"), col = getd(summary, "tasks_collided"),
                 comp = getd(summary, "tasks_completed"), robots = getd(summary, "robots"),
                 dead = getd(summary, "robots_deadlocked");
    row("tasks", get(summary, "tasks") + " counted, " + get(summary, "tasks_unfinished") + " unfinished");
    row("  completed", get(summary, "tasks_completed") + "  (" + pct(comp, tasks) + ")");
    row("  collided", get(summary, "tasks_collided") + "  (" + pct(col, tasks) + ")");
    row("  abandoned", get(summary, "tasks_abandoned", "0"));
    row("deadlocked", get(summary, "robots_deadlocked") + " of " + get(summary, "robots") + "  (" + pct(dead, robots) +
                          ")");
    row("collisions", get(summary, "collisions.episodes", "0") + " episodes: " + get(summary, "collisions.static", "0") +
                          " static, " + get(summary, "collisions.dynamic", "0") + " dynamic, " +
                          get(summary, "collisions.teammate", "0") + " teammate,");
    row("", get(summary, "collisions.ground", "0") + " ground, " + get(summary, "collisions.boundary", "0") +
                " boundary; " + get(summary, "collisions.outside_tasks", "0") + " without a task");
    const double nav = getd(summary, "avg_navigation_duration_s"), clr = getd(summary, "min_clearance_m");
    row("avg. nav. time", std::isfinite(nav) ? fmt_fixed(nav, 2) + " s" : "–");
    row("min. clearance", std::isfinite(clr) ? fmt_fixed(clr, 3) + " m" : "–");
    const double mh_plans = getd(summary, "mh.plans");
    if (std::isfinite(mh_plans) && mh_plans > 0)
      row("MH plans", get(summary, "mh.plans") + ", " + get(summary, "mh.failures", "0") + " failed");
  } else {
    row("tasks", std::to_string(d.tasks_assigned) + " assigned, " + std::to_string(d.tasks_reached) + " reached");
    auto kind = [&](const char* k) {
      const auto it = d.collisions_by_kind.find(k);
      return std::to_string(it == d.collisions_by_kind.end() ? 0 : it->second);
    };
    row("collisions", kind("static") + " static, " + kind("dynamic") + " dynamic, " + kind("teammate") + " teammate");
    cairo_set_source_rgb(cr, 0.5, 0.2, 0.2);
    text(cr, x, y, "(no summary.json: counts from events.log)", 11);
    y += 19;
  }
  return y;
}

/// The legend panel's symbols and robot colours from y on; returns the y below them.
double draw_legend(cairo_t* cr, const WorldData& d, double x, double y) {
  y += 14;
  cairo_set_source_rgb(cr, 0, 0, 0);
  text(cr, x, y, "Legend", 15, Align::left, true);
  y += 24;
  auto sym_row = [&](const std::string& label, auto&& draw_symbol) {
    draw_symbol(x + 14, y - 4);
    cairo_set_source_rgb(cr, 0, 0, 0);
    text(cr, x + 34, y, label, 12.5);
    y += 21;
  };
  sym_row("static obstacle (" + std::to_string(d.statics.size()) + ")", [&](double cx, double cy) {
    cairo_rectangle(cr, cx - 8, cy - 6, 16, 12);
    set(cr, kStatic, 0.85);
    cairo_fill(cr);
  });
  sym_row("dynamic obstacle at the end (" + std::to_string(d.obstacles.size()) + ")", [&](double cx, double cy) {
    cairo_rectangle(cr, cx - 7, cy - 6, 14, 12);
    set(cr, kObstacle, 0.45);
    cairo_fill_preserve(cr);
    set(cr, {0.65, 0.3, 0.0});
    cairo_set_line_width(cr, 0.8);
    cairo_stroke(cr);
  });
  sym_row("dynamic obstacle's path", [&](double cx, double cy) {
    set(cr, kObstacle, 0.5);
    cairo_set_line_width(cr, 1.5);
    cairo_move_to(cr, cx - 10, cy + 3);
    cairo_curve_to(cr, cx - 3, cy - 8, cx + 3, cy + 8, cx + 10, cy - 3);
    cairo_stroke(cr);
  });
  sym_row("robot's path, start ○, end ■ (id)", [&](double cx, double cy) {
    set(cr, robot_colour(0));
    cairo_set_line_width(cr, 1.7);
    cairo_move_to(cr, cx - 10, cy);
    cairo_line_to(cr, cx + 10, cy);
    cairo_stroke(cr);
  });
  sym_row("goal (task assigned), " + std::to_string(d.goals.size()),
          [&](double cx, double cy) { goal_marker(cr, cx, cy, robot_colour(0)); });
  auto count = [&](const char* k) {
    const auto it = d.collisions_by_kind.find(k);
    return std::to_string(it == d.collisions_by_kind.end() ? 0 : it->second);
  };
  sym_row("collision with static box, " + count("static"),
          [&](double cx, double cy) { collision_marker(cr, cx, cy, "static"); });
  sym_row("collision with dynamic obstacle, " + count("dynamic"),
          [&](double cx, double cy) { collision_marker(cr, cx, cy, "dynamic"); });
  sym_row("collision with teammate, " + count("teammate"),
          [&](double cx, double cy) { collision_marker(cr, cx, cy, "teammate"); });
  sym_row("n× next to a collision: n contact episodes there", [&](double cx, double cy) {
    set(cr, {0.55, 0.0, 0.0});
    text(cr, cx - 8, cy + 5, "3×", 12, Align::left, true);
  });
  sym_row("deadlock report (robot asks LH to re-plan), " + std::to_string(d.deadlock_reports.size()),
          [&](double cx, double cy) { deadlock_marker(cr, cx, cy); });
  y += 8;
  // Robot colours, in columns.
  const int n = static_cast<int>(d.robots.size());
  const int cols = n > 16 ? 4 : 2;
  const int shown = std::min(n, 48);
  for (int i = 0; i < shown; ++i) {
    const double cx = x + 4 + (i % cols) * (300.0 / cols), cy = y + (i / cols) * 19;
    cairo_rectangle(cr, cx, cy - 10, 12, 12);
    set(cr, robot_colour(i));
    cairo_fill(cr);
    cairo_set_source_rgb(cr, 0, 0, 0);
    text(cr, cx + 18, cy, "robot " + std::to_string(i), 12);
  }
  y += ((shown + cols - 1) / cols) * 19 + 6;
  if (shown < n) {
    text(cr, x, y, "… and " + std::to_string(n - shown) + " more", 12);
    y += 19;
  }
  return y;
}

void draw(Canvas& canvas, const Map& m, const WorldData& d, const std::map<std::string, std::string>& summary,
          double panel_x, const std::string& run_dir) {
  cairo_t* cr = canvas.cr();
  const bool top = m.view == View::top;

  draw_grid(cr, m, d);

  // Clip the world drawing to the map area.
  cairo_save(cr);
  cairo_rectangle(cr, m.ox, m.oy, m.width(), m.height());
  cairo_clip(cr);

  draw_obstacles(cr, m, d);
  draw_robots(cr, m, d);
  draw_collisions(cr, m, d);
  cairo_restore(cr);
  cairo_set_source_rgb(cr, 0.3, 0.3, 0.3);
  cairo_set_line_width(cr, 1);
  cairo_rectangle(cr, m.ox + 0.5, m.oy + 0.5, m.width(), m.height());
  cairo_stroke(cr);

  draw_scale_bar(cr, m);

  // Title.
  cairo_set_source_rgb(cr, 0, 0, 0);
  const std::string scenario = summary.count("scenario") ? get(summary, "scenario") : d.h.scenario;
  text(cr, m.ox, 26, scenario + (top ? " — top view (x–y)" : " — side view (x–z)"), 18, Align::left, true);
  text(cr, m.ox + m.width(), 26, "t = 0 … " + fmt_fixed(d.t_end_s, 1) + " s", 13, Align::right);

  // Legend panel: the run's metrics, then the symbols.
  double y = m.oy + 4;
  const double x = panel_x;
  y = draw_run_rows(cr, d, summary, scenario, x, y);
  y = draw_legend(cr, d, x, y);
  y += 6;
  cairo_set_source_rgb(cr, 0.45, 0.45, 0.45);
  std::string source = "from " + (std::filesystem::path(run_dir) / "events.log").string();
  if (summary.count("log_hash")) source += ", log hash " + get(summary, "log_hash");
  text(cr, x, std::min(y, canvas.height() - 12.0), source, 10.5);
}

}  // namespace

void render_world(const std::string& run_dir, const std::string& out, View view, Format format, int map_px) {
  const std::string log = (std::filesystem::path(run_dir) / "events.log").string();
  const auto summary = read_summary((std::filesystem::path(run_dir) / "summary.json").string());
  WorldData d;
  read_event_log(log, d);

  // The world range shown: the workspace, grown to everything drawn.
  Box b = d.h.has_workspace ? d.h.workspace : d.bounds;
  if (d.h.has_workspace && d.bounds.min.x <= d.bounds.max.x) {
    b.min = {std::min(b.min.x, d.bounds.min.x), std::min(b.min.y, d.bounds.min.y), std::min(b.min.z, d.bounds.min.z)};
    b.max = {std::max(b.max.x, d.bounds.max.x), std::max(b.max.y, d.bounds.max.y), std::max(b.max.z, d.bounds.max.z)};
  }
  if (!(b.min.x <= b.max.x)) b = {{-1, -1, 0}, {1, 1, 1}};
  const double pad = 0.02 * std::max({b.max.x - b.min.x, b.max.y - b.min.y, 1.0});
  Map m{view, b.min.x - pad, 0, b.max.x + pad, 0, 70, 46, 1};
  if (view == View::top) {
    m.v0 = b.min.y - pad;
    m.v1 = b.max.y + pad;
  } else {
    m.v0 = b.min.z - pad;
    m.v1 = b.max.z + pad;
  }
  const double max_w = std::clamp(map_px, 200, 8000), max_h = view == View::top ? max_w : max_w * 2 / 3;
  m.s = std::min(max_w / std::max(m.u1 - m.u0, 1e-3), max_h / std::max(m.v1 - m.v0, 1e-3));
  const double panel_x = m.ox + m.width() + 30;
  const double panel_w = 400;
  const int n_robot_rows = (std::min<int>(static_cast<int>(d.robots.size()), 48) + 1) / 2;
  const double legend_h = 46 + 26 + 19 * 12 + 40 + 21 * 10 + 8 + 19 * n_robot_rows + 40;
  const int width = static_cast<int>(std::ceil(panel_x + panel_w));
  const int height = static_cast<int>(std::ceil(std::max(m.oy + m.height() + 46, legend_h)));
  Canvas canvas(out, format, width, height);
  draw(canvas, m, d, summary, panel_x, run_dir);
  canvas.finish();
}

}  // namespace mrnav::render

namespace mrnav::cli {

void render_run_dir(const std::string& dir) {
  try {
    if (!std::filesystem::exists(std::filesystem::path(dir) / "events.log")) return;
    render::render_world(dir, (std::filesystem::path(dir) / "render.png").string(), render::View::top,
                         render::Format::png);
  } catch (const std::exception& e) {
    std::cerr << "mrnav: warning: no picture of the run: " << e.what() << "\n";
  }
}

}  // namespace mrnav::cli
