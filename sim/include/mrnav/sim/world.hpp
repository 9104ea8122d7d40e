// The simulated world (DESIGN §5): workspace bounds, static boxes (forest pillars or maze walls
// with U-shaped dead ends), dynamic obstacles (boxes driven by behaviour models; the paper's
// obstacles rotate about the vertical axis through the origin), their seeded generators, seeded
// start/goal sampling in free space, and the kinematic set of dynamic obstacles stepped by the
// physics loop.
//
// Generator design (all draws from named streams of the scenario seed):
// - Forest ("forest"): square pillars of full workspace height, edge uniform in [0.6, 1.0] m
//   (snapped to the static resolution: 0.6/0.8/1.0 m at 0.2 m), centres uniform, placed by
//   rejection so that any two pillars keep a free xy gap >= min_gap_m (1.2 m) and every pillar
//   keeps border_margin_m (1 m) from the workspace sides. Gaps exceed the robot's width, so the
//   free space is connected.
// - Maze ("maze"): the xy extent is cut into cells of ~cell_size_m (5 m: 6 x 6 cells). A random
//   spanning tree of the cells (randomised Kruskal) decides which walls get a door, so every cell
//   is reachable; a door is a door_width_m (2 m) gap at a random place along the wall. Then
//   extra_door_fraction (30 %) of the remaining walls get doors too (loops, alternative routes),
//   except around min_u_traps (4) dead-end cells chosen at random, which keep a single door.
//   Every cell with one door is a U-trap (World::u_traps): three closed sides and a door, a
//   local minimum for a reactive planner whose goal lies behind one of the closed sides. Walls
//   are wall_thickness_m (0.4 m) thick and full height, with outer walls along the workspace.
// - Dynamic obstacles ("dynamic"): diagonal uniform in [1.2, 1.6] m; cubes by default
//   (aspect_jitter > 0 draws per-axis edge ratios, rescaled to the diagonal); speed uniform in
//   [0.25, 0.35] m/s, drawn once; rotation about the vertical axis through rotation_center_xy
//   (the origin), counter-clockwise seen from above for all obstacles by default (cw, or random
//   per obstacle, on request); centre height uniform with the box inside the workspace height;
//   xy uniform by area in the largest disc whose orbits keep the box inside the workspace
//   (keep_inside_workspace), else uniform in the workspace. Obstacles may overlap each other and
//   pass through static obstacles (they are kinematic). Forward Euler at the physics step grows
//   an orbit's r^2 by s^2 dt per second (0.04 m^2 in 300 s, 2.6 m^2 in 6 h at 1 ms), so orbits
//   drift outwards by millimetres in a 300 s run. `motions` mixes in other kinds (reflecting
//   constant velocity, waypoint loops, trefoils, goal seeking, robot-pushed stations;
//   obstacle_motion.hpp), each entry from its own stream.
// - Given boxes ("boxes") and OctoMap files ("octomap"): read, not generated (world_files.hpp,
//   docs/own-world.md); they draw nothing from the "world" streams but "dynamic".
// - Static boxes are snapped to the static_resolution_m grid (0.2 m) so that an octree of that
//   resolution (map::StaticMap) represents them exactly.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "mrnav/core/box.hpp"
#include "mrnav/core/fields.hpp"
#include "mrnav/core/rng.hpp"
#include "mrnav/mh/behavior_models.hpp"
#include "mrnav/sim/obstacle_motion.hpp"

