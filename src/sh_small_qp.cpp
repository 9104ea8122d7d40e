// Goldfarb–Idnani dual active-set QP for few variables (the SH filter's backend, DESIGN §6.4).
// With H = L Lᵀ and z = Lᵀx the problem is the projection of z0 = -L⁻¹g onto {ñᵢᵀz <= bᵢ},
// ñᵢ = L⁻¹aᵢ; the dual method starts at z0 and adds violated rows one at a time.
#include "mrnav/sh/small_qp.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "mrnav/core/math.hpp"

namespace mrnav::sh {

namespace {
// A row whose normal keeps less than this fraction of its length after projection onto the
// null space of the active normals counts as linearly dependent on them.
constexpr double kDependentFraction = 1e-10;

void grow(Eigen::VectorXd& v, Eigen::Index n) {
  if (v.size() < n) v.resize(n);
}
void grow(Eigen::MatrixXd& m, Eigen::Index r, Eigen::Index c) {
  if (m.rows() < r || m.cols() < c) m.resize(std::max(r, m.rows()), std::max(c, m.cols()));
}
}  // namespace

void SmallQpSolver::reserve(int n, int m) {
  grow(L_, n, n);
  grow(sqrt_d_, n);
  grow(N_, n, m);
  grow(b_, m);
  grow(norm_, m);
  if (static_cast<int>(is_active_.size()) < m) is_active_.resize(m);
  if (static_cast<int>(active_.capacity()) < n) active_.reserve(n);
  grow(u_, n);
  grow(Q_, n, n);
  grow(R_, n, n);
  grow(z_, n);
  grow(z0_, n);
  grow(c_, n);
  grow(res_, n);
  grow(r_, n);
  grow(tmp_, n);
}

qp::Result SmallQpSolver::solve(const qp::Problem& p, const qp::Options& o) {
  qp::Result r;
  solve_into(p, o, r);
  return r;
}

bool SmallQpSolver::load(const qp::Problem& p) {
  const int n = static_cast<int>(p.g.size());
  const Eigen::Index m_in = p.A_in.rows();
  if (n <= 0 || p.H.rows() != n || p.H.cols() != n) return false;
  if (p.A_eq.rows() != 0 || p.b_eq.size() != 0) return false;
  if (p.b_in.size() != m_in || (m_in > 0 && p.A_in.cols() != n)) return false;
  if ((p.lb.size() != 0 && p.lb.size() != n) || (p.ub.size() != 0 && p.ub.size() != n)) return false;
  n_ = n;
  const int max_rows = static_cast<int>(m_in) + 2 * n;
  reserve(n, max_rows);
  if (!factor(p.H)) return false;
  // z0 = -L⁻¹ g.
  for (int k = 0; k < n; ++k) {
    if (!std::isfinite(p.g[k])) return false;
    tmp_[k] = -p.g[k];
  }
  transform(0);  // borrow column 0 for the result
  for (int k = 0; k < n; ++k) z0_[k] = N_(k, 0);
  rows_ = 0;
  return load_rows(p) && load_bounds(p);
}

bool SmallQpSolver::factor(const Eigen::MatrixXd& H) {
  // H = L Lᵀ (lower triangle read), detecting the diagonal case.
  const int n = n_;
  diagonal_ = true;
  for (int j = 0; j < n && diagonal_; ++j)
    for (int i = j + 1; i < n; ++i)
      if (H(i, j) != 0.0) {
        diagonal_ = false;
        break;
      }
  identity_ = diagonal_;
  if (diagonal_) {
    for (int k = 0; k < n; ++k) {
      const double d = H(k, k);
      if (!(d > 0.0) || !std::isfinite(d)) return false;
      sqrt_d_[k] = std::sqrt(d);
      identity_ = identity_ && d == 1.0;
    }
    return true;
  }
  for (int j = 0; j < n; ++j) {
    double d = H(j, j);
    for (int k = 0; k < j; ++k) d -= L_(j, k) * L_(j, k);
    if (!(d > 0.0) || !std::isfinite(d)) return false;
    L_(j, j) = std::sqrt(d);
    for (int i = j + 1; i < n; ++i) {
      double s = H(i, j);
      for (int k = 0; k < j; ++k) s -= L_(i, k) * L_(j, k);
      L_(i, j) = s / L_(j, j);
    }
  }
  return true;
}

void SmallQpSolver::transform(int col) {
  const int n = n_;
  if (identity_) {
    for (int k = 0; k < n; ++k) N_(k, col) = tmp_[k];
  } else if (diagonal_) {
    for (int k = 0; k < n; ++k) N_(k, col) = tmp_[k] / sqrt_d_[k];
  } else {
    for (int i = 0; i < n; ++i) {
      double s = tmp_[i];
      for (int k = 0; k < i; ++k) s -= L_(i, k) * N_(k, col);
      N_(i, col) = s / L_(i, i);
    }
  }
}

bool SmallQpSolver::load_rows(const qp::Problem& p) {
  const int n = n_;
  for (Eigen::Index i = 0; i < p.A_in.rows(); ++i) {
    const double b = p.b_in[i];
    if (std::isnan(b) || b == -kInf) return false;
    if (b == kInf) continue;
    double finite = 0.0;
    for (int k = 0; k < n; ++k) {
      tmp_[k] = p.A_in(i, k);
      finite *= tmp_[k];  // stays 0 unless an entry is inf or NaN
    }
    if (finite != 0.0) return false;
    transform(rows_);
    b_[rows_] = b;
    double nsq = 0.0;
    for (int k = 0; k < n; ++k) nsq += N_(k, rows_) * N_(k, rows_);
    norm_[rows_] = nsq;
    if (nsq == 0.0) {
      if (b < 0.0) {  // 0 <= b fails: keep it so that the solve reports Infeasible
        norm_[rows_] = 1.0;
      } else {
        continue;
      }
    }
    ++rows_;
  }
  return true;
}

bool SmallQpSolver::load_bounds(const qp::Problem& p) {
  const int n = n_;
  for (int side = 0; side < 2; ++side) {
    const Eigen::VectorXd& bound = side == 0 ? p.ub : p.lb;
    if (bound.size() != n) continue;
    for (int k = 0; k < n; ++k) {
      const double v = bound[k];
      if (std::isnan(v) || (side == 0 && v == -kInf) || (side == 1 && v == kInf)) return false;
      if (std::isinf(v)) continue;
      tmp_.head(n).setZero();
      tmp_[k] = side == 0 ? 1.0 : -1.0;
      transform(rows_);
      b_[rows_] = side == 0 ? v : -v;
      norm_[rows_] = N_.col(rows_).head(n).squaredNorm();
      ++rows_;
    }
  }
  return true;
}

void SmallQpSolver::to_x(Eigen::VectorXd& x) const {
  const int n = n_;
  if (diagonal_) {
    for (int k = 0; k < n; ++k) x[k] = z_[k] / sqrt_d_[k];
  } else {  // Lᵀ x = z, back substitution
    for (int i = n - 1; i >= 0; --i) {
      double s = z_[i];
      for (int k = i + 1; k < n; ++k) s -= L_(k, i) * x[k];
      x[i] = s / L_(i, i);
    }
  }
}

void SmallQpSolver::project(int row) {
  const int n = n_, q = static_cast<int>(active_.size());
  for (int k = 0; k < n; ++k) res_[k] = N_(k, row);
  for (int j = 0; j < q; ++j) c_[j] = 0.0;
  for (int pass = 0; pass < 2; ++pass)
    for (int j = 0; j < q; ++j) {
      double s = 0.0;
      for (int k = 0; k < n; ++k) s += Q_(k, j) * res_[k];
      c_[j] += s;
      for (int k = 0; k < n; ++k) res_[k] -= s * Q_(k, j);
    }
}

void SmallQpSolver::refactor() {
  std::vector<int>& act = active_;
  const int q_total = static_cast<int>(act.size());
  const int n = n_;
  // Rebuild column by column (Gram–Schmidt with one re-orthogonalisation pass).
  for (int j = 0; j < q_total; ++j) {
    const int row = act[j];
    for (int k = 0; k < n; ++k) res_[k] = N_(k, row);
    for (int i = 0; i < j; ++i) c_[i] = 0.0;
    for (int pass = 0; pass < 2; ++pass)
      for (int i = 0; i < j; ++i) {
        double s = 0.0;
        for (int k = 0; k < n; ++k) s += Q_(k, i) * res_[k];
        c_[i] += s;
        for (int k = 0; k < n; ++k) res_[k] -= s * Q_(k, i);
      }
    double rn = 0.0;
    for (int k = 0; k < n; ++k) rn += res_[k] * res_[k];
    rn = std::sqrt(rn);
    for (int i = 0; i < j; ++i) R_(i, j) = c_[i];
    for (int i = j + 1; i < n; ++i) R_(i, j) = 0.0;
    R_(j, j) = rn;
    for (int k = 0; k < n; ++k) Q_(k, j) = rn > 0.0 ? res_[k] / rn : 0.0;
  }
}

void SmallQpSolver::drop(int position) {
  const int q = static_cast<int>(active_.size());
  is_active_[active_[position]] = 0;
  for (int j = position; j + 1 < q; ++j) {
    active_[j] = active_[j + 1];
    u_[j] = u_[j + 1];
  }
  active_.pop_back();
  refactor();
}

void SmallQpSolver::solve_into(const qp::Problem& p, const qp::Options& o, qp::Result& out) {
  out.iterations = 0;
  if (!load(p)) {
    out.status = qp::Status::InvalidInput;
    out.objective = 0;
    out.max_violation = kInf;
    return;
  }
  const int n = n_;
  if (out.x.size() != n) out.x.resize(n);
  for (int k = 0; k < n; ++k) z_[k] = z0_[k];
  active_.clear();
  std::fill(is_active_.begin(), is_active_.begin() + rows_, 0);

  qp::Status status = qp::Status::Optimal;
  int iterations = 0;
  for (;;) {
    // Step 1: the most violated row, at a tolerance a little tighter than the one the result is
    // judged by. Step 2: make it active.
    to_x(out.x);
    const int p_row = entering_row(0.1 * qp::violation_threshold(o, out.x));
    if (p_row < 0) break;
    status = activate(p_row, o.max_iterations, iterations);
    if (status != qp::Status::Optimal) break;
  }

  to_x(out.x);
  out.iterations = iterations;
  out.objective = qp::objective(p, out.x);
  out.max_violation = qp::max_violation(p, out.x);
  if (status == qp::Status::Optimal && !(out.max_violation <= qp::violation_threshold(o, out.x)))
    status = qp::Status::Numerical;
  out.status = status;
}

int SmallQpSolver::entering_row(double tol) const {
  // The inactive row of largest violation over normal length (ties: the lowest index), among
  // those violated by more than tol; -1 when none is.
  const int n = n_;
  int p_row = -1;
  double best = 0.0;
  for (int i = 0; i < rows_; ++i) {
    if (is_active_[i]) continue;
    double s = -b_[i];
    for (int k = 0; k < n; ++k) s += N_(k, i) * z_[k];
    if (s > tol) {
      const double score = s * s / norm_[i];  // (violation / |ñ|)²
      if (score > best) {
        best = score;
        p_row = i;
      }
    }
  }
  return p_row;
}

qp::Status SmallQpSolver::activate(int p_row, int max_iterations, int& iterations) {
  // Move primal and dual until p_row is active, dropping blocking rows. Optimal: it is active.
  const int n = n_;
  double u_p = 0.0;
  for (;;) {
    if (++iterations > max_iterations) return qp::Status::IterationLimit;
    const int q = static_cast<int>(active_.size());
    project(p_row);  // c_ = Qᵀñ_p, res_ = (I - QQᵀ) ñ_p; primal direction dz = -res_
    int l = -1;
    const double t1 = dual_step(q, l);
    double res2 = 0.0;
    for (int k = 0; k < n; ++k) res2 += res_[k] * res_[k];
    const bool dependent = q == n || res2 <= kDependentFraction * kDependentFraction * norm_[p_row];
    double s_p = -b_[p_row];
    for (int k = 0; k < n; ++k) s_p += N_(k, p_row) * z_[k];
    const double t2 = dependent ? kInf : std::max(0.0, s_p) / res2;

    if (t1 == kInf && t2 == kInf) return qp::Status::Infeasible;
    if (t2 == kInf) {  // dual step only, then drop the blocking row
      for (int j = 0; j < q; ++j) u_[j] -= t1 * r_[j];
      u_p += t1;
      drop(l);
      continue;
    }
    const double t = std::min(t1, t2);
    for (int k = 0; k < n; ++k) z_[k] -= t * res_[k];
    for (int j = 0; j < q; ++j) u_[j] -= t * r_[j];
    u_p += t;
    if (t2 <= t1) {  // full step: p_row becomes active (res_ and c_ are its QR column)
      const double rn = std::sqrt(res2);
      for (int i = 0; i < q; ++i) R_(i, q) = c_[i];
      for (int i = q + 1; i < n; ++i) R_(i, q) = 0.0;
      R_(q, q) = rn;
      for (int k = 0; k < n; ++k) Q_(k, q) = res_[k] / rn;
      active_.push_back(p_row);
      u_[q] = u_p;
      is_active_[p_row] = 1;
      return qp::Status::Optimal;
    }
    drop(l);  // partial step: the blocking row leaves, p_row is tried again
  }
}

double SmallQpSolver::dual_step(int q, int& blocking) {
  // r = R⁻¹ c; the largest dual step before an active multiplier reaches zero (inf: none
  // blocks), and that row's position.
  for (int j = q - 1; j >= 0; --j) {
    double s = c_[j];
    for (int i = j + 1; i < q; ++i) s -= R_(j, i) * r_[i];
    r_[j] = s / R_(j, j);
  }
  double t1 = kInf;
  blocking = -1;
  for (int j = 0; j < q; ++j)
    if (r_[j] > 0.0) {
      const double ratio = u_[j] / r_[j];
      if (ratio < t1) {
        t1 = ratio;
        blocking = j;
      }
    }
  return t1;
}

}  // namespace mrnav::sh
