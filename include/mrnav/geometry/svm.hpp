// General hard-margin SVM between two point sets, solved as a QP — the test oracle of the
// closed-form box separator (separator.hpp, DESIGN §6.4). Slow and exact on purpose.
//
// The SVM is  min |w|²  s.t.  wᵀa + b <= -1 for every a in A,  wᵀp + b >= +1 for every p in B.
// Two exact solvers, independent of each other and of the closed form:
//  - hard_margin_svm: b eliminated exactly (a b exists iff wᵀ(p - a) >= 2 for all pairs, and at
//    the optimum it is unique), leaving a least-distance QP in w with the identity Hessian, solved
//    by the Goldfarb–Idnani dual active-set method (finite, no feasible start needed, detects
//    non-separable sets); the active-set factorisation is recomputed at each step, which is
//    simple and exact enough for DIM <= 3.
//  - hard_margin_svm_by_enumeration: the (DIM+1)-variable QP in (w, b) itself, by enumerating
//    every candidate set of at most DIM+1 supporting points (some optimal multiplier vector is
//    supported on linearly independent constraints, so such a set exists), solving its KKT
//    equalities and keeping the feasible candidate of least |w|. Exhaustive: O(N^(DIM+1)).
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <vector>

#include <Eigen/Dense>

#include "mrnav/core/box.hpp"
#include "mrnav/core/hyperplane.hpp"
#include "mrnav/core/status.hpp"
#include "mrnav/core/types.hpp"

