// Moving obstacles in the MH planner (DREAM, DESIGN §6.2 items 2-3; docs/mh-planner.md):
// an EdgeEvaluator that rolls every (obstacle, behaviour hypothesis) pair forward over each
// candidate edge's time window — the interaction model sees the robot moving along the edge —
// and fills SearchCost::dynamic_probability as 1 - Π_o (1 - Σ_{h hit} p_{o,h}) (the hypotheses
// of one obstacle are mutually exclusive, obstacles independent); and the TimedPlaneProvider
// that gives the optimiser, for every (piece, pair) the path avoided, a separating plane between
// the robot's swept box over the piece's window and the obstacle's swept box over that window.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "mrnav/core/box.hpp"
#include "mrnav/geometry/separator.hpp"
#include "mrnav/geometry/swept_box.hpp"
#include "mrnav/mh/bezier_qp.hpp"
#include "mrnav/mh/estimation.hpp"
#include "mrnav/mh/params.hpp"
#include "mrnav/mh/search.hpp"
#include "mrnav/mh/timed_plane.hpp"

namespace mrnav::mh {

/// Settings of the dynamic-obstacle terms: the planner's parameters of the same names (their
/// defaults are the planner's).
struct DynamicObstacleSettings {
  explicit DynamicObstacleSettings(const MediumHorizonParams& p = MediumHorizonParams{})
      : margin_m(p.dynamic_margin_m),
        min_probability(p.dynamic_min_probability),
        rollout_step_s(p.dynamic_rollout_step_s),
        interactive_max_speed_mps(p.dynamic_interactive_max_speed_mps),
        planning_radius_m(p.planning_radius_m),
        horizon_s(p.dynamic_horizon_s),
        plane_at_obstacle(p.plane_at_obstacle),
        max_window_splits(p.dynamic_max_window_splits),
        hold_s(p.dynamic_hold_s),
        goal_hold_s(p.dynamic_goal_hold_s) {}

  double margin_m;                   ///< obstacle boxes grown by this [m]
  double min_probability;            ///< hypotheses below this are ignored
  double rollout_step_s;             ///< Euler step of the predictions and resolution of the checks [s]
  double interactive_max_speed_mps;  ///< speed bound of interactive hypotheses for the reachability pruning [m/s]
  double planning_radius_m;          ///< obstacles farther than this + their reach from the robot are dropped [m]
  double horizon_s;                  ///< predictions stop (hold) after this [s]
  bool plane_at_obstacle;            ///< move planes from the bisector onto the obstacle's swept box
  int max_window_splits;             ///< a piece window that admits no plane is halved up to this many times
  double hold_s;                     ///< extend_hold: the box resting at a path's end is checked this long [s]
  double goal_hold_s;                ///< ... at the goal (set_goal) instead [s]
};

/// One (obstacle, hypothesis) pair the planner considers.
template <typename T, unsigned DIM>
struct DynamicPair {
  std::uint32_t obstacle = 0;  ///< index into the input's dynamic obstacles
  int hypothesis = 0;          ///< index into its hypotheses
  T probability = T(0);
  bool interactive = false;
  T max_speed = T(0);          ///< bound on the obstacle's speed under the hypothesis [m/s]
  int state = -1;              ///< interactive: slot in the per-node state arrays
};

/// Search evaluator for static and moving obstacles (composite: the static part is delegated to
/// a StaticObstacleEvaluator, which keeps its own annotation).
template <typename T, unsigned DIM>
class DynamicObstacleEvaluator final : public EdgeEvaluator<T, DIM> {
 public:
  using Vector = VectorDIM<T, DIM>;
  using Box = AlignedBox<T, DIM>;

