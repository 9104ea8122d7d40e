// On-board behaviour estimation of dynamic obstacles (DREAM, DESIGN §6.2 item 5;
// docs/behavior-estimation.md): from each sensed obstacle's recent history of positions and
// velocities, a probability distribution over (movement, interaction) hypotheses of
// behavior_models.hpp with fitted parameters. Fits are closed-form least squares on the window;
// the weights are a windowed Bayesian update (Gaussian likelihood of the observed velocities
// under each fitted hypothesis) with a probability floor. A richer hypothesis only competes when
// the parameter that distinguishes it from the simpler one it contains is significant on the
// window (otherwise the two predict the same and it is not reported). Deterministic: no
// RNG, no clock; no allocation once the tracks have been created.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>

#include "mrnav/core/fields.hpp"
#include "mrnav/core/types.hpp"
#include "mrnav/mh/behavior_models.hpp"
#include "mrnav/mh/params.hpp"

namespace mrnav::mh {

/// Parameters of the behaviour estimator (scenario key `mh.estimation`).
struct EstimatorParams {
  double window_s = 2.0;                ///< history used by the fits and the update [s], > 0
  double min_sample_interval_s = 0.05;  ///< observations closer than this to the last kept one are dropped [s], >= 0
  int max_samples = 48;                 ///< capacity of each obstacle's history, >= 4
  int min_samples = 5;                  ///< fewer samples: only the zero / constant-velocity hypotheses, >= 2
  double forget_after_s = 1.0;          ///< an obstacle not observed for this long is forgotten [s], > 0
  double velocity_sigma_mps = 0.01;     ///< std of the velocity residual per axis in the likelihood [m/s], > 0; set it to at least the sensor's velocity noise std
  double probability_floor = 0.005;     ///< least probability of every hypothesis, in [0, 1/8)
  double significance = 3.0;            ///< z-score a distinguishing parameter needs (rotation rate, goal, push, speed), > 0
  double min_speed_mps = 0.05;          ///< heading-based fits (rotation, goal) need at least this mean speed [m/s], > 0
  double min_rotation_radius_m = 0.3;   ///< fitted rotation radii outside [min, max] are rejected [m], > 0
  double max_rotation_radius_m = 60.0;  ///< [m], > min_rotation_radius_m
  double max_goal_distance_m = 60.0;    ///< fitted goals farther than this from the obstacle are rejected [m], > 0
  bool interaction_hypotheses = true;   ///< also consider (movement, repulsive) hypotheses
  double repulsive_exponent = 2.0;      ///< k of the repulsive model f / d^k (fixed, not fitted), >= 0
  double repulsive_cutoff_m = 4.0;      ///< no push beyond this centre distance (fixed, not fitted) [m], > 0
  double repulsive_max_speed_mps = 2.0; ///< cap on the push (fixed, not fitted) [m/s], > 0

