// SH's escape from a conflict of obstacle rows (docs/safety-filter.md, "Pinches"): every direction
// of the cube {−1, 0, 1}^DIM but its centre, at full α or as a short step that stops, is rolled
// forward against every row's box, each moving at its velocity, and the workspace, with the
// vehicle following the command through its attitude loop and its motors; the first that gets
// clear wins, else the one that keeps the largest clearance.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <vector>

#include "mrnav/core/box.hpp"
#include "mrnav/core/types.hpp"
#include "mrnav/sh/vehicle_response.hpp"

namespace mrnav::sh {

/// A box the escape rolls out against: its centre, its velocity (constant over the roll-out) and
/// its half extents grown by the ego's, so that the ego is reduced to its centre.
template <typename T, unsigned DIM>
struct MovingBox {
  VectorDIM<T, DIM> centre = VectorDIM<T, DIM>::Zero();        ///< [m]
  VectorDIM<T, DIM> velocity = VectorDIM<T, DIM>::Zero();      ///< [m/s]
  VectorDIM<T, DIM> half_extents = VectorDIM<T, DIM>::Zero();  ///< [m], grown by the ego's
};

/// Chooses an escape among the 3^DIM − 1 sign patterns d ∈ {−1, 0, 1}^DIM \ {0}, each in
/// 1 + kSteps.size() kinds: the face directions are the axis-aligned ways out, the edge and corner
/// directions the diagonal ones. The first kind, *full*, accelerates at full α on the axes with
/// d_k ≠ 0 and brakes on the rest: under the per-axis bound |u_k| <= α, the extreme points of the
/// admissible cube and the middles of its faces and edges. A *step* of length s (kSteps) moves the
/// same way but stops s from the anchor on each axis with d_k ≠ 0 (Ego::anchor, where the escape
/// began): a full candidate runs on over the second, through the pocket between boxes that a
/// short step would stop in. Candidate c is kind c / kDirections of direction c % kDirections.
/// Owns its scratch (nothing is allocated once reserve() has seen the largest box count); one per
/// filter, not thread-safe.
///
/// The roll-out of a candidate lasts kHorizonS and is sampled kSamples times. Along each axis the
/// ego's command accelerates at d_k·α up to v_max (where d_k = 0 it brakes towards rest with time
/// constant 2τ, at most α), a step's never faster towards its end than braking at α stops it
/// there, and none faster towards a workspace face than braking at α stops it D_s short of that
/// face, as the face's row does in the closed loop. These limits are per axis, so the commands
/// are planned axis by axis: (1 + 2·(1 + kSteps.size()))·DIM command profiles make every
/// candidate. The rule commands a *lead state* p̃ = p + τv + τ₂a, ṽ = v + τa + τ₂ȧ (τ_k =
/// Limits::response_s, τ₂_k = Limits::response2_s2): for a vehicle whose acceleration follows the
/// command as τ₂ä + τȧ + a = u it is a double integrator of the command (dp̃/dt = ṽ, dṽ/dt = u),
/// so the rule plans as it would for an ego that answered at once.
///
/// What the vehicle does with each candidate's commands is then simulated (kSubsteps per sample).
/// In 3-D that is a quadrotor: its thrust axis b tilts towards the commanded specific force
/// f = u + g·e_z as τ₂b̈ + τḃ + b = f/|f| per horizontal component (the closed attitude loop
/// J θ̈ = k_R(θ_d − θ) − k_Ω θ̇, so τ = k_Ω/k_R and τ₂ = J/k_R), its thrust follows f·b (the Lee
/// controller's projection on the current axis) with the motors' time constant τ_z, and it
/// accelerates at thrust·b − g·e_z. While the axis still leans the old way, a thrust raised at
/// once (a vertical brake) pushes harder the old way: the axes do not answer separately. In 2-D
/// each axis's acceleration follows its command through the same linear lag. The roll-out starts
/// from the acceleration realised now and its rate (Ego::acceleration, Ego::jerk).
///
/// A candidate's clearance at a sample is the smallest signed distance of the ego's box to any
/// box at that time, or to the workspace, capped at kClearanceCapM. In 3-D the ego's box is the
/// one of the body tilted as simulated (as the checker tilts it): to first order a thrust axis
/// leaning by b_x widens the box by |b_x|·h_z along x and by |b_x|·h_x + |b_y|·h_y vertically.
///
/// The rule. A candidate *gets clear* when its clearance is at least D_s from some sample to the
/// end of the roll-out and never falls, on the way, more than kDipM below the smaller of D_s and
/// the clearance now. A candidate *stays out* when its smallest clearance is at least kStayOutM:
/// it touches nothing on the way, though it may stay within D_s. Candidates rank: those that get
/// clear, then those that stay out, then those that end the roll-out D_s clear (after a dip), then
/// the rest. Among those that get clear, the first to reach D_s for good wins (ties: the larger
/// smallest clearance, then the lower index); in every other rank the largest smallest clearance.
/// The previous call's candidate is kept while it gets clear, or while no candidate gets clear and
/// it ranks no lower than the best and is at most kHysteresisM less clear: turning back spends the
/// speed already gained, and alternating leaves the robot where it was.
template <typename T, unsigned DIM>
class EscapeSearch {
 public:
  using Vector = VectorDIM<T, DIM>;
  using Box = AlignedBox<T, DIM>;

