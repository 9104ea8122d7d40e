// LH's prior map of a world: seeded missing, moved and extra boxes (see world_prior.hpp).
#include "mrnav/sim/world_prior.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <string>

#include "mrnav/core/error.hpp"
#include "mrnav/core/math.hpp"

namespace mrnav::sim {
namespace {


double on_grid(double x, double res) { return res > 0.0 ? std::round(x / res) * res : x; }

bool overlaps_any(const Box3& b, const std::vector<Box3>& boxes) {
  return std::any_of(boxes.begin(), boxes.end(), [&](const Box3& o) { return b.overlaps_interior(o); });
}

/// `count` distinct ids out of [0, n) drawn without replacement from the front of a shuffled
/// list, which loses them.
std::vector<std::uint32_t> take_ids(std::vector<std::uint32_t>& pool, std::size_t count) {
  std::vector<std::uint32_t> ids(pool.end() - static_cast<std::ptrdiff_t>(count), pool.end());
  pool.resize(pool.size() - count);
  std::sort(ids.begin(), ids.end());
  return ids;
}

std::vector<std::uint32_t> shuffled_ids(std::size_t n, Rng& rng) {
  std::vector<std::uint32_t> ids(n);
  std::iota(ids.begin(), ids.end(), 0u);
  for (std::size_t i = n; i > 1; --i)
    std::swap(ids[i - 1], ids[static_cast<std::size_t>(rng.uniform_int(0, static_cast<std::int64_t>(i - 1)))]);
  return ids;
}

/// Shared state of the placement draws: the budget and what a placed box must stay clear of.
struct Placer {
  const WorldParams& wp;
  const World& world;
  const std::vector<Box3>& keep_clear;
  Rng& rng;
  int attempts_left;

  bool inside_workspace(const Box3& b, double margin) const {
    const Box3& ws = world.workspace;
    return b.min.x() >= ws.min.x() + margin - 1e-9 && b.max.x() <= ws.max.x() - margin + 1e-9 &&
           b.min.y() >= ws.min.y() + margin - 1e-9 && b.max.y() <= ws.max.y() - margin + 1e-9;
  }

  /// `shape` at a uniformly drawn horizontal place where no true box, earlier extra box or
  /// keep-clear box is (forest: with the generator's gap); false when the budget runs out.
  bool place_extra(const Box3& shape, const std::vector<Box3>& extras, Box3& out) {
    const bool forest = wp.kind == WorldKind::Forest;
    const double margin = forest ? wp.forest.border_margin_m : 0.0;
    const Box3& ws = world.workspace;
    const Eigen::Vector3d size = shape.size();
    while (attempts_left-- > 0) {
      const double x0 = on_grid(rng.uniform(ws.min.x() + margin, ws.max.x() - margin - size.x()), world.static_resolution_m);
      const double y0 = on_grid(rng.uniform(ws.min.y() + margin, ws.max.y() - margin - size.y()), world.static_resolution_m);
      const Box3 b = shape.translated(Eigen::Vector3d(x0 - shape.min.x(), y0 - shape.min.y(), 0.0));
      if (!inside_workspace(b, margin) || overlaps_any(b, keep_clear)) continue;
      if (forest) {
        const double gap = wp.forest.min_gap_m - 1e-9;
        auto near = [&](const Box3& o) { return footprint_gap(b, o) < gap; };
        if (std::any_of(world.static_boxes.begin(), world.static_boxes.end(), near) ||
            std::any_of(extras.begin(), extras.end(), near))
          continue;
      } else if (overlaps_any(b, world.static_boxes) || overlaps_any(b, extras)) {
        continue;
      }
      out = b;
      return true;
    }
    return false;
  }