namespace mrnav::sim {

using BehaviorModel3 = mh::BehaviorModel<double, 3>;

enum class WorldKind { Forest, Maze, Boxes, Octomap };
/// Direction of the dynamic obstacles' rotation, seen from above (+z).
enum class RotationDirection { CounterClockwise, Clockwise, Random };

inline EnumNames<WorldKind> world_kind_names() {
  return enum_names<WorldKind>({{WorldKind::Forest, "forest"},
                                {WorldKind::Maze, "maze"},
                                {WorldKind::Boxes, "boxes"},
                                {WorldKind::Octomap, "octomap"}});
}
inline EnumNames<RotationDirection> rotation_direction_names() {
  return enum_names<RotationDirection>({{RotationDirection::CounterClockwise, "ccw"},
                                        {RotationDirection::Clockwise, "cw"},
                                        {RotationDirection::Random, "random"}});
}
const char* to_string(WorldKind k);
const char* to_string(RotationDirection d);

/// Forest: square pillars of full workspace height at random, spaced positions.
struct ForestParams {
  int num_pillars = 70;          ///< number of pillars, >= 0
  double min_width_m = 0.6;      ///< smallest pillar edge [m], > 0
  double max_width_m = 1.0;      ///< largest pillar edge [m], >= min_width_m
  double min_gap_m = 1.2;        ///< smallest free gap between two pillars (xy box distance) [m], >= 0
  double border_margin_m = 1.0;  ///< smallest gap between a pillar and the workspace's sides [m], >= 0
  int max_attempts = 200000;     ///< rejection-sampling budget for all pillars together, >= 1

  template <class V>
  void visit_fields(V& v) {
    v.field("num_pillars", num_pillars, "number of pillars", range::in(0, 1e7));
    v.field("min_width_m", min_width_m, "smallest pillar edge length [m]", range::in_open_closed(0.0, 1e4));
    v.field("max_width_m", max_width_m, "largest pillar edge length [m]", range::in_open_closed(0.0, 1e4));
    v.field("min_gap_m", min_gap_m, "smallest free gap between two pillars [m]", range::in(0.0, 1e4));
    v.field("border_margin_m", border_margin_m, "smallest gap between a pillar and the workspace sides [m]", range::in(0.0, 1e4));
    v.field("max_attempts", max_attempts, "rejection-sampling budget (all pillars)", range::in(1, 1e8));
  }
  void validate() const;
};

/// Maze: a grid of cells whose walls form a random spanning tree (so the free space is connected)
/// with extra doors for loops; cells left with a single door are U-shaped dead ends.
struct MazeParams {
  double cell_size_m = 5.0;           ///< target cell edge [m] (cells per axis = round(extent / this)), > 0
  double wall_thickness_m = 0.4;      ///< wall thickness [m], > 0
  double door_width_m = 2.0;          ///< width of the gap in an open wall [m], > 0
  double extra_door_fraction = 0.3;   ///< share of the walls closed by the tree that get a door too, in [0, 1]
  int min_u_traps = 4;                ///< dead-end cells (U-traps) that extra doors must not open, >= 0
  bool outer_walls = true;            ///< walls along the workspace's four sides
  int max_attempts = 100;             ///< spanning trees tried to reach min_u_traps dead ends, >= 1

  template <class V>
  void visit_fields(V& v) {
    v.field("cell_size_m", cell_size_m, "target edge of a maze cell [m]", range::in_open_closed(0.0, 1e4));
    v.field("wall_thickness_m", wall_thickness_m, "wall thickness [m]", range::in_open_closed(0.0, 1e3));
    v.field("door_width_m", door_width_m, "width of the gap in an open wall [m]", range::in_open_closed(0.0, 1e4));
    v.field("extra_door_fraction", extra_door_fraction,
            "share of the remaining walls that get a door (loops)", range::probability());
    v.field("min_u_traps", min_u_traps, "dead-end cells (U-traps) kept closed", range::in(0, 1e7));
    v.field("outer_walls", outer_walls, "walls along the workspace's sides");
    v.field("max_attempts", max_attempts, "spanning trees tried to reach min_u_traps", range::in(1, 1e6));
  }
};

/// Dynamic obstacles: boxes rotating at constant speed about a vertical axis, or moving in the
/// other ways `motions` lists (obstacle_motion.hpp), plus hand-placed trefoils.
struct DynamicObstacleParams {
  int count = 0;                    ///< number of dynamic obstacles, in [0, 1e6]
  double min_diagonal_m = 1.2;      ///< smallest box diagonal [m], > 0
  double max_diagonal_m = 1.6;      ///< largest box diagonal [m], >= min_diagonal_m
  double aspect_jitter = 0.0;       ///< 0: cubes; j in (0, 1): edges proportional to U[1-j, 1+j] each, scaled to the diagonal
  double min_speed_mps = 0.25;      ///< smallest speed [m/s], >= 0
  double max_speed_mps = 0.35;      ///< largest speed [m/s], >= min_speed_mps
  RotationDirection direction = RotationDirection::CounterClockwise;  ///< rotation sense (random: per obstacle)
  Eigen::Vector2d rotation_center_xy = Eigen::Vector2d::Zero();       ///< x, y of the vertical rotation axis [m]
  bool keep_inside_workspace = true;  ///< start on circles whose whole orbit stays inside the workspace
  std::vector<MotionParams> motions;  ///< kinds and shares of the `count` obstacles; empty: all rotate
  std::vector<ScriptedTrefoil> trefoils;  ///< trefoil obstacles placed by hand, after the drawn ones

