// The DSHT protocol of one robot (docs/dsht-protocol.md): which DSHTs it holds with each teammate,
// what it broadcasts after a successful plan, what it does with a received broadcast, and when
// it may forget a DSHT. Invariant (proved in the doc): at every instant, every two robots'
// executing trajectories stay on opposite sides of a DSHT both hold — whatever the channel
// drops, delays, re-orders or duplicates.
//
//  - A DSHT is named by the two plans it was computed from; both robots compute it bit for bit.
//  - A robot only holds DSHTs its executing plan satisfies (checked), and only installs a plan
//    that satisfies every DSHT it holds (checked).
//  - A held DSHT is *confirmed* once a broadcast of the teammate listed it. A robot drops a held
//    DSHT only (a) when it is ordered below a confirmed one it holds, (b) when it was never
//    advertised and never confirmed (to make room), or (c) when a broadcast of the teammate did
//    not list it and promised never to hold it again (its plan floor is above the DSHT's
//    teammate plan).
//
// No clock reads, no RNG, no simulator: the caller passes the times.
#pragma once

#include <algorithm>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "mrnav/comm/plan_messages.hpp"
#include "mrnav/mh/dsht.hpp"
#include "mrnav/mh/dsht_counters.hpp"

namespace mrnav::mh {

/// Order of DSHTs shared by both robots of a pair: by the sum of the two plan ids, then by the
/// plan id of the robot with the lower index.
struct DshtKey {
  std::uint64_t sum = 0;
  std::uint64_t low = 0;
  friend bool operator<(const DshtKey& a, const DshtKey& b) { return a.sum != b.sum ? a.sum < b.sum : a.low < b.low; }
  friend bool operator==(const DshtKey& a, const DshtKey& b) { return a.sum == b.sum && a.low == b.low; }
};

/// How a robot forgets DSHTs.
enum class PruningRule : std::uint8_t {
  Acknowledged,  ///< the safe rule (default): only below a DSHT the teammate has listed
  OnReceipt,     ///< UNSAFE, for tests only: on a teammate's new plan, keep only the DSHT with it
};

/// Outcome of DshtAgent::on_plan_success.
enum class PlanVerdict : std::uint8_t {
  Accepted,      ///< the plan is now executing
  ViolatesDsht,  ///< it leaves its side of a held DSHT: keep the previous plan (a plan failure)
  InvalidInput,  ///< empty curve or the plan would take effect before its start
};

constexpr const char* to_string(PlanVerdict v) {
  switch (v) {
    case PlanVerdict::Accepted: return "accepted";
    case PlanVerdict::ViolatesDsht: return "violates_dsht";
    case PlanVerdict::InvalidInput: return "invalid_input";
  }
  return "unknown";
}

/// What every robot knows about a teammate before any message: its box and start point (it
/// hovers there, plan 0, from the team's start time).
template <typename T, unsigned DIM>
struct TeamMember {
  VectorDIM<T, DIM> start_position = VectorDIM<T, DIM>::Zero();  ///< [m]
  VectorDIM<T, DIM> half_extents = VectorDIM<T, DIM>::Constant(T(0.25));  ///< planning box / 2 [m], > 0
};

/// The DSHTs one robot holds with one teammate. Fixed slots (max_held + 1; the extra slot lets a
/// confirmed DSHT in before the ones below it are pruned), reused, so memory is bounded and
/// nothing allocates after warm-up.
template <typename T, unsigned DIM>
class DshtStore {
 public:
  struct Entry {
    Dsht<T, DIM> dsht;
    DshtKey key;
    bool confirmed = false;   ///< a broadcast of the teammate listed it (or it is the initial one)
    bool advertised = false;  ///< listed in one of our broadcasts
  };

  void configure(int self, int teammate, std::size_t max_held) {
    self_ = self;
    teammate_ = teammate;
    max_held_ = max_held;
    slots_.resize(max_held + 1);
    size_ = 0;
  }

  int teammate() const { return teammate_; }
  std::size_t size() const { return size_; }
  std::size_t max_held() const { return max_held_; }
  const Entry& entry(std::size_t i) const { return slots_[i]; }
  Entry& entry(std::size_t i) { return slots_[i]; }

