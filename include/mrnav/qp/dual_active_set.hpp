// Goldfarb–Idnani dual active-set QP solver (Goldfarb & Idnani 1983, Math. Programming 27:1–33)
// on the equality-eliminated, whitened problem; the purpose-built backend of DESIGN.md §6.4.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "mrnav/qp/reduction.hpp"
#include "mrnav/qp/solver.hpp"

namespace mrnav::qp {

/// Dense strictly convex QP by the dual active-set method of Goldfarb and Idnani.
///
/// The equalities are eliminated first and the reduced Hessian whitened (EqualityReduction), so
/// the method runs on min ½|z|² + cᵀz s.t. D z <= e, where D's rows (A_in rows and finite bounds
/// mapped to z) are formed lazily, one per added constraint: an iteration costs O(m n + n²) with
/// m rows, or O(nnz + n²) when A_in is large and sparse (at most 20 % non-zeros, then it is
/// copied into compressed rows once per solve, as for the spline QP). With H = I, Goldfarb and
/// Idnani's J = L⁻ᵀQ is just an orthogonal Q with Jᵀ N_active = [R; 0], R upper triangular:
/// adding a constraint applies one Householder reflection to the trailing columns of J, dropping
/// one restores R with Givens rotations. Bounds are ordinary rows (e_jᵀx <= ub_j, -e_jᵀx <= -lb_j).
///
/// Cost and caching: the factorisation of (H, A_eq) is cached and reused when the next problem
/// has a bit-identical H and A_eq (MH re-plans that change only g, right-hand sides, A_in rows
/// and bounds; the SH filter with a fixed H), so there is no separate "precomputed factor" entry
/// point: passing the same H is enough.
///
/// Allocation: all scratch buffers are members and only grow; solve_into() allocates nothing
/// after warm-up for problems no larger than ones seen before, provided H and A_eq are unchanged
/// or n is small (a refactorisation for n above ~48 may allocate inside Eigen's GEMM and blocked
/// Householder code). solve() allocates its returned Result::x.
///
/// Infeasibility is reported only with a Farkas certificate checked at the end (a non-negative
/// combination of rows with (numerically) zero normal and a violation above the threshold);
/// otherwise such a breakdown is Status::Numerical. Iterations count active-set changes.
class DualActiveSetSolver final : public Solver {
 public:
  Result solve(const Problem& p, const Options& o = {}) override;
  void solve_into(const Problem& p, const Options& o, Result& out) override;
  const char* name() const override { return "dual_active_set"; }
  /// The compressed rows, the violations and the active flags (rebuilt by every solve); the
  /// cached factorisation of (H, A_eq) and the n-sized buffers stay.
  void release_scratch(ScratchRelease& r) override {
    r.all(row_start_, row_cols_, row_fill_, triplet_rows_, triplet_cols_, row_values_, triplet_values_, viol_,
          is_active_);
  }

  /// Number of active inequality rows and bounds at the last solve's final iterate.
  int num_active() const { return q_; }
  /// True when the last solve reused the cached factorisation of (H, A_eq).
  bool last_factorization_reused() const { return reduction_.last_factorization_reused(); }

 private:
  // Constraint k indexes [A_in rows (m_in) | upper bounds (n) | lower bounds (n)].
  void constraint_normal(const Problem& p, int k, Eigen::Ref<Eigen::VectorXd> d) const;
  int most_violated(const Problem& p, double add_tol, double& violation);
  void add_active(int k, double e);   // uses dvec_ (J'n_p), rotates it and J
  void drop_active(int l);            // removes active slot l, restores R, rotates J
  void build_sparse_rows(const Problem& p);
  bool certify_infeasible(const Eigen::Ref<const Eigen::VectorXd>& r, double e_p, double thr);
  void start(const Problem& p);  // sizes the workspace; z at the unconstrained minimiser, J = I
  Status add_row(const Problem& p, int k, double v_p, double thr, int max_iterations, int& iterations);
  double dual_step_length(int& l) const;  // along r_: the first active multiplier to reach zero

  EqualityReduction reduction_;
  int n_ = 0, p_ = 0, q_ = 0, m_in_ = 0;
  Eigen::VectorXd xp_, gx_, c_, z_, x_, viol_;
  Eigen::VectorXd d_, np_, dvec_, zstep_, r_, u_, e_act_, w_;
  Eigen::MatrixXd J_, R_, N_act_;
  std::vector<int> active_;
  std::vector<char> is_active_;
  // A_in in compressed rows, when it is large and sparse (build_sparse_rows()).
  bool sparse_rows_ = false;
  std::vector<int> row_start_, row_cols_, row_fill_, triplet_rows_, triplet_cols_;
  std::vector<double> row_values_, triplet_values_;
};

}  // namespace mrnav::qp
