// SH's escape from a conflict of obstacle rows (docs/safety-filter.md, "Pinches"): every direction
// of the cube {−1, 0, 1}^DIM but its centre is rolled forward against every row's box, each moving
// at its velocity, and the workspace, with the vehicle's acceleration lagging the command; the
// first direction that gets clear wins, else the one that keeps the largest clearance.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <vector>

#include "mrnav/core/box.hpp"
#include "mrnav/core/types.hpp"

namespace mrnav::sh {

/// A box the escape rolls out against: its centre, its velocity (constant over the roll-out) and
/// its half extents grown by the ego's, so that the ego is reduced to its centre.
template <typename T, unsigned DIM>
struct MovingBox {
  VectorDIM<T, DIM> centre = VectorDIM<T, DIM>::Zero();        ///< [m]
  VectorDIM<T, DIM> velocity = VectorDIM<T, DIM>::Zero();      ///< [m/s]
  VectorDIM<T, DIM> half_extents = VectorDIM<T, DIM>::Zero();  ///< [m], grown by the ego's
};

/// Chooses an escape direction among the 3^DIM − 1 sign patterns d ∈ {−1, 0, 1}^DIM \ {0}: the
/// face directions are the axis-aligned ways out, the edge and corner directions the diagonal
/// ones. Under the per-axis bound |u_k| <= α these are the accelerations at full α on the axes
/// with d_k ≠ 0 and braking on the rest, the extreme points of the admissible cube and the middles
/// of its faces and edges. Owns its scratch (nothing is allocated once reserve() has seen the
/// largest box count); one per filter, not thread-safe.
///
/// The roll-out of d lasts kHorizonS and is sampled kSamples times. Along each axis the ego's
/// command accelerates at d_k·α up to v_max (brakes to rest where d_k = 0) and is never faster
/// towards a workspace face than braking at α stops it D_s short of that face, as the face's row
/// does in the closed loop; so the axes roll out separately, and 3·DIM axis roll-outs make every
/// candidate. Its clearance at a sample is the smallest signed distance of the ego's centre to any
/// box at that time, or of the ego's box to the workspace, capped at kClearanceCapM.
///
/// The vehicle's acceleration a_k follows the command u_k with a first-order lag of time constant
/// τ_k (Limits::response_s), starting from the acceleration it has now (Ego::acceleration). Then
/// the lead state p̃ = p + τv, ṽ = v + τa is a double integrator of the command (dp̃/dt = ṽ,
/// dṽ/dt = u), and the rule above commands it as it would an ego that answered at once; the ego
/// itself, p = p̃ − τṽ + τ²a, trails it. With τ = 0 the two are one.
///
/// The rule. A candidate *gets clear* when its clearance is at least D_s from some sample to the
/// end of the roll-out and never falls, on the way, more than kDipM below the smaller of D_s and
/// the clearance now. Among those that get clear, the first to reach D_s for good wins (ties: the
/// larger smallest clearance, then the lower index); when none gets clear, the largest smallest
/// clearance. The previous call's candidate is kept while it gets clear, or while no candidate
/// gets clear and it is at most kHysteresisM less clear than the best: turning back spends the
/// speed already gained, and alternating leaves the robot where it was.
template <typename T, unsigned DIM>
class EscapeSearch {
 public:
  using Vector = VectorDIM<T, DIM>;
  using Box = AlignedBox<T, DIM>;

  static constexpr int kCandidates = [] {
    int n = 1;
    for (unsigned k = 0; k < DIM; ++k) n *= 3;
    return n - 1;
  }();                                       ///< 26 in 3-D, 8 in 2-D
  static constexpr int kSamples = 40;        ///< samples of a roll-out (every 25 ms)
  static constexpr double kHorizonS = 1.0;   ///< [s]: at α = 3 m/s² the ego covers 1.5 m from rest
  static constexpr double kClearanceCapM = 0.5;  ///< [m]: more clearance than this counts as this
  static constexpr double kDipM = 0.01;      ///< [m]: the dip a candidate that gets clear may have on the way
  static constexpr double kHysteresisM = 0.05;   ///< [m] of clearance

  /// The ego at the start of the roll-out.
  struct Ego {
    Vector position = Vector::Zero();      ///< centre [m]
    Vector velocity = Vector::Zero();      ///< [m/s]
    Vector half_extents = Vector::Zero();  ///< [m], >= 0
    Box workspace = Box::empty();          ///< where the ego's box stays (empty: nowhere in particular)
    Vector acceleration = Vector::Zero();  ///< what the vehicle realises now, gravity removed [m/s²]
  };
  struct Limits {
    T max_accel = T(3);        ///< α [m/s²], > 0
    T max_speed = T(3);        ///< v_max [m/s], >= 0
    T safety_distance = T(0);  ///< D_s [m], >= 0
    Vector response_s = Vector::Zero();  ///< τ_k, per axis: time constant of the acceleration's lag [s], >= 0 (0: at once)
  };