  /// `statics` must outlive the use; the views too. The robot starts at `start` at t = 0.
  void reset(StaticObstacleEvaluator<T, DIM>* statics, View<PredictedObstacle<T, DIM>> obstacles,
             const Vector& start, const Vector& half_extents, const DynamicObstacleSettings& settings) {
    statics_ = statics;
    obstacles_ = obstacles;
    has_goal_ = false;
    start_ = start;
    half_ = half_extents;
    shape_ = Box(-half_extents, half_extents);
    settings_ = settings;
    dt_ = static_cast<T>(settings.rollout_step_s > 0 ? settings.rollout_step_s : 0.05);
    max_steps_ = static_cast<std::size_t>(std::ceil(static_cast<T>(settings.horizon_s) / dt_));
    pairs_.clear();
    interactive_ = 0;
    obstacles_considered_ = 0;
    for (std::uint32_t o = 0; o < obstacles.size; ++o) {
      const auto& ob = obstacles[o];
      bool any = false;
      for (int h = 0; h < ob.num_hypotheses && h < kMaxHypotheses; ++h) {
        const auto& hy = ob.hypotheses[static_cast<std::size_t>(h)];
        if (!(hy.probability >= static_cast<T>(settings.min_probability)) || !(hy.probability > T(0))) continue;
        DynamicPair<T, DIM> p;
        p.obstacle = o;
        p.hypothesis = h;
        p.probability = std::min(hy.probability, T(1));
        p.interactive = hy.model.interactive();
        p.max_speed = speed_bound(hy.model, ob.position);
        // Reachability: an obstacle that cannot come within the planning region over the
        // horizon is dropped.
        const T reach = p.max_speed * static_cast<T>(settings.horizon_s) + static_cast<T>(settings.margin_m);
        const Box region(start - Vector::Constant(static_cast<T>(settings.planning_radius_m)),
                         start + Vector::Constant(static_cast<T>(settings.planning_radius_m)));
        if (!boxes_touch(region, obstacle_box(o, ob.position).inflated(reach))) continue;
        if (p.interactive) p.state = interactive_++;
        pairs_.push_back(p);
        any = true;
      }
      obstacles_considered_ += any;
    }
    start_boxes_.clear();
    for (const auto& p : pairs_) start_boxes_.push_back(obstacle_box(p.obstacle, obstacles[p.obstacle].position));
    slots_.clear();
    for (const auto& p : pairs_)
      if (p.interactive)
        slots_.push_back({&obstacles[p.obstacle].hypotheses[static_cast<std::size_t>(p.hypothesis)].model,
                          obstacles[p.obstacle].half_extents + Vector::Constant(static_cast<T>(settings.margin_m))});
    slot_hits_.assign(slots_.size(), 0);
    pair_of_obstacle_.assign(obstacles.size, 0);
    mass_.assign(obstacles.size, T(0));
    cache_.resize(pairs_.size());
    for (auto& c : cache_) c.clear();
    buckets_.resize(pairs_.size());
    for (auto& c : buckets_) c.clear();
    steps_.resize(pairs_.size());
    for (auto& c : steps_) c.clear();
  }

  bool time_dependent() const override { return !pairs_.empty(); }
  const std::vector<DynamicPair<T, DIM>>& pairs() const { return pairs_; }
  int obstacles_considered() const { return obstacles_considered_; }
  std::size_t num_hypotheses_considered() const { return pairs_.size(); }
  View<PredictedObstacle<T, DIM>> obstacles() const { return obstacles_; }
  const DynamicObstacleSettings& settings() const { return settings_; }
  /// Edges of the current search (since begin_search) that hit a pair their path had not hit:
  /// 0 means the moving obstacles did not shape the search.
  std::size_t hit_edges() const { return hit_edges_; }

  /// Frees the buffers above the cap that reset() and begin_search() rebuild from empty: the
  /// search's node, hit and state lists, the rollout tables and their boxes (core/scratch.hpp).
  void release_scratch(ScratchRelease& r) {
    r.all(nodes_, hits_, states_, cache_, replayed_, buckets_, steps_, start_boxes_, robot_buckets_, local_pairs_);
    local_parent_ = std::numeric_limits<std::uint32_t>::max();
  }

  std::uint32_t begin_search() override {
    local_parent_ = std::numeric_limits<std::uint32_t>::max();
    hit_edges_ = 0;
    nodes_.clear();
    hits_.clear();
    states_.clear();
    Node root;
    root.statics = statics_->begin_search();
    root.hits = 0;
    root.state = 0;
    for (const auto& p : pairs_)
      if (p.interactive) states_.push_back(obstacles_[p.obstacle].position);
    nodes_.push_back(root);
    return 0;
  }

  /// Edges no longer than `radius_m` and lasting at most `duration_s` (the search's FORWARD
  /// moves) share, per parent node, the list of pairs that can come near the parent's
  /// neighbourhood in that time: each is then checked against those few pairs only. 0: off.
  void set_local_edges(T radius_m, T duration_s) {
    local_radius_ = radius_m;
    local_duration_ = duration_s;
  }

  std::uint32_t extend(std::uint32_t parent, const SearchSegment<T, DIM>& s, SearchCost<T>& cost) override {
    return extend_edge(parent, s, cost, nullptr, T(0), false);
  }

  /// extend() that stops as soon as the edge is known to be dropped, except that hit_edges() > 0
  /// (which the planner reads after the search) is decided as extend() decides it: while it is 0
  /// the pairs are checked until the first new hit.
  std::uint32_t extend_within(std::uint32_t parent, const SearchSegment<T, DIM>& s, SearchCost<T>& cost,
                              const SearchCost<T>* bound, T max_probability) override {
    return extend_edge(parent, s, cost, bound, max_probability, true);
  }

