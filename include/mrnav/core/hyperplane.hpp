// Hyperplanes n·x + d = 0 with a unit normal. Convention throughout mrnav: the *own* side of a
// hyperplane is n·x + d <= 0 (a robot holding (n, d) must stay there; its partner holds (-n, -d)).
#pragma once

#include <cmath>

#include "mrnav/core/box.hpp"
#include "mrnav/core/types.hpp"

namespace mrnav {

template <typename T, unsigned DIM>
struct Hyperplane {
  using Vector = VectorDIM<T, DIM>;

  Vector normal = Vector::UnitX();  ///< unit normal, pointing away from the own side
  T offset = T(0);                  ///< d in n·x + d = 0 [m]

  Hyperplane() = default;
  Hyperplane(const Vector& n, T d) : normal(n), offset(d) {}
  /// Plane through `point` with unit normal `n`.
  static Hyperplane through(const Vector& point, const Vector& n) { return Hyperplane(n, -n.dot(point)); }

  /// n·x + d: negative on the own side, the Euclidean distance when |n| = 1.
  T signed_distance(const Vector& x) const { return normal.dot(x) + offset; }
  /// The same plane seen from the other side: (-n, -d).
  Hyperplane flipped() const { return Hyperplane(-normal, -offset); }
  /// Plane moved towards the own side so that a box with these half extents whose *centre* is on
  /// the own side of the result lies wholly on the own side of this plane.
  Hyperplane shifted_for_box(const Vector& half_extents) const {
    return Hyperplane(normal, offset + normal.cwiseAbs().dot(half_extents));
  }
  /// Largest n·x + d over a box's corners (<= 0 iff the box is on the own side).
  T max_signed_distance(const AlignedBox<T, DIM>& b) const {
    return signed_distance(b.center()) + normal.cwiseAbs().dot(b.half_extents());
  }
  /// Smallest n·x + d over a box's corners (>= 0 iff the box is on the other side).
  T min_signed_distance(const AlignedBox<T, DIM>& b) const {
    return signed_distance(b.center()) - normal.cwiseAbs().dot(b.half_extents());
  }
};

extern template struct Hyperplane<double, 3>;
extern template struct Hyperplane<double, 2>;

}  // namespace mrnav
