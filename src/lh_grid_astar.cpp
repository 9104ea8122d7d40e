// Grid A* of the long-horizon planner (see mrnav/lh/grid_astar.hpp).
#include "mrnav/lh/grid_astar.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <stdexcept>

namespace mrnav::lh {
namespace {

constexpr double kSqrt2 = 1.4142135623730951;
constexpr double kSqrt3 = 1.7320508075688772;

/// Min-heap order on f, ties to the larger g, then to the smaller index.
struct Worse {
  template <class E>
  bool operator()(const E& a, const E& b) const {
    if (a.f != b.f) return a.f > b.f;
    if (a.g != b.g) return a.g < b.g;
    return a.index > b.index;
  }
};

}  // namespace

void PlanningGrid::reset(int nx, int ny, int nz) {
  if (nx < 1 || ny < 1 || nz < 1) throw std::invalid_argument("PlanningGrid: every size must be >= 1");
  const double padded = (nx + 2.0) * (ny + 2.0) * (nz + 2.0);
  if (padded > 2147483647.0) throw std::invalid_argument("PlanningGrid: grid too large");
  n_ = Cell(nx, ny, nz);
  stride_y_ = nx + 2;
  stride_z_ = (nx + 2) * (ny + 2);
  blocked_.assign(static_cast<std::size_t>(padded), 1);
  clear();
}

void PlanningGrid::clear() {
  std::fill(blocked_.begin(), blocked_.end(), std::uint8_t{1});
  for (int z = 0; z < n_.z(); ++z)
    for (int y = 0; y < n_.y(); ++y) {
      std::uint8_t* row = blocked_.data() + index(Cell(0, y, z));
      std::fill(row, row + n_.x(), std::uint8_t{0});
    }
}

void PlanningGrid::block_range(Cell lo, Cell hi) {
  lo = lo.cwiseMax(Cell::Zero());
  hi = hi.cwiseMin(n_ - Cell::Ones());
  if ((hi.array() < lo.array()).any()) return;
  for (int z = lo.z(); z <= hi.z(); ++z)
    for (int y = lo.y(); y <= hi.y(); ++y) {
      std::uint8_t* row = blocked_.data() + index(Cell(lo.x(), y, z));
      std::fill(row, row + (hi.x() - lo.x() + 1), std::uint8_t{1});
    }
}

bool valid_connectivity(int c) { return c == 6 || c == 18 || c == 26; }

std::vector<GridMove> grid_moves(int connectivity, bool planar) {
  std::vector<GridMove> moves;
  const int max_nonzero = connectivity == 6 ? 1 : connectivity == 18 ? 2 : 3;
  for (int dz = -1; dz <= 1; ++dz) {
    if (planar && dz != 0) continue;
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        const int nonzero = (dx != 0) + (dy != 0) + (dz != 0);
        if (nonzero == 0 || nonzero > max_nonzero) continue;
        moves.push_back({Cell(dx, dy, dz), nonzero == 1 ? 1.0 : nonzero == 2 ? kSqrt2 : kSqrt3});
      }
  }
  return moves;
}

double grid_distance(const Cell& d, int connectivity) {
  int a = std::abs(d.x()), b = std::abs(d.y()), c = std::abs(d.z());
  if (connectivity == 6) return static_cast<double>(a + b + c);
  // Sort so that a >= b >= c.
  if (a < b) std::swap(a, b);
  if (b < c) std::swap(b, c);
  if (a < b) std::swap(a, b);
  if (connectivity == 26) return a + (kSqrt2 - 1.0) * b + (kSqrt3 - kSqrt2) * c;
  // 18: pair unit steps of two different axes into edge moves wherever possible.
  if (a >= b + c) return kSqrt2 * (b + c) + (a - b - c);
  const int s = a + b + c;
  return kSqrt2 * (s / 2) + (s % 2);
}

Status GridAStar::search(const PlanningGrid& grid, const Cell& start, const Cell& goal, int connectivity,
                         std::size_t max_expansions, GridPath& out) {
  out.cells.clear();
  out.cost = 0.0;
  out.expansions = 0;
  auto finish = [&out](Status s) { return out.status = s; };
  if (!valid_connectivity(connectivity) || grid.num_cells() == 0 || !grid.in_bounds(start) ||
      !grid.in_bounds(goal) || grid.blocked(start))
    return finish(Status::InvalidInput);
  if (grid.blocked(goal)) return finish(Status::NoPath);

  const bool planar = grid.nz() == 1;
  if (connectivity != moves_connectivity_ || planar != moves_planar_ || grid.stride_y() != moves_stride_y_ ||
      grid.stride_z() != moves_stride_z_) {
    moves_ = grid_moves(connectivity, planar);
    offsets_.clear();
    for (const GridMove& m : moves_)
      offsets_.push_back(m.delta.z() * grid.stride_z() + m.delta.y() * grid.stride_y() + m.delta.x());
    moves_connectivity_ = connectivity;
    moves_planar_ = planar;
    moves_stride_y_ = grid.stride_y();
    moves_stride_z_ = grid.stride_z();
  }

  if (nodes_.size() < grid.padded_size()) nodes_.resize(grid.padded_size(), Node{0.0, -1, 0});
  if (run_ >= 0x7ffffffe) {  // stamps would wrap: forget all of them
    for (Node& n : nodes_) n.visit = 0;
    run_ = 0;
  }
  ++run_;
  const std::uint32_t open_mark = 2 * run_, closed_mark = 2 * run_ + 1;
  const std::uint8_t* blocked = grid.data();
  const std::uint32_t start_i = grid.index(start), goal_i = grid.index(goal);

  open_.clear();
  nodes_[start_i] = Node{0.0, -1, open_mark};
  open_.push_back(Entry{grid_distance(goal - start, connectivity), 0.0, start_i});
  const Worse worse;
  const std::size_t num_moves = moves_.size();

  while (!open_.empty()) {
    std::pop_heap(open_.begin(), open_.end(), worse);
    const Entry e = open_.back();
    open_.pop_back();
    Node& node = nodes_[e.index];
    if (node.visit == closed_mark || e.g > node.g) continue;  // stale entry
    node.visit = closed_mark;
    if (e.index == goal_i) {
      out.cost = node.g;
      for (std::int32_t i = static_cast<std::int32_t>(e.index); i >= 0; i = nodes_[i].parent)
        out.cells.push_back(grid.cell(static_cast<std::uint32_t>(i)));
      std::reverse(out.cells.begin(), out.cells.end());
      ++out.expansions;
      return finish(Status::Ok);
    }
    if (out.expansions >= max_expansions) return finish(Status::IterationLimit);
    ++out.expansions;
    const Cell c = grid.cell(e.index);
    const Cell to_goal = goal - c;
    for (std::size_t k = 0; k < num_moves; ++k) {
      const std::uint32_t ni = static_cast<std::uint32_t>(static_cast<int>(e.index) + offsets_[k]);
      if (blocked[ni]) continue;
      Node& n = nodes_[ni];
      if (n.visit == closed_mark) continue;
      const double g = e.g + moves_[k].cost;
      if (n.visit == open_mark && g >= n.g) continue;
      n = Node{g, static_cast<std::int32_t>(e.index), open_mark};
      open_.push_back(Entry{g + grid_distance(to_goal - moves_[k].delta, connectivity), g, ni});
      std::push_heap(open_.begin(), open_.end(), worse);
    }
  }
  return finish(Status::NoPath);
}

}  // namespace mrnav::lh
