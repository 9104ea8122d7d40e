// SH-NDM: the safety-barrier-certificate filter (Wang, Ames & Egerstedt, T-RO 2017; DESIGN §6.3).
// Desired acceleration in, safe acceleration out: the minimally invasive QP
//   min |u − u_des|²  s.t. one barrier row per teammate / dynamic obstacle / nearby static box,
//                          |u_k| <= α,
// with cooperative shares for teammates, full responsibility for obstacles, Minkowski-sum boxes,
// a sampled-data margin, softened teammate rows and braking as fallbacks.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <utility>
#include <vector>

#include "mrnav/core/box.hpp"
#include "mrnav/core/fields.hpp"
#include "mrnav/core/types.hpp"
#include "mrnav/qp/problem.hpp"
#include "mrnav/qp/solver.hpp"
#include "mrnav/sh/barrier.hpp"
#include "mrnav/sh/safety_filter_counters.hpp"
#include "mrnav/sh/escape.hpp"
#include "mrnav/sh/small_qp.hpp"

namespace mrnav::sh {

// ---- parameters -------------------------------------------------------------------------------

/// Parameters of the SH filter. Defaults: the Hummingbird's planning figures (α = 3 m/s²,
/// v_max = 3 m/s, VehicleParams), its response times and a 200 Hz control loop.
struct SafetyFilterParams {
  double max_accel_mps2 = 3.0;        ///< α: per-axis bound |u_k| <= α and the ego's braking capability [m/s²], > 0
  double gamma = 1.0;                 ///< γ of the class-K function γh³ [s/m²], > 0
  double safety_margin_m = 0.1;       ///< δ: clearance kept between the (folded) boxes [m], >= 0
  double control_period_s = 0.005;    ///< Δt of the filter loop (zero-order hold) [s], > 0
  double max_speed_mps = 3.0;         ///< v_max, for the sampled-data inflation [m/s], >= 0
  /// Time constants with which the vehicle follows the command, for the escape's roll-outs
  /// (VehicleResponse): horizontal (in 3-D the tilt's; every axis in 2-D) and vertical (the
  /// thrust's) [s], >= 0 (0: at once). Defaults: the Hummingbird's, model::horizontal_response_s /
  /// vertical_response_s.
  double horizontal_response_s = 0.1 / 0.7;
  double vertical_response_s = 0.025;
  /// The second-order term τ₂ of the horizontal lag, τ₂ä + τȧ + a = u (in 3-D the tilt's: J/k_R
  /// of the attitude loop) [s²], >= 0 (0: first order). Default: the Hummingbird's,
  /// model::tilt_response_s2.
  double horizontal_response2_s2 = 0.007 / 0.7;
  double sampled_data_factor = 2.0;   ///< D_s = δ + factor · v_max · Δt (2: two agents at v_max), >= 0
  double teammate_slack_weight = 1e4; ///< ρ: penalty ½ρσ² per softened teammate row against ½|u − u_des|² (σ in m/s², ρ dimensionless), > 0
  int max_static_boxes = 16;          ///< K: at most this many static boxes (the nearest) get a row, >= 0
  double static_influence_margin_m = 1.5;  ///< extra radius beyond the stopping distance for static boxes [m], >= 0 (1.5: a box entering at 3 m/s has a nearly inactive row)
  double min_obstacle_alpha_fraction = 0.25;  ///< floor of α − ā_o, as a fraction of α, in an obstacle's barrier, in (0, 1]
  double row_tolerance_mps2 = 1e-6;   ///< a solution is accepted when every row and bound holds to this [m/s²], > 0
  double qp_feasibility_tol = 1e-9;   ///< qp::Options::feasibility_tol passed to the backend, > 0
  int qp_max_iterations = 200;        ///< qp::Options::max_iterations passed to the backend, > 0
  /// Undefined rows (d <= D_s): false = brake at once (DESIGN §6.3); true = a recovery row
  /// d̈ >= k_p (D_s − d) − k_v ḋ (same share / worst case) enters the QP instead, and braking
  /// happens only if that QP fails too. Braking alone leaves a robot that has come to rest
  /// inside the margin there for good (see tests/sh/scenes_test.cpp).
  bool recover_inside_margin = true;
  double recovery_gain_pos = 4.0;     ///< k_p of the recovery row [1/s²], > 0
  double recovery_gain_vel = 4.0;     ///< k_v of the recovery row [1/s], >= 0
  /// When the soft QP fails too: the acceleration (within the bounds) that minimises the weighted
  /// squared violation of every row — teammate rows weighted ρ, obstacle rows obstacle_slack_weight
  /// — instead of full braking. Braking stops a robot in the path of a moving obstacle that keeps
  /// coming; this moves it away as far as α allows (our addition to DESIGN §6.3's fallbacks).
  bool least_violation_fallback = true;
  double obstacle_slack_weight = 1e6;  ///< penalty on the squared slack of an obstacle row in that fallback, > 0
  /// In that fallback: roll the 3^DIM − 1 directions of {−1, 0, 1}^DIM forward against every
  /// row's box and the workspace (EscapeSearch); follow the first that gets clear, or else aim
  /// the fallback along the clearest. When obstacle rows conflict (a moving box closing on a
  /// pillar, the ground or other boxes with the robot between them) no trade between the rows
  /// moves the robot out; leaving does. See docs/safety-filter.md "Pinches".
  bool pinch_escape = true;
  /// Rows that keep the body's lean out of the gap to each near box (3-D only): a quadrotor
  /// tilts towards its acceleration, and its corners reach past the level box the barrier rows
  /// keep clear, by (|a_x| h_x + |a_y| h_y)/(g + a_z) upwards and downwards and |a_x| h_z/(g + a_z)
  /// sideways, to first order. See docs/safety-filter.md "The body's lean".
  bool lean_rows = true;

