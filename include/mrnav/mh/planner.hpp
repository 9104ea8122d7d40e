// The medium-horizon planner MH-NDM (DREAM's pipeline, DESIGN §6.2; docs/mh-planner.md): goal
// selection on the desired trajectory -> spatio-temporal A* over the static obstacles, the sensed
// teammates (boxes at their current positions, or the DSHTs held with them) and the moving
// obstacles under their behaviour hypotheses -> piecewise Bézier QP with
// per-piece and time-windowed planes (moving obstacles, DSHT rows).
// The output is the reference trajectory; on any failure the caller keeps its previous one.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <vector>

#include "mrnav/core/box.hpp"
#include "mrnav/core/fields.hpp"
#include "mrnav/core/piecewise_curve.hpp"
#include "mrnav/core/status.hpp"
#include "mrnav/mh/bezier_qp.hpp"
#include "mrnav/mh/dsht.hpp"
#include "mrnav/mh/dynamic_obstacles.hpp"
#include "mrnav/mh/estimation.hpp"
#include "mrnav/mh/goal_selection.hpp"
#include "mrnav/mh/params.hpp"
#include "mrnav/mh/search.hpp"
#include "mrnav/qp/dual_active_set.hpp"
#include "mrnav/qp/solver.hpp"

namespace mrnav::mh {

/// A sensed teammate: an obstacle box at its current position (for planners without DSHTs).
template <typename T, unsigned DIM>
struct Teammate {
  VectorDIM<T, DIM> position = VectorDIM<T, DIM>::Zero();      ///< box centre [m]
  VectorDIM<T, DIM> half_extents = VectorDIM<T, DIM>::Zero();  ///< [m]
};

/// The search's DSHT term: DshtEvaluator's count of the held hyperplanes that each
/// edge crosses in its windows, plus, at the path's end, those that the resting box crosses in
/// the windows after it (up to each DSHT's persistent last window): the reference holds its last
/// point, and the optimiser's rows cover those windows too.
template <typename T, unsigned DIM>
class DshtSearchEvaluator final : public EdgeEvaluator<T, DIM> {
 public:
  using Vector = VectorDIM<T, DIM>;
  /// As DshtEvaluator::reset.
  void reset(const std::vector<const Dsht<T, DIM>*>& held, TimeNs plan_start_ns, const Vector& half,
             const AlignedBox<T, DIM>& region) {
    edges_.reset(held, plan_start_ns, half, region);
  }
  /// As DshtEvaluator::set_local_edges.
  void set_local_edges(T radius_m, T duration_s) { edges_.set_local_edges(radius_m, duration_s); }
  std::uint32_t begin_search() override { return edges_.begin_search(); }
  std::uint32_t extend(std::uint32_t parent, const SearchSegment<T, DIM>& s, SearchCost<T>& cost) override {
    return edges_.extend(parent, s, cost);
  }
  /// The count only shapes the edge's cost: nothing is counted for an edge the search drops.
  std::uint32_t extend_within(std::uint32_t parent, const SearchSegment<T, DIM>& s, SearchCost<T>& cost,
                              const SearchCost<T>* bound, T max_probability) override {
    if (cannot_be_kept(cost, bound, max_probability)) return this->kRejected;
    return edges_.extend(parent, s, cost);
  }
  bool time_dependent() const override { return edges_.time_dependent(); }
  void extend_hold(std::uint32_t /*annotation*/, const Vector& position, T t, SearchCost<T>& cost) override {
    cost.dsht_violations += hold_violations(position, t);
  }
  /// Held hyperplanes crossed along s (DshtEvaluator::violations).
  std::int64_t violations(const SearchSegment<T, DIM>& s) const { return edges_.violations(s); }
  /// Held hyperplanes that the box resting at `position` from plan time t on crosses.
  std::int64_t hold_violations(const Vector& position, T t) const {
    if (edges_.num_relevant() == 0) return 0;
    return edges_.violations(SearchSegment<T, DIM>{position, position, t, std::max(t, T(kDshtPersistentWindowEnd_s))});
  }
  std::size_t num_relevant() const { return edges_.num_relevant(); }

