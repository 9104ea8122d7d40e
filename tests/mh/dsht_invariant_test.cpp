// Property test of the DSHT protocol (docs/dsht-protocol.md): over seeded random schedules of
// asynchronous plans and message fates (drops, delays, re-ordering, duplicates), with ideal
// tracking and a cheap planner stand-in, after every event every pair of robots holds a common
// DSHT (bit-identical planes, opposite sides), both executing trajectories stay on their sides
// of it at dense samples until the next event, and the boxes never overlap. The unsafe
// "prune on receipt" rule must break this in some schedule.
#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <queue>
#include <vector>

#include <gtest/gtest.h>

#include "mrnav/core/rng.hpp"
#include "mrnav/mh/dsht.hpp"
#include "mrnav/mh/dsht_agent.hpp"
#include "support/volume.hpp"
#include "support/units.hpp"

namespace mrnav::mh {
namespace {

using test::kMs;

struct Totals {
  std::uint64_t schedules = 0, events = 0, plan_attempts = 0, plans_accepted = 0, plan_failures = 0;
  std::uint64_t agent_rejections = 0;  // a proposal satisfied every TimedPlane but the agent refused it
  std::uint64_t sent = 0, dropped = 0, delivered = 0, duplicated = 0, reordered = 0;
  std::uint64_t pair_checks = 0, samples = 0;
  std::uint64_t no_common = 0;       // events after which some pair held no common DSHT
  std::uint64_t side_violations = 0; // samples where a box left its side of the common DSHT
  std::uint64_t overlaps = 0;        // samples where two boxes overlapped
  std::uint64_t bad_schedules = 0;   // schedules with any of the three
  std::uint64_t pruned = 0, released = 0, adopted = 0, confirmed = 0, refused = 0, evicted = 0, not_formed = 0, far = 0;
  std::uint64_t timed_planes = 0, held_samples = 0, held_sum = 0, held_max = 0;
};

template <unsigned DIM>
class ScheduleRunner {
 public:
  using V = VectorDIM<double, DIM>;
  using Box = AlignedBox<double, DIM>;
  using Agent = DshtAgent<double, DIM>;
  using Curve = PiecewiseCurve<double, DIM>;

  ScheduleRunner(std::uint64_t seed, PruningRule rule, Totals& totals)
      : rng_(seed), far_rng_(Rng(seed).stream("far_gap", 0)), rule_(rule), t_(totals) {}

  /// Runs one schedule; returns true if nothing was violated.
  bool run() {
    setup();
    bool ok = true;
    while (!queue_.empty()) {
      const Event ev = queue_.top();
      queue_.pop();
      if (ev.time > horizon_ns_) break;
      if (ev.kind == Kind::Plan) {
        plan(ev.robot, ev.time);
      } else {
        deliver(ev);
      }
      ++t_.events;
      const TimeNs next = queue_.empty() ? ev.time : std::min(queue_.top().time, horizon_ns_);
      ok &= check(ev.time, std::max(next, ev.time));
    }
    // After the last event nothing changes any more: the whole remaining future.
    TimeNs end = horizon_ns_;
    for (const auto& a : agents_) end = std::max(end, a.executing().end_ns());
    ok &= check(horizon_ns_, end + 200 * kMs);
    for (const auto& a : agents_) {
      const auto& c = a.counters();
      t_.pruned += c.pruned;
      t_.released += c.released;
      t_.adopted += c.adopted;
      t_.confirmed += c.confirmed;
      t_.refused += c.refused;
      t_.evicted += c.evicted;
      t_.not_formed += c.not_formed;
      t_.far += c.far;
      t_.timed_planes += c.timed_planes;
    }
    ++t_.schedules;
    if (!ok) ++t_.bad_schedules;
    return ok;
  }

 private:
  enum class Kind { Plan, Deliver };
  struct Event {
    TimeNs time;
    std::uint64_t seq;
    Kind kind;
    int robot;        // planner, or receiver
    std::size_t msg;  // index into messages_
    bool operator>(const Event& o) const { return time != o.time ? time > o.time : seq > o.seq; }
  };

