// MH discrete search (DREAM's spatio-temporal cost-algebraic A*, DESIGN §6.2 step 2): states are
// (lattice cell, direction, time) on a lattice anchored at the robot; actions are FORWARD (one
// step along a direction; a change of direction counts one rotation — ROTATE and FORWARD as one
// macro action), REACHGOAL (straight to the goal) and, when enabled with a time-dependent
// evaluator, WAIT (hover in the cell for one move's time: lets a moving obstacle pass). The cost
// is SearchCost (lexicographic); its probability / violation terms come from an EdgeEvaluator,
// so moving obstacles and DSHTs plug in as evaluators without the search knowing them.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <initializer_list>
#include <limits>
#include <vector>

#include "mrnav/core/box.hpp"
#include "mrnav/core/scratch.hpp"
#include "mrnav/core/status.hpp"
#include "mrnav/geometry/swept_box.hpp"
#include "mrnav/mh/cost.hpp"
#include "mrnav/mh/params.hpp"
#include "mrnav/mh/wall_distance.hpp"

namespace mrnav::mh {

/// A straight move of the robot's centre from `from` at t0 to `to` at t1 (times since the plan's start).
template <typename T, unsigned DIM>
struct SearchSegment {
  VectorDIM<T, DIM> from = VectorDIM<T, DIM>::Zero();
  VectorDIM<T, DIM> to = VectorDIM<T, DIM>::Zero();
  T t0 = T(0), t1 = T(0);
};

/// The non-additive cost terms of a path: probabilities of collision, violation counts. A path's
/// node carries an opaque annotation (e.g. the set of obstacles already hit, so that none is
/// counted twice) that the evaluator owns and interprets.
template <typename T, unsigned DIM>
class EdgeEvaluator {
 public:
  virtual ~EdgeEvaluator() = default;
  /// Starts a search; returns the start node's annotation.
  virtual std::uint32_t begin_search() = 0;
  /// `cost` holds the cost of the path up to the parent (annotation `parent`) plus the edge's
  /// additive terms; update its probability / violation terms for the edge `segment` and return
  /// the child's annotation. Terms must never decrease (A*'s order relies on it).
  virtual std::uint32_t extend(std::uint32_t parent, const SearchSegment<T, DIM>& segment, SearchCost<T>& cost) = 0;
  /// What extend_within returns for an edge the search will drop.
  static constexpr std::uint32_t kRejected = std::numeric_limits<std::uint32_t>::max();
  /// extend() for an edge that the search keeps only when its final cost is below `*bound` (when
  /// `bound` is not null) and its collision probability is at most `max_probability`. Since the
  /// terms never decrease (and lexicographic order is monotone in each term), once the terms
  /// computed so far fail that test (`cannot_be_kept`), so does the final cost: the evaluator may
  /// then stop and return kRejected (`cost` is left partly updated; the search drops it). It must
  /// return what extend() returns otherwise, and leave every answer it gives later (and the
  /// state a caller reads after the search) as extend() would. Default: extend().
  virtual std::uint32_t extend_within(std::uint32_t parent, const SearchSegment<T, DIM>& segment, SearchCost<T>& cost,
                                      const SearchCost<T>* /*bound*/, T /*max_probability*/) {
    return extend(parent, segment, cost);
  }
  /// True when extend() depends on the segment's times (moving obstacles): the search then keeps
  /// time in its state key (cells reached at different times are different states).
  virtual bool time_dependent() const { return false; }
  /// The path ends at node `annotation`: the robot holds `position` from time `t` on for ever
  /// (the reference holds its last point). Add the terms that the hold incurs (DSHT planes of
  /// later windows that the resting box crosses) to `cost`; terms must not decrease. The search
  /// calls it on every goal candidate and on partial-path candidates. Default: nothing.
  virtual void extend_hold(std::uint32_t /*annotation*/, const VectorDIM<T, DIM>& /*position*/, T /*t*/,
                           SearchCost<T>& /*cost*/) {}
};

/// True when a cost whose terms can only grow from `c` cannot end below `*bound` (when not null)
/// with a collision probability of at most `max_probability` (EdgeEvaluator::extend_within).
template <typename T>
bool cannot_be_kept(const SearchCost<T>& c, const SearchCost<T>* bound, T max_probability) {
  return c.collision_probability() > max_probability || (bound != nullptr && !(c < *bound));
}

/// Several evaluators as one: each part fills its own terms of SearchCost, in the order given,
/// and keeps its own annotation; the composite's annotation indexes a tuple of the parts'
/// annotations (a flat pool, cleared per search and reused, so nothing allocates in steady
/// state). Time dependent when any part is.
template <typename T, unsigned DIM>
class CompositeEvaluator final : public EdgeEvaluator<T, DIM> {
 public:
  static constexpr std::size_t kMaxParts = 4;

  /// The parts (not owned; must outlive the use). Null entries are skipped.
  void reset(std::initializer_list<EdgeEvaluator<T, DIM>*> parts) {
    n_ = 0;
    for (auto* p : parts)
      if (p != nullptr && n_ < kMaxParts) parts_[n_++] = p;
  }
  std::size_t num_parts() const { return n_; }

