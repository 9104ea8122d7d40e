// Long-horizon planner (LH-NDM, DESIGN §6.1; the paper's "Long Horizon Navigation Decision
// Making" paragraph): grid A* on the prior static map inflated by the robot box, line-of-sight
// shortcutting, segment durations from a desired speed -> the timed piecewise-linear *desired*
// trajectory. Also the robot-side rule that detects a deadlock (no progress along the desired
// trajectory for a while), which makes the robot ask LH for a re-plan.
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "mrnav/core/fields.hpp"
#include "mrnav/core/piecewise_curve.hpp"
#include "mrnav/core/status.hpp"
#include "mrnav/core/time.hpp"
#include "mrnav/lh/grid_astar.hpp"
#include "mrnav/map/static_map.hpp"

namespace mrnav::lh {

using DesiredTrajectory = mrnav::PiecewiseCurve<double, 3>;

struct LongHorizonParams {
  double resolution_m = 0.2;         ///< planning grid cell size [m], > 0
  int connectivity = 26;             ///< grid moves: 6 (faces), 18 (+ edges) or 26 (+ corners)
  double desired_speed_mps = 1.0;    ///< speed along the desired trajectory [m/s], > 0
  double clearance_m = 0.1;          ///< margin added to the robot box for the grid and shortcuts [m], >= 0
  bool shortcut = true;              ///< line-of-sight shortcutting of the grid path
  bool direct_if_free = true;        ///< straight line, no search, when the start-goal sweep is free
  bool planar_if_extruded = true;    ///< search one layer (2.5-D) when every grid column is all free or all blocked
  int max_expansions = 2'000'000;    ///< A* expansion budget per plan, >= 1
  double snap_radius_m = 1.0;        ///< how far a start/goal in an inflated obstacle moves to a free cell [m], >= 0

  template <class V>
  void visit_fields(V& v) {
    v.field("resolution_m", resolution_m, "planning grid cell size [m]", range::in(1e-3, 100.0));
    v.field("connectivity", connectivity, "grid moves: 6, 18 or 26 neighbours", range::in(6, 26));
    v.field("desired_speed_mps", desired_speed_mps, "speed along the desired trajectory [m/s]", range::in(1e-3, 1e3));
    v.field("clearance_m", clearance_m,
            "margin added to the robot box when inflating obstacles and checking shortcuts [m]", range::in(0.0, 1e3));
    v.field("shortcut", shortcut, "line-of-sight shortcutting of the grid path");
    v.field("direct_if_free", direct_if_free,
            "straight line without a search when the start-goal sweep is free");
    v.field("planar_if_extruded", planar_if_extruded,
            "search a single layer (2.5-D) when every grid column is all free or all blocked");
    v.field("max_expansions", max_expansions, "A* expansion budget per plan", range::at_least(1));
    v.field("snap_radius_m", snap_radius_m,
            "how far a start/goal inside an inflated obstacle may move to a free cell [m]", range::in(0.0, 1e3));
  }
  /// Throws std::invalid_argument for values out of range.
  void validate() const {
    if (!(resolution_m > 0.0)) throw std::invalid_argument("lh: resolution_m must be > 0");
    if (!valid_connectivity(connectivity)) throw std::invalid_argument("lh: connectivity must be 6, 18 or 26");
    if (!(desired_speed_mps > 0.0)) throw std::invalid_argument("lh: desired_speed_mps must be > 0");
    if (!(clearance_m >= 0.0)) throw std::invalid_argument("lh: clearance_m must be >= 0");
    if (max_expansions < 1) throw std::invalid_argument("lh: max_expansions must be >= 1");
    if (!(snap_radius_m >= 0.0)) throw std::invalid_argument("lh: snap_radius_m must be >= 0");
  }
};

/// One plan. The desired trajectory starts at the start position at t = 0.
struct LongHorizonResult {
  Status status = Status::Skipped;
  DesiredTrajectory desired_trajectory;  ///< piecewise linear, start -> goal (empty unless Ok)
  std::vector<Eigen::Vector3d> waypoints;  ///< its corners, start first, goal last
  double length_m = 0.0;                 ///< path length [m]
  double grid_cost_m = 0.0;              ///< length of the grid path before shortcutting [m]
  std::size_t expansions = 0;            ///< A* expansions (0 for a straight line)
  bool straight = false;                 ///< the start-goal sweep was free: no search
  bool planar = false;                   ///< searched one layer (2.5-D)
  bool start_snapped = false;            ///< the start cell was blocked; the path leaves via the nearest free cell
  bool goal_snapped = false;             ///< the goal cell was blocked; the path arrives from the nearest free cell
};

/// Plans desired trajectories for one robot shape on one map. Holds a reference to the map (it
/// must outlive the planner), the inflated grid derived from it (rebuilt when the map's revision
/// changes) and the A* scratch (the planner's Data): plan() is not const and not thread-safe.
///
/// `workspace` bounds the robot's *box* (the whole box stays inside); `robot_box` is the robot's
/// shape relative to its position. A grid cell is blocked when the robot box grown by
/// `clearance_m`, centred anywhere in the cell, would overlap an obstacle's interior, so every
/// move between free cells is collision-free (no corner-cutting check is needed).
class LongHorizonPlanner {
 public:
  using Vector3 = Eigen::Vector3d;

