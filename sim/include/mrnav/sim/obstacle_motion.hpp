// How the simulator's moving obstacles move (docs/obstacle-motions.md). A world mixes motion
// kinds: `world.dynamic.motions` lists kinds, each with a share of the obstacles and its own
// parameters. Two kinds are behaviour models of the estimator's family (mh/behavior_models.hpp)
// and are stepped exactly as BehaviorModel::step: the paper's rotation about a vertical axis, and
// interactive obstacles that hold a station (goal-attractive to their start) and are pushed away
// by the nearest robot (DREAM's repulsive interaction). The others are kinematic scripts outside
// that family — robustness tests for the estimator:
// - constant_velocity: straight flight that reflects off the workspace faces and static boxes;
// - waypoints: a closed loop through random waypoints at constant speed;
// - trefoil: the parametric knot of the MADER/RMADER benchmarks,
//   x = s (sin τ + 2 sin 2τ) + x0, y = s (cos τ − 2 cos 2τ) + y0, z = −s sin 3τ + z0, τ = t/T + φ;
// - goal_seeking: straight flight to a random point, a new point drawn on arrival.
// All draws, at generation and during the run, come from named streams of the scenario seed.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

#include "mrnav/core/box.hpp"
#include "mrnav/core/fields.hpp"
#include "mrnav/core/rng.hpp"

namespace mrnav::sim {

using Box3 = AlignedBox<double, 3>;

enum class MotionKind { Rotation, ConstantVelocity, Waypoints, Trefoil, GoalSeeking, Interactive };

inline EnumNames<MotionKind> motion_kind_names() {
  return enum_names<MotionKind>({{MotionKind::Rotation, "rotation"},
                                 {MotionKind::ConstantVelocity, "constant_velocity"},
                                 {MotionKind::Waypoints, "waypoints"},
                                 {MotionKind::Trefoil, "trefoil"},
                                 {MotionKind::GoalSeeking, "goal_seeking"},
                                 {MotionKind::Interactive, "interactive"}});
}
const char* to_string(MotionKind k);

/// True for the kinds a behaviour model moves (rotation, interactive).
constexpr bool is_behavior_motion(MotionKind k) { return k == MotionKind::Rotation || k == MotionKind::Interactive; }

inline constexpr double kTwoPi = 6.28318530717958647692;
/// Peak speed of the unit trefoil per unit of 1/T: |d/dτ (x, y, z)| at τ = 0 is sqrt(34).
inline constexpr double kTrefoilPeakSpeed = 5.8309518948453004;

/// One entry of world.dynamic.motions: a kind, its share of world.dynamic.count and the
/// parameters of every kind (only those of `kind` are read). Sizes and speeds default to
/// world.dynamic's ranges; rotation reads world.dynamic's direction, axis and keep_inside_workspace.
struct MotionParams {
  MotionKind kind = MotionKind::Rotation;
  double share = 1.0;    ///< share of world.dynamic.count, in [0, 1]; the list's shares sum to 1
  double size_m = 0.0;   ///< cube edge [m], in [0, 1e3]; 0: diagonal and aspect from world.dynamic
  std::optional<Eigen::Vector2d> speed_mps;  ///< [min, max] speed [m/s]; unset: world.dynamic's
  bool vertical = false;  ///< constant_velocity, waypoints, goal_seeking: move in 3-D (else at the drawn height)
  int num_waypoints = 4;  ///< waypoints: points of the loop, in [2, 1000]
  double time_scale_s = 5.2;  ///< trefoil: T in τ = t/T + φ [s], > 0
  Eigen::Vector2d phase_range = Eigen::Vector2d(-kTwoPi, kTwoPi);  ///< trefoil: φ ~ U[lo, hi] [rad]
  double scale_m = 1.0;  ///< trefoil: s, the knot's size [m], > 0
  std::optional<Eigen::Vector3d> center_min;  ///< trefoil: lower corner of the centres [m]; unset: the workspace less the knot's reach
  std::optional<Eigen::Vector3d> center_max;  ///< trefoil: upper corner of the centres [m] (with center_min)
  std::optional<double> repulsive_strength;   ///< rotation, interactive: f of the push f / d^k [m^(k+1)/s]; unset: 0 for rotation (not interactive), 1 for interactive
  double repulsive_exponent = 2.0;       ///< k of the push, in [0, 10]
  double repulsive_cutoff_m = 4.0;       ///< no push beyond this centre distance [m], > 0
  double repulsive_max_speed_mps = 2.0;  ///< cap on the push [m/s], > 0
  double home_slowdown_m = 1.0;          ///< interactive: the return to the station slows inside this distance [m], >= 0