  template <class V>
  void visit_fields(V& v) {
    v.field("count", count, "number of dynamic obstacles", range::in(0, 1e6));
    v.field("min_diagonal_m", min_diagonal_m, "smallest box diagonal [m]", range::in_open_closed(0.0, 1e3));
    v.field("max_diagonal_m", max_diagonal_m, "largest box diagonal [m]", range::in_open_closed(0.0, 1e3));
    v.field("aspect_jitter", aspect_jitter, "0 = cubes, else relative spread of the edge lengths",
            range::in_closed_open(0.0, 1.0));
    v.field("min_speed_mps", min_speed_mps, "smallest speed [m/s]", range::in(0.0, 100.0));
    v.field("max_speed_mps", max_speed_mps, "largest speed [m/s]", range::in(0.0, 100.0));
    v.field("direction", direction, "rotation sense seen from above", rotation_direction_names());
    v.field("rotation_center_xy", rotation_center_xy, "x, y of the vertical rotation axis [m]");
    v.field("keep_inside_workspace", keep_inside_workspace,
            "start on orbits that stay inside the workspace");
    v.field("motions", motions, "motion kinds with their shares of count (empty = all rotate)");
    v.field("trefoils", trefoils, "trefoil obstacles placed by hand, after the drawn ones");
  }
  void validate() const;
};

/// One static box given by the user (world.kind boxes): two opposite corners.
struct BoxSpec {
  Eigen::Vector3d min = Eigen::Vector3d::Zero();  ///< lower corner [m]
  Eigen::Vector3d max = Eigen::Vector3d::Zero();  ///< upper corner [m], > min on every axis

  template <class V>
  void visit_fields(V& v) {
    v.field("min", min, "lower corner [m]");
    v.field("max", max, "upper corner [m]");
  }
  void validate() const;
};

/// How LH's prior map differs from the true static world (world_prior.hpp); the defaults give
/// the truth. Robots always sense the true world, and the collision checker uses it.
struct PriorMapParams {
  double missing_share = 0.0;     ///< share of the true boxes the prior map lacks, in [0, 1]
  int extra_count = 0;            ///< boxes of the prior map that are not in the world, in [0, 1e6]
  double moved_share = 0.0;       ///< share of the true boxes the prior map has shifted horizontally, in [0, 1 - missing_share]
  double moved_distance_m = 1.0;  ///< largest horizontal shift of a moved box [m], > 0
  int max_attempts = 100000;      ///< placement draws for the extra and moved boxes together, >= 1

