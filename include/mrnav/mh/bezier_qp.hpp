// MH trajectory optimisation (DREAM / RLSS, DESIGN §6.2 step 3): one Bézier piece per search
// segment, durations from the search; a QP over the control points (qp::Problem through
// qp::Solver): weighted integrated squared derivatives (closed-form Gram matrices of Bernstein
// polynomials) + deviation of the piece ends from the segment ends; initial position / velocity /
// acceleration = the robot's sensed state and continuity up to acceleration (substituted, or as
// equality rows); every control point inside the workspace and its piece's corridor; per (piece,
// avoided obstacle) the closed-form box separator between the segment's swept box and the
// obstacle, shifted by the robot box, on every control point (hull property: the whole piece is
// on the safe side); velocity / acceleration limits on the derivative control points. Hard
// first, longer durations next, then slack on the obstacle rows only.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <vector>

#include <Eigen/Core>

#include "mrnav/core/box.hpp"
#include "mrnav/core/hyperplane.hpp"
#include "mrnav/core/piecewise_curve.hpp"
#include "mrnav/core/status.hpp"
#include "mrnav/geometry/separator.hpp"
#include "mrnav/geometry/swept_box.hpp"
#include "mrnav/mh/params.hpp"
#include "mrnav/mh/search.hpp"
#include "mrnav/mh/timed_plane.hpp"
#include "mrnav/qp/problem.hpp"
#include "mrnav/qp/solver.hpp"

namespace mrnav::mh {

/// G(i, j) = ∫₀¹ B_{i,m}(u) B_{j,m}(u) du = C(m,i) C(m,j) / ((2m + 1) C(2m, i + j)), (m+1)².
Eigen::MatrixXd bernstein_gram(int m);

/// K with ∫₀ᵀ |f⁽ᵈ⁾(t)|² dt = T^(1-2d) Pᵀ K P for a 1-D Bézier curve of degree n with control
/// points P over [0, T]: K = (n! / (n-d)!)² Δ_dᵀ G_{n-d} Δ_d (Δ_d: d-th forward differences).
/// Zero for d > n. (n+1)².
Eigen::MatrixXd derivative_energy_matrix(int n, int d);

/// Why the optimiser used a given obstacle plane.
template <typename T, unsigned DIM>
struct PiecePlane {
  int piece = 0;                  ///< piece index
  std::uint32_t obstacle = 0;     ///< index into the planner's obstacles
  Hyperplane<T, DIM> plane;       ///< every control point x of the piece: n·x + d <= 0 (robot centre)
};

/// Makes time-windowed planes that depend on the pieces' durations (dynamic obstacles: the
/// obstacle's swept box over a piece's window changes when the durations are rescaled). The
/// optimiser calls it once per attempt with that attempt's durations.
template <typename T, unsigned DIM>
class TimedPlaneProvider {
 public:
  virtual ~TimedPlaneProvider() = default;
  /// Appends to `out` (not cleared) the planes for pieces of the given durations [s].
  virtual void timed_planes(const std::vector<double>& durations, std::vector<TimedPlane<T, DIM>>& out) = 0;
};

/// The control points of the sub-curve of a degree-n Bézier curve over [u0, u1] ⊂ [0, 1] as
/// linear combinations of its control points: row j of `S` ((n+1) x (n+1)) holds the weights of
/// Q_j = blossom(u0 (n - j times), u1 (j times)).
/// `work` is scratch.
///
/// Row j is de Casteljau's recursion from the identity: steps r = 1..n, each replacing rows
/// m = 0..n-r by (1 - tau) row m + tau row m+1, with tau = u0 for r <= n - j and u1 after. The
/// steps with u0 are the same for every row that makes them, so they are made once (the top
/// half of `work`, rows j = n, n-1, ..., 0 taking 0, 1, ..., n of them), and each row continues
/// from a copy (the bottom half) with its u1 steps: the same operations on the same values as
/// running every row's recursion alone, so the same weights bit for bit.
inline void sub_curve_matrix(int n, double u0, double u1, Eigen::MatrixXd& S, Eigen::MatrixXd& work) {
  S.setZero(n + 1, n + 1);
  work.resize(2 * (n + 1), n + 1);
  auto prefix = work.topRows(n + 1);
  auto row = work.bottomRows(n + 1);
  prefix.setIdentity();
  for (int steps = 0; steps <= n; ++steps) {  // `prefix` has made `steps` steps with u0
    const int j = n - steps;
    row.topRows(j + 1) = prefix.topRows(j + 1);
    for (int r = steps + 1; r <= n; ++r)
      for (int m = 0; m + r <= n; ++m) row.row(m) = (1.0 - u1) * row.row(m) + u1 * row.row(m + 1);
    S.row(j) = row.row(0);
    const int r = steps + 1;  // the next step with u0
    for (int m = 0; m + r <= n; ++m) prefix.row(m) = (1.0 - u0) * prefix.row(m) + u0 * prefix.row(m + 1);
  }
}

template <typename T, unsigned DIM>
struct OptimizationRequest {
  VectorDIM<T, DIM> position = VectorDIM<T, DIM>::Zero();      ///< initial position (robot centre) [m]
  VectorDIM<T, DIM> velocity = VectorDIM<T, DIM>::Zero();      ///< initial velocity [m/s]
  VectorDIM<T, DIM> acceleration = VectorDIM<T, DIM>::Zero();  ///< initial acceleration [m/s²]
  VectorDIM<T, DIM> half_extents = VectorDIM<T, DIM>::Zero();  ///< robot box [m]
  AlignedBox<T, DIM> position_bounds;       ///< allowed robot centres (workspace ∩ region, shrunk by the box)
  View<PathSegment<T, DIM>> segments;       ///< one piece each, durations > 0
  View<PlanningObstacle<T, DIM>> obstacles; ///< segments' hit lists index these
  bool stop_at_end = false;                 ///< add the terminal velocity / acceleration cost
  /// Half-space constraints over time windows of the plan (DSHTs, or any fixed window): the
  /// robot's box on the own side over [t0, t1], as rows on the control points of the sub-curves.
  View<TimedPlane<T, DIM>> timed_planes;
  /// Windowed planes recomputed for every attempt's durations (dynamic obstacles); may be null.
  TimedPlaneProvider<T, DIM>* timed_plane_provider = nullptr;
};

struct OptimizationStats {
  Status status = Status::Skipped;
  qp::Status qp_status = qp::Status::Numerical;  ///< of the last solve
  int solves = 0;            ///< QP solves (hard, rescaled, soft)
  int rescales = 0;          ///< duration rescalings of the accepted solution
  bool soft_used = false;    ///< the accepted solution is the soft retry's
  int pieces = 0;
  int variables = 0;         ///< of the accepted (or last) QP
  int equalities = 0;
  int inequalities = 0;      ///< rows (A_in), without bounds
  int bounds = 0;            ///< finite variable bounds
  int obstacle_groups = 0;   ///< (piece, obstacle) planes
  int obstacle_rows = 0;
  int fixed_row_violations = 0;  ///< rows on control points fixed by the initial state that it violates (skipped)
  int timed_planes = 0;      ///< timed planes given (fixed and from the provider) in the accepted (or last) QP
  int dynamic_rows = 0;      ///< rows from DynamicObstacle timed planes
  int dsht_rows = 0;         ///< rows from Dsht timed planes (never relaxed)
  /// Dsht rows on control points fixed by the initial state that the state violates by more
  /// than MediumHorizonParams::dsht_fixed_row_tolerance_m (of the last attempt built). Any
  /// makes the attempt infeasible: it is not solved.
  int dsht_fixed_violations = 0;
  /// Attempts refused (not solved) because of dsht_fixed_violations. When every attempt is
  /// refused, the optimisation fails with Status::Infeasible and this equals `attempts`.
  int dsht_refused_attempts = 0;
  int attempts = 0;          ///< attempts built (solved or refused)
  int timed_slack_groups = 0;  ///< slack variables on DynamicObstacle timed planes (soft retry)
  int qp_iterations = 0;     ///< summed over solves
  double objective = 0;
  double max_violation = 0;
  double max_slack = 0;      ///< largest slack of the soft solution [m]
  double duration_scale = 1; ///< durations were multiplied by this
};

/// Hooks to see each QP (the recorder of benchmarks/data uses them).
class QpObserver {
 public:
  virtual ~QpObserver() = default;
  /// After every solve: the problem, its result, whether it was the soft retry.
  virtual void on_qp(const qp::Problem& /*problem*/, const qp::Result& /*result*/, bool /*soft*/) {}
};

/// Builds and solves the MH spline QP. Holds its scratch (problem, rows, maps), so repeated calls
/// allocate only when the problem's size changes (Eigen resizes qp::Problem's matrices).
template <typename T, unsigned DIM>
class TrajectoryOptimizer {
 public:
  using Vector = VectorDIM<T, DIM>;
  using Box = AlignedBox<T, DIM>;

