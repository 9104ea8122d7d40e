// Grid A*: optimal costs against a Dijkstra oracle on random grids, the heuristic against exact
// empty-grid distances, path validity, budgets, determinism.
#include "mrnav/lh/grid_astar.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <queue>
#include <vector>

#include "mrnav/core/rng.hpp"

namespace mrnav::lh {
namespace {

/// Plain Dijkstra over the same moves (no heuristic, a separate implementation).
std::vector<double> dijkstra(const PlanningGrid& g, const Cell& start, int connectivity) {
  const double inf = std::numeric_limits<double>::infinity();
  const auto moves = grid_moves(connectivity, g.nz() == 1);
  auto id = [&](const Cell& c) { return (static_cast<std::size_t>(c.z()) * g.ny() + c.y()) * g.nx() + c.x(); };
  std::vector<double> dist(g.num_cells(), inf);
  using Item = std::pair<double, std::size_t>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> q;
  dist[id(start)] = 0.0;
  q.push({0.0, id(start)});
  while (!q.empty()) {
    const auto [d, i] = q.top();
    q.pop();
    if (d > dist[i]) continue;
    const Cell c(static_cast<int>(i % g.nx()), static_cast<int>((i / g.nx()) % g.ny()),
                 static_cast<int>(i / (static_cast<std::size_t>(g.nx()) * g.ny())));
    for (const auto& m : moves) {
      const Cell n = c + m.delta;
      if (!g.in_bounds(n) || g.blocked(n)) continue;
      const double nd = d + m.cost;
      if (nd < dist[id(n)]) {
        dist[id(n)] = nd;
        q.push({nd, id(n)});
      }
    }
  }
  return dist;
}

Cell random_free_cell(Rng& rng, const PlanningGrid& g) {
  for (;;) {
    const Cell c(static_cast<int>(rng.uniform_int(0, g.nx() - 1)), static_cast<int>(rng.uniform_int(0, g.ny() - 1)),
                 static_cast<int>(rng.uniform_int(0, g.nz() - 1)));
    if (!g.blocked(c)) return c;
  }
}

void expect_valid_path(const PlanningGrid& g, const GridPath& p, const Cell& s, const Cell& t, int connectivity) {
  ASSERT_FALSE(p.cells.empty());
  EXPECT_EQ(p.cells.front(), s);
  EXPECT_EQ(p.cells.back(), t);
  const int max_nonzero = connectivity == 6 ? 1 : connectivity == 18 ? 2 : 3;
  double cost = 0.0;
  for (std::size_t i = 0; i < p.cells.size(); ++i) {
    ASSERT_TRUE(g.in_bounds(p.cells[i]));
    ASSERT_FALSE(g.blocked(p.cells[i]));
    if (i == 0) continue;
    const Cell d = p.cells[i] - p.cells[i - 1];
    ASSERT_LE(d.cwiseAbs().maxCoeff(), 1);
    const int nz = (d.array() != 0).count();
    ASSERT_GE(nz, 1);
    ASSERT_LE(nz, max_nonzero);
    cost += std::sqrt(static_cast<double>(nz));
  }
  EXPECT_NEAR(cost, p.cost, 1e-9);
}

TEST(GridAStar, HeuristicIsTheExactEmptyGridDistance) {
  for (int conn : {6, 18, 26}) {
    PlanningGrid g(9, 9, 9);
    const Cell s(4, 4, 4);
    const auto dist = dijkstra(g, s, conn);
    for (int z = 0; z < 9; ++z)
      for (int y = 0; y < 9; ++y)
        for (int x = 0; x < 9; ++x) {
          const double want = dist[(static_cast<std::size_t>(z) * 9 + y) * 9 + x];
          EXPECT_NEAR(grid_distance(Cell(x, y, z) - s, conn), want, 1e-9) << conn << " " << x << y << z;
        }
  }
}

TEST(GridAStar, OptimalAgainstDijkstraOnRandomGrids) {
  Rng rng(42);
  GridAStar astar;
  GridPath path;
  int found = 0, none = 0;
  for (int conn : {6, 18, 26}) {
    for (int trial = 0; trial < 400; ++trial) {
      const bool planar = trial % 4 == 0;
      const int nx = static_cast<int>(rng.uniform_int(2, 12)), ny = static_cast<int>(rng.uniform_int(2, 12));
      const int nz = planar ? 1 : static_cast<int>(rng.uniform_int(2, 7));
      PlanningGrid g(nx, ny, nz);
      const double density = rng.uniform(0.0, 0.5);
      for (int z = 0; z < nz; ++z)
        for (int y = 0; y < ny; ++y)
          for (int x = 0; x < nx; ++x)
            if (rng.bernoulli(density)) g.set_blocked(Cell(x, y, z), true);
      g.set_blocked(Cell(0, 0, 0), false);
      const Cell s = random_free_cell(rng, g), t = random_free_cell(rng, g);
      const auto dist = dijkstra(g, s, conn);
      const double want = dist[(static_cast<std::size_t>(t.z()) * ny + t.y()) * nx + t.x()];
      const Status st = astar.search(g, s, t, conn, 1u << 30, path);
      if (std::isinf(want)) {
        EXPECT_EQ(st, Status::NoPath);
        EXPECT_TRUE(path.cells.empty());
        ++none;
      } else {
        ASSERT_EQ(st, Status::Ok) << conn;
        EXPECT_NEAR(path.cost, want, 1e-9) << conn << " trial " << trial;
        expect_valid_path(g, path, s, t, conn);
        EXPECT_LE(path.expansions, g.num_cells());
        ++found;
      }
    }
  }
  EXPECT_GT(found, 600);
  EXPECT_GT(none, 20);
}

TEST(GridAStar, InputsAndBudget) {
  PlanningGrid g(20, 20, 3);
  GridAStar astar;
  GridPath p;
  EXPECT_EQ(astar.search(g, Cell(0, 0, 0), Cell(19, 19, 2), 7, 100, p), Status::InvalidInput);
  EXPECT_EQ(astar.search(g, Cell(-1, 0, 0), Cell(19, 19, 2), 26, 100, p), Status::InvalidInput);
  g.set_blocked(Cell(5, 5, 1), true);
  EXPECT_EQ(astar.search(g, Cell(5, 5, 1), Cell(0, 0, 0), 26, 100, p), Status::InvalidInput);
  EXPECT_EQ(astar.search(g, Cell(0, 0, 0), Cell(5, 5, 1), 26, 100, p), Status::NoPath);
  EXPECT_EQ(astar.search(g, Cell(3, 3, 1), Cell(3, 3, 1), 26, 100, p), Status::Ok);
  EXPECT_EQ(p.cells.size(), 1u);
  EXPECT_EQ(p.cost, 0.0);
  // A wall with no gap forces the search to exhaust a budget.
  for (int z = 0; z < 3; ++z)
    for (int y = 0; y < 20; ++y) g.set_blocked(Cell(10, y, z), true);
  EXPECT_EQ(astar.search(g, Cell(0, 0, 0), Cell(19, 0, 0), 26, 50, p), Status::IterationLimit);
  EXPECT_EQ(p.expansions, 50u);
  EXPECT_EQ(astar.search(g, Cell(0, 0, 0), Cell(19, 0, 0), 26, 1u << 20, p), Status::NoPath);
  EXPECT_EQ(p.expansions, 10u * 20u * 3u - 1u);  // every free cell on the start side
}

TEST(GridAStar, DeterministicAndReusable) {
  Rng rng(7);
  PlanningGrid g(40, 40, 4);
  for (int i = 0; i < 1500; ++i)
    g.set_blocked(Cell(static_cast<int>(rng.uniform_int(0, 39)), static_cast<int>(rng.uniform_int(0, 39)),
                       static_cast<int>(rng.uniform_int(0, 3))), true);
  g.set_blocked(Cell(0, 0, 0), false);
  g.set_blocked(Cell(39, 39, 3), false);
  GridAStar a, b;
  GridPath pa, pb;
  const Status sa = a.search(g, Cell(0, 0, 0), Cell(39, 39, 3), 26, 1u << 30, pa);
  // b first solves something else, on a bigger grid, then the same problem.
  PlanningGrid big(60, 60, 5);
  b.search(big, Cell(0, 0, 0), Cell(59, 59, 4), 6, 1u << 30, pb);
  const Status sb = b.search(g, Cell(0, 0, 0), Cell(39, 39, 3), 26, 1u << 30, pb);
  ASSERT_EQ(sa, sb);
  EXPECT_EQ(pa.cells, pb.cells);
  EXPECT_EQ(pa.expansions, pb.expansions);
  EXPECT_EQ(pa.cost, pb.cost);
}

TEST(GridAStar, OpenGridExpandsAlongThePath) {
  // With ties going to the deeper node, an empty grid expands little more than the path.
  PlanningGrid g(100, 100, 20);
  GridAStar astar;
  GridPath p;
  ASSERT_EQ(astar.search(g, Cell(0, 0, 0), Cell(99, 60, 19), 26, 1u << 30, p), Status::Ok);
  EXPECT_LE(p.expansions, 3 * p.cells.size());
}

}  // namespace
}  // namespace mrnav::lh
