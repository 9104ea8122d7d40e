// Problem helpers shared by the QP backends: objective, violation, validation (DESIGN.md §6.4).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

#include "mrnav/core/math.hpp"
#include "mrnav/qp/problem.hpp"

namespace mrnav::qp {

namespace {


// A double is infinite or NaN iff its exponent bits are all ones, i.e. iff adding 1 to its
// exponent field carries into the sign bit. This integer test vectorises (std::isfinite per
// entry made validate() cost 0.1 ms on the 144 x 624 spline QP).
bool all_finite(const double* d, Eigen::Index size) {
  constexpr std::uint64_t kExponent = 0x7ff0000000000000ULL, kExponentOne = 1ULL << 52;
  std::uint64_t carry = 0;
  for (Eigen::Index i = 0; i < size; ++i) {
    std::uint64_t bits;
    std::memcpy(&bits, d + i, sizeof bits);
    carry |= (bits & kExponent) + kExponentOne;
  }
  return (carry >> 63) == 0;
}
bool all_finite(const Eigen::MatrixXd& m) { return all_finite(m.data(), m.size()); }
bool all_finite(const Eigen::VectorXd& v) { return all_finite(v.data(), v.size()); }

bool rows_ok(const Eigen::MatrixXd& A, const Eigen::VectorXd& b, Eigen::Index n) {
  if (A.rows() != b.size()) return false;
  if (A.rows() == 0) return A.cols() == 0 || A.cols() == n;
  return A.cols() == n;
}

// max_i (sign * (A x - b))_i, or max_i |A x - b|_i when absolute; rows processed in blocks with a
// stack accumulator so that the column-major A is read contiguously and nothing is allocated.
double max_row_violation(const Eigen::MatrixXd& A, const Eigen::VectorXd& b,
                         const Eigen::VectorXd& x, bool absolute) {
  constexpr Eigen::Index kBlock = 256;
  double acc[kBlock];
  double worst = 0;
  const Eigen::Index m = A.rows(), n = x.size();
  for (Eigen::Index i0 = 0; i0 < m; i0 += kBlock) {
    const Eigen::Index len = std::min(kBlock, m - i0);
    std::fill(acc, acc + len, 0.0);
    for (Eigen::Index j = 0; j < n; ++j) {
      const double xj = x[j];
      const double* col = A.data() + j * m + i0;
      for (Eigen::Index i = 0; i < len; ++i) acc[i] += col[i] * xj;
    }
    for (Eigen::Index i = 0; i < len; ++i) {
      const double r = acc[i] - b[i0 + i];
      const double v = absolute ? std::abs(r) : r;
      if (std::isnan(v)) return v;
      if (v > worst) worst = v;
    }
  }
  return worst;
}

}  // namespace

const char* to_string(Status s) {
  switch (s) {
    case Status::Optimal: return "optimal";
    case Status::Infeasible: return "infeasible";
    case Status::IterationLimit: return "iteration_limit";
    case Status::Numerical: return "numerical";
    case Status::InvalidInput: return "invalid_input";
  }
  return "unknown";
}

double objective(const Problem& p, const Eigen::VectorXd& x) {
  if (x.size() != p.g.size() || p.H.rows() != x.size() || p.H.cols() != x.size())
    return std::numeric_limits<double>::quiet_NaN();
  double quad = 0;
  const Eigen::Index n = x.size();
  for (Eigen::Index j = 0; j < n; ++j) quad += x[j] * p.H.col(j).dot(x);
  return 0.5 * quad + p.g.dot(x);
}

double max_violation(const Problem& p, const Eigen::VectorXd& x) {
  const Eigen::Index n = x.size();
  if (n != p.g.size()) return kInf;
  for (Eigen::Index j = 0; j < n; ++j)
    if (!std::isfinite(x[j])) return kInf;
  double worst = 0;
  if (p.A_eq.rows() > 0) {
    if (p.A_eq.cols() != n || p.b_eq.size() != p.A_eq.rows()) return kInf;
    const double v = max_row_violation(p.A_eq, p.b_eq, x, true);
    if (std::isnan(v)) return kInf;
    worst = std::max(worst, v);
  }
  if (p.A_in.rows() > 0) {
    if (p.A_in.cols() != n || p.b_in.size() != p.A_in.rows()) return kInf;
    const double v = max_row_violation(p.A_in, p.b_in, x, false);
    if (std::isnan(v)) return kInf;
    worst = std::max(worst, v);
  }
  if (p.lb.size() == n)
    for (Eigen::Index j = 0; j < n; ++j) worst = std::max(worst, p.lb[j] - x[j]);
  if (p.ub.size() == n)
    for (Eigen::Index j = 0; j < n; ++j) worst = std::max(worst, x[j] - p.ub[j]);
  return std::isnan(worst) ? kInf : worst;
}

double violation_threshold(const Options& o, const Eigen::Ref<const Eigen::VectorXd>& x) {
  const double xmax = x.size() > 0 ? x.lpNorm<Eigen::Infinity>() : 0.0;
  return o.feasibility_tol * std::max(1.0, std::isfinite(xmax) ? xmax : 1.0);
}

Status validate(const Problem& p) {
  const Eigen::Index n = p.g.size();
  if (p.H.rows() != n || p.H.cols() != n) return Status::InvalidInput;
  if (!rows_ok(p.A_eq, p.b_eq, n) || !rows_ok(p.A_in, p.b_in, n)) return Status::InvalidInput;
  if ((p.lb.size() != 0 && p.lb.size() != n) || (p.ub.size() != 0 && p.ub.size() != n))
    return Status::InvalidInput;
  if (!all_finite(p.H) || !all_finite(p.g) || !all_finite(p.A_eq) || !all_finite(p.b_eq) ||
      !all_finite(p.A_in))
    return Status::InvalidInput;
  for (Eigen::Index i = 0; i < p.b_in.size(); ++i)
    if (std::isnan(p.b_in[i]) || p.b_in[i] == -kInf) return Status::InvalidInput;
  for (Eigen::Index j = 0; j < p.lb.size(); ++j)
    if (std::isnan(p.lb[j]) || p.lb[j] == kInf) return Status::InvalidInput;
  for (Eigen::Index j = 0; j < p.ub.size(); ++j)
    if (std::isnan(p.ub[j]) || p.ub[j] == -kInf) return Status::InvalidInput;
  const double scale = n > 0 ? p.H.lpNorm<Eigen::Infinity>() : 0.0;
  // Symmetry, tile by tile so that the transposed reads stay in cache.
  constexpr Eigen::Index kTile = 16;
  bool asymmetric = false;
  for (Eigen::Index j0 = 0; j0 < n; j0 += kTile)
    for (Eigen::Index i0 = j0; i0 < n; i0 += kTile)
      for (Eigen::Index j = j0; j < std::min(j0 + kTile, n); ++j)
        for (Eigen::Index i = std::max(i0, j + 1); i < std::min(i0 + kTile, n); ++i)
          asymmetric |= std::abs(p.H(i, j) - p.H(j, i)) > 1e-9 * scale;
  if (asymmetric) return Status::InvalidInput;
  return Status::Optimal;
}

}  // namespace mrnav::qp
