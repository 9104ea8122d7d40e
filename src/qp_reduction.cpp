// Equality elimination (pivoted QR of A_eqᵀ) and whitening (Cholesky of NᵀHN) shared by the QP
// backends (research/dependencies.md §5b).
#include <algorithm>
#include <cmath>

#include "mrnav/qp/reduction.hpp"

namespace mrnav::qp {

namespace {
constexpr double kRankThreshold = 1e-10;   // relative pivot below which A_eq rows are dependent
constexpr double kPdThreshold = 1e-14;     // L_ii² / max_i (NᵀHN)_ii below which: not PD
}  // namespace

bool EqualityReduction::same_as_cached(const Eigen::MatrixXd& H,
                                       const Eigen::MatrixXd& A_eq) const {
  if (!valid_ || H.rows() != H_cached_.rows() || H.cols() != H_cached_.cols()) return false;
  if (A_eq.rows() != A_eq_cached_.rows()) return false;
  if (A_eq.rows() > 0 && A_eq.cols() != A_eq_cached_.cols()) return false;
  if (!std::equal(H.data(), H.data() + H.size(), H_cached_.data())) return false;
  return A_eq.rows() == 0 ||
         std::equal(A_eq.data(), A_eq.data() + A_eq.size(), A_eq_cached_.data());
}

Status EqualityReduction::factorize(const Eigen::MatrixXd& H, const Eigen::MatrixXd& A_eq) {
  if (same_as_cached(H, A_eq)) {
    reused_ = true;
    return Status::Optimal;
  }
  reused_ = false;
  valid_ = false;
  n_ = static_cast<int>(H.rows());
  const Eigen::Index n = n_;
  const Eigen::Index m = A_eq.rows();
  if (m == 0) {
    rank_ = 0;
    p_ = n_;
    Hr_ = H;
    Tt_.setIdentity(n, n);
  } else {
    qr_.setThreshold(kRankThreshold);
    qr_.compute(A_eq.transpose());
    rank_ = static_cast<int>(qr_.rank());
    p_ = n_ - rank_;
    Q_.resize(n, n);
    qr_work_.resize(n);
    qr_.householderQ().evalTo(Q_, qr_work_);
    const auto N = Q_.rightCols(p_);
    HN_.resize(n, p_);
    HN_.noalias() = H * N;
    Hr_.resize(p_, p_);
    Hr_.noalias() = N.transpose() * HN_;
    Tt_ = N.transpose();
  }
  if (p_ > 0) {
    llt_.compute(Hr_);
    if (llt_.info() != Eigen::Success) return Status::InvalidInput;
    const double dmax = Hr_.diagonal().maxCoeff();
    const auto& L = llt_.matrixLLT();
    for (Eigen::Index i = 0; i < p_; ++i)
      if (!(L(i, i) * L(i, i) > kPdThreshold * dmax)) return Status::InvalidInput;
    llt_.matrixL().solveInPlace(Tt_);
  }
  H_cached_ = H;
  A_eq_cached_ = A_eq;
  valid_ = true;
  return Status::Optimal;
}

double EqualityReduction::particular_solution(const Eigen::MatrixXd& A_eq,
                                              const Eigen::VectorXd& b_eq, Eigen::VectorXd& x_p) {
  x_p.setZero(n_);
  const Eigen::Index m = A_eq.rows();
  if (m == 0) return 0.0;
  // A_eqᵀ P = Q R  =>  Pᵀ A_eq = Rᵀ Q1ᵀ on the first rank_ rows; x_p = Q1 R11⁻ᵀ (Pᵀ b)_1:r.
  bp_.resize(m);
  const auto& perm = qr_.colsPermutation().indices();
  for (Eigen::Index i = 0; i < m; ++i) bp_[i] = b_eq[perm[i]];
  y_ = bp_.head(rank_);
  qr_.matrixR().topLeftCorner(rank_, rank_).triangularView<Eigen::Upper>().transpose().solveInPlace(
      y_);
  x_p.noalias() = Q_.leftCols(rank_) * y_;
  res_.resize(m);
  res_.noalias() = A_eq * x_p;
  res_ -= b_eq;
  return res_.lpNorm<Eigen::Infinity>();
}

}  // namespace mrnav::qp
