// The DSHT agent's running counts (DshtAgent::counters(), one robot). Kept apart from
// dsht_agent.hpp so that the run summary, which adds them up over the robots and writes them out
// through their field list, does not compile the agent. Their keys carry a dsht_ prefix because
// the summary writes them among the planner's counters (mh.dsht_rows, ...).
#pragma once

#include <cstdint>

namespace mrnav::mh {

/// Counters for the run summary and for diagnosis.
struct DshtCounters {
  std::uint64_t timed_planes = 0;    ///< TimedPlanes handed to the optimiser
  std::uint64_t pruned = 0;          ///< DSHTs dropped below a confirmed one
  std::uint64_t released = 0;        ///< DSHTs dropped because the teammate no longer holds them and never will
  std::uint64_t evicted = 0;         ///< never-advertised DSHTs dropped to make room
  std::uint64_t refused = 0;         ///< additions refused because the store was full
  std::uint64_t computed = 0;        ///< DSHTs computed (formed or not)
  std::uint64_t not_formed = 0;      ///< of those, too close or too long
  std::uint64_t far = 0;             ///< of those, formed as one plane from far plans (DshtParams::far_gap_m)
  std::uint64_t check_failed = 0;    ///< formed, but the executing plan does not satisfy it (not held)
  std::uint64_t adopted = 0;         ///< DSHTs named by a teammate, computed, checked and held (confirmed at once)
  std::uint64_t confirmed = 0;       ///< held DSHTs confirmed by a teammate's listing
  std::uint64_t messages_made = 0;   ///< broadcasts made
  std::uint64_t messages_received = 0;
  std::uint64_t plans_accepted = 0;
  std::uint64_t plans_rejected = 0;  ///< plans that violated a held DSHT

  template <class V>
  void visit_fields(V& v) {
    v.field("dsht_rows", timed_planes, "DSHT rows given to the planner");
    v.field("dsht_pruned", pruned, "DSHTs dropped below a confirmed one");
    v.field("dsht_released", released, "DSHTs dropped because the teammate no longer holds them and never will");
    v.field("dsht_evicted", evicted, "DSHTs never advertised, dropped to make room");
    v.field("dsht_refused", refused, "DSHTs refused because the store was full");
    v.field("dsht_computed", computed, "DSHTs computed (formed or not)");
    v.field("dsht_not_formed", not_formed, "DSHTs that could not be formed");
    v.field("dsht_far", far, "DSHTs formed as one plane from far plans (robot.dsht.far_gap_m)");
    v.field("dsht_check_failed", check_failed, "DSHTs formed but not held: the executing plan broke them");
    v.field("dsht_adopted", adopted, "DSHTs a teammate named, computed, checked and held");
    v.field("dsht_confirmed", confirmed, "held DSHTs confirmed by a teammate's broadcast");
    v.field("dsht_messages_made", messages_made, "DSHT broadcasts made");
    v.field("dsht_messages_received", messages_received, "DSHT broadcasts received");
    v.field("dsht_plans_accepted", plans_accepted, "plans the DSHT agent accepted");
    v.field("dsht_plans_violating", plans_rejected, "plans that broke a held DSHT (counted in dsht_rejected)");
  }
};

}  // namespace mrnav::mh
