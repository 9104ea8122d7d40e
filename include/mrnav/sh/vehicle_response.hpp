// What the vehicle does with an acceleration command held over a short step, for SH's escape
// roll-outs (docs/safety-filter.md, "Pinches"): in 3-D a quadrotor whose thrust axis tilts through
// its attitude loop and whose thrust follows its motors; in 2-D a linear lag per axis.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>

#include "mrnav/core/types.hpp"

namespace mrnav::sh {

/// x following a target r as τ₂ẍ + τẋ + x = r, advanced exactly over a fixed step with r held
/// (τ₂ = 0: first order; τ = τ₂ = 0: x = r at once).
template <typename T>
struct SecondOrderLag {
  T xx = T(0), xr = T(0), rx = T(0), rr = T(0);  // the transition of (x − r, ẋ) over the step

  static SecondOrderLag over(T tau, T tau2, T h) {
    SecondOrderLag l;
    if (tau2 > T(0)) {
      // exp(A h) for A = [[0, 1], [−1/τ₂, −τ/τ₂]] is e^{sh} (c·I + S·(A − s·I)) with s = −τ/(2τ₂),
      // q² = s² − 1/τ₂, c the cosine of qh and S its sine over q (hyperbolic when q² > 0).
      const T s = -tau / (T(2) * tau2), q2 = s * s - T(1) / tau2;
      T c = T(1), sine = h;
      if (q2 > T(0)) {
        const T q = std::sqrt(q2);
        c = std::cosh(q * h), sine = std::sinh(q * h) / q;
      } else if (q2 < T(0)) {
        const T q = std::sqrt(-q2);
        c = std::cos(q * h), sine = std::sin(q * h) / q;
      }
      const T e = std::exp(s * h);
      l.xx = e * (c - s * sine);
      l.xr = e * sine;
      l.rx = -e * sine / tau2;
      l.rr = e * (c + s * sine);
    } else if (tau > T(0)) {
      l.xx = std::exp(-h / tau);
      l.rx = -l.xx / tau;
    }
    return l;
  }
  void advance(T& x, T& rate, T r) const {
    const T e = x - r;
    x = r + xx * e + xr * rate;
    rate = rx * e + rr * rate;
  }
};

/// The vehicle of a roll-out, stepped with the command held over each step.
///
/// In 3-D, a quadrotor: its thrust axis b tilts towards the commanded specific force f = u + g·e_z
/// as τ₂b̈ + τḃ + b = f/|f| per horizontal component (the closed attitude loop J θ̈ = k_R(θ_d − θ)
/// − k_Ω θ̇ to first order in the angle, so τ = k_Ω/k_R and τ₂ = J/k_R), its specific thrust
/// follows f·b (the Lee controller's projection on the current axis) with the motors' time
/// constant τ_z, and it accelerates at thrust·b − g·e_z. The axes do not answer separately: while
/// the axis still leans the old way, a thrust raised at once (a vertical brake) pushes harder the
/// old way. In 2-D every axis's acceleration follows its command through the lag (τ_k, τ₂_k).
/// Positions and velocities are trapezoidal in the acceleration.
template <typename T, unsigned DIM>
class VehicleResponse {
 public:
  using Vector = VectorDIM<T, DIM>;
  static constexpr double kGravity = 9.81;  ///< [m/s²]

  struct State {
    Vector p = Vector::Zero(), v = Vector::Zero(), a = Vector::Zero();  ///< gravity removed
    /// 3-D: the thrust axis's horizontal components (z unused) and their rates; 2-D: zero, and
    /// the acceleration's rate.
    Vector tilt = Vector::Zero(), tilt_rate = Vector::Zero();
    T thrust = T(0);  ///< 3-D: specific thrust [m/s²]
  };

  /// τ_k and τ₂_k per axis (in 3-D the horizontal ones are the tilt's, τ_z the thrust's and τ₂_z
  /// unused) [s], [s²], >= 0; `step_s` > 0.
  VehicleResponse(const Vector& response_s, const Vector& response2_s2, T step_s) : step_(step_s) {
    for (unsigned k = 0; k < DIM; ++k) {
      const bool thrust = DIM == 3 && k == DIM - 1;
      lag_[k] = SecondOrderLag<T>::over(response_s[k], thrust ? T(0) : response2_s2[k], step_s);
    }
  }

  /// The state that realises acceleration `a` (gravity removed) with rate `jerk` now; in 3-D the
  /// axis turns at the horizontal jerk over the thrust (the thrust's own rate left out).
  static State start(const Vector& p, const Vector& v, const Vector& a, const Vector& jerk) {
    State s;
    s.p = p, s.v = v, s.a = a, s.tilt_rate = jerk;
    if constexpr (DIM == 3) {
      Vector f = a;
      f[2] += static_cast<T>(kGravity);
      s.thrust = f.norm();
      if (!(s.thrust > T(0))) return State{p, v, a, Vector::Zero(), Vector::Zero(), T(0)};
      s.tilt = f / s.thrust;
      s.tilt_rate = jerk / s.thrust;
      s.tilt[2] = s.tilt_rate[2] = T(0);
    }
    return s;
  }

  /// One step with command `u` held (gravity removed).
  void advance(State& s, const Vector& u) const {
    const Vector a0 = s.a, v0 = s.v;
    if constexpr (DIM == 3) {
      Vector f = u;
      f[2] += static_cast<T>(kGravity);
      const T norm = f.norm();
      for (unsigned k = 0; k < 2; ++k) lag_[k].advance(s.tilt[k], s.tilt_rate[k], norm > T(0) ? f[k] / norm : T(0));
      const T level = std::sqrt(std::max(T(0), T(1) - s.tilt[0] * s.tilt[0] - s.tilt[1] * s.tilt[1]));
      T unused = T(0);
      lag_[2].advance(s.thrust, unused, std::max(T(0), f[0] * s.tilt[0] + f[1] * s.tilt[1] + f[2] * level));
      s.a = Vector(s.thrust * s.tilt[0], s.thrust * s.tilt[1], s.thrust * level - static_cast<T>(kGravity));
    } else {
      for (unsigned k = 0; k < DIM; ++k) lag_[k].advance(s.a[k], s.tilt_rate[k], u[k]);
    }
    s.v += T(0.5) * (a0 + s.a) * step_;
    s.p += T(0.5) * (v0 + s.v) * step_;
  }

 private:
  T step_;
  std::array<SecondOrderLag<T>, DIM> lag_{};
};

}  // namespace mrnav::sh
