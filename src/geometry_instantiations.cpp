// Explicit instantiations of the geometry layer (separator, SVM oracle, swept boxes) for double in
// 3-D and 2-D, matching the extern template declarations at the end of each header.
#include "mrnav/geometry/separator.hpp"
#include "mrnav/geometry/svm.hpp"
#include "mrnav/geometry/swept_box.hpp"

namespace mrnav {

template struct BoxClosestPoints<double, 3>;
template struct BoxClosestPoints<double, 2>;
template struct Separator<double, 3>;
template struct Separator<double, 2>;
template BoxClosestPoints<double, 3> closest_points<double, 3>(const AlignedBox<double, 3>&,
                                                               const AlignedBox<double, 3>&);
template BoxClosestPoints<double, 2> closest_points<double, 2>(const AlignedBox<double, 2>&,
                                                               const AlignedBox<double, 2>&);
template std::optional<Separator<double, 3>> separating_hyperplane_with_margin<double, 3>(
    const AlignedBox<double, 3>&, const AlignedBox<double, 3>&, double);
template std::optional<Separator<double, 2>> separating_hyperplane_with_margin<double, 2>(
    const AlignedBox<double, 2>&, const AlignedBox<double, 2>&, double);
template std::optional<Hyperplane<double, 3>> separating_hyperplane<double, 3>(const AlignedBox<double, 3>&,
                                                                               const AlignedBox<double, 3>&, double);
template std::optional<Hyperplane<double, 2>> separating_hyperplane<double, 2>(const AlignedBox<double, 2>&,
                                                                               const AlignedBox<double, 2>&, double);

template struct SvmResult<double, 3>;
template struct SvmResult<double, 2>;
template PointSet<double, 3> box_corners<double, 3>(const AlignedBox<double, 3>&);
template PointSet<double, 2> box_corners<double, 2>(const AlignedBox<double, 2>&);
template std::optional<SvmResult<double, 3>> hard_margin_svm<double, 3>(const PointSet<double, 3>&,
                                                                       const PointSet<double, 3>&);
template std::optional<SvmResult<double, 2>> hard_margin_svm<double, 2>(const PointSet<double, 2>&,
                                                                       const PointSet<double, 2>&);
template std::optional<SvmResult<double, 3>> hard_margin_svm_by_enumeration<double, 3>(const PointSet<double, 3>&,
                                                                                      const PointSet<double, 3>&);
template std::optional<SvmResult<double, 2>> hard_margin_svm_by_enumeration<double, 2>(const PointSet<double, 2>&,
                                                                                      const PointSet<double, 2>&);
template std::optional<SvmResult<double, 3>> hard_margin_svm<double, 3>(const AlignedBox<double, 3>&,
                                                                       const AlignedBox<double, 3>&);
template std::optional<SvmResult<double, 2>> hard_margin_svm<double, 2>(const AlignedBox<double, 2>&,
                                                                       const AlignedBox<double, 2>&);

template AlignedBox<double, 3> swept_box<double, 3>(const AlignedBox<double, 3>&, const VectorDIM<double, 3>&,
                                                   const VectorDIM<double, 3>&);
template AlignedBox<double, 2> swept_box<double, 2>(const AlignedBox<double, 2>&, const VectorDIM<double, 2>&,
                                                   const VectorDIM<double, 2>&);
template AlignedBox<double, 3> swept_box<double, 3>(const AlignedBox<double, 3>&, const BezierCurve<double, 3>&);
template AlignedBox<double, 2> swept_box<double, 2>(const AlignedBox<double, 2>&, const BezierCurve<double, 2>&);
template AlignedBox<double, 3> swept_box<double, 3>(const AlignedBox<double, 3>&, const BezierCurve<double, 3>&,
                                                   double, double);
template AlignedBox<double, 2> swept_box<double, 2>(const AlignedBox<double, 2>&, const BezierCurve<double, 2>&,
                                                   double, double);
template AlignedBox<double, 3> swept_box<double, 3>(const AlignedBox<double, 3>&, const PiecewiseCurve<double, 3>&,
                                                   double, double);
template AlignedBox<double, 2> swept_box<double, 2>(const AlignedBox<double, 2>&, const PiecewiseCurve<double, 2>&,
                                                   double, double);
template AlignedBox<double, 3> swept_box_constant_velocity<double, 3>(const AlignedBox<double, 3>&,
                                                                     const VectorDIM<double, 3>&, double, double);
template AlignedBox<double, 2> swept_box_constant_velocity<double, 2>(const AlignedBox<double, 2>&,
                                                                     const VectorDIM<double, 2>&, double, double);

}  // namespace mrnav