  template <class V>
  void visit_fields(V& v) {
    v.field("missing_share", missing_share, "share of the true boxes that the prior map lacks", range::probability());
    v.field("extra_count", extra_count, "boxes in the prior map that are not in the world", range::in(0, 1e6));
    v.field("moved_share", moved_share,
            "share of the true boxes that the prior map has shifted horizontally (with missing_share at most 1)",
            range::probability());
    v.field("moved_distance_m", moved_distance_m, "largest horizontal shift of a moved box [m]",
            range::in_open_closed(0.0, 1e3));
    v.field("max_attempts", max_attempts, "placement draws for the extra and moved boxes together", range::in(1, 1e8));
  }
  /// The prior map is the truth.
  bool perfect() const { return missing_share == 0.0 && extra_count == 0 && moved_share == 0.0; }
};

/// Resolution of the static map when static_resolution_m is 0 (no snapping) [m].
inline constexpr double kDefaultMapResolution_m = 0.2;
/// Voxels either side of the origin, per axis, that the static map's octree (32768) holds with room
/// for boxes snapped outwards.
inline constexpr double kMaxMapCells = 32000.0;
/// Most cells a maze may have.
inline constexpr double kMaxMazeCells = 1.0e6;

/// Everything generate_world needs. Defaults: DESIGN §5 (x, y in [-15, 15] m, z in [0, 6] m).
/// validate() refuses what no generator can build: a workspace outside the static map's range, a
/// forest whose pillar count cannot fit with its spacing, maze cells that cannot hold a door, more
/// dead ends than a maze of that size can have, obstacles larger than the workspace.
struct WorldParams {
  WorldKind kind = WorldKind::Forest;                                 ///< forest | maze | boxes | octomap
  Eigen::Vector3d workspace_min = Eigen::Vector3d(-15.0, -15.0, 0.0);  ///< lower workspace corner [m]
  Eigen::Vector3d workspace_max = Eigen::Vector3d(15.0, 15.0, 6.0);    ///< upper workspace corner [m], > min
  double static_resolution_m = 0.2;  ///< static boxes are snapped to this grid so that an octree of
                                     ///< this resolution holds them exactly [m]; 0 = no snapping
  ForestParams forest;
  MazeParams maze;
  std::vector<BoxSpec> boxes;  ///< kind boxes: the static boxes, inside the workspace
  std::string boxes_file;      ///< kind boxes: CSV of more boxes (minx,miny,minz,maxx,maxy,maxz a line)
  std::string octomap_file;    ///< kind octomap: OctoMap file (.bt or .ot) whose occupied voxels are the world
  DynamicObstacleParams dynamic;
  PriorMapParams prior;  ///< how LH's prior map differs from the truth