  /// Throws std::invalid_argument for bad params or a workspace smaller than the robot box.
  LongHorizonPlanner(const map::StaticMap& map, const map::Box3& workspace, const map::Box3& robot_box,
                     const LongHorizonParams& params = {});

  /// Desired trajectory from `start` to `goal`. Ok; InvalidInput (non-finite input or a goal whose
  /// box leaves the workspace); NoPath (the goal's box overlaps an obstacle, a start or goal that
  /// cannot be snapped to a free cell, or no path); IterationLimit (expansion budget).
  /// A start in an inflated obstacle leaves it towards the nearest free cell (reachable in a straight
  /// free line when there is one); a blocked goal cell whose robot box is free is reached from the
  /// nearest free cell with a free straight line to it. Reuses `out`'s storage.
  Status plan(const Vector3& start, const Vector3& goal, LongHorizonResult& out);
  LongHorizonResult plan(const Vector3& start, const Vector3& goal) {
    LongHorizonResult r;
    plan(start, goal, r);
    return r;
  }

  /// Re-derives the grid from the map (plan() does this itself when the map changed).
  void rebuild();

  const LongHorizonParams& params() const { return params_; }
  const map::StaticMap& map() const { return *map_; }
  const map::Box3& workspace() const { return workspace_; }
  const map::Box3& robot_box() const { return robot_box_; }
  /// Where the robot's position may be so that its box stays inside the workspace.
  const map::Box3& position_bounds() const { return position_bounds_; }
  const PlanningGrid& grid() const { return grid_; }
  /// Every column of the grid is all free or all blocked (the map is extruded over the workspace).
  bool extruded() const { return extruded_; }
  Vector3 cell_center(const Cell& c) const { return origin_ + (c.cast<double>().array() + 0.5).matrix() * res_; }
  /// The cell containing p, clamped to the grid.
  Cell cell_of(const Vector3& p) const;
  /// Free sweep of the robot box (grown by clearance_m when `with_clearance`) from a to b.
  bool sweep_free(const Vector3& a, const Vector3& b, bool with_clearance) const;

 private:
  bool snap(const Vector3& p, const Cell& from, bool is_goal, Cell& out);
  void shortcut(std::vector<Vector3>& w) const;

