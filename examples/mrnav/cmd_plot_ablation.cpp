// mrnav plot-ablation ABLATION_CSV [--out FILE] [--format png|svg]: bar charts of an ablation CSV
// (render_plot.cpp).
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

struct PlotAblationArgs {
  std::string csv, out, format;
};

int plot_ablation_command(const PlotAblationArgs& a) {
  const render::Format format = pick_format(a.format, a.out);
  const fs::path csv(a.csv);
  const std::string out =
      a.out.empty() ? render::with_extension((csv.parent_path() / csv.stem()).string(), format) : a.out;
  require_writable_file(out, "--out");
  std::cout << "wrote " << render::plot_ablation(a.csv, out, format) << "\n";
  return 0;
}

}  // namespace

Command add_plot_ablation_command(CLI::App& app) {
  auto a = std::make_shared<PlotAblationArgs>();
  CLI::App* c = app.add_subcommand("plot-ablation", "bar charts of an ablation CSV: deadlock, collision and "
                                                    "completion rate, average navigation duration");
  c->add_option("csv", a->csv, "CSV written by 'mrnav ablation' (one row per run)")->required();
  c->add_option("--out", a->out, "image file (default: the CSV's name with .png)");
  c->add_option("--format", a->format, "png or svg (default: from --out's extension, else png)")
      ->check(CLI::IsMember({"png", "svg"}));
  return {c, [a] { return plot_ablation_command(*a); }};
}

}  // namespace mrnav::cli
