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
/// m rows. J = L⁻ᵀQ is then just the orthogonal Q of the active normals, updated with Givens
/// rotations, with R upper triangular (J ᵀ N_active = [R; 0]).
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
  bool certify_infeasible(const Eigen::Ref<const Eigen::VectorXd>& r, double e_p, double thr);

  EqualityReduction reduction_;
  int n_ = 0, p_ = 0, q_ = 0, m_in_ = 0;
  Eigen::VectorXd xp_, gx_, c_, z_, x_, viol_;
  Eigen::VectorXd d_, np_, dvec_, zstep_, r_, u_, e_act_, w_;
  Eigen::MatrixXd J_, R_, N_act_;
  std::vector<int> active_;
  std::vector<char> is_active_;
};

}  // namespace mrnav::qp