 private:
  std::uint32_t extend_edge(std::uint32_t parent, const SearchSegment<T, DIM>& s, SearchCost<T>& cost,
                            const SearchCost<T>* bound, T max_probability, bool within) {
    const Node pn = nodes_[parent];
    Node child;
    child.statics = statics_->extend(pn.statics, s, cost);
    // The static terms are final here and the dynamic one can only grow from cost's.
    bool rejected = within && cannot_be_kept(cost, bound, max_probability);
    if (rejected && hit_edges_ > 0) return this->kRejected;
    child.hits = pn.hits;
    child.state = static_cast<std::uint32_t>(states_.size());
    states_.resize(states_.size() + static_cast<std::size_t>(interactive_));
    const bool local = local_radius_ > T(0) && (s.to - s.from).norm() <= local_radius_ * (T(1) + T(1e-9)) &&
                       s.t1 - s.t0 <= local_duration_ * (T(1) + T(1e-9));
    if (local && (parent != local_parent_ || s.t0 != local_t0_)) {
      // Pairs that can touch the robot's box within local_radius_ of the parent over
      // [t0, t0 + local_duration_]; interactive ones always (their state must advance).
      local_parent_ = parent;
      local_t0_ = s.t0;
      local_pairs_.clear();
      const Box area = swept_box<T, DIM>(shape_, s.from, s.from).inflated(local_radius_);
      const StepWindow probe = step_window(s.t0, s.t0 + local_duration_);
      for (std::uint32_t k = 0; k < pairs_.size(); ++k)
        if (pairs_[k].interactive || may_touch(k, area, probe)) local_pairs_.push_back(k);
    }
    const Motion m = motion(s);
    step_interactive(m, pn.state, child.state);
    bool stop = false;  // (within: rejected, and hit_edges_ > 0)
    auto visit = [&](std::uint32_t k) {
      // (Local edges: the list already passed the coarse test over the edge's area and window.)
      const bool hit = pair_hits(k, m, local);
      if (hit && !contains(child.hits, k)) {
        ++hit_edges_;
        hits_.push_back({k, child.hits});
        child.hits = static_cast<std::uint32_t>(hits_.size());
        if (within) {
          if (!rejected) {
            SearchCost<T> c = cost;
            c.dynamic_probability = std::max(c.dynamic_probability, probability(child.hits));
            rejected = cannot_be_kept(c, bound, max_probability);
          }
          stop = rejected;
        }
      }
    };
    if (local) {
      for (std::size_t i = 0; i < local_pairs_.size() && !stop; ++i) visit(local_pairs_[i]);
    } else {
      for (std::uint32_t k = 0; k < pairs_.size() && !stop; ++k) visit(k);
    }
    if (rejected) {
      states_.resize(child.state);
      return this->kRejected;
    }
    cost.dynamic_probability = std::max(cost.dynamic_probability, probability(child.hits));
    nodes_.push_back(child);
    return static_cast<std::uint32_t>(nodes_.size() - 1);
  }

 public:

  /// The box resting at `position` from t over hold_s (DynamicObstacleSettings::hold_s): the pairs
  /// it touches that the path did not hit yet add to the dynamic probability.
  void extend_hold(std::uint32_t annotation, const Vector& position, T t, SearchCost<T>& cost) override {
    statics_->extend_hold(nodes_[annotation].statics, position, t, cost);
    const T hold = static_cast<T>(has_goal_ && position == goal_ ? settings_.goal_hold_s : settings_.hold_s);
    if (!(hold > T(0)) || pairs_.empty()) return;
    const Node n = nodes_[annotation];
    const SearchSegment<T, DIM> s{position, position, t, t + hold};
    const std::uint32_t scratch = static_cast<std::uint32_t>(states_.size());
    states_.resize(states_.size() + static_cast<std::size_t>(interactive_));
    std::uint32_t list = n.hits;
    const Motion m = motion(s);
    step_interactive(m, n.state, scratch);
    for (std::uint32_t k = 0; k < pairs_.size(); ++k) {
      if (contains(n.hits, k) || !pair_hits(k, m)) continue;
      hits_.push_back({k, list});
      list = static_cast<std::uint32_t>(hits_.size());
    }
    if (list != n.hits) cost.dynamic_probability = std::max(cost.dynamic_probability, probability(list));
    states_.resize(scratch);
  }

  /// The search's goal: extend_hold at exactly this point uses goal_hold_s.
  void set_goal(const Vector& goal) {
    goal_ = goal;
    has_goal_ = true;
  }

  /// P(collision with a moving obstacle) of the box hovering at `position` over [0, t1] (starts
  /// a new search: node annotations of earlier searches become invalid).
  T hover_probability(const Vector& position, T t1) {
    const std::uint32_t root = begin_search();
    SearchCost<T> c;
    extend(root, SearchSegment<T, DIM>{position, position, T(0), std::max(t1, T(0))}, c);
    return c.dynamic_probability;
  }

  /// Replays a path (segments with durations, from t = 0) as the search saw it: fills each
  /// segment's dynamic_hits with the pairs (indices into pairs()) it hits, and returns the
  /// path's dynamic collision probability.
  T annotate_path(std::vector<PathSegment<T, DIM>>& path) {
    std::uint32_t node = begin_search();
    T t = T(0);
    SearchCost<T> c;
    for (auto& seg : path) {
      SearchSegment<T, DIM> s{seg.from, seg.to, t, t + seg.duration};
      seg.dynamic_hits.clear();
      const Node pn = nodes_[node];
      const std::uint32_t scratch = static_cast<std::uint32_t>(states_.size());
      states_.resize(states_.size() + static_cast<std::size_t>(interactive_));
      const Motion m = motion(s);
      step_interactive(m, pn.state, scratch);
      for (std::uint32_t k = 0; k < pairs_.size(); ++k)
        if (pair_hits(k, m)) seg.dynamic_hits.push_back(k);
      node = extend(node, s, c);
      t = s.t1;
    }
    return c.dynamic_probability;
  }