namespace mrnav {

/// Points as the columns of a DIM x N matrix.
template <typename T, unsigned DIM>
using PointSet = Eigen::Matrix<T, static_cast<int>(DIM), Eigen::Dynamic>;

/// Solution of the hard-margin SVM.
template <typename T, unsigned DIM>
struct SvmResult {
  Hyperplane<T, DIM> plane;                            ///< (w, b) / |w|: A on the own side
  T margin = T(0);                                     ///< 1 / |w|: half the gap between the sets [m]
  VectorDIM<T, DIM> w = VectorDIM<T, DIM>::Zero();    ///< SVM weight vector [1/m]
  T bias = T(0);                                       ///< SVM bias b (wᵀx + b = ±1 on support points)
};

/// The 2^DIM corners of a box, as columns (bit k of the column index picks max on axis k).
template <typename T, unsigned DIM>
PointSet<T, DIM> box_corners(const AlignedBox<T, DIM>& box) {
  PointSet<T, DIM> c(static_cast<int>(DIM), 1 << DIM);
  for (int i = 0; i < (1 << DIM); ++i)
    for (unsigned k = 0; k < DIM; ++k) c(static_cast<int>(k), i) = ((i >> k) & 1) ? box.max[k] : box.min[k];
  return c;
}

namespace detail {

/// min ½|w|² s.t. normals.col(i)ᵀ w >= rhs[i] (i < m), by the Goldfarb–Idnani dual active-set
/// method with H = I: start at the unconstrained minimum w = 0, add the most violated constraint,
/// step along its direction projected off the active normals, and drop an active constraint
/// whenever its multiplier would turn negative. The active normals stay linearly independent
/// (at most DIM of them). Ok, Infeasible or IterationLimit.
template <typename T, unsigned DIM>
Status least_distance_qp(const PointSet<T, DIM>& normals, const VectorX<T>& rhs, VectorDIM<T, DIM>& w) {
  constexpr int D = static_cast<int>(DIM);
  using Vec = VectorDIM<T, DIM>;
  using ActiveMatrix = Eigen::Matrix<T, D, Eigen::Dynamic, Eigen::ColMajor, D, D>;
  using ActiveVector = Eigen::Matrix<T, Eigen::Dynamic, 1, Eigen::ColMajor, D, 1>;
  const Eigen::Index m = normals.cols();
  const T inf = std::numeric_limits<T>::infinity();
  constexpr T kViolationTol = T(1e-11);  // relative to |rhs| + |n||w|
  constexpr T kSpanTol = T(1e-10);       // |z| <= this * |n_p|: n_p lies in the active span
  constexpr T kRatioTol = T(1e-12);      // relative to max |r|

  w.setZero();
  std::vector<Eigen::Index> active;  // indices of the active constraints, in insertion order
  std::vector<T> u;                  // their multipliers (>= 0)
  std::vector<char> is_active(static_cast<std::size_t>(m), 0);
  const long max_steps = 20 * (static_cast<long>(m) + D) + 100;
  long steps = 0;

  for (;;) {
    // Most violated inactive constraint, by distance to its hyperplane.
    Eigen::Index p = -1;
    T worst = T(0);
    const T w_norm = w.norm();
    for (Eigen::Index i = 0; i < m; ++i) {
      if (is_active[static_cast<std::size_t>(i)]) continue;
      const T n_norm = normals.col(i).norm();
      const T s = normals.col(i).dot(w) - rhs[i];
      if (s >= -kViolationTol * (std::abs(rhs[i]) + n_norm * w_norm)) continue;
      if (n_norm == T(0)) return Status::Infeasible;  // 0 >= rhs > 0
      const T scaled = s / n_norm;
      if (scaled < worst) {
        worst = scaled;
        p = i;
      }
    }
    if (p < 0) return Status::Ok;

    const Vec np = normals.col(p);
    T u_p = T(0);
    for (;;) {
      if (++steps > max_steps) return Status::IterationLimit;
      const int q = static_cast<int>(active.size());
      Vec z = np;            // primal step direction: n_p projected off the active normals
      ActiveVector r(q);     // n_p in terms of the active normals (dual step direction)
      if (q > 0) {
        ActiveMatrix na(D, q);
        for (int k = 0; k < q; ++k) na.col(k) = normals.col(active[static_cast<std::size_t>(k)]);
        const Eigen::HouseholderQR<ActiveMatrix> qr(na);
        r = qr.solve(np);
        z = np - na * r;
      }
      // Partial step: the largest t keeping every active multiplier u_k - t r_k >= 0.
      T t1 = inf;
      int drop = -1;
      const T r_scale = q > 0 ? r.cwiseAbs().maxCoeff() : T(0);
      for (int k = 0; k < q; ++k) {
        if (r[k] <= kRatioTol * r_scale) continue;
        const T ratio = u[static_cast<std::size_t>(k)] / r[k];
        if (ratio < t1) {
          t1 = ratio;
          drop = k;
        }
      }
      // Full step: the t making constraint p active.
      T t2 = inf;
      if (q < D && z.norm() > kSpanTol * np.norm()) t2 = -(np.dot(w) - rhs[p]) / z.dot(np);
      const T t = std::min(t1, t2);
      if (!(t < inf)) return Status::Infeasible;
      if (t2 < inf) w += t * z;
      for (int k = 0; k < q; ++k) u[static_cast<std::size_t>(k)] -= t * r[k];
      u_p += t;
      if (t2 <= t1) {
        active.push_back(p);
        u.push_back(u_p);
        is_active[static_cast<std::size_t>(p)] = 1;
        break;
      }
      is_active[static_cast<std::size_t>(active[static_cast<std::size_t>(drop)])] = 0;
      active.erase(active.begin() + drop);
      u.erase(u.begin() + drop);
    }
  }
}

/// Canonical result from an SVM weight vector and bias (in the caller's coordinates).
template <typename T, unsigned DIM>
SvmResult<T, DIM> make_svm_result(const VectorDIM<T, DIM>& w, T bias) {
  SvmResult<T, DIM> r;
  const T norm = w.norm();
  r.w = w;
  r.bias = bias;
  r.plane = Hyperplane<T, DIM>(w / norm, bias / norm);
  r.margin = T(1) / norm;
  return r;
}

template <typename T, unsigned DIM>
bool valid_point_sets(const PointSet<T, DIM>& a, const PointSet<T, DIM>& b) {
  return a.cols() > 0 && b.cols() > 0 && a.allFinite() && b.allFinite();
}

}  // namespace detail

/// Hard-margin SVM between point sets A and B (columns): the hyperplane of largest margin with
/// A on its own side (n·a + d <= -margin) and B on the other (n·p + d >= +margin). nullopt when
/// the sets cannot be strictly separated, a set is empty, or a coordinate is not finite.
template <typename T, unsigned DIM>
std::optional<SvmResult<T, DIM>> hard_margin_svm(const PointSet<T, DIM>& points_a,
                                                 const PointSet<T, DIM>& points_b) {
  if (!detail::valid_point_sets<T, DIM>(points_a, points_b)) return std::nullopt;
  // The centroid as origin keeps the numbers small; w does not change, b shifts by wᵀc.
  const Eigen::Index na = points_a.cols(), nb = points_b.cols();
  const VectorDIM<T, DIM> c =
      (points_a.rowwise().sum() + points_b.rowwise().sum()) / static_cast<T>(na + nb);
  const PointSet<T, DIM> a = points_a.colwise() - c;
  const PointSet<T, DIM> b = points_b.colwise() - c;
  PointSet<T, DIM> normals(static_cast<int>(DIM), na * nb);
  for (Eigen::Index j = 0; j < nb; ++j)
    for (Eigen::Index i = 0; i < na; ++i) normals.col(j * na + i) = b.col(j) - a.col(i);
  const VectorX<T> rhs = VectorX<T>::Constant(na * nb, T(2));
  VectorDIM<T, DIM> w;
  if (detail::least_distance_qp<T, DIM>(normals, rhs, w) != Status::Ok) return std::nullopt;
  // At the optimum max_A wᵀa + 1 = min_B wᵀp - 1, and b sits between them.
  const T top_a = (w.transpose() * a).maxCoeff();
  const T bottom_b = (w.transpose() * b).minCoeff();
  const T bias = -(top_a + bottom_b) / T(2);
  return detail::make_svm_result<T, DIM>(w, bias - w.dot(c));
}

/// The same SVM by exhaustive enumeration of supporting-point sets (see the file comment): the
/// slow, obviously-correct reference for hard_margin_svm. Only for small sets (N <= ~20).
template <typename T, unsigned DIM>
std::optional<SvmResult<T, DIM>> hard_margin_svm_by_enumeration(const PointSet<T, DIM>& points_a,
                                                                const PointSet<T, DIM>& points_b) {
  if (!detail::valid_point_sets<T, DIM>(points_a, points_b)) return std::nullopt;
  constexpr int kMaxSupport = static_cast<int>(DIM) + 1;
  using System = Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic, Eigen::ColMajor, kMaxSupport + 1,
                               kMaxSupport + 1>;
  using SystemVector = Eigen::Matrix<T, Eigen::Dynamic, 1, Eigen::ColMajor, kMaxSupport + 1, 1>;
  const Eigen::Index na = points_a.cols(), nb = points_b.cols();
  const int n = static_cast<int>(na + nb);
  PointSet<T, DIM> x(static_cast<int>(DIM), n);
  x << points_a, points_b;
  const VectorDIM<T, DIM> c = x.rowwise().sum() / static_cast<T>(n);
  x.colwise() -= c;
  auto label = [na](int i) { return i < na ? T(-1) : T(1); };
  constexpr T kFeasibilityTol = T(1e-9);

  bool found = false;
  T best_norm2 = std::numeric_limits<T>::infinity();
  VectorDIM<T, DIM> best_w = VectorDIM<T, DIM>::Zero();
  T best_b = T(0);
  int idx[kMaxSupport];
  for (int q = 2; q <= std::min(kMaxSupport, n); ++q) {
    for (int k = 0; k < q; ++k) idx[k] = k;
    for (;;) {
      bool has_a = false, has_b = false;
      for (int k = 0; k < q; ++k) (idx[k] < na ? has_a : has_b) = true;
      if (has_a && has_b) {
        // KKT of min ½|w|² s.t. y_i (wᵀx_i + b) = 1 (i in the set): w = Σ α_i y_i x_i,
        // Σ α_i y_i = 0, unknowns (α, b).
        System kkt(q + 1, q + 1);
        SystemVector rhs(q + 1);
        for (int i = 0; i < q; ++i) {
          for (int j = 0; j < q; ++j)
            kkt(i, j) = label(idx[i]) * label(idx[j]) * x.col(idx[i]).dot(x.col(idx[j]));
          kkt(i, q) = label(idx[i]);
          kkt(q, i) = label(idx[i]);
          rhs[i] = T(1);
        }
        kkt(q, q) = T(0);
        rhs[q] = T(0);
        const Eigen::FullPivLU<System> lu(kkt);
        if (lu.isInvertible()) {
          const SystemVector sol = lu.solve(rhs);
          VectorDIM<T, DIM> w = VectorDIM<T, DIM>::Zero();
          for (int i = 0; i < q; ++i) w += sol[i] * label(idx[i]) * x.col(idx[i]);
          const T b = sol[q];
          bool feasible = w.allFinite() && std::isfinite(b);
          for (int i = 0; i < n && feasible; ++i)
            feasible = label(i) * (w.dot(x.col(i)) + b) >= T(1) - kFeasibilityTol;
          if (feasible && w.squaredNorm() < best_norm2) {
            found = true;
            best_norm2 = w.squaredNorm();
            best_w = w;
            best_b = b;
          }
        }
      }
      // Next combination of q indices out of n, in lexicographic order.
      int k = q - 1;
      while (k >= 0 && idx[k] == n - q + k) --k;
      if (k < 0) break;
      ++idx[k];
      for (int j = k + 1; j < q; ++j) idx[j] = idx[j - 1] + 1;
    }
  }
  if (!found) return std::nullopt;
  return detail::make_svm_result<T, DIM>(best_w, best_b - best_w.dot(c));
}

/// Hard-margin SVM between the corners of two boxes (a on the own side).
template <typename T, unsigned DIM>
std::optional<SvmResult<T, DIM>> hard_margin_svm(const AlignedBox<T, DIM>& a, const AlignedBox<T, DIM>& b) {
  return hard_margin_svm<T, DIM>(box_corners(a), box_corners(b));
}

extern template struct SvmResult<double, 3>;
extern template struct SvmResult<double, 2>;
extern template PointSet<double, 3> box_corners<double, 3>(const AlignedBox<double, 3>&);
extern template PointSet<double, 2> box_corners<double, 2>(const AlignedBox<double, 2>&);
extern template std::optional<SvmResult<double, 3>> hard_margin_svm<double, 3>(const PointSet<double, 3>&,
                                                                              const PointSet<double, 3>&);
extern template std::optional<SvmResult<double, 2>> hard_margin_svm<double, 2>(const PointSet<double, 2>&,
                                                                              const PointSet<double, 2>&);
extern template std::optional<SvmResult<double, 3>> hard_margin_svm_by_enumeration<double, 3>(
    const PointSet<double, 3>&, const PointSet<double, 3>&);
extern template std::optional<SvmResult<double, 2>> hard_margin_svm_by_enumeration<double, 2>(
    const PointSet<double, 2>&, const PointSet<double, 2>&);
extern template std::optional<SvmResult<double, 3>> hard_margin_svm<double, 3>(const AlignedBox<double, 3>&,
                                                                              const AlignedBox<double, 3>&);
extern template std::optional<SvmResult<double, 2>> hard_margin_svm<double, 2>(const AlignedBox<double, 2>&,
                                                                              const AlignedBox<double, 2>&);

}  // namespace mrnav
