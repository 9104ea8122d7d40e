// Seeded QP instances for the QP tests and benchmarks: the SH-like 3-variable halfspace QP, a
// Bézier spline QP shaped like the MH one (research/dependencies.md §5), and random dense
// feasible problems. Test and benchmark support; not used in the loop.
#pragma once

#include "mrnav/core/rng.hpp"
#include "mrnav/qp/problem.hpp"

namespace mrnav::qp {

/// min |u - u_des|² over u in R³ s.t. `halfspaces` random rows aᵀu <= b (unit a) and
/// |u_k| <= bound, feasible by construction (a random point well inside satisfies every row),
/// with u_des drawn so that typically 2-3 rows are active.
Problem halfspace_problem(Rng& rng, int halfspaces = 40, double bound = 8.0);

struct SplineProblemSpec {
  int pieces = 8;               ///< Bézier pieces, >= 1
  int control_points = 6;       ///< per piece (degree + 1), >= 4
  double piece_duration_s = 1;  ///< duration of each piece [s], > 0
  double jerk_weight = 1;       ///< weight of the integrated squared jerk, > 0
  double accel_weight = 1e-3;   ///< weight of the integrated squared acceleration, >= 0
  double max_speed_mps = 3;     ///< bound on every velocity control point [m/s] (raised if the
                                ///< built-in feasible point needs more), > 0
  int halfspaces_per_piece = 2; ///< random obstacle rows per piece, on all its control points
};

/// 3-D piecewise Bézier QP: ∫jerk² + w ∫acc², start position and velocity, end position, C0/C1
/// continuity as equalities (51 for 8 pieces); an oriented corridor box and obstacle halfspaces
/// per piece on every control point and |velocity control points| <= max speed as rows
/// (624 for the defaults, n = 144). Feasible by construction (the rows are built around a
/// feasible curve).
Problem spline_problem(Rng& rng, const SplineProblemSpec& spec = {});

/// Random dense strictly convex QP with m_eq equalities and m_in rows, feasible by construction
/// (rows built around a random point x0 with random slack), optional finite box bounds around
/// x0. If psd_hessian, H is singular with rank n - m_eq/2: PSD, and PD on null(A_eq) almost
/// surely (its null space is generic and smaller than A_eq's row space).
Problem random_feasible_problem(Rng& rng, int n, int m_eq, int m_in, bool with_bounds,
                                bool psd_hessian = false);

}  // namespace mrnav::qp
