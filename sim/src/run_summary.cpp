// The simulator's summary part (see run_summary.hpp).
#include "run_summary.hpp"

#include <algorithm>
#include <limits>

namespace mrnav::sim {

MessageCounts message_counts(const ChannelStats& c) { return {c.sent, c.dropped, c.delivered, c.reordered}; }

ShSummary sh_summary(const std::vector<robot::OnboardStack>& stacks) {
  ShSummary s;
  for (const auto& st : stacks) add_fields(s.counters, st.filter().counters());
  s.fallbacks = s.counters.fallbacks();
  if (s.counters.calls) s.intervention_mean_mps2 = s.counters.intervention_sum_mps2 / static_cast<double>(s.counters.calls);
  return s;
}

void add_mh_counters(const std::vector<robot::OnboardStack>& stacks, MhSummary& s) {
  for (const auto& st : stacks) {
    add_fields(s.counters, st.mh_counters());
    if (const auto* a = st.dsht_agent()) add_fields(s.dsht, a->counters());
  }
  s.pruned = s.dsht.pruned + s.dsht.released;
}

MapSummary map_summary(const World& world, const map::StaticMap& prior_map, const PriorWorld& prior,
                       const std::vector<LocalMap>& local_maps) {
  MapSummary s;
  s.true_boxes = world.static_boxes.size();
  s.prior_boxes = prior_map.known_boxes().size();
  s.prior_missing = prior.missing.size();
  s.prior_moved = prior.moved.size();
  s.prior_extra = prior.extra;
  if (local_maps.empty()) return s;
  s.local_boxes_min = std::numeric_limits<std::uint64_t>::max();
  for (const auto& m : local_maps) {
    s.local_boxes_min = std::min<std::uint64_t>(s.local_boxes_min, m.size());
    s.local_boxes_max = std::max<std::uint64_t>(s.local_boxes_max, m.size());
    s.local_boxes_mean += static_cast<double>(m.size());
    s.sensings += m.sensings();
  }
  s.local_boxes_mean /= static_cast<double>(local_maps.size());
  if (s.true_boxes) s.local_known_share = s.local_boxes_mean / static_cast<double>(s.true_boxes);
  return s;
}

}  // namespace mrnav::sim