 private:
  DshtEvaluator<T, DIM> edges_;
};

/// One planning request. Views and pointers are the caller's and must stay valid during plan().
template <typename T, unsigned DIM>
struct MediumHorizonInput {
  const PiecewiseCurve<T, DIM>* desired = nullptr;  ///< desired trajectory (LH, piecewise linear), not empty
  T desired_time = T(0);  ///< now, as a time along the desired trajectory [s]
  VectorDIM<T, DIM> position = VectorDIM<T, DIM>::Zero();      ///< sensed state: the new plan's initial state [m]
  VectorDIM<T, DIM> velocity = VectorDIM<T, DIM>::Zero();      ///< [m/s]
  VectorDIM<T, DIM> acceleration = VectorDIM<T, DIM>::Zero();  ///< [m/s²]
  VectorDIM<T, DIM> half_extents = VectorDIM<T, DIM>::Zero();  ///< robot box [m], >= 0
  AlignedBox<T, DIM> workspace;            ///< the robot's box stays inside
  View<AlignedBox<T, DIM>> static_boxes;   ///< static obstacles covering planning_region() (StaticMap::boxes_in)
  View<T> static_probabilities;            ///< existence probability per box (empty: all 1)
  View<Teammate<T, DIM>> teammates;        ///< sensed teammates
  /// Moving obstacles with their behaviour hypotheses (BehaviorEstimator::predictions); the
  /// positions are at the plan's t = 0. Empty: static planning only.
  View<PredictedObstacle<T, DIM>> dynamic_obstacles;
  /// Extra half-space constraints over windows of the new plan, hard (the DSHT rows of
  /// DshtAgent::constraints_for_new_plan(plan_start_ns, ...), source Dsht: never relaxed, and a
  /// violation on a control point fixed by the initial state fails the plan).
  View<TimedPlane<T, DIM>> timed_planes;
  /// The DSHTs held with the teammates (DshtAgent::held_dshts) for the search's
  /// dsht_violations term. Empty: no DSHT term, and time stays out of the search's state key
  /// (unless there are moving obstacles). Leave `teammates` empty with them.
  View<const Dsht<T, DIM>*> dshts;
  /// Absolute time of the new plan's t = 0 [ns] — the `now` given to
  /// constraints_for_new_plan and on_plan_success (the DSHT windows are on an absolute grid).
  TimeNs plan_start_ns = 0;
};

/// What the planner did with the DSHTs (per plan).
struct DshtPlanStats {
  int held = 0;                  ///< DSHTs in the input
  int relevant = 0;              ///< of which reach into the planning region (the search counts those)
  int timed_planes = 0;          ///< Dsht TimedPlanes in the input
  std::int64_t violations = 0;   ///< the found path's dsht_violations as searched (with the rest at its end)
  int rows = 0;                  ///< DSHT rows of the accepted (or last) QP
  int fixed_violations = 0;      ///< DSHT rows on fixed control points the initial state violates (last attempt)
  int refused_attempts = 0;      ///< optimiser attempts refused for them (all refused: the plan fails, Infeasible)
};

/// What the planner did with the moving obstacles (per plan, for the run summary).
struct DynamicStats {
  int obstacles = 0;               ///< moving obstacles in the input
  int obstacles_considered = 0;    ///< with a hypothesis above the threshold that can reach the region
  int hypotheses_considered = 0;   ///< (obstacle, hypothesis) pairs rolled out by the search
  int interactive_hypotheses = 0;  ///< of which interactive
  int hit_pairs = 0;               ///< pairs the path could not avoid (no rows), summed over pieces
  int timed_planes = 0;            ///< dynamic-obstacle planes of the accepted QP
  int rows = 0;                    ///< their rows
  int unseparable = 0;             ///< piece windows of avoided pairs that admitted no plane (no rows)
  double probability = 0;          ///< the path's P(collision with a moving obstacle) as searched
};

/// What a search result gives the plan; a later value is the better use.
enum class SearchUse : std::uint8_t {
  Nothing,  ///< nothing to fly
  Partial,  ///< a partial path: it makes progress, or (SearchStats::dodged) is safer than hovering
  Goal,     ///< a path to the goal
};

constexpr const char* to_string(SearchUse u) {
  switch (u) {
    case SearchUse::Nothing: return "nothing";
    case SearchUse::Partial: return "partial";
    case SearchUse::Goal: return "goal";
  }
  return "unknown";
}

template <typename T, unsigned DIM>
struct SearchStats {
  Status status = Status::Skipped;
  std::size_t expansions = 0;
  std::size_t generated = 0;
  SearchCost<T> cost;      ///< of the found path
  T speed = T(0);          ///< nominal speed of the moves [m/s]
  bool planar = false;     ///< searched without vertical moves
  int raw_segments = 0;    ///< segments after merging, before splitting / truncation
  bool truncated = false;  ///< more than max_pieces segments: the plan ends before the goal
  bool partial = false;    ///< the goal was not reached (status says why); the plan follows the best partial path
  Status search_status = Status::Skipped;  ///< the A*'s own outcome (IterationLimit / NoPath when partial)
  bool escape_searched = false;  ///< moving obstacles threatened the planar search: a 3-D search was run too
  bool escaped = false;          ///< ... and its path (with vertical moves) was kept
  bool wait_searched = false;    ///< moving obstacles threatened the first search: it was repeated with WAIT moves
  bool waited = false;           ///< ... and that result was kept (before the escape)
  bool dodged = false;           ///< a partial path without progress was kept because it is safer than hovering
};

template <typename T, unsigned DIM>
struct MediumHorizonOutput {
  Status status = Status::Skipped;  ///< Ok: `reference` is the new reference trajectory
  Stage failed_stage = Stage::Goal; ///< the stage that failed (status != Ok)
  PiecewiseCurve<T, DIM> reference; ///< starts at the input state at t = 0 (now)
  VectorDIM<T, DIM> goal = VectorDIM<T, DIM>::Zero();
  T goal_time = T(0);   ///< along the desired trajectory [s]
  T horizon_s = T(0);   ///< goal_time - desired_time [s]
  GoalSelection<T, DIM> goal_selection;
  SearchStats<T, DIM> search;
  OptimizationStats optimization;
  std::vector<PathSegment<T, DIM>> path;             ///< the pieces' segments (durations before rescaling); empty when the goal or search failed
  std::vector<PlanningObstacle<T, DIM>> obstacles;   ///< obstacles as planned against (grown by the margins)
  std::vector<PiecePlane<T, DIM>> planes;            ///< the obstacle planes of the reference
  std::vector<TimedPlane<T, DIM>> timed_planes;      ///< the timed planes of the reference (moving obstacles, DSHTs), unshifted
  DynamicStats dynamic;
  DshtPlanStats dsht;
  int start_overlaps = 0;  ///< obstacles the robot's box already touched at the start (ignored)
  int margin_dropped = 0;  ///< obstacles planned against without their margin (the start was inside it)
  /// MediumHorizonParams::scratch_cap_mib: buffers freed by this plan (the previous output's
  /// lists before it, the planner's own buffers after it), and the capacity of the per-plan
  /// buffers kept until the next plan [bytes].
  int scratch_released = 0;
  std::size_t scratch_kept_bytes = 0;
};

/// Per-stage hooks (the caller reads its wall clock here; the library never does) and, through
/// QpObserver, every QP solved.
class PlanObserver : public QpObserver {
 public:
  virtual void on_stage_begin(Stage /*stage*/) {}
  virtual void on_stage_end(Stage /*stage*/, Status /*status*/) {}
};

/// How far along `right` (horizontal, unit) from the goal the DSHT sidestep point lies:
/// max_length, or less where a static obstacle, grown by the robot's half extents, comes first.
/// A point behind a wall is no step to the right: progress measured to it leads to whichever
/// door is nearest that point.
template <typename T, unsigned DIM>
T sidestep_length(const VectorDIM<T, DIM>& goal, const VectorDIM<T, DIM>& right, const VectorDIM<T, DIM>& half_extents,
                  View<PlanningObstacle<T, DIM>> obstacles, T max_length) {
  T length = max_length;
  for (const auto& o : obstacles)
    if (o.source == ObstacleSource::Static)
      length = segment_entry<T, DIM>(o.box.inflated(half_extents), goal, right, length);
  return length;
}

template <typename T, unsigned DIM>
class MediumHorizonPlanner {
 public:
  using Vector = VectorDIM<T, DIM>;
  using Box = AlignedBox<T, DIM>;

