// Swept boxes: an axis-aligned box bounding every position of a moving box over a time window —
// of a segment, of a Bézier piece or a piecewise curve (by the convex-hull property of its control
// points, DESIGN §6.2 step 3), or of a box moving at constant velocity. DREAM separates the
// robot's swept box for a segment from each obstacle's (separator.hpp).
#pragma once

#include <algorithm>

#include "mrnav/core/bezier.hpp"
#include "mrnav/core/box.hpp"
#include "mrnav/core/piecewise_curve.hpp"
#include "mrnav/core/types.hpp"
#include "mrnav/geometry/separator.hpp"

namespace mrnav {

// In every function `shape` is the moving box in its own frame: the box occupied when the
// reference point (the curve's position) is at the origin, e.g. AlignedBox::from_center_size(0,
// size). An empty-size shape (a point at the origin) gives the bound of the positions alone.

/// Swept box of `shape` moving along the segment from `from` to `to`. Inline (despite the
/// explicit instantiations below): the search calls it in its innermost loops.
template <typename T, unsigned DIM>
inline AlignedBox<T, DIM> swept_box(const AlignedBox<T, DIM>& shape, const detail::NonDeducedT<VectorDIM<T, DIM>>& from,
                             const detail::NonDeducedT<VectorDIM<T, DIM>>& to) {
  return AlignedBox<T, DIM>(from.cwiseMin(to) + shape.min, from.cwiseMax(to) + shape.max);
}

/// Swept box of `shape` moving along a whole Bézier piece: its control points' box grown by the
/// shape (contains the shape at every point of the curve, by the convex-hull property).
template <typename T, unsigned DIM>
AlignedBox<T, DIM> swept_box(const AlignedBox<T, DIM>& shape, const BezierCurve<T, DIM>& curve) {
  return minkowski_sum(curve.bounding_box(), shape);
}

/// Swept box of `shape` along a Bézier piece over [t0, t1] (times since the piece's start,
/// clamped to [0, duration]): the hull bound of the sub-curve, tighter than the whole piece's.
template <typename T, unsigned DIM>
AlignedBox<T, DIM> swept_box(const AlignedBox<T, DIM>& shape, const BezierCurve<T, DIM>& curve,
                             detail::NonDeducedT<T> t0, detail::NonDeducedT<T> t1) {
  return minkowski_sum(curve.sub_curve(t0, t1).bounding_box(), shape);
}

/// Swept box of `shape` along a piecewise curve over [t0, t1] (times since the curve's start,
/// t0 <= t1): the union of the hull bounds of the parts of the pieces inside the window, and of
/// the exact positions at the window's ends. Before the start and after the end the curve holds
/// its first / last point (PiecewiseCurve::eval), which the end positions cover. The curve must
/// not be empty.
template <typename T, unsigned DIM>
AlignedBox<T, DIM> swept_box(const AlignedBox<T, DIM>& shape, const PiecewiseCurve<T, DIM>& curve,
                             detail::NonDeducedT<T> t0, detail::NonDeducedT<T> t1) {
  const T end = curve.duration();
  const T lo = std::clamp(t0, T(0), end), hi = std::clamp(t1, lo, end);
  AlignedBox<T, DIM> hull = AlignedBox<T, DIM>::empty();
  hull.extend(curve.eval(lo));
  hull.extend(curve.eval(hi));
  // Every t strictly inside the window is evaluated on a piece with start <= t < stop.
  for (std::size_t i = 0; i < curve.num_pieces(); ++i) {
    const T start = curve.piece_start(i);
    const T stop = start + curve.piece(i).duration();
    if (start >= hi) break;
    if (stop <= lo) continue;
    hull.extend(curve.piece(i).sub_curve(std::max(lo, start) - start, std::min(hi, stop) - start).bounding_box());
  }
  return minkowski_sum(hull, shape);
}

/// Swept box of `box` moving at constant `velocity` over [t0, t1]: at time t it occupies
/// box.translated(velocity * t). Exact (the union of the positions is a prism whose bounding
/// box is the bounding box of the two end boxes).
template <typename T, unsigned DIM>
AlignedBox<T, DIM> swept_box_constant_velocity(const AlignedBox<T, DIM>& box,
                                               const detail::NonDeducedT<VectorDIM<T, DIM>>& velocity,
                                               detail::NonDeducedT<T> t0, detail::NonDeducedT<T> t1) {
  const VectorDIM<T, DIM> d0 = velocity * t0, d1 = velocity * t1;
  return AlignedBox<T, DIM>(box.min + d0.cwiseMin(d1), box.max + d0.cwiseMax(d1));
}

extern template AlignedBox<double, 3> swept_box<double, 3>(const AlignedBox<double, 3>&, const VectorDIM<double, 3>&,
                                                          const VectorDIM<double, 3>&);
extern template AlignedBox<double, 2> swept_box<double, 2>(const AlignedBox<double, 2>&, const VectorDIM<double, 2>&,
                                                          const VectorDIM<double, 2>&);
extern template AlignedBox<double, 3> swept_box<double, 3>(const AlignedBox<double, 3>&,
                                                          const BezierCurve<double, 3>&);
extern template AlignedBox<double, 2> swept_box<double, 2>(const AlignedBox<double, 2>&,
                                                          const BezierCurve<double, 2>&);
extern template AlignedBox<double, 3> swept_box<double, 3>(const AlignedBox<double, 3>&,
                                                          const BezierCurve<double, 3>&, double, double);
extern template AlignedBox<double, 2> swept_box<double, 2>(const AlignedBox<double, 2>&,
                                                          const BezierCurve<double, 2>&, double, double);
extern template AlignedBox<double, 3> swept_box<double, 3>(const AlignedBox<double, 3>&,
                                                          const PiecewiseCurve<double, 3>&, double, double);
extern template AlignedBox<double, 2> swept_box<double, 2>(const AlignedBox<double, 2>&,
                                                          const PiecewiseCurve<double, 2>&, double, double);
extern template AlignedBox<double, 3> swept_box_constant_velocity<double, 3>(const AlignedBox<double, 3>&,
                                                                            const VectorDIM<double, 3>&, double,
                                                                            double);
extern template AlignedBox<double, 2> swept_box_constant_velocity<double, 2>(const AlignedBox<double, 2>&,
                                                                            const VectorDIM<double, 2>&, double,
                                                                            double);

}  // namespace mrnav