  void push(TimeNs time, Kind kind, int robot, std::size_t msg = 0) { queue_.push({time, seq_++, kind, robot, msg}); }

  void setup() {
    n_ = static_cast<int>(rng_.uniform_int(2, 4));
    params_.rate_hz = rng_.bernoulli(0.8) ? 20.0 : 40.0;
    params_.max_held_per_teammate = static_cast<int>(rng_.uniform_int(2, 8));
    params_.plan_history = static_cast<int>(rng_.uniform_int(1, 8));
    // Half of the schedules with one-plane DSHTs for plans far enough apart (a stream of its own,
    // so the rest of the schedule is drawn as without).
    params_.far_gap_m = far_rng_.bernoulli(0.5) ? far_rng_.uniform(0.02, 1.0) : 0.0;
    drop_p_ = rng_.uniform(0.0, 0.9);
    dup_p_ = rng_.uniform(0.0, 0.3);
    resend_p_ = rng_.uniform(0.0, 1.0);
    max_delay_ns_ = rng_.uniform_int(0, 1000) * kMs;
    aggressive_p_ = rng_.uniform(0.0, 0.8);
    horizon_ns_ = rng_.uniform_int(300, 1500) * kMs;
    std::vector<TeamMember<double, DIM>> team;
    while (static_cast<int>(team.size()) < n_) {
      TeamMember<double, DIM> m;
      for (unsigned k = 0; k < DIM; ++k) {
        m.start_position[k] = rng_.uniform(0.0, 1.5);
        m.half_extents[k] = rng_.uniform(0.08, 0.25);
      }
      bool clear = true;
      for (const auto& o : team) {
        const Box a(m.start_position - m.half_extents, m.start_position + m.half_extents);
        const Box b(o.start_position - o.half_extents, o.start_position + o.half_extents);
        clear &= !a.inflated(0.02).intersects(b);
      }
      if (clear) team.push_back(m);
    }
    half_.clear();
    for (const auto& m : team) half_.push_back(m.half_extents);
    agents_.clear();
    for (int r = 0; r < n_; ++r) agents_.emplace_back(params_, r, team, 0, rule_);
    messages_.clear();
    queue_ = {};
    seq_ = 0;
    last_delivered_.assign(static_cast<std::size_t>(n_ * n_), 0);
    for (int r = 0; r < n_; ++r) {
      const TimeNs period = rng_.uniform_int(40, 300) * kMs + rng_.uniform_int(0, 999);
      periods_.resize(static_cast<std::size_t>(n_));
      periods_[static_cast<std::size_t>(r)] = period;
      push(rng_.uniform_int(0, period), Kind::Plan, r);
    }
  }

  // A random piecewise-linear proposal from the current position; part of them head for a
  // teammate (to provoke conflicts).
  Curve propose(int r, TimeNs now) {
    std::vector<V> points{agents_[static_cast<std::size_t>(r)].executing().position(now)};
    std::vector<double> durations;
    const int segments = static_cast<int>(rng_.uniform_int(1, 3));
    for (int s = 0; s < segments; ++s) {
      V next = points.back();
      if (rng_.bernoulli(aggressive_p_)) {
        int other = static_cast<int>(rng_.uniform_int(0, n_ - 2));
        if (other >= r) ++other;
        const V target = agents_[static_cast<std::size_t>(other)].executing().position(now);
        next += (target - next) * rng_.uniform(0.3, 1.2);
      } else {
        for (unsigned k = 0; k < DIM; ++k) next[k] += rng_.uniform(-0.6, 0.6);
      }
      points.push_back(next);
      durations.push_back(rng_.uniform(0.1, 0.7));
    }
    return Curve::piecewise_linear(points, durations);
  }