  /// Frees the per-search buffers above the cap (core/scratch.hpp); the parts are not visited.
  void release_scratch(ScratchRelease& r) { r(pool_); }

  std::uint32_t begin_search() override {
    pool_.clear();
    for (std::size_t k = 0; k < n_; ++k) pool_.push_back(parts_[k]->begin_search());
    return 0;
  }

  std::uint32_t extend(std::uint32_t parent, const SearchSegment<T, DIM>& s, SearchCost<T>& cost) override {
    const std::size_t base = static_cast<std::size_t>(parent) * n_;
    std::uint32_t a[kMaxParts];
    for (std::size_t k = 0; k < n_; ++k) a[k] = parts_[k]->extend(pool_[base + k], s, cost);
    return push_tuple(a);
  }

  /// Each part in turn gets the bound, and decides what it may skip. Once one rejects, the parts
  /// after it are still called (their state must stay as extend() leaves it), with a probability
  /// bound below 0 that no cost meets: each may skip whatever only shapes the edge's cost.
  std::uint32_t extend_within(std::uint32_t parent, const SearchSegment<T, DIM>& s, SearchCost<T>& cost,
                              const SearchCost<T>* bound, T max_probability) override {
    const std::size_t base = static_cast<std::size_t>(parent) * n_;
    std::uint32_t a[kMaxParts];
    bool rejected = false;
    for (std::size_t k = 0; k < n_; ++k) {
      a[k] = rejected ? parts_[k]->extend_within(pool_[base + k], s, cost, nullptr, T(-1))
                      : parts_[k]->extend_within(pool_[base + k], s, cost, bound, max_probability);
      rejected = rejected || a[k] == this->kRejected;
    }
    return rejected ? this->kRejected : push_tuple(a);
  }

  bool time_dependent() const override {
    for (std::size_t k = 0; k < n_; ++k)
      if (parts_[k]->time_dependent()) return true;
    return false;
  }

  void extend_hold(std::uint32_t annotation, const VectorDIM<T, DIM>& position, T t, SearchCost<T>& cost) override {
    const std::size_t base = static_cast<std::size_t>(annotation) * n_;
    for (std::size_t k = 0; k < n_; ++k) parts_[k]->extend_hold(pool_[base + k], position, t, cost);
  }

 private:
  std::uint32_t push_tuple(const std::uint32_t* a) {
    const std::uint32_t id = static_cast<std::uint32_t>(pool_.size() / (n_ > 0 ? n_ : 1));
    for (std::size_t k = 0; k < n_; ++k) pool_.push_back(a[k]);
    return n_ > 0 ? id : 0;
  }

  EdgeEvaluator<T, DIM>* parts_[kMaxParts] = {};
  std::size_t n_ = 0;
  std::vector<std::uint32_t> pool_;
};

/// Static obstacles with existence probabilities: a segment hits an obstacle when the robot's box
/// swept along it (the box around the robot's boxes at both ends, DREAM/RLSS) touches the
/// obstacle's box; the path's static probability is 1 - Π(1 - p_o) over the distinct obstacles
/// it hits (the annotation is the hit set, a persistent list shared between nodes).
template <typename T, unsigned DIM>
class StaticObstacleEvaluator final : public EdgeEvaluator<T, DIM> {
 public:
  using Vector = VectorDIM<T, DIM>;
  using Box = AlignedBox<T, DIM>;

  /// The obstacles (the view must stay valid while the evaluator is used) and the robot box.
  void reset(View<PlanningObstacle<T, DIM>> obstacles, const Vector& half_extents) {
    obstacles_ = obstacles;
    shape_ = Box(-half_extents, half_extents);
    local_valid_ = false;
  }

  std::uint32_t begin_search() override {
    pool_.clear();
    local_valid_ = false;
    return 0;
  }

  std::uint32_t extend(std::uint32_t parent, const SearchSegment<T, DIM>& s, SearchCost<T>& cost) override {
    const Box swept = swept_box<T, DIM>(shape_, s.from, s.to);
    T p = cost.static_probability;
    std::uint32_t list = parent;
    auto visit = [&](std::uint32_t i) {
      const auto& o = obstacles_[i];
      if (!(o.probability > T(0)) || !boxes_touch(swept, o.box) || contains(list, i)) return;
      p = combine_probability(p, o.probability);
      if (p < T(1)) {  // at 1 nothing more can change: stop recording
        pool_.push_back({i, list});
        list = static_cast<std::uint32_t>(pool_.size());
      }
    };
    // Short edges from the same point (the FORWARD moves of one expanded node) share the list of
    // obstacles near that point: a subset in the same ascending order, so the result is the same.
    const bool local = local_radius_ > T(0) && (s.to - s.from).squaredNorm() <= local_radius_ * local_radius_ * (T(1) + T(1e-9));
    if (local) {
      if (!local_valid_ || s.from != local_from_) {
        local_valid_ = true;
        local_from_ = s.from;
        local_.clear();
        const Box area = Box(s.from - shape_.max, s.from + shape_.max).inflated(local_radius_ * (T(1) + T(1e-9)));
        for (std::uint32_t i = 0; i < obstacles_.size; ++i)
          if (obstacles_[i].probability > T(0) && boxes_touch(area, obstacles_[i].box)) local_.push_back(i);
      }
      for (std::size_t j = 0; j < local_.size() && p < T(1); ++j) visit(local_[j]);
    } else {
      for (std::uint32_t i = 0; i < obstacles_.size && p < T(1); ++i) visit(i);
    }
    cost.static_probability = p;
    return list;
  }

