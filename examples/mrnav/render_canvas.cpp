// Cairo canvas, palette, text and axes for the pictures and plots (see render_canvas.hpp).
#include "render_canvas.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include <cairo-svg.h>
#include <fontconfig/fontconfig.h>

#include "render_png.hpp"

namespace mrnav::render {

Format parse_format(const std::string& s) {
  if (s == "png") return Format::png;
  if (s == "svg") return Format::svg;
  throw std::invalid_argument("--format: expected png or svg, got '" + s + "'");
}

namespace {
bool ends_with(const std::string& s, const std::string& suffix) {
  if (s.size() < suffix.size()) return false;
  for (std::size_t i = 0; i < suffix.size(); ++i)
    if (std::tolower(static_cast<unsigned char>(s[s.size() - suffix.size() + i])) != suffix[i]) return false;
  return true;
}
}  // namespace

Format format_of(const std::string& path, Format fallback) {
  if (ends_with(path, ".png")) return Format::png;
  if (ends_with(path, ".svg")) return Format::svg;
  return fallback;
}

std::string with_extension(const std::string& path, Format f) {
  std::string base = path;
  if (ends_with(base, ".png") || ends_with(base, ".svg")) base.resize(base.size() - 4);
  return base + (f == Format::png ? ".png" : ".svg");
}

Rgb robot_colour(int i) {
  // Tableau-like, without red and orange; further robots get golden-angle hues away from red/orange.
  static const Rgb base[] = {{0.122, 0.467, 0.706}, {0.173, 0.627, 0.173}, {0.580, 0.404, 0.741},
                             {0.549, 0.337, 0.294}, {0.890, 0.467, 0.761}, {0.090, 0.745, 0.812},
                             {0.737, 0.741, 0.133}, {0.200, 0.200, 0.500}, {0.000, 0.500, 0.450},
                             {0.400, 0.400, 0.400}};
  constexpr int n = static_cast<int>(sizeof base / sizeof base[0]);
  if (i >= 0 && i < n) return base[i];
  double h = std::fmod(60.0 + 137.508 * i, 360.0);  // avoid hues 330..45 (red, orange)
  if (h < 60.0 || h > 320.0) h = 60.0 + std::fmod(h, 260.0);
  const double s = 0.65, v = 0.75 - 0.15 * ((i / 7) % 2);
  const double c = v * s, x = c * (1 - std::fabs(std::fmod(h / 60.0, 2) - 1)), m = v - c;
  double r = 0, g = 0, b = 0;
  if (h < 120) { r = x; g = c; }
  else if (h < 180) { g = c; b = x; }
  else if (h < 240) { g = x; b = c; }
  else if (h < 300) { r = x; b = c; }
  else { r = c; b = x; }
  return {r + m, g + m, b + m};
}

std::string robot_colour_hex(int i) {
  const Rgb c = robot_colour(i);
  char buf[8];
  auto q = [](double v) { return static_cast<int>(std::lround(std::clamp(v, 0.0, 1.0) * 255)); };
  std::snprintf(buf, sizeof buf, "#%02x%02x%02x", q(c.r), q(c.g), q(c.b));
  return buf;
}

namespace {
int live_canvases = 0;  // Canvas objects alive (they are made one at a time, on one thread)
}  // namespace

Canvas::Canvas(const std::string& path, Format format, int width, int height)
    : path_(path), format_(format), width_(width), height_(height) {
  if (format == Format::png) {
    surface_ = cairo_image_surface_create(CAIRO_FORMAT_RGB24, width, height);
  } else {
    surface_ = cairo_svg_surface_create(path.c_str(), width, height);
  }
  if (cairo_surface_status(surface_) != CAIRO_STATUS_SUCCESS) {
    const std::string why = cairo_status_to_string(cairo_surface_status(surface_));
    cairo_surface_destroy(surface_);
    throw std::runtime_error("cannot create " + path + ": " + why);
  }
  ++live_canvases;
  cr_ = cairo_create(surface_);
  cairo_set_source_rgb(cr_, 1, 1, 1);
  cairo_paint(cr_);
  cairo_set_line_join(cr_, CAIRO_LINE_JOIN_ROUND);
  cairo_set_line_cap(cr_, CAIRO_LINE_CAP_ROUND);
}

Canvas::~Canvas() {
  if (cr_) cairo_destroy(cr_);
  if (surface_) cairo_surface_destroy(surface_);
  // With no cairo object left, free cairo's font caches (and the fontconfig patterns they hold),
  // so that LeakSanitizer stays quiet and a long-lived caller does not keep them.
  if (--live_canvases == 0) {
    cairo_debug_reset_static_data();
    FcFini();
  }
}

void Canvas::finish() {
  if (finished_) return;
  finished_ = true;
  cairo_surface_flush(surface_);
  if (format_ == Format::png) {
    write_png_palette(surface_, path_);
  } else {
    cairo_destroy(cr_);
    cr_ = nullptr;
    cairo_surface_finish(surface_);
    const cairo_status_t st = cairo_surface_status(surface_);
    if (st != CAIRO_STATUS_SUCCESS)
      throw std::runtime_error("cannot write " + path_ + ": " + cairo_status_to_string(st));
  }
}

void text(cairo_t* cr, double x, double y, const std::string& s, double size, Align align, bool bold, bool vcentre) {
  cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL,
                         bold ? CAIRO_FONT_WEIGHT_BOLD : CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, size);
  cairo_text_extents_t e;
  cairo_text_extents(cr, s.c_str(), &e);
  double dx = 0;
  if (align == Align::centre) dx = -e.x_advance / 2;
  if (align == Align::right) dx = -e.x_advance;
  const double dy = vcentre ? -(e.y_bearing + e.height / 2) : 0;
  cairo_move_to(cr, x + dx, y + dy);
  cairo_show_text(cr, s.c_str());
  cairo_new_path(cr);
}