  /// The obstacle of pair k's swept box over [ta, tb] (plan time), grown by the margin. For an
  /// interactive pair the robot follows `path` with the given durations (uniformly along each
  /// segment) — call replay() first with the same durations.
  Box sweep(std::uint32_t k, T ta, T tb) {
    const auto& p = pairs_[k];
    const std::vector<Vector>& traj = p.interactive ? replayed_[static_cast<std::size_t>(p.state)] : table(k, tb);
    const std::size_t last = traj.size() - 1;
    const std::size_t k0 = std::min(last, static_cast<std::size_t>(std::max(T(0), std::floor(ta / dt_))));
    const std::size_t k1 = std::min(last, static_cast<std::size_t>(std::max(T(0), std::ceil(tb / dt_))));
    Box b = Box::empty();
    for (std::size_t i = k0; i <= k1; ++i) b.extend(traj[i]);
    return obstacle_box(p.obstacle, b);
  }

  /// Rolls every interactive pair along the path at the given durations (robot uniformly along
  /// each segment), for sweep().
  void replay(const std::vector<PathSegment<T, DIM>>& path, const std::vector<double>& durations) {
    replayed_.resize(static_cast<std::size_t>(interactive_));
    if (interactive_ == 0) return;
    T total = T(0);
    for (double d : durations) total += static_cast<T>(d);
    const std::size_t steps = std::min(max_steps_, static_cast<std::size_t>(std::ceil(total / dt_)) + 1);
    for (const auto& p : pairs_) {
      if (!p.interactive) continue;
      auto& traj = replayed_[static_cast<std::size_t>(p.state)];
      traj.clear();
      Vector x = obstacles_[p.obstacle].position;
      traj.push_back(x);
      const auto& model = obstacles_[p.obstacle].hypotheses[static_cast<std::size_t>(p.hypothesis)].model;
      for (std::size_t i = 0; i < steps; ++i) {
        const T t = static_cast<T>(i) * dt_;
        Vector rp, rv;
        robot_on_path(path, durations, t, rp, rv);
        x = model.step(x, dt_, rp, rv);
        traj.push_back(x);
      }
    }
  }

 private:
  struct Node {
    std::uint32_t statics = 0;
    std::uint32_t hits = 0;   ///< persistent list of hit pairs (0: empty, else index + 1 into hits_)
    std::uint32_t state = 0;  ///< offset into states_ of the interactive pairs' positions at the node's time
  };
  struct Cell {
    std::uint32_t pair;
    std::uint32_t next;
  };

  Box obstacle_box(std::uint32_t o, const Vector& p) const {
    const Vector h = obstacles_[o].half_extents + Vector::Constant(static_cast<T>(settings_.margin_m));
    return Box(p - h, p + h);
  }
  Box obstacle_box(std::uint32_t o, const Box& centres) const {
    const Vector h = obstacles_[o].half_extents + Vector::Constant(static_cast<T>(settings_.margin_m));
    return Box(centres.min - h, centres.max + h);
  }

  T speed_bound(const BehaviorModel<T, DIM>& m, const Vector& p) const {
    T s = T(0);
    switch (m.movement.kind) {
      case MovementKind::Zero: s = T(0); break;
      case MovementKind::ConstantVelocity: s = m.movement.velocity.norm(); break;
      case MovementKind::GoalAttractive:
      case MovementKind::Rotation: s = m.movement.speed; break;
    }
    (void)p;
    if (m.interactive()) s += std::min(m.interaction.max_speed, static_cast<T>(settings_.interactive_max_speed_mps));
    return s;
  }

  bool contains(std::uint32_t list, std::uint32_t k) const {
    while (list != 0) {
      const Cell& c = hits_[list - 1];
      if (c.pair == k) return true;
      list = c.next;
    }
    return false;
  }

  // 1 - Π_o (1 - Σ_{h hit} p_{o,h}).
  T probability(std::uint32_t list) {
    touched_.clear();
    for (std::uint32_t l = list; l != 0; l = hits_[l - 1].next) {
      const auto& p = pairs_[hits_[l - 1].pair];
      if (mass_[p.obstacle] == T(0)) touched_.push_back(p.obstacle);
      mass_[p.obstacle] += p.probability;
    }
    // Obstacles in ascending order so that the product does not depend on the list's order.
    std::sort(touched_.begin(), touched_.end());
    T q = T(1);
    for (std::uint32_t o : touched_) {
      q *= T(1) - std::min(mass_[o], T(1));
      mass_[o] = T(0);
    }
    return T(1) - q;
  }

  // A time window and its bounds in rollout steps: the divisions by dt_ are done once per
  // window, not once per pair (the same expressions as before, so the same indices).
  struct StepWindow {
    T t0, t1;
    T first;  ///< floor(t0 / dt_)
    T last;   ///< ceil(t1 / dt_)
  };
  StepWindow step_window(T t0, T t1) const { return {t0, t1, std::floor(t0 / dt_), std::ceil(t1 / dt_)}; }

