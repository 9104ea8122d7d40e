// Closed-form separating hyperplane between two axis-aligned boxes (DESIGN §6.4): the hard-margin
// SVM between two disjoint convex sets is the perpendicular bisector of their closest pair of
// points, and for boxes that pair is found axis by axis in O(DIM). Used for DREAM's obstacle rows
// and for DSHTs (Şenbaşlar & Sukhatme, T-RO 2024 / IROS 2022); svm.hpp holds the QP oracle.
#pragma once

#include <algorithm>
#include <cmath>
#include <optional>

#include "mrnav/core/box.hpp"
#include "mrnav/core/hyperplane.hpp"
#include "mrnav/core/types.hpp"

namespace mrnav {

namespace detail {
/// Makes a parameter a non-deduced context, so that T comes from the boxes alone and a literal
/// such as `1e-9` or `0` binds to it.
template <typename T>
struct NonDeduced {
  using type = T;
};
template <typename T>
using NonDeducedT = typename NonDeduced<T>::type;
}  // namespace detail

/// Boxes at most this far apart count as touching: they get no separating hyperplane [m].
constexpr double kMinSeparationDistance = 1e-9;

/// A closest pair of points between two boxes.
template <typename T, unsigned DIM>
struct BoxClosestPoints {
  VectorDIM<T, DIM> on_a = VectorDIM<T, DIM>::Zero();  ///< point of a closest to b [m]
  VectorDIM<T, DIM> on_b = VectorDIM<T, DIM>::Zero();  ///< point of b closest to a [m]
  T distance = T(0);                                   ///< |on_b - on_a|, 0 when they intersect [m]
};

/// A separating hyperplane with its margin.
template <typename T, unsigned DIM>
struct Separator {
  Hyperplane<T, DIM> plane;  ///< unit normal; the first box on the own side (n·x + d <= -margin)
  T margin = T(0);           ///< half the distance between the sets: the SVM margin [m], > 0
};

/// A closest pair between boxes a and b. On an axis where their intervals overlap both points
/// take the middle of the overlap (a symmetric rule: closest_points(b, a) swaps the two points
/// exactly). Both boxes must be non-empty.
template <typename T, unsigned DIM>
inline BoxClosestPoints<T, DIM> closest_points(const AlignedBox<T, DIM>& a, const AlignedBox<T, DIM>& b) {
  BoxClosestPoints<T, DIM> r;
  T squared = T(0);
  for (unsigned k = 0; k < DIM; ++k) {
    if (a.max[k] < b.min[k]) {
      r.on_a[k] = a.max[k];
      r.on_b[k] = b.min[k];
    } else if (b.max[k] < a.min[k]) {
      r.on_a[k] = a.min[k];
      r.on_b[k] = b.max[k];
    } else {
      const T mid = (std::max(a.min[k], b.min[k]) + std::min(a.max[k], b.max[k])) / T(2);
      r.on_a[k] = mid;
      r.on_b[k] = mid;
      continue;
    }
    const T gap = r.on_b[k] - r.on_a[k];
    squared += gap * gap;
  }
  r.distance = std::sqrt(squared);
  return r;
}

/// The max-margin (hard-margin SVM) hyperplane between boxes a and b with its margin: a on the
/// own side (n·x + d <= -margin for every point of a), b on the other (>= +margin), unit normal
/// n = (closest point of b - closest point of a) / distance, through the midpoint of that pair.
/// Returns nullopt when the boxes are at most `min_distance` apart (touching or overlapping) or
/// when a box is empty or holds NaN.
///
/// Deterministic and antisymmetric: separating_hyperplane_with_margin(b, a) equals the plane of
/// (a, b) flipped, bit for bit (two robots computing it independently agree). Every arithmetic
/// step maps exactly onto its negation when a and b swap; the only asymmetry IEEE arithmetic
/// leaves is the sign of an exact zero, so every zero in the result (the normal's components on
/// axes where the boxes overlap, and an offset that cancels to zero) takes the sign of the first
/// axis with a gap, which flips with the roles.
template <typename T, unsigned DIM>
inline std::optional<Separator<T, DIM>> separating_hyperplane_with_margin(
    const AlignedBox<T, DIM>& a, const AlignedBox<T, DIM>& b,
    detail::NonDeducedT<T> min_distance = T(kMinSeparationDistance)) {
  VectorDIM<T, DIM> gap = VectorDIM<T, DIM>::Zero();  // closest point of b minus that of a, per gap axis
  VectorDIM<T, DIM> mid = VectorDIM<T, DIM>::Zero();  // midpoint of the closest pair on those axes
  bool has_gap[DIM] = {};
  unsigned lead = DIM;  // first axis with a gap
  T squared = T(0);
  for (unsigned k = 0; k < DIM; ++k) {
    // Written so that NaN fails: an empty or NaN box has no separator.
    if (!(a.min[k] <= a.max[k]) || !(b.min[k] <= b.max[k])) return std::nullopt;
    has_gap[k] = true;
    if (a.max[k] < b.min[k]) {
      gap[k] = b.min[k] - a.max[k];
      mid[k] = (a.max[k] + b.min[k]) / T(2);
    } else if (b.max[k] < a.min[k]) {
      gap[k] = b.max[k] - a.min[k];
      mid[k] = (a.min[k] + b.max[k]) / T(2);
    } else {
      has_gap[k] = false;
      continue;
    }
    squared += gap[k] * gap[k];
    if (lead == DIM) lead = k;
  }
  const T distance = std::sqrt(squared);
  if (lead == DIM || !(distance > min_distance)) return std::nullopt;

  const T signed_zero = std::copysign(T(0), gap[lead]);
  Separator<T, DIM> s;
  T dot = T(0);  // n · mid, summed in axis order
  for (unsigned k = 0; k < DIM; ++k) {
    if (has_gap[k]) {
      s.plane.normal[k] = gap[k] / distance;
      dot += s.plane.normal[k] * mid[k];
    } else {
      s.plane.normal[k] = signed_zero;
    }
  }
  s.plane.offset = dot != T(0) ? -dot : signed_zero;
  s.margin = distance / T(2);
  return s;
}

/// The max-margin hyperplane between boxes a and b (a on the own side, b on the other), or
/// nullopt when they touch or overlap; see separating_hyperplane_with_margin.
template <typename T, unsigned DIM>
inline std::optional<Hyperplane<T, DIM>> separating_hyperplane(const AlignedBox<T, DIM>& a,
                                                               const AlignedBox<T, DIM>& b,
                                                               detail::NonDeducedT<T> min_distance =
                                                                   T(kMinSeparationDistance)) {
  const auto s = separating_hyperplane_with_margin(a, b, min_distance);
  if (!s) return std::nullopt;
  return s->plane;
}

extern template struct BoxClosestPoints<double, 3>;
extern template struct BoxClosestPoints<double, 2>;
extern template struct Separator<double, 3>;
extern template struct Separator<double, 2>;
extern template BoxClosestPoints<double, 3> closest_points<double, 3>(const AlignedBox<double, 3>&,
                                                                      const AlignedBox<double, 3>&);
extern template BoxClosestPoints<double, 2> closest_points<double, 2>(const AlignedBox<double, 2>&,
                                                                      const AlignedBox<double, 2>&);
extern template std::optional<Separator<double, 3>> separating_hyperplane_with_margin<double, 3>(
    const AlignedBox<double, 3>&, const AlignedBox<double, 3>&, double);
extern template std::optional<Separator<double, 2>> separating_hyperplane_with_margin<double, 2>(
    const AlignedBox<double, 2>&, const AlignedBox<double, 2>&, double);
extern template std::optional<Hyperplane<double, 3>> separating_hyperplane<double, 3>(
    const AlignedBox<double, 3>&, const AlignedBox<double, 3>&, double);
extern template std::optional<Hyperplane<double, 2>> separating_hyperplane<double, 2>(
    const AlignedBox<double, 2>&, const AlignedBox<double, 2>&, double);

}  // namespace mrnav
