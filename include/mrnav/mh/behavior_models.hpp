// Behaviour models of dynamic obstacles (paper §"MH-NDM", DREAM): B = (M, I) with a movement
// model M (position -> desired velocity) and an interaction model I (obstacle position, desired
// velocity, robot position, robot velocity -> velocity), and the forward-Euler rollout
// p(t + dt) = p + dt * v used both by the simulator's kinematic obstacles and by on-board
// prediction. Plain tagged structs: trivially copyable, no virtual calls, deterministic.
#pragma once

#include <cmath>
#include <cstddef>
#include <limits>
#include <utility>

#include "mrnav/core/types.hpp"

namespace mrnav::mh {

/// The movement models (paper: M : R^3 -> R^3).
enum class MovementKind {
  Zero,              ///< M(p) = 0
  ConstantVelocity,  ///< M(p) = v
  GoalAttractive,    ///< M(p) = s (g - p) / max(|g - p|, r_slow); zero at the goal
  Rotation,          ///< M(p) = s t(p): speed s tangent to the circle about a vertical axis through c
};

/// The interaction models (paper: I : R^12 -> R^3).
enum class InteractionKind {
  None,       ///< I(p, v_d, p_r, v_r) = v_d
  Repulsive,  ///< v_d plus a push away from the robot of magnitude f / d^k (capped), d = |p - p_r|
};

constexpr const char* to_string(MovementKind k) {
  switch (k) {
    case MovementKind::Zero: return "zero";
    case MovementKind::ConstantVelocity: return "constant_velocity";
    case MovementKind::GoalAttractive: return "goal_attractive";
    case MovementKind::Rotation: return "rotation";
  }
  return "unknown";
}

constexpr const char* to_string(InteractionKind k) {
  switch (k) {
    case InteractionKind::None: return "none";
    case InteractionKind::Repulsive: return "repulsive";
  }
  return "unknown";
}

/// Default internal step of rollouts [s].
constexpr double kDefaultRolloutStep_s = 0.01;

/// A movement model: which kind, and the parameters of every kind (only those of `kind` are
/// read). Build one with the named constructors.
template <typename T, unsigned DIM>
struct MovementModel {
  using Vector = VectorDIM<T, DIM>;

  MovementKind kind = MovementKind::Zero;
  Vector velocity = Vector::Zero();  ///< ConstantVelocity: the velocity [m/s]
  Vector goal = Vector::Zero();      ///< GoalAttractive: the goal [m]
  Vector center = Vector::Zero();    ///< Rotation: a point on the rotation axis [m] (its vertical
                                     ///< coordinate is ignored in 3-D)
  T speed = T(0);                    ///< GoalAttractive, Rotation: speed [m/s], >= 0
  T slowdown_radius_m = T(0);        ///< GoalAttractive: inside this distance of the goal the speed
                                     ///< falls linearly to 0 [m], >= 0 (0: full speed up to the goal)
  bool clockwise = false;            ///< Rotation: clockwise seen from above (+z; in 2-D the plane's
                                     ///< normal), else counter-clockwise

  static MovementModel zero() { return MovementModel(); }
  static MovementModel constant_velocity(const Vector& v) {
    MovementModel m;
    m.kind = MovementKind::ConstantVelocity;
    m.velocity = v;
    return m;
  }
  static MovementModel goal_attractive(const Vector& g, T s, T slowdown_radius = T(0)) {
    MovementModel m;
    m.kind = MovementKind::GoalAttractive;
    m.goal = g;
    m.speed = s;
    m.slowdown_radius_m = slowdown_radius;
    return m;
  }
  /// Rotation about the vertical axis through `c` at constant speed `s` (not constant angular
  /// rate: the paper's obstacles move at a constant speed whatever their radius).
  static MovementModel rotation(const Vector& c, T s, bool cw = false) {
    MovementModel m;
    m.kind = MovementKind::Rotation;
    m.center = c;
    m.speed = s;
    m.clockwise = cw;
    return m;
  }