  /// Edges no longer than this (the search's FORWARD moves) are checked against the obstacles
  /// near their start only (a list shared by the edges of one expanded node). 0: off.
  void set_local_radius(T radius_m) {
    local_radius_ = radius_m;
    local_valid_ = false;
  }

  /// The robot's swept box from `from` to `to`.
  Box swept(const Vector& from, const Vector& to) const { return swept_box<T, DIM>(shape_, from, to); }

  /// Indices of the obstacles (with p > 0) that the robot's box swept from `from` to `to`
  /// touches, ascending.
  void hits(const Vector& from, const Vector& to, std::vector<std::uint32_t>& out) const {
    out.clear();
    const Box s = swept(from, to);
    for (std::uint32_t i = 0; i < obstacles_.size; ++i)
      if (obstacles_[i].probability > T(0) && boxes_touch(s, obstacles_[i].box)) out.push_back(i);
  }

  View<PlanningObstacle<T, DIM>> obstacles() const { return obstacles_; }

  /// Frees the per-search buffers above the cap (core/scratch.hpp; begin_search() refills them).
  void release_scratch(ScratchRelease& r) {
    r.all(pool_, local_);
    local_valid_ = false;
  }

 private:
  struct Cell {
    std::uint32_t obstacle;
    std::uint32_t next;  ///< 0: end of list, else index + 1 into pool_
  };
  bool contains(std::uint32_t list, std::uint32_t obstacle) const {
    while (list != 0) {
      const Cell& c = pool_[list - 1];
      if (c.obstacle == obstacle) return true;
      list = c.next;
    }
    return false;
  }

  View<PlanningObstacle<T, DIM>> obstacles_;
  Box shape_;
  std::vector<Cell> pool_;
  T local_radius_ = T(0);
  bool local_valid_ = false;
  Vector local_from_ = Vector::Zero();
  std::vector<std::uint32_t> local_;
};

enum class SearchAction : std::uint8_t { Start, Forward, ReachGoal, Wait };

/// One vertex of the found path: where the robot's centre is, when, and how it got there.
template <typename T, unsigned DIM>
struct SearchWaypoint {
  VectorDIM<T, DIM> position = VectorDIM<T, DIM>::Zero();
  T time = T(0);
  int direction = -1;  ///< index of the lattice direction of the move (-1: start / reach-goal; a wait keeps its parent's)
  SearchAction action = SearchAction::Start;
};

template <typename T, unsigned DIM>
struct SearchRequest {
  VectorDIM<T, DIM> start = VectorDIM<T, DIM>::Zero();  ///< robot centre at t = 0 (lattice origin) [m]
  VectorDIM<T, DIM> goal = VectorDIM<T, DIM>::Zero();   ///< [m]
  AlignedBox<T, DIM> bounds;  ///< lattice points must lie in this box (the start need not)
  T step = T(0.5);            ///< lattice step [m], > 0
  T speed = T(1);             ///< speed of every move [m/s], > 0
  bool planar = false;        ///< DIM 3: no moves along the last axis
  /// DIM 3, not planar: moves along the last axis only straight up or down (the 8 horizontal
  /// directions and 2 vertical ones instead of 26), a cheaper 3-D search (the vertical escape)
  bool vertical_axis_only = false;
  int max_expansions = 1000;  ///< budget, >= 1
  T time_resolution_s = T(0.1);  ///< time bucket of the state key when the evaluator is time dependent [s]
  bool partial = false;       ///< on failure, also return the path to the best expanded node (see SearchResult::partial)
  /// Partial paths are ranked by their distance to this point instead of the goal (when set).
  bool use_partial_target = false;
  VectorDIM<T, DIM> partial_target = VectorDIM<T, DIM>::Zero();
  /// When set, partial paths are ranked by this distance around the static obstacles instead of
  /// the straight-line one (built for this request's lattice, towards partial_target when that is
  /// used, else the goal; not owned).
  const WallDistance<T, DIM>* partial_distance = nullptr;
  /// Nodes whose collision probability (SearchCost::collision_probability) exceeds this are
  /// dropped: probabilities never decrease along a path, so none of their descendants could be
  /// accepted either. 1 keeps every node.
  T max_collision_probability = T(1);
  /// WAIT action (only when the evaluator is time dependent): the robot hovers in its cell for
  /// wait_s and keeps its direction (no rotation). It costs the distance that flying at `speed`
  /// would cover in that time, so that waiting is never free (a chain of waits cannot starve
  /// the search) and is chosen only when it lowers a probability / violation term or is no
  /// dearer than a detour of the same duration.
  bool wait = false;
  T wait_s = T(0);  ///< [s]; <= 0: one axis move's time, step / speed
};

template <typename T, unsigned DIM>
struct SearchResult {
  Status status = Status::Skipped;  ///< Ok, NoPath (open list empty), IterationLimit, InvalidInput
  SearchCost<T> cost;               ///< of the returned path (Ok)
  std::vector<SearchWaypoint<T, DIM>> waypoints;  ///< start first, goal last (Ok)
  std::size_t expansions = 0;
  std::size_t generated = 0;
  /// Failed searches with SearchRequest::partial: `waypoints` / `cost` hold the path to the
  /// expanded node that is best by (probability and violation terms, distance to the goal,
  /// cost) — the farthest safe progress towards the goal. Empty when that node is the start.
  bool partial = false;
  double partial_distance_to_goal = 0;  ///< of the partial path's end [m] (to partial_target when used)
  /// The probability and violation terms of the returned path including the hold at its end
  /// (EdgeEvaluator::extend_hold; `cost` of a goal path already includes it, a partial path's
  /// `cost` does not); the additive terms are `cost`'s.
  SearchCost<T> held_cost;
};

/// A* over (cell, direction[, time]) with FORWARD / REACHGOAL moves. Scratch (nodes, heap, hash
/// table) is kept between searches, so nothing allocates after warm-up for budgets seen before.
template <typename T, unsigned DIM>
class SpatioTemporalSearch {
 public:
  using Vector = VectorDIM<T, DIM>;
  using Cell = Eigen::Matrix<int, static_cast<int>(DIM), 1>;