  // Positions of non-interactive pair k at multiples of dt_, up to step `last_step` (= ceil(t /
  // dt_) for time t; lazily extended, held after the horizon).
  const std::vector<Vector>& table_to_step(std::uint32_t k, T last_step) {
    auto& c = cache_[k];
    const std::size_t need = std::min(max_steps_, static_cast<std::size_t>(std::max(T(0), last_step))) + 1;
    if (c.size() < need) extend_table(k, need);
    return c;
  }
  const std::vector<Vector>& table(std::uint32_t k, T t) { return table_to_step(k, std::ceil(t / dt_)); }
  void extend_table(std::uint32_t k, std::size_t need) {
    auto& c = cache_[k];
    const auto& p = pairs_[k];
    const auto& model = obstacles_[p.obstacle].hypotheses[static_cast<std::size_t>(p.hypothesis)].model;
    if (c.empty()) c.push_back(obstacles_[p.obstacle].position);
    while (c.size() < need) c.push_back(model.step(c.back(), dt_));
  }

  // Grown boxes of non-interactive pair k's obstacle over the rollout steps [i, i + 1], for
  // i < n (lazily extended; the table must reach step n or end before, as in segment_hits_pair).
  const std::vector<Box>& step_boxes(std::uint32_t k, std::size_t n) {
    if (steps_[k].size() < n) extend_step_boxes(k, n);
    return steps_[k];
  }
  void extend_step_boxes(std::uint32_t k, std::size_t n) {
    auto& boxes = steps_[k];
    const auto& traj = cache_[k];
    const std::size_t last = traj.size() - 1;
    const Vector h = obstacles_[pairs_[k].obstacle].half_extents + Vector::Constant(static_cast<T>(settings_.margin_m));
    while (boxes.size() < n) {
      const std::size_t i = boxes.size();
      const Vector& a = traj[std::min(i, last)];
      const Vector& b = traj[std::min(i + 1, last)];
      boxes.push_back(Box(a.cwiseMin(b) - h, a.cwiseMax(b) + h));
    }
  }

  // Swept box (grown) of non-interactive pair k over steps [b kBucket, (b + 1) kBucket] of its
  // table (lazily computed; extends the table as far as needed).
  const Box& bucket_box(std::uint32_t k, std::size_t b) {
    if (buckets_[k].size() <= b) extend_bucket_boxes(k, b);
    return buckets_[k][b];
  }
  void extend_bucket_boxes(std::uint32_t k, std::size_t b) {
    auto& boxes = buckets_[k];
    const auto& traj = cache_[k];
    while (boxes.size() <= b) {
      const std::size_t i0 = boxes.size() * kBucket;
      table(k, static_cast<T>(i0 + kBucket) * dt_);
      const std::size_t i1 = std::min(traj.size() - 1, i0 + kBucket);
      const std::size_t j0 = std::min(i0, traj.size() - 1);
      Vector lo = traj[j0], hi = traj[j0];
      for (std::size_t i = j0 + 1; i <= i1; ++i) {
        lo = lo.cwiseMin(traj[i]);
        hi = hi.cwiseMax(traj[i]);
      }
      boxes.push_back(obstacle_box(pairs_[k].obstacle, Box(lo, hi)));
    }
  }

  // Robot's centre and velocity at time t moving uniformly along each segment of `path` with
  // `durations` (holding the last point after the end).
  static void robot_on_path(const std::vector<PathSegment<T, DIM>>& path, const std::vector<double>& durations, T t,
                            Vector& rp, Vector& rv) {
    T start = T(0);
    for (std::size_t i = 0; i < path.size(); ++i) {
      const T d = static_cast<T>(durations[i]);
      if (t < start + d || i + 1 == path.size()) {
        const T u = d > T(0) ? std::clamp((t - start) / d, T(0), T(1)) : T(1);
        rp = path[i].from + u * (path[i].to - path[i].from);
        rv = (t - start) <= d && d > T(0) ? Vector((path[i].to - path[i].from) / d) : Vector(Vector::Zero());
        return;
      }
      start += d;
    }
    rp.setZero();
    rv.setZero();
  }

  // Coarse test for non-interactive pair k: can its obstacle touch box `area` during [w.t0, w.t1]?
  bool may_touch(std::uint32_t k, const Box& area, const StepWindow& w) {
    std::size_t b0 = 0, b1 = 0;
    if (!may_reach(k, area, w, b0, b1)) return false;
    for (std::size_t bk = b0; bk <= b1; ++bk)
      if (boxes_touch(area, bucket_box(k, bk))) return true;
    return false;
  }
  // may_touch without its bucket tests: the obstacle's reach over w.t1 touches `area`, and the
  // buckets [b0, b1] covering w (those may_touch tests) are not none.
  bool may_reach(std::uint32_t k, const Box& area, const StepWindow& w, std::size_t& b0, std::size_t& b1) {
    const Box reach = start_boxes_[k].inflated(pairs_[k].max_speed * w.t1);
    if (!boxes_touch(area, reach)) return false;
    const std::vector<Vector>& traj = table_to_step(k, w.last);
    b0 = static_cast<std::size_t>(w.first) / kBucket;
    b1 = std::min(traj.size() - 1, static_cast<std::size_t>(w.last)) / kBucket;
    return b0 <= b1;
  }

