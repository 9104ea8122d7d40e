// The options shared by the picture commands (render, replay, plot, plot-ablation; render.hpp).
#include <filesystem>
#include <stdexcept>
#include <string>

#include "render.hpp"

namespace mrnav::cli {

namespace fs = std::filesystem;

void require_run_dir(const std::string& dir) {
  if (!fs::is_directory(dir))
    throw std::invalid_argument(dir + ": no such run directory (write one with 'mrnav run SCENARIO --out DIR')");
}

render::Format pick_format(const std::string& format, const std::string& out) {
  if (format.empty()) return render::format_of(out, render::Format::png);
  const render::Format f = render::parse_format(format);
  if (!out.empty() && render::format_of(out, f) != f)
    throw std::invalid_argument("--out " + out + " does not end in ." + format + " (--format " + format + ")");
  return f;
}

}  // namespace mrnav::cli