  /// `solver` (not owned, must outlive the planner) defaults to an owned DualActiveSetSolver.
  /// @throws ConfigError / std::invalid_argument for invalid parameters.
  explicit MediumHorizonPlanner(const MediumHorizonParams& params, qp::Solver* solver = nullptr)
      : params_(checked(params)), optimizer_(params_) {
    if (solver) {
      solver_ = solver;
    } else {
      own_solver_ = std::make_unique<qp::DualActiveSetSolver>();
      solver_ = own_solver_.get();
    }
  }

  void set_observer(PlanObserver* observer) { observer_ = observer; }
  const MediumHorizonParams& params() const { return params_; }
  qp::Solver& solver() { return *solver_; }

  /// The region the static boxes of the input must cover: the box of half width
  /// planning_radius_m around `position`, within the workspace. The plan's robot box stays in it.
  static Box planning_region(const MediumHorizonParams& params, const Vector& position, const Box& workspace) {
    Box r(position.array() - static_cast<T>(params.planning_radius_m), position.array() + static_cast<T>(params.planning_radius_m));
    r.min = r.min.cwiseMax(workspace.min);
    r.max = r.max.cwiseMin(workspace.max);
    return r;
  }
  Box planning_region(const Vector& position, const Box& workspace) const {
    return planning_region(params_, position, workspace);
  }

  /// One plan. Nothing throws. On success out.status == Ok and out.reference is the new
  /// reference; otherwise out.failed_stage tells where it failed and the caller keeps its
  /// previous reference (out.reference is then empty).
  Status plan(const MediumHorizonInput<T, DIM>& in, MediumHorizonOutput<T, DIM>& out) {
    // Buffers above the cap (core/scratch.hpp): the output's lists of the previous plan are freed
    // now, the planner's own buffers when this plan is done, so that between plans a robot holds
    // only buffers under the cap (otherwise every robot may hold its last large plan's buffers at
    // the same time).
    ScratchRelease release(params_.scratch_cap_mib >= 0.0
                               ? static_cast<std::size_t>(params_.scratch_cap_mib * 1024.0 * 1024.0)
                               : std::numeric_limits<std::size_t>::max());  // (no cap: only counts)
    release.all(out.obstacles, out.planes, out.timed_planes);
    const Status st = plan_body(in, out);
    release_own_scratch(release);
    out.scratch_released = static_cast<int>(release.released);
    out.scratch_kept_bytes = release.kept_bytes;
    return st;
  }

  /// The last QP the optimiser built, until the next plan(). Its inequality rows are freed at the
  /// end of the plan that built them when they are above scratch_cap_mib.
  const qp::Problem& last_problem() const { return optimizer_.last_problem(); }

