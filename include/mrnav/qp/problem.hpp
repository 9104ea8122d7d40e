// Dense convex QP data (min ½xᵀHx + gᵀx s.t. A_eq x = b_eq, A_in x <= b_in, lb <= x <= ub),
// status codes and the result type shared by every QP backend (DESIGN.md §6.4).
#pragma once

#include <Eigen/Core>

namespace mrnav::qp {

/// min ½ xᵀHx + gᵀx  s.t.  A_eq x = b_eq,  A_in x <= b_in,  lb <= x <= ub.
/// Units are the caller's; scale rows and variables to O(1) where possible (tolerances are
/// absolute).
struct Problem {
  Eigen::MatrixXd H;     ///< n x n symmetric PSD, positive definite on the null space of A_eq
  Eigen::VectorXd g;     ///< n
  Eigen::MatrixXd A_eq;  ///< m_eq x n (0 rows allowed; a 0 x 0 matrix is accepted too)
  Eigen::VectorXd b_eq;  ///< m_eq
  Eigen::MatrixXd A_in;  ///< m_in x n (0 rows allowed; a 0 x 0 matrix is accepted too)
  Eigen::VectorXd b_in;  ///< m_in; entries may be +infinity (row ignored), not -infinity or NaN
  Eigen::VectorXd lb;    ///< size n, or size 0 meaning unbounded; entries may be -infinity
  Eigen::VectorXd ub;    ///< size n, or size 0 meaning unbounded; entries may be +infinity

  /// n, the number of variables (the size of g).
  int num_variables() const { return static_cast<int>(g.size()); }
};

/// Outcome of a solve. Infeasible is reported only when no point violates every row and bound
/// by at most the feasibility threshold; Optimal only with max_violation <= that threshold.
enum class Status {
  Optimal,         ///< x is the minimiser
  Infeasible,      ///< no feasible point (x: the least-violating point found, or empty)
  IterationLimit,  ///< Options::max_iterations reached; x is the last iterate
  Numerical,       ///< the backend failed for numerical reasons (or could not certify a status)
  InvalidInput,    ///< mismatched sizes, NaN, -inf in b_in, H not symmetric or not PD on null(A_eq)
};

/// "optimal", "infeasible", "iteration_limit", "numerical", "invalid_input".
const char* to_string(Status s);

struct Options {
  double feasibility_tol = 1e-7;  ///< absolute violation allowed, scaled by max(1, |x|_inf), > 0
  int max_iterations = 1000;      ///< active-set changes (DualActiveSet) / evaluations (SLSQP), > 0
};

struct Result {
  Status status = Status::Numerical;
  Eigen::VectorXd x;         ///< best point found (meaningful when Optimal)
  double objective = 0;      ///< ½xᵀHx + gᵀx at x
  double max_violation = 0;  ///< max over all rows and bounds of the violation at x (>= 0)
  int iterations = 0;        ///< backend-specific count (see Options::max_iterations)
};

/// ½xᵀHx + gᵀx (uses the full H).
double objective(const Problem& p, const Eigen::VectorXd& x);

/// max(|A_eq x - b_eq|, A_in x - b_in, lb - x, x - ub, 0); +infinity if x has the wrong size or
/// a non-finite entry.
double max_violation(const Problem& p, const Eigen::VectorXd& x);

/// The violation a point x may have and still count as feasible:
/// o.feasibility_tol * max(1, |x|_inf). Every backend uses this for Optimal and Infeasible.
double violation_threshold(const Options& o, const Eigen::Ref<const Eigen::VectorXd>& x);

/// Dimension checks (plus: no NaN, b_in not -inf, lb not +inf, ub not -inf, H symmetric to
/// 1e-9 relative) -> Status::Optimal meaning "ok", or Status::InvalidInput. lb > ub is not
/// invalid input: such a problem is infeasible.
Status validate(const Problem& p);

}  // namespace mrnav::qp