  DshtKey key(MhPlanId own, MhPlanId other) const { return {own + other, self_ < teammate_ ? own : other}; }

  Entry* find(MhPlanId own, MhPlanId other) {
    for (std::size_t i = 0; i < size_; ++i)
      if (slots_[i].dsht.own_plan == own && slots_[i].dsht.other_plan == other) return &slots_[i];
    return nullptr;
  }
  bool holds(MhPlanId own, MhPlanId other) const {
    for (std::size_t i = 0; i < size_; ++i)
      if (slots_[i].dsht.own_plan == own && slots_[i].dsht.other_plan == other) return true;
    return false;
  }

  /// Largest confirmed key held; false when no held DSHT is marked confirmed (possible after a
  /// release: the common DSHT of the proof is then held without the mark).
  bool max_confirmed(DshtKey& out) const {
    bool any = false;
    for (std::size_t i = 0; i < size_; ++i)
      if (slots_[i].confirmed && (!any || out < slots_[i].key)) {
        out = slots_[i].key;
        any = true;
      }
    return any;
  }

  /// Room for a DSHT that is not confirmed: a free slot below max_held, or one made by dropping
  /// the smallest DSHT that was never advertised and never confirmed. Returns false if none.
  bool make_room(std::uint64_t& evicted) {
    if (size_ < max_held_) return true;
    std::size_t victim = size_;
    for (std::size_t i = 0; i < size_; ++i)
      if (!slots_[i].confirmed && !slots_[i].advertised && (victim == size_ || slots_[i].key < slots_[victim].key))
        victim = i;
    if (victim == size_) return false;
    remove(victim);
    ++evicted;
    return true;
  }

  /// The free slot to compute a candidate into (requires size() <= max_held()).
  Dsht<T, DIM>& scratch() { return slots_[size_].dsht; }
  /// Holds the candidate computed into scratch().
  void commit(bool confirmed) {
    Entry& e = slots_[size_];
    e.key = key(e.dsht.own_plan, e.dsht.other_plan);
    e.confirmed = confirmed;
    e.advertised = false;
    ++size_;
  }

  /// The pruning rule: drops every DSHT whose key is below the largest confirmed key. Returns
  /// the number dropped.
  std::size_t prune() {
    DshtKey top;
    if (!max_confirmed(top)) return 0;
    std::size_t dropped = 0;
    for (std::size_t i = 0; i < size_;) {
      if (slots_[i].key < top) {
        remove(i);
        ++dropped;
      } else {
        ++i;
      }
    }
    return dropped;
  }

  /// Drops entry i (rule (c) of the protocol, or eviction); keeps the others' order.
  void drop(std::size_t i) { remove(i); }

  /// Keeps only entry `keep` (the unsafe on-receipt rule). Returns the number dropped.
  std::size_t keep_only(std::size_t keep) {
    if (keep != 0) std::swap(slots_[0], slots_[keep]);
    const std::size_t dropped = size_ - 1;
    size_ = 1;
    return dropped;
  }

 private:
  // Swaps the entry to the end of the live range, keeping its buffers for reuse; the order of
  // the remaining entries stays deterministic.
  void remove(std::size_t i) {
    for (std::size_t k = i; k + 1 < size_; ++k) std::swap(slots_[k], slots_[k + 1]);
    --size_;
  }