  const map::StaticMap* map_;
  map::Box3 workspace_;
  map::Box3 robot_box_;
  LongHorizonParams params_;
  map::Box3 position_bounds_;
  Vector3 origin_ = Vector3::Zero();
  double res_ = 0.2;
  std::uint64_t map_revision_ = 0;
  bool built_ = false;
  bool extruded_ = false;
  PlanningGrid grid_;
  PlanningGrid planar_grid_;
  GridAStar astar_;
  GridPath path_;
  std::vector<std::pair<double, std::uint32_t>> candidates_;
};

/// How far a robot at p still has to go along a desired trajectory: the distance from p to the
/// nearest point q of the pieces piece, ..., piece + lookahead, plus the trajectory's length
/// after q. `piece` (start at 0) becomes q's piece, so it only moves forward: a robot on a detour
/// that leads away from the goal, or next to a later part of the path behind a wall, is measured
/// along its own part of the path. Pieces are read as straight segments (desired trajectories
/// are); an empty trajectory gives 0.
double distance_to_go(const DesiredTrajectory& desired, const Eigen::Vector3d& p, std::size_t& piece,
                      std::size_t lookahead = 2);

/// The time along `desired` (since its start) of the same nearest point q as distance_to_go:
/// where on its schedule a robot at p actually is. `piece` moves forward in the same way; an
/// empty trajectory gives 0.
double schedule_time(const DesiredTrajectory& desired, const Eigen::Vector3d& p, std::size_t& piece,
                     std::size_t lookahead = 2);

struct DeadlockDetectorParams {
  double progress_epsilon_m = 0.25;  ///< the distance to go must drop by more than this to count as progress [m], > 0
  double timeout_s = 15.0;           ///< no progress for this long means deadlock [s], > 0
  /// While still without progress, report again after this [s], > 0. A re-plan from LH resets
  /// the detector, so this is the re-send period of a report that got no answer: short, since the
  /// report or the answer may be lost, and every lost one leaves the robot waiting a whole period.
  double repeat_s = 2.0;

  template <class V>
  void visit_fields(V& v) {
    v.field("progress_epsilon_m", progress_epsilon_m,
            "the distance to go must drop by more than this to count as progress [m]", range::in_open_closed(0.0, 1e3));
    v.field("timeout_s", timeout_s, "no progress for this long means deadlock [s]", range::in(1e-3, 1e7));
    v.field("repeat_s", repeat_s, "while still without progress, report again after this [s]", range::in(1e-3, 1e7));
  }
};

/// Robot-side deadlock rule: the robot is deadlocked when its distance to go (along the desired
/// trajectory, see distance_to_go, or any other measure the caller feeds) has not improved by more
/// than progress_epsilon_m for timeout_s; update() then returns true once, and again every
/// repeat_s while it stays so (a report may be lost on the way to LH).
class DeadlockDetector {
 public:
  explicit DeadlockDetector(const DeadlockDetectorParams& params = {}) : params_(params) {}
  /// Start watching a new desired trajectory (a new assignment or re-plan) at `now`.
  void reset(TimeNs now) {
    started_ = true;
    best_ = std::numeric_limits<double>::infinity();
    last_progress_ = now;
    last_report_ = now;
    reported_ = false;
    piece_ = 0;
  }
  /// Feeds the current distance to go; true when a DeadlockReport should be sent now.
  bool update(TimeNs now, double to_go);
  /// The same with the distance to go along `desired` (the detector tracks the robot's piece).
  bool update(TimeNs now, const DesiredTrajectory& desired, const Eigen::Vector3d& position) {
    return update(now, distance_to_go(desired, position, piece_));
  }
  /// No progress for at least timeout_s.
  bool deadlocked(TimeNs now) const {
    return started_ && now - last_progress_ >= seconds_to_ns(params_.timeout_s);
  }
  const DeadlockDetectorParams& params() const { return params_; }

 private:
  DeadlockDetectorParams params_;
  bool started_ = false;
  bool reported_ = false;
  double best_ = std::numeric_limits<double>::infinity();
  TimeNs last_progress_ = 0;
  TimeNs last_report_ = 0;
  std::size_t piece_ = 0;
};

}  // namespace mrnav::lh
