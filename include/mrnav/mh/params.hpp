// Parameters and shared vocabulary of the medium-horizon planner (MH-NDM, DREAM's pipeline:
// goal selection -> spatio-temporal discrete search -> Bézier QP; DESIGN §6.2, docs/mh-planner.md).
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>

#include "mrnav/core/box.hpp"
#include "mrnav/core/fields.hpp"
#include "mrnav/core/types.hpp"

namespace mrnav::mh {

/// How the velocity and acceleration limits bound the derivative control points.
enum class LimitMode {
  PerAxis,  ///< |v_k| <= max_velocity_mps on every axis (the norm may reach √DIM times that)
  Norm,     ///< |v_k| <= max_velocity_mps / √DIM on every axis, so |v| <= max_velocity_mps
};

inline const EnumNames<LimitMode>& limit_mode_names() {
  static const EnumNames<LimitMode> names = enum_names<LimitMode>({{LimitMode::PerAxis, "per_axis"}, {LimitMode::Norm, "norm"}});
  return names;
}

/// The planner's stages (for per-stage timing hooks and failure reports).
enum class Stage { Goal, Search, Optimize };

constexpr const char* to_string(Stage s) {
  switch (s) {
    case Stage::Goal: return "goal";
    case Stage::Search: return "search";
    case Stage::Optimize: return "optimize";
  }
  return "unknown";
}

/// Parameters of the medium-horizon planner. Defaults are for the Hummingbird-sized robot
/// (0.5 x 0.5 x 0.3 m box, planning limits 3 m/s, 3 m/s²) flying desired trajectories at 1 m/s.
struct MediumHorizonParams {
  // ---- cadence ----
  double replan_period_s = 0.2;  ///< re-planning period (used by the caller); the first piece lasts at least this [s], > 0

  // ---- goal selection ----
  double lookahead_s = 2.5;         ///< goal = desired(t_now + lookahead) when safe [s], > 0
  double goal_search_step_s = 0.05; ///< step when moving an unsafe goal along the desired trajectory [s], > 0
  /// When the search does not reach a goal behind a static obstacle, it searches again towards
  /// the latest point of the desired trajectory the robot can fly to in a straight line
  /// (MediumHorizonPlanner's search_in_sight), and keeps that path when it reaches it.
  bool goal_in_sight = true;
  double planning_radius_m = 5.0;   ///< half width of the planning region (box around the robot) the static boxes must cover [m], > 0

  // ---- obstacles ----
  double obstacle_margin_m = 0.1;  ///< clearance kept from static obstacles (boxes grown by this) [m], >= 0
  double teammate_margin_m = 0.2;  ///< clearance kept from teammates' current boxes [m], >= 0
  /// A DSHT row (TimedPlane of source Dsht) on a control point fixed by the initial state
  /// cannot be enforced; a violation larger than this makes the attempt infeasible. DSHT rows
  /// carry DshtParams::plane_margin_m (1 mm) beyond the DSHT itself, so a violation below that
  /// margin (minus the agent's check tolerance) still satisfies the DSHT [m], >= 0.
  double dsht_fixed_row_tolerance_m = 0.5e-3;
  /// With relevant DSHTs, partial paths are ranked (and their progress measured) by the
  /// distance to a point this far to the right of the goal, horizontally, as seen from the robot.
  /// Two robots blocked head-on by a DSHT then both step to their right, the next DSHTs tilt and
  /// they pass (the right-hand rule). 0: off [m], >= 0
  double dsht_sidestep_m = 3.0;
  /// The progress towards that point a partial path must make (min_progress_m otherwise):
  /// small, so that a robot boxed in by DSHTs keeps creeping and its new plans tilt the planes [m], >= 0
  double dsht_min_progress_m = 0.1;