  static constexpr int kDirections = [] {
    int n = 1;
    for (unsigned k = 0; k < DIM; ++k) n *= 3;
    return n - 1;
  }();                                       ///< 26 in 3-D, 8 in 2-D
  /// [m]: the steps' lengths; a gap between boxes, or a box and the ground, is a few tenths of a metre
  static constexpr std::array<double, 2> kSteps{0.25, 0.1};
  static constexpr int kKinds = 1 + static_cast<int>(kSteps.size());  ///< full, then each step
  static constexpr int kCandidates = kKinds * kDirections;            ///< 78 in 3-D, 24 in 2-D
  static constexpr int kSamples = 40;        ///< samples of a roll-out (every 25 ms)
  static constexpr double kHorizonS = 1.0;   ///< [s]: at α = 3 m/s² the ego covers 1.5 m from rest
  static constexpr double kClearanceCapM = 0.5;  ///< [m]: more clearance than this counts as this
  static constexpr double kDipM = 0.01;      ///< [m]: the dip a candidate that gets clear may have on the way
  static constexpr double kHysteresisM = 0.05;   ///< [m] of clearance
  static constexpr double kStayOutM = 0.01;  ///< [m]: the smallest clearance of a candidate that stays out
  static constexpr double kGravity = VehicleResponse<T, DIM>::kGravity;  ///< [m/s²]: the tilt's scale
  static constexpr int kSubsteps = 5;        ///< vehicle steps per sample (5 ms, a control tick)

  /// The ego at the start of the roll-out.
  struct Ego {
    Vector position = Vector::Zero();      ///< centre [m]
    Vector velocity = Vector::Zero();      ///< [m/s]
    Vector half_extents = Vector::Zero();  ///< [m], >= 0
    Box workspace = Box::empty();          ///< where the ego's box stays (empty: nowhere in particular)
    Vector acceleration = Vector::Zero();  ///< what the vehicle realises now, gravity removed [m/s²]
    /// where the steps are measured from [m] (not finite: the position)
    Vector anchor = Vector::Constant(std::numeric_limits<T>::quiet_NaN());
    Vector jerk = Vector::Zero();          ///< the realised acceleration's rate now [m/s³]
  };
  struct Limits {
    T max_accel = T(3);        ///< α [m/s²], > 0
    T max_speed = T(3);        ///< v_max [m/s], >= 0
    T safety_distance = T(0);  ///< D_s [m], >= 0
    Vector response_s = Vector::Zero();  ///< τ_k, per axis: time constant of the acceleration's lag [s], >= 0 (0: at once)
    /// τ₂_k, per axis: the lag's second-order term [s²], >= 0 (0: a first-order lag). In 3-D the
    /// horizontal axes' τ and τ₂ are the tilt's, the vertical τ the thrust's (its τ₂ is unused).
    Vector response2_s2 = Vector::Zero();
  };

