// Tests of the world generators (mrnav/sim/world.hpp): determinism, bounds, forest spacing, maze
// connectivity and U-traps (flood fill and a greedy reactive planner on a grid), dynamic obstacle
// shapes and motion, start/goal sampling, the kinematic obstacle set.
#include <gtest/gtest.h>

#include <cmath>
#include <deque>

#include "mrnav/core/error.hpp"
#include "mrnav/sim/config.hpp"
#include "mrnav/sim/world.hpp"

namespace mrnav::sim {
namespace {

using V3 = Eigen::Vector3d;

WorldParams forest_params(int dynamic = 0) {
  WorldParams p;
  p.kind = WorldKind::Forest;
  p.dynamic.count = dynamic;
  return p;
}
WorldParams maze_params(int dynamic = 0) {
  WorldParams p;
  p.kind = WorldKind::Maze;
  p.dynamic.count = dynamic;
  return p;
}

bool same(const World& a, const World& b) {
  if (a.static_boxes != b.static_boxes || a.dynamic_obstacles.size() != b.dynamic_obstacles.size() ||
      a.u_traps.size() != b.u_traps.size())
    return false;
  for (std::size_t i = 0; i < a.dynamic_obstacles.size(); ++i)
    if (a.dynamic_obstacles[i].box != b.dynamic_obstacles[i].box ||
        a.dynamic_obstacles[i].behavior != b.dynamic_obstacles[i].behavior)
      return false;
  return true;
}

/// The xy free space of a world with full-height static boxes, for a robot footprint of half
/// width `half`, on a grid of `cell` metres: free(i, j) when the footprint at the cell centre is
/// inside the workspace and overlaps no box.
struct FreeGrid {
  int nx = 0, ny = 0;
  double cell = 0.1;
  V3 origin;
  std::vector<char> free;

  FreeGrid(const World& w, double half, double cell_m) : cell(cell_m), origin(w.workspace.min) {
    nx = static_cast<int>(std::floor((w.workspace.max.x() - w.workspace.min.x()) / cell));
    ny = static_cast<int>(std::floor((w.workspace.max.y() - w.workspace.min.y()) / cell));
    free.assign(static_cast<std::size_t>(nx * ny), 0);
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        const double x = center_x(i), y = center_y(j);
        free[idx(i, j)] = x - half >= w.workspace.min.x() && x + half <= w.workspace.max.x() &&
                          y - half >= w.workspace.min.y() && y + half <= w.workspace.max.y();
      }
    // Rasterise each box: the cells whose footprint overlaps its interior.
    for (const auto& b : w.static_boxes) {
      const int i0 = std::max(0, static_cast<int>(std::floor((b.min.x() - half - origin.x()) / cell - 0.5)));
      const int i1 = std::min(nx - 1, static_cast<int>(std::ceil((b.max.x() + half - origin.x()) / cell - 0.5)));
      const int j0 = std::max(0, static_cast<int>(std::floor((b.min.y() - half - origin.y()) / cell - 0.5)));
      const int j1 = std::min(ny - 1, static_cast<int>(std::ceil((b.max.y() + half - origin.y()) / cell - 0.5)));
      for (int j = j0; j <= j1; ++j)
        for (int i = i0; i <= i1; ++i) {
          const double x = center_x(i), y = center_y(j);
          if (x + half > b.min.x() && x - half < b.max.x() && y + half > b.min.y() && y - half < b.max.y())
            free[idx(i, j)] = 0;
        }
    }
  }
  double center_x(int i) const { return origin.x() + (i + 0.5) * cell; }
  double center_y(int j) const { return origin.y() + (j + 0.5) * cell; }
  std::size_t idx(int i, int j) const { return static_cast<std::size_t>(j * nx + i); }
  int cell_of_x(double x) const { return static_cast<int>(std::floor((x - origin.x()) / cell)); }
  int cell_of_y(double y) const { return static_cast<int>(std::floor((y - origin.y()) / cell)); }
  bool is_free(int i, int j) const { return i >= 0 && j >= 0 && i < nx && j < ny && free[idx(i, j)]; }