  template <class V>
  void visit_fields(V& v) {
    v.field("kind", kind, "static world: forest, maze, boxes (given) or octomap (from a file)", world_kind_names());
    v.field("workspace_min", workspace_min, "lower workspace corner [m]");
    v.field("workspace_max", workspace_max, "upper workspace corner [m]");
    v.field("static_resolution_m", static_resolution_m,
            "grid the static boxes are snapped to (0 = none; an octomap world takes its tree's resolution) [m]",
            range::in(0.0, 10.0));
    v.field("forest", forest, "forest generator");
    v.field("maze", maze, "maze generator");
    v.field("boxes", boxes, "kind boxes: static boxes, each {min: [x, y, z], max: [x, y, z]} [m]");
    v.field("boxes_file", boxes_file,
            "kind boxes: CSV file of static boxes, a line minx,miny,minz,maxx,maxy,maxz [m] (relative to the "
            "scenario file)");
    v.field("octomap_file", octomap_file,
            "kind octomap: OctoMap file (.bt or .ot; relative to the scenario file) whose occupied voxels are the "
            "static world");
    v.field("dynamic", dynamic, "dynamic obstacles");
    v.field("prior", prior, "LH's prior map: how it differs from the true static world (defaults: it is the truth)");
  }
  void validate() const;
};

/// A dynamic obstacle at t = 0: its box, its (true) behaviour model and, for motions outside the
/// behaviour models, its script (motion.kind tells which of the two moves it).
struct DynamicObstacle {
  Box3 box;
  BehaviorModel3 behavior;  ///< zero for a scripted motion
  ScriptedMotion motion;
};

/// A concave dead end of the maze: a cell with one door.
struct UTrap {
  Box3 region;                                       ///< the cell's free interior
  Box3 door;                                         ///< the gap in the open wall
  Eigen::Vector3d opening = Eigen::Vector3d::Zero();  ///< unit axis from the cell out through the door
};

/// A generated world.
struct World {
  WorldKind kind = WorldKind::Forest;
  Box3 workspace;                                ///< bounds of the flyable space
  double static_resolution_m = 0.0;              ///< grid the static boxes were snapped to (0: none)
  std::vector<Box3> static_boxes;                ///< pillars, wall segments or given boxes, inside the workspace
  std::vector<DynamicObstacle> dynamic_obstacles;  ///< creation order = obstacle id
  std::vector<UTrap> u_traps;                    ///< maze dead ends (empty for a forest)
};

/// Euclidean distance between the xy footprints of two boxes (0 when they overlap) [m]: the gap
/// the forest generator keeps between pillars.
double footprint_gap(const Box3& a, const Box3& b);
/// The edge a pillar drawn `w` wide gets on a static grid of `res` (0: none) [m].
double snapped_pillar_width(const ForestParams& fp, double res, double w);

/// The dynamic obstacles of `world`, whose workspace and static boxes are built: `count` split
/// between dp.motions, then dp.trefoils (world_motions.cpp; streams "dynamic", "dynamic.<kind>").
std::vector<DynamicObstacle> generate_dynamic_obstacles(const DynamicObstacleParams& dp, const World& world,
                                                        const Rng& rng);
/// Throws ConfigError (key "motions") unless a non-empty list's shares sum to 1 (within 1e-6).
void check_motion_shares(const std::vector<MotionParams>& motions);
/// Throws ConfigError for motion entries that cannot exist in the workspace (cubes too large).
void check_dynamic_motions(const WorldParams& wp);

/// Builds the world described by `params`, deterministically from `rng`'s seed (streams "forest",
/// "maze", "dynamic"). Throws ConfigError for invalid parameters or when a generator cannot
/// satisfy them (e.g. too many pillars for the spacing).
World generate_world(const WorldParams& params, const Rng& rng);

// ---- start and goal sampling ----------------------------------------------------------------

/// How robots are placed in free space.
struct PlacementParams {
  Eigen::Vector3d robot_size_m = Eigen::Vector3d(0.5, 0.5, 0.3);  ///< robot box edges [m], > 0
  double static_clearance_m = 0.5;   ///< free gap to static boxes and the workspace faces [m], >= 0
  double dynamic_clearance_m = 0.5;  ///< free gap to dynamic obstacles at t = 0 (starts only) [m], >= 0
  double min_separation_m = 1.0;     ///< free gap between two robots' boxes [m], >= 0
  int max_attempts = 20000;          ///< rejection-sampling budget per point, >= 1

  template <class V>
  void visit_fields(V& v) {
    v.field("robot_size_m", robot_size_m, "robot box edges [m]", range::positive());
    v.field("static_clearance_m", static_clearance_m, "gap to static boxes and workspace faces [m]", range::in(0.0, 1e4));
    v.field("dynamic_clearance_m", dynamic_clearance_m, "gap to dynamic obstacles at t = 0 [m]", range::in(0.0, 1e4));
    v.field("min_separation_m", min_separation_m, "gap between two robots [m]", range::in(0.0, 1e4));
    v.field("max_attempts", max_attempts, "samples tried per point", range::in(1, 1e8));
  }
};

/// True when a robot box centred at p keeps the static clearance from every static box and the
/// workspace faces, and (if check_dynamic) the dynamic clearance from every dynamic obstacle's
/// initial box.
bool is_free(const World& world, const Eigen::Vector3d& p, const PlacementParams& params, bool check_dynamic);

/// One free point (static clearance only) whose robot box keeps min_separation from the robot boxes
/// at `others`; nullopt when the attempt budget runs out. Draws from `rng` (the caller's stream).
std::optional<Eigen::Vector3d> sample_free_point(const World& world, const PlacementParams& params,
                                                 const std::vector<Eigen::Vector3d>& others, bool check_dynamic,
                                                 Rng& rng);
/// `n` start positions (free of static and dynamic obstacles at t = 0, pairwise apart), stream
/// "starts" of `rng`. Throws ConfigError when they cannot be placed.
std::vector<Eigen::Vector3d> sample_starts(const World& world, std::size_t n, const PlacementParams& params,
                                           const Rng& rng);
/// `n` goals (free of static obstacles, pairwise apart), stream "goals" of `rng`. Throws
/// ConfigError when they cannot be placed.
std::vector<Eigen::Vector3d> sample_goals(const World& world, std::size_t n, const PlacementParams& params,
                                          const Rng& rng);

// ---- kinematic dynamic obstacles --------------------------------------------------------------

/// The dynamic obstacles as kinematic axis-aligned boxes, moved each physics step by their
/// behaviour models (Euler, exactly BehaviorModel::step) or their scripts (obstacle_motion.hpp).
/// Stepping allocates nothing.
class DynamicObstacleSet {
 public:
  DynamicObstacleSet() = default;
  /// Obstacles with no workspace faces or static boxes to reflect off.
  explicit DynamicObstacleSet(const std::vector<DynamicObstacle>& obstacles);
  /// The world's obstacles; constant-velocity ones reflect off its workspace faces and static boxes.
  explicit DynamicObstacleSet(const World& world);