  int self_ = -1, teammate_ = -1;
  std::size_t max_held_ = 0;
  std::vector<Entry> slots_;
  std::size_t size_ = 0;
};

/// The last few plans of one robot, by id (the largest ids are kept).
template <typename T, unsigned DIM>
class PlanHistory {
 public:
  void configure(std::size_t capacity) {
    slots_.resize(capacity);
    size_ = 0;
  }
  const TimedTrajectory<T, DIM>* find(MhPlanId id) const {
    for (std::size_t i = 0; i < size_; ++i)
      if (slots_[i].first == id) return &slots_[i].second;
    return nullptr;
  }
  /// Keeps (id, trajectory) unless it is already known or older than every kept plan of a full
  /// history; evicts the smallest id when full.
  void insert(MhPlanId id, const PiecewiseCurve<T, DIM>& curve, TimeNs start_ns) {
    if (find(id) != nullptr || slots_.empty()) return;
    std::size_t slot = size_;
    if (size_ == slots_.size()) {
      slot = 0;
      for (std::size_t i = 1; i < size_; ++i)
        if (slots_[i].first < slots_[slot].first) slot = i;
      if (slots_[slot].first > id) return;
    } else {
      ++size_;
    }
    slots_[slot].first = id;
    slots_[slot].second.curve = curve;
    slots_[slot].second.start_ns = start_ns;
  }
  std::size_t size() const { return size_; }
  /// The smallest id kept (0 when empty).
  MhPlanId min_id() const {
    MhPlanId m = size_ > 0 ? slots_[0].first : 0;
    for (std::size_t i = 1; i < size_; ++i) m = std::min(m, slots_[i].first);
    return m;
  }

 private:
  std::vector<std::pair<MhPlanId, TimedTrajectory<T, DIM>>> slots_;
  std::size_t size_ = 0;
};

/// One robot's side of the DSHT protocol. Call order in the robot's loop, every MH period:
///   constraints_for_new_plan(now, rows) (and held_dshts for the search's DshtEvaluator) ->
///   plan -> on success on_plan_success(curve, now); a plan that is not Accepted is a failure ->
///   make_broadcast(msg, now) and send it to every teammate (every period, also after a
///   failure: the fresh listings let teammates prune);
///   on every received PlanBroadcast: on_message(msg, now).
template <typename T, unsigned DIM>
class DshtAgent {
 public:
  using Vector = VectorDIM<T, DIM>;
  using Message = comm::PlanBroadcast<T, DIM>;

  /// Robot `self` of `team` (every robot's start point and box, in robot-index order), all
  /// hovering at their start points from `start_ns` (plan 0). Every pair's initial DSHT comes
  /// from those points and is confirmed on both sides. Throws std::invalid_argument when the
  /// parameters are out of range or two start boxes are closer than min_gap_m.
  DshtAgent(const DshtParams& params, int self, std::vector<TeamMember<T, DIM>> team, TimeNs start_ns = 0,
            PruningRule rule = PruningRule::Acknowledged)
      : params_(params), self_(self), team_(std::move(team)), rule_(rule) {
    if (self < 0 || self >= static_cast<int>(team_.size())) throw std::invalid_argument("DshtAgent: self out of range");
    if (!(params.rate_hz >= 20.0) || !(params.min_gap_m > 0) || params.max_windows < 2 ||
        params.max_held_per_teammate < 2 || params.plan_history < 1 || !(params.plane_margin_m >= 0) ||
        !(params.check_tolerance_m >= 0) || !(params.far_gap_m == 0 || params.far_gap_m >= params.min_gap_m))
      throw std::invalid_argument("DshtAgent: parameter out of range (see DshtParams)");
    const std::size_t n = team_.size();
    stores_.resize(n);
    received_.resize(n);
    latest_.assign(n, 0);
    last_p_other_.assign(n, 0);
    teammate_sweeps_.resize(n);
    own_history_.configure(static_cast<std::size_t>(params.plan_history));
    executing_.curve.clear();
    executing_.curve.append(BezierCurve<T, DIM>::constant(team_[static_cast<std::size_t>(self)].start_position, T(0)));
    executing_.start_ns = start_ns;
    own_history_.insert(0, executing_.curve, start_ns);
    for (std::size_t j = 0; j < n; ++j) {
      stores_[j].configure(self, static_cast<int>(j), static_cast<std::size_t>(params.max_held_per_teammate));
      received_[j].configure(static_cast<std::size_t>(params.plan_history));
      if (static_cast<int>(j) == self) continue;
      PiecewiseCurve<T, DIM> hover;
      hover.append(BezierCurve<T, DIM>::constant(team_[j].start_position, T(0)));
      received_[j].insert(0, hover, start_ns);
      Dsht<T, DIM>& d = stores_[j].scratch();
      const TimedTrajectory<T, DIM> other{hover, start_ns};
      if (compute_dsht(executing_, half(self_), other, half(static_cast<int>(j)), params_, d) != DshtBuild::Ok ||
          !trajectory_satisfies(d, executing_, half(self_), start_ns, T(params_.check_tolerance_m), scratch_))
        throw std::invalid_argument("DshtAgent: the start boxes of robots " + std::to_string(self) + " and " +
                                    std::to_string(j) + " are too close for a separating hyperplane");
      d.own_plan = 0;
      d.other_plan = 0;
      stores_[j].commit(true);
      stores_[j].entry(0).advertised = true;  // every robot knows the initial DSHTs
    }
  }