  template <class V>
  void visit_fields(V& v) {
    v.field("kind", kind, "how these obstacles move", motion_kind_names());
    v.field("share", share, "share of world.dynamic.count (shares sum to 1)", range::probability());
    v.field("size_m", size_m, "cube edge [m] (0 = world.dynamic's diagonals)", range::in(0.0, 1e3));
    v.field("speed_mps", speed_mps, "[min, max] speed [m/s] (null = world.dynamic's)", range::in(0.0, 100.0));
    v.field("vertical", vertical, "constant_velocity, waypoints, goal_seeking: move in 3-D");
    v.field("num_waypoints", num_waypoints, "waypoints: points of the loop", range::in(2, 1000));
    v.field("time_scale_s", time_scale_s, "trefoil: T in tau = t/T + phi [s]", range::in_open_closed(0.0, 1e6));
    v.field("phase_range", phase_range, "trefoil: phi drawn uniformly in [lo, hi] [rad]", range::in(-1e3, 1e3));
    v.field("scale_m", scale_m, "trefoil: size s of the knot [m]", range::in_open_closed(0.0, 1e3));
    v.field("center_min", center_min, "trefoil: lower corner of the centres [m] (null = fit the workspace)",
            range::in(-1e6, 1e6));
    v.field("center_max", center_max, "trefoil: upper corner of the centres [m]", range::in(-1e6, 1e6));
    v.field("repulsive_strength", repulsive_strength,
            "rotation, interactive: push f / d^k away from the nearest robot (null = 0 rotation, 1 interactive)",
            range::in(0.0, 1e3));
    v.field("repulsive_exponent", repulsive_exponent, "exponent k of the push", range::in(0.0, 10.0));
    v.field("repulsive_cutoff_m", repulsive_cutoff_m, "no push beyond this distance [m]", range::in_open_closed(0.0, 1e4));
    v.field("repulsive_max_speed_mps", repulsive_max_speed_mps, "cap on the push [m/s]", range::in_open_closed(0.0, 100.0));
    v.field("home_slowdown_m", home_slowdown_m, "interactive: slow-down radius of the return to the station [m]",
            range::in(0.0, 1e4));
  }
  void validate() const;
  /// The push strength this entry uses (its default depends on the kind).
  double strength() const;
};

/// A trefoil obstacle placed by hand (world.dynamic.trefoils), after the drawn obstacles.
struct ScriptedTrefoil {
  Eigen::Vector3d center = Eigen::Vector3d(0.0, 0.0, 1.0);  ///< x0, y0, z0 [m]
  double phase = 0.0;         ///< φ [rad]
  double time_scale_s = 5.2;  ///< T [s], > 0
  double scale_m = 1.0;       ///< s [m], > 0
  double size_m = 0.4;        ///< cube edge [m], > 0

  template <class V>
  void visit_fields(V& v) {
    v.field("center", center, "x0, y0, z0 of the knot [m]", range::in(-1e6, 1e6));
    v.field("phase", phase, "phi [rad]", range::in(-1e3, 1e3));
    v.field("time_scale_s", time_scale_s, "T in tau = t/T + phi [s]", range::in_open_closed(0.0, 1e6));
    v.field("scale_m", scale_m, "size s of the knot [m]", range::in_open_closed(0.0, 1e3));
    v.field("size_m", size_m, "cube edge [m]", range::in_open_closed(0.0, 1e3));
  }
  void validate() const;
};

/// Obstacle counts per entry of `motions` for `count` obstacles: floor(share * count) each, the
/// rest one by one to the largest fractional parts (list order on ties), so an entry of share 0
/// gets none and changes no other entry's count.
std::vector<int> motion_counts(const std::vector<MotionParams>& motions, int count);

/// Trefoil position and velocity at time t (the formula in this file's header).
struct Trefoil {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  double phase = 0.0, time_scale_s = 1.0, scale_m = 1.0;