  // The robot moving uniformly along a search segment: what the checks against every pair share,
  // computed once per segment.
  struct Motion {
    SearchSegment<T, DIM> s;
    T t0, t1, len;  ///< t1 = max(s.t1, s.t0)
    StepWindow raw;    ///< [s.t0, s.t1] (the coarse test's window)
    StepWindow steps;  ///< [t0, t1]
    Vector vel;
    Box all;  ///< the robot's box swept along the whole segment
    std::size_t k0, k1;  ///< the rollout steps [k0, k1) of the non-interactive pairs' tests
    /// The robot's centre at time t (clamped to [t0, t1]). Monotone in t along each axis: every
    /// operation (clamp, - t0, * vel, + from) is monotone for a fixed sign of vel's component.
    Vector at(T t) const { return len > T(0) ? Vector(s.from + (std::clamp(t, t0, t1) - t0) * vel) : s.to; }
  };
  // End of the bucket of rollout step i0, within [.., k1).
  static std::size_t bucket_end(std::size_t i0, std::size_t k1) { return std::min(k1, (i0 / kBucket + 1) * kBucket); }
  // The robot's box over rollout steps [i0, i1) of its motion (see segment_hits_pair).
  Box robot_over_steps(const Motion& m, std::size_t i0, std::size_t i1) const {
    return swept_box<T, DIM>(shape_, m.at(static_cast<T>(i0) * dt_), m.at(static_cast<T>(i1) * dt_));
  }
  // The motion along s, and robot_buckets_ for it (invalidated by the next call).
  Motion motion(const SearchSegment<T, DIM>& s) {
    Motion m;
    m.s = s;
    m.t0 = s.t0;
    m.t1 = std::max(s.t1, s.t0);
    m.raw = step_window(s.t0, s.t1);
    m.steps = s.t1 >= s.t0 ? m.raw : step_window(m.t0, m.t1);
    m.all = swept_box<T, DIM>(shape_, s.from, s.to);
    m.len = m.t1 - m.t0;
    m.vel = m.len > T(0) ? Vector((s.to - s.from) / m.len) : Vector(Vector::Zero());
    // Every pair's table ends at max_steps_ and reaches the window (table_to_step), so the steps
    // segment_hits_pair covers, min(last, first) and min(last, last step), are these for all
    // pairs; the robot's box over each bucket of them is computed once for all, when first needed.
    m.k0 = std::min(max_steps_, static_cast<std::size_t>(m.steps.first));
    m.k1 = std::min(max_steps_, static_cast<std::size_t>(m.steps.last));
    robot_buckets_.clear();
    return m;
  }
  const std::vector<Box>& robot_buckets(const Motion& m) {
    if (robot_buckets_.empty())
      for (std::size_t i0 = m.k0; i0 < m.k1; i0 = bucket_end(i0, m.k1))
        robot_buckets_.push_back(robot_over_steps(m, i0, bucket_end(i0, m.k1)));
    return robot_buckets_;
  }

  // Does the robot, moving uniformly along m.s over [t0, t1], touch pair k's obstacle? An
  // interactive pair's answer is step_interactive's for the same motion (call it first).
  bool pair_hits(std::uint32_t k, const Motion& m, bool prefiltered = false) {
    const auto& p = pairs_[k];
    if (p.interactive) return slot_hits_[static_cast<std::size_t>(p.state)] != 0;
    return segment_hits_pair(k, m, prefiltered);
  }