  template <class V>
  void visit_fields(V& v) {
    v.field("window_s", window_s, "history used by the fits and the Bayesian update [s]", range::in_open_closed(0.0, 1e4));
    v.field("min_sample_interval_s", min_sample_interval_s, "observations closer than this to the last kept one are dropped [s]", range::in(0.0, 1e4));
    v.field("max_samples", max_samples, "capacity of each obstacle's history", range::in(4, 1e5));
    v.field("min_samples", min_samples, "fewer samples: only zero / constant-velocity hypotheses", range::in(2, 1e5));
    v.field("forget_after_s", forget_after_s, "an obstacle not observed for this long is forgotten [s]", range::in_open_closed(0.0, 1e7));
    v.field("velocity_sigma_mps", velocity_sigma_mps, "velocity residual std per axis in the likelihood [m/s]", range::in_open_closed(0.0, 1e3));
    v.field("probability_floor", probability_floor, "least probability of every hypothesis", range::in_closed_open(0.0, 0.125));
    v.field("significance", significance, "z-score a distinguishing parameter needs", range::in_open_closed(0.0, 1e3));
    v.field("min_speed_mps", min_speed_mps, "heading-based fits need at least this mean speed [m/s]", range::in_open_closed(0.0, 1e3));
    v.field("min_rotation_radius_m", min_rotation_radius_m, "smallest accepted rotation radius [m]", range::in_open_closed(0.0, 1e6));
    v.field("max_rotation_radius_m", max_rotation_radius_m, "largest accepted rotation radius [m]", range::in_open_closed(0.0, 1e6));
    v.field("max_goal_distance_m", max_goal_distance_m, "largest accepted goal distance [m]", range::in_open_closed(0.0, 1e6));
    v.field("interaction_hypotheses", interaction_hypotheses, "also consider repulsive interaction hypotheses");
    v.field("repulsive_exponent", repulsive_exponent, "exponent k of the repulsive push f / d^k", range::in(0.0, 10.0));
    v.field("repulsive_cutoff_m", repulsive_cutoff_m, "no repulsive push beyond this distance [m]", range::in_open_closed(0.0, 1e4));
    v.field("repulsive_max_speed_mps", repulsive_max_speed_mps, "cap on the repulsive push [m/s]", range::in_open_closed(0.0, 1e3));
  }
  void validate() const {
    if (!(max_rotation_radius_m > min_rotation_radius_m))
      throw ConfigError("max_rotation_radius_m must exceed min_rotation_radius_m", {}, 0, 0, "max_rotation_radius_m");
    if (min_samples > max_samples) throw ConfigError("min_samples > max_samples", {}, 0, 0, "min_samples");
  }
};

/// Most hypotheses per obstacle: 4 movement x 2 interaction models.
constexpr int kMaxHypotheses = 8;

/// One behaviour hypothesis with its probability.
template <typename T, unsigned DIM>
struct BehaviorHypothesis {
  BehaviorModel<T, DIM> model;
  T probability = T(0);
};

/// A moving obstacle as the planner sees it: its state now and its hypotheses (probabilities
/// sum to 1). Trivially copyable; fill it from BehaviorEstimator::predictions or by hand.
template <typename T, unsigned DIM>
struct PredictedObstacle {
  using Vector = VectorDIM<T, DIM>;
  std::uint32_t id = 0;                     ///< the sensor's id
  Vector position = Vector::Zero();         ///< box centre at the plan's t = 0 [m]
  Vector velocity = Vector::Zero();         ///< observed velocity [m/s]
  Vector half_extents = Vector::Zero();     ///< [m]
  std::array<BehaviorHypothesis<T, DIM>, kMaxHypotheses> hypotheses{};
  int num_hypotheses = 0;
};

/// The hypotheses in a fixed order: index = 2 * movement + interaction.
inline constexpr int hypothesis_index(MovementKind m, InteractionKind i) {
  return 2 * static_cast<int>(m) + static_cast<int>(i);
}

/// Windowed Bayesian behaviour estimator for the obstacles one robot senses.
template <typename T, unsigned DIM>
class BehaviorEstimator {
 public:
  using Vector = VectorDIM<T, DIM>;

  /// @throws ConfigError / std::invalid_argument on invalid parameters.
  explicit BehaviorEstimator(const EstimatorParams& params = EstimatorParams()) : params_(checked(params)) {}

  const EstimatorParams& params() const { return params_; }

  /// Records one observation of obstacle `id` at time `t` [s] (non-decreasing per obstacle).
  /// `robot_position` / `robot_velocity`: the robot nearest to the obstacle at that time (the
  /// observer or a teammate), for the interaction fits; NaN position when unknown.
  void observe(std::uint32_t id, T t, const Vector& position, const Vector& velocity, const Vector& half_extents,
               const Vector& robot_position, const Vector& robot_velocity) {
    if (!std::isfinite(t) || !position.allFinite() || !velocity.allFinite()) return;
    Track& tr = track(id);
    tr.half_extents = half_extents;
    tr.last_position = position;
    tr.last_velocity = velocity;
    if (tr.count > 0) {
      const Sample& last = tr.at(tr.count - 1);
      if (t < last.t) return;  // out of order: ignored
      if (t - last.t < static_cast<T>(params_.min_sample_interval_s)) {
        tr.last_time = std::max(tr.last_time, t);
        return;
      }
    }
    Sample s;
    s.t = t;
    s.p = position;
    s.v = velocity;
    s.has_robot = robot_position.allFinite() && robot_velocity.allFinite();
    s.rp = s.has_robot ? robot_position : Vector::Zero();
    s.rv = s.has_robot ? robot_velocity : Vector::Zero();
    tr.push(s);
    tr.last_time = t;
    // Drop what left the window.
    while (tr.count > 1 && tr.at(0).t < t - static_cast<T>(params_.window_s)) tr.pop_front();
    tr.dirty = true;
  }