  /// Desired velocity at position p [m/s].
  Vector desired_velocity(const Vector& p) const {
    switch (kind) {
      case MovementKind::Zero:
        return Vector::Zero();
      case MovementKind::ConstantVelocity:
        return velocity;
      case MovementKind::GoalAttractive: {
        const Vector d = goal - p;
        const T n = d.norm();
        if (!(n > T(0))) return Vector::Zero();
        return (speed / (n > slowdown_radius_m ? n : slowdown_radius_m)) * d;
      }
      case MovementKind::Rotation: {
        // Horizontal offset from the axis, rotated by +-90 degrees about the vertical.
        const T dx = p[0] - center[0];
        const T dy = p[1] - center[1];
        const T r = std::sqrt(dx * dx + dy * dy);
        Vector v = Vector::Zero();
        if (!(r > T(0))) return v;  // on the axis: no defined direction
        const T k = (clockwise ? -speed : speed) / r;
        v[0] = -k * dy;
        v[1] = k * dx;
        return v;
      }
    }
    return Vector::Zero();
  }

  bool operator==(const MovementModel& o) const {
    return kind == o.kind && velocity == o.velocity && goal == o.goal && center == o.center &&
           speed == o.speed && slowdown_radius_m == o.slowdown_radius_m && clockwise == o.clockwise;
  }
  bool operator!=(const MovementModel& o) const { return !(*this == o); }
};

/// An interaction model: which kind and its parameters.
/// d^k for the repulsive push: the usual exponents 0, 1 and 2 without std::pow (which the
/// search calls once per rollout step of every interactive hypothesis); others through it.
template <typename T>
T repulsive_power(T d, T k) {
  if (k == T(2)) return d * d;
  if (k == T(1)) return d;
  if (k == T(0)) return T(1);
  return std::pow(d, k);
}

template <typename T, unsigned DIM>
struct InteractionModel {
  using Vector = VectorDIM<T, DIM>;

  InteractionKind kind = InteractionKind::None;
  T strength = T(0);  ///< Repulsive: f in f / d^k [m^(k+1)/s], >= 0
  T exponent = T(2);  ///< Repulsive: k, >= 0
  T cutoff_m = std::numeric_limits<T>::infinity();     ///< Repulsive: no push beyond this distance [m], > 0
  T max_speed = std::numeric_limits<T>::infinity();    ///< Repulsive: cap on the push's magnitude [m/s], > 0

  static InteractionModel none() { return InteractionModel(); }
  static InteractionModel repulsive(T f, T k = T(2), T cutoff = std::numeric_limits<T>::infinity(),
                                    T cap = std::numeric_limits<T>::infinity()) {
    InteractionModel m;
    m.kind = InteractionKind::Repulsive;
    m.strength = f;
    m.exponent = k;
    m.cutoff_m = cutoff;
    m.max_speed = cap;
    return m;
  }

  /// Obstacle velocity from its position p, its desired velocity v_d and the robot's position and
  /// velocity. The repulsive model uses only positions; the robot velocity is part of the
  /// interface (paper: I : R^12 -> R^3) for models that need it.
  Vector velocity(const Vector& p, const Vector& desired_v, const Vector& robot_p,
                  const Vector& robot_v) const {
    (void)robot_v;
    switch (kind) {
      case InteractionKind::None:
        return desired_v;
      case InteractionKind::Repulsive: {
        const Vector away = p - robot_p;
        const T d2 = away.squaredNorm();
        // Beyond the cutoff by more than rounding, skip the square root: d2 > cutoff² (1 + 1e-10)
        // (both roundings of the threshold, ~1e-16 relative each, are far inside the 1e-10)
        // makes the rounded root exceed cutoff_m, so the test below would return desired_v too.
        if (d2 > cutoff_m * cutoff_m * T(1 + 1e-10)) return desired_v;
        const T d = std::sqrt(d2);  // = away.norm()
        if (!(d > T(0)) || d > cutoff_m) return desired_v;  // coincident: no defined direction
        T push = strength / repulsive_power(d, exponent);
        if (push > max_speed) push = max_speed;
        return desired_v + (push / d) * away;
      }
    }
    return desired_v;
  }

