// Explicit instantiations of the templated core for double in 3-D and 2-D (matching the
// extern template declarations at the end of each header).
#include "mrnav/mrnav.hpp"

namespace mrnav {
template struct AlignedBox<double, 3>;
template struct AlignedBox<double, 2>;
template struct Hyperplane<double, 3>;
template struct Hyperplane<double, 2>;
template class BezierCurve<double, 3>;
template class BezierCurve<double, 2>;
template class PiecewiseCurve<double, 3>;
template class PiecewiseCurve<double, 2>;
}  // namespace mrnav
