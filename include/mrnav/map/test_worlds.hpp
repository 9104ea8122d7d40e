// Minimal seeded static worlds for LH tests and benchmarks (DESIGN §5 scenario table): a maze
// (walls on a grid with door gaps and U-shaped dead ends) and a forest of square pillars. The
// simulator's scenario generators (sim/) are the real ones; these only need to be typical.
#pragma once

#include <algorithm>
#include <cmath>
#include <vector>

#include "mrnav/core/rng.hpp"
#include "mrnav/map/static_map.hpp"

namespace mrnav::map {

struct MazeWorldParams {
  double half_width_m = 15.0;    ///< footprint [-w, w]^2 [m]
  double height_m = 6.0;         ///< walls from z = 0 to this [m]
  int rooms = 6;                 ///< rooms per side (a perfect maze on rooms × rooms)
  double wall_thickness_m = 0.3; ///< [m]
  double gap_m = 1.6;            ///< door width between connected rooms [m]
  double extra_door_fraction = 0.15;  ///< share of the remaining walls that get a door too (loops)
  int u_traps = 6;               ///< U-shaped dead ends placed in random rooms
  double u_size_m = 1.5;         ///< U width and depth [m]
};

/// Maze walls: a randomised depth-first spanning tree of the rooms decides which walls get doors.
inline std::vector<Box3> make_maze_world(Rng& rng, const MazeWorldParams& p = {}) {
  using V = Eigen::Vector3d;
  const int n = p.rooms;
  const double cell = 2.0 * p.half_width_m / n;
  const double t = p.wall_thickness_m, h = p.height_m, w0 = -p.half_width_m;
  // Walls between room (i, j) and (i + 1, j): vertical[i][j]; between (i, j) and (i, j + 1): horizontal.
  std::vector<char> door_v(static_cast<std::size_t>((n - 1) * n), 0), door_h(static_cast<std::size_t>(n * (n - 1)), 0);
  std::vector<char> seen(static_cast<std::size_t>(n * n), 0);
  std::vector<int> stack{0};
  seen[0] = 1;
  while (!stack.empty()) {
    const int c = stack.back();
    const int ci = c % n, cj = c / n;
    int options[4], k = 0;
    if (ci > 0 && !seen[static_cast<std::size_t>(c - 1)]) options[k++] = 0;
    if (ci + 1 < n && !seen[static_cast<std::size_t>(c + 1)]) options[k++] = 1;
    if (cj > 0 && !seen[static_cast<std::size_t>(c - n)]) options[k++] = 2;
    if (cj + 1 < n && !seen[static_cast<std::size_t>(c + n)]) options[k++] = 3;
    if (k == 0) {
      stack.pop_back();
      continue;
    }
    const int o = options[rng.uniform_int(0, k - 1)];
    int next = c;
    if (o == 0) { door_v[static_cast<std::size_t>(cj * (n - 1) + ci - 1)] = 1; next = c - 1; }
    if (o == 1) { door_v[static_cast<std::size_t>(cj * (n - 1) + ci)] = 1; next = c + 1; }
    if (o == 2) { door_h[static_cast<std::size_t>((cj - 1) * n + ci)] = 1; next = c - n; }
    if (o == 3) { door_h[static_cast<std::size_t>(cj * n + ci)] = 1; next = c + n; }
    seen[static_cast<std::size_t>(next)] = 1;
    stack.push_back(next);
  }
  for (auto& d : door_v) if (!d && rng.bernoulli(p.extra_door_fraction)) d = 1;
  for (auto& d : door_h) if (!d && rng.bernoulli(p.extra_door_fraction)) d = 1;

  std::vector<Box3> boxes;
  // A wall along axis `along` (0: x, 1: y) at the other coordinate `at`, from a to b, maybe with a door.
  auto wall = [&](int along, double at, double a, double b, bool door) {
    auto add = [&](double s0, double s1) {
      if (s1 - s0 <= 1e-9) return;
      V lo, hi;
      lo[along] = s0; hi[along] = s1;
      lo[1 - along] = at - t / 2; hi[1 - along] = at + t / 2;
      lo.z() = 0.0; hi.z() = h;
      boxes.emplace_back(lo, hi);
    };
    a -= t / 2;
    b += t / 2;
    if (!door) return add(a, b);
    const double g0 = rng.uniform(a + t + 0.3, b - t - 0.3 - p.gap_m);
    add(a, g0);
    add(g0 + p.gap_m, b);
  };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i + 1 < n; ++i)
      wall(1, w0 + (i + 1) * cell, w0 + j * cell, w0 + (j + 1) * cell, door_v[static_cast<std::size_t>(j * (n - 1) + i)]);
  for (int j = 0; j + 1 < n; ++j)
    for (int i = 0; i < n; ++i)
      wall(0, w0 + (j + 1) * cell, w0 + i * cell, w0 + (i + 1) * cell, door_h[static_cast<std::size_t>(j * n + i)]);
  // U-traps: three walls around a square, open on a random side, centred in a random room.
  for (int k = 0; k < p.u_traps; ++k) {
    const int i = static_cast<int>(rng.uniform_int(0, n - 1)), j = static_cast<int>(rng.uniform_int(0, n - 1));
    const double cx = w0 + (i + 0.5) * cell, cy = w0 + (j + 0.5) * cell, s = p.u_size_m / 2;
    const int open = static_cast<int>(rng.uniform_int(0, 3));
    if (open != 0) wall(1, cx - s, cy - s, cy + s, false);
    if (open != 1) wall(1, cx + s, cy - s, cy + s, false);
    if (open != 2) wall(0, cy - s, cx - s, cx + s, false);
    if (open != 3) wall(0, cy + s, cx - s, cx + s, false);
  }
  return boxes;
}

struct ForestWorldParams {
  double half_width_m = 15.0;  ///< footprint [-w, w]^2 [m]
  double height_m = 6.0;       ///< pillars from z = 0 to this [m]
  int pillars = 70;
  double min_side_m = 0.6, max_side_m = 1.0;  ///< square pillar side [m]
  double min_gap_m = 1.5;      ///< least distance between pillar centres beyond their half sides [m]
};

/// Square full-height pillars at random, spaced positions.
inline std::vector<Box3> make_forest_world(Rng& rng, const ForestWorldParams& p = {}) {
  std::vector<Box3> boxes;
  std::vector<Eigen::Vector3d> centres;
  for (int attempt = 0; attempt < 100 * p.pillars && static_cast<int>(boxes.size()) < p.pillars; ++attempt) {
    const double side = rng.uniform(p.min_side_m, p.max_side_m);
    const Eigen::Vector3d c(rng.uniform(-p.half_width_m + side, p.half_width_m - side),
                            rng.uniform(-p.half_width_m + side, p.half_width_m - side), p.height_m / 2);
    bool ok = true;
    for (std::size_t i = 0; i < centres.size() && ok; ++i)
      ok = (centres[i] - c).head<2>().norm() >= p.min_gap_m + p.max_side_m;
    if (!ok) continue;
    centres.push_back(c);
    boxes.push_back(Box3::from_center_size(c, Eigen::Vector3d(side, side, p.height_m)));
  }
  return boxes;
}

}  // namespace mrnav::map