  /// Runs the search; the result's probabilities come from `evaluator`. The search stops at the
  /// first goal node popped (optimal for the lexicographic cost on this lattice), after
  /// max_expansions expansions (IterationLimit), or when the open list is empty (NoPath).
  Status search(const SearchRequest<T, DIM>& rq, EdgeEvaluator<T, DIM>& evaluator, SearchResult<T, DIM>& out) {
    clear(out);
    if (!(rq.step > T(0)) || !(rq.speed > T(0)) || rq.max_expansions < 1 || !rq.start.allFinite() ||
        !rq.goal.allFinite() || rq.bounds.is_empty()) {
      return out.status = Status::InvalidInput;
    }
    Run run = prepare(rq, evaluator);
    add_root(rq, evaluator);
    Status status = Status::NoPath;
    while (!heap_.empty()) {
      std::pop_heap(heap_.begin(), heap_.end(), HeapGreater{});
      const std::int32_t id = heap_.back().node;
      heap_.pop_back();
      Node& n = nodes_[static_cast<std::size_t>(id)];
      if (n.closed) continue;
      if (n.action == SearchAction::ReachGoal) {
        if (id != run.best_goal) continue;  // superseded by a cheaper goal node
        status = Status::Ok;
        break;
      }
      if (table_find(n.key) != id) continue;  // stale entry
      if (out.expansions >= static_cast<std::size_t>(rq.max_expansions)) {
        status = Status::IterationLimit;
        break;
      }
      n.closed = true;
      ++out.expansions;
      expand(id, rq, evaluator, run, out);
    }
    return finish(rq, status, run, out);
  }

  /// Number of lattice directions of the last search (3^DIM - 1, or 8 when planar in 3-D).
  std::size_t num_directions() const { return dirs_.size(); }

  /// Frees the node and open-list buffers above the cap (core/scratch.hpp; search() empties them
  /// before use). The state table is sized by the budget, not by the search, and stays.
  void release_scratch(ScratchRelease& r) { r.all(nodes_, heap_); }
  /// Offset (in lattice steps) of direction d of the last search.
  const Cell& direction(std::size_t d) const { return dirs_[d]; }

 private:
  struct Node {
    Cell cell = Cell::Zero();
    SearchCost<T> g;
    T time = T(0);
    std::uint64_t key = 0;
    std::int32_t parent = -1;
    std::uint32_t annotation = 0;
    std::int16_t dir = -1;
    SearchAction action = SearchAction::Start;
    bool closed = false;
  };
  struct HeapEntry {
    SearchCost<T> f;
    std::int32_t node;
  };
  struct HeapGreater {  // min-heap on f, ties by creation order
    bool operator()(const HeapEntry& a, const HeapEntry& b) const {
      if (a.f < b.f) return false;
      if (b.f < a.f) return true;
      return a.node > b.node;
    }
  };
  struct Slot {
    std::uint64_t key = 0;
    std::int32_t node = -1;
    std::uint32_t stamp = 0;
  };

  // The constants of one search and the best goal and partial-path nodes found so far.
  struct Run {
    std::size_t max_nodes = 0;  // node budget
    T inv_speed = T(1);
    bool waits = false;         // WAIT moves are generated
    T wait_s = T(0);
    std::int64_t wait_nm = 0, wait_ns = 0;  // a wait's cost terms
    std::int32_t best_goal = -1;
    std::int32_t best_partial = -1;
    SearchCost<T> best_partial_key;  // its ranking key (SearchRequest::partial)
  };

  static void clear(SearchResult<T, DIM>& out) {
    out.status = Status::Skipped;
    out.waypoints.clear();
    out.expansions = 0;
    out.generated = 0;
    out.cost = SearchCost<T>{};
    out.partial = false;
    out.partial_distance_to_goal = 0;
    out.held_cost = SearchCost<T>{};
  }