  void reserve(int boxes) {
    if (static_cast<int>(boxes_.capacity()) < boxes) boxes_.reserve(static_cast<std::size_t>(boxes));
  }

  /// Starts a search: rolls the ego's axes out and forgets the boxes of the previous one.
  void begin(const Ego& ego, const Limits& limits);
  /// Adds a box to roll out against; one that stays farther than the clearance cap from the
  /// region every roll-out covers is left out (it could change no clearance).
  void add_box(const MovingBox<T, DIM>& box);
  /// The chosen candidate's index; `kept` is the previous call's (< 0: none).
  int choose(int kept);
  /// Candidate `c`'s direction, components in {−1, 0, 1}.
  static Vector direction(int c);
  /// Whether candidate `c` got clear in the last choose().
  bool gets_clear(int c) const;
  /// The command of candidate `c`'s roll-out over its first step [m/s²] (what the vehicle
  /// realises lags it).
  Vector acceleration(int c) const;

 private:
  struct Score {
    T min_clearance;  // over the roll-out, capped
    int last_below;   // the last sample below D_s (−1: none)
  };
  using Signs = std::array<signed char, DIM>;
  using SignTable = std::array<Signs, kCandidates>;
  static constexpr SignTable make_signs();
  static constexpr SignTable kSigns = make_signs();
  static const Signs& signs(int c) { return kSigns[c]; }
  /// The lead state of one axis (p̃, ṽ) and the realised acceleration a.
  struct AxisState {
    T lead_p, lead_v, a;
  };
  T& axis(int n, unsigned k, int sign) { return axis_[(static_cast<std::size_t>(n) * DIM + k) * 3 + (sign + 1)]; }
  T axis(int n, unsigned k, int sign) const { return axis_[(static_cast<std::size_t>(n) * DIM + k) * 3 + (sign + 1)]; }
  T step() const { return static_cast<T>(kHorizonS) / T(kSamples); }
  T cap() const { return static_cast<T>(kClearanceCapM); }

  AxisState axis_start(unsigned k) const;
  void roll_axis(unsigned k, int sign);
  T next_velocity(unsigned k, int sign, T p, T v) const;
  T face_limited(unsigned k, T p, T v, T next) const;
  T face_clearance(unsigned k, T p) const;
  T clearance_now() const;
  void score_sample(int n);
  int best() const;

