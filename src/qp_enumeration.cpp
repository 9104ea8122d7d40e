// Active-set enumeration QP oracle: solve the KKT system of every candidate active set
// (Nocedal & Wright, Numerical Optimization, §16.1 and Thm. 16.4) and keep the best valid point.
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include <Eigen/LU>

#include "mrnav/core/math.hpp"
#include "mrnav/qp/enumeration.hpp"

namespace mrnav::qp {

namespace {

constexpr int kMaxKkt = 2 * kEnumerationMaxVariables;
using KktMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxKkt, kMaxKkt>;
using KktVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxKkt, 1>;
using SmallVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kEnumerationMaxVariables, 1>;
using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxKkt,
                                kEnumerationMaxVariables>;
constexpr double kIndependenceTol = 1e-9;  // relative residual below which a row is dependent

// One inequality row: A_in.row(in_row) x <= b, or (in_row < 0) sign * x_var <= b for a bound.
struct Row {
  int in_row;
  int var;
  double sign;
  double b;
};

// The lowest-objective point offered so far.
struct Best {
  Eigen::VectorXd x;
  double objective = std::numeric_limits<double>::infinity();
  bool found = false;
  void offer(const Eigen::VectorXd& candidate, double f) {
    if (!(f < objective)) return;
    objective = f;
    x = candidate;
    found = true;
  }
};

// The rows with a finite right-hand side: A_in, then the upper bounds, then the lower bounds.
std::vector<Row> inequality_rows(const Problem& p) {
  std::vector<Row> rows;
  for (int i = 0; i < p.A_in.rows(); ++i)
    if (std::isfinite(p.b_in[i])) rows.push_back({i, -1, 0.0, p.b_in[i]});
  for (int j = 0; j < static_cast<int>(p.ub.size()); ++j)
    if (std::isfinite(p.ub[j])) rows.push_back({-1, j, 1.0, p.ub[j]});
  for (int j = 0; j < static_cast<int>(p.lb.size()); ++j)
    if (std::isfinite(p.lb[j])) rows.push_back({-1, j, -1.0, -p.lb[j]});
  return rows;
}

// A maximal independent subset of the equality rows (Gram–Schmidt); the dependent ones are
// checked through max_violation at the end.
std::vector<int> independent_equalities(const Problem& p, int n) {
  RowMatrix basis(n, n);
  std::vector<int> eq_rows;
  for (int i = 0; i < p.A_eq.rows(); ++i) {
    if (static_cast<int>(eq_rows.size()) == n) break;
    SmallVector v = p.A_eq.row(i).transpose();
    const double norm0 = v.norm();
    for (int k = 0; k < static_cast<int>(eq_rows.size()); ++k)
      v -= basis.row(k).dot(v) * basis.row(k).transpose();
    if (norm0 > 0 && v.norm() > kIndependenceTol * norm0) {
      basis.row(static_cast<Eigen::Index>(eq_rows.size())) = v.transpose() / v.norm();
      eq_rows.push_back(i);
    }
  }
  return eq_rows;
}

// The next combination of `comb.size()` indices out of m, in lexicographic order: advance the
// last index that can move, or go on to the first combination one larger (up to max_size).
// Returns false when there is none.
bool next_combination(std::vector<int>& comb, int m, int max_size) {
  const int k = static_cast<int>(comb.size());
  int i = k - 1;
  while (i >= 0 && comb[i] == m - k + i) --i;
  if (i >= 0) {
    ++comb[i];
    for (int j = i + 1; j < k; ++j) comb[j] = comb[j - 1] + 1;
    return true;
  }
  if (k >= max_size) return false;
  comb.resize(k + 1);
  for (int j = 0; j <= k; ++j) comb[j] = j;
  return true;
}

// Solves the KKT system of "the equalities eq_rows and the rows `active` hold with equality"
// into sol (x, then the multipliers). False when it is singular.
bool solve_kkt(const Problem& p, const std::vector<int>& eq_rows, const std::vector<Row>& rows,
               const std::vector<int>& active, KktMatrix& K, KktVector& rhs, KktVector& sol) {
  const int n = p.num_variables();
  const int r = static_cast<int>(eq_rows.size());
  const int k_active = static_cast<int>(active.size());
  const int c = r + k_active, dim = n + c;
  K.setZero(dim, dim);
  rhs.setZero(dim);
  K.topLeftCorner(n, n) = p.H;
  rhs.head(n) = -p.g;
  for (int e = 0; e < r; ++e) {
    K.block(n + e, 0, 1, n) = p.A_eq.row(eq_rows[e]);
    rhs[n + e] = p.b_eq[eq_rows[e]];
  }
  for (int a = 0; a < k_active; ++a) {
    const Row& row = rows[active[a]];
    if (row.in_row >= 0) {
      K.block(n + r + a, 0, 1, n) = p.A_in.row(row.in_row);
    } else {
      K(n + r + a, row.var) = row.sign;
    }
    rhs[n + r + a] = row.b;
  }
  K.topRightCorner(n, c) = K.bottomLeftCorner(c, n).transpose();
  Eigen::FullPivLU<KktMatrix> lu(K);
  if (!lu.isInvertible()) return false;
  sol = lu.solve(rhs);
  return true;
}

}  // namespace

Result solve_by_enumeration(const Problem& p, const Options& o) {
  Result out;
  if (validate(p) != Status::Optimal) {
    out.status = Status::InvalidInput;
    return out;
  }
  const int n = p.num_variables();
  const std::vector<Row> rows = inequality_rows(p);
  const int m = static_cast<int>(rows.size());
  if (n > kEnumerationMaxVariables) {
    out.status = Status::InvalidInput;
    return out;
  }
  const std::vector<int> eq_rows = independent_equalities(p, n);
  const int r = static_cast<int>(eq_rows.size());
  const int max_active = n - r;
  double subsets = 0;
  for (int k = 0; k <= std::min(max_active, m); ++k) subsets += binomial(m, k);
  if (subsets > kEnumerationMaxSubsets) {
    out.status = Status::InvalidInput;
    return out;
  }

  // Every combination of at most max_active rows, in lexicographic order per size: `any` keeps
  // the best primal feasible KKT point, `best` the best with non-negative multipliers too.
  Eigen::VectorXd x(n);
  Best best, any;
  best.x.resize(n);
  any.x.resize(n);
  int solved = 0;
  KktMatrix K;
  KktVector rhs, sol;
  std::vector<int> active;
  active.reserve(static_cast<std::size_t>(std::max(max_active, 0)));
  std::vector<int> comb;
  bool more = true;
  while (more) {
    active.assign(comb.begin(), comb.end());
    more = next_combination(comb, m, std::min(max_active, m));
    if (!solve_kkt(p, eq_rows, rows, active, K, rhs, sol)) continue;
    ++solved;
    x = sol.head(n);
    if (!(max_violation(p, x) <= violation_threshold(o, x))) continue;
    const double f = objective(p, x);
    any.offer(x, f);
    const int k_active = static_cast<int>(active.size());
    const double lambda_scale =
        1.0 + (k_active > 0 ? sol.tail(k_active).lpNorm<Eigen::Infinity>() : 0.0);
    bool dual_ok = true;
    for (int a = 0; a < k_active; ++a) dual_ok = dual_ok && sol[n + r + a] >= -1e-9 * lambda_scale;
    if (dual_ok) best.offer(x, f);
  }
  out.iterations = solved;
  if (best.found) {
    out.status = Status::Optimal;
    out.x = best.x;
  } else if (any.found) {
    out.status = Status::Numerical;
    out.x = any.x;
  } else {
    out.status = Status::Infeasible;
    return out;
  }
  out.objective = objective(p, out.x);
  out.max_violation = max_violation(p, out.x);
  return out;
}

}  // namespace mrnav::qp