  /// `box` shifted horizontally by a drawn distance in (0, moved_distance_m] (on the static grid,
  /// not zero) to a place inside the workspace and clear of the keep-clear boxes.
  bool move(const Box3& box, Box3& out) {
    const double res = world.static_resolution_m;
    while (attempts_left-- > 0) {
      const double angle = rng.uniform(0.0, 2.0 * kPi);
      const double dist = wp.prior.moved_distance_m * (1.0 - rng.uniform01());
      const Eigen::Vector3d shift(on_grid(dist * std::cos(angle), res), on_grid(dist * std::sin(angle), res), 0.0);
      if (shift.isZero() || shift.norm() > wp.prior.moved_distance_m + 1e-9) continue;
      const Box3 b = box.translated(shift);
      if (!inside_workspace(b, 0.0) || overlaps_any(b, keep_clear)) continue;
      out = b;
      return true;
    }
    return false;
  }
};

std::size_t share_of(double share, std::size_t n) {
  return std::min(n, static_cast<std::size_t>(std::llround(share * static_cast<double>(n))));
}

/// A forest pillar drawn as the generator draws one, its lower corner at the origin in x and y.
Box3 pillar_shape(const WorldParams& wp, const World& world, Rng& rng) {
  const ForestParams& fp = wp.forest;
  const double w = snapped_pillar_width(fp, world.static_resolution_m, rng.uniform(fp.min_width_m, fp.max_width_m));
  return Box3(Eigen::Vector3d(0.0, 0.0, world.workspace.min.z()), Eigen::Vector3d(w, w, world.workspace.max.z()));
}

/// The world's median box by volume, its lower corner at the origin in x and y (empty: no boxes).
Box3 median_shape(const World& world) {
  if (world.static_boxes.empty()) return Box3::empty();
  std::vector<Box3> by_volume = world.static_boxes;
  std::stable_sort(by_volume.begin(), by_volume.end(),
                   [](const Box3& a, const Box3& b) { return a.volume() < b.volume(); });
  const Box3& median = by_volume[by_volume.size() / 2];
  return median.translated(Eigen::Vector3d(-median.min.x(), -median.min.y(), 0.0));
}

}  // namespace

std::vector<Box3> prior_keep_clear(const ScenarioParams& sc, const Eigen::Vector3d& robot_size,
                                   const std::vector<Eigen::Vector3d>& starts) {
  std::vector<Box3> out;
  auto add = [&](const Eigen::Vector3d& p) {
    out.push_back(Box3::from_center_size(p, robot_size).inflated(sc.placement.static_clearance_m));
  };
  for (const auto& p : starts) add(p);
  for (const auto& r : sc.script)
    for (const auto& g : r.goals) add(g);
  return out;
}

PriorWorld make_prior_world(const WorldParams& wp, const World& world, const std::vector<Box3>& keep_clear,
                            const Rng& rng) {
  PriorWorld prior;
  const PriorMapParams& p = wp.prior;
  if (p.perfect()) {
    prior.boxes = world.static_boxes;
    return prior;
  }
  Rng r = rng.stream("prior");
  const std::size_t n = world.static_boxes.size();
  std::vector<std::uint32_t> pool = shuffled_ids(n, r);
  prior.missing = take_ids(pool, share_of(p.missing_share, n));
  prior.moved = take_ids(pool, std::min(pool.size(), share_of(p.moved_share, n)));
  Placer placer{wp, world, keep_clear, r, p.max_attempts};
  std::vector<Box3> shifted(prior.moved.size());
  for (std::size_t i = 0; i < prior.moved.size(); ++i)
    if (!placer.move(world.static_boxes[prior.moved[i]], shifted[i]))
      throw ConfigError("moved only " + std::to_string(i) + " of " + std::to_string(prior.moved.size()) +
                            " boxes clear of the robots' starts and goals in max_attempts " +
                            std::to_string(p.max_attempts) + " draws",
                        {}, 0, 0, "prior.moved_share");
  for (std::uint32_t id = 0, m = 0, k = 0; id < n; ++id) {
    if (m < prior.missing.size() && prior.missing[m] == id) {
      ++m;
    } else if (k < prior.moved.size() && prior.moved[k] == id) {
      prior.boxes.push_back(shifted[k++]);
    } else {
      prior.boxes.push_back(world.static_boxes[id]);
    }
  }
  std::vector<Box3> extras;
  const bool forest = wp.kind == WorldKind::Forest;
  const Box3 median = forest ? Box3::empty() : median_shape(world);
  for (int i = 0; i < p.extra_count; ++i) {
    const Box3 shape = forest ? pillar_shape(wp, world, r) : median;
    Box3 b;
    if (shape.is_empty())
      throw ConfigError("the world has no box whose shape an extra box could copy", {}, 0, 0, "prior.extra_count");
    if (!placer.place_extra(shape, extras, b))
      throw ConfigError("placed only " + std::to_string(i) + " of " + std::to_string(p.extra_count) +
                            " extra boxes in max_attempts " + std::to_string(p.max_attempts) +
                            " draws (free of the true boxes and clear of the robots' starts and goals)",
                        {}, 0, 0, "prior.extra_count");
    extras.push_back(b);
  }
  prior.boxes.insert(prior.boxes.end(), extras.begin(), extras.end());
  prior.extra = extras.size();
  return prior;
}

}  // namespace mrnav::sim
