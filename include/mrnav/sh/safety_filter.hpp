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
#include "mrnav/sh/small_qp.hpp"

namespace mrnav::sh {

// ---- parameters -------------------------------------------------------------------------------

/// Parameters of the SH filter. Defaults: the Hummingbird's planning figures (α = 3 m/s²,
/// v_max = 3 m/s, VehicleParams) and a 200 Hz control loop.
struct SafetyFilterParams {
  double max_accel_mps2 = 3.0;        ///< α: per-axis bound |u_k| <= α and the ego's braking capability [m/s²], > 0
  double gamma = 1.0;                 ///< γ of the class-K function γh³ [s/m²], > 0
  double safety_margin_m = 0.1;       ///< δ: clearance kept between the (folded) boxes [m], >= 0
  double control_period_s = 0.005;    ///< Δt of the filter loop (zero-order hold) [s], > 0
  double max_speed_mps = 3.0;         ///< v_max, for the sampled-data inflation [m/s], >= 0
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
  /// In that fallback: when two obstacle rows (one of them a dynamic obstacle's) conflict along
  /// one axis — the robot is in a gap a moving obstacle is closing on a static box or on another
  /// obstacle — the fallback aims at full α across that axis, horizontally, towards the nearer
  /// edge of the region both boxes cover (a pinch escape). No trade between two opposite rows
  /// moves the robot out; leaving that region does. See docs/safety-filter.md "Pinches".
  bool pinch_escape = true;