  std::size_t size() const { return centers_.size(); }
  bool empty() const { return centers_.empty(); }

  /// Advances every obstacle by dt [s] with no robot to interact with.
  void step(double dt);
  /// Advances every obstacle by dt [s]; an interactive obstacle reacts to the robot nearest to its
  /// centre (lowest index on ties). Robots' positions and velocities, same length.
  void step(double dt, const std::vector<Eigen::Vector3d>& robot_positions,
            const std::vector<Eigen::Vector3d>& robot_velocities);
  /// Back to the initial boxes and scripts, at time 0.
  void reset();

  /// Box centres [m], current boxes, half extents [m], in creation order.
  const std::vector<Eigen::Vector3d>& positions() const { return centers_; }
  const std::vector<Box3>& boxes() const { return boxes_; }
  const std::vector<Eigen::Vector3d>& half_extents() const { return half_extents_; }
  /// Velocity of each obstacle at its current position [m/s] (for interactive ones, with the
  /// robots of the last step).
  const std::vector<Eigen::Vector3d>& velocities() const { return velocities_; }
  /// True when a behaviour model moves obstacle i (rotation, interactive); a scripted motion is
  /// outside the estimator's hypothesis family.
  bool has_behavior_model(std::size_t i) const { return !scripted_[i]; }
  /// The true behaviour model (the simulator's, never given to a robot); zero for a scripted one.
  const BehaviorModel3& behavior(std::size_t i) const { return models_[i]; }
  /// How obstacle i moves, and the current state of its script.
  MotionKind motion_kind(std::size_t i) const { return motions_[i].kind; }
  const ScriptedMotion& script(std::size_t i) const { return motions_[i]; }
  /// True when some obstacle reacts to robots (then the simulator steps with their states).
  bool any_interactive() const { return any_interactive_; }
  /// Simulated time since the start (or reset) [s].
  double time_s() const { return time_s_; }

 private:
  void refresh_velocity(std::size_t i, const std::vector<Eigen::Vector3d>* rp,
                        const std::vector<Eigen::Vector3d>* rv);
  void advance_scripted(std::size_t i, double dt);
  void refresh_scripted_velocity(std::size_t i);
  std::vector<Eigen::Vector3d> initial_centers_;
  std::vector<Eigen::Vector3d> centers_;
  std::vector<Eigen::Vector3d> half_extents_;
  std::vector<Eigen::Vector3d> velocities_;
  std::vector<Box3> boxes_;
  std::vector<BehaviorModel3> models_;
  std::vector<ScriptedMotion> initial_motions_;
  std::vector<ScriptedMotion> motions_;
  std::vector<char> scripted_;
  bool any_interactive_ = false;
  double time_s_ = 0.0;
  Box3 workspace_ = Box3(Eigen::Vector3d::Constant(-std::numeric_limits<double>::infinity()),
                         Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity()));
  StaticBoxGrid statics_;
};

}  // namespace mrnav::sim