  int self() const { return self_; }
  std::size_t team_size() const { return team_.size(); }
  const DshtParams& params() const { return params_; }
  MhPlanId executing_id() const { return exec_id_; }
  const TimedTrajectory<T, DIM>& executing() const { return executing_; }
  const DshtStore<T, DIM>& store(int teammate) const { return stores_[static_cast<std::size_t>(teammate)]; }
  /// The newest plan id of `teammate` received so far (0: none).
  MhPlanId latest_known(int teammate) const { return latest_[static_cast<std::size_t>(teammate)]; }
  const DshtCounters& counters() const { return counters_; }

  /// Appends the constraints a new plan that takes effect at plan_start_ns must satisfy: the
  /// TimedPlanes (source Dsht, group = teammate index) of every held DSHT, in the plan's local
  /// time, moved plane_margin_m into the own side. `filter` (optional) leaves out planes the
  /// plan cannot reach. Returns the number appended (also counted in counters().timed_planes).
  std::size_t constraints_for_new_plan(TimeNs plan_start_ns, std::vector<TimedPlane<T, DIM>>& out,
                                       const RowFilter<T, DIM>* filter = nullptr) {
    std::size_t added = 0;
    for (std::size_t j = 0; j < stores_.size(); ++j)
      for (std::size_t e = 0; e < stores_[j].size(); ++e)
        added += append_timed_planes(stores_[j].entry(e).dsht, plan_start_ns, T(params_.plane_margin_m),
                                     static_cast<std::uint32_t>(j), half(self_), filter, out);
    counters_.timed_planes += added;
    return added;
  }

  /// Every held DSHT (for DshtEvaluator::reset). Pointers stay valid until the next call of a
  /// non-const method.
  void held_dshts(std::vector<const Dsht<T, DIM>*>& out) const {
    out.clear();
    for (const auto& s : stores_)
      for (std::size_t e = 0; e < s.size(); ++e) out.push_back(&s.entry(e).dsht);
  }

  /// A successful plan: `curve` with t = 0 at start_ns, to be executed from now_ns on (now_ns >=
  /// start_ns; equal unless planning takes time). Accepted only if it satisfies every held DSHT
  /// from now_ns on; otherwise the previous plan stays in force (count it as a plan failure).
  PlanVerdict on_plan_success(const PiecewiseCurve<T, DIM>& curve, TimeNs start_ns, TimeNs now_ns) {
    if (curve.empty() || now_ns < start_ns) return PlanVerdict::InvalidInput;
    candidate_.curve = curve;
    candidate_.start_ns = start_ns;
    for (const auto& s : stores_)
      for (std::size_t e = 0; e < s.size(); ++e)
        if (!trajectory_satisfies(s.entry(e).dsht, candidate_, half(self_), now_ns, T(params_.check_tolerance_m),
                                  scratch_)) {
          ++counters_.plans_rejected;
          return PlanVerdict::ViolatesDsht;
        }
    std::swap(executing_, candidate_);
    ++exec_id_;
    own_history_.insert(exec_id_, executing_.curve, executing_.start_ns);
    ++counters_.plans_accepted;
    if (rule_ == PruningRule::Acknowledged) {
      // The new plan against the newest plan heard of from each teammate: the receiver can
      // compute it from this broadcast alone and adopt it (once per teammate plan).
      for (std::size_t j = 0; j < stores_.size(); ++j) {
        if (static_cast<int>(j) == self_ || last_p_other_[j] == latest_[j] + 1) continue;
        const TimedTrajectory<T, DIM>* other = received_[j].find(latest_[j]);
        if (other == nullptr) continue;
        if (add(j, exec_id_, executing_, latest_[j], *other, false, now_ns)) last_p_other_[j] = latest_[j] + 1;
      }
    }
    return PlanVerdict::Accepted;
  }
  PlanVerdict on_plan_success(const PiecewiseCurve<T, DIM>& curve, TimeNs start_ns) {
    return on_plan_success(curve, start_ns, start_ns);
  }