 private:
  Status plan_body(const MediumHorizonInput<T, DIM>& in, MediumHorizonOutput<T, DIM>& out) {
    out.status = Status::Skipped;
    out.reference.clear();
    out.planes.clear();
    out.timed_planes.clear();
    out.dynamic = DynamicStats{};
    out.dynamic.obstacles = static_cast<int>(in.dynamic_obstacles.size);
    out.dsht = DshtPlanStats{};
    out.dsht.held = static_cast<int>(in.dshts.size);
    for (const auto& tp : in.timed_planes) out.dsht.timed_planes += tp.source == TimedPlaneSource::Dsht;
    out.obstacles.clear();
    out.search = SearchStats<T, DIM>{};
    out.optimization = OptimizationStats{};
    out.goal_selection = GoalSelection<T, DIM>{};
    out.start_overlaps = 0;
    out.margin_dropped = 0;
    if (!valid(in)) return fail(out, Stage::Goal, Status::InvalidInput);

    const Vector h = in.half_extents;
    const Box region = planning_region(in.position, in.workspace);
    Box bounds(region.min + h, region.max - h);
    for (unsigned k = 0; k < DIM; ++k)
      if (bounds.min[k] > bounds.max[k]) bounds.min[k] = bounds.max[k] = (region.min[k] + region.max[k]) / T(2);
    collect_obstacles(in, region, out);
    const View<PlanningObstacle<T, DIM>> obstacles(out.obstacles);

    // ---- 1. goal ----
    begin(Stage::Goal);
    const GoalSelection<T, DIM> goal = select_goal<T, DIM>(*in.desired, in.desired_time, static_cast<T>(params_.lookahead_s),
                                                           static_cast<T>(params_.goal_search_step_s), h, bounds, obstacles);
    end(Stage::Goal, goal.status);
    if (goal.status != Status::Ok) {
      out.goal_selection = goal;
      return fail(out, Stage::Goal, goal.status);
    }

    // ---- 2. search ----
    begin(Stage::Search);
    Status ss = search_towards(goal, in, bounds, obstacles, out);
    if (params_.goal_in_sight && (ss != Status::Ok || out.search.partial)) ss = search_in_sight(ss, in, bounds, obstacles, out);
    end(Stage::Search, ss);
    if (ss != Status::Ok) return fail(out, Stage::Search, ss);

    // ---- 3. optimisation ----
    begin(Stage::Optimize);
    OptimizationRequest<T, DIM> rq;
    rq.position = in.position;
    rq.velocity = in.velocity;
    rq.acceleration = in.acceleration;
    rq.half_extents = h;
    rq.position_bounds = bounds;
    rq.segments = View<PathSegment<T, DIM>>(out.path);
    rq.obstacles = obstacles;
    // A goal brought into sight may be a corner or the face of a wall: the plan must be able to
    // hold there, as at the end of a partial path.
    rq.stop_at_end = (out.goal_selection.at_end && !out.search.truncated) || out.search.partial ||
                     out.goal_selection.brought_into_sight;
    rq.timed_planes = in.timed_planes;
    if (dynamic_active_) {
      provider_.reset(&dynamic_, &out.path, h, static_cast<T>(params_.corridor_margin_m));
      rq.timed_plane_provider = &provider_;
    }
    const Status os = optimizer_.optimize(rq, *solver_, out.reference, out.optimization, observer_);
    out.dsht.rows = out.optimization.dsht_rows;
    out.dsht.fixed_violations = out.optimization.dsht_fixed_violations;
    out.dsht.refused_attempts = out.optimization.dsht_refused_attempts;
    if (dynamic_active_) {
      out.dynamic.unseparable = provider_.unseparable;
      out.dynamic.rows = out.optimization.dynamic_rows;
    }
    end(Stage::Optimize, os);
    if (os != Status::Ok) {
      out.reference.clear();
      return fail(out, Stage::Optimize, os);
    }
    out.planes = optimizer_.planes();
    out.timed_planes = optimizer_.timed_planes();
    for (const auto& tp : out.timed_planes) out.dynamic.timed_planes += tp.source == TimedPlaneSource::DynamicObstacle;
    out.status = Status::Ok;
    return Status::Ok;
  }

  // The plan's own buffers above the cap: the search's nodes, the evaluators' lists, the
  // optimiser's rows and the QP solver's. The next plan empties each before reading it, so no
  // result depends on this.
  void release_own_scratch(ScratchRelease& r) {
    search_.release_scratch(r);
    wall_.release_scratch(r);
    composite_.release_scratch(r);
    evaluator_.release_scratch(r);
    dynamic_.release_scratch(r);
    optimizer_.release_scratch(r);
    solver_->release_scratch(r);
    r.all(sight_boxes_, first_.path);
  }

  static MediumHorizonParams checked(const MediumHorizonParams& p) {
    check_fields(p, "mh");
    p.validate();
    return p;
  }

  static bool valid(const MediumHorizonInput<T, DIM>& in) {
    if (!in.desired || in.desired->empty() || !std::isfinite(in.desired_time)) return false;
    if (!in.position.allFinite() || !in.velocity.allFinite() || !in.acceleration.allFinite()) return false;
    if (!in.half_extents.allFinite() || (in.half_extents.array() < T(0)).any()) return false;
    if (!in.workspace.min.allFinite() || !in.workspace.max.allFinite() || in.workspace.is_empty()) return false;
    if (!in.static_probabilities.empty() && in.static_probabilities.size != in.static_boxes.size) return false;
    for (const auto* d : in.dshts)
      if (d == nullptr) return false;
    for (const auto& o : in.dynamic_obstacles)
      if (!o.position.allFinite() || !o.half_extents.allFinite() || o.num_hypotheses < 0 || o.num_hypotheses > kMaxHypotheses)
        return false;
    return true;
  }

  Status fail(MediumHorizonOutput<T, DIM>& out, Stage stage, Status s) {
    out.status = s == Status::Ok ? Status::Numerical : s;
    out.failed_stage = stage;
    if (stage != Stage::Optimize) out.path.clear();  // (kept otherwise: it is what failed to optimise)
    return out.status;
  }
  void begin(Stage s) {
    if (observer_) observer_->on_stage_begin(s);
  }
  void end(Stage s, Status st) {
    if (observer_) observer_->on_stage_end(s, st);
  }

  // Static boxes and teammates -> planning obstacles, grown by their margins. An obstacle whose
  // grown box the robot already touches is kept without the margin; one the robot's own box
  // touches cannot be avoided by any plan and is ignored (counted).
  void collect_obstacles(const MediumHorizonInput<T, DIM>& in, const Box& region, MediumHorizonOutput<T, DIM>& out) {
    const Box robot(in.position - in.half_extents, in.position + in.half_extents);
    auto add = [&](const Box& raw, T margin, T probability, ObstacleSource src, std::uint32_t index) {
      if (!(probability > T(0)) || raw.is_empty()) return;
      Box grown = raw.inflated(margin);
      if (!boxes_touch(grown, region)) return;  // the robot's box stays inside the region
      if (boxes_touch(robot, grown)) {
        if (boxes_touch(robot, raw)) {
          ++out.start_overlaps;
          return;
        }
        grown = raw;
        ++out.margin_dropped;
      }
      PlanningObstacle<T, DIM> o;
      o.box = grown;
      o.probability = std::min(probability, T(1));
      o.source = src;
      o.source_index = index;
      out.obstacles.push_back(o);
    };
    for (std::size_t i = 0; i < in.static_boxes.size; ++i)
      add(in.static_boxes[i], static_cast<T>(params_.obstacle_margin_m),
          in.static_probabilities.empty() ? T(1) : in.static_probabilities[i], ObstacleSource::Static,
          static_cast<std::uint32_t>(i));
    for (std::size_t i = 0; i < in.teammates.size; ++i) {
      const auto& tm = in.teammates[i];
      add(Box(tm.position - tm.half_extents, tm.position + tm.half_extents), static_cast<T>(params_.teammate_margin_m),
          T(1), ObstacleSource::Teammate, static_cast<std::uint32_t>(i));
    }
  }