  // Lattice, directions, state table and node budget for request rq; empties the nodes and the
  // open list.
  Run prepare(const SearchRequest<T, DIM>& rq, const EdgeEvaluator<T, DIM>& evaluator) {
    setup_directions(rq.planar, rq.vertical_axis_only);
    setup_lattice(rq);
    time_dependent_ = evaluator.time_dependent();
    time_resolution_ = rq.time_resolution_s > T(0) ? rq.time_resolution_s : T(0.1);
    Run run;
    run.waits = rq.wait && time_dependent_;
    run.max_nodes = static_cast<std::size_t>(rq.max_expansions) * (dirs_.size() + (run.waits ? 2 : 1)) + 2;
    // Distinct keys: at most the lattice's states (cells reachable x directions) unless time is in the key.
    std::size_t states = dirs_.size() + 1;
    for (unsigned k = 0; k < DIM; ++k)
      if (!(rq.planar && DIM == 3 && k == DIM - 1)) states = std::min<std::size_t>(states * span_[k], run.max_nodes);
    prepare_table(time_dependent_ ? run.max_nodes : std::min(run.max_nodes, states));
    nodes_.clear();
    heap_.clear();
    run.inv_speed = T(1) / rq.speed;
    run.wait_s = rq.wait_s > T(0) ? rq.wait_s : rq.step * run.inv_speed;
    run.wait_nm = to_nanometres(static_cast<double>(run.wait_s * rq.speed));
    run.wait_ns = to_nanoseconds(static_cast<double>(run.wait_s));
    return run;
  }

  void add_root(const SearchRequest<T, DIM>& rq, EdgeEvaluator<T, DIM>& evaluator) {
    Node root;
    root.cell = Cell::Zero();
    root.dir = -1;
    root.action = SearchAction::Start;
    root.time = T(0);
    root.annotation = evaluator.begin_search();
    root.key = key_of(root.cell, -1, T(0));
    nodes_.push_back(root);
    table_insert(root.key, 0);
    push(0, rq);
  }

  // The children of node id (just closed): REACHGOAL, WAIT (when on) and FORWARD along every
  // direction; and, for partial paths, whether it is the best node so far.
  void expand(std::int32_t id, const SearchRequest<T, DIM>& rq, EdgeEvaluator<T, DIM>& evaluator, Run& run,
              SearchResult<T, DIM>& out) {
    const Node n = nodes_[static_cast<std::size_t>(id)];  // a copy: nodes_ may reallocate below
    const Vector p = position(n.cell);
    if (rq.partial) note_partial(id, n, p, rq, evaluator, run);
    reach_goal(id, n, p, rq, evaluator, run, out);
    // WAIT in the cell (same direction, so no rotation; the time advances by wait_s)
    if (run.waits) {
      SearchCost<T> c = n.g;
      c.distance_nm += run.wait_nm;
      c.duration_ns += run.wait_ns;
      try_child(n.cell, n.dir, SearchAction::Wait, SearchSegment<T, DIM>{p, p, n.time, n.time + run.wait_s}, c,
                n.annotation, id, run.max_nodes, rq, evaluator, out);
    }
    // FORWARD along every direction (a change of direction is one rotation)
    for (std::size_t d = 0; d < dirs_.size(); ++d) {
      const Cell nc = n.cell + dirs_[d];
      if (!in_lattice(nc)) continue;
      const Vector np = position(nc);
      if (!rq.bounds.contains(np)) continue;
      SearchCost<T> c = n.g;
      c.distance_nm += lengths_nm_[d];
      const T t1 = n.time + lengths_[d] * run.inv_speed;
      c.duration_ns += to_nanoseconds(static_cast<double>(lengths_[d] * run.inv_speed));
      if (n.dir >= 0 && n.dir != static_cast<int>(d)) c.rotations += 1;
      try_child(nc, static_cast<int>(d), SearchAction::Forward, SearchSegment<T, DIM>{p, np, n.time, t1}, c,
                n.annotation, id, run.max_nodes, rq, evaluator, out);
    }
  }

  // Ranking of partial paths: probability / violation terms, then distance to the goal.
  void note_partial(std::int32_t id, const Node& n, const Vector& p, const SearchRequest<T, DIM>& rq,
                    EdgeEvaluator<T, DIM>& evaluator, Run& run) const {
    SearchCost<T> key = n.g;
    const T to_go = rq.partial_distance != nullptr ? (*rq.partial_distance)(p)
                    : rq.use_partial_target        ? (rq.partial_target - p).norm()
                                                   : (rq.goal - p).norm();
    key.distance_nm = to_nanometres(static_cast<double>(to_go));
    key.duration_ns = n.g.distance_nm;
    key.rotations = n.g.rotations;
    // The hold after the path's end only adds to the terms (computed when it can matter).
    if (run.best_partial < 0 || key < run.best_partial_key) evaluator.extend_hold(n.annotation, p, n.time, key);
    if (run.best_partial < 0 || key < run.best_partial_key) {
      run.best_partial = id;
      run.best_partial_key = key;
    }
  }