  Eigen::Vector3d position(double t) const;
  Eigen::Vector3d velocity(double t) const;
};

/// The static boxes binned on an xy grid so that a moving box tests only its neighbours.
class StaticBoxGrid {
 public:
  StaticBoxGrid() = default;
  StaticBoxGrid(const Box3& workspace, const std::vector<Box3>& boxes);
  /// Calls f(box) for every static box that may overlap `b` (a box can be visited more than once).
  template <class F>
  void for_each_near(const Box3& b, F&& f) const {
    if (boxes_.empty()) return;
    const int i0 = column(b.min.x(), 0), i1 = column(b.max.x(), 0);
    const int j0 = column(b.min.y(), 1), j1 = column(b.max.y(), 1);
    for (int j = j0; j <= j1; ++j)
      for (int i = i0; i <= i1; ++i) {
        const std::size_t c = static_cast<std::size_t>(j) * static_cast<std::size_t>(nx_) + static_cast<std::size_t>(i);
        for (std::size_t k = start_[c]; k < start_[c + 1]; ++k) f(boxes_[items_[k]]);
      }
  }
  /// True when `b`'s interior overlaps a static box's interior.
  bool overlaps(const Box3& b) const;

 private:
  int column(double x, int axis) const;
  Eigen::Vector2d origin_ = Eigen::Vector2d::Zero();
  double cell_ = 1.0;
  int nx_ = 1, ny_ = 1;
  std::vector<Box3> boxes_;
  std::vector<std::size_t> start_;  ///< cell c holds items_[start_[c], start_[c + 1])
  std::vector<std::size_t> items_;
};

/// True when the interiors of two boxes overlap (touching faces do not).
bool interiors_overlap(const Box3& a, const Box3& b);

/// The state of a scripted (non-behaviour-model) motion, set at generation and advanced by
/// DynamicObstacleSet. Only the members of `kind` are used.
struct ScriptedMotion {
  MotionKind kind = MotionKind::Rotation;  ///< Rotation, Interactive: no script (the behaviour model moves it)
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();  ///< constant_velocity: current velocity [m/s]
  double speed_mps = 0.0;                  ///< waypoints, goal_seeking [m/s]
  std::vector<Eigen::Vector3d> waypoints;  ///< waypoints: the loop
  std::size_t next = 0;                    ///< waypoints: index of the point flown to
  Eigen::Vector3d goal = Eigen::Vector3d::Zero();  ///< goal_seeking: the point flown to
  Box3 goal_region;                        ///< goal_seeking: where centres of new goals are drawn
  Rng goal_rng{0};                         ///< goal_seeking: its own stream for new goals
  Trefoil trefoil;                         ///< trefoil
};

/// A centre drawn uniformly in `region` whose box of half extents `h` is free of static boxes
/// (rejection, at most `attempts` tries, then the last draw). Coordinates where the region is flat
/// are not drawn (no number taken from the stream).
Eigen::Vector3d draw_free_center(const Box3& region, const Eigen::Vector3d& h, const StaticBoxGrid& statics, Rng& rng,
                                 int attempts = 200);

/// One step of a straight flight towards `target` at `speed`: arrives exactly when the step's
/// travel reaches it. Returns true on arrival. `velocity` is set to the flight's velocity.
bool fly_towards(Eigen::Vector3d& p, const Eigen::Vector3d& target, double speed, double dt, Eigen::Vector3d& velocity);

/// One step of a constant-velocity box of half extents `h` centred at `p`: moves by dt·v unless
/// the moved box would leave the workspace or enter a static box its current box does not
/// overlap; then it stays and each velocity component towards what it would hit turns away
/// (a reflection; the box never penetrates).
void bounce_step(Eigen::Vector3d& p, Eigen::Vector3d& v, const Eigen::Vector3d& h, double dt, const Box3& workspace,
                 const StaticBoxGrid& statics);

}  // namespace mrnav::sim
