// mrnav export-map SCENARIO --out FILE.bt [--seed N] [--resolution R]: the scenario's static world
// (generated or given) as an OctoMap file that OctoMap's own tools and `world.kind: octomap` read.
// Dynamic obstacles are not part of it (they move). Exit status: 0 written, 1 the file could not be
// written, 2 bad input (scenario, options, output path).
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <string>

#include "commands.hpp"
#include "mrnav/core/error.hpp"
#include "mrnav/core/fields.hpp"
#include "mrnav/core/rng.hpp"
#include "mrnav/sim/config.hpp"
#include "mrnav/sim/scenario.hpp"
#include "mrnav/sim/scenario_check.hpp"
#include "mrnav/sim/world_files.hpp"
#include "output_files.hpp"

namespace mrnav::cli {

namespace {

struct ExportArgs {
  std::string scenario, out;
  std::optional<std::uint64_t> seed;
  std::optional<double> resolution_m;
};

/// The world `mrnav run` would make from the file (same seed streams), errors located in it.
sim::World load_world(const ExportArgs& a, sim::ScenarioParams& sc) {
  const YAML::Node doc = sim::parse_yaml_file(a.scenario);
  sim::load_yaml(doc, sc, a.scenario);
  sim::resolve_world_files(sc.world, a.scenario);
  if (a.seed) sc.seed = *a.seed;
  try {
    return sim::generate_world(sc.world, Rng(sc.seed).stream("world"));
  } catch (const ConfigError& e) {
    const std::string key = e.key().empty() ? "world" : fields::join_key("world", e.key());
    throw sim::locate_error(ConfigError(e.message(), e.file(), e.line(), e.column(), key), a.scenario, doc);
  }
}

int export_map_command(const ExportArgs& a) {
  require_writable_file(a.out, "--out");
  sim::ScenarioParams sc;
  const sim::World world = load_world(a, sc);
  const double grid = world.static_resolution_m > 0.0 ? world.static_resolution_m : sim::kDefaultMapResolution_m;
  const double res = a.resolution_m.value_or(grid);
  sim::write_octomap(world.static_boxes, res, a.out);
  std::cout << "wrote " << a.out << ": " << world.static_boxes.size() << " static boxes of the " << to_string(world.kind)
            << " world (seed " << sc.seed << ") at resolution " << fields::format_number(res) << " m\n";
  if (world.static_resolution_m > 0.0 && res != world.static_resolution_m)
    std::cout << "note: the world's boxes lie on a " << fields::format_number(world.static_resolution_m)
              << " m grid; at " << fields::format_number(res)
              << " m each box was grown outwards to whole voxels, so the map is larger than the world\n";
  return kExitOk;
}

}  // namespace

Command add_export_map_command(CLI::App& app) {
  auto a = std::make_shared<ExportArgs>();
  CLI::App* c = app.add_subcommand(
      "export-map",
      "write a scenario's static world (forest, maze, boxes, octomap) as an OctoMap file (.bt binary or .ot full) "
      "that OctoMap's tools and 'world.kind: octomap' read; dynamic obstacles are not included");
  c->add_option("scenario", a->scenario, "scenario file (YAML)")->required();
  c->add_option("--out", a->out, "OctoMap file to write, ending in .bt or .ot")->required();
  c->add_option("--seed", a->seed, "seed of the world generator (overrides the scenario's)");
  c->add_option("--resolution", a->resolution_m,
                "voxel edge [m] (default: the world's static_resolution_m, 0.2 m if that is 0); a box not on this "
                "grid is grown outwards to it")
      ->check(CLI::Range(1e-3, 100.0));
  return {c, [a] { return export_map_command(*a); }};
}

}  // namespace mrnav::cli
