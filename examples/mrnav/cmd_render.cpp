// mrnav render RUN_DIR [--out FILE] [--view top|side] [--format png|svg] [--size PX]: a picture of
// a run (world, obstacles, robot paths, goals, collisions, metrics); the drawing is in render_world.cpp.
// Exit status: 0 success, 1 failure while writing, 2 bad input (a missing or malformed log or CSV, an
// output path that cannot be written).
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>

#include "commands.hpp"
#include "output_files.hpp"
#include "render.hpp"

namespace mrnav::cli {

namespace {

namespace fs = std::filesystem;

struct RenderArgs {
  std::string run_dir, out, view = "top", format;
  int size_px = 900;
};

int render_command(const RenderArgs& a) {
  require_run_dir(a.run_dir);
  const render::View view = render::parse_view(a.view);
  const render::Format format = pick_format(a.format, a.out);
  const std::string name = view == render::View::top ? "render" : "render_side";
  const std::string out =
      a.out.empty() ? render::with_extension((fs::path(a.run_dir) / name).string(), format) : a.out;
  require_writable_file(out, "--out");
  render::render_world(a.run_dir, out, view, format, a.size_px);
  std::cout << "wrote " << out << "\n";
  return 0;
}

}  // namespace

Command add_render_command(CLI::App& app) {
  auto a = std::make_shared<RenderArgs>();
  CLI::App* c = app.add_subcommand("render", "draw a run: world, obstacles, robot paths, goals, collisions, metrics "
                                             "(PNG or SVG)");
  c->add_option("run_dir", a->run_dir, "run directory written by 'mrnav run ... --out DIR'")->required();
  c->add_option("--out", a->out, "image file (default RUN_DIR/render.png, or render_side.png for --view side)");
  c->add_option("--view", a->view, "top (x–y, default) or side (x–z)")->check(CLI::IsMember({"top", "side"}));
  c->add_option("--format", a->format, "png or svg (default: from --out's extension, else png)")
      ->check(CLI::IsMember({"png", "svg"}));
  c->add_option("--size", a->size_px, "the map's larger side in pixels (default 900)")->check(CLI::Range(200, 8000));
  return {c, [a] { return render_command(*a); }};
}

}  // namespace mrnav::cli