  explicit TrajectoryOptimizer(const MediumHorizonParams& params) : params_(params) {
    n_ = params.degree;
    C_ = n_ + 1;
    for (int d = 1; d <= 3; ++d) K_[d] = derivative_energy_matrix(n_, d);
  }

  /// Optimises; `out` becomes the reference (world coordinates, t = 0 at the initial state).
  /// Ok, or Infeasible / IterationLimit / Numerical (every attempt failed) or InvalidInput.
  Status optimize(const OptimizationRequest<T, DIM>& rq, qp::Solver& solver, PiecewiseCurve<T, DIM>& out,
                  OptimizationStats& stats, QpObserver* observer = nullptr) {
    stats = OptimizationStats{};
    L_ = static_cast<int>(rq.segments.size);
    stats.pieces = L_;
    if (L_ < 1 || !rq.position.allFinite() || !rq.velocity.allFinite() || !rq.acceleration.allFinite()) {
      return stats.status = Status::InvalidInput;
    }
    for (const auto& s : rq.segments)
      if (!(s.duration > T(0))) return stats.status = Status::InvalidInput;

    qp::Options opt;
    opt.feasibility_tol = params_.qp_feasibility_tol;
    opt.max_iterations = params_.qp_max_iterations;
    // Hard at the search's durations, hard with longer ones, then soft at the search's durations
    // and soft with the longest (longer durations move the control points fixed by the initial
    // state further along the current velocity, so they are not always easier).
    const int hard_attempts = params_.max_duration_rescales + 1;
    const int attempts = hard_attempts + (params_.soft_retry ? (params_.max_duration_rescales > 0 ? 2 : 1) : 0);
    for (int a = 0; a < attempts; ++a) {
      const bool soft = a >= hard_attempts;
      const int rescale = soft ? (a == hard_attempts ? 0 : params_.max_duration_rescales) : a;
      const double scale = std::pow(params_.duration_rescale_factor, rescale);
      build(rq, static_cast<T>(scale), soft, stats);
      ++stats.attempts;
      if (stats.dsht_fixed_violations > 0) {
        // A DSHT row the initial state breaks cannot be met by any plan of this attempt; DSHT
        // rows are never relaxed or skipped, so the attempt is infeasible without a solve.
        ++stats.dsht_refused_attempts;
        stats.qp_status = qp::Status::Infeasible;
        continue;
      }
      solver.solve_into(problem_, opt, result_);
      ++stats.solves;
      stats.qp_iterations += result_.iterations;
      stats.qp_status = result_.status;
      if (observer) observer->on_qp(problem_, result_, soft);
      if (result_.status == qp::Status::Optimal) {
        stats.status = Status::Ok;
        stats.soft_used = soft;
        stats.rescales = rescale;
        stats.duration_scale = scale;
        stats.objective = result_.objective;
        stats.max_violation = result_.max_violation;
        if (soft)
          for (int g = 0; g < groups_; ++g)
            stats.max_slack = std::max(stats.max_slack, result_.x[DIM * V_ + g]);
        extract(rq, out);
        // (Swapped, not copied: build() empties planes_ and timed_ before it fills them.)
        accepted_planes_.swap(planes_);
        accepted_timed_.swap(timed_);
        return Status::Ok;
      }
    }
    switch (stats.qp_status) {
      case qp::Status::Infeasible: stats.status = Status::Infeasible; break;
      case qp::Status::IterationLimit: stats.status = Status::IterationLimit; break;
      case qp::Status::InvalidInput: stats.status = Status::InvalidInput; break;
      default: stats.status = Status::Numerical; break;
    }
    return stats.status;
  }

