// Scenario variants for stress testing (`mrnav stress`, docs/stress.md): worlds, teams, vehicles,
// sensing and channels drawn from documented ranges, every robot parameter at its default (one
// configuration for every world). Draw k of batch seed S is the same on every machine and build.
#pragma once

#include <cstdint>
#include <string>

#include "mrnav/sim/scenario.hpp"

namespace mrnav::sim {

/// The ranges variants are drawn from (each uniform unless said otherwise).
struct VariantRanges {
  double min_width_m = 20, max_width_m = 50;          ///< square workspace edge [m]; height 6 m
  double maze_share = 0.5;                            ///< probability of a maze (else a forest)
  int min_pillars = 30, max_pillars = 120;            ///< forest pillars (capped by what fits, see below)
  double min_cell_m = 4, max_cell_m = 6;              ///< maze cell edge [m]
  double min_door_m = 1.6, max_door_m = 2.5;          ///< maze door width [m]
  int min_obstacles = 0, max_obstacles = 600;         ///< moving obstacles
  double min_obstacle_speed_mps = 0.1, max_obstacle_speed_mps = 0.6;  ///< speed range bounds [m/s]
  double max_aspect_jitter = 0.4;                     ///< obstacle aspect jitter in [0, this]
  int min_robots = 4, max_robots = 16;
  double max_position_noise_m = 0.05, max_velocity_noise_mps = 0.1;  ///< sensing noise std [m, m/s]
  double max_drop_probability = 0.5;                  ///< message drops
  double max_delay_s = 1.0;                           ///< delays uniform in [0, d], d in [0, this] [s]
};

/// Draw `index` of the batch with seed `batch_seed`: a complete scenario named "stress_<index>"
/// (full stack, `duration_s` long) whose world can be generated. Forest pillar counts are capped
/// at what the forest generator can place in the drawn workspace (0.4 of a dense packing of the
/// largest pillars at the minimum gap), so that no draw is refused.
ScenarioParams draw_variant(std::uint64_t batch_seed, int index, double duration_s = 300.0,
                            const VariantRanges& ranges = {});

/// One line describing a variant ("maze 34 m, cells 5.1 m, doors 2.2 m; 412 obstacles 0.21-0.48 m/s
/// ccw; 9 firefly; noise 3 cm, 7 cm/s; drops 31 %, delays <= 0.62 s").
std::string describe_variant(const ScenarioParams& sc);

}  // namespace mrnav::sim