  /// The tuning fields. α, v_max, the response times and Δt are not among them: they are the
  /// vehicle's figures and the control loop's period, which the on-board stack sets
  /// (robot::OnboardStack::complete).
  template <class V>
  void visit_fields(V& v) {
    v.field("gamma", gamma, "gain γ of the class-K function γh³ [s/m²]", range::in_open_closed(0.0, 1e6));
    v.field("safety_margin_m", safety_margin_m, "clearance δ kept between the Minkowski-summed boxes [m]", range::in(0.0, 1e3));
    v.field("sampled_data_factor", sampled_data_factor, "D_s = δ + factor · v_max · Δt", range::in(0.0, 1e3));
    v.field("teammate_slack_weight", teammate_slack_weight, "penalty ρ on the squared slack of a softened teammate row", range::in_open_closed(0.0, 1e12));
    v.field("max_static_boxes", max_static_boxes, "K: rows for at most this many nearest static boxes", range::in(0, 1000));
    v.field("static_influence_margin_m", static_influence_margin_m, "static boxes within D_s + v²/(2α) + vΔt + this get rows [m]", range::in(0.0, 1e3));
    v.field("min_obstacle_alpha_fraction", min_obstacle_alpha_fraction, "floor of α − ā_o in an obstacle's barrier, as a fraction of α", range::in_open_closed(0.0, 1.0));
    v.field("row_tolerance_mps2", row_tolerance_mps2, "violation of a row or bound accepted in a QP solution [m/s²]", range::in_open_closed(0.0, 1.0));
    v.field("qp_feasibility_tol", qp_feasibility_tol, "feasibility tolerance passed to the QP backend", range::in_open_closed(0.0, 1.0));
    v.field("qp_max_iterations", qp_max_iterations, "iteration limit passed to the QP backend", range::in(1, 1e4));
    v.field("recover_inside_margin", recover_inside_margin, "inside D_s: recovery row in the QP (true) or braking at once (false, DESIGN §6.3)");
    v.field("recovery_gain_pos", recovery_gain_pos, "k_p of the recovery row d̈ >= k_p (D_s − d) − k_v ḋ [1/s²]", range::in_open_closed(0.0, 1e4));
    v.field("recovery_gain_vel", recovery_gain_vel, "k_v of the recovery row [1/s]", range::in(0.0, 1e4));
    v.field("least_violation_fallback", least_violation_fallback, "when the soft QP fails: least weighted violation of all rows (true) or braking (false, DESIGN §6.3)");
    v.field("obstacle_slack_weight", obstacle_slack_weight, "penalty on the squared slack of obstacle rows in the least-violation fallback", range::in_open_closed(0.0, 1e12));
    v.field("pinch_escape", pinch_escape, "in the least-violation fallback: escape along the first of 78 roll-outs (26 cube directions, at full α or as short steps) that gets clear, else the clearest that touches nothing, else aim along the clearest");
    v.field("lean_rows", lean_rows, "3-D: rows that keep the body's first-order lean towards its acceleration within each near box's clearance, less 1 cm");
  }
};

/// D_s = δ + factor · v_max · Δt: the distance below which a row is undefined [m].
inline double safety_distance(const SafetyFilterParams& p) {
  return p.safety_margin_m + p.sampled_data_factor * p.max_speed_mps * p.control_period_s;
}

/// Influence radius of static boxes at the given speed: D_s + v²/(2α) + v·Δt + margin [m],
/// measured as the distance from the ego centre to a static box grown by the ego's half extents.
inline double influence_radius(const SafetyFilterParams& p, double speed_mps) {
  const double v = std::abs(speed_mps);
  return safety_distance(p) + v * v / (2.0 * p.max_accel_mps2) + v * p.control_period_s +
         p.static_influence_margin_m;
}

/// Radius for a map query by distance from the ego centre to the (un-grown) box, e.g.
/// StaticMap::nearest_boxes(position, K = max_static_boxes, radius): influence_radius plus the
/// ego's half diagonal, so that every box the filter would keep is returned.
template <typename T, unsigned DIM>
double static_query_radius(const SafetyFilterParams& p, double speed_mps, const VectorDIM<T, DIM>& half_extents) {
  return influence_radius(p, speed_mps) + static_cast<double>(half_extents.norm());
}

// ---- input and output -------------------------------------------------------------------------

/// A sensed teammate or dynamic obstacle: centre, velocity, box half extents.
template <typename T, unsigned DIM>
struct Agent {
  VectorDIM<T, DIM> position = VectorDIM<T, DIM>::Zero();      ///< box centre [m]
  VectorDIM<T, DIM> velocity = VectorDIM<T, DIM>::Zero();      ///< [m/s]
  VectorDIM<T, DIM> half_extents = VectorDIM<T, DIM>::Zero();  ///< [m], >= 0
  /// Teammates: their α (they run the same filter) [m/s²]; <= 0 means unknown, and the teammate
  /// is then treated as a non-cooperative obstacle with ā = 0. Dynamic obstacles: the per-axis
  /// bound ā of their acceleration (worst case), default 0 (constant velocity).
  T max_accel = T(0);
};

template <typename T, unsigned DIM>
struct SafetyFilterInput {
  VectorDIM<T, DIM> desired_acceleration = VectorDIM<T, DIM>::Zero();  ///< from the controller, world frame, gravity removed [m/s²]
  VectorDIM<T, DIM> position = VectorDIM<T, DIM>::Zero();      ///< ego box centre [m]
  VectorDIM<T, DIM> velocity = VectorDIM<T, DIM>::Zero();      ///< ego velocity [m/s]
  /// The acceleration the vehicle realises now, world frame, gravity removed [m/s²]: it follows
  /// the safe acceleration with a lag (SafetyFilterParams::horizontal_response_s), and the escape
  /// rolls out from it.
  VectorDIM<T, DIM> acceleration = VectorDIM<T, DIM>::Zero();
  /// The rate of that acceleration now [m/s³] (for a quadrotor, the thrust times the rate of its
  /// thrust axis), where the escape's roll-out starts from; zero when unknown.
  VectorDIM<T, DIM> jerk = VectorDIM<T, DIM>::Zero();
  VectorDIM<T, DIM> half_extents = VectorDIM<T, DIM>::Zero();  ///< ego box half extents [m]
  View<Agent<T, DIM>> teammates;          ///< sensed teammates (cooperative)
  View<Agent<T, DIM>> dynamic_obstacles;  ///< sensed dynamic obstacles (full responsibility)
  View<AlignedBox<T, DIM>> static_boxes;  ///< nearby static boxes (see static_query_radius)
  /// Where the ego box must stay (an empty box: nowhere in particular). Each face within the
  /// influence radius gets a row as a static obstacle would, the ground (min z) included; faces
  /// do not count against max_static_boxes.
  AlignedBox<T, DIM> workspace = AlignedBox<T, DIM>::empty();
};

/// What the filter did with the desired acceleration.
enum class Outcome {
  Unchanged,          ///< u_des satisfied every row and bound: returned bit-exact
  Modified,           ///< the hard QP's solution
  SoftenedTeammates,  ///< hard QP infeasible; teammate rows softened (slack), others hard
  Recovering,         ///< inside the margin of some pair (recovery rows), QP solved (hard or soft)
  Braking,            ///< undefined row without recovery, soft QP infeasible too, or invalid input: full braking
  LeastViolation,     ///< soft QP infeasible too: least weighted violation of every row within the bounds
};

constexpr const char* to_string(Outcome o) {
  switch (o) {
    case Outcome::Unchanged: return "unchanged";
    case Outcome::Modified: return "modified";
    case Outcome::SoftenedTeammates: return "softened_teammates";
    case Outcome::Recovering: return "recovering";
    case Outcome::Braking: return "braking";
    case Outcome::LeastViolation: return "least_violation";
  }
  return "unknown";
}

template <typename T, unsigned DIM>
struct SafetyFilterOutput {
  VectorDIM<T, DIM> safe_acceleration = VectorDIM<T, DIM>::Zero();  ///< [m/s²]
  Outcome outcome = Outcome::Unchanged;
  int rows = 0;                ///< rows built (teammates + dynamic obstacles + selected static boxes)
  int undefined_rows = 0;      ///< pairs with d <= D_s (recovery rows, or none and braking)
  T max_row_violation = T(0);  ///< max(0, max over the built rows of aᵀu − b) at the returned u [m/s²]
  T min_barrier = std::numeric_limits<T>::infinity();   ///< min h over the built rows [m/s]
  T min_distance = std::numeric_limits<T>::infinity();  ///< min folded-box distance over all pairs [m]
  qp::Status qp_status = qp::Status::Optimal;  ///< status of the last QP solved (Optimal if none)
  int qp_iterations = 0;       ///< iterations of the QPs solved in this call
};

/// Which list a row came from (a Workspace row's source is its face: 2k for min along axis k,
/// 2k + 1 for max; a Lean row's source is the index of the barrier row it guards).
enum class RowKind { Teammate, DynamicObstacle, StaticObstacle, Workspace, Lean };

/// One row aᵀu <= rhs of the last filter call (a = −n; for teammates rhs is the ego's share).
template <typename T, unsigned DIM>
struct BarrierRow {
  VectorDIM<T, DIM> a = VectorDIM<T, DIM>::Zero();
  T rhs = T(0);
  RowKind kind = RowKind::StaticObstacle;
  int source = 0;  ///< index into the input list of its kind
  T distance = T(0);
  T h = T(0);            ///< NaN for a recovery row, +inf for a Lean row
  bool recovery = false;  ///< a recovery row of an undefined pair (d <= D_s)
};

// ---- the filter -------------------------------------------------------------------------------

/// One filter per robot (it owns its scratch buffers, its counters and the escape under way;
/// not thread-safe). Nothing throws in filter(); nothing is allocated once the largest row counts
/// have been seen (or reserved with reserve()).
///
/// filter() builds one row per teammate, dynamic obstacle and selected static box, then runs a
/// chain of stages until one gives an acceptable acceleration: u_des itself, the hard QP, the QP
/// with softened teammate rows, the least-violation stage (an escape roll-out that gets clear, or
/// else the least-violation QP aimed along the clearest one), and braking. The three QPs share one layout (the DIM
/// accelerations, then one slack per softened row) and one fill routine.
template <typename T, unsigned DIM>
class SafetyFilter {
 public:
  using Vector = VectorDIM<T, DIM>;
  using Box = AlignedBox<T, DIM>;
  using Input = SafetyFilterInput<T, DIM>;
  using Output = SafetyFilterOutput<T, DIM>;
  using Row = BarrierRow<T, DIM>;
  /// The lean's scale [m/s²], the one the escape's roll-outs tilt by.
  static constexpr double kGravity = EscapeSearch<T, DIM>::kGravity;
  /// Clearance the lean rows keep [m]: what the escape counts as touching nothing.
  static constexpr double kLeanMarginM = EscapeSearch<T, DIM>::kStayOutM;