  /// The broadcast for the executing plan (call after every accepted plan; may be re-sent).
  /// Lists every held DSHT, which marks them advertised.
  void make_broadcast(Message& out, TimeNs now_ns) {
    out.sender = self_;
    out.plan_id = exec_id_;
    out.start_ns = executing_.start_ns;
    out.trajectory = executing_.curve;
    out.sent_ns = now_ns;
    // The oldest own plan still kept: add() refuses anything computed from an older one, so the
    // promise holds (the history keeps the largest ids, so the floor never decreases).
    floor_ = std::max(floor_, own_history_.min_id());
    out.plan_floor = floor_;
    out.held.clear();
    for (std::size_t j = 0; j < stores_.size(); ++j)
      for (std::size_t e = 0; e < stores_[j].size(); ++e) {
        auto& entry = stores_[j].entry(e);
        entry.advertised = true;
        out.held.push_back({static_cast<int>(j), entry.dsht.own_plan, entry.dsht.other_plan});
      }
    ++counters_.messages_made;
  }

  /// A received broadcast (any age, any number of times). Returns false if it is not for this
  /// team (bad sender).
  bool on_message(const Message& msg, TimeNs now_ns) {
    if (msg.sender < 0 || msg.sender >= static_cast<int>(team_.size()) || msg.sender == self_ ||
        msg.trajectory.empty())
      return false;
    ++counters_.messages_received;
    const std::size_t j = static_cast<std::size_t>(msg.sender);
    DshtStore<T, DIM>& store = stores_[j];
    received_[j].insert(msg.plan_id, msg.trajectory, msg.start_ns);
    const bool new_plan = msg.plan_id > latest_[j];
    if (new_plan) latest_[j] = msg.plan_id;
    // The sender's plan as kept in the history (a copy only when the history keeps newer plans).
    const TimedTrajectory<T, DIM>* sender_plan = received_[j].find(msg.plan_id);
    if (sender_plan == nullptr && new_plan) {
      incoming_.curve = msg.trajectory;
      incoming_.start_ns = msg.start_ns;
      sender_plan = &incoming_;
    }

    if (rule_ == PruningRule::OnReceipt) {
      if (new_plan && add(j, exec_id_, executing_, msg.plan_id, *sender_plan, false, now_ns))
        counters_.pruned += store.keep_only(store.size() - 1);
      return true;
    }

    // 1. Confirmations: listed DSHTs we hold.
    candidates_.clear();
    for (const auto& ack : msg.held) {
      if (ack.teammate != self_) continue;
      if (auto* e = store.find(ack.teammate_plan, ack.sender_plan)) {
        if (!e->confirmed) {
          e->confirmed = true;
          ++counters_.confirmed;
        }
      } else {
        candidates_.push_back({ack.teammate_plan, ack.sender_plan});
      }
    }
    // 2. Release: what the sender did not list and promised never to hold again.
    for (std::size_t e = 0; e < store.size();) {
      const auto& d = store.entry(e).dsht;
      bool listed = false;
      for (const auto& ack : msg.held)
        listed |= ack.teammate == self_ && ack.teammate_plan == d.own_plan && ack.sender_plan == d.other_plan;
      if (!listed && d.other_plan < msg.plan_floor) {
        store.drop(e);
        ++counters_.released;
      } else {
        ++e;
      }
    }
    // 3. Adoption: the largest listed DSHT above our largest confirmed one that we can compute and
    //    our executing plan satisfies. Smaller ones would be pruned at once.
    DshtKey top;
    store.max_confirmed(top);
    std::sort(candidates_.begin(), candidates_.end(), [&](const auto& a, const auto& b) {
      return store.key(b.first, b.second) < store.key(a.first, a.second);
    });
    for (const auto& [own, other] : candidates_) {
      if (!(top < store.key(own, other))) break;
      const TimedTrajectory<T, DIM>* own_traj = own == exec_id_ ? &executing_ : own_history_.find(own);
      const TimedTrajectory<T, DIM>* other_traj = received_[j].find(other);
      if (own_traj == nullptr || other_traj == nullptr) continue;
      if (add(j, own, *own_traj, other, *other_traj, true, now_ns)) {
        ++counters_.adopted;
        ++counters_.confirmed;
        break;
      }
    }
    counters_.pruned += store.prune();
    // 4. The sender's new plan against our executing plan (the classic DSHT update).
    if (new_plan) add(j, exec_id_, executing_, msg.plan_id, *sender_plan, false, now_ns);
    return true;
  }