  bool operator==(const InteractionModel& o) const {
    return kind == o.kind && strength == o.strength && exponent == o.exponent &&
           cutoff_m == o.cutoff_m && max_speed == o.max_speed;
  }
  bool operator!=(const InteractionModel& o) const { return !(*this == o); }
};

/// A behaviour model B = (M, I).
template <typename T, unsigned DIM>
struct BehaviorModel {
  using Vector = VectorDIM<T, DIM>;

  MovementModel<T, DIM> movement;
  InteractionModel<T, DIM> interaction;

  BehaviorModel() = default;
  BehaviorModel(const MovementModel<T, DIM>& m, const InteractionModel<T, DIM>& i = InteractionModel<T, DIM>())
      : movement(m), interaction(i) {}

  /// True when the obstacle's velocity depends on a robot.
  bool interactive() const { return interaction.kind != InteractionKind::None; }

  /// Velocity with no robot to interact with: the movement model's desired velocity.
  Vector velocity(const Vector& p) const { return movement.desired_velocity(p); }
  /// Velocity in the presence of a robot at robot_p moving at robot_v.
  Vector velocity(const Vector& p, const Vector& robot_p, const Vector& robot_v) const {
    return interaction.velocity(p, movement.desired_velocity(p), robot_p, robot_v);
  }

  /// One Euler step: p + dt * v(p).
  Vector step(const Vector& p, T dt) const { return p + dt * velocity(p); }
  Vector step(const Vector& p, T dt, const Vector& robot_p, const Vector& robot_v) const {
    return p + dt * velocity(p, robot_p, robot_v);
  }

  /// Position after `duration` from p0, integrated with Euler steps of exactly `step` and one
  /// final shorter step for the remainder (so a rollout with the simulator's step reproduces the
  /// simulator's integration). No robot (non-interactive prediction).
  Vector rollout(const Vector& p0, T duration, T step_s = T(kDefaultRolloutStep_s)) const {
    return rollout(p0, duration, step_s, [](T, Vector& rp, Vector& rv) {
      rp.setConstant(std::numeric_limits<T>::quiet_NaN());
      rv.setZero();
    });
  }

  /// As above, with the robot's state given by `robot_state(t, robot_p, robot_v)` at the start of
  /// each step, t in [0, duration) seconds since p0. A NaN robot position means "no robot" (the
  /// interaction model is skipped for that step).
  template <class RobotStateFn>
  Vector rollout(const Vector& p0, T duration, T step_s, RobotStateFn&& robot_state) const {
    Vector p = p0;
    if (!(duration > T(0)) || !(step_s > T(0))) return p;
    const std::size_t n = static_cast<std::size_t>(std::floor(duration / step_s * (T(1) + T(1e-12))));
    Vector rp, rv;
    for (std::size_t i = 0; i < n; ++i) {
      const T t = static_cast<T>(i) * step_s;
      p = advance(p, step_s, t, rp, rv, robot_state);
    }
    const T rest = duration - static_cast<T>(n) * step_s;
    if (rest > step_s * T(1e-9)) p = advance(p, rest, static_cast<T>(n) * step_s, rp, rv, robot_state);
    return p;
  }

  bool operator==(const BehaviorModel& o) const { return movement == o.movement && interaction == o.interaction; }
  bool operator!=(const BehaviorModel& o) const { return !(*this == o); }

 private:
  template <class RobotStateFn>
  Vector advance(const Vector& p, T dt, T t, Vector& rp, Vector& rv, RobotStateFn& robot_state) const {
    if (!interactive()) return step(p, dt);
    robot_state(t, rp, rv);
    if (rp.hasNaN()) return step(p, dt);
    return step(p, dt, rp, rv);
  }
};

extern template struct MovementModel<double, 3>;
extern template struct MovementModel<double, 2>;
extern template struct InteractionModel<double, 3>;
extern template struct InteractionModel<double, 2>;
extern template struct BehaviorModel<double, 3>;
extern template struct BehaviorModel<double, 2>;

}  // namespace mrnav::mh
