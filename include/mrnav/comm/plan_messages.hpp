// Robot -> robot messages of the medium-horizon planner (DSHT protocol, docs/dsht-protocol.md):
// after every successful plan a robot broadcasts its new trajectory and the names of the DSHTs it
// holds with each teammate. They cross the lossy channel (drops, delays, re-ordering,
// duplicates); the protocol is safe whatever happens to them, because every field states a fact
// that was true when the message was made and stays true afterwards.
#pragma once

#include <cstdint>
#include <vector>

#include "mrnav/comm/messages.hpp"
#include "mrnav/core/piecewise_curve.hpp"
#include "mrnav/core/time.hpp"

namespace mrnav::comm {

/// Per robot and per successful MH plan, 1, 2, ...; 0 is the initial hover at the start point,
/// which every robot knows without a message.
using MhPlanId = std::uint64_t;

/// A DSHT the sender held with `teammate` when the message was made, named by the two plans it
/// was computed from (the sender's and the teammate's).
struct DshtAck {
  int teammate = -1;             ///< robot index of the other side
  MhPlanId sender_plan = 0;      ///< the sender's plan the DSHT was computed from
  MhPlanId teammate_plan = 0;    ///< the teammate's plan the DSHT was computed from
};

/// Broadcast after each successful MH plan (and may be re-sent unchanged: receipt is idempotent).
template <typename T, unsigned DIM>
struct PlanBroadcast {
  int sender = -1;                        ///< robot index
  MhPlanId plan_id = 0;                   ///< id of the sender's executing plan
  TimeNs start_ns = 0;                    ///< simulated time of the trajectory's t = 0 [ns]
  mrnav::PiecewiseCurve<T, DIM> trajectory;  ///< the executing plan (holds its last point after its end)
  TimeNs sent_ns = 0;                     ///< when this copy was made [ns] (for logs only)
  /// A promise: from sent_ns on, the sender never adds a DSHT computed from one of its plans with
  /// an id below this (it keeps no older plans to compute them from). With the complete `held`
  /// list: a DSHT that is not listed and lies below the floor is one the sender never holds again.
  MhPlanId plan_floor = 0;
  /// Every DSHT the sender held at sent_ns, with every teammate — complete, never truncated: a
  /// receiver reads a missing entry as "not held". At most (team size - 1) x
  /// DshtParams::max_held_per_teammate entries.
  std::vector<DshtAck> held;
};

using PlanBroadcast3d = PlanBroadcast<double, 3>;

}  // namespace mrnav::comm
