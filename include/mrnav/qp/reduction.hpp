// Equality elimination and Hessian whitening shared by the QP backends: x = x_p + Tᵀz with
// A_eq x_p = b_eq, T = L⁻¹Nᵀ, N a basis of null(A_eq), L Lᵀ = NᵀHN; the objective becomes
// ½|z|² + cᵀz + const (research/dependencies.md §5b).
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/QR>

#include "mrnav/qp/problem.hpp"

namespace mrnav::qp {

/// Factorisation of (H, A_eq), cached: factorize() with the same H and A_eq as the previous call
/// (bit-identical) reuses it, so re-plans that change only g, right-hand sides, A_in and bounds
/// pay O(n²) for the comparison instead of O(n³). Buffers are members: no allocation once sized,
/// except inside Eigen when a refactorisation is needed for large n (GEMM blocking and blocked
/// Householder application allocate above roughly n = 48).
class EqualityReduction {
 public:
  /// Factorise. Returns Status::Optimal (ok) or Status::InvalidInput when NᵀHN is not
  /// numerically positive definite. Sizes must already be valid (see validate()).
  Status factorize(const Eigen::MatrixXd& H, const Eigen::MatrixXd& A_eq);

  /// Particular solution x_p of A_eq x = b_eq (basic solution from the pivoted QR) and its
  /// residual max_i |A_eq x_p - b_eq|_i: larger than the tolerance means the equalities are
  /// inconsistent. With no equalities x_p = 0 and the residual is 0.
  double particular_solution(const Eigen::MatrixXd& A_eq, const Eigen::VectorXd& b_eq,
                             Eigen::VectorXd& x_p);

  int num_variables() const { return n_; }         ///< n
  int reduced_dimension() const { return p_; }     ///< p = n - rank(A_eq)
  int equality_rank() const { return n_ - p_; }    ///< rank(A_eq)
  const Eigen::MatrixXd& Tt() const { return Tt_; }  ///< T, p x n: x = x_p + Tᵀz
  bool last_factorization_reused() const { return reused_; }

 private:
  bool same_as_cached(const Eigen::MatrixXd& H, const Eigen::MatrixXd& A_eq) const;

  int n_ = -1, p_ = 0, rank_ = 0;
  bool valid_ = false, reused_ = false;
  Eigen::MatrixXd H_cached_, A_eq_cached_;
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr_;  // of A_eqᵀ
  Eigen::MatrixXd Q_;       // n x n, columns [Q1 | N]
  Eigen::VectorXd qr_work_;
  Eigen::MatrixXd HN_, Hr_;  // H N (n x p), NᵀHN (p x p)
  Eigen::LLT<Eigen::MatrixXd> llt_;
  Eigen::MatrixXd Tt_;
  Eigen::VectorXd bp_, y_, res_;
};

}  // namespace mrnav::qp
