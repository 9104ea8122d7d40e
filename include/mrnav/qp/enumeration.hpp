// Exact QP oracle for tiny problems by enumeration of active sets (KKT conditions); the test
// reference of the fast backends (DESIGN.md §6.4). Not for use in the loop.
#pragma once

#include "mrnav/qp/problem.hpp"

namespace mrnav::qp {

/// Largest n, and largest number of candidate active sets, solve_by_enumeration() accepts;
/// larger problems give Status::InvalidInput.
constexpr int kEnumerationMaxVariables = 8;
constexpr double kEnumerationMaxSubsets = 2e6;

/// Solves p by trying every set S of inequality rows (with |S| <= n - rank(A_eq)) as active:
/// solve the KKT system of "equalities and S hold with equality", keep points that are primal
/// feasible (violation <= violation_threshold) with multipliers >= 0, return the one with the
/// lowest objective. With H PD on null(A_eq) a feasible QP has such a point (its optimum), so
/// Infeasible means no subset gave a feasible point. Numerical: feasible KKT points exist but
/// none with non-negative multipliers (should not happen). Result::iterations = subsets solved.
/// Cost: sum_{k <= n} C(m, k) tiny dense LU solves on fixed-capacity matrices (1,471 for
/// n = 4, m = 14; 16,262 for n = 3 with 40 rows and 6 bounds).
Result solve_by_enumeration(const Problem& p, const Options& o = {});

}  // namespace mrnav::qp