  /// `solver`: the QP backend, not owned (must outlive the filter); nullptr = the built-in
  /// SmallQpSolver. @throws mrnav::ConfigError for parameters out of range.
  explicit SafetyFilter(const SafetyFilterParams& params = {}, qp::Solver* solver = nullptr)
      : params_(params), external_(solver) {
    check_fields(params_, "sh");
    check_vehicle_fields(params_);
    margin_ = static_cast<T>(safety_distance(params_));
    alpha_ = static_cast<T>(params_.max_accel_mps2);
    options_.feasibility_tol = params_.qp_feasibility_tol;
    options_.max_iterations = params_.qp_max_iterations;
    reserve(8, 16, params_.max_static_boxes);
  }

  /// α, v_max, the response times and Δt are not scenario keys (check_fields does not see them):
  /// checked here.
  static void check_vehicle_fields(const SafetyFilterParams& p) {
    const auto bad = [](const char* key, const char* want) {
      throw ConfigError(std::string("expected ") + want, {}, 0, 0, std::string("sh.") + key);
    };
    if (!(p.max_accel_mps2 > 0.0 && p.max_accel_mps2 <= 1e4)) bad("max_accel_mps2", "α in (0, 1e4] m/s²");
    if (!(p.max_speed_mps >= 0.0 && p.max_speed_mps <= 1e3)) bad("max_speed_mps", "v_max in [0, 1e3] m/s");
    if (!(p.control_period_s > 0.0 && p.control_period_s <= 1.0)) bad("control_period_s", "Δt in (0, 1] s");
    if (!(p.horizontal_response_s >= 0.0 && p.horizontal_response_s <= 10.0)) bad("horizontal_response_s", "τ in [0, 10] s");
    if (!(p.vertical_response_s >= 0.0 && p.vertical_response_s <= 10.0)) bad("vertical_response_s", "τ in [0, 10] s");
    if (!(p.horizontal_response2_s2 >= 0.0 && p.horizontal_response2_s2 <= 10.0))
      bad("horizontal_response2_s2", "τ₂ in [0, 10] s²");
  }