  /// The last QP built (whatever its outcome), until release_scratch() frees its inequality rows.
  const qp::Problem& last_problem() const { return problem_; }
  /// The obstacle planes of the accepted solution.
  const std::vector<PiecePlane<T, DIM>>& planes() const { return accepted_planes_; }
  /// The timed planes of the accepted solution (fixed ones and the provider's for its
  /// durations), not shifted by the robot's half extents.
  const std::vector<TimedPlane<T, DIM>>& timed_planes() const { return accepted_timed_; }
  const MediumHorizonParams& params() const { return params_; }

  /// Frees the buffers each optimize() rebuilds from empty whose capacity is above the cap
  /// (core/scratch.hpp): the row buffers, the planes of the attempt, and the QP's inequality
  /// rows. The accepted planes, the cost matrices and the QP's H and A_eq stay.
  void release_scratch(ScratchRelease& r) {
    r.all(planes_, timed_, timed_slack_, timed_group_ids_, rows_.start, rows_.cols, rows_.vals, rows_.rhs, eq_.start,
          eq_.cols, eq_.vals, eq_.rhs, problem_.A_in, problem_.b_in);
  }

 private:
  struct RowBuffer {
    std::vector<int> start{0};
    std::vector<int> cols;
    std::vector<double> vals;
    std::vector<double> rhs;
    void clear() {
      start.assign(1, 0);
      cols.clear();
      vals.clear();
      rhs.clear();
    }
    int size() const { return static_cast<int>(rhs.size()); }
    void add(int c, double v) {
      cols.push_back(c);
      vals.push_back(v);
    }
    void finish(double b) {
      rhs.push_back(b);
      start.push_back(static_cast<int>(cols.size()));
    }
  };

  int cp_index(int piece, int j) const { return piece * C_ + j; }
  /// The plane in coordinates relative to `origin` (the QP's frame).
  static Hyperplane<T, DIM> local(const Hyperplane<T, DIM>& h, const Vector& origin) {
    return Hyperplane<T, DIM>(h.normal, h.offset + h.normal.dot(origin));
  }

  // ---- the affine map from the variables to the control points (same for every axis) ----
  void build_map(const OptimizationRequest<T, DIM>& rq, const std::vector<double>& durations) {
    const int n = n_;
    const bool elim = params_.eliminate_equalities;
    F_ = elim ? n - 2 : C_;
    V_ = L_ * F_;
    M_.setZero(L_ * C_, V_);
    cc_.setZero(L_ * C_, DIM);
    fixed_.assign(static_cast<std::size_t>(L_ * C_), 0);
    const double T0 = durations[0];
    const Vector v0 = rq.velocity, a0 = rq.acceleration;
    // Values of the control points fixed by the initial state (local coordinates: P0 = 0).
    for (unsigned k = 0; k < DIM; ++k) {
      const double p1 = static_cast<double>(v0[k]) * T0 / n;
      const double p2 = 2 * p1 + static_cast<double>(a0[k]) * T0 * T0 / (n * (n - 1));
      fixed_values_(0, k) = 0.0;
      fixed_values_(1, k) = p1;
      fixed_values_(2, k) = p2;
    }
    for (int j = 0; j < 3; ++j) fixed_[static_cast<std::size_t>(j)] = 1;
    if (!elim) {
      M_.setIdentity();
      return;
    }
    for (int j = 0; j < 3; ++j)
      for (unsigned k = 0; k < DIM; ++k) cc_(j, k) = fixed_values_(j, k);
    for (int i = 0; i < L_; ++i) {
      for (int j = 3; j < C_; ++j) M_(cp_index(i, j), i * F_ + (j - 3)) = 1.0;
      if (i == 0) continue;
      const double r = durations[static_cast<std::size_t>(i)] / durations[static_cast<std::size_t>(i - 1)];
      const int pn = cp_index(i - 1, n), pn1 = cp_index(i - 1, n - 1), pn2 = cp_index(i - 1, n - 2);
      const int q0 = cp_index(i, 0), q1 = cp_index(i, 1), q2 = cp_index(i, 2);
      M_.row(q0) = M_.row(pn);
      cc_.row(q0) = cc_.row(pn);
      M_.row(q1) = (1 + r) * M_.row(pn) - r * M_.row(pn1);
      cc_.row(q1) = (1 + r) * cc_.row(pn) - r * cc_.row(pn1);
      M_.row(q2) = 2 * M_.row(q1) - M_.row(q0) + r * r * (M_.row(pn) - 2 * M_.row(pn1) + M_.row(pn2));
      cc_.row(q2) = 2 * cc_.row(q1) - cc_.row(q0) + r * r * (cc_.row(pn) - 2 * cc_.row(pn1) + cc_.row(pn2));
    }
  }

