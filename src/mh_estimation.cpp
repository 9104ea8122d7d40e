// Explicit instantiations of the behaviour estimator (mrnav/mh/estimation.hpp) for double in 3-D
// and 2-D.
#include "mrnav/mh/estimation.hpp"

namespace mrnav::mh {
template class BehaviorEstimator<double, 3>;
template class BehaviorEstimator<double, 2>;
}  // namespace mrnav::mh
