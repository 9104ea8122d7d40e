// NLopt LD_SLSQP QP backend on the equality-eliminated, whitened problem: the measured baseline
// of DESIGN.md §6.4 and research/dependencies.md §5, with its false successes checked.
#pragma once

#include <memory>
#include <vector>

#include <Eigen/Core>

#include "mrnav/qp/reduction.hpp"
#include "mrnav/qp/solver.hpp"

namespace nlopt {
class opt;
}

namespace mrnav::qp {

struct NloptSlsqpSettings {
  double xtol_rel = 1e-12;  ///< NLopt relative step tolerance on the whitened variables, > 0
  double xtol_abs = 1e-13;  ///< NLopt absolute step tolerance on the whitened variables, >= 0
  double ftol_rel = 1e-15;  ///< NLopt relative objective tolerance (stops at a repeated point)
};

/// QP by NLopt's SLSQP after eliminating the equalities and whitening the reduced Hessian
/// (x = x_p + Tᵀz, objective ½|z|² + cᵀz, so SLSQP's initial BFGS matrix is exact); bounds
/// become inequality rows in z. One vector inequality constraint with analytic gradients; the
/// nlopt::opt objects are reused while the reduced size and row count stay the same.
///
/// SLSQP reports success on infeasible problems, so the violation is always checked here; when it
/// is too large a phase-1 problem (min ½s², rows D z - s <= e, s >= 0) decides: Infeasible if the
/// minimal slack exceeds the threshold, otherwise SLSQP is restarted from the phase-1 point and
/// Numerical is returned if that fails too. Iterations count objective evaluations (both phases);
/// Options::max_iterations is NLopt's maxeval per run.
///
/// Polish: SLSQP may stop with z off by ~1e-6 (a row it should touch left at a slack of a few
/// 1e-6), which T amplifies when NᵀHN is ill-conditioned. So an Optimal point is polished: the
/// rows within a slack tolerance (1e-9 ... 1e-3) of SLSQP's point are taken as active, the
/// equality-constrained QP on them is solved exactly, and the first such point that is feasible
/// with multipliers >= 0 (a KKT point: the optimum) replaces SLSQP's if no worse. Otherwise
/// SLSQP's point is kept.
///
/// Allocation: NLopt allocates its SLSQP workspace inside every optimize() call, and this
/// class re-creates the nlopt::opt objects when the reduced size or the row count changes; this
/// backend is the baseline, not the hot-path solver. Not thread-safe.
class NloptSlsqpSolver final : public Solver {
 public:
  explicit NloptSlsqpSolver(const NloptSlsqpSettings& settings = {});
  ~NloptSlsqpSolver() override;
  NloptSlsqpSolver(const NloptSlsqpSolver&) = delete;
  NloptSlsqpSolver& operator=(const NloptSlsqpSolver&) = delete;

  Result solve(const Problem& p, const Options& o = {}) override;
  void solve_into(const Problem& p, const Options& o, Result& out) override;
  const char* name() const override { return "nlopt_slsqp"; }

  /// nlopt_result code of the last main SLSQP run (e.g. 4 = XTOL_REACHED, -4 = ROUNDOFF_LIMITED),
  /// 0 if the last solve did not run SLSQP.
  int last_nlopt_result() const { return last_nlopt_result_; }
  /// True when the last solve needed the phase-1 problem.
  bool last_used_phase1() const { return last_used_phase1_; }
  /// True when the last Optimal result was polished (see the class comment).
  bool last_polished() const { return last_polished_; }

 private:
  static double objective_cb(unsigned n, const double* z, double* grad, void* data);
  static void rows_cb(unsigned m, double* result, unsigned n, const double* z, double* grad,
                      void* data);
  static double phase1_objective_cb(unsigned n, const double* zs, double* grad, void* data);
  static void phase1_rows_cb(unsigned m, double* result, unsigned n, const double* zs,
                             double* grad, void* data);
  int run_main(const Options& o);    // SLSQP from z_; returns the nlopt_result code
  int run_phase1(const Options& o);  // SLSQP on (z_, s) from z_; returns the nlopt_result code
  void to_x(const Eigen::VectorXd& x_p, Eigen::VectorXd& x) const;
  void polish(const Problem& p, const Options& o, Eigen::VectorXd& x);
  int build_rows(const Problem& p);  // D_ z <= e_ from the finite rows and bounds; their count
  Status run_slsqp(const Problem& p, const Options& o, Eigen::VectorXd& x);  // from z_, into x
  Status run_phase1_and_restart(const Problem& p, const Options& o, Eigen::VectorXd& x, bool hit_limit);
  void finish(const Problem& p, Status status, Result& out) const;

  NloptSlsqpSettings settings_;
  EqualityReduction reduction_;
  std::unique_ptr<nlopt::opt> main_, phase1_;
  unsigned main_dim_ = 0, main_rows_ = 0, phase1_dim_ = 0, phase1_rows_ = 0;
  double main_tol_ = -1, phase1_tol_ = -1;
  int p_ = 0, evaluations_ = 0;
  int last_nlopt_result_ = 0;
  bool last_used_phase1_ = false;
  bool last_polished_ = false;
  std::vector<int> active_rows_;
  Eigen::VectorXd xp_, gx_, c_, e_;
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> D_;  // rows in z
  std::vector<double> z_, zs_, lower_, tol_;
};

}  // namespace mrnav::qp
