// Horizontal distance to the goal around the static obstacles, on the search's lattice: the
// measure by which partial paths are ranked (MediumHorizonParams::partial_around_walls).
//
// A partial path is the search's best answer when the goal is not reached within the budget.
// Ranked by straight-line distance, the best one in a maze ends at the point of the robot's cell
// nearest to the goal as the crow flies, which is a dead end whenever the goal lies behind a wall
// (the way round goes first away from the goal). WallDistance instead holds, for every lattice
// cell of the planning region, the length of the shortest 8-connected lattice path from the goal
// that does not leave the free cells (Dijkstra, steps of one or √2 lattice steps), so that the
// dead end behind the wall is far and the gap that leads round it is near.
//
// Only the first two axes are used: in 3-D it is meant for worlds whose static obstacles span the
// workspace's height (the planner's planar_if_extruded case), where the horizontal way round is
// the way round at every height; the vertical offset to the goal is added as a leg at right angles.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <vector>

#include "mrnav/core/box.hpp"
#include "mrnav/core/scratch.hpp"
#include "mrnav/mh/params.hpp"

namespace mrnav::mh {

template <typename T, unsigned DIM>
class WallDistance {
  static_assert(DIM == 2 || DIM == 3, "WallDistance: 2-D or 3-D");

 public:
  using Vector = VectorDIM<T, DIM>;
  using Box = AlignedBox<T, DIM>;

  /// Added to the straight-line distance of points the field does not reach (outside the
  /// region, or walled off from the goal inside it), so that they rank behind every reached one
  /// [m].
  static constexpr T kUnreached = T(1000);

  /// Builds the field on the lattice origin + step·(i, j) that lies in `bounds` (the cells of
  /// SpatioTemporalSearch for a request with start = origin), towards `goal`. A cell is blocked
  /// when the robot's box (half extents `half`) centred on it overlaps the horizontal footprint of
  /// a static obstacle of `obstacles` (probability > 0); blocked cells get a distance from their
  /// free neighbours but pass none on. The goal seeds the cells around it with their straight-line
  /// distances to it. step > 0.
  void build(const Vector& origin, T step, const Box& bounds, const Vector& goal, const Vector& half,
             View<PlanningObstacle<T, DIM>> obstacles) {
    origin_ = origin;
    step_ = step;
    goal_ = goal;
    for (unsigned k = 0; k < 2; ++k) {
      const T lo = std::ceil((bounds.min[k] - origin[k]) / step);
      const T hi = std::floor((bounds.max[k] - origin[k]) / step);
      lo_[k] = static_cast<int>(std::max(T(-4096), std::min(lo, T(0))));
      hi_[k] = static_cast<int>(std::min(T(4096), std::max(hi, T(0))));
    }
    nx_ = hi_[0] - lo_[0] + 1;
    ny_ = hi_[1] - lo_[1] + 1;
    const std::size_t n = static_cast<std::size_t>(nx_) * static_cast<std::size_t>(ny_);
    dist_.assign(n, std::numeric_limits<T>::infinity());
    blocked_.assign(n, 0);
    for (const auto& o : obstacles) {
      if (o.source != ObstacleSource::Static || !(o.probability > T(0))) continue;
      int from[2], to[2];
      bool empty = false;
      for (unsigned k = 0; k < 2; ++k) {
        from[k] = std::max(lo_[k], static_cast<int>(std::floor((o.box.min[k] - half[k] - origin[k]) / step)) + 1);
        to[k] = std::min(hi_[k], static_cast<int>(std::ceil((o.box.max[k] + half[k] - origin[k]) / step)) - 1);
        empty = empty || from[k] > to[k];
      }
      if (empty) continue;
      for (int j = from[1]; j <= to[1]; ++j)
        for (int i = from[0]; i <= to[0]; ++i) blocked_[index(i, j)] = 1;
    }
    heap_.clear();
    // Seeds: the cells around the goal (the goal is off the lattice in general).
    const int gi = static_cast<int>(std::floor((goal[0] - origin[0]) / step));
    const int gj = static_cast<int>(std::floor((goal[1] - origin[1]) / step));
    for (int j = gj - 1; j <= gj + 2; ++j)
      for (int i = gi - 1; i <= gi + 2; ++i) {
        if (i < lo_[0] || i > hi_[0] || j < lo_[1] || j > hi_[1]) continue;
        const T dx = origin[0] + step * T(i) - goal[0], dy = origin[1] + step * T(j) - goal[1];
        relax(index(i, j), std::sqrt(dx * dx + dy * dy));
      }
    const T diagonal = step * std::sqrt(T(2));
    while (!heap_.empty()) {
      std::pop_heap(heap_.begin(), heap_.end(), std::greater<>{});
      const auto [d, c] = heap_.back();
      heap_.pop_back();
      if (d > dist_[c] || blocked_[c]) continue;  // stale entry, or a sink
      const int i = lo_[0] + static_cast<int>(c % static_cast<std::size_t>(nx_));
      const int j = lo_[1] + static_cast<int>(c / static_cast<std::size_t>(nx_));
      for (int dj = -1; dj <= 1; ++dj)
        for (int di = -1; di <= 1; ++di) {
          if ((di == 0 && dj == 0) || i + di < lo_[0] || i + di > hi_[0] || j + dj < lo_[1] || j + dj > hi_[1]) continue;
          relax(index(i + di, j + dj), d + (di != 0 && dj != 0 ? diagonal : step));
        }
    }
  }

  /// The distance of p (rounded to its lattice cell) to the goal: the field's horizontal length
  /// combined at right angles with the vertical offset in 3-D; the straight-line distance plus
  /// kUnreached where the field does not reach.
  T operator()(const Vector& p) const {
    const int i = static_cast<int>(std::lround((p[0] - origin_[0]) / step_));
    const int j = static_cast<int>(std::lround((p[1] - origin_[1]) / step_));
    if (i < lo_[0] || i > hi_[0] || j < lo_[1] || j > hi_[1] || !std::isfinite(dist_[index(i, j)]))
      return (goal_ - p).norm() + kUnreached;
    const T h = dist_[index(i, j)];
    if constexpr (DIM == 3) {
      const T dz = goal_[2] - p[2];
      return std::sqrt(h * h + dz * dz);
    } else {
      return h;
    }
  }

  /// True when the cell of lattice point (i, j) is blocked (tests, diagnostics).
  bool blocked(int i, int j) const { return blocked_[index(i, j)] != 0; }

  /// Frees the buffers above the cap (core/scratch.hpp; build() refills them).
  void release_scratch(ScratchRelease& r) { r.all(dist_, blocked_, heap_); }

 private:
  std::size_t index(int i, int j) const {
    return static_cast<std::size_t>(j - lo_[1]) * static_cast<std::size_t>(nx_) + static_cast<std::size_t>(i - lo_[0]);
  }
  void relax(std::size_t c, T d) {
    if (!(d < dist_[c])) return;
    dist_[c] = d;
    heap_.push_back({d, c});
    std::push_heap(heap_.begin(), heap_.end(), std::greater<>{});
  }

  Vector origin_ = Vector::Zero();
  Vector goal_ = Vector::Zero();
  T step_ = T(1);
  int lo_[2] = {0, 0};
  int hi_[2] = {0, 0};
  int nx_ = 1;
  int ny_ = 1;
  std::vector<T> dist_;
  std::vector<std::uint8_t> blocked_;
  std::vector<std::pair<T, std::size_t>> heap_;
};

}  // namespace mrnav::mh
