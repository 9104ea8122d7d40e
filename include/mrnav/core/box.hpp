// Axis-aligned boxes: the shape of every robot, obstacle and swept volume in mrnav. Minkowski
// sums, point/box and box/box signed distance with gradient (used by the SBC filter, DESIGN §6.3).
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "mrnav/core/types.hpp"

namespace mrnav {

template <typename T, unsigned DIM>
struct AlignedBox {
  using Vector = VectorDIM<T, DIM>;

  Vector min = Vector::Zero();  ///< lower corner [m]
  Vector max = Vector::Zero();  ///< upper corner [m], componentwise >= min for a valid box

  AlignedBox() = default;
  AlignedBox(const Vector& lo, const Vector& hi) : min(lo), max(hi) {}

  /// Box of the given full edge lengths centred at `center`.
  static AlignedBox from_center_size(const Vector& center, const Vector& size) {
    return AlignedBox(center - size / T(2), center + size / T(2));
  }
  /// An empty box (min = +inf, max = -inf): extending it by a point gives that point.
  static AlignedBox empty() {
    return AlignedBox(Vector::Constant(std::numeric_limits<T>::infinity()),
                      Vector::Constant(-std::numeric_limits<T>::infinity()));
  }

  Vector center() const { return (min + max) / T(2); }
  Vector size() const { return max - min; }
  Vector half_extents() const { return (max - min) / T(2); }
  bool is_empty() const { return (max.array() < min.array()).any(); }
  T volume() const { return is_empty() ? T(0) : (max - min).prod(); }

  bool contains(const Vector& p) const { return (p.array() >= min.array()).all() && (p.array() <= max.array()).all(); }
  bool contains(const AlignedBox& b) const { return (b.min.array() >= min.array()).all() && (b.max.array() <= max.array()).all(); }
  /// True when the closed boxes share a point.
  bool intersects(const AlignedBox& b) const { return (min.array() <= b.max.array()).all() && (b.min.array() <= max.array()).all(); }
  /// True when the open interiors overlap (touching faces do not count).
  bool overlaps_interior(const AlignedBox& b) const { return (min.array() < b.max.array()).all() && (b.min.array() < max.array()).all(); }

  AlignedBox& extend(const Vector& p) { min = min.cwiseMin(p); max = max.cwiseMax(p); return *this; }
  AlignedBox& extend(const AlignedBox& b) { min = min.cwiseMin(b.min); max = max.cwiseMax(b.max); return *this; }
  /// Grown by `margin` on every side (shrunk when negative).
  AlignedBox inflated(T margin) const { return AlignedBox(min.array() - margin, max.array() + margin); }
  /// Grown by per-axis half extents on every side.
  AlignedBox inflated(const Vector& half_extents) const { return AlignedBox(min - half_extents, max + half_extents); }
  AlignedBox translated(const Vector& d) const { return AlignedBox(min + d, max + d); }

  bool operator==(const AlignedBox& o) const { return min == o.min && max == o.max; }
  bool operator!=(const AlignedBox& o) const { return !(*this == o); }
};

/// Minkowski sum {a + b : a in A, b in B}.
template <typename T, unsigned DIM>
AlignedBox<T, DIM> minkowski_sum(const AlignedBox<T, DIM>& a, const AlignedBox<T, DIM>& b) {
  return AlignedBox<T, DIM>(a.min + b.min, a.max + b.max);
}

/// Signed distance and its gradient with respect to the query point.
template <typename T, unsigned DIM>
struct DistanceResult {
  T distance = T(0);                                    ///< > 0 outside, <= 0 inside [m]
  VectorDIM<T, DIM> gradient = VectorDIM<T, DIM>::Zero();  ///< d(distance)/d(point), unit length
};

/// Signed distance from point p to box b: Euclidean distance outside; minus the depth to the
/// nearest face inside. The gradient is the unit direction of steepest increase (outside: from
/// the closest box point to p; inside: the outward normal of the nearest face).
template <typename T, unsigned DIM>
DistanceResult<T, DIM> point_box_distance(const VectorDIM<T, DIM>& p, const AlignedBox<T, DIM>& b) {
  DistanceResult<T, DIM> r;
  const VectorDIM<T, DIM> delta = p - b.center();
  const VectorDIM<T, DIM> q = delta.cwiseAbs() - b.half_extents();
  if ((q.array() > T(0)).any()) {
    VectorDIM<T, DIM> w;
    for (unsigned k = 0; k < DIM; ++k) w[k] = q[k] > T(0) ? (delta[k] >= T(0) ? q[k] : -q[k]) : T(0);
    r.distance = w.norm();
    r.gradient = w / r.distance;
  } else {
    Eigen::Index k = 0;
    r.distance = q.maxCoeff(&k);
    r.gradient[k] = delta[k] >= T(0) ? T(1) : T(-1);
  }
  return r;
}

/// Signed distance between boxes a and b, with the gradient with respect to translating a:
/// the point distance from a's centre to b grown by a's half extents (their Minkowski sum).
template <typename T, unsigned DIM>
DistanceResult<T, DIM> box_box_distance(const AlignedBox<T, DIM>& a, const AlignedBox<T, DIM>& b) {
  return point_box_distance<T, DIM>(a.center(), b.inflated(a.half_extents()));
}

/// How far along the segment from + s · dir, s in [0, length] (dir a unit vector), it first
/// touches box b: the smallest such s, 0 when `from` is in b, and length when it never does
/// (slab method).
template <typename T, unsigned DIM>
T segment_entry(const AlignedBox<T, DIM>& b, const VectorDIM<T, DIM>& from, const VectorDIM<T, DIM>& dir, T length) {
  T enter = T(0), leave = length;
  for (unsigned k = 0; k < DIM; ++k) {
    if (dir[k] == T(0)) {
      if (from[k] < b.min[k] || from[k] > b.max[k]) return length;
      continue;
    }
    T s0 = (b.min[k] - from[k]) / dir[k], s1 = (b.max[k] - from[k]) / dir[k];
    if (s0 > s1) std::swap(s0, s1);
    enter = std::max(enter, s0);
    leave = std::min(leave, s1);
    if (enter > leave) return length;
  }
  return enter;
}

extern template struct AlignedBox<double, 3>;
extern template struct AlignedBox<double, 2>;

}  // namespace mrnav
