// Explicit instantiations of the DSHT computation, evaluator and protocol agent for double in
// 3-D and 2-D (matching the extern template declarations in dsht.hpp and dsht_agent.hpp).
#include "mrnav/mh/dsht.hpp"
#include "mrnav/mh/dsht_agent.hpp"

namespace mrnav::mh {
template struct Dsht<double, 3>;
template struct Dsht<double, 2>;
template DshtBuild compute_dsht<double, 3>(const TimedTrajectory<double, 3>&, const VectorDIM<double, 3>&,
                                           const TimedTrajectory<double, 3>&, const VectorDIM<double, 3>&,
                                           const DshtParams&, Dsht<double, 3>&, WindowSweeps<double, 3>*,
                                           WindowSweeps<double, 3>*);
template DshtBuild compute_dsht<double, 2>(const TimedTrajectory<double, 2>&, const VectorDIM<double, 2>&,
                                           const TimedTrajectory<double, 2>&, const VectorDIM<double, 2>&,
                                           const DshtParams&, Dsht<double, 2>&, WindowSweeps<double, 2>*,
                                           WindowSweeps<double, 2>*);
template bool trajectory_satisfies<double, 3>(const Dsht<double, 3>&, const TimedTrajectory<double, 3>&,
                                              const VectorDIM<double, 3>&, TimeNs, double,
                                              SatisfactionScratch<double, 3>&);
template bool trajectory_satisfies<double, 2>(const Dsht<double, 2>&, const TimedTrajectory<double, 2>&,
                                              const VectorDIM<double, 2>&, TimeNs, double,
                                              SatisfactionScratch<double, 2>&);
template class DshtEvaluator<double, 3>;
template class DshtEvaluator<double, 2>;
template class DshtStore<double, 3>;
template class DshtStore<double, 2>;
template class DshtAgent<double, 3>;
template class DshtAgent<double, 2>;
}  // namespace mrnav::mh