  // The stand-in planner's acceptance: every control point of every sub-curve over every row's
  // window, shifted by the box, on the own side (independent of the agent's own check).
  static bool satisfies_rows(const Curve& c, const std::vector<TimedPlane<double, DIM>>& rows, const V& half) {
    const double duration = c.duration();
    for (const auto& row : rows) {
      const auto plane = row.plane.shifted_for_box(half);
      if (row.t0 >= duration) {
        if (plane.signed_distance(c.eval(duration)) > 0) return false;
        continue;
      }
      for (std::size_t i = 0; i < c.num_pieces(); ++i) {
        const double start = c.piece_start(i), stop = start + c.piece(i).duration();
        if (stop < row.t0) continue;
        if (start > row.t1) break;
        if (plane.max_signed_distance(c.piece(i).bounding_box()) <= 0) continue;  // the whole piece passes
        const auto sub = c.piece(i).sub_curve(std::max(row.t0, start) - start, std::min(row.t1, stop) - start);
        for (int k = 0; k < sub.control_points().cols(); ++k)
          if (plane.signed_distance(sub.control_points().col(k)) > 0) return false;
      }
    }
    return true;
  }

  void plan(int r, TimeNs now) {
    auto& agent = agents_[static_cast<std::size_t>(r)];
    ++t_.plan_attempts;
    rows_.clear();
    agent.constraints_for_new_plan(now, rows_);
    bool accepted = false;
    for (int attempt = 0; attempt < 3 && !accepted; ++attempt) {
      const Curve c = propose(r, now);
      if (!satisfies_rows(c, rows_, half_[static_cast<std::size_t>(r)])) continue;
      const PlanVerdict v = agent.on_plan_success(c, now);
      if (v != PlanVerdict::Accepted) {
        ++t_.agent_rejections;
        continue;
      }
      accepted = true;
    }
    if (accepted) ++t_.plans_accepted;
    if (!accepted) ++t_.plan_failures;
    // After a success always, after a failure sometimes: the unchanged plan with fresh listings.
    if (accepted || rng_.bernoulli(resend_p_)) {
      messages_.emplace_back();
      agent.make_broadcast(messages_.back(), now);
      const std::size_t m = messages_.size() - 1;
      for (int to = 0; to < n_; ++to) {
        if (to == r) continue;
        ++t_.sent;
        if (rng_.bernoulli(drop_p_)) {
          ++t_.dropped;
          continue;
        }
        push(now + rng_.uniform_int(0, max_delay_ns_), Kind::Deliver, to, m);
        if (rng_.bernoulli(dup_p_)) {
          ++t_.duplicated;
          push(now + rng_.uniform_int(0, max_delay_ns_), Kind::Deliver, to, m);
        }
      }
    }
    push(now + periods_[static_cast<std::size_t>(r)], Kind::Plan, r);
  }

  void deliver(const Event& ev) {
    const auto& msg = messages_[ev.msg];
    auto& last = last_delivered_[static_cast<std::size_t>(ev.robot * n_ + msg.sender)];
    if (msg.plan_id < last) ++t_.reordered;
    last = std::max(last, msg.plan_id);
    ++t_.delivered;
    agents_[static_cast<std::size_t>(ev.robot)].on_message(msg, ev.time);
  }

