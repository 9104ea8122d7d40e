// The simulator's summary part (see run_summary.hpp).
#include "run_summary.hpp"

#include <algorithm>
#include <limits>

namespace mrnav::sim {

MessageCounts message_counts(const ChannelStats& c) { return {c.sent, c.dropped, c.delivered, c.reordered}; }

ShSummary sh_summary(const std::vector<robot::OnboardStack>& stacks) {
  ShSummary s;
  for (const auto& st : stacks) {
    const auto& c = st.filter().counters();
    s.calls += c.calls;
    s.interventions += c.interventions;
    s.infeasible += c.infeasible;
    s.fallbacks += c.fallbacks();
    s.braking += c.braking;
    s.least_violation += c.least_violation;
    s.pinch_escapes += c.pinch_escapes;
    s.intervention_max_mps2 = std::max(s.intervention_max_mps2, c.intervention_max_mps2);
    s.intervention_mean_mps2 += c.intervention_sum_mps2;
  }
  if (s.calls) s.intervention_mean_mps2 /= static_cast<double>(s.calls);
  return s;
}

/// The planners' counters summed over the robots.
void add_mh_counters(const std::vector<robot::OnboardStack>& stacks, MhSummary& s) {
  for (const auto& st : stacks) {
    const auto& c = st.mh_counters();
    s.plans += c.plans;
    s.failures += c.failures;
    s.failures_goal += c.failures_by_stage[0];
    s.failures_search += c.failures_by_stage[1];
    s.failures_optimize += c.failures_by_stage[2];
    s.soft_used += c.soft_used;
    s.partial += c.partial;
    s.truncated += c.truncated;
    s.dynamic_obstacles += c.dynamic_obstacles;
    s.dynamic_considered += c.dynamic_considered;
    s.hypotheses_considered += c.hypotheses_considered;
    s.dynamic_rows += c.dynamic_rows;
    s.unseparable_windows += c.unseparable;
    s.dsht_rejected += c.dsht_rejected;
    s.reference_resets += c.reference_resets;
    if (const auto* a = st.dsht_agent()) {
      const auto& d = a->counters();
      s.dsht_rows += d.timed_planes;
      s.pruned += d.pruned + d.released;
      s.dsht_not_formed += d.not_formed;
    }
  }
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