  /// Pre-sizes the buffers (optional: they also grow on first use).
  void reserve(int teammates, int dynamic_obstacles, int static_boxes) {
    const int statics = std::min(static_boxes, params_.max_static_boxes);
    ensure_capacity(teammates + dynamic_obstacles + statics, teammates);
    if (static_cast<int>(statics_.capacity()) < static_boxes) statics_.reserve(static_boxes);
  }

  /// The safe acceleration for one control tick.
  Output filter(const Input& in);

  const SafetyFilterParams& params() const { return params_; }
  const SafetyFilterCounters& counters() const { return counters_; }
  void reset_counters() { counters_ = SafetyFilterCounters{}; }
  /// Rows of the last filter() call (teammates, then dynamic obstacles, then static boxes).
  const std::vector<Row>& rows() const { return rows_; }
  /// D_s [m].
  T safety_distance_m() const { return margin_; }
  const char* solver_name() const { return solver().name(); }

 private:
  /// One of the filter's QPs: variables u (DIM), then `slacks` slack variables σ >= 0, one per
  /// softened row, with the rows written into it by the last fill.
  struct SlackQp {
    qp::Problem problem;
    qp::Result result;
    int used = 0;  ///< rows written by the last fill_qp (the rest have b = +inf)
  };
  struct StaticCandidate {
    BarrierState<T, DIM> state;
    int index;
  };

  qp::Solver& solver() {
    if (external_) return *external_;
    return own_solver_;
  }
  const qp::Solver& solver() const {
    if (external_) return *external_;
    return own_solver_;
  }

  // Rows (rows_: teammates first, then dynamic obstacles, static boxes, the workspace's faces
  // and the lean rows).
  void add_rows(const Input& in, Output& out);
  void add_teammate_rows(const Input& in, Output& out);
  void add_dynamic_obstacle_rows(const Input& in, Output& out);
  void add_static_rows(const Input& in, Output& out);
  void add_workspace_rows(const Input& in, Output& out);
  void add_lean_rows(const Input& in);
  /// Face `face` of the workspace as a slab just outside it, wider than the workspace along the
  /// other axes, so that the folded-box barrier measures the distance to that face.
  static Box face_slab(const Box& workspace, int face);
  BarrierState<T, DIM> agent_barrier(const Input& in, const Agent<T, DIM>& other, T pair_alpha) const;
  bool admits_row(const BarrierState<T, DIM>& s, Output& out) const;
  T pair_rhs(const BarrierState<T, DIM>& s, T pair_alpha) const;
  T recovery_rhs(const BarrierState<T, DIM>& s) const;
  void add_row(const BarrierState<T, DIM>& s, T rhs, RowKind kind, int source);

  // The stages, in the order filter() tries them.
  bool must_brake(const Input& in, const Output& out);
  bool desired_is_safe(const Vector& desired) const;
  bool solve_hard(const Vector& desired, Output& out, Vector& u);
  bool solve_softened(const Vector& desired, Output& out, Vector& u);
  bool solve_least_violation(const Input& in, Output& out, Vector& u);
  bool continue_escape(const Input& in, Vector& u);
  /// Consecutive feasible hard QPs that end an escape under way: one response time of the vehicle.
  int release_ticks() const {
    return std::max(1, static_cast<int>(std::ceil(params_.horizontal_response_s / params_.control_period_s)));
  }
  /// The escape candidate (EscapeSearch) of this call, rolled out against every row's box.
  int escape(const Input& in);
  /// The box of a row's source (a face's slab for the workspace), not grown; its velocity.
  Box row_box(const Input& in, const Row& r, Vector& velocity) const;
  Vector brake(const Vector& velocity) const;
  Output finish(const Input& in, Outcome o, const Vector& u, Output& out);

  // The QPs.
  void ensure_capacity(int rows, int teammates);
  void size_qp(SlackQp& qp, int slacks, double slack_weight);
  void fill_qp(SlackQp& qp, const Vector& desired, int slack_rows);
  bool solve_qp(SlackQp& qp, Output& out, Vector& u);
  bool accept(const Vector& u, bool softened) const;  // rows (less the teammate slacks when softened) and bounds
  T row_violation(const Vector& u) const;

  SafetyFilterParams params_;
  qp::Solver* external_ = nullptr;
  SmallQpSolver own_solver_;
  qp::Options options_;
  T margin_ = T(0);
  T alpha_ = T(0);
  SafetyFilterCounters counters_;