double text_width(cairo_t* cr, const std::string& s, double size, bool bold) {
  cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL,
                         bold ? CAIRO_FONT_WEIGHT_BOLD : CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, size);
  cairo_text_extents_t e;
  cairo_text_extents(cr, s.c_str(), &e);
  return e.x_advance;
}

double nice_step(double range, int n) {
  if (!(range > 0) || !std::isfinite(range)) return 1;
  const double raw = range / std::max(1, n);
  const double p = std::pow(10.0, std::floor(std::log10(raw)));
  const double f = raw / p;
  return (f < 1.5 ? 1 : f < 3.5 ? 2 : f < 7.5 ? 5 : 10) * p;
}

std::string fmt(double v, double step) {
  int decimals = 0;
  if (step > 0 && step < 1) decimals = std::min(6, static_cast<int>(std::ceil(-std::log10(step) - 1e-9)));
  if (std::fabs(v) < step * 1e-6) v = 0;
  return fmt_fixed(v, decimals);
}

std::string fmt_fixed(double v, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

void Axes::fit_y(double lo, double hi, bool from_zero) {
  if (!std::isfinite(lo) || !std::isfinite(hi)) lo = 0, hi = 1;
  if (from_zero) lo = std::min(0.0, lo);
  if (hi - lo < 1e-9) hi = lo + (std::fabs(lo) > 0 ? std::fabs(lo) * 0.1 : 1.0);
  const double step = nice_step(hi - lo, 5);
  ymin = std::floor(lo / step) * step;
  ymax = std::ceil(hi / step) * step;
  if (ymax - ymin < 1e-12) ymax = ymin + step;
}

void Axes::frame(cairo_t* cr, const std::string& title, const std::string& xlabel, const std::string& ylabel) const {
  cairo_save(cr);
  cairo_set_source_rgb(cr, 0.97, 0.97, 0.97);
  cairo_rectangle(cr, x0, y0, w, h);
  cairo_fill(cr);
  cairo_set_line_width(cr, 1);
  const double xs = nice_step(xmax - xmin, 8), ys = nice_step(ymax - ymin, 5);
  for (double x = std::ceil(xmin / xs) * xs; x <= xmax + xs * 1e-9; x += xs) {
    cairo_set_source_rgb(cr, 0.86, 0.86, 0.86);
    cairo_move_to(cr, std::round(px(x)) + 0.5, y0);
    cairo_line_to(cr, std::round(px(x)) + 0.5, y0 + h);
    cairo_stroke(cr);
    cairo_set_source_rgb(cr, 0.2, 0.2, 0.2);
    text(cr, px(x), y0 + h + 16, fmt(x, xs), 12, Align::centre);
  }
  for (double y = std::ceil(ymin / ys) * ys; y <= ymax + ys * 1e-9; y += ys) {
    cairo_set_source_rgb(cr, 0.86, 0.86, 0.86);
    cairo_move_to(cr, x0, std::round(py(y)) + 0.5);
    cairo_line_to(cr, x0 + w, std::round(py(y)) + 0.5);
    cairo_stroke(cr);
    cairo_set_source_rgb(cr, 0.2, 0.2, 0.2);
    text(cr, x0 - 6, py(y), fmt(y, ys), 12, Align::right, false, true);
  }
  cairo_set_source_rgb(cr, 0.3, 0.3, 0.3);
  cairo_rectangle(cr, x0 + 0.5, y0 + 0.5, w, h);
  cairo_stroke(cr);
  cairo_set_source_rgb(cr, 0, 0, 0);
  text(cr, x0 + w / 2, y0 - 10, title, 15, Align::centre, true);
  text(cr, x0 + w / 2, y0 + h + 36, xlabel, 13, Align::centre);
  cairo_save(cr);
  cairo_translate(cr, x0 - 52, y0 + h / 2);
  cairo_rotate(cr, -M_PI / 2);
  text(cr, 0, 0, ylabel, 13, Align::centre);
  cairo_restore(cr);
  cairo_restore(cr);
}

void Axes::line(cairo_t* cr, const std::vector<std::pair<double, double>>& pts, Rgb c, double width,
                double alpha) const {
  if (pts.empty()) return;
  cairo_save(cr);
  cairo_rectangle(cr, x0, y0, w, h);
  cairo_clip(cr);
  set(cr, c, alpha);
  cairo_set_line_width(cr, width);
  bool pen = false;
  for (const auto& [x, y] : pts) {
    if (!std::isfinite(y)) {
      pen = false;
      continue;
    }
    if (pen) {
      cairo_line_to(cr, px(x), py(y));
    } else {
      cairo_move_to(cr, px(x), py(y));
      pen = true;
    }
  }
  cairo_stroke(cr);
  cairo_restore(cr);
}

void legend(cairo_t* cr, double right, double top, const std::vector<std::pair<std::string, Rgb>>& entries) {
  if (entries.empty()) return;
  double wmax = 0;
  for (const auto& e : entries) wmax = std::max(wmax, text_width(cr, e.first, 12));
  const double row = 17, w = wmax + 38, h = row * static_cast<double>(entries.size()) + 8;
  const double x = right - w - 6, y = top + 6;
  cairo_save(cr);
  cairo_set_source_rgba(cr, 1, 1, 1, 0.85);
  cairo_rectangle(cr, x, y, w, h);
  cairo_fill_preserve(cr);
  cairo_set_source_rgb(cr, 0.6, 0.6, 0.6);
  cairo_set_line_width(cr, 1);
  cairo_stroke(cr);
  for (std::size_t i = 0; i < entries.size(); ++i) {
    const double cy = y + 4 + row * (static_cast<double>(i) + 0.5);
    set(cr, entries[i].second);
    cairo_set_line_width(cr, 3);
    cairo_move_to(cr, x + 8, cy);
    cairo_line_to(cr, x + 26, cy);
    cairo_stroke(cr);
    cairo_set_source_rgb(cr, 0, 0, 0);
    text(cr, x + 32, cy, entries[i].first, 12, Align::left, false, true);
  }
  cairo_restore(cr);
}

}  // namespace mrnav::render
