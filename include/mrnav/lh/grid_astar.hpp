// Grid A* of the long-horizon planner (DESIGN §6.1): a blocked/free voxel grid and an A* search
// over it with 6-, 18- or 26-connectivity, the exact empty-grid distance of the move set as the
// (consistent) heuristic, and deterministic tie-breaking.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "mrnav/core/status.hpp"

namespace mrnav::lh {

using Cell = Eigen::Vector3i;

/// Blocked/free cells of an nx × ny × nz grid. Stored with a one-cell blocked border so that the
/// search never tests bounds. A grid with nz = 1 is planar: the moves stay in the layer.
class PlanningGrid {
 public:
  PlanningGrid() = default;
  PlanningGrid(int nx, int ny, int nz) { reset(nx, ny, nz); }

  /// nx × ny × nz free cells (each >= 1; throws std::invalid_argument otherwise or when the grid
  /// would have more than 2^31 cells).
  void reset(int nx, int ny, int nz);
  /// Every cell free again.
  void clear();

  int nx() const { return n_.x(); }
  int ny() const { return n_.y(); }
  int nz() const { return n_.z(); }
  const Cell& size() const { return n_; }
  std::size_t num_cells() const { return static_cast<std::size_t>(n_.x()) * n_.y() * n_.z(); }
  bool in_bounds(const Cell& c) const {
    return (c.array() >= 0).all() && (c.array() < n_.array()).all();
  }

  /// Index in the padded storage (c in bounds).
  std::uint32_t index(const Cell& c) const {
    return static_cast<std::uint32_t>((c.z() + 1) * stride_z_ + (c.y() + 1) * stride_y_ + c.x() + 1);
  }
  Cell cell(std::uint32_t index) const {
    const int i = static_cast<int>(index);
    const int z = i / stride_z_;
    const int rem = i - z * stride_z_;
    const int y = rem / stride_y_;
    return Cell(rem - y * stride_y_ - 1, y - 1, z - 1);
  }
  bool blocked(const Cell& c) const { return blocked_[index(c)] != 0; }
  void set_blocked(const Cell& c, bool b) { blocked_[index(c)] = b ? 1 : 0; }
  /// Blocks every cell of the inclusive range [lo, hi] (clamped to the grid).
  void block_range(Cell lo, Cell hi);

  std::size_t padded_size() const { return blocked_.size(); }
  int stride_y() const { return stride_y_; }
  int stride_z() const { return stride_z_; }
  /// Padded storage: 1 = blocked (the border is blocked).
  const std::uint8_t* data() const { return blocked_.data(); }

 private:
  Cell n_ = Cell::Zero();
  int stride_y_ = 0;
  int stride_z_ = 0;
  std::vector<std::uint8_t> blocked_;
};

/// The cell moves of a connectivity (6: faces, 18: faces and edges, 26: faces, edges and
/// corners) and their lengths in cells (1, sqrt 2, sqrt 3). On a planar grid the moves that leave
/// the layer are dropped (6 -> 4, 18 and 26 -> 8).
struct GridMove {
  Cell delta;
  double cost;
};
std::vector<GridMove> grid_moves(int connectivity, bool planar);
/// True for 6, 18 and 26.
bool valid_connectivity(int connectivity);

/// Length in cells of the shortest move sequence covering the offset d on an empty grid: the A*
/// heuristic (admissible and consistent for that connectivity).
double grid_distance(const Cell& d, int connectivity);

/// A found path and what the search cost.
struct GridPath {
  Status status = Status::Skipped;
  double cost = 0.0;           ///< path length [cells]
  std::size_t expansions = 0;  ///< nodes taken off the open list and expanded
  std::vector<Cell> cells;     ///< start ... goal (empty unless status is Ok)
};

/// A* over a PlanningGrid. Keeps its node table and open list between calls (the Data of the
/// search): a call allocates only when the grid is bigger than every grid before it.
/// Ties on f = g + h go to the larger g, then to the smaller cell index.
class GridAStar {
 public:
  /// Shortest path from `start` to `goal`. Ok; InvalidInput (a cell out of bounds, a blocked
  /// start or a bad connectivity); NoPath (blocked goal or no path); IterationLimit (more than
  /// `max_expansions` expansions).
  Status search(const PlanningGrid& grid, const Cell& start, const Cell& goal, int connectivity,
                std::size_t max_expansions, GridPath& out);

 private:
  struct Node {
    double g;
    std::int32_t parent;
    std::uint32_t visit;  ///< 2 run: open in this run, 2 run + 1: closed, smaller: unseen
  };
  struct Entry {
    double f;
    double g;
    std::uint32_t index;
  };
  std::vector<Node> nodes_;
  std::vector<Entry> open_;
  std::vector<GridMove> moves_;
  std::vector<int> offsets_;
  int moves_connectivity_ = 0;  ///< what moves_ / offsets_ were built for
  bool moves_planar_ = false;
  int moves_stride_y_ = 0;
  int moves_stride_z_ = 0;
  std::uint32_t run_ = 0;
};

}  // namespace mrnav::lh