  // The invariant over [from, to]: a common DSHT per pair, bit-identical and flipped, both boxes
  // on their sides at samples every 5 ms (ten per 50 ms window) and at both ends, no overlap.
  bool check(TimeNs from, TimeNs to) {
    bool ok = true;
    bool counted_no_common = false;
    for (int i = 0; i < n_; ++i) {
      auto& ai = agents_[static_cast<std::size_t>(i)];
      std::uint64_t held = 0;
      for (int j = 0; j < n_; ++j)
        if (j != i) held += ai.store(j).size();
      ++t_.held_samples;
      t_.held_sum += held;
      t_.held_max = std::max<std::uint64_t>(t_.held_max, held);
      for (int j = i + 1; j < n_; ++j) {
        auto& aj = agents_[static_cast<std::size_t>(j)];
        const auto& si = ai.store(j);
        const auto& sj = aj.store(i);
        ++t_.pair_checks;
        const Dsht<double, DIM>* wi = nullptr;
        const Dsht<double, DIM>* wj = nullptr;
        DshtKey best;
        for (std::size_t e = 0; e < si.size(); ++e) {
          const auto& di = si.entry(e).dsht;
          for (std::size_t f = 0; f < sj.size(); ++f) {
            const auto& dj = sj.entry(f).dsht;
            if (dj.own_plan != di.other_plan || dj.other_plan != di.own_plan) continue;
            // Same name: the same planes seen from the two sides, bit for bit.
            EXPECT_EQ(di.first_ns, dj.first_ns);
            EXPECT_EQ(di.size(), dj.size());
            for (std::size_t k = 0; k < std::min(di.size(), dj.size()); ++k) {
              const auto fl = dj.planes[k].flipped();
              if (!(fl.normal == di.planes[k].normal) || fl.offset != di.planes[k].offset ||
                  std::signbit(fl.offset) != std::signbit(di.planes[k].offset)) {
                ADD_FAILURE() << "DSHT (" << di.own_plan << ", " << di.other_plan << ") differs between robots";
                ok = false;
                break;
              }
            }
            if (wi == nullptr || best < si.entry(e).key) {
              wi = &di;
              wj = &dj;
              best = si.entry(e).key;
            }
          }
        }
        if (wi == nullptr) {
          if (!counted_no_common) ++t_.no_common;
          counted_no_common = true;
          ok = false;
        }
        const auto& ti = ai.executing();
        const auto& tj = aj.executing();
        const V& hi = half_[static_cast<std::size_t>(i)];
        const V& hj = half_[static_cast<std::size_t>(j)];
        for (TimeNs t = from;; t = std::min(to, t + 5 * kMs)) {
          ++t_.samples;
          const V pi = ti.position(t), pj = tj.position(t);
          const Box bi(pi - hi, pi + hi), bj(pj - hj, pj + hj);
          if (bi.overlaps_interior(bj)) {
            ++t_.overlaps;
            ok = false;
          }
          if (wi != nullptr && (wi->plane_at(t).max_signed_distance(bi) > 0 || wj->plane_at(t).max_signed_distance(bj) > 0)) {
            ++t_.side_violations;
            ok = false;
          }
          if (t >= to) break;
        }
      }
    }
    return ok;
  }

