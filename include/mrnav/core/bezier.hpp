// Bézier curves over a time interval [0, duration]: evaluation (de Casteljau), derivatives and
// their control points, splitting, and the convex-hull bound (a Bézier curve lies in the convex
// hull of its control points, so a box around them bounds the whole curve).
#pragma once

#include <algorithm>
#include <cassert>
#include <utility>

#include "mrnav/core/box.hpp"
#include "mrnav/core/types.hpp"

namespace mrnav {

/// Most control points a curve may have (degree <= kMaxBezierControlPoints - 1). Fixed so that
/// curves live on the stack and evaluation never allocates.
constexpr int kMaxBezierControlPoints = 24;

template <typename T, unsigned DIM>
class BezierCurve {
 public:
  using Vector = VectorDIM<T, DIM>;
  /// Control points as columns; at most kMaxBezierControlPoints of them (no heap).
  using ControlPoints = Eigen::Matrix<T, static_cast<int>(DIM), Eigen::Dynamic, Eigen::ColMajor,
                                      static_cast<int>(DIM), kMaxBezierControlPoints>;

  BezierCurve() : duration_(T(0)), cps_(static_cast<int>(DIM), 1) { cps_.setZero(); }
  /// Curve of degree cps.cols() - 1 over [0, duration]; duration >= 0, at least one point.
  BezierCurve(T duration, const ControlPoints& cps) : duration_(duration), cps_(cps) {
    assert(duration >= T(0) && cps.cols() >= 1);
  }
  /// Straight segment from a to b in `duration`.
  static BezierCurve segment(const Vector& a, const Vector& b, T duration) {
    ControlPoints c(static_cast<int>(DIM), 2);
    c.col(0) = a;
    c.col(1) = b;
    return BezierCurve(duration, c);
  }
  /// Constant curve (degree 0) at p.
  static BezierCurve constant(const Vector& p, T duration) {
    ControlPoints c(static_cast<int>(DIM), 1);
    c.col(0) = p;
    return BezierCurve(duration, c);
  }

  unsigned degree() const { return static_cast<unsigned>(cps_.cols() - 1); }
  T duration() const { return duration_; }
  const ControlPoints& control_points() const { return cps_; }
  ControlPoints& control_points() { return cps_; }
  Vector control_point(unsigned i) const { return cps_.col(i); }

  /// Position at time t (clamped to [0, duration]).
  Vector eval(T t) const { return de_casteljau(cps_, parameter(t)); }
  /// `order`-th time derivative at time t (clamped to [0, duration]); zero above the degree.
  Vector eval(T t, unsigned order) const {
    if (order == 0) return eval(t);
    if (order > degree()) return Vector::Zero();
    return de_casteljau(derivative_control_points(cps_, duration_, order), parameter(t));
  }

  /// The derivative curve (degree - 1, same duration). A degree-0 curve's derivative is zero.
  BezierCurve derivative(unsigned order = 1) const {
    if (order > degree()) return constant(Vector::Zero(), duration_);
    return BezierCurve(duration_, derivative_control_points(cps_, duration_, order));
  }

  /// Control points of the `order`-th time derivative of a curve with points `cps` over
  /// `duration`: each step maps P_i to (n / duration) (P_{i+1} - P_i). Requires order <= degree
  /// and duration > 0 when order > 0.
  static ControlPoints derivative_control_points(const ControlPoints& cps, T duration, unsigned order) {
    ControlPoints d = cps;
    for (unsigned k = 0; k < order; ++k) {
      const int n = static_cast<int>(d.cols()) - 1;
      ControlPoints next(static_cast<int>(DIM), n);
      for (int i = 0; i < n; ++i) next.col(i) = (T(n) / duration) * (d.col(i + 1) - d.col(i));
      d = next;
    }
    return d;
  }

  /// Splits at time t in (0, duration) into [0, t] and [t, duration] (de Casteljau subdivision).
  std::pair<BezierCurve, BezierCurve> split(T t) const {
    const T u = parameter(t);
    const int n = static_cast<int>(cps_.cols());
    ControlPoints left(static_cast<int>(DIM), n), right(static_cast<int>(DIM), n);
    ControlPoints work = cps_;
    for (int r = 0; r < n; ++r) {
      left.col(r) = work.col(0);
      right.col(n - 1 - r) = work.col(n - 1 - r);
      for (int i = 0; i < n - 1 - r; ++i) work.col(i) = (T(1) - u) * work.col(i) + u * work.col(i + 1);
    }
    const T t_split = u * duration_;
    return {BezierCurve(t_split, left), BezierCurve(duration_ - t_split, right)};
  }

  /// The sub-curve over [t0, t1] as a curve of the same degree over [0, t1 - t0].
  BezierCurve sub_curve(T t0, T t1) const {
    t0 = std::clamp(t0, T(0), duration_);
    t1 = std::clamp(t1, t0, duration_);
    if (duration_ <= T(0)) return *this;
    BezierCurve right = t0 > T(0) ? split(t0).second : *this;
    const T remaining = t1 - t0;
    if (remaining >= right.duration_) return right;
    return right.split(remaining).first;
  }

  /// Axis-aligned box around the control points; by the convex-hull property it contains the
  /// whole curve.
  AlignedBox<T, DIM> bounding_box() const {
    return AlignedBox<T, DIM>(cps_.rowwise().minCoeff(), cps_.rowwise().maxCoeff());
  }

  /// Degree elevation by one (same curve, one more control point).
  BezierCurve elevated() const {
    const int n = static_cast<int>(cps_.cols()) - 1;  // old degree
    ControlPoints e(static_cast<int>(DIM), n + 2);
    e.col(0) = cps_.col(0);
    e.col(n + 1) = cps_.col(n);
    for (int i = 1; i <= n; ++i) {
      const T a = T(i) / T(n + 1);
      e.col(i) = a * cps_.col(i - 1) + (T(1) - a) * cps_.col(i);
    }
    return BezierCurve(duration_, e);
  }

 private:
  T parameter(T t) const {
    if (duration_ <= T(0)) return T(0);
    return std::clamp(t / duration_, T(0), T(1));
  }
  static Vector de_casteljau(const ControlPoints& cps, T u) {
    ControlPoints work = cps;
    for (int r = static_cast<int>(work.cols()) - 1; r > 0; --r)
      for (int i = 0; i < r; ++i) work.col(i) = (T(1) - u) * work.col(i) + u * work.col(i + 1);
    return work.col(0);
  }

  T duration_;
  ControlPoints cps_;
};

/// Bernstein basis polynomial B_{i,n}(u) = C(n, i) u^i (1 - u)^(n - i).
template <typename T>
T bernstein(unsigned i, unsigned n, T u) {
  if (i > n) return T(0);
  T c = T(1);
  for (unsigned k = 1; k <= i; ++k) c = c * T(n - i + k) / T(k);
  T r = c;
  for (unsigned k = 0; k < i; ++k) r *= u;
  for (unsigned k = 0; k < n - i; ++k) r *= (T(1) - u);
  return r;
}

extern template class BezierCurve<double, 3>;
extern template class BezierCurve<double, 2>;

}  // namespace mrnav
