// NLopt LD_SLSQP QP backend with equality elimination, Hessian whitening, violation checks and
// a phase-1 slack problem to tell infeasible from failed (research/dependencies.md §5).
#include <algorithm>
#include <cmath>
#include <cstring>
#include <exception>
#include <limits>

#include <Eigen/QR>
#include <nlopt.hpp>

#include "mrnav/core/math.hpp"
#include "mrnav/qp/nlopt_slsqp.hpp"

namespace mrnav::qp {

namespace {
// NLopt only keeps points whose rows are within its tolerance as "best": with 0, an optimum with
// active rows at round-off level would be discarded and the start point returned.
constexpr double kRowTolFraction = 0.1;
// Slack tolerances (relative to max(1, |z|)) tried to guess the active rows when polishing.
constexpr double kActiveTols[] = {1e-9, 1e-7, 1e-5, 1e-3};

bool is_success(int code) {
  return code > 0 && code != NLOPT_MAXEVAL_REACHED && code != NLOPT_MAXTIME_REACHED;
}
}  // namespace

NloptSlsqpSolver::NloptSlsqpSolver(const NloptSlsqpSettings& settings) : settings_(settings) {}
NloptSlsqpSolver::~NloptSlsqpSolver() = default;

Result NloptSlsqpSolver::solve(const Problem& p, const Options& o) {
  Result r;
  solve_into(p, o, r);
  return r;
}

double NloptSlsqpSolver::objective_cb(unsigned n, const double* z, double* grad, void* data) {
  auto* self = static_cast<NloptSlsqpSolver*>(data);
  ++self->evaluations_;
  const double* c = self->c_.data();
  double f = 0;
  for (unsigned i = 0; i < n; ++i) {
    f += z[i] * (0.5 * z[i] + c[i]);
    if (grad) grad[i] = z[i] + c[i];
  }
  return f;
}

void NloptSlsqpSolver::rows_cb(unsigned m, double* result, unsigned n, const double* z,
                               double* grad, void* data) {
  auto* self = static_cast<NloptSlsqpSolver*>(data);
  Eigen::Map<Eigen::VectorXd> res(result, m);
  res.noalias() = self->D_ * Eigen::Map<const Eigen::VectorXd>(z, n);
  res -= self->e_;
  if (grad) std::memcpy(grad, self->D_.data(), sizeof(double) * m * n);
}

double NloptSlsqpSolver::phase1_objective_cb(unsigned n, const double* zs, double* grad,
                                             void* data) {
  auto* self = static_cast<NloptSlsqpSolver*>(data);
  ++self->evaluations_;
  const double s = zs[n - 1];
  if (grad) {
    std::fill(grad, grad + n - 1, 0.0);
    grad[n - 1] = s;
  }
  return 0.5 * s * s;
}

void NloptSlsqpSolver::phase1_rows_cb(unsigned m, double* result, unsigned n, const double* zs,
                                      double* grad, void* data) {
  auto* self = static_cast<NloptSlsqpSolver*>(data);
  const unsigned nz = n - 1;
  Eigen::Map<Eigen::VectorXd> res(result, m);
  res.noalias() = self->D_ * Eigen::Map<const Eigen::VectorXd>(zs, nz);
  res -= self->e_;
  res.array() -= zs[nz];
  if (grad)
    for (unsigned i = 0; i < m; ++i) {
      std::memcpy(grad + i * n, self->D_.row(i).data(), sizeof(double) * nz);
      grad[i * n + nz] = -1.0;
    }
}

int NloptSlsqpSolver::run_main(const Options& o) {
  const unsigned dim = static_cast<unsigned>(p_), rows = static_cast<unsigned>(D_.rows());
  try {
    const double row_tol = kRowTolFraction * o.feasibility_tol;
    if (!main_ || main_dim_ != dim || main_rows_ != rows || main_tol_ != row_tol) {
      main_ = std::make_unique<nlopt::opt>(nlopt::LD_SLSQP, dim);
      main_->set_min_objective(&NloptSlsqpSolver::objective_cb, this);
      tol_.assign(rows, row_tol);
      main_->add_inequality_mconstraint(&NloptSlsqpSolver::rows_cb, this, tol_);
      main_->set_xtol_rel(settings_.xtol_rel);
      main_->set_xtol_abs(settings_.xtol_abs);
      main_->set_ftol_rel(settings_.ftol_rel);
      main_dim_ = dim;
      main_rows_ = rows;
      main_tol_ = row_tol;
    }
    main_->set_maxeval(o.max_iterations);
  } catch (const std::exception&) {
    main_.reset();
    return NLOPT_FAILURE;
  }
  double f = 0;
  try {
    main_->optimize(z_, f);
  } catch (const std::exception&) {
    // roundoff_limited, failure, forced_stop, ...: z_ holds NLopt's last point.
  }
  return static_cast<int>(main_->last_optimize_result());
}

int NloptSlsqpSolver::run_phase1(const Options& o) {
  const unsigned dim = static_cast<unsigned>(p_) + 1, rows = static_cast<unsigned>(D_.rows());
  try {
    const double row_tol = kRowTolFraction * o.feasibility_tol;
    if (!phase1_ || phase1_dim_ != dim || phase1_rows_ != rows || phase1_tol_ != row_tol) {
      phase1_ = std::make_unique<nlopt::opt>(nlopt::LD_SLSQP, dim);
      phase1_->set_min_objective(&NloptSlsqpSolver::phase1_objective_cb, this);
      tol_.assign(rows, row_tol);
      phase1_->add_inequality_mconstraint(&NloptSlsqpSolver::phase1_rows_cb, this, tol_);
      lower_.assign(dim, -kInf);
      lower_[dim - 1] = 0.0;
      phase1_->set_lower_bounds(lower_);
      phase1_->set_xtol_rel(settings_.xtol_rel);
      phase1_->set_xtol_abs(settings_.xtol_abs);
      phase1_->set_ftol_rel(settings_.ftol_rel);
      phase1_dim_ = dim;
      phase1_rows_ = rows;
      phase1_tol_ = row_tol;
    }
    phase1_->set_maxeval(o.max_iterations);
  } catch (const std::exception&) {
    phase1_.reset();
    return NLOPT_FAILURE;
  }
  // Start at z_ with the smallest slack that makes it feasible for the phase-1 rows.
  zs_.resize(dim);
  std::copy(z_.begin(), z_.end(), zs_.begin());
  const Eigen::Map<const Eigen::VectorXd> z(z_.data(), p_);
  const double s0 = D_.rows() > 0 ? (D_ * z - e_).maxCoeff() : 0.0;
  zs_[dim - 1] = std::max(0.0, s0);
  double f = 0;
  try {
    phase1_->optimize(zs_, f);
  } catch (const std::exception&) {
  }
  return static_cast<int>(phase1_->last_optimize_result());
}

void NloptSlsqpSolver::polish(const Problem& p, const Options& o, Eigen::VectorXd& x) {
  // SLSQP's z can be off by ~1e-6 (it stops after its least-squares step), which T amplifies.
  // Guess the active rows at a few slack tolerances and solve the equality-constrained problem
  // on them exactly: z = -c - D_Aᵀλ with D_A D_Aᵀ λ = -e_A - D_A c. The first guess that is
  // feasible with λ >= 0 is a KKT point, hence the optimum; it replaces z if no worse.
  const Eigen::Map<Eigen::VectorXd> z(z_.data(), p_);
  const Eigen::VectorXd slack = D_ * z - e_;
  const double scale = std::max(1.0, z.lpNorm<Eigen::Infinity>());
  const double f_slsqp = objective(p, x);
  int previous_k = -1;
  for (const double tol : kActiveTols) {
    active_rows_.clear();
    for (int i = 0; i < slack.size(); ++i)
      if (slack[i] >= -tol * scale) active_rows_.push_back(i);
    const int k = static_cast<int>(active_rows_.size());
    if (k == previous_k) continue;  // same guess as before
    previous_k = k;
    if (k > p_) return;
    Eigen::MatrixXd DA(k, p_);
    Eigen::VectorXd rhs(k);
    for (int a = 0; a < k; ++a) {
      DA.row(a) = D_.row(active_rows_[a]);
      rhs[a] = -e_[active_rows_[a]] - D_.row(active_rows_[a]).dot(c_);
    }
    Eigen::VectorXd lambda = Eigen::VectorXd::Zero(k);
    if (k > 0) {
      const Eigen::MatrixXd M = DA * DA.transpose();
      const Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd> cod(M);
      if (cod.rank() < k) return;  // dependent active rows: multipliers not unique
      lambda = cod.solve(rhs);
      if (lambda.minCoeff() < -1e-9 * (1.0 + lambda.lpNorm<Eigen::Infinity>())) continue;
    }
    const Eigen::VectorXd zp = -c_ - DA.transpose() * lambda;
    Eigen::VectorXd xp = xp_;
    xp.noalias() += reduction_.Tt().transpose() * zp;
    if (max_violation(p, xp) > violation_threshold(o, xp)) continue;
    if (objective(p, xp) > f_slsqp + 1e-12 * std::max(1.0, std::abs(f_slsqp))) return;
    x = xp;
    std::copy(zp.data(), zp.data() + p_, z_.begin());
    last_polished_ = true;
    return;
  }
}

void NloptSlsqpSolver::to_x(const Eigen::VectorXd& x_p, Eigen::VectorXd& x) const {
  x = x_p;
  if (p_ > 0)
    x.noalias() += reduction_.Tt().transpose() * Eigen::Map<const Eigen::VectorXd>(z_.data(), p_);
}

void NloptSlsqpSolver::solve_into(const Problem& p, const Options& o, Result& out) {
  out.iterations = 0;
  out.objective = 0;
  out.max_violation = 0;
  last_nlopt_result_ = 0;
  last_used_phase1_ = false;
  last_polished_ = false;
  evaluations_ = 0;
  if (validate(p) != Status::Optimal || reduction_.factorize(p.H, p.A_eq) != Status::Optimal) {
    out.status = Status::InvalidInput;
    out.x.resize(0);
    return;
  }
  const int n = p.num_variables();
  p_ = reduction_.reduced_dimension();
  const Eigen::MatrixXd& Tt = reduction_.Tt();
  const double eq_residual = reduction_.particular_solution(p.A_eq, p.b_eq, xp_);
  if (eq_residual > violation_threshold(o, xp_)) {
    out.x = xp_;
    finish(p, Status::Infeasible, out);
    return;
  }
  const int rows = build_rows(p);
  gx_.noalias() = p.H * xp_;
  gx_ += p.g;
  c_.resize(p_);
  c_.noalias() = Tt * gx_;
  z_.resize(p_);
  for (int i = 0; i < p_; ++i) z_[i] = -c_[i];  // the unconstrained minimiser
  out.x.resize(n);

  if (p_ == 0 || rows == 0) {  // nothing for SLSQP to do
    to_x(xp_, out.x);
    const bool ok = max_violation(p, out.x) <= violation_threshold(o, out.x);
    finish(p, ok ? Status::Optimal : (p_ == 0 ? Status::Infeasible : Status::Numerical), out);
    return;
  }
  finish(p, run_slsqp(p, o, out.x), out);
}

void NloptSlsqpSolver::finish(const Problem& p, Status status, Result& out) const {
  out.status = status;
  out.iterations = evaluations_;
  out.objective = objective(p, out.x);
  out.max_violation = max_violation(p, out.x);
}

int NloptSlsqpSolver::build_rows(const Problem& p) {
  // Rows in z: D z <= e, from the A_in rows with finite b_in and the finite bounds.
  const Eigen::MatrixXd& Tt = reduction_.Tt();
  int rows = 0;
  for (int i = 0; i < p.A_in.rows(); ++i) rows += std::isfinite(p.b_in[i]) ? 1 : 0;
  for (int j = 0; j < p.ub.size(); ++j) rows += std::isfinite(p.ub[j]) ? 1 : 0;
  for (int j = 0; j < p.lb.size(); ++j) rows += std::isfinite(p.lb[j]) ? 1 : 0;
  D_.resize(rows, p_);
  e_.resize(rows);
  int row = 0;
  for (int i = 0; i < p.A_in.rows(); ++i) {
    if (!std::isfinite(p.b_in[i])) continue;
    D_.row(row).noalias() = p.A_in.row(i) * Tt.transpose();
    e_[row] = p.b_in[i] - p.A_in.row(i).dot(xp_);
    ++row;
  }
  for (int j = 0; j < p.ub.size(); ++j) {
    if (!std::isfinite(p.ub[j])) continue;
    D_.row(row) = Tt.col(j).transpose();
    e_[row++] = p.ub[j] - xp_[j];
  }
  for (int j = 0; j < p.lb.size(); ++j) {
    if (!std::isfinite(p.lb[j])) continue;
    D_.row(row) = -Tt.col(j).transpose();
    e_[row++] = xp_[j] - p.lb[j];
  }
  return rows;
}

Status NloptSlsqpSolver::run_slsqp(const Problem& p, const Options& o, Eigen::VectorXd& x) {
  const int code = run_main(o);
  last_nlopt_result_ = code;
  to_x(xp_, x);
  const double viol = max_violation(p, x);
  const bool hit_limit = code == NLOPT_MAXEVAL_REACHED || code == NLOPT_MAXTIME_REACHED;
  if (viol <= violation_threshold(o, x)) {
    if (is_success(code)) {
      polish(p, o, x);
      return Status::Optimal;
    }
    if (hit_limit) return Status::IterationLimit;
  }
  return run_phase1_and_restart(p, o, x, hit_limit);
}

Status NloptSlsqpSolver::run_phase1_and_restart(const Problem& p, const Options& o, Eigen::VectorXd& x,
                                                bool hit_limit) {
  // Too large a violation (or an NLopt failure): is the problem infeasible? SLSQP's own codes
  // say nothing here (it reports XTOL_REACHED on most infeasible problems).
  last_used_phase1_ = true;
  const int phase1_code = run_phase1(o);
  std::copy(zs_.begin(), zs_.begin() + p_, z_.begin());
  to_x(xp_, x);
  double viol = max_violation(p, x);
  if (viol > violation_threshold(o, x)) {
    // The phase-1 point is the least-violating point SLSQP found; trust it only if phase 1
    // converged (SLSQP's ROUNDOFF_LIMITED at a minimum of the slack counts as converged).
    if (is_success(phase1_code) || phase1_code == NLOPT_ROUNDOFF_LIMITED) return Status::Infeasible;
    return phase1_code == NLOPT_MAXEVAL_REACHED || hit_limit ? Status::IterationLimit : Status::Numerical;
  }
  if (hit_limit) return Status::IterationLimit;  // feasible, but the main run was cut short
  // Feasible: restart SLSQP from the feasible phase-1 point.
  const int code = run_main(o);
  last_nlopt_result_ = code;
  to_x(xp_, x);
  viol = max_violation(p, x);
  if (is_success(code) && viol <= violation_threshold(o, x)) {
    polish(p, o, x);
    return Status::Optimal;
  }
  return code == NLOPT_MAXEVAL_REACHED ? Status::IterationLimit : Status::Numerical;
}

}  // namespace mrnav::qp