 private:
  const Vector& half(int robot) const { return team_[static_cast<std::size_t>(robot)].half_extents; }

  // Computes the DSHT of (own plan, teammate j's plan) and holds it if the executing plan
  // satisfies it from now_ns on (checked even where it holds by construction).
  bool add(std::size_t j, MhPlanId own_id, const TimedTrajectory<T, DIM>& own, MhPlanId other_id,
           const TimedTrajectory<T, DIM>& other, bool confirmed, TimeNs now_ns) {
    DshtStore<T, DIM>& store = stores_[j];
    if (own_id < floor_) return false;  // our promise to the teammates
    if (auto* e = store.find(own_id, other_id)) {
      if (confirmed && !e->confirmed) e->confirmed = true;
      return false;
    }
    if (!confirmed && !store.make_room(counters_.evicted)) {
      ++counters_.refused;
      return false;
    }
    Dsht<T, DIM>& d = store.scratch();
    ++counters_.computed;
    // The cached window sweeps of the executing plan and of the teammate's newest plan, which
    // nearly every DSHT uses (a plan id names one trajectory); others are swept directly.
    WindowSweeps<T, DIM>* own_sweeps = own_id == exec_id_ ? &own_sweeps_.bind(own_id) : nullptr;
    WindowSweeps<T, DIM>* other_sweeps = other_id == latest_[j] ? &teammate_sweeps_[j].bind(other_id) : nullptr;
    if (compute_dsht(own, half(self_), other, half(static_cast<int>(j)), params_, d, own_sweeps, other_sweeps) !=
        DshtBuild::Ok) {
      ++counters_.not_formed;
      return false;
    }
    if (d.far) ++counters_.far;
    d.own_plan = own_id;
    d.other_plan = other_id;
    if (!trajectory_satisfies(d, executing_, half(self_), now_ns, T(params_.check_tolerance_m), scratch_)) {
      ++counters_.check_failed;
      return false;
    }
    store.commit(confirmed);
    return true;
  }

  DshtParams params_;
  int self_;
  std::vector<TeamMember<T, DIM>> team_;
  PruningRule rule_;
  MhPlanId exec_id_ = 0;
  MhPlanId floor_ = 0;  ///< plan floor promised in our broadcasts (never decreases)
  TimedTrajectory<T, DIM> executing_;
  TimedTrajectory<T, DIM> candidate_;
  TimedTrajectory<T, DIM> incoming_;
  PlanHistory<T, DIM> own_history_;
  std::vector<DshtStore<T, DIM>> stores_;        ///< per teammate (own index unused)
  std::vector<PlanHistory<T, DIM>> received_;    ///< per teammate
  std::vector<MhPlanId> latest_;                 ///< per teammate: newest plan id received
  std::vector<MhPlanId> last_p_other_;           ///< per teammate: 1 + teammate plan of our last own-plan DSHT (0: none)
  std::vector<std::pair<MhPlanId, MhPlanId>> candidates_;
  WindowSweeps<T, DIM> own_sweeps_;                      ///< of the executing plan
  std::vector<WindowSweeps<T, DIM>> teammate_sweeps_;    ///< per teammate: of its newest plan
  SatisfactionScratch<T, DIM> scratch_;
  DshtCounters counters_;
};

extern template class DshtStore<double, 3>;
extern template class DshtStore<double, 2>;
extern template class DshtAgent<double, 3>;
extern template class DshtAgent<double, 2>;

}  // namespace mrnav::mh