  // run_search towards goal selection g, with the search's statistics of this plan reset.
  Status search_towards(const GoalSelection<T, DIM>& g, const MediumHorizonInput<T, DIM>& in, const Box& bounds,
                        View<PlanningObstacle<T, DIM>> obstacles, MediumHorizonOutput<T, DIM>& out) {
    out.goal_selection = g;
    out.goal = g.goal;
    out.goal_time = g.goal_time;
    out.horizon_s = g.horizon_s;
    out.search = SearchStats<T, DIM>{};
    out.dynamic = DynamicStats{};
    out.dynamic.obstacles = static_cast<int>(in.dynamic_obstacles.size);
    return run_search(in, bounds, obstacles, out);
  }

  // The search towards the goal did not reach it (outcome `first`). When that goal is behind a
  // static obstacle, the latest point of the desired trajectory in sight is searched for instead:
  // the desired trajectory knows the doors, while a goal across a wall draws the search, and its
  // partial paths ranked by straight distance, into the wall's dead end. That search is kept when
  // it reaches its goal; otherwise the first one's outcome is put back.
  Status search_in_sight(Status first, const MediumHorizonInput<T, DIM>& in,
                         const Box& bounds, View<PlanningObstacle<T, DIM>> obstacles, MediumHorizonOutput<T, DIM>& out) {
    const GoalSelection<T, DIM> seen =
        bring_into_sight<T, DIM>(out.goal_selection, *in.desired, in.desired_time, static_cast<T>(params_.goal_search_step_s),
                                 in.half_extents, bounds, obstacles, goal_sight(in, obstacles));
    if (!seen.brought_into_sight) return first;
    first_.keep(out);
    const Status s = search_towards(seen, in, bounds, obstacles, out);
    if (s == Status::Ok && !out.search.partial) return s;
    first_.put_back(out);
    // The moving-obstacle evaluator as prepared for the first goal (the optimiser's planes read
    // it); its statistics are the first search's.
    prepare_dynamic_obstacles(in, out);
    out.dynamic = first_.dynamic;
    return first;
  }

  // What a search left in the plan's output (search_towards), while another is tried.
  struct SearchOutcome {
    GoalSelection<T, DIM> goal;
    SearchStats<T, DIM> search;
    DynamicStats dynamic;
    DshtPlanStats dsht;
    std::vector<PathSegment<T, DIM>> path;
    void keep(const MediumHorizonOutput<T, DIM>& out) {
      goal = out.goal_selection;
      search = out.search;
      dynamic = out.dynamic;
      dsht = out.dsht;
      path = out.path;
    }
    void put_back(MediumHorizonOutput<T, DIM>& out) const {
      out.goal_selection = goal;
      out.goal = goal.goal;
      out.goal_time = goal.goal_time;
      out.horizon_s = goal.horizon_s;
      out.search = search;
      out.dynamic = dynamic;
      out.dsht = dsht;
      out.path = path;
    }
  };

  // The robot's position and the certain static boxes in the planning region as planned against
  // (grown by the margin): a goal in sight is one the search reaches along the straight line.
  GoalSight<T, DIM> goal_sight(const MediumHorizonInput<T, DIM>& in, View<PlanningObstacle<T, DIM>> obstacles) {
    sight_boxes_.clear();
    for (const auto& o : obstacles)
      if (o.source == ObstacleSource::Static && o.probability >= T(1)) sight_boxes_.push_back(o.box);
    GoalSight<T, DIM> s;
    s.from = in.position;
    s.static_boxes = View<Box>(sight_boxes_);
    return s;
  }

  // A search result as run_search judges it.
  struct SearchVerdict {
    SearchUse use = SearchUse::Nothing;
    bool dodge = false;  // a partial path kept because it is safer than hovering
  };

  // One run_search: the request the searches share, the evaluator they use, how partial paths
  // are judged, and the verdict on the result kept so far (result_).
  struct SearchRun {
    SearchRequest<T, DIM> request;
    EdgeEvaluator<T, DIM>* evaluator = nullptr;
    T progress_from = T(0);       // distance from the start to the point partial paths aim at
    double min_progress = 0;      // the progress a partial path must make [m]
    bool dynamic_shaped = false;  // moving obstacles shaped the first search
    SearchVerdict verdict;        // of result_
  };

  // Is search result a (verdict ua) better than b (verdict ub)? Something to fly first, then
  // lower collision probability (with the hold at the end), then fewer DSHT violations, then
  // reaching the goal, then nearer to it, then cheaper.
  static bool better(const SearchResult<T, DIM>& a, SearchUse ua, const SearchResult<T, DIM>& b, SearchUse ub) {
    if ((ua != SearchUse::Nothing) != (ub != SearchUse::Nothing)) return ua != SearchUse::Nothing;
    if (ua == SearchUse::Nothing) return false;
    const T pa = a.held_cost.collision_probability(), pb = b.held_cost.collision_probability();
    if (pa != pb) return pa < pb;
    if (a.held_cost.dsht_violations != b.held_cost.dsht_violations) return a.held_cost.dsht_violations < b.held_cost.dsht_violations;
    if (ua != ub) return ua > ub;
    if (ua == SearchUse::Partial && a.partial_distance_to_goal != b.partial_distance_to_goal)
      return a.partial_distance_to_goal < b.partial_distance_to_goal;
    return a.cost < b.cost;
  }