  /// As above; the robot the interaction fits see is the one of `robots` (positions, velocities)
  /// nearest to the obstacle's centre (lowest index on ties, as the simulator does).
  void observe(std::uint32_t id, T t, const Vector& position, const Vector& velocity, const Vector& half_extents,
               View<Vector> robot_positions, View<Vector> robot_velocities) {
    std::size_t best = robot_positions.size;
    T best_d2 = std::numeric_limits<T>::infinity();
    for (std::size_t r = 0; r < robot_positions.size && r < robot_velocities.size; ++r) {
      const T d2 = (robot_positions[r] - position).squaredNorm();
      if (d2 < best_d2) {
        best_d2 = d2;
        best = r;
      }
    }
    const Vector nan = Vector::Constant(std::numeric_limits<T>::quiet_NaN());
    if (best == robot_positions.size) observe(id, t, position, velocity, half_extents, nan, nan);
    else observe(id, t, position, velocity, half_extents, robot_positions[best], robot_velocities[best]);
  }

  /// Forgets obstacles not observed since `now - forget_after_s` and refits those with new
  /// samples. Call once per planning cycle, before predictions().
  void update(T now) {
    for (std::size_t i = 0; i < tracks_.size();) {
      if (tracks_[i].last_time < now - static_cast<T>(params_.forget_after_s)) {
        spare_.push_back(std::move(tracks_[i].samples));
        tracks_.erase(tracks_.begin() + static_cast<std::ptrdiff_t>(i));
        continue;
      }
      if (tracks_[i].dirty) fit(tracks_[i]);
      ++i;
    }
  }

  /// The tracked obstacles observed at most `max_age_s` before `now`, ids ascending, positions
  /// extrapolated to `now` with their last observed velocity. `out` is cleared first.
  void predictions(T now, std::vector<PredictedObstacle<T, DIM>>& out, T max_age_s = std::numeric_limits<T>::infinity()) const {
    out.clear();
    for (const Track& tr : tracks_) {
      if (tr.count == 0 || now - tr.last_time > max_age_s) continue;
      PredictedObstacle<T, DIM> o;
      o.id = tr.id;
      const T age = std::max(T(0), now - tr.last_time);
      o.position = tr.last_position + age * tr.last_velocity;
      o.velocity = tr.last_velocity;
      o.half_extents = tr.half_extents;
      o.num_hypotheses = 0;
      for (int h = 0; h < tr.num_hypotheses; ++h) o.hypotheses[static_cast<std::size_t>(o.num_hypotheses++)] = tr.hypotheses[static_cast<std::size_t>(h)];
      out.push_back(o);
    }
  }

  /// Number of tracked obstacles.
  std::size_t size() const { return tracks_.size(); }
  /// The hypotheses of obstacle `id` (nullptr when not tracked); `count` receives their number.
  const BehaviorHypothesis<T, DIM>* hypotheses(std::uint32_t id, int& count) const {
    for (const Track& tr : tracks_)
      if (tr.id == id) {
        count = tr.num_hypotheses;
        return tr.hypotheses.data();
      }
    count = 0;
    return nullptr;
  }
  /// The most probable hypothesis of obstacle `id` (nullptr when not tracked).
  const BehaviorHypothesis<T, DIM>* best(std::uint32_t id) const {
    int n = 0;
    const BehaviorHypothesis<T, DIM>* h = hypotheses(id, n);
    if (!h || n == 0) return nullptr;
    const BehaviorHypothesis<T, DIM>* b = h;
    for (int i = 1; i < n; ++i)
      if (h[i].probability > b->probability) b = h + i;
    return b;
  }
  /// Sum of the probabilities of obstacle `id`'s hypotheses with movement `m`.
  T movement_probability(std::uint32_t id, MovementKind m) const {
    int n = 0;
    const BehaviorHypothesis<T, DIM>* h = hypotheses(id, n);
    T p = T(0);
    for (int i = 0; i < n; ++i)
      if (h[i].model.movement.kind == m) p += h[i].probability;
    return p;
  }

  void clear() {
    for (Track& tr : tracks_) spare_.push_back(std::move(tr.samples));
    tracks_.clear();
  }