  // ---- moving obstacles ----
  double dynamic_margin_m = 0.1;               ///< clearance kept from moving obstacles (boxes grown by this) [m], >= 0
  double dynamic_min_probability = 0.02;       ///< behaviour hypotheses below this probability are ignored, in [0, 1]
  double dynamic_rollout_step_s = 0.05;        ///< Euler step of the obstacle predictions and time resolution of their checks [s], > 0
  double dynamic_horizon_s = 8.0;              ///< predictions hold their position after this [s], > 0
  double dynamic_interactive_max_speed_mps = 2.0;  ///< bound on an interactive obstacle's push for the reachability pruning [m/s], >= 0
  int dynamic_max_window_splits = 3;           ///< a piece window admitting no separating plane is halved up to this many times, >= 0
  double search_time_resolution_s = 0.1;       ///< time bucket of the search's state key when there are moving obstacles [s], > 0
  /// Search budget when moving obstacles make the search time dependent (min with
  /// max_expansions): time in the state key lets a blocked search re-expand cells at later times
  /// until the budget is spent, so this bounds the plan's tail, >= 1
  int dynamic_max_expansions = 800;
  /// Vertical escape: when planar_if_extruded made the search planar but moving obstacles (which
  /// do not span the height) threaten the planar result — it is partial, failed, or has a
  /// dynamic collision probability above 0 — a second search with the vertical moves is run and
  /// the better of the two is kept (lower collision probability, then reaching the goal, then
  /// nearer to it, then cheaper)
  bool dynamic_vertical_escape = true;
  int dynamic_escape_max_expansions = 500;     ///< budget of that second (3-D) search, >= 1
  /// The escape search moves vertically only straight up or down (10 directions, not 26)
  bool dynamic_escape_axis_vertical = true;
  /// After a path's end the reference holds its last point: the box resting there must stay clear
  /// of the moving obstacles for this long (checked on partial-path candidates, and on goal
  /// candidates when the goal is the desired trajectory's end) [s], >= 0
  double dynamic_hold_s = 2.0;
  /// The same for a goal inside the desired trajectory, where the robot does not stop: the next
  /// plans carry it on, so only a short hold is checked [s], >= 0
  double dynamic_goal_hold_s = 0.5;
  /// With moving obstacles, a partial path that makes less than min_progress_m progress is still
  /// flown when its collision probability (with the hold at its end) is below that of hovering at
  /// the start over the same time: the robot dodges instead of keeping a reference into an obstacle
  bool dynamic_dodge = true;
  /// With moving obstacles, when the search's result is threatened by them (nothing to fly, or
  /// a dynamic collision probability above 0), it is repeated with the WAIT action — hover in
  /// the cell for one axis move's time (grid_step_m over the nominal speed), at the cost of the
  /// distance flown in that time — and it is kept when it is safer. A robot boxed in by moving
  /// obstacles can then let one pass or slow down instead of planning through it. Off by
  /// default: a robot that waits can also be caught where it waits (the measurements are in
  /// docs/results/mh-planner-log.md, "Waiting")
  bool dynamic_wait = false;

  // ---- discrete search ----
  double grid_step_m = 0.5;                  ///< lattice step of the search (anchored at the robot) [m], > 0
  double min_speed_mps = 0.5;                ///< least nominal search speed [m/s], > 0
  double max_speed_mps = 1.6;                ///< largest nominal search speed [m/s], >= min_speed_mps
  int max_expansions = 3000;                 ///< search budget (the time budget, as an expansion count), >= 1
  bool planar_if_extruded = true;            ///< search without vertical moves when every obstacle spans the workspace's height (DIM 3)
  double max_collision_probability = 0.999;  ///< a path whose collision probability exceeds this is a failure, in [0, 1]
  bool partial_paths = true;                 ///< when the goal is not reached within the budget, fly the best partial path (if it gets closer by min_progress_m)
  /// Partial paths are ranked (and their progress measured) by the distance around the static
  /// obstacles (wall_distance.hpp) to the point they aim at (the goal, or the DSHT sidestep
  /// point) instead of the straight-line one, where the search is horizontal (2-D, or
  /// planar_if_extruded). A robot whose goal is behind a wall then waits at the gap that leads
  /// round it instead of in the dead end nearest the goal.
  bool partial_around_walls = false;
  double min_progress_m = 0.5;               ///< a partial path must end this much closer to the goal than the start [m], >= 0