  Rng rng_;
  Rng far_rng_;
  PruningRule rule_;
  Totals& t_;
  DshtParams params_;
  int n_ = 0;
  double drop_p_ = 0, dup_p_ = 0, resend_p_ = 0, aggressive_p_ = 0;
  TimeNs max_delay_ns_ = 0, horizon_ns_ = 0;
  std::vector<TimeNs> periods_;
  std::vector<V> half_;
  std::vector<Agent> agents_;
  std::vector<comm::PlanBroadcast<double, DIM>> messages_;
  std::priority_queue<Event, std::vector<Event>, std::greater<Event>> queue_;
  std::uint64_t seq_ = 0;
  std::vector<MhPlanId> last_delivered_;
  std::vector<TimedPlane<double, DIM>> rows_;
};

void print(const char* name, const Totals& t, double seconds) {
  std::printf(
      "[%s] %llu schedules, %llu events (%llu plan attempts: %llu accepted, %llu failed, %llu agent "
      "rejections), messages %llu sent / %llu dropped / %llu delivered (%llu duplicates queued, %llu "
      "re-ordered), %llu pair checks, %llu samples; violations: no common DSHT after %llu events, %llu "
      "side, %llu overlap samples, %llu bad schedules; agents: %llu pruned, %llu released, %llu adopted, %llu confirmed, "
      "%llu refused, %llu evicted, %llu not formed, %llu one-plane, %llu TimedPlanes; held per robot mean %.2f max %llu; "
      "%.2f s\n",
      name, (unsigned long long)t.schedules, (unsigned long long)t.events, (unsigned long long)t.plan_attempts,
      (unsigned long long)t.plans_accepted, (unsigned long long)t.plan_failures,
      (unsigned long long)t.agent_rejections, (unsigned long long)t.sent, (unsigned long long)t.dropped,
      (unsigned long long)t.delivered, (unsigned long long)t.duplicated, (unsigned long long)t.reordered,
      (unsigned long long)t.pair_checks, (unsigned long long)t.samples, (unsigned long long)t.no_common,
      (unsigned long long)t.side_violations, (unsigned long long)t.overlaps, (unsigned long long)t.bad_schedules,
      (unsigned long long)t.pruned, (unsigned long long)t.released, (unsigned long long)t.adopted, (unsigned long long)t.confirmed,
      (unsigned long long)t.refused, (unsigned long long)t.evicted, (unsigned long long)t.not_formed,
      (unsigned long long)t.far, (unsigned long long)t.timed_planes, t.held_samples ? double(t.held_sum) / double(t.held_samples) : 0.0,
      (unsigned long long)t.held_max, seconds);
}

TEST(DshtInvariant, HoldsUnderRandomSchedulesAndMessageFates) {
  const Rng master(20240801);
  Totals totals;
  const auto t0 = std::chrono::steady_clock::now();
#if defined(MRNAV_DSHT_SCHEDULES)
  constexpr std::uint64_t kSchedules = MRNAV_DSHT_SCHEDULES;
#else
  constexpr std::uint64_t kSchedules = test::volume(100000, 5000);  // the Release stage shows the 10^5
#endif
  for (std::uint64_t s = 0; s < kSchedules; ++s) {
    Rng rng = master.stream("schedule", s);
    const std::uint64_t seed = rng.next_u64();
    // One schedule in ten in 3-D, the rest in 2-D (cheaper, same code).
    const bool ok = s % 10 == 9 ? ScheduleRunner<3>(seed, PruningRule::Acknowledged, totals).run()
                                : ScheduleRunner<2>(seed, PruningRule::Acknowledged, totals).run();
    if (!ok) {
      ADD_FAILURE() << "invariant violated in schedule " << s;
      break;
    }
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  print("acknowledged", totals, seconds);
  EXPECT_EQ(totals.schedules, kSchedules);
  EXPECT_EQ(totals.no_common, 0u);
  EXPECT_EQ(totals.side_violations, 0u);
  EXPECT_EQ(totals.overlaps, 0u);
  EXPECT_EQ(totals.agent_rejections, 0u);  // TimedPlanes are at least as strict as the agent's check
  EXPECT_GT(totals.pruned, 0u);
  EXPECT_GT(totals.released, 0u);
  EXPECT_GT(totals.adopted, 0u);
  EXPECT_GT(totals.reordered, 0u);
  EXPECT_GT(totals.far, 0u);
  EXPECT_GT(totals.plans_accepted, totals.schedules);
}

TEST(DshtInvariant, PruningOnReceiptAloneFails) {
  const Rng master(777);
  Totals totals;
  const auto t0 = std::chrono::steady_clock::now();
  std::uint64_t first_bad = 0;
  bool found = false;
  for (std::uint64_t s = 0; s < test::volume(20000, 2000); ++s) {
    Rng rng = master.stream("schedule", s);
    if (!ScheduleRunner<2>(rng.next_u64(), PruningRule::OnReceipt, totals).run() && !found) {
      found = true;
      first_bad = s;
    }
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  print("on-receipt", totals, seconds);
  std::printf("[on-receipt] first bad schedule %llu\n", (unsigned long long)first_bad);
  EXPECT_TRUE(found);
  EXPECT_GT(totals.no_common, 0u);
  EXPECT_GT(totals.overlaps, 0u);  // not only a broken invariant: real collisions
}

}  // namespace
}  // namespace mrnav::mh