 private:
  struct Sample {
    T t = T(0);
    Vector p = Vector::Zero(), v = Vector::Zero(), rp = Vector::Zero(), rv = Vector::Zero();
    bool has_robot = false;
  };
  struct Track {
    std::uint32_t id = 0;
    std::vector<Sample> samples;  ///< ring buffer of fixed capacity
    std::size_t head = 0, count = 0;
    T last_time = T(0);
    Vector last_position = Vector::Zero(), last_velocity = Vector::Zero(), half_extents = Vector::Zero();
    bool dirty = false;
    std::array<BehaviorHypothesis<T, DIM>, kMaxHypotheses> hypotheses{};
    int num_hypotheses = 0;
    const Sample& at(std::size_t i) const { return samples[(head + i) % samples.size()]; }
    void push(const Sample& s) {
      if (count == samples.size()) pop_front();
      samples[(head + count) % samples.size()] = s;
      ++count;
    }
    void pop_front() {
      head = (head + 1) % samples.size();
      --count;
    }
  };

  static EstimatorParams checked(const EstimatorParams& p) {
    check_fields(p, "mh.estimation");
    return p;
  }

  Track& track(std::uint32_t id) {
    auto it = std::lower_bound(tracks_.begin(), tracks_.end(), id, [](const Track& a, std::uint32_t b) { return a.id < b; });
    if (it != tracks_.end() && it->id == id) return *it;
    Track tr;
    tr.id = id;
    if (!spare_.empty()) {
      tr.samples = std::move(spare_.back());
      spare_.pop_back();
    }
    tr.samples.resize(static_cast<std::size_t>(params_.max_samples));
    return *tracks_.insert(it, std::move(tr));
  }

  // ---------------- fits ----------------

  // Unit push direction over d^k for a unit strength (0 when there is no robot or beyond the cutoff).
  Vector push_basis(const Sample& s) const {
    if (!s.has_robot) return Vector::Zero();
    const Vector away = s.p - s.rp;
    const T d = away.norm();
    if (!(d > T(0)) || d > static_cast<T>(params_.repulsive_cutoff_m)) return Vector::Zero();
    return away / (d * repulsive_power(d, static_cast<T>(params_.repulsive_exponent)));
  }

  InteractionModel<T, DIM> repulsive(T f) const {
    return InteractionModel<T, DIM>::repulsive(f, static_cast<T>(params_.repulsive_exponent),
                                               static_cast<T>(params_.repulsive_cutoff_m),
                                               static_cast<T>(params_.repulsive_max_speed_mps));
  }

  // Log-likelihood (up to a constant shared by all hypotheses) of the window under `b`.
  T log_likelihood(const Track& tr, const BehaviorModel<T, DIM>& b) const {
    const T inv = T(1) / (T(2) * static_cast<T>(params_.velocity_sigma_mps * params_.velocity_sigma_mps));
    T ll = T(0);
    for (std::size_t i = 0; i < tr.count; ++i) {
      const Sample& s = tr.at(i);
      const Vector pred = (b.interactive() && s.has_robot) ? b.velocity(s.p, s.rp, s.rv) : b.velocity(s.p);
      ll -= (s.v - pred).squaredNorm() * inv;
    }
    return ll;
  }

  // Target velocities u_i = v_i - f w_i for the movement fits.
  void targets(const Track& tr, T f) {
    u_.resize(tr.count);
    for (std::size_t i = 0; i < tr.count; ++i) {
      const Sample& s = tr.at(i);
      u_[i] = s.v;
      if (f > T(0)) u_[i] -= f * push_basis(s);
    }
  }

  // Constant velocity: the mean of u; significant when |mean| exceeds z sigma / sqrt(n).
  bool fit_constant_velocity(std::size_t n, MovementModel<T, DIM>& m) const {
    Vector mean = Vector::Zero();
    for (std::size_t i = 0; i < n; ++i) mean += u_[i];
    mean /= static_cast<T>(n);
    m = MovementModel<T, DIM>::constant_velocity(mean);
    const T se = static_cast<T>(params_.velocity_sigma_mps) / std::sqrt(static_cast<T>(n));
    return mean.norm() >= static_cast<T>(params_.significance) * se;
  }