  std::vector<Row> rows_;
  int team_rows_ = 0;                     // rows_ of teammates (the first ones)
  std::vector<StaticCandidate> statics_;  // static boxes in range
  int row_capacity_ = 0, team_capacity_ = 0;
  SlackQp hard_;             // no slack
  SlackQp softened_;         // a slack per teammate row, weight ρ
  SlackQp least_violation_;  // a slack per row, weights set per call
  EscapeSearch<T, DIM> escape_search_;
  int escaping_ = -1, escaped_ = -1;  // this call's escape candidate; the previous call's (< 0: none)
  int hard_streak_ = 0;                // consecutive calls whose hard QP solved
  int searched_ = -2;                  // this call's escape search, when it already ran (-2: not yet)
  Vector escape_anchor_ = Vector::Zero();  // where the escape under way began (its steps' origin)
};

// ---- implementation ---------------------------------------------------------------------------

template <typename T, unsigned DIM>
typename SafetyFilter<T, DIM>::Output SafetyFilter<T, DIM>::filter(const Input& in) {
  ++counters_.calls;
  escaped_ = escaping_;  // the previous call's escape, kept while it lasts (EscapeSearch::choose)
  escaping_ = -1;
  searched_ = -2;
  Output out;
  out.safe_acceleration = in.desired_acceleration;
  add_rows(in, out);
  if (must_brake(in, out)) return finish(in, Outcome::Braking, brake(in.velocity), out);
  const Vector& desired = in.desired_acceleration;
  if (desired_is_safe(desired)) return finish(in, Outcome::Unchanged, desired, out);
  const bool recovering = out.undefined_rows > 0;
  Vector u;
  const bool hard = solve_hard(desired, out, u);
  hard_streak_ = hard ? hard_streak_ + 1 : 0;
  if (!(hard && hard_streak_ >= release_ticks()) && continue_escape(in, u))
    return finish(in, Outcome::LeastViolation, u, out);
  if (hard) return finish(in, recovering ? Outcome::Recovering : Outcome::Modified, u, out);
  if (solve_softened(desired, out, u))
    return finish(in, recovering ? Outcome::Recovering : Outcome::SoftenedTeammates, u, out);
  if (solve_least_violation(in, out, u)) return finish(in, Outcome::LeastViolation, u, out);
  return finish(in, Outcome::Braking, brake(in.velocity), out);
}

// ---- rows ----

template <typename T, unsigned DIM>
void SafetyFilter<T, DIM>::add_rows(const Input& in, Output& out) {
  rows_.clear();
  const int teammates = static_cast<int>(in.teammates.size);
  const int dynamics = static_cast<int>(in.dynamic_obstacles.size);
  ensure_capacity(teammates + dynamics + std::min(params_.max_static_boxes, static_cast<int>(in.static_boxes.size)) +
                      2 * static_cast<int>(DIM),
                  teammates);
  add_teammate_rows(in, out);
  team_rows_ = static_cast<int>(rows_.size());
  add_dynamic_obstacle_rows(in, out);
  add_static_rows(in, out);
  add_workspace_rows(in, out);
  add_lean_rows(in);
  out.rows = static_cast<int>(rows_.size());
  for (const Row& r : rows_)
    if (!r.recovery) out.min_barrier = std::min(out.min_barrier, r.h);
}

template <typename T, unsigned DIM>
void SafetyFilter<T, DIM>::add_teammate_rows(const Input& in, Output& out) {
  // Cooperative share α/(α + α_j) of the pair row (the full row if α_j is unknown).
  for (int j = 0; j < static_cast<int>(in.teammates.size); ++j) {
    const Agent<T, DIM>& other = in.teammates[j];
    const bool cooperative = other.max_accel > T(0);
    const T a_pair = cooperative ? alpha_ + other.max_accel : alpha_;
    const BarrierState<T, DIM> s = agent_barrier(in, other, a_pair);
    if (!admits_row(s, out)) continue;
    T rhs = pair_rhs(s, a_pair);
    if (cooperative) rhs *= alpha_ / a_pair;
    add_row(s, rhs, RowKind::Teammate, j);
  }
}

template <typename T, unsigned DIM>
void SafetyFilter<T, DIM>::add_dynamic_obstacle_rows(const Input& in, Output& out) {
  // Full responsibility, worst case over |a_o,k| <= ā_o.
  for (int j = 0; j < static_cast<int>(in.dynamic_obstacles.size); ++j) {
    const Agent<T, DIM>& other = in.dynamic_obstacles[j];
    const T a_bar = std::max(T(0), other.max_accel);
    const T a_eff = std::max(alpha_ - a_bar, static_cast<T>(params_.min_obstacle_alpha_fraction) * alpha_);
    const BarrierState<T, DIM> s = agent_barrier(in, other, a_eff);
    if (!admits_row(s, out)) continue;
    const T rhs = pair_rhs(s, a_eff) - a_bar * s.normal.template lpNorm<1>();
    add_row(s, rhs, RowKind::DynamicObstacle, j);
  }
}

template <typename T, unsigned DIM>
void SafetyFilter<T, DIM>::add_static_rows(const Input& in, Output& out) {
  // The K nearest boxes within the influence radius, full responsibility. Boxes in range keep
  // their input order when there are at most K of them.
  statics_.clear();
  const Vector ego = in.half_extents.cwiseAbs();
  const T radius = static_cast<T>(influence_radius(params_, static_cast<double>(in.velocity.norm())));
  for (int j = 0; j < static_cast<int>(in.static_boxes.size); ++j) {
    const Box& b = in.static_boxes[j];
    const Vector centre = (b.min + b.max) / T(2);
    const Vector e = (b.max - b.min) / T(2) + ego;
    const BarrierState<T, DIM> s = evaluate_barrier_centred<T, DIM>(in.position - centre, e, in.velocity, alpha_, margin_);
    if (s.distance <= radius) statics_.push_back(StaticCandidate{s, j});
  }
  const std::size_t k = std::min(statics_.size(), static_cast<std::size_t>(params_.max_static_boxes));
  if (statics_.size() > k)
    std::partial_sort(statics_.begin(), statics_.begin() + static_cast<std::ptrdiff_t>(k), statics_.end(),
                      [](const StaticCandidate& x, const StaticCandidate& y) {
                        return x.state.distance < y.state.distance ||
                               (x.state.distance == y.state.distance && x.index < y.index);
                      });
  for (std::size_t c = 0; c < k; ++c) {
    const BarrierState<T, DIM>& s = statics_[c].state;
    if (!admits_row(s, out)) continue;
    add_row(s, pair_rhs(s, alpha_), RowKind::StaticObstacle, statics_[c].index);
  }
}

template <typename T, unsigned DIM>
typename SafetyFilter<T, DIM>::Box SafetyFilter<T, DIM>::face_slab(const Box& workspace, int face) {
  const unsigned axis = static_cast<unsigned>(face / 2);
  const T reach = (workspace.max - workspace.min).maxCoeff() + T(1);
  Box slab(workspace.min - Vector::Constant(reach), workspace.max + Vector::Constant(reach));
  if (face % 2 == 0) slab.max[axis] = workspace.min[axis];
  else slab.min[axis] = workspace.max[axis];
  return slab;
}

template <typename T, unsigned DIM>
void SafetyFilter<T, DIM>::add_workspace_rows(const Input& in, Output& out) {
  // The faces in reach, full responsibility, as static obstacles.
  if (in.workspace.is_empty()) return;
  const Vector ego = in.half_extents.cwiseAbs();
  const T radius = static_cast<T>(influence_radius(params_, static_cast<double>(in.velocity.norm())));
  for (int face = 0; face < 2 * static_cast<int>(DIM); ++face) {
    const Box b = face_slab(in.workspace, face);
    const BarrierState<T, DIM> s = evaluate_barrier_centred<T, DIM>(in.position - (b.min + b.max) / T(2),
                                                                     (b.max - b.min) / T(2) + ego, in.velocity,
                                                                     alpha_, margin_);
    if (s.distance > radius || !admits_row(s, out)) continue;
    add_row(s, pair_rhs(s, alpha_), RowKind::Workspace, face);
  }
}

template <typename T, unsigned DIM>
void SafetyFilter<T, DIM>::add_lean_rows(const Input& in) {
  // Along a row's normal n the lean adds (c_x|a_x| + c_y|a_y|)/(g + a_z), c_x = |n_x| h_z + |n_z| h_x
  // (c_y alike). Keeping it within the row's clearance d, less kLeanMarginM (teammates: half of
  // it, the other body leans too), is linear in u for each pair of signs:
  //   ±c_x u_x ± c_y u_y − room·u_z <= g·room.
  // u = (0, 0, u_z) meets every such row, so they never empty the bounds. A row that cannot bind
  // anywhere within them (|u_x| = |u_y| = α, u_z = −α) is left out.
  if constexpr (DIM == 3) {
    if (!params_.lean_rows) return;
    const Vector h = in.half_extents.cwiseAbs();
    const T g = static_cast<T>(kGravity), margin = static_cast<T>(kLeanMarginM);
    const int barriers = static_cast<int>(rows_.size());
    ensure_capacity(5 * barriers, team_rows_);
    for (int i = 0; i < barriers; ++i) {
      const Vector n = rows_[i].a.cwiseAbs();
      const T share = rows_[i].kind == RowKind::Teammate ? T(0.5) : T(1);
      const T room = std::max(T(0), share * (rows_[i].distance - margin));
      const T cx = n[0] * h[2] + n[2] * h[0], cy = n[1] * h[2] + n[2] * h[1];
      if (!std::isfinite(room) || (cx + cy) * alpha_ <= (g - alpha_) * room) continue;
      for (int signs = 0; signs < 4; ++signs) {
        Row r;
        r.a = Vector((signs & 1) ? -cx : cx, (signs & 2) ? -cy : cy, -room);
        r.rhs = g * room;
        r.kind = RowKind::Lean;
        r.source = i;
        r.distance = rows_[i].distance;
        r.h = std::numeric_limits<T>::infinity();
        rows_.push_back(r);
      }
    }
  } else {
    (void)in;
  }
}

template <typename T, unsigned DIM>
BarrierState<T, DIM> SafetyFilter<T, DIM>::agent_barrier(const Input& in, const Agent<T, DIM>& other, T pair_alpha) const {
  // The pair's relative state, their boxes folded into one (Minkowski sum) around the ego.
  const Vector e = in.half_extents.cwiseAbs() + other.half_extents.cwiseAbs();
  return evaluate_barrier_centred<T, DIM>(in.position - other.position, e, in.velocity - other.velocity, pair_alpha,
                                          margin_);
}

template <typename T, unsigned DIM>
bool SafetyFilter<T, DIM>::admits_row(const BarrierState<T, DIM>& s, Output& out) const {
  // Every pair counts towards the distances; an undefined one (d <= D_s) gets a recovery row, or
  // none when the filter brakes at once.
  out.min_distance = std::min(out.min_distance, s.distance);
  if (!s.defined) ++out.undefined_rows;
  return s.defined || params_.recover_inside_margin;
}

template <typename T, unsigned DIM>
T SafetyFilter<T, DIM>::pair_rhs(const BarrierState<T, DIM>& s, T pair_alpha) const {
  return s.defined ? barrier_row_rhs<T, DIM>(s, pair_alpha, static_cast<T>(params_.gamma)) : recovery_rhs(s);
}

template <typename T, unsigned DIM>
T SafetyFilter<T, DIM>::recovery_rhs(const BarrierState<T, DIM>& s) const {
  // −nᵀΔu <= k_v ḋ − k_p (D_s − d)  <=>  nᵀΔu >= k_p (D_s − d) − k_v ḋ (κ >= 0 dropped).
  return static_cast<T>(params_.recovery_gain_vel) * s.distance_rate -
         static_cast<T>(params_.recovery_gain_pos) * (margin_ - s.distance);
}

template <typename T, unsigned DIM>
void SafetyFilter<T, DIM>::add_row(const BarrierState<T, DIM>& s, T rhs, RowKind kind, int source) {
  Row r;
  r.a = -s.normal;
  r.rhs = rhs;
  r.kind = kind;
  r.source = source;
  r.distance = s.distance;
  r.h = s.h;
  r.recovery = !s.defined;
  rows_.push_back(r);
}

// ---- stages ----

template <typename T, unsigned DIM>
bool SafetyFilter<T, DIM>::must_brake(const Input& in, const Output& out) {
  // Non-finite input, or an undefined row without recovery: no QP is worth solving.
  if (!in.desired_acceleration.allFinite() || !in.position.allFinite() || !in.velocity.allFinite() ||
      !in.half_extents.allFinite()) {
    ++counters_.invalid_input;
    return true;
  }
  if (out.undefined_rows > 0) {
    ++counters_.undefined;
    if (!params_.recover_inside_margin) return true;
  }
  for (const Row& r : rows_)
    if (!std::isfinite(r.rhs)) {
      ++counters_.invalid_input;
      return true;
    }
  return false;
}

template <typename T, unsigned DIM>
bool SafetyFilter<T, DIM>::desired_is_safe(const Vector& desired) const {
  // Exact comparisons, no tolerance: u_des is then returned bit for bit.
  for (unsigned k = 0; k < DIM; ++k)
    if (!(std::abs(desired[k]) <= alpha_)) return false;
  for (const Row& r : rows_)
    if (!(r.a.dot(desired) <= r.rhs)) return false;
  return true;
}

template <typename T, unsigned DIM>
bool SafetyFilter<T, DIM>::solve_hard(const Vector& desired, Output& out, Vector& u) {
  fill_qp(hard_, desired, 0);
  if (solve_qp(hard_, out, u)) {
    if (accept(u, false)) return true;
    ++counters_.rejected;
  }
  ++counters_.infeasible;
  return false;
}

template <typename T, unsigned DIM>
bool SafetyFilter<T, DIM>::solve_softened(const Vector& desired, Output& out, Vector& u) {
  // Slack σ_j >= 0 on each teammate row, penalty ρσ²; obstacle rows and bounds stay hard.
  if (team_rows_ == 0) return false;
  fill_qp(softened_, desired, team_rows_);
  if (!solve_qp(softened_, out, u)) return false;
  if (accept(u, true)) return true;
  ++counters_.rejected;
  return false;
}

template <typename T, unsigned DIM>
bool SafetyFilter<T, DIM>::solve_least_violation(const Input& in, Output& out, Vector& u) {
  // Slack on every row (teammates ρ, obstacles obstacle_slack_weight), bounds hard. Always
  // feasible; a solution is accepted when it is finite (it is within the bounds). With the escape
  // on, a way out that gets clear answers instead, and otherwise the QP aims along the best one.
  constexpr int n = static_cast<int>(DIM);
  const int m = static_cast<int>(rows_.size());
  if (!params_.least_violation_fallback || m == 0) return false;
  escaping_ = !params_.pinch_escape ? -1 : searched_ != -2 ? searched_ : escape(in);
  if (escaping_ >= 0 && (escape_search_.gets_clear(escaping_) || escape_search_.stays_out(escaping_))) {
    // The roll-out keeps D_s from every box, or at least touches none, where the rows, each a
    // linearisation at the current state, conflict: follow it rather than trade the rows, whose
    // answer the roll-out has not checked.
    u = escape_search_.acceleration(escaping_).cwiseMax(-alpha_).cwiseMin(alpha_);
    ++counters_.pinch_escapes;
    return true;
  }
  qp::Problem& p = least_violation_.problem;
  for (int i = 0; i < m; ++i)
    p.H(n + i, n + i) = rows_[i].kind == RowKind::Teammate ? params_.teammate_slack_weight : params_.obstacle_slack_weight;
  for (int i = m; i < least_violation_.used; ++i) p.H(n + i, n + i) = 1.0;  // unused slack: any positive weight (it stays 0)
  fill_qp(least_violation_, in.desired_acceleration, m);
  if (escaping_ >= 0) {
    const Vector d = EscapeSearch<T, DIM>::direction(escaping_);
    for (int k = 0; k < n; ++k)
      if (d[k] != T(0)) p.g[k] = -static_cast<double>(d[k] * alpha_);
  }
  if (!solve_qp(least_violation_, out, u) || !u.allFinite()) return false;
  if (escaping_ >= 0) ++counters_.pinch_escapes;
  return true;
}

template <typename T, unsigned DIM>
bool SafetyFilter<T, DIM>::continue_escape(const Input& in, Vector& u) {
  // An escape under way goes on, ahead of a hard QP that has solved for less than one response
  // time, until its way out keeps D_s from everything over the whole roll-out (the pinch is
  // behind it) or no way out gets clear or stays out. Near the edge of feasibility the hard QP
  // solves on one tick and fails on the next; its answer there only brakes, so alternating with
  // the escape realises neither, and the escape would start afresh each time it came back,
  // without its hysteresis and its anchor. A conflict gone for a response time is gone: the
  // rows take over again, rather than an escape sliding on along a wall.
  if (escaped_ < 0 || !params_.least_violation_fallback || !params_.pinch_escape || rows_.empty()) return false;
  escaping_ = searched_ = escape(in);
  if (escaping_ >= 0 && escape_search_.min_clearance(escaping_) < margin_ &&
      (escape_search_.gets_clear(escaping_) || escape_search_.stays_out(escaping_))) {
    u = escape_search_.acceleration(escaping_).cwiseMax(-alpha_).cwiseMin(alpha_);
    ++counters_.pinch_escapes;
    return true;
  }
  escaping_ = -1;
  return false;
}

template <typename T, unsigned DIM>
typename SafetyFilter<T, DIM>::Box SafetyFilter<T, DIM>::row_box(const Input& in, const Row& r, Vector& velocity) const {
  velocity = Vector::Zero();
  switch (r.kind) {
    case RowKind::StaticObstacle: return in.static_boxes[r.source];
    case RowKind::Workspace: return face_slab(in.workspace, r.source);
    case RowKind::Teammate: {
      const Agent<T, DIM>& a = in.teammates[r.source];
      velocity = a.velocity;
      return Box(a.position - a.half_extents.cwiseAbs(), a.position + a.half_extents.cwiseAbs());
    }
    case RowKind::DynamicObstacle: break;
    case RowKind::Lean: return row_box(in, rows_[r.source], velocity);
  }
  const Agent<T, DIM>& o = in.dynamic_obstacles[r.source];
  velocity = o.velocity;
  return Box(o.position - o.half_extents.cwiseAbs(), o.position + o.half_extents.cwiseAbs());
}

template <typename T, unsigned DIM>
int SafetyFilter<T, DIM>::escape(const Input& in) {
  // Every row's box moves on at its velocity: teammates', moving obstacles' and static boxes'
  // (the workspace's faces are the search's workspace).
  const Vector ego = in.half_extents.cwiseAbs();
  Vector response = Vector::Constant(static_cast<T>(params_.horizontal_response_s));
  if (DIM == 3) response[DIM - 1] = static_cast<T>(params_.vertical_response_s);
  const Vector response2 = Vector::Constant(static_cast<T>(params_.horizontal_response2_s2));
  const bool known = in.acceleration.allFinite() && in.jerk.allFinite();
  const Vector acceleration = known ? in.acceleration : Vector::Zero();
  const Vector jerk = known ? in.jerk : Vector::Zero();
  if (escaped_ < 0) escape_anchor_ = in.position;
  escape_search_.begin({in.position, in.velocity, ego, in.workspace, acceleration, escape_anchor_, jerk},
                       {alpha_, static_cast<T>(params_.max_speed_mps), margin_, response, response2});
  for (const Row& r : rows_) {
    if (r.kind == RowKind::Workspace || r.kind == RowKind::Lean) continue;
    MovingBox<T, DIM> box;
    const Box b = row_box(in, r, box.velocity);
    box.centre = b.center();
    box.half_extents = b.half_extents() + ego;
    escape_search_.add_box(box);
  }
  return escape_search_.choose(escaped_);
}

template <typename T, unsigned DIM>
typename SafetyFilter<T, DIM>::Vector SafetyFilter<T, DIM>::brake(const Vector& velocity) const {
  if (!velocity.allFinite()) return Vector::Zero();
  const T speed = velocity.norm();
  const T dt = static_cast<T>(params_.control_period_s);
  // Full α against the velocity; below α·Δt, the acceleration that stops within one period.
  if (speed > alpha_ * dt) return -alpha_ / speed * velocity;
  return -velocity / dt;
}

template <typename T, unsigned DIM>
typename SafetyFilter<T, DIM>::Output SafetyFilter<T, DIM>::finish(const Input& in, Outcome o, const Vector& u,
                                                                    Output& out) {
  switch (o) {
    case Outcome::SoftenedTeammates: ++counters_.softened; break;
    case Outcome::Recovering: ++counters_.recovering; break;
    case Outcome::LeastViolation: ++counters_.least_violation; break;
    case Outcome::Braking: ++counters_.braking; break;
    case Outcome::Unchanged:
    case Outcome::Modified: break;
  }
  out.outcome = o;
  out.safe_acceleration = u;
  out.max_row_violation = row_violation(u);
  if (o != Outcome::Unchanged) {
    ++counters_.interventions;
    const double change = static_cast<double>((u - in.desired_acceleration).norm());
    counters_.intervention_sum_mps2 += change;
    counters_.intervention_max_mps2 = std::max(counters_.intervention_max_mps2, change);
  }
  return out;
}

// ---- the QPs ----

template <typename T, unsigned DIM>
void SafetyFilter<T, DIM>::ensure_capacity(int rows, int teammates) {
  if (rows > row_capacity_ || teammates > team_capacity_) {
    row_capacity_ = std::max({rows, row_capacity_, 8});
    team_capacity_ = std::max({teammates, team_capacity_, 4});
    size_qp(hard_, 0, 1.0);
    size_qp(softened_, team_capacity_, params_.teammate_slack_weight);
    size_qp(least_violation_, row_capacity_, 1.0);  // slack weights are set per call
    const int most_variables = static_cast<int>(DIM) + row_capacity_;
    if (external_ == nullptr) own_solver_.reserve(most_variables, row_capacity_ + 2 * most_variables);
  }
  if (static_cast<int>(rows_.capacity()) < row_capacity_) rows_.reserve(row_capacity_);
  escape_search_.reserve(row_capacity_);
}

template <typename T, unsigned DIM>
void SafetyFilter<T, DIM>::size_qp(SlackQp& qp, int slacks, double slack_weight) {
  // min ½|u|² + ½ w Σσ² − u_desᵀu over |u_k| <= α, σ >= 0, with row_capacity_ rows (b = +inf
  // until filled).
  constexpr int n = static_cast<int>(DIM);
  const int variables = n + slacks;
  const double inf = std::numeric_limits<double>::infinity();
  const double a = params_.max_accel_mps2;
  qp::Problem& p = qp.problem;
  p.H = Eigen::MatrixXd::Zero(variables, variables);
  for (int k = 0; k < variables; ++k) p.H(k, k) = k < n ? 1.0 : slack_weight;
  p.g = Eigen::VectorXd::Zero(variables);
  p.A_eq.resize(0, 0);
  p.b_eq.resize(0);
  p.A_in = Eigen::MatrixXd::Zero(row_capacity_, variables);
  p.b_in = Eigen::VectorXd::Constant(row_capacity_, inf);
  p.lb = Eigen::VectorXd::Zero(variables);
  p.ub = Eigen::VectorXd::Constant(variables, inf);
  p.lb.head(n).setConstant(-a);
  p.ub.head(n).setConstant(a);
  qp.result.x = Eigen::VectorXd::Zero(variables);
  qp.used = 0;
}

template <typename T, unsigned DIM>
void SafetyFilter<T, DIM>::fill_qp(SlackQp& qp, const Vector& desired, int slack_rows) {
  // g = −u_des; row i: aᵢᵀu (− σᵢ for the first slack_rows rows) <= rhsᵢ; rows left over from a
  // larger call are switched off with b = +inf.
  constexpr int n = static_cast<int>(DIM);
  const int m = static_cast<int>(rows_.size());
  qp::Problem& p = qp.problem;
  p.g.setZero();
  for (int k = 0; k < n; ++k) p.g[k] = -static_cast<double>(desired[k]);
  for (int i = 0; i < m; ++i) {
    p.A_in.row(i).setZero();
    for (int k = 0; k < n; ++k) p.A_in(i, k) = static_cast<double>(rows_[i].a[k]);
    if (i < slack_rows) p.A_in(i, n + i) = -1.0;
    p.b_in[i] = static_cast<double>(rows_[i].rhs);
  }
  for (int i = m; i < qp.used; ++i) p.b_in[i] = std::numeric_limits<double>::infinity();
  qp.used = m;
}

template <typename T, unsigned DIM>
bool SafetyFilter<T, DIM>::solve_qp(SlackQp& qp, Output& out, Vector& u) {
  // u: the solution's accelerations clamped to the bounds (the backend meets them to a tolerance).
  solver().solve_into(qp.problem, options_, qp.result);
  out.qp_status = qp.result.status;
  out.qp_iterations += qp.result.iterations;
  if (qp.result.status != qp::Status::Optimal || qp.result.x.size() != qp.problem.g.size()) return false;
  for (unsigned k = 0; k < DIM; ++k) u[k] = std::clamp(static_cast<T>(qp.result.x[k]), -alpha_, alpha_);
  return true;
}

template <typename T, unsigned DIM>
bool SafetyFilter<T, DIM>::accept(const Vector& u, bool softened) const {
  const T tol = static_cast<T>(params_.row_tolerance_mps2);
  if (!u.allFinite()) return false;
  for (unsigned k = 0; k < DIM; ++k)
    if (std::abs(u[k]) > alpha_ + tol) return false;
  T worst = T(0);
  int team = 0;
  for (const Row& r : rows_) {
    T v = r.a.dot(u) - r.rhs;
    if (r.kind == RowKind::Teammate) {
      if (softened) v -= static_cast<T>(std::max(0.0, softened_.result.x[static_cast<int>(DIM) + team]));
      ++team;
    }
    worst = std::max(worst, v);
  }
  return worst <= tol;
}

template <typename T, unsigned DIM>
T SafetyFilter<T, DIM>::row_violation(const Vector& u) const {
  T worst = T(0);
  for (const Row& r : rows_) worst = std::max(worst, r.a.dot(u) - r.rhs);
  return worst;
}

extern template class SafetyFilter<double, 3>;
extern template class SafetyFilter<double, 2>;

}  // namespace mrnav::sh