  // Σ_j w_j P_{piece, j} for axis k: coefficients over the axis' variables (coef_) and constant.
  // Returns false when the functional does not depend on the variables (fixed by the initial state).
  template <int N>
  bool functional(int piece, const int (&js)[N], const double (&ws)[N]) {
    coef_.setZero(V_);
    bool fixed = true;
    for (int t = 0; t < N; ++t) {
      const int idx = cp_index(piece, js[t]);
      if (!fixed_[static_cast<std::size_t>(idx)]) fixed = false;
      coef_ += ws[t] * M_.row(idx).transpose();
    }
    const bool elim = params_.eliminate_equalities;
    if (elim) fixed = coef_.cwiseAbs().maxCoeff() == 0.0;
    // Substituted: the constant part of the map. With equality rows, the variables carry
    // everything; a functional of fixed points only (piece 0, j <= 2) gets its known value for
    // the violation check (its row is skipped).
    for (unsigned k = 0; k < DIM; ++k) {
      double c = 0;
      for (int t = 0; t < N; ++t) {
        if (elim) c += ws[t] * cc_(cp_index(piece, js[t]), k);
        else if (fixed) c += ws[t] * fixed_values_(js[t], k);
      }
      fconst_[k] = c;
    }
    return !fixed;
  }

  // Rows a·(Σ_j w_j P_j) <= b for a direction `a` (all axes) with the current functional; the
  // constant goes to the right-hand side. Slack column `slack` >= 0 (or -1).
  void add_row(const Vector& a, double b, int slack) {
    double rhs = b;
    for (unsigned k = 0; k < DIM; ++k) {
      const double ak = static_cast<double>(a[k]);
      if (ak == 0.0) continue;
      rhs -= ak * fconst_[k];
      for (int c = 0; c < V_; ++c)
        if (coef_[c] != 0.0) rows_.add(static_cast<int>(k) * V_ + c, ak * coef_[c]);
    }
    if (slack >= 0) rows_.add(slack, -1.0);
    rows_.finish(rhs);
  }
  double functional_value(const Vector& a) const {
    double v = 0;
    for (unsigned k = 0; k < DIM; ++k) v += static_cast<double>(a[k]) * fconst_[k];
    return v;
  }

  // The QP of one attempt: the pieces' durations scaled by `scale`, slack on the obstacle rows
  // when `soft`. Variables: the free control points, axis by axis (DIM · V_), then the slacks.
  void build(const OptimizationRequest<T, DIM>& rq, T scale, bool soft, OptimizationStats& stats) {
    durations_.resize(static_cast<std::size_t>(L_));
    for (int i = 0; i < L_; ++i) durations_[static_cast<std::size_t>(i)] = static_cast<double>(rq.segments[static_cast<std::size_t>(i)].duration * scale);
    build_map(rq, durations_);
    build_corridors(rq, stats);
    select_planes(rq);
    const int timed_groups = collect_timed_planes(rq, soft);
    stats.timed_planes = static_cast<int>(timed_.size());
    stats.timed_slack_groups = timed_groups;
    groups_ = soft ? static_cast<int>(planes_.size()) + timed_groups : 0;
    const int N = static_cast<int>(DIM) * V_ + groups_;
    build_objective(rq, N);
    build_equalities();

    rows_.clear();
    problem_.lb.setConstant(N, -std::numeric_limits<double>::infinity());
    problem_.ub.setConstant(N, std::numeric_limits<double>::infinity());
    for (int g = 0; g < groups_; ++g) problem_.lb[DIM * V_ + g] = 0.0;
    const double tol = params_.qp_feasibility_tol;
    corridor_rows();
    derivative_limit_rows(stats, tol);
    const int rows_before_obstacles = rows_.size();
    obstacle_rows(rq, soft, stats, tol);
    stats.obstacle_rows = rows_.size() - rows_before_obstacles;
    stats.obstacle_groups = static_cast<int>(planes_.size());
    timed_rows(rq, soft, stats, tol);

    to_dense(rows_, N, problem_.A_in, problem_.b_in);
    to_dense(eq_, N, problem_.A_eq, problem_.b_eq);
    stats.variables = N;
    stats.equalities = eq_.size();
    stats.inequalities = rows_.size();
    int finite = 0;
    for (int v = 0; v < N; ++v) finite += std::isfinite(problem_.lb[v]) + std::isfinite(problem_.ub[v]);
    stats.bounds = finite;
  }

  // Box c within `bounds`; an empty intersection degenerates to the bounds' nearest face.
  static Box clip(Box c, const Box& bounds) {
    c.min = c.min.cwiseMax(bounds.min);
    c.max = c.max.cwiseMin(bounds.max);
    for (unsigned k = 0; k < DIM; ++k)
      if (c.min[k] > c.max[k]) c.min[k] = c.max[k] = std::clamp(c.min[k], bounds.min[k], bounds.max[k]);
    return c;
  }