  // Rotation about a vertical axis at speed s: the horizontal heading turns at the constant rate
  // ω = ±s / r. ω is the least-squares slope of the unwrapped heading over time (noise only in
  // the heading, so unbiased), significant when |ω| exceeds z times its standard error; then
  // r = s / |ω|, and the centre lies on the normal of the mean heading, at the distance from the
  // samples' centroid that a uniformly traversed arc of angle Δ = ω·(t_n - t_1) has
  // (r · sin(Δ/2) / (Δ/2)).
  bool fit_rotation(const Track& tr, MovementModel<T, DIM>& m) const {
    const std::size_t n = tr.count;
    const T kPi = T(3.14159265358979323846);
    T speed = T(0), tm = T(0), px = T(0), py = T(0);
    for (std::size_t i = 0; i < n; ++i) {
      const T s = std::sqrt(u_[i][0] * u_[i][0] + u_[i][1] * u_[i][1]);
      if (!(s > T(0))) return false;
      speed += s;
      tm += tr.at(i).t;
      px += tr.at(i).p[0];
      py += tr.at(i).p[1];
    }
    const T inv_n = T(1) / static_cast<T>(n);
    speed *= inv_n;
    tm *= inv_n;
    px *= inv_n;
    py *= inv_n;
    if (speed < static_cast<T>(params_.min_speed_mps)) return false;
    const T h0 = std::atan2(u_[0][1], u_[0][0]);
    T prev = h0, unwrapped = T(0), mean_th = T(0);
    for (std::size_t i = 0; i < n; ++i) {
      const T h = std::atan2(u_[i][1], u_[i][0]);
      T d = h - prev;
      while (d > kPi) d -= T(2) * kPi;
      while (d < -kPi) d += T(2) * kPi;
      if (i > 0) unwrapped += d;
      prev = h;
      theta_[i] = unwrapped;
      mean_th += unwrapped;
    }
    mean_th *= inv_n;
    T sum_t2 = T(0), sum_th = T(0);
    for (std::size_t i = 0; i < n; ++i) {
      const T dt = tr.at(i).t - tm;
      sum_t2 += dt * dt;
      sum_th += dt * (theta_[i] - mean_th);
    }
    if (!(sum_t2 > T(0))) return false;
    const T omega = sum_th / sum_t2;
    const T se = static_cast<T>(params_.velocity_sigma_mps) / speed / std::sqrt(sum_t2);
    if (std::abs(omega) < static_cast<T>(params_.significance) * se) return false;
    const T radius = speed / std::abs(omega);
    if (radius < static_cast<T>(params_.min_rotation_radius_m) || radius > static_cast<T>(params_.max_rotation_radius_m)) return false;
    const T half = T(0.5) * std::abs(omega) * (tr.at(n - 1).t - tr.at(0).t);
    const T rho = half > T(1e-9) ? radius * std::sin(half) / half : radius;
    const T heading = h0 + mean_th;
    const T side = omega > T(0) ? T(1) : T(-1);  // centre to the left when turning counter-clockwise
    Vector center = Vector::Zero();
    center[0] = px - side * rho * std::sin(heading);
    center[1] = py + side * rho * std::cos(heading);
    m = MovementModel<T, DIM>::rotation(center, speed, omega < T(0));
    return true;
  }

  // Goal-attractive: the least-squares intersection of the velocity rays
  // (Σ (I - ûûᵀ)) g = Σ (I - ûûᵀ) p_i; identified when the rays' spread (smallest eigenvalue)
  // exceeds z² times what heading noise alone gives, and the goal lies ahead within range.
  bool fit_goal(const Track& tr, MovementModel<T, DIM>& m) const {
    const std::size_t n = tr.count;
    using Mat = Eigen::Matrix<T, static_cast<int>(DIM), static_cast<int>(DIM)>;
    Mat A = Mat::Zero();
    Vector b = Vector::Zero(), pm = Vector::Zero();
    T speed = T(0);
    for (std::size_t i = 0; i < n; ++i) {
      const T s = u_[i].norm();
      if (!(s > T(0))) return false;
      speed += s;
      const Vector w = u_[i] / s;
      const Mat P = Mat::Identity() - w * w.transpose();
      A += P;
      b += P * tr.at(i).p;
      pm += tr.at(i).p;
    }
    speed /= static_cast<T>(n);
    pm /= static_cast<T>(n);
    if (speed < static_cast<T>(params_.min_speed_mps)) return false;
    Eigen::SelfAdjointEigenSolver<Mat> es(A, Eigen::EigenvaluesOnly);
    const T lmin = es.eigenvalues()[0];
    const T sh = static_cast<T>(params_.velocity_sigma_mps) / speed;
    const T z = static_cast<T>(params_.significance);
    if (!(lmin >= z * z * static_cast<T>(DIM - 1) * static_cast<T>(n) * sh * sh)) return false;
    const Vector g = A.lu().solve(b);
    if (!g.allFinite() || (g - pm).norm() > static_cast<T>(params_.max_goal_distance_m)) return false;
    int ahead = 0;
    for (std::size_t i = 0; i < n; ++i) ahead += (g - tr.at(i).p).dot(u_[i]) > T(0);
    if (2 * ahead < static_cast<int>(n)) return false;
    m = MovementModel<T, DIM>::goal_attractive(g, speed);
    return true;
  }

