// Explicit instantiations of the behaviour models (mrnav/mh/behavior_models.hpp) for double in
// 3-D and 2-D.
#include "mrnav/mh/behavior_models.hpp"

namespace mrnav::mh {
template struct MovementModel<double, 3>;
template struct MovementModel<double, 2>;
template struct InteractionModel<double, 3>;
template struct InteractionModel<double, 2>;
template struct BehaviorModel<double, 3>;
template struct BehaviorModel<double, 2>;
}  // namespace mrnav::mh