  // pair_hits for non-interactive pair k.
  bool segment_hits_pair(std::uint32_t k, const Motion& m, bool prefiltered) {
    const auto& p = pairs_[k];
    const T t0 = m.t0, t1 = m.t1;
    const Box& robot_all = m.all;
    // Quick rejection: the obstacle cannot have come that far, or its swept boxes over the
    // coarse buckets covering [t0, t1] miss the robot's box over the whole edge. Every test
    // below that can report a hit needs the robot's box over the whole edge to touch the
    // obstacle's box over a step in [k0, k1) (or at k0 when k0 == k1), which lies in one of
    // those buckets' boxes; so when the two windows agree (s.t1 >= s.t0), may_touch's bucket
    // tests would only repeat, more coarsely, what the per-bucket tests below decide.
    if (!prefiltered) {
      std::size_t b0 = 0, b1 = 0;
      if (m.s.t1 >= m.s.t0 ? !may_reach(k, robot_all, m.raw, b0, b1) : !may_touch(k, robot_all, m.raw)) return false;
    }
    const std::vector<Vector>& traj = table_to_step(k, m.steps.last);
    const std::size_t last = traj.size() - 1;
    const std::size_t k0 = std::min(last, static_cast<std::size_t>(m.steps.first));
    const std::size_t k1 = std::min(last, static_cast<std::size_t>(m.steps.last));
    if (k0 == k1) {  // past the horizon (held) or a zero-length window
      return boxes_touch(robot_all, obstacle_box(p.obstacle, traj[k0]));
    }
    // The steps in buckets of kBucket. The exact test of step i uses the robot's positions at
    // max(t0, i dt) and min(t1, (i + 1) dt), which Motion::at clamps to [t0, t1]: they are
    // at(i dt) and at((i + 1) dt). For the steps i of [i0, i1), these lie (per axis, at() being
    // monotone) between at(i0 dt) and at(i1 dt), so the robot's box over the bucket's steps
    // contains each step's; and bucket_box contains each step box (it bounds the same table
    // points, grown the same). boxes_touch is monotone in both boxes, so a bucket whose two
    // boxes do not touch holds no hit: skipping it gives the same answer.
    // The robot's boxes over the buckets come from robot_buckets(m) when [k0, k1) is the
    // motion's range (always, see motion()), else they are computed here.
    const std::vector<Box>* shared = k0 == m.k0 && k1 == m.k1 ? &robot_buckets(m) : nullptr;
    for (std::size_t i0 = k0, nb = 0; i0 < k1; ++nb) {
      const std::size_t i1 = bucket_end(i0, k1);
      const Box robot = shared ? (*shared)[nb] : robot_over_steps(m, i0, i1);
      if (boxes_touch(robot, bucket_box(k, i0 / kBucket))) {
        const std::vector<Box>& steps = step_boxes(k, i1);  // (only as far as needed)
        for (std::size_t i = i0; i < i1; ++i) {
          // The obstacle's (grown) box over the step against the robot's over the whole edge first.
          if (!boxes_touch(robot_all, steps[i])) continue;
          const T a = std::max(t0, static_cast<T>(i) * dt_), b = std::min(t1, static_cast<T>(i + 1) * dt_);
          if (boxes_touch(swept_box<T, DIM>(shape_, m.at(a), m.at(b)), steps[i])) return true;
        }
      }
      i0 = i1;
    }
    return false;
  }

  // Advances every interactive pair from states_[from_state + slot] to states_[to_state + slot]
  // with Euler steps of dt_ from t0, the robot moving uniformly along m.s over [t0, t1], and
  // records in slot_hits_ whether the robot's box touches the obstacle's over the motion. The
  // pairs are stepped together, one time step for all of them after the other: each pair's
  // positions and tests are the same operations on the same values as when stepped alone, the
  // robot's positions and box per step are shared, and the pairs' independent chains of
  // dependent divisions and square roots overlap.
  void step_interactive(const Motion& m, std::uint32_t from_state, std::uint32_t to_state) {
    const std::size_t n = slots_.size();
    if (n == 0) return;
    Vector* x = states_.data() + to_state;
    const Vector* x0 = states_.data() + from_state;
    for (std::size_t j = 0; j < n; ++j) x[j] = x0[j];
    const Box& robot_all = m.all;
    if (m.len <= T(0)) {
      for (std::size_t j = 0; j < n; ++j)
        slot_hits_[j] = boxes_touch(robot_all, Box(x[j] - slots_[j].grow, x[j] + slots_[j].grow));
    } else {
      std::fill(slot_hits_.begin(), slot_hits_.end(), 0);
    }
    const T t1 = m.t1;
    const T horizon = static_cast<T>(settings_.horizon_s);
    T t = m.t0;
    if (!(t < t1)) return;
    Vector rp = m.at(t);
    while (t < t1) {
      const T h = std::min(dt_, t1 - t);
      const Vector rq = m.at(t + h);
      const Box robot = swept_box<T, DIM>(shape_, rp, rq);
      const bool moving = t < horizon;
      for (std::size_t j = 0; j < n; ++j) {
        const Slot& sl = slots_[j];
        const Vector nx = moving ? sl.model->step(x[j], h, rp, m.vel) : x[j];
        if (!slot_hits_[j]) {
          Box ob = Box::empty();
          ob.extend(x[j]);
          ob.extend(nx);
          slot_hits_[j] = boxes_touch(robot, Box(ob.min - sl.grow, ob.max + sl.grow));
        }
        x[j] = nx;
      }
      t += h;
      rp = rq;
    }
  }

