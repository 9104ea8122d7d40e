// Drawing helpers on cairo for the pictures and plots of a run: a PNG or SVG canvas,
// the robot colour palette, text, and simple labelled x–y axes and bar charts.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include <cairo.h>

namespace mrnav::render {

enum class Format { png, svg };

/// "png" / "svg" → Format; throws std::invalid_argument otherwise.
Format parse_format(const std::string& s);
/// The format of a file name by its extension; `fallback` when it has neither .png nor .svg.
Format format_of(const std::string& path, Format fallback);
/// `path` with its extension replaced by the format's (.png/.svg).
std::string with_extension(const std::string& path, Format f);

struct Rgb {
  double r, g, b;
};
/// Colour of robot i: distinct, never red (red marks collisions) nor orange (dynamic obstacles).
Rgb robot_colour(int i);
/// The same palette as "#rrggbb" (for the replay page).
std::string robot_colour_hex(int i);
inline void set(cairo_t* cr, Rgb c, double alpha = 1.0) { cairo_set_source_rgba(cr, c.r, c.g, c.b, alpha); }

/// A cairo surface that is written to a PNG or an SVG file.
class Canvas {
 public:
  Canvas(const std::string& path, Format format, int width, int height);
  ~Canvas();
  Canvas(const Canvas&) = delete;
  Canvas& operator=(const Canvas&) = delete;
  cairo_t* cr() const { return cr_; }
  int width() const { return width_; }
  int height() const { return height_; }
  /// Writes the file; throws std::runtime_error naming it on failure.
  void finish();

 private:
  std::string path_;
  Format format_;
  int width_, height_;
  cairo_surface_t* surface_ = nullptr;
  cairo_t* cr_ = nullptr;
  bool finished_ = false;
};

enum class Align { left, centre, right };
/// Draws `s` with its baseline at y (or centred vertically when `vcentre`).
void text(cairo_t* cr, double x, double y, const std::string& s, double size, Align align = Align::left,
          bool bold = false, bool vcentre = false);
double text_width(cairo_t* cr, const std::string& s, double size, bool bold = false);

/// A "nice" step (1, 2 or 5 × 10^k) for about `n` intervals over `range`.
double nice_step(double range, int n);
/// Number with a precision fitting the step: fmt(2.5, 0.5) = "2.5".
std::string fmt(double v, double step);
std::string fmt_fixed(double v, int decimals);

/// One labelled x–y plot area. Set the ranges, call frame(), then draw in data coordinates.
struct Axes {
  double x0, y0, w, h;  ///< pixel rectangle of the plot area (y0 is the top)
  double xmin = 0, xmax = 1, ymin = 0, ymax = 1;
  double px(double x) const { return x0 + (x - xmin) / (xmax - xmin) * w; }
  double py(double y) const { return y0 + h - (y - ymin) / (ymax - ymin) * h; }
  /// Pads a degenerate range and rounds the y range to nice numbers.
  void fit_y(double lo, double hi, bool from_zero);
  /// Background, grid, ticks, tick labels, axis labels and title.
  void frame(cairo_t* cr, const std::string& title, const std::string& xlabel, const std::string& ylabel) const;
  /// A polyline of (x, y) points, clipped to the plot area.
  void line(cairo_t* cr, const std::vector<std::pair<double, double>>& pts, Rgb c, double width,
            double alpha = 1.0) const;
};

/// A legend box of coloured line entries whose top-right corner is near (right, top).
void legend(cairo_t* cr, double right, double top, const std::vector<std::pair<std::string, Rgb>>& entries);

}  // namespace mrnav::render