  Ego ego_;
  Limits limits_;
  std::array<T, static_cast<std::size_t>(kSamples) * DIM * 3> axis_{};  // the ego's coordinate [sample][axis][sign]
  Vector reach_lo_ = Vector::Zero(), reach_hi_ = Vector::Zero();     // the region every roll-out covers
  std::vector<MovingBox<T, DIM>> boxes_;
  Vector decay_ = Vector::Zero();  // exp(−step/τ_k): the lag's decay over one step (0 where τ_k = 0)
  std::array<Score, kCandidates> scores_{};
  T floor_ = T(0);  // a candidate that gets clear stays at least this clear
};

// ---- implementation ---------------------------------------------------------------------------

template <typename T, unsigned DIM>
constexpr typename EscapeSearch<T, DIM>::SignTable EscapeSearch<T, DIM>::make_signs() {
  // Candidates in base 3, digit k = d_k + 1, skipping the centre (every digit 1).
  SignTable table{};
  for (int c = 0; c < kCandidates; ++c) {
    int code = c < kCandidates / 2 ? c : c + 1;
    for (unsigned k = 0; k < DIM; ++k, code /= 3) table[c][k] = static_cast<signed char>(code % 3 - 1);
  }
  return table;
}

template <typename T, unsigned DIM>
typename EscapeSearch<T, DIM>::Vector EscapeSearch<T, DIM>::direction(int c) {
  const Signs s = signs(c);
  Vector d;
  for (unsigned k = 0; k < DIM; ++k) d[k] = static_cast<T>(s[k]);
  return d;
}

template <typename T, unsigned DIM>
void EscapeSearch<T, DIM>::begin(const Ego& ego, const Limits& limits) {
  ego_ = ego;
  ego_.half_extents = ego.half_extents.cwiseAbs();
  limits_ = limits;
  boxes_.clear();
  for (unsigned k = 0; k < DIM; ++k)
    decay_[k] = limits.response_s[k] > T(0) ? std::exp(-step() / limits.response_s[k]) : T(0);
  reach_lo_ = reach_hi_ = ego.position;
  for (unsigned k = 0; k < DIM; ++k)
    for (int sign = -1; sign <= 1; ++sign) {
      roll_axis(k, sign);
      for (int n = 0; n < kSamples; ++n) {
        reach_lo_[k] = std::min(reach_lo_[k], axis(n, k, sign));
        reach_hi_[k] = std::max(reach_hi_[k], axis(n, k, sign));
      }
    }
}

template <typename T, unsigned DIM>
typename EscapeSearch<T, DIM>::AxisState EscapeSearch<T, DIM>::axis_start(unsigned k) const {
  const T tau = limits_.response_s[k];
  return {ego_.position[k] + tau * ego_.velocity[k], ego_.velocity[k] + tau * ego_.acceleration[k], ego_.acceleration[k]};
}

template <typename T, unsigned DIM>
void EscapeSearch<T, DIM>::roll_axis(unsigned k, int sign) {
  // The lead state at sign·α up to v_max (without cutting a speed already above it), or braking
  // to rest; then held back by the face ahead. Trapezoidal positions, so the command, constant
  // over a step, is integrated exactly; so is the lag, a ← u + (a − u)·exp(−dt/τ).
  const T dt = step(), tau = limits_.response_s[k], beta = decay_[k];
  AxisState s = axis_start(k);
  for (int n = 0; n < kSamples; ++n) {
    const T next = next_velocity(k, sign, s.lead_p, s.lead_v);
    const T u = (next - s.lead_v) / dt;
    s.lead_p += T(0.5) * (s.lead_v + next) * dt;
    s.lead_v = next;
    s.a = u + (s.a - u) * beta;
    axis(n, k, sign) = s.lead_p - tau * s.lead_v + tau * tau * s.a;
  }
}

template <typename T, unsigned DIM>
T EscapeSearch<T, DIM>::next_velocity(unsigned k, int sign, T p, T v) const {
  const T dt = step(), a = limits_.max_accel, vmax = limits_.max_speed;
  T next;
  if (sign != 0) {
    next = v + static_cast<T>(sign) * a * dt;
    if (static_cast<T>(sign) * next > vmax) next = static_cast<T>(sign) * std::max(vmax, static_cast<T>(sign) * v);
  } else {
    next = std::abs(v) <= a * dt ? T(0) : v - (v > T(0) ? a : -a) * dt;
  }
  return face_limited(k, p, v, next);
}

template <typename T, unsigned DIM>
typename EscapeSearch<T, DIM>::Vector EscapeSearch<T, DIM>::acceleration(int c) const {
  const Signs& s = signs(c);
  Vector u;
  for (unsigned k = 0; k < DIM; ++k) {
    const AxisState a = axis_start(k);
    u[k] = (next_velocity(k, s[k], a.lead_p, a.lead_v) - a.lead_v) / step();
  }
  return u;
}

template <typename T, unsigned DIM>
T EscapeSearch<T, DIM>::face_limited(unsigned k, T p, T v, T next) const {
  // Towards a face, no faster at the end of the step than braking at α stops the ego D_s short
  // of it (1 mm more, against rounding), the step's own travel counted (trapezoidal: the speed
  // w' solves w'² + α·dt·w' = 2α·room); slowing down to that speed takes at most α too.
  if (ego_.workspace.is_empty() || next == T(0)) return next;
  const T a = limits_.max_accel, dt = step(), keep = limits_.safety_distance + T(1e-3);
  const T toward = next < T(0) ? T(-1) : T(1);
  const T face = toward < T(0) ? ego_.workspace.min[k] + ego_.half_extents[k] + keep
                               : ego_.workspace.max[k] - ego_.half_extents[k] - keep;
  const T room = toward * (face - p) - T(0.5) * toward * v * dt;
  const T limit = room > T(0) ? T(0.5) * (-a * dt + std::sqrt(a * a * dt * dt + T(8) * a * room)) : T(0);
  if (toward * next <= limit) return next;
  return toward * std::max(limit, toward * v - a * dt);
}

template <typename T, unsigned DIM>
void EscapeSearch<T, DIM>::add_box(const MovingBox<T, DIM>& box) {
  // The distance is at least the gap on any one axis, so a box whose path over the horizon keeps
  // a gap of the cap on some axis to the region every roll-out covers cannot matter.
  const T horizon = static_cast<T>(kHorizonS);
  for (unsigned k = 0; k < DIM; ++k) {
    const T end = box.centre[k] + box.velocity[k] * horizon;
    const T lo = std::min(box.centre[k], end) - box.half_extents[k];
    const T hi = std::max(box.centre[k], end) + box.half_extents[k];
    if (lo - reach_hi_[k] >= cap() || reach_lo_[k] - hi >= cap()) return;
  }
  boxes_.push_back(box);
}

template <typename T, unsigned DIM>
T EscapeSearch<T, DIM>::face_clearance(unsigned k, T p) const {
  if (ego_.workspace.is_empty()) return std::numeric_limits<T>::infinity();
  return std::min(p - (ego_.workspace.min[k] + ego_.half_extents[k]), (ego_.workspace.max[k] - ego_.half_extents[k]) - p);
}

/// The signed distance of a point to a box from its per-axis excesses q_k = |offset_k| − half_k
/// (outside: the norm of the positive ones; inside: the largest), capped at `cap`.
template <typename T, std::size_t DIM>
T capped_box_distance(const std::array<T, DIM>& q, T cap) {
  T sq = T(0), inside = -std::numeric_limits<T>::infinity();
  bool outside = false;
  for (std::size_t k = 0; k < DIM; ++k) {
    if (q[k] > T(0)) {
      if (q[k] >= cap) return cap;
      sq += q[k] * q[k];
      outside = true;
    } else {
      inside = std::max(inside, q[k]);
    }
  }
  if (!outside) return inside;
  return sq >= cap * cap ? cap : std::sqrt(sq);
}

template <typename T, unsigned DIM>
T EscapeSearch<T, DIM>::clearance_now() const {
  T c = cap();
  for (unsigned k = 0; k < DIM; ++k) c = std::min(c, face_clearance(k, ego_.position[k]));
  for (const MovingBox<T, DIM>& b : boxes_) {
    std::array<T, DIM> q;
    for (unsigned k = 0; k < DIM; ++k) q[k] = std::abs(ego_.position[k] - b.centre[k]) - b.half_extents[k];
    c = std::min(c, capped_box_distance<T, DIM>(q, cap()));
  }
  return c;
}

template <typename T, unsigned DIM>
void EscapeSearch<T, DIM>::score_sample(int n) {
  // Each box's per-axis excess for the three axis roll-outs, then every candidate from them.
  const T t = step() * static_cast<T>(n + 1);
  std::array<T, kCandidates> clearance;
  for (int c = 0; c < kCandidates; ++c) {
    const Signs s = signs(c);
    T v = cap();
    for (unsigned k = 0; k < DIM; ++k) v = std::min(v, face_clearance(k, axis(n, k, s[k])));
    clearance[c] = v;
  }
  for (const MovingBox<T, DIM>& b : boxes_) {
    std::array<std::array<T, 3>, DIM> q;
    for (unsigned k = 0; k < DIM; ++k) {
      const T centre = b.centre[k] + b.velocity[k] * t;
      for (int sign = -1; sign <= 1; ++sign) q[k][sign + 1] = std::abs(axis(n, k, sign) - centre) - b.half_extents[k];
    }
    for (int c = 0; c < kCandidates; ++c) {
      const Signs s = signs(c);
      std::array<T, DIM> qc;
      for (unsigned k = 0; k < DIM; ++k) qc[k] = q[k][s[k] + 1];
      clearance[c] = std::min(clearance[c], capped_box_distance<T, DIM>(qc, cap()));
    }
  }
  for (int c = 0; c < kCandidates; ++c) {
    scores_[c].min_clearance = std::min(scores_[c].min_clearance, clearance[c]);
    if (clearance[c] < limits_.safety_distance) scores_[c].last_below = n;
  }
}

template <typename T, unsigned DIM>
bool EscapeSearch<T, DIM>::gets_clear(int c) const {
  return scores_[c].last_below < kSamples - 1 && scores_[c].min_clearance >= floor_;
}

template <typename T, unsigned DIM>
int EscapeSearch<T, DIM>::best() const {
  // The first to reach D_s for good among those that get clear, else the clearest; ties to the
  // larger smallest clearance, then to the lower index.
  int best = 0;
  for (int c = 1; c < kCandidates; ++c) {
    const Score &s = scores_[c], &b = scores_[best];
    const bool clear = gets_clear(c), best_clear = gets_clear(best);
    if (clear != best_clear) {
      if (clear) best = c;
      continue;
    }
    if (clear && s.last_below != b.last_below) {
      if (s.last_below < b.last_below) best = c;
      continue;
    }
    if (s.min_clearance > b.min_clearance) best = c;
  }
  return best;
}

template <typename T, unsigned DIM>
int EscapeSearch<T, DIM>::choose(int kept) {
  floor_ = std::min(clearance_now(), limits_.safety_distance) - static_cast<T>(kDipM);
  for (Score& s : scores_) s = Score{cap(), -1};
  for (int n = 0; n < kSamples; ++n) score_sample(n);
  const int b = best();
  if (kept >= 0 && kept < kCandidates &&
      (gets_clear(kept) ||
       (!gets_clear(b) && scores_[kept].min_clearance >= scores_[b].min_clearance - static_cast<T>(kHysteresisM))))
    return kept;
  return b;
}

extern template class EscapeSearch<double, 3>;
extern template class EscapeSearch<double, 2>;

}  // namespace mrnav::sh
