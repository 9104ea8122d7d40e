// RAII ownership of ODE's process-wide state (research/dependencies.md §3): dInitODE2 on the first
// instance, dCloseODE when the last one goes; reference-counted, so any number may coexist.
#pragma once

namespace mrnav::sim {

/// Holds ODE initialised while at least one instance lives. Construct one (or more) before any
/// ODE object exists and keep it until they are gone; QuadrotorDynamics holds its own, so users
/// of mrnav::sim need not. Creating and destroying instances is thread-safe; the ODE objects
/// themselves are not (step each world from one thread; the constructor also prepares the calling
/// thread's ODE data with dAllocateODEDataForThread(dAllocateMaskAll)).
class OdeLibrary {
 public:
  /// @throws std::runtime_error if ODE fails to initialise.
  OdeLibrary();
  ~OdeLibrary();
  OdeLibrary(const OdeLibrary&);
  OdeLibrary& operator=(const OdeLibrary&) { return *this; }

  /// Number of live instances in this process (0 when ODE is closed).
  static int reference_count();
};

}  // namespace mrnav::sim
