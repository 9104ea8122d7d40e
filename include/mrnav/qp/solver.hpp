// Abstract QP backend: call sites hold a Solver& so that backends can be swapped and measured
// against each other on the same problems (DESIGN.md §6.4).
#pragma once

#include "mrnav/core/scratch.hpp"
#include "mrnav/qp/problem.hpp"

namespace mrnav::qp {

/// A QP backend. Not thread-safe: an instance owns its scratch buffers, so use one per thread
/// (per robot). Nothing throws inside solve(); the outcome is Result::status.
class Solver {
 public:
  virtual ~Solver() = default;

  /// Solve p. Returns a new Result (allocates its x); see solve_into() for the allocation-free
  /// form.
  virtual Result solve(const Problem& p, const Options& o = {}) = 0;

  /// Same as solve(), writing into `out`, whose x is reused when it has the right size, so a
  /// backend that allocates nothing itself (DualActiveSetSolver) allocates nothing at all after
  /// warm-up. The default implementation is `out = solve(p, o)`.
  virtual void solve_into(const Problem& p, const Options& o, Result& out) { out = solve(p, o); }

  /// Short backend name for logs and benchmarks ("nlopt_slsqp", "dual_active_set").
  virtual const char* name() const = 0;

  /// Frees the working buffers sized by a problem's rows whose capacity is above the cap
  /// (core/scratch.hpp); caches that later solves reuse stay. The default holds none.
  virtual void release_scratch(ScratchRelease& /*r*/) {}
};

}  // namespace mrnav::qp
