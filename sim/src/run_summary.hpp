// The simulator's summary part: the parts of summary.json made from the robots' stacks and the
// maps (the loop's other parts fill their own: RunMetrics, StackMetrics, LhLink).
#pragma once

#include <vector>

#include "mrnav/map/static_map.hpp"
#include "mrnav/robot/onboard_stack.hpp"
#include "mrnav/sim/channel.hpp"
#include "mrnav/sim/local_map.hpp"
#include "mrnav/sim/summary.hpp"
#include "mrnav/sim/world.hpp"
#include "mrnav/sim/world_prior.hpp"

namespace mrnav::sim {

MessageCounts message_counts(const ChannelStats& c);
/// The SH filters' counters summed over the robots.
ShSummary sh_summary(const std::vector<robot::OnboardStack>& stacks);
/// The MH planners' and DSHT agents' counters summed over the robots, into `s` (with pruned).
void add_mh_counters(const std::vector<robot::OnboardStack>& stacks, MhSummary& s);
/// The true, prior and local maps' sizes (mh_unknown_boxes is the perception's).
MapSummary map_summary(const World& world, const map::StaticMap& prior_map, const PriorWorld& prior,
                       const std::vector<LocalMap>& local_maps);

}  // namespace mrnav::sim
