// Reference-counted dInitODE2 / dCloseODE (ODE 0.16 segfaults in dWorldStep without dInitODE2).
#include "mrnav/sim/ode_library.hpp"

#include <mutex>
#include <stdexcept>

#include <ode/ode.h>

namespace mrnav::sim {
namespace {

std::mutex& ode_mutex() {
  static std::mutex m;
  return m;
}
int g_references = 0;  // guarded by ode_mutex()

void acquire() {
  std::lock_guard<std::mutex> lock(ode_mutex());
  if (g_references == 0 && dInitODE2(0) == 0) {
    throw std::runtime_error("OdeLibrary: dInitODE2 failed");
  }
  ++g_references;
  if (dAllocateODEDataForThread(dAllocateMaskAll) == 0) {
    if (--g_references == 0) dCloseODE();
    throw std::runtime_error("OdeLibrary: dAllocateODEDataForThread failed");
  }
}

}  // namespace

OdeLibrary::OdeLibrary() { acquire(); }

OdeLibrary::OdeLibrary(const OdeLibrary&) { acquire(); }

OdeLibrary::~OdeLibrary() {
  std::lock_guard<std::mutex> lock(ode_mutex());
  if (--g_references == 0) dCloseODE();
}

int OdeLibrary::reference_count() {
  std::lock_guard<std::mutex> lock(ode_mutex());
  return g_references;
}

}  // namespace mrnav::sim
