// The SH safety filter's running counts (one filter, one robot). Kept apart from safety_filter.hpp
// so that the run summary, which adds them up over the robots and writes them out through their
// field list, does not compile the filter.
#pragma once

#include <cstdint>

#include "mrnav/core/fields.hpp"

namespace mrnav::sh {

/// Running counts of one filter since it was made or its counters were reset.
struct SafetyFilterCounters {
  std::uint64_t calls = 0;
  std::uint64_t interventions = 0;     ///< outcome != Unchanged
  std::uint64_t infeasible = 0;        ///< hard QP not solved (infeasible, or a backend result rejected)
  std::uint64_t rejected = 0;          ///< of those: the backend said Optimal but a row or bound failed our check
  std::uint64_t softened = 0;          ///< fallback 1: teammate rows softened
  std::uint64_t braking = 0;           ///< fallback 3: braking (any reason)
  std::uint64_t least_violation = 0;   ///< fallback 2: least weighted violation of all rows
  std::uint64_t pinch_escapes = 0;     ///< of those: answered or aimed by the escape (SafetyFilterParams::pinch_escape)
  std::uint64_t recovering = 0;        ///< calls with an undefined row that a QP solved (Outcome::Recovering)
  std::uint64_t undefined = 0;         ///< calls with an undefined row (recovering or braking)
  std::uint64_t invalid_input = 0;     ///< of the braking ones: non-finite input
  double intervention_sum_mps2 = 0.0;  ///< Σ |u_safe − u_des| over the calls
  double intervention_max_mps2 = 0.0;  ///< max |u_safe − u_des|

  std::uint64_t fallbacks() const { return softened + recovering + least_violation + braking; }

  template <class V>
  void visit_fields(V& v) {
    v.field("calls", calls, "filter calls");
    v.field("interventions", interventions, "calls that changed the desired acceleration");
    v.field("infeasible", infeasible, "calls whose hard QP was infeasible");
    v.field("rejected", rejected, "of those, calls whose QP backend answered optimal but broke a row or bound");
    v.field("softened", softened, "calls answered with the teammate rows softened (the first fallback)");
    v.field("braking", braking, "calls that braked at full acceleration");
    v.field("least_violation", least_violation, "calls answered with the least-violation fallback");
    v.field("pinch_escapes", pinch_escapes, "least-violation answers given or aimed by the escape search");
    v.field("recovering", recovering, "calls with a pair closer than D_s that a QP answered");
    v.field("undefined", undefined, "calls with a pair closer than D_s (recovering or braking)");
    v.field("invalid_input", invalid_input, "of the braking calls, those with a non-finite input");
    v.field("intervention_sum_mps2", intervention_sum_mps2, "sum of |a_safe - a_des| over the calls [m/s²]");
    v.field("intervention_max_mps2", intervention_max_mps2, "largest |a_safe - a_des| [m/s²]", RunningMax{});
  }
};

}  // namespace mrnav::sh