  // ---- trajectory optimisation ----
  int degree = 7;                     ///< Bézier degree of every piece, in [4, 12]
  int min_pieces = 2;                 ///< split the longest segments until there are this many pieces, >= 1
  int max_pieces = 5;                 ///< keep at most this many segments (the path is truncated), >= min_pieces
  double min_piece_duration_s = 0.1;  ///< shortest piece [s], > 0
  double weight_velocity = 1.0;       ///< weight of ∫|v|² [s/m²·…], >= 0
  double weight_acceleration = 0.2;   ///< weight of ∫|a|², >= 0
  double weight_jerk = 0.02;          ///< weight of ∫|j|², >= 0 (one of the three must be > 0)
  double endpoint_weight = 10.0;      ///< θ_0: weight of |piece end - segment end|² of the first piece [1/m²·…], >= 0
  double endpoint_weight_growth = 2.0;  ///< θ_i = θ_0 · growth^i, >= 1
  double terminal_weight = 20.0;      ///< weight of |v_end|² + |a_end|² when the goal is the end of the desired trajectory, >= 0
  LimitMode limit_mode = LimitMode::PerAxis;  ///< how the limits bound the derivative control points
  double max_velocity_mps = 1.7;      ///< velocity limit (per axis or norm, see limit_mode) [m/s], > 0
  double max_acceleration_mps2 = 2.0; ///< acceleration limit (per axis or norm) [m/s²], > 0
  double corridor_margin_m = 1.0;     ///< each piece stays in its segment's box grown by this; obstacles outside get no rows [m], > 0 (inf: no corridor)
  bool plane_at_obstacle = true;      ///< move each separating plane (same normal) from the max-margin bisector onto the obstacle's box: the trajectory gets the whole gap
  bool eliminate_equalities = true;   ///< substitute initial-state and continuity equalities (free control points only) instead of passing them to the QP
  bool soft_retry = true;             ///< when the hard QP fails, retry with slack on the obstacle rows
  double soft_weight = 1e4;           ///< weight of the squared slack of each (piece, obstacle) row group, > 0
  int max_duration_rescales = 2;      ///< extra hard attempts with durations scaled by duration_rescale_factor, >= 0
  double duration_rescale_factor = 1.5;  ///< > 1
  double qp_feasibility_tol = 1e-9;   ///< qp::Options::feasibility_tol (absolute, × max(1,|x|)), > 0
  int qp_max_iterations = 2000;       ///< qp::Options::max_iterations, >= 1

  // ---- memory ----
  /// Between plans, every per-plan buffer (search nodes, evaluator lists, QP rows, planes) whose
  /// capacity exceeds this is freed (the planner's own when a plan ends, the output's lists when
  /// the next begins), so that a long run holds only small buffers between plans rather than
  /// those of its largest plan ever (include/mrnav/core/scratch.hpp). Results do not depend on
  /// it. < 0: never [MiB]
  double scratch_cap_mib = 0.0625;

