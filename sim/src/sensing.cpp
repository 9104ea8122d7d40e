// Simulated sensing: range test from the robot's centre to each object's box, then seeded
// Gaussian noise per component (drawn only when its std is > 0).
#include "mrnav/sim/sensing.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>

namespace mrnav::sim {

Sensor::Sensor(const SensingParams& params, std::size_t num_robots, const Rng& rng) : params_(params) {
  check_fields(params_);
  rngs_.reserve(num_robots);
  for (std::size_t r = 0; r < num_robots; ++r) rngs_.push_back(rng.stream("sensing", r));
  candidates_.resize(std::max<std::size_t>(num_robots, 1));
}

SensedObject Sensor::observe(std::uint32_t id, const Eigen::Vector3d& p, const Eigen::Vector3d& v,
                             const Eigen::Vector3d& size, Rng& rng) const {
  SensedObject o;
  o.id = id;
  o.position = p;
  o.velocity = v;
  if (params_.position_noise_std_m > 0.0)
    for (int k = 0; k < 3; ++k) o.position[k] += rng.normal(0.0, params_.position_noise_std_m);
  if (params_.velocity_noise_std_mps > 0.0)
    for (int k = 0; k < 3; ++k) o.velocity[k] += rng.normal(0.0, params_.velocity_noise_std_mps);
  o.box = AlignedBox<double, 3>::from_center_size(o.position, size);
  return o;
}

void Sensor::sense(std::size_t robot, const std::vector<RobotKinematics>& robots,
                   const std::vector<AlignedBox<double, 3>>& obstacle_boxes,
                   const std::vector<Eigen::Vector3d>& obstacle_velocities, SensedScene& out) {
  assert(robot < robots.size() && robot < rngs_.size() && obstacle_boxes.size() == obstacle_velocities.size());
  out.teammates.clear();
  out.obstacles.clear();
  Rng& rng = rngs_[robot];
  const Eigen::Vector3d& p = robots[robot].position;
  const double r2 = params_.range_m * params_.range_m;
  for (std::size_t j = 0; j < robots.size(); ++j) {
    if (j == robot) continue;
    const RobotKinematics& t = robots[j];
    const Eigen::Vector3d d = ((p - t.position).cwiseAbs() - t.size / 2).cwiseMax(0.0);
    if (d.squaredNorm() > r2) continue;
    out.teammates.push_back(observe(static_cast<std::uint32_t>(j), t.position, t.velocity, t.size, rng));
  }
  const auto sense_obstacle = [&](std::size_t i) {
    const AlignedBox<double, 3>& b = obstacle_boxes[i];
    const Eigen::Vector3d d = (b.min - p).cwiseMax(p - b.max).cwiseMax(0.0);
    if (d.squaredNorm() > r2) return;
    out.obstacles.push_back(observe(static_cast<std::uint32_t>(i), b.center(), obstacle_velocities[i], b.size(), rng));
  };
  if (grid_.boxes == &obstacle_boxes && grid_.size == obstacle_boxes.size()) {
    for (std::uint32_t i : candidates(robot, p)) sense_obstacle(i);
  } else {
    for (std::size_t i = 0; i < obstacle_boxes.size(); ++i) sense_obstacle(i);
  }
}

namespace {

// Few boxes are scanned faster than indexed.
constexpr std::size_t kIndexFrom = 64;
// A grid of at most this many cells per axis (a range much smaller than the world).
constexpr int kMaxCellsPerAxis = 256;

int cell_of(double v, double origin, double cell, int n) {
  return std::clamp(static_cast<int>(std::floor((v - origin) / cell)), 0, n - 1);
}

}  // namespace

void Sensor::index_obstacles(const std::vector<AlignedBox<double, 3>>& boxes) {
  Grid& g = grid_;
  g.boxes = nullptr;
  if (boxes.size() < kIndexFrom || !(params_.range_m > 0.0)) return;
  Eigen::Vector3d lo = boxes.front().min, hi = boxes.front().max;
  for (const auto& b : boxes) {
    lo = lo.cwiseMin(b.min);
    hi = hi.cwiseMax(b.max);
  }
  g.cell = std::max({params_.range_m, (hi.x() - lo.x()) / kMaxCellsPerAxis, (hi.y() - lo.y()) / kMaxCellsPerAxis});
  g.x0 = lo.x();
  g.y0 = lo.y();
  g.nx = std::max(1, static_cast<int>(std::ceil((hi.x() - lo.x()) / g.cell)));
  g.ny = std::max(1, static_cast<int>(std::ceil((hi.y() - lo.y()) / g.cell)));
  const auto cells = static_cast<std::size_t>(g.nx) * static_cast<std::size_t>(g.ny);
  g.start.assign(cells + 1, 0);
  // Two passes over the footprints: count per cell, then fill (compressed rows).
  const auto each_cell = [&](const AlignedBox<double, 3>& b, auto&& f) {
    const int x1 = cell_of(b.min.x(), g.x0, g.cell, g.nx), x2 = cell_of(b.max.x(), g.x0, g.cell, g.nx);
    const int y1 = cell_of(b.min.y(), g.y0, g.cell, g.ny), y2 = cell_of(b.max.y(), g.y0, g.cell, g.ny);
    for (int y = y1; y <= y2; ++y)
      for (int x = x1; x <= x2; ++x) f(static_cast<std::size_t>(y) * static_cast<std::size_t>(g.nx) + static_cast<std::size_t>(x));
  };
  for (const auto& b : boxes) each_cell(b, [&](std::size_t c) { ++g.start[c + 1]; });
  for (std::size_t c = 0; c < cells; ++c) g.start[c + 1] += g.start[c];
  g.items.resize(g.start[cells]);
  g.next.assign(g.start.begin(), g.start.end() - 1);
  for (std::size_t i = 0; i < boxes.size(); ++i)
    each_cell(boxes[i], [&](std::size_t c) { g.items[g.next[c]++] = static_cast<std::uint32_t>(i); });
  g.boxes = &boxes;
  g.size = boxes.size();
}

const std::vector<std::uint32_t>& Sensor::candidates(std::size_t robot, const Eigen::Vector3d& p) {
  const Grid& g = grid_;
  Candidates& c = candidates_[robot];
  c.mask.assign((g.size + 63) / 64, 0);
  const double r = params_.range_m;
  const int x1 = cell_of(p.x() - r, g.x0, g.cell, g.nx), x2 = cell_of(p.x() + r, g.x0, g.cell, g.nx);
  const int y1 = cell_of(p.y() - r, g.y0, g.cell, g.ny), y2 = cell_of(p.y() + r, g.y0, g.cell, g.ny);
  for (int y = y1; y <= y2; ++y)
    for (int x = x1; x <= x2; ++x) {
      const std::size_t cell = static_cast<std::size_t>(y) * static_cast<std::size_t>(g.nx) + static_cast<std::size_t>(x);
      for (std::uint32_t k = g.start[cell]; k < g.start[cell + 1]; ++k) c.mask[g.items[k] / 64] |= std::uint64_t{1} << (g.items[k] % 64);
    }
  // The set bits in ascending order: a box listed in several cells comes out once.
  c.ids.clear();
  for (std::size_t w = 0; w < c.mask.size(); ++w)
    for (std::uint64_t bits = c.mask[w]; bits != 0; bits &= bits - 1)
      c.ids.push_back(static_cast<std::uint32_t>(w * 64 + static_cast<std::size_t>(__builtin_ctzll(bits))));
  return c.ids;
}

}  // namespace mrnav::sim