  void reserve(int boxes) {
    if (static_cast<int>(boxes_.capacity()) < boxes) boxes_.reserve(static_cast<std::size_t>(boxes));
  }

  /// Starts a search: rolls the ego's axes out and forgets the boxes of the previous one.
  void begin(const Ego& ego, const Limits& limits);
  /// Adds a box to roll out against; one that stays farther than the clearance cap from the
  /// region every roll-out covers is left out (it could change no clearance below D_s).
  void add_box(const MovingBox<T, DIM>& box);
  /// The chosen candidate's index; `kept` is the previous call's (< 0: none).
  int choose(int kept);
  /// Candidate `c`'s direction, components in {−1, 0, 1}.
  static Vector direction(int c);
  /// Candidate `c`'s step length [m] (0: full, no step).
  static T step_length(int c) { return c < kDirections ? T(0) : static_cast<T>(kSteps[c / kDirections - 1]); }
  /// Whether candidate `c` got clear in the last choose().
  bool gets_clear(int c) const;
  /// Whether candidate `c` stayed out of every box in the last choose().
  bool stays_out(int c) const { return min_clearance(c) >= static_cast<T>(kStayOutM); }
  /// Candidate `c`'s smallest clearance over its roll-out in the last choose() [m], capped.
  T min_clearance(int c) const { return scores_[c].min_clearance; }
  /// The command of candidate `c`'s roll-out over its first step [m/s²] (what the vehicle
  /// realises lags it).
  Vector acceleration(int c) const;

 private:
  struct Score {
    T min_clearance;  // over the roll-out, capped
    int last_below;   // the last sample below D_s (−1: none)
  };
  using Signs = std::array<signed char, DIM>;
  using SignTable = std::array<Signs, kDirections>;
  static constexpr SignTable make_signs();
  static constexpr SignTable kSigns = make_signs();
  static const Signs& signs(int c) { return kSigns[c % kDirections]; }
  /// An axis roll-out: braking (0), or sign ±1 of kind 0..kKinds−1 (1 + 2·kind + (sign > 0)).
  static constexpr int kProfiles = 1 + 2 * kKinds;
  static constexpr int profile(int sign, int kind) { return sign == 0 ? 0 : 1 + 2 * kind + (sign > 0 ? 1 : 0); }
  static int profile(int c, unsigned k) { return profile(signs(c)[k], c / kDirections); }
  /// The lead state of one axis: p̃, ṽ.
  struct AxisState {
    T lead_p, lead_v;
  };
  static std::size_t at(int n, unsigned k, int prof) { return (static_cast<std::size_t>(n) * DIM + k) * kProfiles + prof; }
  static std::size_t at_candidate(int n, int c, unsigned k) { return (static_cast<std::size_t>(n) * kCandidates + c) * DIM + k; }
  T& command(int n, unsigned k, int prof) { return command_[at(n, k, prof)]; }
  T command(int n, unsigned k, int prof) const { return command_[at(n, k, prof)]; }
  T position(int n, int c, unsigned k) const { return position_[at_candidate(n, c, k)]; }
  T step() const { return static_cast<T>(kHorizonS) / T(kSamples); }
  T cap() const { return static_cast<T>(kClearanceCapM); }

  AxisState axis_start(unsigned k) const;
  void roll_axis(unsigned k, int sign, int kind);
  typename VehicleResponse<T, DIM>::State vehicle_start() const;
  void roll_candidate(const VehicleResponse<T, DIM>& vehicle, int c);
  T next_velocity(unsigned k, int sign, int kind, T p, T v) const;
  T face_limited(unsigned k, T p, T v, T next) const;
  T stop_limited(T stop, T p, T v, T next) const;
  T face_clearance(unsigned k, T p) const;
  /// What the tilt adds to the ego's half extent along each axis, `lean_k` = |b_k| of the thrust axis.
  Vector tilt_growth(const std::array<T, DIM>& lean) const;
  T clearance_now() const;
  void score_sample(int n);
  /// 0: gets clear; 1: stays out; 2: ends D_s clear, though not without a dip; 3: the rest.
  int rank(int c) const;
  int best() const;

