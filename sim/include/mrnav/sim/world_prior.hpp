// LH's prior map of a world (the paper's imperfect prior knowledge): the true static boxes with a
// seeded share left out, a share shifted horizontally, and extra boxes that are not in the world,
// shaped like the world's own. The robots sense the true world (local_map.hpp); only LH plans on
// the prior.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "mrnav/core/box.hpp"
#include "mrnav/core/rng.hpp"
#include "mrnav/sim/scenario.hpp"
#include "mrnav/sim/world.hpp"

namespace mrnav::sim {

/// The prior map's boxes and how they differ from the world's.
struct PriorWorld {
  /// The true boxes the prior keeps, in the world's order (moved ones at their shifted place),
  /// then the extra boxes.
  std::vector<Box3> boxes;
  std::vector<std::uint32_t> missing;  ///< ids (world.static_boxes order) of the true boxes left out, ascending
  std::vector<std::uint32_t> moved;    ///< ids of the true boxes shifted, ascending
  std::size_t extra = 0;               ///< the last `extra` entries of `boxes` are not in the world
  bool perfect() const { return missing.empty() && moved.empty() && extra == 0; }
};

/// The boxes an extra or moved box of the prior map must not overlap, so that LH can plan from
/// every start and to every scripted goal: the robot box of `robot_size` at each of `starts` and of
/// sc.script's goals, grown by sc.placement.static_clearance_m (the starts' clearance from the
/// true boxes).
std::vector<Box3> prior_keep_clear(const ScenarioParams& sc, const Eigen::Vector3d& robot_size,
                                   const std::vector<Eigen::Vector3d>& starts);

/// Draws LH's prior map of `world` from stream "prior" of `rng` (the scenario's "world" stream):
/// round(missing_share n) boxes left out and round(moved_share n) others shifted by up to
/// moved_distance_m (n true boxes), then extra_count boxes placed where no true box is. An extra
/// box copies the world's shape: in a forest a pillar drawn as the generator draws one, keeping its
/// gap to every pillar; in other worlds the median box by volume (its height kept). Neither an extra nor a moved box overlaps a box of
/// `keep_clear` (the robots' starts and scripted goals with their clearance) or leaves the
/// workspace. Throws ConfigError (key prior.extra_count or prior.moved_share) when the boxes
/// cannot be placed within max_attempts draws.
PriorWorld make_prior_world(const WorldParams& wp, const World& world, const std::vector<Box3>& keep_clear,
                            const Rng& rng);

}  // namespace mrnav::sim