  StaticObstacleEvaluator<T, DIM>* statics_ = nullptr;
  View<PredictedObstacle<T, DIM>> obstacles_;
  Vector start_ = Vector::Zero(), half_ = Vector::Zero();
  Box shape_;
  DynamicObstacleSettings settings_;
  T dt_ = T(0.05);
  std::size_t max_steps_ = 200;
  std::vector<DynamicPair<T, DIM>> pairs_;
  int interactive_ = 0;
  int obstacles_considered_ = 0;
  std::size_t hit_edges_ = 0;
  Vector goal_ = Vector::Zero();
  bool has_goal_ = false;
  std::vector<Node> nodes_;
  std::vector<Cell> hits_;
  std::vector<Vector> states_;
  static constexpr std::size_t kBucket = 10;  ///< rollout steps per coarse bucket of the quick rejection
  std::vector<std::vector<Vector>> cache_, replayed_;
  std::vector<std::vector<Box>> buckets_, steps_;
  std::vector<Box> start_boxes_;  ///< per pair: the obstacle's grown box at its start position
  std::vector<Box> robot_buckets_;  ///< the last motion()'s robot boxes over its buckets of steps
  struct Slot {
    const BehaviorModel<T, DIM>* model;  ///< the interactive pair's hypothesis
    Vector grow;                         ///< its obstacle's half extents plus the margin
  };
  std::vector<Slot> slots_;               ///< per interactive pair (by DynamicPair::state)
  std::vector<unsigned char> slot_hits_;  ///< step_interactive's answers per slot
  T local_radius_ = T(0), local_duration_ = T(0), local_t0_ = T(0);
  std::uint32_t local_parent_ = std::numeric_limits<std::uint32_t>::max();
  std::vector<std::uint32_t> local_pairs_;
  std::vector<std::uint32_t> pair_of_obstacle_, touched_;
  std::vector<T> mass_;
};

/// The optimiser's windowed planes for the avoided (piece, pair)s: for each piece and pair the
/// piece's segment did not hit, the closed-form separator between the robot's box swept along
/// the segment and the obstacle's box swept over the piece's window (at the attempt's
/// durations). When these touch, the window is halved (the robot's part of the segment taken
/// uniformly in time) up to max_window_splits times; windows that still admit no plane are
/// counted in `unseparable`.
template <typename T, unsigned DIM>
class DynamicPlaneProvider final : public TimedPlaneProvider<T, DIM> {
 public:
  using Vector = VectorDIM<T, DIM>;
  using Box = AlignedBox<T, DIM>;

  void reset(DynamicObstacleEvaluator<T, DIM>* evaluator, const std::vector<PathSegment<T, DIM>>* path,
             const Vector& half_extents, T corridor_margin) {
    ev_ = evaluator;
    path_ = path;
    shape_ = Box(-half_extents, half_extents);
    corridor_ = corridor_margin;
    unseparable = 0;
    calls = 0;
  }

  void timed_planes(const std::vector<double>& durations, std::vector<TimedPlane<T, DIM>>& out) override {
    ++calls;
    if (!ev_ || !path_ || ev_->pairs().empty()) return;
    const auto& path = *path_;
    ev_->replay(path, durations);
    unseparable = 0;
    T start = T(0);
    const int splits = std::max(0, ev_->settings().max_window_splits);
    for (std::size_t i = 0; i < path.size() && i < durations.size(); ++i) {
      const auto& seg = path[i];
      const T d = static_cast<T>(durations[i]);
      Box corridor(seg.from.cwiseMin(seg.to), seg.from.cwiseMax(seg.to));
      corridor = minkowski_sum(corridor.inflated(corridor_), shape_);
      for (std::uint32_t k = 0; k < ev_->pairs().size(); ++k) {
        if (std::binary_search(seg.dynamic_hits.begin(), seg.dynamic_hits.end(), k)) continue;  // not avoided: no rows
        const Box whole = ev_->sweep(k, start, start + d);
        if (!boxes_touch(whole, corridor)) continue;  // cannot reach the piece's hull
        const std::uint32_t group = static_cast<std::uint32_t>(i) * static_cast<std::uint32_t>(ev_->pairs().size()) + k;
        add(seg, start, d, T(0), T(1), k, group, splits, out);
      }
      start += d;
    }
  }

  int unseparable = 0;  ///< windows of avoided pairs that admitted no plane at the finest split (last call)
  int calls = 0;

 private:
  // Window [u0, u1] (fractions of the piece) of the piece starting at `start` with duration d.
  void add(const PathSegment<T, DIM>& seg, T start, T d, T u0, T u1, std::uint32_t k, std::uint32_t group, int splits,
           std::vector<TimedPlane<T, DIM>>& out) {
    const T ta = start + u0 * d, tb = start + u1 * d;
    const Vector a = seg.from + u0 * (seg.to - seg.from), b = seg.from + u1 * (seg.to - seg.from);
    const Box robot = swept_box<T, DIM>(shape_, a, b);
    const Box ob = ev_->sweep(k, ta, tb);
    const auto sep = separating_hyperplane_with_margin<T, DIM>(robot, ob);
    if (!sep || boxes_touch(robot, ob)) {
      if (splits > 0) {
        const T um = (u0 + u1) / T(2);
        add(seg, start, d, u0, um, k, group, splits - 1, out);
        add(seg, start, d, um, u1, k, group, splits - 1, out);
      } else {
        ++unseparable;
      }
      return;
    }
    TimedPlane<T, DIM> tp;
    tp.plane = sep->plane;
    if (ev_->settings().plane_at_obstacle) tp.plane.offset -= sep->margin;
    tp.t0 = ta;
    tp.t1 = tb;
    tp.source = TimedPlaneSource::DynamicObstacle;
    tp.group = group;
    out.push_back(tp);
  }

  DynamicObstacleEvaluator<T, DIM>* ev_ = nullptr;
  const std::vector<PathSegment<T, DIM>>* path_ = nullptr;
  Box shape_;
  T corridor_ = T(1);
};

extern template class DynamicObstacleEvaluator<double, 3>;
extern template class DynamicObstacleEvaluator<double, 2>;
extern template class DynamicPlaneProvider<double, 3>;
extern template class DynamicPlaneProvider<double, 2>;

}  // namespace mrnav::mh