  // Corridors (local coordinates): the segment's box grown by the margin, within the bounds;
  // they bound the piece's variable control points. The hull of piece 0 also holds its fixed
  // control points (the current state may leave the bounds): hulls_ adds them, and obstacles
  // are selected against the hulls.
  void build_corridors(const OptimizationRequest<T, DIM>& rq, OptimizationStats& stats) {
    const Vector origin = rq.position;
    corridors_.resize(static_cast<std::size_t>(L_));
    hulls_.resize(static_cast<std::size_t>(L_));
    stats.fixed_row_violations = 0;
    const Box local_bounds(rq.position_bounds.min - origin, rq.position_bounds.max - origin);
    for (int i = 0; i < L_; ++i) {
      const auto& s = rq.segments[static_cast<std::size_t>(i)];
      const Box box(s.from.cwiseMin(s.to) - origin, s.from.cwiseMax(s.to) - origin);
      Box c = clip(box.inflated(static_cast<T>(params_.corridor_margin_m)), local_bounds);
      Box hull = c;
      if (i == 0) {
        for (int j = 0; j < 3; ++j) {
          Vector f;
          for (unsigned k = 0; k < DIM; ++k) f[k] = static_cast<T>(fixed_values_(j, k));
          if (!local_bounds.inflated(static_cast<T>(params_.qp_feasibility_tol)).contains(f)) ++stats.fixed_row_violations;
          hull.extend(f);
        }
        // Room for the robot's momentum: piece 0's variable points may go where its fixed ones
        // are (within the bounds).
        c = clip(hull, local_bounds);
      }
      corridors_[static_cast<std::size_t>(i)] = c;
      hulls_[static_cast<std::size_t>(i)] = hull;
    }
  }

  // Obstacle planes: each obstacle the piece's segment avoided that can reach its corridor.
  void select_planes(const OptimizationRequest<T, DIM>& rq) {
    const Vector origin = rq.position;
    planes_.clear();
    const Box shape(-rq.half_extents, rq.half_extents);
    for (int i = 0; i < L_; ++i) {
      const auto& s = rq.segments[static_cast<std::size_t>(i)];
      const Box reach = hulls_[static_cast<std::size_t>(i)].translated(origin).inflated(rq.half_extents);
      const Box swept = swept_box<T, DIM>(shape, s.from, s.to);
      for (std::uint32_t o = 0; o < rq.obstacles.size; ++o) {
        const auto& ob = rq.obstacles[o];
        if (!boxes_touch(reach, ob.box)) continue;
        if (std::binary_search(s.hits.begin(), s.hits.end(), o)) continue;  // not avoided: no rows
        const auto sep = separating_hyperplane_with_margin<T, DIM>(swept, ob.box);
        if (!sep) continue;  // cannot happen for an avoided obstacle (gap > kContactTolerance)
        Hyperplane<T, DIM> plane = sep->plane;
        // On the obstacle: n·x + d >= 0 on the obstacle's box, touching it.
        if (params_.plane_at_obstacle) plane.offset -= sep->margin;
        // For the robot's centre (world coordinates; local() moves it to the QP's frame).
        const Hyperplane<T, DIM> h = plane.shifted_for_box(rq.half_extents);
        // Redundant when the whole corridor is on the own side.
        if (local(h, origin).max_signed_distance(hulls_[static_cast<std::size_t>(i)]) <= T(0)) continue;
        PiecePlane<T, DIM> pp;
        pp.piece = i;
        pp.obstacle = o;
        pp.plane = h;
        planes_.push_back(pp);
      }
    }
  }

  // Timed planes: the fixed ones and the provider's for this attempt's durations. In the soft
  // retry every distinct group of softenable ones gets one slack (after the static groups).
  // Returns the number of those groups.
  int collect_timed_planes(const OptimizationRequest<T, DIM>& rq, bool soft) {
    timed_.clear();
    for (const auto& tp : rq.timed_planes) timed_.push_back(tp);
    if (rq.timed_plane_provider) rq.timed_plane_provider->timed_planes(durations_, timed_);
    timed_slack_.assign(timed_.size(), -1);
    if (!soft) return 0;
    timed_group_ids_.clear();
    for (const auto& tp : timed_)
      if (tp.softenable()) timed_group_ids_.push_back(tp.group);
    std::sort(timed_group_ids_.begin(), timed_group_ids_.end());
    timed_group_ids_.erase(std::unique(timed_group_ids_.begin(), timed_group_ids_.end()), timed_group_ids_.end());
    const int base = static_cast<int>(planes_.size());
    for (std::size_t q = 0; q < timed_.size(); ++q)
      if (timed_[q].softenable())
        timed_slack_[q] = base + static_cast<int>(std::lower_bound(timed_group_ids_.begin(), timed_group_ids_.end(), timed_[q].group) -
                                                  timed_group_ids_.begin());
    return static_cast<int>(timed_group_ids_.size());
  }