  bool extruded(const MediumHorizonInput<T, DIM>& in, View<PlanningObstacle<T, DIM>> obstacles) const {
    if constexpr (DIM != 3) {
      return false;
    } else {
      for (const auto& o : obstacles) {
        if (o.source != ObstacleSource::Static) continue;
        const Box& raw = in.static_boxes[o.source_index];
        if (raw.min[2] > in.workspace.min[2] || raw.max[2] < in.workspace.max[2]) return false;
      }
      return true;
    }
  }

  // The search stage: the first search, then the strategies that may replace its result (waiting,
  // the vertical escape), then the kept path cut into the optimiser's pieces.
  Status run_search(const MediumHorizonInput<T, DIM>& in, const Box& bounds, View<PlanningObstacle<T, DIM>> obstacles,
                    MediumHorizonOutput<T, DIM>& out) {
    SearchStats<T, DIM>& st = out.search;
    SearchRun run;
    prepare_search(in, bounds, obstacles, out, run);
    search_.search(run.request, *run.evaluator, result_);
    st.expansions = result_.expansions;
    st.generated = result_.generated;
    run.dynamic_shaped = dynamic_active_ && dynamic_.hit_edges() > 0;
    run.verdict = judge(result_, in, run);
    st.waited = try_waiting(in, run, st);
    try_vertical_escape(in, run, st);
    st.status = st.search_status = result_.status;
    st.cost = result_.cost;
    if (dsht_active_) out.dsht.violations = held_dsht_violations(result_.waypoints);
    if (run.verdict.use == SearchUse::Nothing) return result_.status;
    if (run.verdict.use == SearchUse::Partial) {
      st.partial = true;
      st.dodged = run.verdict.dodge;
      st.status = Status::Ok;
    }
    if (result_.cost.collision_probability() > static_cast<T>(params_.max_collision_probability)) {
      st.status = Status::NoPath;
      return Status::NoPath;
    }
    return cut_into_pieces(out);
  }

  // The request, the evaluators (static obstacles, moving obstacles, DSHTs) and the measure of
  // partial paths' progress for this plan's searches.
  void prepare_search(const MediumHorizonInput<T, DIM>& in, const Box& bounds, View<PlanningObstacle<T, DIM>> obstacles,
                      MediumHorizonOutput<T, DIM>& out, SearchRun& run) {
    SearchStats<T, DIM>& st = out.search;
    const T distance = (out.goal - in.position).norm();
    const T horizon = std::max(out.horizon_s, static_cast<T>(params_.replan_period_s));
    st.speed = std::clamp(distance / horizon, static_cast<T>(params_.min_speed_mps), static_cast<T>(params_.max_speed_mps));
    st.planar = params_.planar_if_extruded && extruded(in, obstacles);

    SearchRequest<T, DIM>& rq = run.request;
    rq.start = in.position;
    rq.goal = out.goal;
    rq.bounds = bounds;
    rq.step = static_cast<T>(params_.grid_step_m);
    rq.speed = st.speed;
    rq.planar = st.planar;
    rq.max_expansions = params_.max_expansions;
    rq.partial = params_.partial_paths;
    rq.max_collision_probability = static_cast<T>(params_.max_collision_probability);
    evaluator_.reset(obstacles, in.half_extents);
    prepare_dynamic_obstacles(in, out);
    // Time in the key (moving obstacles): a smaller budget bounds the re-expansions in time.
    if (dynamic_active_) rq.max_expansions = std::min(params_.max_expansions, params_.dynamic_max_expansions);
    set_local_edges(rq, rq.planar, false);
    prepare_dshts(in, out);
    aim_partial_paths(in, bounds, obstacles, distance, out, run);
    rq.time_resolution_s = static_cast<T>(params_.search_time_resolution_s);
    EdgeEvaluator<T, DIM>* obstacles_part = dynamic_active_ ? static_cast<EdgeEvaluator<T, DIM>*>(&dynamic_) : &evaluator_;
    run.evaluator = obstacles_part;
    if (dsht_active_) {
      composite_.reset({obstacles_part, &dsht_});
      run.evaluator = &composite_;
    }
  }

  // Moving obstacles: the pairs (obstacle, hypothesis) that can reach the region, evaluated on
  // top of the static obstacles.
  void prepare_dynamic_obstacles(const MediumHorizonInput<T, DIM>& in, MediumHorizonOutput<T, DIM>& out) {
    dynamic_active_ = false;
    if (in.dynamic_obstacles.empty()) return;
    DynamicObstacleSettings ds(params_);
    // The robot stops at the desired trajectory's end; elsewhere the next plans carry it on.
    if (out.goal_selection.at_end) ds.goal_hold_s = params_.dynamic_hold_s;
    dynamic_.reset(&evaluator_, in.dynamic_obstacles, in.position, in.half_extents, ds);
    dynamic_active_ = !dynamic_.pairs().empty();
    dynamic_.set_goal(out.goal);
    out.dynamic.obstacles_considered = dynamic_.obstacles_considered();
    out.dynamic.hypotheses_considered = static_cast<int>(dynamic_.pairs().size());
    for (const auto& pr : dynamic_.pairs()) out.dynamic.interactive_hypotheses += pr.interactive;
  }

  // The DSHTs' violation term, composed with the obstacle evaluator. Time enters the state key
  // only when some held DSHT reaches the planning region.
  void prepare_dshts(const MediumHorizonInput<T, DIM>& in, MediumHorizonOutput<T, DIM>& out) {
    dsht_active_ = false;
    if (in.dshts.empty()) return;
    dsht_list_.assign(in.dshts.begin(), in.dshts.end());
    dsht_.reset(dsht_list_, in.plan_start_ns, in.half_extents, planning_region(in.position, in.workspace));
    dsht_active_ = dsht_.num_relevant() > 0;
    out.dsht.relevant = static_cast<int>(dsht_.num_relevant());
  }

