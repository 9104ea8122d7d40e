// Pictures, replay and plots of a run directory written by `mrnav run ... --out DIR`:
//   render_world   top (x–y) or side (x–z) picture of the world, paths, goals, collisions, metrics
//   write_replay   a self-contained HTML page that plays the run in a browser
//   plot_run       speed, clearance, SH intervention and plan events over time; MH plan times
//   plot_ablation  the ablation CSV's four metrics per module combination as bar charts
// All read RUN_DIR/events.log as a stream (memory does not grow with the log) and summary.json.
#pragma once

#include <string>
#include <vector>

#include "render_canvas.hpp"

namespace mrnav::render {

enum class View { top, side };
/// "top" / "side" → View; throws std::invalid_argument otherwise.
View parse_view(const std::string& s);

/// Draws the run in `run_dir` into `out` (PNG or SVG). Throws std::invalid_argument for a missing or
/// malformed events.log (message names the file and line). `map_px`: the map's larger side [pixels].
void render_world(const std::string& run_dir, const std::string& out, View view, Format format, int map_px = 900);

struct ReplayOptions {
  std::size_t max_samples = 400000;  ///< about this many robot + obstacle positions at most in the page
};
/// Writes the replay page of the run to `out`; returns the number of frames in it.
std::size_t write_replay(const std::string& run_dir, const std::string& out, const ReplayOptions& options = {});

/// Writes speed, clearance, sh_intervention, plan_events and mh_plan_time plots (PNG or SVG) into
/// `out_dir`; returns the paths written. mh_plan_time reads summary.json (plan times are wall-clock
/// figures, kept out of the hashed log) and scenario.yaml (the re-planning period) when present.
std::vector<std::string> plot_run(const std::string& run_dir, const std::string& out_dir, Format format);

/// Bar charts of an ablation CSV (columns read by header name) into `out`; returns the path written.
std::string plot_ablation(const std::string& csv, const std::string& out, Format format);

}  // namespace mrnav::render

namespace mrnav::cli {

/// The picture `mrnav run ... --out DIR` writes: DIR/render.png (top view) from DIR/events.log and
/// DIR/summary.json. Does nothing when DIR has no events.log (a run with --no-log). Never throws: a
/// failure is reported on stderr as a warning, since the run itself succeeded.
void render_run_dir(const std::string& dir);

/// Throws std::invalid_argument (bad input) unless `dir` is a directory, naming how to write one
/// (render_options.cpp, shared by the render, replay and plot commands).
void require_run_dir(const std::string& dir);
/// The output format of a picture: `format` (--format) if given, else the extension of `out`
/// (--out), else PNG. @throws std::invalid_argument when they disagree.
render::Format pick_format(const std::string& format, const std::string& out);

}  // namespace mrnav::cli