  // The objective over the N variables: per piece the weighted derivative energies and the
  // end-point deviation (one axis; identical for all), the terminal cost on the last piece when
  // stopping, the slacks' weights.
  void build_objective(const OptimizationRequest<T, DIM>& rq, int N) {
    const int n = n_;
    const Vector origin = rq.position;
    Qcp_.setZero(L_ * C_, L_ * C_);
    qlin_.setZero(L_ * C_, DIM);
    const double w[4] = {0.0, params_.weight_velocity, params_.weight_acceleration, params_.weight_jerk};
    double theta = params_.endpoint_weight;
    for (int i = 0; i < L_; ++i) {
      const double Ti = durations_[static_cast<std::size_t>(i)];
      auto blk = Qcp_.block(i * C_, i * C_, C_, C_);
      for (int d = 1; d <= 3; ++d)
        if (w[d] > 0) blk += (w[d] * std::pow(Ti, 1 - 2 * d)) * K_[d];
      const int e = cp_index(i, n);
      Qcp_(e, e) += theta;
      const Vector target = rq.segments[static_cast<std::size_t>(i)].to - origin;
      for (unsigned k = 0; k < DIM; ++k) qlin_(e, k) -= theta * static_cast<double>(target[k]);
      theta *= params_.endpoint_weight_growth;
      if (i == L_ - 1 && rq.stop_at_end && params_.terminal_weight > 0) {
        const double vs = n / Ti, as = n * (n - 1) / (Ti * Ti), wt = params_.terminal_weight;
        Eigen::Matrix<double, 3, 1> av(0.0, -vs, vs), aa(as, -2 * as, as);  // on P_{n-2}, P_{n-1}, P_n
        blk.bottomRightCorner(3, 3) += wt * (av * av.transpose() + aa * aa.transpose());
      }
    }
    QM_.noalias() = Qcp_ * M_;
    H1_.noalias() = M_.transpose() * QM_;
    H1_ = (H1_ + H1_.transpose()).eval() * 0.5;  // exactly symmetric (GEMM rounding is not)
    problem_.H.setZero(N, N);
    problem_.g.setZero(N);
    for (unsigned k = 0; k < DIM; ++k) {
      problem_.H.block(k * V_, k * V_, V_, V_) = H1_;
      tmp_.noalias() = Qcp_ * cc_.col(k);
      tmp_ += qlin_.col(k);
      problem_.g.segment(k * V_, V_).noalias() = M_.transpose() * tmp_;
    }
    for (int g = 0; g < groups_; ++g) problem_.H(DIM * V_ + g, DIM * V_ + g) = params_.soft_weight;
  }

  // Equality rows (only when not substituted): the initial state on piece 0 and continuity up to
  // acceleration at every junction, in local coordinates.
  void build_equalities() {
    eq_.clear();
    if (params_.eliminate_equalities) return;
    const int n = n_;
    for (unsigned k = 0; k < DIM; ++k) {
      const int base = static_cast<int>(k) * V_;
      // P0 = 0, P1 - P0 = v0 T/n, P2 - 2P1 + P0 = a0 T²/(n(n-1))
      eq_.add(base + cp_index(0, 0), 1.0);
      eq_.finish(0.0);
      eq_.add(base + cp_index(0, 1), 1.0);
      eq_.add(base + cp_index(0, 0), -1.0);
      eq_.finish(fixed_values_(1, k) - fixed_values_(0, k));
      eq_.add(base + cp_index(0, 2), 1.0);
      eq_.add(base + cp_index(0, 1), -2.0);
      eq_.add(base + cp_index(0, 0), 1.0);
      eq_.finish(fixed_values_(2, k) - 2 * fixed_values_(1, k) + fixed_values_(0, k));
      for (int i = 1; i < L_; ++i) {
        const double r = durations_[static_cast<std::size_t>(i)] / durations_[static_cast<std::size_t>(i - 1)];
        const int pn = base + cp_index(i - 1, n), pn1 = base + cp_index(i - 1, n - 1), pn2 = base + cp_index(i - 1, n - 2);
        const int q0 = base + cp_index(i, 0), q1 = base + cp_index(i, 1), q2 = base + cp_index(i, 2);
        eq_.add(pn, 1.0);
        eq_.add(q0, -1.0);
        eq_.finish(0.0);
        eq_.add(pn, r);
        eq_.add(pn1, -r);
        eq_.add(q1, -1.0);
        eq_.add(q0, 1.0);
        eq_.finish(0.0);
        eq_.add(pn, r * r);
        eq_.add(pn1, -2 * r * r);
        eq_.add(pn2, r * r);
        eq_.add(q2, -1.0);
        eq_.add(q1, 2.0);
        eq_.add(q0, -1.0);
        eq_.finish(0.0);
      }
    }
  }

  // Corridor / workspace on every control point: a bound when the point is a variable itself,
  // else two rows per axis.
  void corridor_rows() {
    Vector unit;
    for (int i = 0; i < L_; ++i) {
      const Box& c = corridors_[static_cast<std::size_t>(i)];
      for (int j = 0; j < C_; ++j) {
        const int js[1] = {j};
        const double ws[1] = {1.0};
        if (!functional(i, js, ws)) continue;  // fixed by the initial state (corridor contains it)
        int direct = -1;
        if (params_.eliminate_equalities ? (coef_.cwiseAbs().sum() == 1.0 && coef_.maxCoeff() == 1.0) : true) {
          for (int v = 0; v < V_; ++v)
            if (coef_[v] == 1.0) direct = v;
        }
        for (unsigned k = 0; k < DIM; ++k) {
          if (direct >= 0 && fconst_[k] == 0.0) {
            const int col = static_cast<int>(k) * V_ + direct;
            problem_.lb[col] = std::max(problem_.lb[col], static_cast<double>(c.min[k]));
            problem_.ub[col] = std::min(problem_.ub[col], static_cast<double>(c.max[k]));
            continue;
          }
          unit.setZero();
          unit[k] = T(1);
          add_row(unit, static_cast<double>(c.max[k]), -1);
          unit[k] = T(-1);
          add_row(unit, -static_cast<double>(c.min[k]), -1);
        }
      }
    }
  }

