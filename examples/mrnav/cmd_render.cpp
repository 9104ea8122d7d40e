// Pictures, replay and plots of a run: the sub-commands render, replay, plot and
// plot-ablation. The drawing is in render_*.cpp (cairo); the replay page in replay_template.html.
//   mrnav render RUN_DIR [--out FILE] [--view top|side] [--format png|svg] [--size PX]
//   mrnav replay RUN_DIR [--out FILE.html] [--max-samples N]
//   mrnav plot RUN_DIR [--out DIR] [--format png|svg]
//   mrnav plot-ablation ABLATION_CSV [--out FILE] [--format png|svg]
// Exit status: 0 success, 1 failure while writing, 2 bad input (missing or malformed log or CSV, an
// output path that cannot be written).
#include <filesystem>
#include <iostream>
#include <memory>
#include <stdexcept>

#include "commands.hpp"
#include "render.hpp"

namespace mrnav::cli {

namespace {

namespace fs = std::filesystem;

struct RenderArgs {
  std::string input, out, view = "top", format;  ///< input: RUN_DIR, or the CSV of plot-ablation
  std::size_t max_samples = render::ReplayOptions{}.max_samples;
  int size_px = 900;
};

void require_run_dir(const std::string& dir) {
  if (!fs::is_directory(dir))
    throw std::invalid_argument(dir + ": no such run directory (write one with 'mrnav run SCENARIO --out DIR')");
}

/// The output format: --format if given, else the extension of --out, else PNG; they must agree.
render::Format pick_format(const std::string& format, const std::string& out) {
  if (format.empty()) return render::format_of(out, render::Format::png);
  const render::Format f = render::parse_format(format);
  if (!out.empty() && render::format_of(out, f) != f)
    throw std::invalid_argument("--out " + out + " does not end in ." + format + " (--format " + format + ")");
  return f;
}

int render_command(const RenderArgs& a) {
  require_run_dir(a.input);
  const render::View view = render::parse_view(a.view);
  const render::Format format = pick_format(a.format, a.out);
  const std::string name = view == render::View::top ? "render" : "render_side";
  const std::string out =
      a.out.empty() ? render::with_extension((fs::path(a.input) / name).string(), format) : a.out;
  require_writable_file(out, "--out");
  render::render_world(a.input, out, view, format, a.size_px);
  std::cout << "wrote " << out << "\n";
  return 0;
}

int replay_command(const RenderArgs& a) {
  require_run_dir(a.input);
  const std::string out = a.out.empty() ? (fs::path(a.input) / "replay.html").string() : a.out;
  require_writable_file(out, "--out");
  render::ReplayOptions options;
  options.max_samples = a.max_samples;
  const std::size_t frames = render::write_replay(a.input, out, options);
  std::cout << "wrote " << out << " (" << frames << " frames; open it in a browser)\n";
  return 0;
}

int plot_command(const RenderArgs& a) {
  require_run_dir(a.input);
  const render::Format format = a.format.empty() ? render::Format::png : render::parse_format(a.format);
  const std::string out = a.out.empty() ? (fs::path(a.input) / "plots").string() : a.out;
  require_writable_dir(out, "--out");
  for (const std::string& p : render::plot_run(a.input, out, format)) std::cout << "wrote " << p << "\n";
  return 0;
}

int plot_ablation_command(const RenderArgs& a) {
  const render::Format format = pick_format(a.format, a.out);
  const fs::path csv(a.input);
  const std::string out =
      a.out.empty() ? render::with_extension((csv.parent_path() / csv.stem()).string(), format) : a.out;
  require_writable_file(out, "--out");
  std::cout << "wrote " << render::plot_ablation(a.input, out, format) << "\n";
  return 0;
}

}  // namespace

void add_render_commands(CLI::App& app, Commands& commands) {
  {
    auto a = std::make_shared<RenderArgs>();
    CLI::App* c = app.add_subcommand("render", "draw a run: world, obstacles, robot paths, goals, collisions, metrics "
                                               "(PNG or SVG)");
    c->add_option("run_dir", a->input, "run directory written by 'mrnav run ... --out DIR'")->required();
    c->add_option("--out", a->out, "image file (default RUN_DIR/render.png, or render_side.png for --view side)");
    c->add_option("--view", a->view, "top (x–y, default) or side (x–z)")->check(CLI::IsMember({"top", "side"}));
    c->add_option("--format", a->format, "png or svg (default: from --out's extension, else png)")
        ->check(CLI::IsMember({"png", "svg"}));
    c->add_option("--size", a->size_px, "the map's larger side in pixels (default 900)")->check(CLI::Range(200, 8000));
    commands.push_back({c, [a] { return render_command(*a); }});
  }
  {
    auto a = std::make_shared<RenderArgs>();
    CLI::App* c = app.add_subcommand("replay", "write a self-contained HTML page that plays a run in a browser: "
                                               "2-D (top, side) and orbitable 3-D views, time slider, play/pause");
    c->add_option("run_dir", a->input, "run directory written by 'mrnav run ... --out DIR'")->required();
    c->add_option("--out", a->out, "HTML file (default RUN_DIR/replay.html)");
    c->add_option("--max-samples", a->max_samples,
                  "at most about this many robot + obstacle positions (robots' with their attitude) in the page "
                  "(default 400000)")
        ->check(CLI::PositiveNumber);
    commands.push_back({c, [a] { return replay_command(*a); }});
  }
  {
    auto a = std::make_shared<RenderArgs>();
    CLI::App* c = app.add_subcommand("plot", "plot a run: speed, clearance, SH intervention and plan events over time; MH plan times");
    c->add_option("run_dir", a->input, "run directory written by 'mrnav run ... --out DIR'")->required();
    c->add_option("--out", a->out, "directory for the plots (default RUN_DIR/plots)");
    c->add_option("--format", a->format, "png (default) or svg")->check(CLI::IsMember({"png", "svg"}));
    commands.push_back({c, [a] { return plot_command(*a); }});
  }
  {
    auto a = std::make_shared<RenderArgs>();
    CLI::App* c = app.add_subcommand("plot-ablation", "bar charts of an ablation CSV: deadlock, collision and "
                                                      "completion rate, average navigation duration");
    c->add_option("csv", a->input, "CSV written by 'mrnav ablation' (one row per run)")->required();
    c->add_option("--out", a->out, "image file (default: the CSV's name with .png)");
    c->add_option("--format", a->format, "png or svg (default: from --out's extension, else png)")
        ->check(CLI::IsMember({"png", "svg"}));
    commands.push_back({c, [a] { return plot_ablation_command(*a); }});
  }
}

}  // namespace mrnav::cli
