// mrnav plot RUN_DIR [--out DIR] [--format png|svg]: plots of a run over time (render_plot.cpp).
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

struct PlotArgs {
  std::string run_dir, out, format;
};

int plot_command(const PlotArgs& a) {
  require_run_dir(a.run_dir);
  const render::Format format = a.format.empty() ? render::Format::png : render::parse_format(a.format);
  const std::string out = a.out.empty() ? (fs::path(a.run_dir) / "plots").string() : a.out;
  require_writable_dir(out, "--out");
  for (const std::string& p : render::plot_run(a.run_dir, out, format)) std::cout << "wrote " << p << "\n";
  return 0;
}

}  // namespace

Command add_plot_command(CLI::App& app) {
  auto a = std::make_shared<PlotArgs>();
  CLI::App* c = app.add_subcommand("plot", "plot a run: speed, clearance, SH intervention and plan events over time; MH plan times");
  c->add_option("run_dir", a->run_dir, "run directory written by 'mrnav run ... --out DIR'")->required();
  c->add_option("--out", a->out, "directory for the plots (default RUN_DIR/plots)");
  c->add_option("--format", a->format, "png (default) or svg")->check(CLI::IsMember({"png", "svg"}));
  return {c, [a] { return plot_command(*a); }};
}

}  // namespace mrnav::cli