  template <class V>
  void visit_fields(V& v) {
    v.field("replan_period_s", replan_period_s, "re-planning period; the first piece lasts at least this [s]", range::in(1e-3, 1e4));
    v.field("lookahead_s", lookahead_s, "goal = desired trajectory at now + lookahead when safe [s]", range::in_open_closed(0.0, 1e3));
    v.field("goal_search_step_s", goal_search_step_s, "step when moving an unsafe goal along the desired trajectory [s]", range::in(1e-3, 1e3));
    v.field("goal_in_sight", goal_in_sight, "when the search does not reach a goal behind a static obstacle, search "
            "again towards the latest point of the desired trajectory the robot can fly to in a straight line");
    v.field("planning_radius_m", planning_radius_m, "half width of the planning region around the robot (static boxes must cover it) [m]", range::in_open_closed(0.0, 1e3));
    v.field("obstacle_margin_m", obstacle_margin_m, "clearance kept from static obstacles [m]", range::in(0.0, 1e3));
    v.field("teammate_margin_m", teammate_margin_m, "clearance kept from teammates' current boxes [m]", range::in(0.0, 1e3));
    v.field("dsht_fixed_row_tolerance_m", dsht_fixed_row_tolerance_m, "violation of a DSHT row on a control point fixed by the initial state that is tolerated [m]", range::in(0.0, 1e3));
    v.field("dsht_sidestep_m", dsht_sidestep_m, "partial paths aim this far right of the goal when DSHTs are relevant [m]", range::in(0.0, 1e3));
    v.field("dsht_min_progress_m", dsht_min_progress_m, "progress a partial path must make towards the sidestep point [m]", range::in(0.0, 1e3));
    v.field("dynamic_margin_m", dynamic_margin_m, "clearance kept from moving obstacles [m]", range::in(0.0, 1e3));
    v.field("dynamic_min_probability", dynamic_min_probability, "behaviour hypotheses below this probability are ignored", range::probability());
    v.field("dynamic_rollout_step_s", dynamic_rollout_step_s, "Euler step of obstacle predictions and resolution of their checks [s]", range::in(1e-3, 10.0));
    v.field("dynamic_horizon_s", dynamic_horizon_s, "obstacle predictions hold their position after this [s]", range::in_open_closed(0.0, 1e3));
    v.field("dynamic_interactive_max_speed_mps", dynamic_interactive_max_speed_mps, "bound on an interactive obstacle's push for the reachability pruning [m/s]", range::in(0.0, 1e3));
    v.field("dynamic_max_window_splits", dynamic_max_window_splits, "halvings of a piece window that admits no separating plane", range::in(0, 10));
    v.field("search_time_resolution_s", search_time_resolution_s, "time bucket of the search state key with moving obstacles [s]", range::in(1e-3, 1e3));
    v.field("dynamic_max_expansions", dynamic_max_expansions, "search budget when moving obstacles make the search time dependent (min with max_expansions)", range::at_least(1));
    v.field("dynamic_vertical_escape", dynamic_vertical_escape, "when moving obstacles threaten a planar (extruded-world) search, also search with vertical moves and keep the better path");
    v.field("dynamic_escape_max_expansions", dynamic_escape_max_expansions, "budget of the vertical-escape search (expansions)", range::at_least(1));
    v.field("dynamic_escape_axis_vertical", dynamic_escape_axis_vertical, "the vertical-escape search moves vertically only straight up or down (10 directions instead of 26)");
    v.field("dynamic_hold_s", dynamic_hold_s, "the box resting at a path's end (partial, or the desired trajectory's end) must stay clear of moving obstacles this long [s]", range::in(0.0, 1e3));
    v.field("dynamic_goal_hold_s", dynamic_goal_hold_s, "the same at a goal inside the desired trajectory [s]", range::in(0.0, 1e3));
    v.field("dynamic_wait", dynamic_wait, "when moving obstacles threaten the search's result, search again with a WAIT action (hover in the cell for one axis move's time, costing the distance flown in it) and keep it when it is safer");
    v.field("dynamic_dodge", dynamic_dodge, "with moving obstacles, fly a partial path without progress when it is safer than hovering");
    v.field("grid_step_m", grid_step_m, "lattice step of the discrete search [m]", range::in(1e-3, 1e3));
    v.field("min_speed_mps", min_speed_mps, "least nominal search speed [m/s]", range::in_open_closed(0.0, 1e3));
    v.field("max_speed_mps", max_speed_mps, "largest nominal search speed [m/s]", range::in_open_closed(0.0, 1e3));
    v.field("max_expansions", max_expansions, "search budget (expansions)", range::at_least(1));
    v.field("planar_if_extruded", planar_if_extruded, "no vertical moves when every obstacle spans the workspace height");
    v.field("max_collision_probability", max_collision_probability, "paths with a larger collision probability fail", range::probability());
    v.field("partial_paths", partial_paths, "fly the best partial path when the goal is not reached within the budget");
    v.field("partial_around_walls", partial_around_walls, "partial paths are ranked by the distance to the goal around "
                                                          "the static obstacles (horizontal searches)");
    v.field("min_progress_m", min_progress_m, "a partial path must end this much closer to the goal [m]", range::in(0.0, 1e3));
    v.field("degree", degree, "Bézier degree of every piece", range::in(4, 12));
    v.field("min_pieces", min_pieces, "split the longest segments until there are this many pieces", range::in(1, 100));
    v.field("max_pieces", max_pieces, "at most this many pieces (the path is truncated)", range::in(1, 100));
    v.field("min_piece_duration_s", min_piece_duration_s, "shortest piece [s]", range::in(1e-3, 1e3));
    v.field("weight_velocity", weight_velocity, "weight of the integrated squared velocity", range::in(0.0, 1e12));
    v.field("weight_acceleration", weight_acceleration, "weight of the integrated squared acceleration", range::in(0.0, 1e12));
    v.field("weight_jerk", weight_jerk, "weight of the integrated squared jerk", range::in(0.0, 1e12));
    v.field("endpoint_weight", endpoint_weight, "weight of the first piece's end-point deviation", range::in(0.0, 1e12));
    v.field("endpoint_weight_growth", endpoint_weight_growth, "end-point weight growth factor per piece", range::in(1.0, 10.0));
    v.field("terminal_weight", terminal_weight, "weight of the final velocity and acceleration when stopping at the desired end", range::in(0.0, 1e12));
    v.field("limit_mode", limit_mode, "velocity/acceleration limits per axis or on the norm", limit_mode_names());
    v.field("max_velocity_mps", max_velocity_mps, "velocity limit [m/s]", range::in_open_closed(0.0, 1e3));
    v.field("max_acceleration_mps2", max_acceleration_mps2, "acceleration limit [m/s²]", range::in_open_closed(0.0, 1e4));
    v.field("corridor_margin_m", corridor_margin_m, "pieces stay within their segment's box grown by this [m]", range::in_open_closed(0.0, 1e3));
    v.field("plane_at_obstacle", plane_at_obstacle, "move each obstacle plane from the bisector onto the obstacle (whole gap usable)");
    v.field("eliminate_equalities", eliminate_equalities, "substitute the equalities instead of passing them to the QP");
    v.field("soft_retry", soft_retry, "retry with slack on the obstacle rows when the hard QP fails");
    v.field("soft_weight", soft_weight, "weight of the squared slack per (piece, obstacle)", range::in_open_closed(0.0, 1e12));
    v.field("max_duration_rescales", max_duration_rescales, "extra hard attempts with longer durations", range::in(0, 20));
    v.field("duration_rescale_factor", duration_rescale_factor, "duration scale of each extra attempt", range::in_open_closed(1.0, 10.0));
    v.field("qp_feasibility_tol", qp_feasibility_tol, "QP feasibility tolerance", range::in_open_closed(0.0, 1.0));
    v.field("qp_max_iterations", qp_max_iterations, "QP iteration limit", range::in(1, 1e5));
    v.field("scratch_cap_mib", scratch_cap_mib, "per-plan buffers larger than this are freed between plans (results do not depend on it); < 0: never [MiB]");
  }