  // Velocity and acceleration limits on the derivative control points, in position units
  // (the row P_{j+1} - P_j <= v T / n, etc.).
  void derivative_limit_rows(OptimizationStats& stats, double tol) {
    const int n = n_;
    const double root = params_.limit_mode == LimitMode::Norm ? std::sqrt(static_cast<double>(DIM)) : 1.0;
    const double vlim = params_.max_velocity_mps / root, alim = params_.max_acceleration_mps2 / root;
    for (int i = 0; i < L_; ++i) {
      const double Ti = durations_[static_cast<std::size_t>(i)];
      const double vb = vlim * Ti / n, ab = alim * Ti * Ti / (n * (n - 1));
      for (int j = 0; j + 1 < C_; ++j) {
        const int js[2] = {j, j + 1};
        const double ws[2] = {-1.0, 1.0};
        limit_rows(i, functional(i, js, ws), vb, stats, tol);
      }
      for (int j = 0; j + 2 < C_; ++j) {
        const int js[3] = {j, j + 1, j + 2};
        const double ws[3] = {1.0, -2.0, 1.0};
        limit_rows(i, functional(i, js, ws), ab, stats, tol);
      }
    }
  }

  // Obstacle planes on every control point of their piece (slack column per plane when soft).
  void obstacle_rows(const OptimizationRequest<T, DIM>& rq, bool soft, OptimizationStats& stats, double tol) {
    const Vector origin = rq.position;
    for (std::size_t g = 0; g < planes_.size(); ++g) {
      const auto& pp = planes_[g];
      for (int j = 0; j < C_; ++j) {
        const int js[1] = {j};
        const double ws[1] = {1.0};
        const double b = -static_cast<double>(local(pp.plane, origin).offset);
        if (!functional(pp.piece, js, ws)) {
          if (functional_value(pp.plane.normal) > b + tol) ++stats.fixed_row_violations;
          continue;
        }
        add_row(pp.plane.normal, b, soft ? static_cast<int>(DIM) * V_ + static_cast<int>(g) : -1);
      }
    }
  }

  // Σ_j w_j P_{piece, j} over all control points of the piece (weights `w`, C of them); as
  // functional() otherwise.
  bool functional_all(int piece, const double* w) {
    coef_.setZero(V_);
    bool fixed = true;
    for (int j = 0; j < C_; ++j) {
      if (w[j] == 0.0) continue;
      const int idx = cp_index(piece, j);
      if (!fixed_[static_cast<std::size_t>(idx)]) fixed = false;
      coef_ += w[j] * M_.row(idx).transpose();
    }
    const bool elim = params_.eliminate_equalities;
    if (elim) fixed = coef_.cwiseAbs().maxCoeff() == 0.0;
    for (unsigned k = 0; k < DIM; ++k) {
      double c = 0;
      for (int j = 0; j < C_; ++j) {
        if (w[j] == 0.0) continue;
        if (elim) c += w[j] * cc_(cp_index(piece, j), k);
        else if (fixed && j < 3) c += w[j] * fixed_values_(j, k);
      }
      fconst_[k] = c;
    }
    return !fixed;
  }

  // Rows of the timed planes: for every piece a window overlaps, the plane (shifted by the
  // robot's half extents) on every control point of the piece's sub-curve over the overlap. A
  // window past the plan's end holds at the final point (the curve stays there).
  void timed_rows(const OptimizationRequest<T, DIM>& rq, bool soft, OptimizationStats& stats, double tol) {
    stats.dynamic_rows = stats.dsht_rows = stats.dsht_fixed_violations = 0;
    if (timed_.empty()) return;
    sub_keys_.clear();
    const double dsht_tol = std::max(tol, params_.dsht_fixed_row_tolerance_m);
    const Vector origin = rq.position;
    double total = 0;
    for (double d : durations_) total += d;
    for (std::size_t q = 0; q < timed_.size(); ++q) {
      const TimedPlane<T, DIM>& tp = timed_[q];
      if (!(tp.t1 >= tp.t0) || !std::isfinite(static_cast<double>(tp.t0))) continue;
      const Hyperplane<T, DIM> h = local(tp.plane.shifted_for_box(rq.half_extents), origin);
      const double a = std::clamp(static_cast<double>(tp.t0), 0.0, total);
      const double b = std::clamp(static_cast<double>(tp.t1), a, total);
      const int slack = soft && timed_slack_[q] >= 0 ? static_cast<int>(DIM) * V_ + timed_slack_[q] : -1;
      double start = 0;
      for (int i = 0; i < L_; ++i) {
        const double Ti = durations_[static_cast<std::size_t>(i)];
        const double stop = start + Ti;
        const double lo = std::max(a, start), hi = std::min(b, stop);
        const bool last = i == L_ - 1;
        // Overlap [lo, hi] with this piece; a window that only touches a junction belongs to the
        // later piece (the point is the same), except at the plan's end.
        if (hi < lo || (hi == lo && hi == stop && !last)) {
          start = stop;
          continue;
        }
        if (h.max_signed_distance(hulls_[static_cast<std::size_t>(i)]) > T(0)) {
          const double* sub = sub_curve_rows((lo - start) / Ti, (hi - start) / Ti);
          for (int j = 0; j < C_; ++j) {
            const double bnd = -static_cast<double>(h.offset);
            if (!functional_all(i, sub + static_cast<std::ptrdiff_t>(j) * C_)) {
              // Fixed by the initial state: no row is possible. Obstacle planes count the
              // violation and go on; a DSHT row must hold, so its violation refuses the attempt.
              const double v = functional_value(h.normal) - bnd;
              if (tp.source == TimedPlaneSource::Dsht) {
                if (v > dsht_tol) ++stats.dsht_fixed_violations;
              } else if (v > tol) {
                ++stats.fixed_row_violations;
              }
              continue;
            }
            add_row(h.normal, bnd, slack);
            if (tp.source == TimedPlaneSource::Dsht) ++stats.dsht_rows;
            else ++stats.dynamic_rows;
          }
        }
        start = stop;
      }
    }
  }

