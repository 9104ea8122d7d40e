// Scenario variants for stress testing (see variants.hpp).
#include "mrnav/sim/variants.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "mrnav/core/rng.hpp"

namespace mrnav::sim {

namespace {

const char* const kVehicles[] = {"hummingbird", "firefly", "crazyflie2"};

/// The most pillars the forest generator places reliably in `world`.
int pillar_capacity(const WorldParams& w) {
  const double span_x = w.workspace_max.x() - w.workspace_min.x() - 2.0 * w.forest.border_margin_m;
  const double span_y = w.workspace_max.y() - w.workspace_min.y() - 2.0 * w.forest.border_margin_m;
  const double cell = w.forest.max_width_m + w.forest.min_gap_m;
  return static_cast<int>(0.4 * std::max(0.0, span_x) * std::max(0.0, span_y) / (cell * cell));
}

void draw_world(Rng& rng, const VariantRanges& r, WorldParams& w) {
  const double half = 0.5 * rng.uniform(r.min_width_m, r.max_width_m);
  w.workspace_min = Eigen::Vector3d(-half, -half, 0.0);
  w.workspace_max = Eigen::Vector3d(half, half, 6.0);
  if (rng.bernoulli(r.maze_share)) {
    w.kind = WorldKind::Maze;
    w.maze.cell_size_m = rng.uniform(r.min_cell_m, r.max_cell_m);
    w.maze.door_width_m = rng.uniform(r.min_door_m, r.max_door_m);
  } else {
    w.kind = WorldKind::Forest;
    const int drawn = static_cast<int>(rng.uniform_int(r.min_pillars, r.max_pillars));
    w.forest.num_pillars = std::min(drawn, pillar_capacity(w));
  }
  DynamicObstacleParams& d = w.dynamic;
  d.count = static_cast<int>(rng.uniform_int(r.min_obstacles, r.max_obstacles));
  const double a = rng.uniform(r.min_obstacle_speed_mps, r.max_obstacle_speed_mps);
  const double b = rng.uniform(r.min_obstacle_speed_mps, r.max_obstacle_speed_mps);
  d.min_speed_mps = std::min(a, b);
  d.max_speed_mps = std::max(a, b);
  const RotationDirection directions[] = {RotationDirection::CounterClockwise, RotationDirection::Clockwise,
                                          RotationDirection::Random};
  d.direction = directions[rng.uniform_int(0, 2)];
  d.aspect_jitter = rng.uniform(0.0, r.max_aspect_jitter);
}

}  // namespace

ScenarioParams draw_variant(std::uint64_t batch_seed, int index, double duration_s, const VariantRanges& r) {
  Rng rng = Rng(batch_seed).stream("variant", static_cast<std::uint64_t>(index));
  ScenarioParams sc;
  sc.name = "stress_" + std::to_string(index);
  sc.seed = rng.next_u64() >> 16;  // a seed that YAML writes and reads back exactly
  sc.duration_s = duration_s;
  sc.modules = "lh,mh,sh";
  draw_world(rng, r, sc.world);
  sc.robots = static_cast<int>(rng.uniform_int(r.min_robots, r.max_robots));
  sc.vehicle = kVehicles[rng.uniform_int(0, 2)];
  sc.sensing.position_noise_std_m = rng.uniform(0.0, r.max_position_noise_m);
  sc.sensing.velocity_noise_std_mps = rng.uniform(0.0, r.max_velocity_noise_mps);
  sc.channel.drop_probability = rng.uniform(0.0, r.max_drop_probability);
  sc.channel.delay_distribution = DelayDistribution::Uniform;
  sc.channel.delay_min_s = 0.0;
  sc.channel.delay_max_s = rng.uniform(0.0, r.max_delay_s);
  return sc;
}

std::string describe_variant(const ScenarioParams& sc) {
  const WorldParams& w = sc.world;
  char world[160];
  const double width = w.workspace_max.x() - w.workspace_min.x();
  if (w.kind == WorldKind::Maze)
    std::snprintf(world, sizeof world, "maze %.0f m, cells %.1f m, doors %.1f m", width, w.maze.cell_size_m,
                  w.maze.door_width_m);
  else
    std::snprintf(world, sizeof world, "forest %.0f m, %d pillars", width, w.forest.num_pillars);
  char buf[512];
  std::snprintf(buf, sizeof buf, "%s; %d obstacles %.2f-%.2f m/s %s, jitter %.2f; %d %s; noise %.0f cm, %.0f cm/s; "
                "drops %.0f %%, delays <= %.2f s",
                world, w.dynamic.count, w.dynamic.min_speed_mps, w.dynamic.max_speed_mps,
                to_string(w.dynamic.direction), w.dynamic.aspect_jitter, sc.robots, sc.vehicle.c_str(),
                100.0 * sc.sensing.position_noise_std_m, 100.0 * sc.sensing.velocity_noise_std_mps,
                100.0 * sc.channel.drop_probability, sc.channel.delay_max_s);
  return buf;
}

}  // namespace mrnav::sim