  /// Cross-field checks. @throws std::invalid_argument.
  void validate() const {
    if (max_speed_mps < min_speed_mps) throw std::invalid_argument("mh: max_speed_mps < min_speed_mps");
    if (max_pieces < min_pieces) throw std::invalid_argument("mh: max_pieces < min_pieces");
    if (degree < 4 || degree > 12) throw std::invalid_argument("mh: degree must be in [4, 12]");
    if (!(weight_velocity > 0 || weight_acceleration > 0 || weight_jerk > 0))
      throw std::invalid_argument("mh: one of weight_velocity, weight_acceleration, weight_jerk must be > 0");
  }
};

/// Where an obstacle of the planner came from.
enum class ObstacleSource : std::uint8_t { Static, Teammate };

/// An obstacle as the planner sees it: its box grown by the clearance, and the probability that
/// it exists. `source_index` indexes the input array it came from.
template <typename T, unsigned DIM>
struct PlanningObstacle {
  AlignedBox<T, DIM> box;
  T probability = T(1);
  ObstacleSource source = ObstacleSource::Static;
  std::uint32_t source_index = 0;
};

/// Contact tolerance: boxes closer than this count as colliding, so that every pair the planner
/// calls free has a separating hyperplane (separator.hpp needs a gap above 1e-9 m) [m].
constexpr double kContactTolerance = 1e-6;

/// True when the closed boxes a and b come within kContactTolerance of each other.
template <typename T, unsigned DIM>
inline bool boxes_touch(const AlignedBox<T, DIM>& a, const AlignedBox<T, DIM>& b) {
  for (unsigned k = 0; k < DIM; ++k)
    if (a.min[k] > b.max[k] + T(kContactTolerance) || b.min[k] > a.max[k] + T(kContactTolerance)) return false;
  return true;
}

}  // namespace mrnav::mh