  /// Cells reachable from (i0, j0) by 4-connected moves.
  std::vector<char> reach(int i0, int j0) const {
    std::vector<char> seen(free.size(), 0);
    std::deque<std::pair<int, int>> q{{i0, j0}};
    seen[idx(i0, j0)] = 1;
    while (!q.empty()) {
      const auto [i, j] = q.front();
      q.pop_front();
      const int di[4] = {1, -1, 0, 0}, dj[4] = {0, 0, 1, -1};
      for (int k = 0; k < 4; ++k) {
        const int a = i + di[k], b = j + dj[k];
        if (is_free(a, b) && !seen[idx(a, b)]) {
          seen[idx(a, b)] = 1;
          q.emplace_back(a, b);
        }
      }
    }
    return seen;
  }
  /// True when every free cell is reachable from every other.
  bool connected(std::size_t* free_count = nullptr) const {
    std::size_t first = free.size(), n_free = 0;
    for (std::size_t k = 0; k < free.size(); ++k)
      if (free[k]) {
        ++n_free;
        if (first == free.size()) first = k;
      }
    if (free_count) *free_count = n_free;
    if (n_free == 0) return false;
    const auto seen = reach(static_cast<int>(first) % nx, static_cast<int>(first) / nx);
    std::size_t n_seen = 0;
    for (char c : seen) n_seen += c != 0;
    return n_seen == n_free;
  }
};

TEST(World, SameSeedSameWorldOtherSeedOtherWorld) {
  for (const WorldParams& p : {forest_params(400), maze_params(200)}) {
    const World a = generate_world(p, Rng(11));
    const World b = generate_world(p, Rng(11));
    const World c = generate_world(p, Rng(12));
    EXPECT_TRUE(same(a, b));
    EXPECT_FALSE(same(a, c));
  }
  // Static boxes do not depend on the dynamic obstacles (separate streams).
  EXPECT_EQ(generate_world(forest_params(0), Rng(5)).static_boxes, generate_world(forest_params(300), Rng(5)).static_boxes);
}

TEST(World, ForestPillarsAreInsideSquareFullHeightSnappedAndSpaced) {
  const WorldParams p = forest_params();
  for (std::uint64_t seed = 1; seed <= 6; ++seed) {
    const World w = generate_world(p, Rng(seed));
    ASSERT_EQ(w.static_boxes.size(), 70u);
    EXPECT_TRUE(w.u_traps.empty());
    for (std::size_t i = 0; i < w.static_boxes.size(); ++i) {
      const Box3& b = w.static_boxes[i];
      const V3 s = b.size();
      EXPECT_NEAR(s.x(), s.y(), 1e-9);  // square
      EXPECT_GE(s.x(), 0.6 - 1e-9);
      EXPECT_LE(s.x(), 1.0 + 1e-9);
      EXPECT_EQ(b.min.z(), 0.0);
      EXPECT_EQ(b.max.z(), 6.0);
      EXPECT_TRUE(w.workspace.inflated(-1.0 + 1e-9).contains(V3(b.min.x(), b.min.y(), 3.0)));
      EXPECT_TRUE(w.workspace.inflated(-1.0 + 1e-9).contains(V3(b.max.x(), b.max.y(), 3.0)));
      for (int k = 0; k < 2; ++k) {  // faces on the 0.2 m grid
        EXPECT_NEAR(b.min[k] / 0.2, std::round(b.min[k] / 0.2), 1e-6);
        EXPECT_NEAR(b.max[k] / 0.2, std::round(b.max[k] / 0.2), 1e-6);
      }
      for (std::size_t j = 0; j < i; ++j) {
        const Box3& o = w.static_boxes[j];
        const double dx = std::max({0.0, b.min.x() - o.max.x(), o.min.x() - b.max.x()});
        const double dy = std::max({0.0, b.min.y() - o.max.y(), o.min.y() - b.max.y()});
        EXPECT_GE(std::hypot(dx, dy), 1.2 - 1e-9);
      }
    }
    EXPECT_TRUE(FreeGrid(w, 0.25 + 0.01, 0.1).connected()) << seed;
  }
}

TEST(World, ForestWithoutSnappingHasContinuousWidths) {
  WorldParams p = forest_params();
  p.static_resolution_m = 0.0;
  const World w = generate_world(p, Rng(3));
  int off_grid = 0;
  for (const Box3& b : w.static_boxes) off_grid += std::fabs(b.size().x() / 0.2 - std::round(b.size().x() / 0.2)) > 1e-6;
  EXPECT_GT(off_grid, 50);
}

TEST(World, ImpossibleForestIsAConfigError) {
  WorldParams p = forest_params();
  p.forest.num_pillars = 400;
  p.forest.min_gap_m = 2.0;
  p.forest.max_attempts = 20000;
  EXPECT_THROW(generate_world(p, Rng(1)), ConfigError);
  p = forest_params();
  p.workspace_max.x() = -20;
  EXPECT_THROW(generate_world(p, Rng(1)), ConfigError);
}

/// Greedy reactive planner on the free grid: always step to the free 8-neighbour closest to the
/// goal, stop when none is closer. Returns the cell where it stops.
std::pair<int, int> greedy(const FreeGrid& g, int i, int j, double gx, double gy) {
  auto dist = [&](int a, int b) { return std::hypot(g.center_x(a) - gx, g.center_y(b) - gy); };
  for (int step = 0; step < 100000; ++step) {
    int bi = i, bj = j;
    double best = dist(i, j);
    for (int di = -1; di <= 1; ++di)
      for (int dj = -1; dj <= 1; ++dj) {
        if (!g.is_free(i + di, j + dj)) continue;
        if (di != 0 && dj != 0 && (!g.is_free(i + di, j) || !g.is_free(i, j + dj))) continue;  // no corner cutting
        const double d = dist(i + di, j + dj);
        if (d < best - 1e-12) {
          best = d;
          bi = i + di;
          bj = j + dj;
        }
      }
    if (bi == i && bj == j) break;
    i = bi;
    j = bj;
  }
  return {i, j};
}

TEST(World, MazeIsInsideConnectedAndHasUTrapsThatStopAReactivePlanner) {
  const WorldParams p = maze_params();
  for (std::uint64_t seed = 1; seed <= 6; ++seed) {
    const World w = generate_world(p, Rng(seed));
    ASSERT_GT(w.static_boxes.size(), 20u);
    for (const Box3& b : w.static_boxes) {
      EXPECT_TRUE(w.workspace.contains(b));
      EXPECT_EQ(b.min.z(), 0.0);
      EXPECT_EQ(b.max.z(), 6.0);
      EXPECT_GT(b.volume(), 0.0);
    }
    // Connected for the robot's 0.5 x 0.5 footprint (plus a margin).
    const FreeGrid g(w, 0.25 + 0.05, 0.1);
    std::size_t n_free = 0;
    EXPECT_TRUE(g.connected(&n_free)) << seed;
    EXPECT_GT(n_free, static_cast<std::size_t>(0.6 * g.nx * g.ny));
    ASSERT_GE(w.u_traps.size(), 4u) << seed;
    int stuck = 0;
    for (const UTrap& t : w.u_traps) {
      ASSERT_NEAR(t.opening.norm(), 1.0, 1e-12);
      // The door lies on the region's side facing `opening`, and is wide enough.
      const V3 door_c = t.door.center(), reg_c = t.region.center();
      EXPECT_GT((door_c - reg_c).dot(t.opening), 0.0);
      const int along = t.opening.x() != 0 ? 1 : 0;
      EXPECT_GE(t.door.size()[along], 2.0 - 1e-9);
      // The three other sides are closed: points just outside them are in walls.
      const int across = 1 - along;
      for (double sign : {-1.0, 1.0}) {
        for (int side = 0; side < 2; ++side) {
          // side 0: the wall opposite the door; side 1: the two lateral walls.
          V3 dir = V3::Zero();
          if (side == 0) {
            if (sign > 0) continue;
            dir = -t.opening;
          } else {
            dir[along] = sign;
          }
          const int ax = side == 0 ? across : along;
          for (int k = 1; k < 20; ++k) {
            V3 q = reg_c;
            const double f = k / 20.0;
            const int other = 1 - ax;
            q[other] = t.region.min[other] + f * (t.region.max[other] - t.region.min[other]);
            q[ax] = dir[ax] > 0 ? t.region.max[ax] + 0.05 : t.region.min[ax] - 0.05;
            bool in_wall = false;
            for (const Box3& b : w.static_boxes) in_wall = in_wall || b.contains(q);
            EXPECT_TRUE(in_wall) << "seed " << seed << " trap side not closed at " << q.transpose();
          }
        }
      }
      // A goal in a free cell behind a closed side: greedy descent from the trap's centre stays
      // inside the trap far from the goal, although the goal is reachable.
      const int i0 = g.cell_of_x(reg_c.x()), j0 = g.cell_of_y(reg_c.y());
      ASSERT_TRUE(g.is_free(i0, j0));
      const auto seen = g.reach(i0, j0);
      V3 perp = V3::Zero();
      perp[along] = 1.0;
      for (const V3& dir : {V3(-t.opening), perp, V3(-perp)}) {
        const V3 goal = reg_c + 3.5 * dir;
        const int gi = g.cell_of_x(goal.x()), gj = g.cell_of_y(goal.y());
        if (!g.is_free(gi, gj)) continue;
        ASSERT_TRUE(seen[g.idx(gi, gj)]);
        const auto [si, sj] = greedy(g, i0, j0, goal.x(), goal.y());
        EXPECT_TRUE(t.region.contains(V3(g.center_x(si), g.center_y(sj), reg_c.z())));
        EXPECT_GT(std::hypot(g.center_x(si) - goal.x(), g.center_y(sj) - goal.y()), 1.0);
        ++stuck;
        break;
      }
    }
    EXPECT_GE(stuck, 4) << seed;
  }
}

TEST(World, MazeOptionsChangeTheStructure) {
  WorldParams p = maze_params();
  p.maze.extra_door_fraction = 0.0;
  const World tree = generate_world(p, Rng(4));
  p.maze.extra_door_fraction = 1.0;
  const World loops = generate_world(p, Rng(4));
  EXPECT_LE(loops.u_traps.size(), tree.u_traps.size());
  EXPECT_GE(loops.u_traps.size(), 4u);  // protected dead ends survive
  p.maze.min_u_traps = 1000;
  p.maze.max_attempts = 3;
  EXPECT_THROW(generate_world(p, Rng(4)), ConfigError);
  p = maze_params();
  p.maze.outer_walls = false;
  const World open = generate_world(p, Rng(4));
  for (const UTrap& t : open.u_traps) EXPECT_TRUE(open.workspace.inflated(-4.0).intersects(t.region));
  EXPECT_TRUE(FreeGrid(open, 0.3, 0.1).connected());
}

TEST(World, DynamicObstaclesFollowThePaper) {
  const World w = generate_world(forest_params(400), Rng(21));
  ASSERT_EQ(w.dynamic_obstacles.size(), 400u);
  for (const DynamicObstacle& o : w.dynamic_obstacles) {
    const V3 s = o.box.size();
    EXPECT_GE(s.norm(), 1.2 - 1e-12);
    EXPECT_LE(s.norm(), 1.6 + 1e-12);
    EXPECT_NEAR(s.x(), s.y(), 1e-12);  // cubes by default
    EXPECT_NEAR(s.x(), s.z(), 1e-12);
    EXPECT_GE(o.box.min.z(), 0.0);
    EXPECT_LE(o.box.max.z(), 6.0);
    const auto& m = o.behavior.movement;
    EXPECT_EQ(m.kind, mh::MovementKind::Rotation);
    EXPECT_EQ(o.behavior.interaction.kind, mh::InteractionKind::None);
    EXPECT_EQ(m.center, V3::Zero());
    EXPECT_FALSE(m.clockwise);
    EXPECT_GE(m.speed, 0.25);
    EXPECT_LT(m.speed, 0.35);
    // The whole orbit stays inside the workspace's xy extent.
    const V3 c = o.box.center();
    const double r = std::hypot(c.x(), c.y()) + std::hypot(s.x() / 2, s.y() / 2);
    EXPECT_LE(r, 15.0 + 1e-9);
  }
  WorldParams p = forest_params(400);
  p.dynamic.direction = RotationDirection::Random;
  p.dynamic.aspect_jitter = 0.5;
  const World rnd = generate_world(p, Rng(21));
  int cw = 0, non_cube = 0;
  for (const DynamicObstacle& o : rnd.dynamic_obstacles) {
    cw += o.behavior.movement.clockwise;
    non_cube += std::fabs(o.box.size().x() - o.box.size().z()) > 1e-3;
    EXPECT_GE(o.box.size().norm(), 1.2 - 1e-12);
    EXPECT_LE(o.box.size().norm(), 1.6 + 1e-12);
  }
  EXPECT_GT(non_cube, 350);
  EXPECT_GT(cw, 150);
  EXPECT_LT(cw, 250);
}

/// Euclidean gap between two boxes (0 when they overlap).
double gap(const Box3& a, const Box3& b) { return (a.min - b.max).cwiseMax(b.min - a.max).cwiseMax(0.0).norm(); }

TEST(World, StartsAndGoalsAreFreeApartAndDeterministic) {
  for (const WorldParams& wp : {forest_params(400), maze_params(200)}) {
    const World w = generate_world(wp, Rng(8));
    PlacementParams pp;
    const auto starts = sample_starts(w, 8, pp, Rng(8));
    const auto goals = sample_goals(w, 8, pp, Rng(8));
    EXPECT_EQ(starts, sample_starts(w, 8, pp, Rng(8)));
    EXPECT_NE(starts, goals);
    for (const auto* set : {&starts, &goals}) {
      ASSERT_EQ(set->size(), 8u);
      for (std::size_t i = 0; i < set->size(); ++i) {
        const Box3 r = Box3::from_center_size((*set)[i], pp.robot_size_m);
        EXPECT_TRUE(w.workspace.inflated(-0.5).contains(r));
        for (const Box3& b : w.static_boxes) EXPECT_GE(gap(r, b), 0.5 - 1e-9);
        if (set == &starts) {
          for (const auto& d : w.dynamic_obstacles) EXPECT_GE(gap(r, d.box), 0.5 - 1e-9);
        }
        for (std::size_t j = 0; j < i; ++j)
          EXPECT_GE(gap(r, Box3::from_center_size((*set)[j], pp.robot_size_m)), 1.0 - 1e-9);
      }
    }
  }
  // is_free against hand-made cases.
  World w;
  w.workspace = Box3(V3(0, 0, 0), V3(10, 10, 4));
  w.static_boxes.push_back(Box3(V3(4, 4, 0), V3(6, 6, 4)));
  PlacementParams pp;
  EXPECT_FALSE(is_free(w, V3(5, 5, 2), pp, false));
  EXPECT_FALSE(is_free(w, V3(3.5, 5, 2), pp, false));   // 0.25 m gap < 0.5 m clearance
  EXPECT_TRUE(is_free(w, V3(3.2, 5, 2), pp, false));    // 0.55 m gap
  EXPECT_FALSE(is_free(w, V3(0.6, 2, 2), pp, false));   // too close to the workspace face
  EXPECT_THROW(sample_starts(w, 200, pp, Rng(1)), ConfigError);
}

TEST(World, DynamicObstacleSetStepsLikeTheRollout) {
  const World w = generate_world(forest_params(50), Rng(9));
  DynamicObstacleSet set(w.dynamic_obstacles);
  ASSERT_EQ(set.size(), 50u);
  const auto* data = set.positions().data();
  const double dt = 1e-3;
  for (int k = 0; k < 3000; ++k) set.step(dt);
  EXPECT_EQ(data, set.positions().data());  // no reallocation
  for (std::size_t i = 0; i < set.size(); ++i) {
    const auto& o = w.dynamic_obstacles[i];
    // Bit-identical to the on-board rollout with the physics step.
    EXPECT_EQ(set.positions()[i], o.behavior.rollout(o.box.center(), 3.0, dt));
    EXPECT_LT((set.boxes()[i].size() - o.box.size()).norm(), 1e-12);
    EXPECT_NEAR((set.boxes()[i].center() - set.positions()[i]).norm(), 0.0, 1e-12);
    EXPECT_EQ(set.velocities()[i], o.behavior.velocity(set.positions()[i]));
    const V3 c0 = o.box.center(), c1 = set.positions()[i];
    EXPECT_NEAR(std::hypot(c1.x(), c1.y()), std::hypot(c0.x(), c0.y()), 1e-3);
    EXPECT_EQ(c1.z(), c0.z());
  }
  set.reset();
  for (std::size_t i = 0; i < set.size(); ++i) EXPECT_EQ(set.positions()[i], w.dynamic_obstacles[i].box.center());
}

TEST(World, InteractiveObstacleReactsToTheNearestRobot) {
  DynamicObstacle o;
  o.box = Box3::from_center_size(V3(0, 0, 1), V3(1, 1, 1));
  o.behavior = BehaviorModel3(mh::MovementModel<double, 3>::zero(),
                              mh::InteractionModel<double, 3>::repulsive(1.0, 2.0, 5.0, 1.0));
  DynamicObstacleSet set({o});
  const std::vector<V3> rp = {V3(10, 0, 1), V3(-2, 0, 1)}, rv = {V3::Zero(), V3::Zero()};
  set.step(0.01, rp, rv);
  // Pushed away from the nearer robot (x = -2) with speed f / d^2 = 0.25 m/s.
  EXPECT_NEAR(set.positions()[0].x(), 0.01 * 0.25, 1e-15);
  EXPECT_NEAR(set.velocities()[0].x(), 1.0 / (2.0025 * 2.0025), 1e-12);
}

TEST(World, ParamsHaveFieldsAndLoadFromYaml) {
  check_fields(WorldParams{});
  check_fields(PlacementParams{});
  const auto p = load_yaml_string<WorldParams>(
      "kind: maze\nmaze: {cell_size_m: 6.0, min_u_traps: 3}\ndynamic: {count: 12, direction: random}\n");
  EXPECT_EQ(p.kind, WorldKind::Maze);
  EXPECT_EQ(p.maze.cell_size_m, 6.0);
  EXPECT_EQ(p.maze.min_u_traps, 3);
  EXPECT_EQ(p.dynamic.count, 12);
  EXPECT_EQ(p.dynamic.direction, RotationDirection::Random);
  EXPECT_THROW(load_yaml_string<WorldParams>("kind: desert\n"), ConfigError);
  EXPECT_THROW(load_yaml_string<WorldParams>("dynamic: {min_diagonal_m: 2.0, max_diagonal_m: 1.0}\n"), ConfigError);
  EXPECT_STREQ(to_string(WorldKind::Maze), "maze");
}

}  // namespace
}  // namespace mrnav::sim