  Ego ego_;
  Limits limits_;
  std::array<T, static_cast<std::size_t>(kSamples) * DIM * kProfiles> command_{};  // [sample][axis][profile]
  std::array<T, static_cast<std::size_t>(kSamples) * kCandidates * DIM> position_{};  // the ego's centre [sample][candidate][axis]
  std::array<T, static_cast<std::size_t>(kSamples) * kCandidates * DIM> lean_{};  // |b_k| of the thrust axis (3-D), same index
  Vector reach_lo_ = Vector::Zero(), reach_hi_ = Vector::Zero();     // the region every roll-out covers
  std::vector<MovingBox<T, DIM>> boxes_;
  Vector lean_now_ = Vector::Zero();  // |b_k| now
  std::array<Score, kCandidates> scores_{};
  std::array<Vector, kCandidates> grow_{};  // each candidate's tilt growth at the sample being scored
  T floor_ = T(0);  // a candidate that gets clear stays at least this clear
};

// ---- implementation ---------------------------------------------------------------------------

template <typename T, unsigned DIM>
constexpr typename EscapeSearch<T, DIM>::SignTable EscapeSearch<T, DIM>::make_signs() {
  // Directions in base 3, digit k = d_k + 1, skipping the centre (every digit 1).
  SignTable table{};
  for (int c = 0; c < kDirections; ++c) {
    int code = c < kDirections / 2 ? c : c + 1;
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
  if (!ego.anchor.allFinite()) ego_.anchor = ego.position;
  if (!ego.jerk.allFinite()) ego_.jerk = Vector::Zero();
  limits_ = limits;
  if (DIM == 3) limits_.response2_s2[DIM - 1] = T(0);  // the thrust's lag is first order
  boxes_.clear();
  for (unsigned k = 0; k < DIM; ++k) {
    roll_axis(k, 0, 0);
    for (int kind = 0; kind < kKinds; ++kind) {
      roll_axis(k, -1, kind);
      roll_axis(k, 1, kind);
    }
  }
  lean_now_ = vehicle_start().tilt.cwiseAbs();
  reach_lo_ = reach_hi_ = ego.position;
  const VehicleResponse<T, DIM> vehicle(limits_.response_s, limits_.response2_s2, step() / T(kSubsteps));
  for (int c = 0; c < kCandidates; ++c) roll_candidate(vehicle, c);
}

template <typename T, unsigned DIM>
typename EscapeSearch<T, DIM>::AxisState EscapeSearch<T, DIM>::axis_start(unsigned k) const {
  const T tau = limits_.response_s[k], tau2 = limits_.response2_s2[k];
  return {ego_.position[k] + tau * ego_.velocity[k] + tau2 * ego_.acceleration[k],
          ego_.velocity[k] + tau * ego_.acceleration[k] + tau2 * ego_.jerk[k]};
}

template <typename T, unsigned DIM>
void EscapeSearch<T, DIM>::roll_axis(unsigned k, int sign, int kind) {
  // The lead state at sign·α up to v_max (without cutting a speed already above it), or braking
  // to rest; then held back by a step's end and by the face ahead. Trapezoidal positions, so the
  // command, constant over a step, is integrated exactly.
  const T dt = step();
  AxisState s = axis_start(k);
  for (int n = 0; n < kSamples; ++n) {
    const T next = next_velocity(k, sign, kind, s.lead_p, s.lead_v);
    command(n, k, profile(sign, kind)) = (next - s.lead_v) / dt;
    s.lead_p += T(0.5) * (s.lead_v + next) * dt;
    s.lead_v = next;
  }
}

template <typename T, unsigned DIM>
typename VehicleResponse<T, DIM>::State EscapeSearch<T, DIM>::vehicle_start() const {
  return VehicleResponse<T, DIM>::start(ego_.position, ego_.velocity, ego_.acceleration, ego_.jerk);
}

template <typename T, unsigned DIM>
void EscapeSearch<T, DIM>::roll_candidate(const VehicleResponse<T, DIM>& vehicle, int c) {
  typename VehicleResponse<T, DIM>::State s = vehicle_start();
  for (int n = 0; n < kSamples; ++n) {
    Vector u;
    for (unsigned k = 0; k < DIM; ++k) u[k] = command(n, k, profile(c, k));
    for (int i = 0; i < kSubsteps; ++i) vehicle.advance(s, u);
    for (unsigned k = 0; k < DIM; ++k) {
      position_[at_candidate(n, c, k)] = s.p[k];
      lean_[at_candidate(n, c, k)] = std::abs(s.tilt[k]);
      reach_lo_[k] = std::min(reach_lo_[k], s.p[k]);
      reach_hi_[k] = std::max(reach_hi_[k], s.p[k]);
    }
  }
}

template <typename T, unsigned DIM>
T EscapeSearch<T, DIM>::next_velocity(unsigned k, int sign, int kind, T p, T v) const {
  const T dt = step(), a = limits_.max_accel, vmax = limits_.max_speed;
  T next;
  if (sign != 0) {
    next = v + static_cast<T>(sign) * a * dt;
    if (static_cast<T>(sign) * next > vmax) next = static_cast<T>(sign) * std::max(vmax, static_cast<T>(sign) * v);
    // A step's end is the lead state's, where it comes to rest.
    if (kind > 0 && static_cast<T>(sign) * next > T(0))
      next = stop_limited(ego_.anchor[k] + static_cast<T>(sign) * static_cast<T>(kSteps[kind - 1]), p, v, next);
  } else {
    // Braking to rest no faster than time constant 2τ: re-solved every tick, a stop within one
    // sample is a feedback gain of 1/dt = 40/s through the vehicle's lag, and rings at ±α.
    const T brake_s = std::max(dt, T(2) * limits_.response_s[k]);
    next = v - std::clamp(v * dt / brake_s, -a * dt, a * dt);
  }
  return face_limited(k, p, v, next);
}

template <typename T, unsigned DIM>
typename EscapeSearch<T, DIM>::Vector EscapeSearch<T, DIM>::acceleration(int c) const {
  Vector u;
  for (unsigned k = 0; k < DIM; ++k) u[k] = command(0, k, profile(c, k));
  return u;
}

template <typename T, unsigned DIM>
T EscapeSearch<T, DIM>::face_limited(unsigned k, T p, T v, T next) const {
  // Towards a face, no faster than braking at α stops the ego D_s short of it (1 mm more,
  // against rounding).
  if (ego_.workspace.is_empty() || next == T(0)) return next;
  const T keep = limits_.safety_distance + T(1e-3);
  const T face = next < T(0) ? ego_.workspace.min[k] + ego_.half_extents[k] + keep
                             : ego_.workspace.max[k] - ego_.half_extents[k] - keep;
  return stop_limited(face, p, v, next);
}

template <typename T, unsigned DIM>
T EscapeSearch<T, DIM>::stop_limited(T stop, T p, T v, T next) const {
  // Towards `stop`, no faster at the end of the step than braking at α stops the ego there, the
  // step's own travel counted (trapezoidal: the speed w' solves w'² + α·dt·w' = 2α·room); slowing
  // down to that speed takes at most α too. Past `stop`, it brakes.
  if (next == T(0)) return next;
  const T a = limits_.max_accel, dt = step();
  const T toward = next < T(0) ? T(-1) : T(1);
  const T room = toward * (stop - p) - T(0.5) * toward * v * dt;
  const T limit = room > T(0) ? T(0.5) * (-a * dt + std::sqrt(a * a * dt * dt + T(8) * a * room)) : T(0);
  if (toward * next <= limit) return next;
  return toward * std::max(limit, toward * v - a * dt);
}

template <typename T, unsigned DIM>
void EscapeSearch<T, DIM>::add_box(const MovingBox<T, DIM>& box) {
  // The distance is at least the gap on any one axis, so a box whose path over the horizon keeps
  // a gap of the cap on some axis to the region every roll-out covers could change no clearance
  // of the level box. The tilt takes at most (α/g)·(h_x + h_y) of it (0.15 m for the Hummingbird
  // at 3 m/s²), which leaves such a box far beyond D_s on every candidate.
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
typename EscapeSearch<T, DIM>::Vector EscapeSearch<T, DIM>::tilt_growth(const std::array<T, DIM>& lean) const {
  // Only a 3-D ego leans (x, y horizontal, z vertical); to first order the thrust axis tips by
  // lean_x, lean_y towards x, y.
  Vector g = Vector::Zero();
  if constexpr (DIM == 3) {
    const Vector& h = ego_.half_extents;
    g[0] = lean[0] * h[2];
    g[1] = lean[1] * h[2];
    g[2] = lean[0] * h[0] + lean[1] * h[1];
  }
  return g;
}

template <typename T, unsigned DIM>
T EscapeSearch<T, DIM>::clearance_now() const {
  std::array<T, DIM> lean;
  for (unsigned k = 0; k < DIM; ++k) lean[k] = lean_now_[k];
  const Vector grow = tilt_growth(lean);
  T c = cap();
  for (unsigned k = 0; k < DIM; ++k) c = std::min(c, face_clearance(k, ego_.position[k]) - grow[k]);
  for (const MovingBox<T, DIM>& b : boxes_) {
    std::array<T, DIM> q;
    for (unsigned k = 0; k < DIM; ++k) q[k] = std::abs(ego_.position[k] - b.centre[k]) - b.half_extents[k] - grow[k];
    c = std::min(c, capped_box_distance<T, DIM>(q, cap()));
  }
  return c;
}

template <typename T, unsigned DIM>
void EscapeSearch<T, DIM>::score_sample(int n) {
  // Every candidate's distance to the faces and to each box at the sample, less its tilt's growth.
  const T t = step() * static_cast<T>(n + 1);
  std::array<T, kCandidates> clearance;
  for (int c = 0; c < kCandidates; ++c) {
    std::array<T, DIM> lean;
    for (unsigned k = 0; k < DIM; ++k) lean[k] = lean_[at_candidate(n, c, k)];
    grow_[c] = tilt_growth(lean);
    T v = cap();
    for (unsigned k = 0; k < DIM; ++k) v = std::min(v, face_clearance(k, position(n, c, k)) - grow_[c][k]);
    clearance[c] = v;
  }
  for (const MovingBox<T, DIM>& b : boxes_) {
    Vector centre;
    for (unsigned k = 0; k < DIM; ++k) centre[k] = b.centre[k] + b.velocity[k] * t;
    for (int c = 0; c < kCandidates; ++c) {
      std::array<T, DIM> qc;
      for (unsigned k = 0; k < DIM; ++k) qc[k] = std::abs(position(n, c, k) - centre[k]) - b.half_extents[k] - grow_[c][k];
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
int EscapeSearch<T, DIM>::rank(int c) const {
  if (gets_clear(c)) return 0;
  if (stays_out(c)) return 1;
  return scores_[c].last_below < kSamples - 1 ? 2 : 3;
}

template <typename T, unsigned DIM>
int EscapeSearch<T, DIM>::best() const {
  // The lowest rank; among those that get clear the first to reach D_s for good, else the
  // clearest; ties to the larger smallest clearance, then to the lower index.
  int best = 0;
  for (int c = 1; c < kCandidates; ++c) {
    const Score &s = scores_[c], &b = scores_[best];
    const int r = rank(c), best_r = rank(best);
    if (r != best_r) {
      if (r < best_r) best = c;
      continue;
    }
    if (r == 0 && s.last_below != b.last_below) {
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
  if (kept < 0 || kept >= kCandidates) return b;
  if (gets_clear(kept)) return kept;
  const bool close = scores_[kept].min_clearance >= scores_[b].min_clearance - static_cast<T>(kHysteresisM);
  if (rank(b) > 0 && rank(kept) <= rank(b) && close) return kept;
  return b;
}

extern template class EscapeSearch<double, 3>;
extern template class EscapeSearch<double, 2>;

}  // namespace mrnav::sh
