// Safety barrier of Wang, Ames & Egerstedt (T-RO 33(3), 2017) for double integrators, on the
// Minkowski-sum box distance (DESIGN §6.3, research/sbc-controller-motor.md §1.2–1.6):
//   h = sqrt(2 α (d − D_s)) + ḋ,   ḋ = nᵀΔv,   n = ∇d,
//   ḣ = α ḋ / sqrt(2 α (d − D_s)) + nᵀΔu + κ,   κ = (|Δv_S|² − ḋ²) / d >= 0 (S: axes outside the box)
// and the row of the condition ḣ >= −γ h³ with the conservative κ = 0:
//   −nᵀΔu <= γ h³ + α ḋ / sqrt(2 α (d − D_s)).
#pragma once

#include <cmath>
#include <limits>

#include "mrnav/core/box.hpp"
#include "mrnav/core/types.hpp"

namespace mrnav::sh {

/// The barrier of one pair: ego centre against the other agent's box grown by the ego's half
/// extents ("folded" box, the Minkowski sum), with the relative velocity Δv = v_ego − v_other.
template <typename T, unsigned DIM>
struct BarrierState {
  bool defined = false;  ///< d > D_s: the square root exists (otherwise the other fields but h are set)
  T distance = T(0);     ///< d, signed distance of the ego centre to the folded box [m]
  VectorDIM<T, DIM> normal = VectorDIM<T, DIM>::Zero();  ///< n = ∇d, unit
  T distance_rate = T(0);  ///< ḋ = nᵀΔv [m/s]
  T root = T(0);           ///< sqrt(2 α (d − D_s)) [m/s] (0 when undefined)
  T h = T(0);              ///< root + ḋ [m/s] (NaN when undefined)
};

/// Signed distance and gradient of a point at `offset` from the centre of a box with the given
/// half extents (same values as point_box_distance, without forming the box).
template <typename T, unsigned DIM>
T centred_box_distance(const VectorDIM<T, DIM>& offset, const VectorDIM<T, DIM>& half_extents,
                       VectorDIM<T, DIM>& gradient) {
  T sq = T(0), inside = -std::numeric_limits<T>::infinity(), last = T(0);
  unsigned face = 0, outside = 0;
  for (unsigned k = 0; k < DIM; ++k) {
    const T q = std::abs(offset[k]) - half_extents[k];
    if (q > T(0)) {
      ++outside;
      face = k;
      last = q;
      gradient[k] = offset[k] >= T(0) ? q : -q;
      sq += q * q;
    } else {
      gradient[k] = T(0);
      if (q > inside && outside == 0) {
        inside = q;
        face = k;
      }
    }
  }
  if (outside == 1) {  // face region: no square root needed
    gradient[face] = offset[face] >= T(0) ? T(1) : T(-1);
    return last;
  }
  if (outside > 1) {
    const T d = std::sqrt(sq);
    gradient /= d;
    return d;
  }
  gradient[face] = offset[face] >= T(0) ? T(1) : T(-1);
  return inside;
}

/// Evaluates the barrier for the ego centre at `offset` from the centre of the folded box with
/// `half_extents`. `alpha` is the braking capability of the pair (α_i + α_j for cooperating
/// teammates, the ego's effective α for obstacles) [m/s²], `safety_distance` is D_s [m].
template <typename T, unsigned DIM>
BarrierState<T, DIM> evaluate_barrier_centred(const VectorDIM<T, DIM>& offset, const VectorDIM<T, DIM>& half_extents,
                                              const VectorDIM<T, DIM>& relative_velocity, T alpha,
                                              T safety_distance) {
  BarrierState<T, DIM> s;
  s.distance = centred_box_distance<T, DIM>(offset, half_extents, s.normal);
  s.distance_rate = s.normal.dot(relative_velocity);
  const T gap = s.distance - safety_distance;
  if (gap > T(0) && alpha > T(0)) {
    s.defined = true;
    s.root = std::sqrt(T(2) * alpha * gap);
    s.h = s.root + s.distance_rate;
  } else {
    s.h = std::numeric_limits<T>::quiet_NaN();
  }
  return s;
}

/// Evaluates the barrier for the ego centre `position` against a folded box (see above).
template <typename T, unsigned DIM>
BarrierState<T, DIM> evaluate_barrier(const VectorDIM<T, DIM>& position, const AlignedBox<T, DIM>& folded,
                                      const VectorDIM<T, DIM>& relative_velocity, T alpha,
                                      T safety_distance) {
  BarrierState<T, DIM> s;
  const DistanceResult<T, DIM> dr = point_box_distance<T, DIM>(position, folded);
  s.distance = dr.distance;
  s.normal = dr.gradient;
  s.distance_rate = s.normal.dot(relative_velocity);
  const T gap = s.distance - safety_distance;
  if (gap > T(0) && alpha > T(0)) {
    s.defined = true;
    s.root = std::sqrt(T(2) * alpha * gap);
    s.h = s.root + s.distance_rate;
  } else {
    s.h = std::numeric_limits<T>::quiet_NaN();
  }
  return s;
}

/// Right-hand side b of the full pair row −nᵀΔu <= b (κ = 0, conservative). Needs s.defined.
template <typename T, unsigned DIM>
T barrier_row_rhs(const BarrierState<T, DIM>& s, T alpha, T gamma) {
  return gamma * s.h * s.h * s.h + alpha * s.distance_rate / s.root;
}

/// κ = (|Δv_S|² − ḋ²)/d >= 0, the curvature term of d̈ dropped by the row (0 in a face region).
template <typename T, unsigned DIM>
T barrier_curvature(const BarrierState<T, DIM>& s, const VectorDIM<T, DIM>& position,
                    const AlignedBox<T, DIM>& folded, const VectorDIM<T, DIM>& relative_velocity) {
  if (!(s.distance > T(0))) return T(0);
  const VectorDIM<T, DIM> q = (position - folded.center()).cwiseAbs() - folded.half_extents();
  T vs2 = T(0);
  for (unsigned k = 0; k < DIM; ++k)
    if (q[k] > T(0)) vs2 += relative_velocity[k] * relative_velocity[k];
  return (vs2 - s.distance_rate * s.distance_rate) / s.distance;
}

/// Exact time derivative ḣ for the relative acceleration Δu (κ included). Needs s.defined and
/// the folded box moving with velocity v_other (so that Δv is the rate of position − centre).
template <typename T, unsigned DIM>
T barrier_rate(const BarrierState<T, DIM>& s, const VectorDIM<T, DIM>& position,
               const AlignedBox<T, DIM>& folded, const VectorDIM<T, DIM>& relative_velocity,
               const VectorDIM<T, DIM>& relative_acceleration, T alpha) {
  return alpha * s.distance_rate / s.root + s.normal.dot(relative_acceleration) +
         barrier_curvature<T, DIM>(s, position, folded, relative_velocity);
}

}  // namespace mrnav::sh