  template <class V>
  void visit_fields(V& v) {
    v.field("max_accel_mps2", max_accel_mps2, "per-axis acceleration bound α, also the ego's braking capability [m/s²]", range::in_open_closed(0.0, 1e4));
    v.field("gamma", gamma, "gain γ of the class-K function γh³ [s/m²]", range::in_open_closed(0.0, 1e6));
    v.field("safety_margin_m", safety_margin_m, "clearance δ kept between the Minkowski-summed boxes [m]", range::in(0.0, 1e3));
    v.field("control_period_s", control_period_s, "filter period Δt (zero-order hold) [s]", range::in_open_closed(0.0, 1.0));
    v.field("max_speed_mps", max_speed_mps, "speed bound v_max used for the sampled-data inflation [m/s]", range::in(0.0, 1e3));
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
    v.field("pinch_escape", pinch_escape, "in the least-violation fallback: leave a gap that two conflicting obstacle rows close, sideways at full α");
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

/// Read-only view of a contiguous sequence (a std::span stand-in for C++17).
template <typename E>
struct ConstSpan {
  const E* data = nullptr;
  std::size_t size = 0;
  ConstSpan() = default;
  ConstSpan(const E* d, std::size_t n) : data(d), size(n) {}
  ConstSpan(const std::vector<E>& v) : data(v.data()), size(v.size()) {}  // NOLINT: implicit on purpose
  const E& operator[](std::size_t i) const { return data[i]; }
  const E* begin() const { return data; }
  const E* end() const { return data + size; }
};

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
  VectorDIM<T, DIM> half_extents = VectorDIM<T, DIM>::Zero();  ///< ego box half extents [m]
  ConstSpan<Agent<T, DIM>> teammates;          ///< sensed teammates (cooperative)
  ConstSpan<Agent<T, DIM>> dynamic_obstacles;  ///< sensed dynamic obstacles (full responsibility)
  ConstSpan<AlignedBox<T, DIM>> static_boxes;  ///< nearby static boxes (see static_query_radius)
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

/// Running counts (for summary.json: interventions, infeasible, fallbacks()).
struct SafetyFilterCounters {
  std::uint64_t calls = 0;
  std::uint64_t interventions = 0;     ///< outcome != Unchanged
  std::uint64_t infeasible = 0;        ///< hard QP not solved (infeasible, or a backend result rejected)
  std::uint64_t rejected = 0;          ///< of those: the backend said Optimal but a row or bound failed our check
  std::uint64_t softened = 0;          ///< fallback 1: teammate rows softened
  std::uint64_t braking = 0;           ///< fallback 3: braking (any reason)
  std::uint64_t least_violation = 0;   ///< fallback 2: least weighted violation of all rows
  std::uint64_t pinch_escapes = 0;     ///< of those: aimed sideways out of a pinch (SafetyFilterParams::pinch_escape)
  std::uint64_t recovering = 0;        ///< calls with an undefined row that a QP solved (Outcome::Recovering)
  std::uint64_t undefined = 0;         ///< calls with an undefined row (recovering or braking)
  std::uint64_t invalid_input = 0;     ///< of the braking ones: non-finite input
  double intervention_sum_mps2 = 0.0;  ///< Σ |u_safe − u_des| over the calls
  double intervention_max_mps2 = 0.0;  ///< max |u_safe − u_des|
  std::uint64_t fallbacks() const { return softened + recovering + least_violation + braking; }
};

/// Which list a row came from.
enum class RowKind { Teammate, DynamicObstacle, StaticObstacle };

/// One row aᵀu <= rhs of the last filter call (a = −n; for teammates rhs is the ego's share).
template <typename T, unsigned DIM>
struct BarrierRow {
  VectorDIM<T, DIM> a = VectorDIM<T, DIM>::Zero();
  T rhs = T(0);
  RowKind kind = RowKind::StaticObstacle;
  int source = 0;  ///< index into the input list of its kind
  T distance = T(0);
  T h = T(0);            ///< NaN for a recovery row
  bool recovery = false;  ///< a recovery row of an undefined pair (d <= D_s)
};

// ---- the filter -------------------------------------------------------------------------------

/// One filter per robot (it owns its scratch buffers and counters; not thread-safe). Nothing
/// throws in filter(); nothing is allocated once the largest row counts have been seen (or
/// reserved with reserve()).
template <typename T, unsigned DIM>
class SafetyFilter {
 public:
  using Vector = VectorDIM<T, DIM>;
  using Box = AlignedBox<T, DIM>;
  using Input = SafetyFilterInput<T, DIM>;
  using Output = SafetyFilterOutput<T, DIM>;
  using Row = BarrierRow<T, DIM>;

  /// `solver`: the QP backend, not owned (must outlive the filter); nullptr = the built-in
  /// SmallQpSolver. @throws mrnav::ConfigError for parameters out of range.
  explicit SafetyFilter(const SafetyFilterParams& params = {}, qp::Solver* solver = nullptr)
      : params_(params), external_(solver) {
    check_fields(params_, "sh");
    margin_ = static_cast<T>(safety_distance(params_));
    alpha_ = static_cast<T>(params_.max_accel_mps2);
    options_.feasibility_tol = params_.qp_feasibility_tol;
    options_.max_iterations = params_.qp_max_iterations;
    reserve(8, 16, params_.max_static_boxes);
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
  qp::Solver& solver() {
    if (external_) return *external_;
    return own_solver_;
  }
  const qp::Solver& solver() const {
    if (external_) return *external_;
    return own_solver_;
  }
  void ensure_capacity(int rows, int teammates);
  void add_row(const BarrierState<T, DIM>& s, T rhs, RowKind kind, int source);
  T recovery_rhs(const BarrierState<T, DIM>& s) const;
  bool accept(const Vector& u, bool soft, T* worst) const;  // rows (+ slack when soft) and bounds
  Vector brake(const Vector& velocity) const;
  T row_violation(const Vector& u) const;
  struct Escape {
    int axis = -1;  // < 0: none
    T direction = T(0);
  };
  Escape pinch_escape(const Input& in) const;
  bool escape_blocked(int i, int j, unsigned axis, T direction, T distance) const;

  SafetyFilterParams params_;
  qp::Solver* external_ = nullptr;
  SmallQpSolver own_solver_;
  qp::Options options_;
  T margin_ = T(0);
  T alpha_ = T(0);
  SafetyFilterCounters counters_;

  std::vector<Row> rows_;
  struct StaticCandidate {
    BarrierState<T, DIM> state;
    int index;
  };
  std::vector<StaticCandidate> statics_;  // static boxes in range
  int row_capacity_ = 0, team_capacity_ = 0;
  int hard_used_ = 0, soft_used_ = 0;  // rows written into the problems last time
  int all_used_ = 0;
  qp::Problem hard_, soft_, all_soft_;
  qp::Result hard_result_, soft_result_, all_result_;
  Eigen::VectorXd slack_;  // slacks of the last soft solve
};

// ---- implementation ---------------------------------------------------------------------------

template <typename T, unsigned DIM>
void SafetyFilter<T, DIM>::ensure_capacity(int rows, int teammates) {
  constexpr int n = static_cast<int>(DIM);
  if (rows > row_capacity_ || teammates > team_capacity_) {
    row_capacity_ = std::max({rows, row_capacity_, 8});
    team_capacity_ = std::max({teammates, team_capacity_, 4});
    const double inf = std::numeric_limits<double>::infinity();
    const double a = params_.max_accel_mps2;
    hard_.H = Eigen::MatrixXd::Identity(n, n);
    hard_.g = Eigen::VectorXd::Zero(n);
    hard_.A_eq.resize(0, 0);
    hard_.b_eq.resize(0);
    hard_.A_in = Eigen::MatrixXd::Zero(row_capacity_, n);
    hard_.b_in = Eigen::VectorXd::Constant(row_capacity_, inf);
    hard_.lb = Eigen::VectorXd::Constant(n, -a);
    hard_.ub = Eigen::VectorXd::Constant(n, a);
    const int ns = n + team_capacity_;
    soft_.H = Eigen::MatrixXd::Zero(ns, ns);
    for (int k = 0; k < ns; ++k) soft_.H(k, k) = k < n ? 1.0 : params_.teammate_slack_weight;
    soft_.g = Eigen::VectorXd::Zero(ns);
    soft_.A_eq.resize(0, 0);
    soft_.b_eq.resize(0);
    soft_.A_in = Eigen::MatrixXd::Zero(row_capacity_, ns);
    soft_.b_in = Eigen::VectorXd::Constant(row_capacity_, inf);
    soft_.lb = Eigen::VectorXd::Zero(ns);
    soft_.ub = Eigen::VectorXd::Constant(ns, inf);
    soft_.lb.head(n).setConstant(-a);
    soft_.ub.head(n).setConstant(a);
    const int na = n + row_capacity_;
    all_soft_.H = Eigen::MatrixXd::Zero(na, na);
    for (int k = 0; k < na; ++k) all_soft_.H(k, k) = 1.0;  // slack weights are set per call
    all_soft_.g = Eigen::VectorXd::Zero(na);
    all_soft_.A_eq.resize(0, 0);
    all_soft_.b_eq.resize(0);
    all_soft_.A_in = Eigen::MatrixXd::Zero(row_capacity_, na);
    all_soft_.b_in = Eigen::VectorXd::Constant(row_capacity_, inf);
    all_soft_.lb = Eigen::VectorXd::Zero(na);
    all_soft_.ub = Eigen::VectorXd::Constant(na, inf);
    all_soft_.lb.head(n).setConstant(-a);
    all_soft_.ub.head(n).setConstant(a);
    all_result_.x = Eigen::VectorXd::Zero(na);
    hard_used_ = soft_used_ = all_used_ = 0;
    hard_result_.x = Eigen::VectorXd::Zero(n);
    soft_result_.x = Eigen::VectorXd::Zero(ns);
    slack_ = Eigen::VectorXd::Zero(team_capacity_);
    if (external_ == nullptr) own_solver_.reserve(na, row_capacity_ + 2 * na);
  }
  if (static_cast<int>(rows_.capacity()) < row_capacity_) rows_.reserve(row_capacity_);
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

template <typename T, unsigned DIM>
T SafetyFilter<T, DIM>::recovery_rhs(const BarrierState<T, DIM>& s) const {
  // −nᵀΔu <= k_v ḋ − k_p (D_s − d)  <=>  nᵀΔu >= k_p (D_s − d) − k_v ḋ (κ >= 0 dropped).
  return static_cast<T>(params_.recovery_gain_vel) * s.distance_rate -
         static_cast<T>(params_.recovery_gain_pos) * (margin_ - s.distance);
}

template <typename T, unsigned DIM>
T SafetyFilter<T, DIM>::row_violation(const Vector& u) const {
  T worst = T(0);
  for (const Row& r : rows_) worst = std::max(worst, r.a.dot(u) - r.rhs);
  return worst;
}

template <typename T, unsigned DIM>
bool SafetyFilter<T, DIM>::accept(const Vector& u, bool soft, T* worst) const {
  const T tol = static_cast<T>(params_.row_tolerance_mps2);
  if (!u.allFinite()) return false;
  for (unsigned k = 0; k < DIM; ++k)
    if (std::abs(u[k]) > alpha_ + tol) return false;
  T w = T(0);
  int team = 0;
  for (const Row& r : rows_) {
    T v = r.a.dot(u) - r.rhs;
    if (r.kind == RowKind::Teammate) {
      if (soft) v -= static_cast<T>(std::max(0.0, slack_[team]));
      ++team;
    }
    w = std::max(w, v);
  }
  *worst = w;
  return w <= tol;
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
bool SafetyFilter<T, DIM>::escape_blocked(int i, int j, unsigned axis, T direction, T distance) const {
  // Another row whose box lies that way (its normal within 60° of the escape direction) and
  // nearer than the way out (plus D_s): escaping there would only trade one contact for another.
  for (int r = 0; r < static_cast<int>(rows_.size()); ++r) {
    if (r == i || r == j) continue;
    if (rows_[r].a[axis] * direction > T(0.5) && rows_[r].distance < distance + margin_) return true;
  }
  return false;
}

template <typename T, unsigned DIM>
typename SafetyFilter<T, DIM>::Escape SafetyFilter<T, DIM>::pinch_escape(const Input& in) const {
  // Two rows conflict along axis k when their normals are (mostly) ±e_k in opposite senses and
  // their bounds along k admit no u_k: r_i/|a_ik| + r_j/|a_jk| < 0. The worst such pair, with at
  // least one dynamic obstacle (static boxes do not close on each other), is the pinch.
  constexpr T kAxial = T(0.7);  // |a_k| >= 0.7: the row's normal is within about 45° of the axis
  const Vector ego = in.half_extents.cwiseAbs();
  auto grown = [&](const Row& r, Vector* velocity) {  // obstacle rows only (teammates are not paired)
    const Vector grow = ego + Vector::Constant(margin_);
    if (r.kind == RowKind::StaticObstacle) {
      *velocity = Vector::Zero();
      return in.static_boxes[r.source].inflated(grow);
    }
    const Agent<T, DIM>& o = in.dynamic_obstacles[r.source];
    *velocity = o.velocity;
    return Box(o.position - o.half_extents.cwiseAbs(), o.position + o.half_extents.cwiseAbs()).inflated(grow);
  };
  Escape best;
  T worst = T(0);
  const int m = static_cast<int>(rows_.size());
  for (int i = 0; i < m; ++i) {
    const Row& ri = rows_[i];
    if (ri.kind != RowKind::DynamicObstacle) continue;
    for (int j = 0; j < m; ++j) {
      const Row& rj = rows_[j];
      if (j == i || rj.kind == RowKind::Teammate) continue;
      if (rj.kind == RowKind::DynamicObstacle && j < i) continue;  // each dynamic pair once
      for (unsigned k = 0; k < DIM; ++k) {
        if (DIM == 3 && k == 2) continue;  // escapes are horizontal: closing along z is not a pinch
        const T ai = ri.a[k], aj = rj.a[k];
        if (std::abs(ai) < kAxial || std::abs(aj) < kAxial || ai * aj >= T(0)) continue;
        const T conflict = ri.rhs / std::abs(ai) + rj.rhs / std::abs(aj);
        if (!(conflict < worst)) continue;
        // Across k, horizontally: leave the overlap of the two grown boxes' extents.
        Vector vi, vj;
        const Box bi = grown(ri, &vi), bj = grown(rj, &vj);
        Escape exit;
        T exit_time = std::numeric_limits<T>::infinity();
        for (unsigned t = 0; t < DIM; ++t) {
          if (t == k || (DIM == 3 && t == 2)) continue;
          const T lo = std::max(bi.min[t], bj.min[t]), hi = std::min(bi.max[t], bj.max[t]);
          const T pt = in.position[t];
          if (!(lo < pt && pt < hi)) continue;
          // Each way out: distance to the edge, closing speed on it (the edge moves with the box
          // that bounds it), time at full α.
          for (const T dir : {T(-1), T(1)}) {
            const T distance = dir < T(0) ? pt - lo : hi - pt;
            if (escape_blocked(i, j, t, dir, distance)) continue;
            const bool edge_i = dir < T(0) ? bi.min[t] >= bj.min[t] : bi.max[t] <= bj.max[t];
            const T edge_speed = (edge_i ? vi : vj)[t];
            const T w = dir * (in.velocity[t] - edge_speed);
            const T time = (-w + std::sqrt(w * w + T(2) * alpha_ * distance)) / alpha_;
            if (time < exit_time) {
              exit_time = time;
              exit.axis = static_cast<int>(t);
              exit.direction = dir;
            }
          }
        }
        if (exit.axis >= 0) {
          best = exit;
          worst = conflict;
        }
      }
    }
  }
  return best;
}

template <typename T, unsigned DIM>
typename SafetyFilter<T, DIM>::Output SafetyFilter<T, DIM>::filter(const Input& in) {
  constexpr int n = static_cast<int>(DIM);
  ++counters_.calls;
  Output out;
  out.safe_acceleration = in.desired_acceleration;
  rows_.clear();

  const T alpha = alpha_;
  const T gamma = static_cast<T>(params_.gamma);
  const Vector& p = in.position;
  const Vector& v = in.velocity;
  const Vector ego = in.half_extents.cwiseAbs();

  auto note_distance = [&out](T d) { out.min_distance = std::min(out.min_distance, d); };

  // Teammates: cooperative share α/(α + α_j) of the pair row (full row if α_j unknown).
  const int teammates = static_cast<int>(in.teammates.size);
  const int dynamics = static_cast<int>(in.dynamic_obstacles.size);
  ensure_capacity(teammates + dynamics + std::min(params_.max_static_boxes, static_cast<int>(in.static_boxes.size)),
                  teammates);
  for (int j = 0; j < teammates; ++j) {
    const Agent<T, DIM>& other = in.teammates[j];
    const Vector e = ego + other.half_extents.cwiseAbs();
    const bool cooperative = other.max_accel > T(0);
    const T a_pair = cooperative ? alpha + other.max_accel : alpha;
    const BarrierState<T, DIM> s =
        evaluate_barrier_centred<T, DIM>(p - other.position, e, v - other.velocity, a_pair, margin_);
    note_distance(s.distance);
    if (!s.defined) ++out.undefined_rows;
    if (!s.defined && !params_.recover_inside_margin) continue;
    T rhs = s.defined ? barrier_row_rhs<T, DIM>(s, a_pair, gamma) : recovery_rhs(s);
    if (cooperative) rhs *= alpha / a_pair;
    add_row(s, rhs, RowKind::Teammate, j);
  }
  const int team_rows = static_cast<int>(rows_.size());

  // Dynamic obstacles: full responsibility, worst case over |a_o,k| <= ā_o.
  for (int j = 0; j < dynamics; ++j) {
    const Agent<T, DIM>& other = in.dynamic_obstacles[j];
    const Vector e = ego + other.half_extents.cwiseAbs();
    const T a_bar = std::max(T(0), other.max_accel);
    const T a_eff = std::max(alpha - a_bar, static_cast<T>(params_.min_obstacle_alpha_fraction) * alpha);
    const BarrierState<T, DIM> s =
        evaluate_barrier_centred<T, DIM>(p - other.position, e, v - other.velocity, a_eff, margin_);
    note_distance(s.distance);
    if (!s.defined) ++out.undefined_rows;
    if (!s.defined && !params_.recover_inside_margin) continue;
    const T rhs = (s.defined ? barrier_row_rhs<T, DIM>(s, a_eff, gamma) : recovery_rhs(s)) -
                  a_bar * s.normal.template lpNorm<1>();
    add_row(s, rhs, RowKind::DynamicObstacle, j);
  }

  // Static boxes: the K nearest within the influence radius, full responsibility. Boxes in
  // range keep their input order when there are at most K of them.
  {
    statics_.clear();
    const T radius = static_cast<T>(influence_radius(params_, static_cast<double>(v.norm())));
    const int count = static_cast<int>(in.static_boxes.size);
    for (int j = 0; j < count; ++j) {
      const Box& b = in.static_boxes[j];
      const Vector centre = (b.min + b.max) / T(2);
      const Vector e = (b.max - b.min) / T(2) + ego;
      const BarrierState<T, DIM> s = evaluate_barrier_centred<T, DIM>(p - centre, e, v, alpha, margin_);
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
      note_distance(s.distance);
      if (!s.defined) ++out.undefined_rows;
      if (!s.defined && !params_.recover_inside_margin) continue;
      add_row(s, s.defined ? barrier_row_rhs<T, DIM>(s, alpha, gamma) : recovery_rhs(s), RowKind::StaticObstacle,
              statics_[c].index);
    }
  }

  const int m = static_cast<int>(rows_.size());
  out.rows = m;
  for (const Row& r : rows_)
    if (!r.recovery) out.min_barrier = std::min(out.min_barrier, r.h);

  auto finish = [&](Outcome o, const Vector& u) {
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
  };
  auto braking = [&]() {
    ++counters_.braking;
    return finish(Outcome::Braking, brake(v));
  };

  const Vector& ud = in.desired_acceleration;
  if (!ud.allFinite() || !p.allFinite() || !v.allFinite() || !ego.allFinite()) {
    ++counters_.invalid_input;
    return braking();
  }
  if (out.undefined_rows > 0) {
    ++counters_.undefined;
    if (!params_.recover_inside_margin) return braking();
  }
  const bool recovering = out.undefined_rows > 0;
  for (const Row& r : rows_)
    if (!std::isfinite(r.rhs)) {
      ++counters_.invalid_input;
      return braking();
    }

  // Fast path: the desired acceleration is already safe (exact comparisons, no tolerance).
  {
    bool safe = true;
    for (unsigned k = 0; k < DIM && safe; ++k) safe = std::abs(ud[k]) <= alpha;
    for (int i = 0; i < m && safe; ++i) safe = rows_[i].a.dot(ud) <= rows_[i].rhs;
    if (safe) return finish(Outcome::Unchanged, ud);
  }

  // Hard QP.
  const double inf = std::numeric_limits<double>::infinity();
  for (int k = 0; k < n; ++k) hard_.g[k] = -static_cast<double>(ud[k]);
  for (int i = 0; i < m; ++i) {
    for (int k = 0; k < n; ++k) hard_.A_in(i, k) = static_cast<double>(rows_[i].a[k]);
    hard_.b_in[i] = static_cast<double>(rows_[i].rhs);
  }
  for (int i = m; i < hard_used_; ++i) hard_.b_in[i] = inf;
  hard_used_ = m;
  solver().solve_into(hard_, options_, hard_result_);
  out.qp_status = hard_result_.status;
  out.qp_iterations += hard_result_.iterations;
  if (hard_result_.status == qp::Status::Optimal && hard_result_.x.size() == n) {
    Vector u;
    for (int k = 0; k < n; ++k) u[k] = std::clamp(static_cast<T>(hard_result_.x[k]), -alpha, alpha);
    T worst = T(0);
    if (accept(u, false, &worst)) {
      if (!recovering) return finish(Outcome::Modified, u);
      ++counters_.recovering;
      return finish(Outcome::Recovering, u);
    }
    ++counters_.rejected;
  }
  ++counters_.infeasible;

  // Soft QP: slack σ_j >= 0 on each teammate row, penalty ρσ²; obstacle rows and bounds hard.
  if (team_rows > 0) {
    const int ns = static_cast<int>(soft_.g.size());
    soft_.g.setZero();
    for (int k = 0; k < n; ++k) soft_.g[k] = -static_cast<double>(ud[k]);
    for (int i = 0; i < m; ++i) {
      for (int c = 0; c < ns; ++c) soft_.A_in(i, c) = 0.0;
      for (int k = 0; k < n; ++k) soft_.A_in(i, k) = static_cast<double>(rows_[i].a[k]);
      if (i < team_rows) soft_.A_in(i, n + i) = -1.0;
      soft_.b_in[i] = static_cast<double>(rows_[i].rhs);
    }
    for (int i = m; i < soft_used_; ++i) soft_.b_in[i] = inf;
    soft_used_ = m;
    solver().solve_into(soft_, options_, soft_result_);
    out.qp_status = soft_result_.status;
    out.qp_iterations += soft_result_.iterations;
    if (soft_result_.status == qp::Status::Optimal && soft_result_.x.size() == ns) {
      Vector u;
      for (int k = 0; k < n; ++k) u[k] = std::clamp(static_cast<T>(soft_result_.x[k]), -alpha, alpha);
      for (int j = 0; j < team_rows; ++j) slack_[j] = soft_result_.x[n + j];
      T worst = T(0);
      if (accept(u, true, &worst)) {
        if (!recovering) {
          ++counters_.softened;
          return finish(Outcome::SoftenedTeammates, u);
        }
        ++counters_.recovering;
        return finish(Outcome::Recovering, u);
      }
      ++counters_.rejected;
    }
  }

  // Least violation: slack on every row (teammates ρ, obstacles obstacle_slack_weight), bounds
  // hard. Always feasible; a solution is accepted when it is finite (it is within the bounds).
  if (params_.least_violation_fallback && m > 0) {
    const int na = static_cast<int>(all_soft_.g.size());
    all_soft_.g.setZero();
    for (int k = 0; k < n; ++k) all_soft_.g[k] = -static_cast<double>(ud[k]);
    const Escape escape = params_.pinch_escape ? pinch_escape(in) : Escape{};
    if (escape.axis >= 0) all_soft_.g[escape.axis] = -static_cast<double>(escape.direction * alpha);
    for (int i = 0; i < m; ++i) {
      for (int c = 0; c < na; ++c) all_soft_.A_in(i, c) = 0.0;
      for (int k = 0; k < n; ++k) all_soft_.A_in(i, k) = static_cast<double>(rows_[i].a[k]);
      all_soft_.A_in(i, n + i) = -1.0;
      all_soft_.b_in[i] = static_cast<double>(rows_[i].rhs);
      all_soft_.H(n + i, n + i) = rows_[i].kind == RowKind::Teammate ? params_.teammate_slack_weight
                                                                     : params_.obstacle_slack_weight;
    }
    for (int i = m; i < all_used_; ++i) {
      all_soft_.b_in[i] = inf;
      all_soft_.H(n + i, n + i) = 1.0;  // unused slack: any positive weight (it stays 0)
    }
    all_used_ = m;
    solver().solve_into(all_soft_, options_, all_result_);
    out.qp_status = all_result_.status;
    out.qp_iterations += all_result_.iterations;
    if (all_result_.status == qp::Status::Optimal && all_result_.x.size() == na) {
      Vector u;
      for (int k = 0; k < n; ++k) u[k] = std::clamp(static_cast<T>(all_result_.x[k]), -alpha, alpha);
      if (u.allFinite()) {
        ++counters_.least_violation;
        if (escape.axis >= 0) ++counters_.pinch_escapes;
        return finish(Outcome::LeastViolation, u);
      }
    }
  }
  return braking();
}

extern template class SafetyFilter<double, 3>;
extern template class SafetyFilter<double, 2>;

}  // namespace mrnav::sh