  // Edges no longer than a lattice diagonal are checked against the obstacles near their start.
  void set_local_edges(const SearchRequest<T, DIM>& rq, bool planar, bool axis_vertical) {
    const T diag = rq.step * std::sqrt(static_cast<T>(planar || axis_vertical ? 2 : DIM));
    evaluator_.set_local_radius(diag);
    if (dynamic_active_) dynamic_.set_local_edges(diag, diag / rq.speed);
    dsht_.set_local_edges(diag, diag / rq.speed);
  }

  // What partial paths aim at and how their progress is measured: the straight distance to the
  // goal, or, blocked by DSHTs, to a point to the right of it (right-hand rule); around the
  // walls instead of straight in horizontal searches with partial_around_walls.
  void aim_partial_paths(const MediumHorizonInput<T, DIM>& in, const Box& bounds, View<PlanningObstacle<T, DIM>> obstacles,
                         T distance, const MediumHorizonOutput<T, DIM>& out, SearchRun& run) {
    SearchRequest<T, DIM>& rq = run.request;
    run.progress_from = distance;
    run.min_progress = params_.min_progress_m;
    if (dsht_active_ && params_.dsht_sidestep_m > 0 && rq.partial) {
      Vector dir = out.goal - in.position;
      if constexpr (DIM == 3) dir[2] = T(0);
      if (dir.norm() > T(1e-9)) {
        Vector right = Vector::Zero();
        right[0] = dir[1];
        right[1] = -dir[0];
        right.normalize();
        rq.use_partial_target = true;
        rq.partial_target = out.goal + right * sidestep_length<T, DIM>(out.goal, right, in.half_extents, obstacles,
                                                                        static_cast<T>(params_.dsht_sidestep_m));
        rq.partial_target = rq.partial_target.cwiseMax(bounds.min).cwiseMin(bounds.max);
        run.progress_from = (rq.partial_target - in.position).norm();
        run.min_progress = params_.dsht_min_progress_m;
      }
    }
    if (rq.partial && params_.partial_around_walls && (DIM == 2 || rq.planar)) {
      wall_.build(in.position, rq.step, bounds, rq.use_partial_target ? rq.partial_target : out.goal, in.half_extents,
                  obstacles);
      rq.partial_distance = &wall_;
      run.progress_from = wall_(in.position);
    }
  }

  // What search result r gives: a path to the goal, a partial path that makes progress or
  // (moving obstacles, dynamic_dodge) one that is safer than hovering where the robot is over
  // the same time, or nothing to fly.
  SearchVerdict judge(const SearchResult<T, DIM>& r, const MediumHorizonInput<T, DIM>& in, const SearchRun& run) {
    SearchVerdict v;
    if (r.status == Status::Ok) {
      v.use = SearchUse::Goal;
      return v;
    }
    if (!r.partial || r.waypoints.empty()) return v;
    if (static_cast<double>(run.progress_from) - r.partial_distance_to_goal >= run.min_progress) {
      v.use = SearchUse::Partial;
      return v;
    }
    if (!(dynamic_active_ && params_.dynamic_dodge)) return v;
    // (hover_probability() restarts the evaluator's search: only computed when it decides.)
    const T hover = dynamic_.hover_probability(in.position, r.waypoints.back().time + static_cast<T>(params_.dynamic_hold_s));
    v.dodge = r.held_cost.collision_probability() < hover;
    if (v.dodge) v.use = SearchUse::Partial;
    return v;
  }

  // Another search with request rq into alt (its counts add to the stats); judged.
  SearchVerdict search_again(const SearchRequest<T, DIM>& rq, SearchResult<T, DIM>& alt,
                             const MediumHorizonInput<T, DIM>& in, const SearchRun& run, SearchStats<T, DIM>& st) {
    search_.search(rq, *run.evaluator, alt);
    st.expansions += alt.expansions;
    st.generated += alt.generated;
    return judge(alt, in, run);
  }

  // alt (verdict v) replaces result_ when it is better; returns whether it did.
  bool keep_if_better(SearchResult<T, DIM>& alt, const SearchVerdict& v, SearchRun& run) {
    if (!better(alt, v.use, result_, run.verdict.use)) return false;
    std::swap(result_, alt);
    run.verdict = v;
    return true;
  }

  // Waiting: when moving obstacles shaped the search and its result is threatened (nothing to
  // fly, or a path with dynamic probability > 0 including the hold), search again with the WAIT
  // action (hover in a cell so that an obstacle passes) and keep it when it is safer. Only then:
  // waits would otherwise spend the budget of searches that moving obstacles do not block (maze
  // traps). The vertical escape waits too when this ran (the request keeps `wait`).
  bool try_waiting(const MediumHorizonInput<T, DIM>& in, SearchRun& run, SearchStats<T, DIM>& st) {
    if (!(run.dynamic_shaped && params_.dynamic_wait &&
          (run.verdict.use == SearchUse::Nothing || result_.held_cost.dynamic_probability > T(0))))
      return false;
    run.request.wait = true;
    st.wait_searched = true;
    const SearchVerdict v = search_again(run.request, wait_result_, in, run, st);
    // Kept only when it is safer (or the first had nothing to fly): waiting is for escaping.
    const bool safer = v.use != SearchUse::Nothing &&
                       (run.verdict.use == SearchUse::Nothing ||
                        wait_result_.held_cost.collision_probability() < result_.held_cost.collision_probability());
    return safer && keep_if_better(wait_result_, v, run);
  }