  // Strength of the repulsive push on the residual of movement `m`: least squares
  // f = Σ r_i·w_i / Σ |w_i|², significant when f >= z sigma / sqrt(Σ |w_i|²).
  bool fit_strength(const Track& tr, const MovementModel<T, DIM>& m, T& f) const {
    T num = T(0), den = T(0);
    for (std::size_t i = 0; i < tr.count; ++i) {
      const Sample& s = tr.at(i);
      const Vector w = push_basis(s);
      num += (s.v - m.desired_velocity(s.p)).dot(w);
      den += w.squaredNorm();
    }
    if (!(den > T(0))) return false;
    f = std::max(T(0), num / den);
    return f >= static_cast<T>(params_.significance) * static_cast<T>(params_.velocity_sigma_mps) / std::sqrt(den);
  }

  // Constant velocity + repulsive, jointly linear: v_i = c + f w_i.
  bool fit_cv_repulsive(const Track& tr, MovementModel<T, DIM>& m, T& f) const {
    const std::size_t n = tr.count;
    Vector vm = Vector::Zero(), wm = Vector::Zero();
    for (std::size_t i = 0; i < n; ++i) {
      vm += tr.at(i).v;
      wm += push_basis(tr.at(i));
    }
    vm /= static_cast<T>(n);
    wm /= static_cast<T>(n);
    T num = T(0), den = T(0);
    for (std::size_t i = 0; i < n; ++i) {
      const Vector dw = push_basis(tr.at(i)) - wm;
      num += (tr.at(i).v - vm).dot(dw);
      den += dw.squaredNorm();
    }
    if (!(den > T(0))) return false;
    f = std::max(T(0), num / den);
    m = MovementModel<T, DIM>::constant_velocity(vm - f * wm);
    // Both parts must be significant (else zero + repulsive or constant velocity says the same).
    const T z = static_cast<T>(params_.significance), sigma = static_cast<T>(params_.velocity_sigma_mps);
    // Standard error of the velocity part in the joint fit: σ² (1/n + |w̄|² / Σ|w - w̄|²).
    const T se_v = sigma * std::sqrt(T(1) / static_cast<T>(n) + wm.squaredNorm() / den);
    return f >= z * sigma / std::sqrt(den) && m.velocity.norm() >= z * se_v;
  }

