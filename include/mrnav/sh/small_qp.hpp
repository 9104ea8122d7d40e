// Small dense QP backend for the SH filter (DESIGN §6.4): the Goldfarb–Idnani dual active-set
// method (Math. Programming 27, 1983) for inequality-only problems with few variables, behind the
// project's qp::Solver interface. The active set is re-factored by Gram–Schmidt at every change
// (at most n columns, n <= ~12 here), which is simpler than the original's Givens updates.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "mrnav/qp/problem.hpp"
#include "mrnav/qp/solver.hpp"

namespace mrnav::sh {

/// Exact solver for  min ½xᵀHx + gᵀx  s.t.  A_in x <= b_in,  lb <= x <= ub  with a small number of
/// variables (the SH filter has DIM of them, DIM + teammates when teammate rows are softened).
///
/// - H must be symmetric positive definite (a diagonal H takes a faster path).
/// - Equality rows are not supported: a problem with A_eq rows is InvalidInput.
/// - Rows with b_in = +inf and infinite bounds are ignored (so callers may pad the row block).
/// - Infeasible is a certificate of the dual method (a violated row whose normal lies in the
///   cone of the active normals with nothing to drop); x is then the last iterate.
/// - After warm-up (the largest n and row count seen) nothing is allocated, also not in
///   solve_into() when out.x already has size n.
/// - Selection of the entering row: largest violation over the row's normal length, ties to the
///   lowest index, so the result is deterministic.
class SmallQpSolver final : public qp::Solver {
 public:
  SmallQpSolver() = default;
  /// Pre-sizes the workspace for n variables and m rows (bounds included: up to m_in + 2n).
  void reserve(int n, int m);

  qp::Result solve(const qp::Problem& p, const qp::Options& o = {}) override;
  void solve_into(const qp::Problem& p, const qp::Options& o, qp::Result& out) override;
  const char* name() const override { return "sh_small_qp"; }

 private:
  bool load(const qp::Problem& p);  // factor H, transform rows; false on invalid input
  bool factor(const Eigen::MatrixXd& H);  // L_ (or sqrt_d_), diagonal_, identity_; false unless H is PD
  void transform(int col);                // column col of N_ = L⁻¹ tmp_
  bool load_rows(const qp::Problem& p);   // the finite rows of A_in into N_, b_, norm_
  bool load_bounds(const qp::Problem& p); // the finite bounds, after the rows
  int entering_row(double tol) const;     // the most violated inactive row, or -1
  qp::Status activate(int p_row, int max_iterations, int& iterations);  // Optimal once p_row is active
  double dual_step(int q, int& blocking);  // r_ = R⁻¹ c_; the step at which a multiplier reaches 0
  void to_x(Eigen::VectorXd& x) const;  // x = L^-T z
  void refactor();                      // Q, R of the active normals from scratch
  void project(int row);                // c_ = Qᵀ ñ, res_ = ñ − Q c_ (twice, for stability)
  void drop(int position);              // remove active_[position]

  int n_ = 0;           // variables
  int rows_ = 0;        // transformed rows (finite rows of A_in and finite bounds)
  bool diagonal_ = true;
  bool identity_ = true;  // H = I exactly: rows are copied as they are
  Eigen::MatrixXd L_;       // Cholesky factor of H (lower), n x n
  Eigen::VectorXd sqrt_d_;  // sqrt(diag H) when diagonal
  Eigen::MatrixXd N_;       // transformed normals ñ_i = L^-1 a_i as columns, n x rows
  Eigen::VectorXd b_;       // right-hand sides
  Eigen::VectorXd norm_;    // |ñ_i|²
  std::vector<char> is_active_;
  std::vector<int> active_;  // active rows, in order of entry
  Eigen::VectorXd u_;        // multipliers of the active rows
  Eigen::MatrixXd Q_;        // orthonormal basis of the active normals, n x q
  Eigen::MatrixXd R_;        // upper triangular, q x q, N_A = Q R
  Eigen::VectorXd z_, z0_, c_, res_, r_, tmp_;
};

}  // namespace mrnav::sh