  // REACHGOAL from node id: kept as the new best goal node when it beats the one so far.
  void reach_goal(std::int32_t id, const Node& n, const Vector& p, const SearchRequest<T, DIM>& rq,
                  EdgeEvaluator<T, DIM>& evaluator, Run& run, SearchResult<T, DIM>& out) {
    const Vector delta = rq.goal - p;
    const T len = delta.norm();
    SearchCost<T> c = n.g;
    c.distance_nm += to_nanometres(static_cast<double>(len));
    c.duration_ns += to_nanoseconds(static_cast<double>(len * run.inv_speed));
    if (n.dir >= 0 && len > T(0) && !(delta.dot(units_[static_cast<std::size_t>(n.dir)]) >= len * (T(1) - T(1e-12))))
      c.rotations += 1;
    auto beats_best = [&]() { return run.best_goal < 0 || c < nodes_[static_cast<std::size_t>(run.best_goal)].g; };
    if (!beats_best()) return;
    SearchSegment<T, DIM> s{p, rq.goal, n.time, n.time + len * run.inv_speed};
    // (Kept only below the best goal node so far and within the probability bound.)
    const SearchCost<T>* bound = run.best_goal < 0 ? nullptr : &nodes_[static_cast<std::size_t>(run.best_goal)].g;
    const std::uint32_t a = evaluator.extend_within(n.annotation, s, c, bound, rq.max_collision_probability);
    if (a == EdgeEvaluator<T, DIM>::kRejected) return;
    // The reference rests at the goal (the hold only adds: skipped when already beaten).
    if (beats_best()) evaluator.extend_hold(a, rq.goal, s.t1, c);
    if (!beats_best() || c.collision_probability() > rq.max_collision_probability) return;
    Node gn;
    gn.cell = n.cell;
    gn.dir = -1;
    gn.action = SearchAction::ReachGoal;
    gn.time = s.t1;
    gn.g = c;
    gn.annotation = a;
    gn.parent = id;
    run.best_goal = static_cast<std::int32_t>(nodes_.size());
    nodes_.push_back(gn);
    ++out.generated;
    heap_.push_back({c, run.best_goal});
    std::push_heap(heap_.begin(), heap_.end(), HeapGreater{});
  }

  // The result for the search's status: the path to the best goal node, or (partial requests)
  // to the best partial node, start first.
  Status finish(const SearchRequest<T, DIM>& rq, Status status, const Run& run, SearchResult<T, DIM>& out) {
    out.status = status;
    std::int32_t last = run.best_goal;
    if (status != Status::Ok) {
      if (!rq.partial || run.best_partial <= 0) return status;  // node 0 is the start: no progress
      out.partial = true;
      out.partial_distance_to_goal = run.best_partial_key.distance_m();
      last = run.best_partial;
    }
    out.cost = nodes_[static_cast<std::size_t>(last)].g;
    out.held_cost = out.cost;
    if (out.partial) {
      out.held_cost.dynamic_probability = run.best_partial_key.dynamic_probability;
      out.held_cost.static_probability = run.best_partial_key.static_probability;
      out.held_cost.dsht_violations = run.best_partial_key.dsht_violations;
    }
    for (std::int32_t id = last; id >= 0; id = nodes_[static_cast<std::size_t>(id)].parent) {
      const Node& n = nodes_[static_cast<std::size_t>(id)];
      SearchWaypoint<T, DIM> w;
      w.position = n.action == SearchAction::ReachGoal ? rq.goal : position(n.cell);
      w.time = n.time;
      w.direction = n.dir;
      w.action = n.action;
      out.waypoints.push_back(w);
    }
    std::reverse(out.waypoints.begin(), out.waypoints.end());
    return status;
  }

  void setup_directions(bool planar, bool vertical_axis_only) {
    dirs_.clear();
    units_.clear();
    Cell c = Cell::Constant(-1);
    for (;;) {
      const bool zero = (c.array() == 0).all();
      bool vertical = planar && DIM == 3 && c[DIM - 1] != 0;
      if (!planar && vertical_axis_only && DIM == 3 && c[DIM - 1] != 0) {
        bool horizontal = false;
        for (unsigned k = 0; k + 1 < DIM; ++k) horizontal |= c[k] != 0;
        vertical = horizontal;  // (drops the oblique moves only)
      }
      if (!zero && !vertical) {
        dirs_.push_back(c);
        units_.push_back(c.template cast<T>().normalized());
      }
      unsigned k = 0;
      while (k < DIM && c[k] == 1) c[k++] = -1;
      if (k == DIM) break;
      ++c[k];
    }
  }

