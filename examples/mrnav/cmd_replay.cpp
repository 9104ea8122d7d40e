// mrnav replay RUN_DIR [--out FILE.html] [--max-samples N]: a self-contained HTML page that plays a
// run in a browser (render_replay.cpp, replay_template.html).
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

struct ReplayArgs {
  std::string run_dir, out;
  std::size_t max_samples = render::ReplayOptions{}.max_samples;
};

int replay_command(const ReplayArgs& a) {
  require_run_dir(a.run_dir);
  const std::string out = a.out.empty() ? (fs::path(a.run_dir) / "replay.html").string() : a.out;
  require_writable_file(out, "--out");
  render::ReplayOptions options;
  options.max_samples = a.max_samples;
  const std::size_t frames = render::write_replay(a.run_dir, out, options);
  std::cout << "wrote " << out << " (" << frames << " frames; open it in a browser)\n";
  return 0;
}

}  // namespace

Command add_replay_command(CLI::App& app) {
  auto a = std::make_shared<ReplayArgs>();
  CLI::App* c = app.add_subcommand("replay", "write a self-contained HTML page that plays a run in a browser: "
                                             "2-D (top, side) and orbitable 3-D views, time slider, play/pause");
  c->add_option("run_dir", a->run_dir, "run directory written by 'mrnav run ... --out DIR'")->required();
  c->add_option("--out", a->out, "HTML file (default RUN_DIR/replay.html)");
  c->add_option("--max-samples", a->max_samples,
                "at most about this many robot + obstacle positions (robots' with their attitude) in the page "
                "(default 400000)")
      ->check(CLI::PositiveNumber);
  return {c, [a] { return replay_command(*a); }};
}

}  // namespace mrnav::cli