  void fit(Track& tr) {
    tr.dirty = false;
    const std::size_t n = tr.count;
    theta_.resize(std::max<std::size_t>(theta_.size(), static_cast<std::size_t>(params_.max_samples)));
    struct Candidate {
      BehaviorModel<T, DIM> model;
      bool ok = false;
    };
    std::array<Candidate, kMaxHypotheses> cand{};
    for (int m = 0; m < 4; ++m)
      for (int i = 0; i < 2; ++i) {
        cand[static_cast<std::size_t>(2 * m + i)].model.movement.kind = static_cast<MovementKind>(m);
        cand[static_cast<std::size_t>(2 * m + i)].model.interaction.kind = static_cast<InteractionKind>(i);
      }
    auto& zero = cand[static_cast<std::size_t>(hypothesis_index(MovementKind::Zero, InteractionKind::None))];
    zero.model = BehaviorModel<T, DIM>(MovementModel<T, DIM>::zero());
    zero.ok = true;
    if (n >= 1) {
      targets(tr, T(0));
      auto& cv = cand[static_cast<std::size_t>(hypothesis_index(MovementKind::ConstantVelocity, InteractionKind::None))];
      cv.ok = fit_constant_velocity(n, cv.model.movement);
      cv.model.interaction = InteractionModel<T, DIM>::none();
      if (n >= static_cast<std::size_t>(params_.min_samples) && cv.ok) {
        auto& rot = cand[static_cast<std::size_t>(hypothesis_index(MovementKind::Rotation, InteractionKind::None))];
        rot.ok = fit_rotation(tr, rot.model.movement);
        auto& goal = cand[static_cast<std::size_t>(hypothesis_index(MovementKind::GoalAttractive, InteractionKind::None))];
        goal.ok = fit_goal(tr, goal.model.movement);
      }
      if (params_.interaction_hypotheses && n >= static_cast<std::size_t>(params_.min_samples)) {
        T f = T(0);
        auto& zr = cand[static_cast<std::size_t>(hypothesis_index(MovementKind::Zero, InteractionKind::Repulsive))];
        if (fit_strength(tr, MovementModel<T, DIM>::zero(), f)) {
          zr.model = BehaviorModel<T, DIM>(MovementModel<T, DIM>::zero(), repulsive(f));
          zr.ok = true;
        }
        auto& cr = cand[static_cast<std::size_t>(hypothesis_index(MovementKind::ConstantVelocity, InteractionKind::Repulsive))];
        MovementModel<T, DIM> mm;
        if (fit_cv_repulsive(tr, mm, f)) {
          cr.model = BehaviorModel<T, DIM>(mm, repulsive(f));
          cr.ok = true;
        }
        // Rotation / goal + repulsive: alternate the movement fit on v - f w and the strength
        // fit on the movement's residual (two rounds, starting from the non-interactive fit).
        for (MovementKind kind : {MovementKind::Rotation, MovementKind::GoalAttractive}) {
          auto& c = cand[static_cast<std::size_t>(hypothesis_index(kind, InteractionKind::Repulsive))];
          T fs = T(0);
          bool ok = false;
          for (int round = 0; round < 3; ++round) {
            targets(tr, fs);
            const bool moved = kind == MovementKind::Rotation ? fit_rotation(tr, mm) : fit_goal(tr, mm);
            if (!moved) {
              ok = false;
              break;
            }
            ok = fit_strength(tr, mm, fs);
            if (!(fs > T(0))) break;
          }
          if (ok) {
            c.model = BehaviorModel<T, DIM>(mm, repulsive(fs));
            c.ok = true;
          }
        }
      }
    }
    // Windowed Bayesian update: uniform prior over the identified hypotheses, Gaussian
    // likelihood of the window's velocities; then the floor on every hypothesis.
    T best = -std::numeric_limits<T>::infinity();
    std::array<T, kMaxHypotheses> ll{};
    for (int h = 0; h < kMaxHypotheses; ++h) {
      auto& c = cand[static_cast<std::size_t>(h)];
      if (!c.ok) continue;
      if (c.model.interaction.kind == InteractionKind::None) c.model.interaction = InteractionModel<T, DIM>::none();
      ll[static_cast<std::size_t>(h)] = log_likelihood(tr, c.model);
      best = std::max(best, ll[static_cast<std::size_t>(h)]);
    }
    T sum = T(0);
    std::array<T, kMaxHypotheses> w{};
    for (int h = 0; h < kMaxHypotheses; ++h) {
      if (!cand[static_cast<std::size_t>(h)].ok) continue;
      w[static_cast<std::size_t>(h)] = std::exp(ll[static_cast<std::size_t>(h)] - best);
      sum += w[static_cast<std::size_t>(h)];
    }
    // Only identified hypotheses are reported (an unidentified one predicts what the simpler one
    // it contains predicts, so it adds nothing); the floor keeps each of them alive.
    int K = 0;
    for (int h = 0; h < kMaxHypotheses; ++h) K += cand[static_cast<std::size_t>(h)].ok;
    const T floor = static_cast<T>(params_.probability_floor);
    tr.num_hypotheses = 0;
    for (int h = 0; h < kMaxHypotheses; ++h) {
      const auto& c = cand[static_cast<std::size_t>(h)];
      if (!c.ok) continue;
      BehaviorHypothesis<T, DIM>& out = tr.hypotheses[static_cast<std::size_t>(tr.num_hypotheses++)];
      out.model = c.model;
      out.probability = floor + (T(1) - static_cast<T>(K) * floor) * (w[static_cast<std::size_t>(h)] / sum);
    }
  }

  EstimatorParams params_;
  std::vector<Track> tracks_;            ///< ids ascending
  std::vector<std::vector<Sample>> spare_;  ///< buffers of forgotten tracks, reused
  std::vector<Vector> u_;
  mutable std::vector<T> theta_;
};

extern template class BehaviorEstimator<double, 3>;
extern template class BehaviorEstimator<double, 2>;

}  // namespace mrnav::mh