  void setup_lattice(const SearchRequest<T, DIM>& rq) {
    step_ = rq.step;
    origin_ = rq.start;
    lengths_.clear();
    lengths_nm_.clear();
    for (const auto& d : dirs_) {
      const T len = d.template cast<T>().norm() * step_;
      lengths_.push_back(len);
      lengths_nm_.push_back(to_nanometres(static_cast<double>(len)));
    }
    for (unsigned k = 0; k < DIM; ++k) {
      const T lo = std::ceil((rq.bounds.min[k] - rq.start[k]) / step_);
      const T hi = std::floor((rq.bounds.max[k] - rq.start[k]) / step_);
      // Bounded lattice (keys must fit); the start cell 0 is always inside.
      lo_[k] = static_cast<int>(std::max(T(-100000), std::min(lo, T(0))));
      hi_[k] = static_cast<int>(std::min(T(100000), std::max(hi, T(0))));
      span_[k] = static_cast<std::uint64_t>(hi_[k] - lo_[k] + 1);
    }
  }

  bool in_lattice(const Cell& c) const {
    for (unsigned k = 0; k < DIM; ++k)
      if (c[k] < lo_[k] || c[k] > hi_[k]) return false;
    return true;
  }
  Vector position(const Cell& c) const { return origin_ + step_ * c.template cast<T>(); }

  std::uint64_t key_of(const Cell& c, int dir, T time) const {
    std::uint64_t idx = 0;
    for (int k = static_cast<int>(DIM) - 1; k >= 0; --k)
      idx = idx * span_[static_cast<unsigned>(k)] + static_cast<std::uint64_t>(c[k] - lo_[static_cast<unsigned>(k)]);
    idx = idx * (dirs_.size() + 1) + static_cast<std::uint64_t>(dir + 1);
    if (time_dependent_) idx = (idx << 24) | (static_cast<std::uint64_t>(round_to_int64(time / time_resolution_)) & 0xFFFFFFu);
    return idx;
  }

  // Adds the child (cell, dir, action) that segment s reaches, with cost c before the evaluator's
  // terms (a lower bound: the evaluator only adds). Nothing is added when a node of the same key is
  // closed or no costlier (checked before and after the evaluator), when the node budget is spent,
  // or when the collision probability exceeds the request's bound.
  void try_child(const Cell& cell, int dir, SearchAction action, const SearchSegment<T, DIM>& s, SearchCost<T> c,
                 std::uint32_t annotation, std::int32_t parent, std::size_t max_nodes,
                 const SearchRequest<T, DIM>& rq, EdgeEvaluator<T, DIM>& evaluator, SearchResult<T, DIM>& out) {
    const std::uint64_t key = key_of(cell, dir, s.t1);
    const std::int32_t existing = table_find(key);
    const Node* other = existing >= 0 ? &nodes_[static_cast<std::size_t>(existing)] : nullptr;
    if (other != nullptr && (other->closed || other->g <= c)) return;
    if (nodes_.size() >= max_nodes) return;
    // (Kept only below the node of the same key, when there is one, and within the bound.)
    const std::uint32_t a =
        evaluator.extend_within(annotation, s, c, other != nullptr ? &other->g : nullptr, rq.max_collision_probability);
    if (a == EdgeEvaluator<T, DIM>::kRejected) return;
    if (c.collision_probability() > rq.max_collision_probability) return;
    if (other != nullptr && other->g <= c) return;
    Node child;
    child.cell = cell;
    child.dir = static_cast<std::int16_t>(dir);
    child.action = action;
    child.time = s.t1;
    child.g = c;
    child.annotation = a;
    child.parent = parent;
    child.key = key;
    const std::int32_t cid = static_cast<std::int32_t>(nodes_.size());
    nodes_.push_back(child);  // (other is not used after this: nodes_ may reallocate)
    table_insert(key, cid);
    ++out.generated;
    push(cid, rq);
  }

  void push(std::int32_t id, const SearchRequest<T, DIM>& rq) {
    const Node& n = nodes_[static_cast<std::size_t>(id)];
    const T h = (rq.goal - position(n.cell)).norm();
    // Floors keep the heuristic admissible despite the rounding of each edge.
    const std::int64_t h_nm = std::max<std::int64_t>(0, static_cast<std::int64_t>(std::floor(static_cast<double>(h) * 1e9)) - 1);
    const std::int64_t h_ns = std::max<std::int64_t>(0, static_cast<std::int64_t>(std::floor(static_cast<double>(h / rq.speed) * 1e9)) - 1);
    heap_.push_back({with_heuristic(n.g, h_nm, h_ns), id});
    std::push_heap(heap_.begin(), heap_.end(), HeapGreater{});
  }

  // Open addressing, linear probing; a generation stamp empties the table in O(1).
  void prepare_table(std::size_t max_nodes) {
    std::size_t cap = 1024;
    while (cap < 2 * max_nodes) cap <<= 1;
    if (table_.size() < cap) {
      table_.assign(cap, Slot{});
      stamp_ = 0;
    }
    mask_ = table_.size() - 1;
    if (++stamp_ == 0) {  // wrapped: clear for real
      std::fill(table_.begin(), table_.end(), Slot{});
      stamp_ = 1;
    }
  }
  static std::uint64_t mix(std::uint64_t x) {
    x ^= x >> 33;
    x *= 0xff51afd7ed558ccdULL;
    x ^= x >> 33;
    return x;
  }
  std::int32_t table_find(std::uint64_t key) const {
    for (std::size_t i = mix(key) & mask_;; i = (i + 1) & mask_) {
      const Slot& s = table_[i];
      if (s.stamp != stamp_) return -1;
      if (s.key == key) return s.node;
    }
  }
  void table_insert(std::uint64_t key, std::int32_t node) {
    for (std::size_t i = mix(key) & mask_;; i = (i + 1) & mask_) {
      Slot& s = table_[i];
      if (s.stamp != stamp_ || s.key == key) {
        s.key = key;
        s.node = node;
        s.stamp = stamp_;
        return;
      }
    }
  }

