// Goldfarb–Idnani dual active-set method (Goldfarb & Idnani 1983, Math. Programming 27:1–33,
// steps 1–3 of their algorithm) on the whitened, equality-eliminated QP: H = I, so J = Q.
#include <algorithm>
#include <cmath>
#include <limits>

#include "mrnav/core/math.hpp"
#include "mrnav/qp/dual_active_set.hpp"

namespace mrnav::qp {

namespace {

constexpr double kDependentTol = 1e-12;  // |J2ᵀn| <= this·|n|: n in the span of active normals
constexpr double kRatioTol = 1e-12;      // r_j <= this·|r|_inf: r_j does not block the dual step
constexpr double kAddFraction = 1e-3;    // add rows violated by more than this × the threshold
constexpr double kCertificateTol = 1e-9; // |Σ y_k n_k| <= this·Σ y_k |n_k| for a Farkas ray
constexpr Eigen::Index kSparseMinEntries = 4096;  // A_in smaller than this: always dense
constexpr double kSparseMaxDensity = 0.2;          // A_in denser than this: dense

void grow(Eigen::VectorXd& v, Eigen::Index n) {
  if (v.size() < n) v.resize(n);
}
void grow(Eigen::MatrixXd& m, Eigen::Index rows, Eigen::Index cols) {
  if (m.rows() < rows || m.cols() < cols)
    m.resize(std::max(rows, m.rows()), std::max(cols, m.cols()));
}

// Columns a, b of M (first `rows` entries) <- (c·a + s·b, -s·a + c·b).
void rotate_columns(Eigen::MatrixXd& M, Eigen::Index rows, Eigen::Index a, Eigen::Index b,
                    double c, double s) {
  double* ca = M.col(a).data();
  double* cb = M.col(b).data();
  for (Eigen::Index i = 0; i < rows; ++i) {
    const double t1 = ca[i], t2 = cb[i];
    ca[i] = c * t1 + s * t2;
    cb[i] = -s * t1 + c * t2;
  }
}

}  // namespace

Result DualActiveSetSolver::solve(const Problem& p, const Options& o) {
  Result r;
  solve_into(p, o, r);
  return r;
}

void DualActiveSetSolver::constraint_normal(const Problem& p, int k,
                                            Eigen::Ref<Eigen::VectorXd> d) const {
  const Eigen::MatrixXd& Tt = reduction_.Tt();
  if (k < m_in_ && sparse_rows_) {
    d.setZero();
    for (int e = row_start_[k]; e < row_start_[k + 1]; ++e)
      d += row_values_[e] * Tt.col(row_cols_[e]);
  } else if (k < m_in_) {
    d.noalias() = Tt * p.A_in.row(k).transpose();
  } else if (k < m_in_ + n_) {
    d = Tt.col(k - m_in_);
  } else {
    d = -Tt.col(k - m_in_ - n_);
  }
}

int DualActiveSetSolver::most_violated(const Problem& p, double add_tol, double& violation) {
  int best = -1;
  double worst = add_tol;
  if (m_in_ > 0) {
    auto v = viol_.head(m_in_);
    if (sparse_rows_) {
      for (int k = 0; k < m_in_; ++k) {
        double a = 0;
        for (int e = row_start_[k]; e < row_start_[k + 1]; ++e)
          a += row_values_[e] * x_[row_cols_[e]];
        v[k] = a - p.b_in[k];
      }
    } else {
      v.noalias() = p.A_in * x_.head(n_);
      v -= p.b_in;
    }
    for (int k = 0; k < m_in_; ++k)
      if (v[k] > worst && !is_active_[k]) {
        worst = v[k];
        best = k;
      }
  }
  if (p.ub.size() == n_)
    for (int j = 0; j < n_; ++j) {
      const double v = x_[j] - p.ub[j];
      if (v > worst && !is_active_[m_in_ + j]) {
        worst = v;
        best = m_in_ + j;
      }
    }
  if (p.lb.size() == n_)
    for (int j = 0; j < n_; ++j) {
      const double v = p.lb[j] - x_[j];
      if (v > worst && !is_active_[m_in_ + n_ + j]) {
        worst = v;
        best = m_in_ + n_ + j;
      }
    }
  violation = worst;
  return best;
}

void DualActiveSetSolver::build_sparse_rows(const Problem& p) {
  // Worth it only for large, sparse A_in (the spline QP: <= 6 non-zeros per row of 144): rows
  // are then evaluated in O(nnz) instead of O(m n) per iteration. One pass over the dense
  // column-major data collects the non-zeros; a second over them fills the rows.
  sparse_rows_ = false;
  const Eigen::Index m = p.A_in.rows(), n = p.A_in.cols(), size = m * n;
  if (size < kSparseMinEntries) return;
  const Eigen::Index max_nnz = static_cast<Eigen::Index>(kSparseMaxDensity * size);
  row_start_.assign(m + 1, 0);
  triplet_rows_.clear();
  triplet_cols_.clear();
  triplet_values_.clear();
  const double* a = p.A_in.data();
  for (Eigen::Index j = 0; j < n; ++j)
    for (Eigen::Index i = 0; i < m; ++i) {
      const double v = a[j * m + i];
      if (v == 0.0) continue;
      if (static_cast<Eigen::Index>(triplet_values_.size()) >= max_nnz) return;  // too dense
      triplet_rows_.push_back(static_cast<int>(i));
      triplet_cols_.push_back(static_cast<int>(j));
      triplet_values_.push_back(v);
      ++row_start_[i + 1];
    }
  for (Eigen::Index i = 0; i < m; ++i) row_start_[i + 1] += row_start_[i];
  const std::size_t nnz = triplet_values_.size();
  row_cols_.resize(nnz);
  row_values_.resize(nnz);
  row_fill_.assign(row_start_.begin(), row_start_.end() - 1);
  for (std::size_t e = 0; e < nnz; ++e) {  // column order: each row's entries come out sorted
    const int slot = row_fill_[triplet_rows_[e]]++;
    row_cols_[slot] = triplet_cols_[e];
    row_values_[slot] = triplet_values_[e];
  }
  sparse_rows_ = true;
}

void DualActiveSetSolver::add_active(int k, double e) {
  // Reflect the trailing part d2 of dvec = Jᵀn_p onto a multiple of its first axis (and J2 with
  // it: J2 <- J2 (I - 2 v vᵀ / vᵀv)) so that only the first q+1 entries of dvec are non-zero.
  const int free_dims = p_ - q_;
  if (free_dims > 1) {
    auto d2 = dvec_.segment(q_, free_dims);
    const double norm = d2.norm();
    const double alpha = d2[0] > 0 ? -norm : norm;  // reflect away from d2 to avoid cancellation
    auto v = w_.head(free_dims);
    v = d2;
    v[0] -= alpha;
    const double vv = v.squaredNorm();
    if (vv > 0) {
      auto J2 = J_.block(0, q_, p_, free_dims);
      auto Jv = zstep_.head(p_);
      Jv.noalias() = J2 * v;
      J2.noalias() -= (2.0 / vv) * Jv * v.transpose();
    }
    d2.setZero();
    d2[0] = alpha;
  }
  R_.col(q_).head(q_ + 1) = dvec_.head(q_ + 1);
  N_act_.col(q_).head(p_) = np_.head(p_);
  active_[q_] = k;
  e_act_[q_] = e;
  is_active_[k] = 1;
  ++q_;
}

void DualActiveSetSolver::drop_active(int l) {
  is_active_[active_[l]] = 0;
  for (int k = l; k < q_ - 1; ++k) {
    active_[k] = active_[k + 1];
    e_act_[k] = e_act_[k + 1];
    N_act_.col(k).head(p_) = N_act_.col(k + 1).head(p_);
    R_.col(k).head(k + 2) = R_.col(k + 1).head(k + 2);
  }
  for (int k = l; k < q_; ++k) u_[k] = u_[k + 1];  // includes the pending multiplier at q_
  --q_;
  // R is now upper Hessenberg from column l on: rotate rows (j, j+1) back to triangular form.
  for (int j = l; j < q_; ++j) {
    const double a = R_(j, j), b = R_(j + 1, j);
    if (b == 0.0) continue;
    const double h = std::sqrt(a * a + b * b);
    const double c = a / h, s = b / h;
    R_(j, j) = h;
    R_(j + 1, j) = 0.0;
    for (int col = j + 1; col < q_; ++col) {
      const double t1 = R_(j, col), t2 = R_(j + 1, col);
      R_(j, col) = c * t1 + s * t2;
      R_(j + 1, col) = -s * t1 + c * t2;
    }
    rotate_columns(J_, p_, j, j + 1, c, s);
  }
}

bool DualActiveSetSolver::certify_infeasible(const Eigen::Ref<const Eigen::VectorXd>& r,
                                             double e_p, double thr) {
  // n_p = N_A r with r <= 0: y = [-r; 1] >= 0 has Σ y_k n_k = 0, so for every z the weighted
  // mean of the rows' violations is -yᵀe / Σy: some row is violated by at least that much.
  auto y = zstep_.head(q_);
  for (int j = 0; j < q_; ++j) y[j] = std::max(0.0, -r[j]);
  auto w = w_.head(p_);
  w = np_.head(p_);
  double scale = np_.head(p_).norm();
  double sum_y = 1.0, minus_ye = -e_p;
  for (int j = 0; j < q_; ++j) {
    if (y[j] == 0.0) continue;
    w += y[j] * N_act_.col(j).head(p_);
    scale += y[j] * N_act_.col(j).head(p_).norm();
    sum_y += y[j];
    minus_ye -= y[j] * e_act_[j];
  }
  const double mean_violation = minus_ye / sum_y;
  return mean_violation > thr && w.norm() <= kCertificateTol * scale;
}

void DualActiveSetSolver::solve_into(const Problem& p, const Options& o, Result& out) {
  out.iterations = 0;
  out.objective = 0;
  out.max_violation = 0;
  q_ = 0;
  if (validate(p) != Status::Optimal || reduction_.factorize(p.H, p.A_eq) != Status::Optimal) {
    out.status = Status::InvalidInput;
    out.x.resize(0);
    return;
  }
  n_ = p.num_variables();
  p_ = reduction_.reduced_dimension();
  m_in_ = static_cast<int>(p.A_in.rows());
  const Eigen::MatrixXd& Tt = reduction_.Tt();

  const double eq_residual = reduction_.particular_solution(p.A_eq, p.b_eq, xp_);
  out.x.resize(n_);
  build_sparse_rows(p);
  if (eq_residual > violation_threshold(o, xp_)) {
    out.x = xp_;
    out.status = Status::Infeasible;
    out.objective = objective(p, out.x);
    out.max_violation = max_violation(p, out.x);
    return;
  }
  start(p);

  // Add the most violated row until none is (Goldfarb–Idnani step 1), each through add_row.
  Status status = Status::Optimal;
  int iterations = 0;
  auto z = z_.head(p_);
  for (;;) {
    x_.head(n_) = xp_;
    x_.head(n_).noalias() += Tt.transpose() * z;
    const double thr = violation_threshold(o, x_.head(n_));
    double v_p = 0;
    const int k = most_violated(p, kAddFraction * thr, v_p);
    if (k < 0) break;
    status = add_row(p, k, v_p, thr, o.max_iterations, iterations);
    if (status != Status::Optimal) break;
  }

  out.x = xp_;
  out.x.noalias() += Tt.transpose() * z;
  out.iterations = iterations;
  out.objective = objective(p, out.x);
  out.max_violation = max_violation(p, out.x);
  const double thr = violation_threshold(o, out.x);
  // A breakdown at a point that is feasible within tolerance is the (dual feasible) optimum.
  if (status == Status::Numerical && out.max_violation <= thr) status = Status::Optimal;
  if (status == Status::Optimal && !(out.max_violation <= thr)) status = Status::Numerical;
  out.status = status;
}

void DualActiveSetSolver::start(const Problem& p) {
  grow(gx_, n_);
  grow(x_, n_);
  grow(viol_, m_in_);
  for (Eigen::VectorXd* v : {&c_, &z_, &d_, &np_, &dvec_, &zstep_, &r_, &e_act_, &w_}) grow(*v, p_);
  grow(u_, p_ + 1);
  grow(J_, p_, p_);
  grow(R_, p_, p_);
  grow(N_act_, p_, p_);
  if (static_cast<int>(active_.size()) < p_) active_.resize(p_);
  is_active_.assign(m_in_ + 2 * n_, 0);

  // Unconstrained minimiser of ½|z|² + cᵀz, c = T(g + H x_p).
  gx_.head(n_).noalias() = p.H * xp_;
  gx_.head(n_) += p.g;
  c_.head(p_).noalias() = reduction_.Tt() * gx_.head(n_);
  z_.head(p_) = -c_.head(p_);
  J_.topLeftCorner(p_, p_).setIdentity();
}

Status DualActiveSetSolver::add_row(const Problem& p, int k, double v_p, double thr, int max_iterations,
                                    int& iterations) {
  // Goldfarb–Idnani steps 2–3 for row k (violated by v_p): primal and dual steps, dropping the
  // rows that block them, until k is active (Optimal), or the iterations run out, or the
  // problem is infeasible (certified) or the method breaks down (Numerical).
  auto z = z_.head(p_);
  auto d = d_.head(p_);
  constraint_normal(p, k, d);
  auto np = np_.head(p_);
  np = -d;  // Goldfarb–Idnani write rows as nᵀz >= b
  const double e_p = d.dot(z) - v_p;
  const double np_norm = np.norm();
  u_[q_] = 0.0;
  for (;;) {
    if (iterations >= max_iterations) return Status::IterationLimit;
    ++iterations;
    auto dvec = dvec_.head(p_);
    dvec.noalias() = J_.topLeftCorner(p_, p_).transpose() * np;
    const int free_dims = p_ - q_;
    const double dd = dvec.tail(free_dims).squaredNorm();
    auto r = r_.head(q_);
    r = dvec.head(q_);
    R_.topLeftCorner(q_, q_).triangularView<Eigen::Upper>().solveInPlace(r);
    int l = -1;
    const double t2 = dual_step_length(l);
    const bool primal_step = dd > (kDependentTol * np_norm) * (kDependentTol * np_norm);
    if (!primal_step) {
      if (l < 0) return certify_infeasible(r, e_p, thr) ? Status::Infeasible : Status::Numerical;
      u_.head(q_) -= t2 * r;  // dual step only, then drop the blocking constraint
      u_[q_] += t2;
      drop_active(l);
      continue;
    }
    const double t1 = v_p / dd;
    auto zstep = zstep_.head(p_);
    zstep.noalias() = J_.block(0, q_, p_, free_dims) * dvec.tail(free_dims);
    const double t = std::min(t1, t2);
    z += t * zstep;
    u_.head(q_) -= t * r;
    u_[q_] += t;
    if (t1 <= t2) {
      add_active(k, e_p);
      return Status::Optimal;
    }
    drop_active(l);
    v_p = d.dot(z) - e_p;
  }
}

double DualActiveSetSolver::dual_step_length(int& l) const {
  // The first active multiplier to reach zero along r (r_ = R⁻¹ J1ᵀn): its slot l (-1: none) and
  // the step length (inf: none).
  auto r = r_.head(q_);
  double t2 = kInf;
  l = -1;
  const double r_tol = kRatioTol * (q_ > 0 ? r.lpNorm<Eigen::Infinity>() : 0.0);
  for (int j = 0; j < q_; ++j)
    if (r[j] > r_tol) {
      const double ratio = u_[j] / r[j];
      if (ratio < t2) {
        t2 = ratio;
        l = j;
      }
    }
  return t2;
}

}  // namespace mrnav::qp