  // The rows of sub_curve_matrix(n_, u0, u1) one after the other (C_ weights each). The windows
  // of many planes give the same (u0, u1) (the dynamic obstacles' planes mostly cover whole
  // pieces, the teammates' DSHTs share one grid): the matrices of one timed_rows call are kept
  // by the bits of (u0, u1), up to kSubCurveCache of them.
  const double* sub_curve_rows(double u0, double u1) {
    const std::uint64_t k0 = bits_of(u0), k1 = bits_of(u1);
    const std::size_t stride = static_cast<std::size_t>(C_) * static_cast<std::size_t>(C_);
    for (std::size_t e = sub_keys_.size(); e >= 2; e -= 2)
      if (sub_keys_[e - 2] == k0 && sub_keys_[e - 1] == k1) return sub_store_.data() + (e / 2 - 1) * stride;
    sub_curve_matrix(n_, u0, u1, sub_, sub_work_);
    const std::size_t e = sub_keys_.size() / 2;
    const bool keep = e < kSubCurveCache;
    const std::size_t at = (keep ? e : kSubCurveCache) * stride;  // past the kept ones: scratch
    if (sub_store_.size() < at + stride) sub_store_.resize(at + stride);
    for (int j = 0; j < C_; ++j)
      for (int c = 0; c < C_; ++c) sub_store_[at + static_cast<std::size_t>(j * C_ + c)] = sub_(j, c);
    if (keep) {
      sub_keys_.push_back(k0);
      sub_keys_.push_back(k1);
    }
    return sub_store_.data() + at;
  }
  static std::uint64_t bits_of(double x) {
    std::uint64_t b;
    std::memcpy(&b, &x, sizeof b);
    return b;
  }
  static constexpr std::size_t kSubCurveCache = 64;

  // ± rows |functional_k| <= bound on every axis, unless fixed by the initial state.
  void limit_rows(int /*piece*/, bool variable, double bound, OptimizationStats& stats, double tol) {
    Vector unit;
    for (unsigned k = 0; k < DIM; ++k) {
      unit.setZero();
      if (!variable) {
        if (std::abs(fconst_[k]) > bound + tol) ++stats.fixed_row_violations;
        continue;
      }
      unit[k] = T(1);
      add_row(unit, bound, -1);
      unit[k] = T(-1);
      add_row(unit, bound, -1);
    }
  }

  static void to_dense(const RowBuffer& r, int N, Eigen::MatrixXd& A, Eigen::VectorXd& b) {
    const int m = r.size();
    A.setZero(m, N);
    b.resize(m);
    for (int i = 0; i < m; ++i) {
      for (int t = r.start[static_cast<std::size_t>(i)]; t < r.start[static_cast<std::size_t>(i) + 1]; ++t)
        A(i, r.cols[static_cast<std::size_t>(t)]) += r.vals[static_cast<std::size_t>(t)];
      b[i] = r.rhs[static_cast<std::size_t>(i)];
    }
  }

  void extract(const OptimizationRequest<T, DIM>& rq, PiecewiseCurve<T, DIM>& out) {
    out.clear();
    cps_.resize(L_ * C_, DIM);
    for (unsigned k = 0; k < DIM; ++k) {
      cps_.col(k).noalias() = M_ * result_.x.segment(k * V_, V_);
      cps_.col(k) += cc_.col(k);
    }
    if (!params_.eliminate_equalities)  // piece 0's fixed points hold by equality; use their exact values
      for (int j = 0; j < 3; ++j)
        for (unsigned k = 0; k < DIM; ++k) cps_(j, k) = fixed_values_(j, k);
    for (int i = 0; i < L_; ++i) {
      typename BezierCurve<T, DIM>::ControlPoints P(static_cast<int>(DIM), C_);
      for (int j = 0; j < C_; ++j)
        for (unsigned k = 0; k < DIM; ++k) P(k, j) = static_cast<T>(cps_(cp_index(i, j), k)) + rq.position[k];
      out.append(BezierCurve<T, DIM>(static_cast<T>(durations_[static_cast<std::size_t>(i)]), P));
    }
  }

  MediumHorizonParams params_;
  int n_ = 7, C_ = 8, L_ = 0, F_ = 0, V_ = 0, groups_ = 0;
  Eigen::MatrixXd K_[4];
  Eigen::MatrixXd M_, cc_, Qcp_, qlin_, QM_, H1_, cps_;
  Eigen::Matrix<double, 3, static_cast<int>(DIM)> fixed_values_ = Eigen::Matrix<double, 3, static_cast<int>(DIM)>::Zero();
  Eigen::VectorXd coef_, tmp_;
  double fconst_[DIM] = {};
  std::vector<char> fixed_;
  std::vector<double> durations_;
  std::vector<Box> corridors_, hulls_;
  std::vector<PiecePlane<T, DIM>> planes_, accepted_planes_;
  std::vector<TimedPlane<T, DIM>> timed_, accepted_timed_;
  std::vector<int> timed_slack_;
  std::vector<std::uint32_t> timed_group_ids_;
  Eigen::MatrixXd sub_, sub_work_;
  std::vector<std::uint64_t> sub_keys_;  ///< (u0, u1) bits of the kept sub-curve matrices
  std::vector<double> sub_store_;        ///< their rows (sub_curve_rows)
  RowBuffer rows_, eq_;
  qp::Problem problem_;
  qp::Result result_;
};

extern template class TrajectoryOptimizer<double, 3>;
extern template class TrajectoryOptimizer<double, 2>;

}  // namespace mrnav::mh