  std::vector<Cell> dirs_;
  std::vector<Vector> units_;
  std::vector<T> lengths_;
  std::vector<std::int64_t> lengths_nm_;
  T step_ = T(0.5);
  Vector origin_ = Vector::Zero();
  int lo_[DIM] = {};
  int hi_[DIM] = {};
  std::uint64_t span_[DIM] = {};
  bool time_dependent_ = false;
  T time_resolution_ = T(0.1);
  std::vector<Node> nodes_;
  std::vector<HeapEntry> heap_;
  std::vector<Slot> table_;
  std::size_t mask_ = 0;
  std::uint32_t stamp_ = 0;
};

/// One piece-to-be of the trajectory: a straight move with its duration, and the obstacles its
/// swept box touches (the search could not avoid them: they get no rows).
template <typename T, unsigned DIM>
struct PathSegment {
  VectorDIM<T, DIM> from = VectorDIM<T, DIM>::Zero();
  VectorDIM<T, DIM> to = VectorDIM<T, DIM>::Zero();
  T duration = T(0);
  std::vector<std::uint32_t> hits;  ///< indices into the planner's obstacles, ascending
  /// (obstacle, hypothesis) pairs of the dynamic-obstacle evaluator this segment hits at the
  /// search's timing (indices into DynamicObstacleEvaluator::pairs(), ascending).
  std::vector<std::uint32_t> dynamic_hits;
};

/// Merges consecutive FORWARD moves of the same direction into one segment as long as the merged
/// swept box touches no obstacle that its moves did not already touch (so every segment's box
/// keeps a separating hyperplane from every obstacle its moves avoided), and turns the
/// REACHGOAL move into the last segment (dropped when it has zero length and is not alone);
/// consecutive WAIT moves become one zero-length (hover) segment with their total duration.
/// `scratch` vectors avoid allocations. Segments' hit lists are filled.
template <typename T, unsigned DIM>
void merge_segments(const std::vector<SearchWaypoint<T, DIM>>& w, const StaticObstacleEvaluator<T, DIM>& ev,
                    std::vector<PathSegment<T, DIM>>& out, std::vector<std::uint32_t>& scratch_a,
                    std::vector<std::uint32_t>& scratch_b) {
  std::size_t used = 0;
  auto next_segment = [&]() -> PathSegment<T, DIM>& {
    if (out.size() <= used) out.emplace_back();
    return out[used++];
  };
  auto subset = [](const std::vector<std::uint32_t>& a, const std::vector<std::uint32_t>& b) {
    return std::includes(b.begin(), b.end(), a.begin(), a.end());
  };
  constexpr int kWaitRun = -3;  // the last segment is a hover (WAIT moves)
  int cur_dir = -2;
  for (std::size_t i = 1; i < w.size(); ++i) {
    const auto& prev = w[i - 1];
    const auto& wp = w[i];
    const T dt = wp.time - prev.time;
    if (wp.action == SearchAction::Forward && used > 0 && wp.direction == cur_dir) {
      PathSegment<T, DIM>& s = out[used - 1];
      ev.hits(s.from, wp.position, scratch_a);  // merged
      ev.hits(prev.position, wp.position, scratch_b);  // this move
      // Union of the moves' hits so far (s.hits) and this move's.
      std::vector<std::uint32_t>& uni = scratch_b;
      for (auto h : s.hits)
        if (!std::binary_search(uni.begin(), uni.end(), h)) uni.insert(std::upper_bound(uni.begin(), uni.end(), h), h);
      if (subset(scratch_a, uni)) {
        s.to = wp.position;
        s.duration += dt;
        s.hits = scratch_a;
        continue;
      }
    }
    if (wp.action == SearchAction::ReachGoal && used > 0 && (wp.position - prev.position).squaredNorm() == T(0)) continue;
    if (wp.action == SearchAction::Wait && used > 0 && cur_dir == kWaitRun) {  // consecutive waits: one hover piece
      out[used - 1].duration += dt;
      continue;
    }
    PathSegment<T, DIM>& s = next_segment();
    s.from = prev.position;
    s.to = wp.position;
    s.duration = dt;
    ev.hits(s.from, s.to, s.hits);
    cur_dir = wp.action == SearchAction::Forward ? wp.direction : wp.action == SearchAction::Wait ? kWaitRun : -2;
  }
  out.resize(used);
}

extern template class StaticObstacleEvaluator<double, 3>;
extern template class StaticObstacleEvaluator<double, 2>;
extern template class SpatioTemporalSearch<double, 3>;
extern template class SpatioTemporalSearch<double, 2>;
extern template class CompositeEvaluator<double, 3>;
extern template class CompositeEvaluator<double, 2>;

}  // namespace mrnav::mh