  // Vertical escape: the world's static obstacles are extruded, but the moving ones are not.
  // When they threaten the planar path, search again with vertical moves and keep the better.
  // (Only when the moving obstacles shaped the planar search: a search that never met one was
  // stopped by the static obstacles, which vertical moves do not pass.)
  void try_vertical_escape(const MediumHorizonInput<T, DIM>& in, SearchRun& run, SearchStats<T, DIM>& st) {
    if (!(run.dynamic_shaped && run.request.planar && params_.dynamic_vertical_escape &&
          (run.verdict.use < SearchUse::Goal || result_.held_cost.dynamic_probability > T(0))))
      return;
    SearchRequest<T, DIM> rq = run.request;
    rq.planar = false;
    rq.vertical_axis_only = params_.dynamic_escape_axis_vertical;
    rq.max_expansions = std::min(run.request.max_expansions, params_.dynamic_escape_max_expansions);
    set_local_edges(rq, false, rq.vertical_axis_only);
    st.escape_searched = true;
    const SearchVerdict v = search_again(rq, escape_result_, in, run, st);
    if (keep_if_better(escape_result_, v, run)) {
      st.planar = false;
      st.escaped = true;
    }
  }

  // The DSHT violations of the path as searched, with the rest at its end (partial paths too).
  std::int64_t held_dsht_violations(const std::vector<SearchWaypoint<T, DIM>>& w) const {
    std::int64_t violations = 0;
    for (std::size_t i = 1; i < w.size(); ++i)
      violations += dsht_.violations(SearchSegment<T, DIM>{w[i - 1].position, w[i].position, w[i - 1].time, w[i].time});
    if (!w.empty()) violations += dsht_.hold_violations(w.back().position, w.back().time);
    return violations;
  }

  // result_'s path as the optimiser's pieces: merged moves, at most max_pieces (truncated), at
  // least min_pieces, the moving obstacles' hits at the search's timing, and the durations.
  Status cut_into_pieces(MediumHorizonOutput<T, DIM>& out) {
    SearchStats<T, DIM>& st = out.search;
    merge_segments<T, DIM>(result_.waypoints, evaluator_, out.path, scratch_a_, scratch_b_);
    st.raw_segments = static_cast<int>(out.path.size());
    if (out.path.empty()) return st.status = Status::NoPath;
    if (static_cast<int>(out.path.size()) > params_.max_pieces) {
      out.path.resize(static_cast<std::size_t>(params_.max_pieces));
      st.truncated = true;
    }
    while (static_cast<int>(out.path.size()) < params_.min_pieces) halve_longest(out.path);
    // Moving obstacles: which (piece, pair)s the path hits at the search's timing (those get no rows).
    if (dynamic_active_) {
      out.dynamic.probability = static_cast<double>(dynamic_.annotate_path(out.path));
      for (const auto& sg : out.path) out.dynamic.hit_pairs += static_cast<int>(sg.dynamic_hits.size());
    } else {
      for (auto& sg : out.path) sg.dynamic_hits.clear();
    }
    // Durations: every piece at least min_piece_duration_s, the first at least one re-planning
    // period (the part of the plan flown before the next plan starts lies in the first piece).
    for (auto& s : out.path) s.duration = std::max(s.duration, static_cast<T>(params_.min_piece_duration_s));
    out.path.front().duration = std::max(out.path.front().duration, static_cast<T>(params_.replan_period_s));
    return Status::Ok;
  }

  // Splits the longest segment (the first of equal ones) in two halves.
  void halve_longest(std::vector<PathSegment<T, DIM>>& path) const {
    std::size_t longest = 0;
    for (std::size_t i = 1; i < path.size(); ++i)
      if ((path[i].to - path[i].from).squaredNorm() > (path[longest].to - path[longest].from).squaredNorm()) longest = i;
    PathSegment<T, DIM> second = path[longest];
    PathSegment<T, DIM>& first = path[longest];
    const Vector mid = (first.from + first.to) / T(2);
    first.to = mid;
    first.duration /= T(2);
    second.from = mid;
    second.duration = first.duration;
    evaluator_.hits(first.from, first.to, first.hits);
    evaluator_.hits(second.from, second.to, second.hits);
    path.insert(path.begin() + static_cast<std::ptrdiff_t>(longest) + 1, second);
  }

  MediumHorizonParams params_;
  TrajectoryOptimizer<T, DIM> optimizer_;
  std::unique_ptr<qp::DualActiveSetSolver> own_solver_;
  qp::Solver* solver_ = nullptr;
  PlanObserver* observer_ = nullptr;
  StaticObstacleEvaluator<T, DIM> evaluator_;
  DynamicObstacleEvaluator<T, DIM> dynamic_;
  DynamicPlaneProvider<T, DIM> provider_;
  bool dynamic_active_ = false;
  DshtSearchEvaluator<T, DIM> dsht_;
  std::vector<const Dsht<T, DIM>*> dsht_list_;
  CompositeEvaluator<T, DIM> composite_;
  bool dsht_active_ = false;
  SpatioTemporalSearch<T, DIM> search_;
  WallDistance<T, DIM> wall_;  ///< partial-path ranking around the walls (run_search)
  std::vector<Box> sight_boxes_;  ///< the static boxes goal selection looks past (goal_sight)
  SearchOutcome first_;           ///< the first search's outcome while search_in_sight tries another
  SearchResult<T, DIM> result_, escape_result_, wait_result_;
  std::vector<std::uint32_t> scratch_a_, scratch_b_;
};

extern template class DshtSearchEvaluator<double, 3>;
extern template class DshtSearchEvaluator<double, 2>;
extern template class MediumHorizonPlanner<double, 3>;
extern template class MediumHorizonPlanner<double, 2>;

}  // namespace mrnav::mh
