// Piecewise Bézier curves: consecutive pieces, each with its own duration, evaluated at a time
// since the curve's start. Desired trajectories (LH, piecewise linear) and reference trajectories
// (MH, piecewise Bézier of degree 7-8) are both PiecewiseCurves; a TimedTrajectory is one with
// the absolute time of its start.
#pragma once

#include <algorithm>
#include <cassert>
#include <cmath>
#include <stdexcept>
#include <vector>

#include "mrnav/core/bezier.hpp"
#include "mrnav/core/time.hpp"

namespace mrnav {

template <typename T, unsigned DIM>
class PiecewiseCurve {
 public:
  using Vector = VectorDIM<T, DIM>;
  using Piece = BezierCurve<T, DIM>;

  PiecewiseCurve() = default;
  explicit PiecewiseCurve(std::vector<Piece> pieces) : pieces_(std::move(pieces)) { rebuild_times(); }

  /// Piecewise-linear curve through `waypoints`, segment i lasting durations[i]
  /// (durations.size() == waypoints.size() - 1). A single waypoint gives a constant curve.
  static PiecewiseCurve piecewise_linear(const std::vector<Vector>& waypoints, const std::vector<T>& durations) {
    if (waypoints.empty()) throw std::invalid_argument("piecewise_linear: no waypoints");
    if (durations.size() + 1 != waypoints.size())
      throw std::invalid_argument("piecewise_linear: need one duration per segment");
    PiecewiseCurve c;
    if (waypoints.size() == 1) {
      c.append(Piece::constant(waypoints.front(), T(0)));
      return c;
    }
    for (std::size_t i = 0; i + 1 < waypoints.size(); ++i)
      c.append(Piece::segment(waypoints[i], waypoints[i + 1], durations[i]));
    return c;
  }
  /// Piecewise-linear curve through `waypoints` at constant `speed` (> 0).
  static PiecewiseCurve piecewise_linear_at_speed(const std::vector<Vector>& waypoints, T speed) {
    std::vector<T> durations;
    for (std::size_t i = 0; i + 1 < waypoints.size(); ++i)
      durations.push_back((waypoints[i + 1] - waypoints[i]).norm() / speed);
    return piecewise_linear(waypoints, durations);
  }

  void append(const Piece& p) {
    pieces_.push_back(p);
    ends_.push_back((ends_.empty() ? T(0) : ends_.back()) + p.duration());
  }
  void clear() { pieces_.clear(); ends_.clear(); }

  bool empty() const { return pieces_.empty(); }
  std::size_t num_pieces() const { return pieces_.size(); }
  const Piece& piece(std::size_t i) const { return pieces_[i]; }
  const std::vector<Piece>& pieces() const { return pieces_; }
  /// Total duration [s].
  T duration() const { return ends_.empty() ? T(0) : ends_.back(); }
  /// Time at which piece i starts.
  T piece_start(std::size_t i) const { return i == 0 ? T(0) : ends_[i - 1]; }

  /// Index of the piece active at time t (clamped to the first/last piece).
  std::size_t piece_index(T t) const {
    assert(!pieces_.empty());
    auto it = std::upper_bound(ends_.begin(), ends_.end(), t);
    if (it == ends_.end()) return pieces_.size() - 1;
    return static_cast<std::size_t>(it - ends_.begin());
  }

  /// Position (order 0) or `order`-th derivative at time t since the start. Before the start the
  /// curve is at its first point; after the end it holds its last point (derivatives are zero),
  /// as a robot that finished its trajectory hovers there.
  Vector eval(T t, unsigned order = 0) const {
    assert(!pieces_.empty());
    if (t >= duration()) {
      if (order > 0) return Vector::Zero();
      return pieces_.back().eval(pieces_.back().duration());
    }
    // Derivatives at the start come from the first piece that lasts: a zero-duration first piece
    // (a repeated waypoint) has none (its derivative control points divide by zero).
    if (t <= T(0)) return order == 0 ? pieces_.front().eval(T(0)) : pieces_[piece_index(T(0))].eval(T(0), order);
    const std::size_t i = piece_index(t);
    return pieces_[i].eval(t - piece_start(i), order);
  }

  /// Box around all control points (bounds the whole curve).
  AlignedBox<T, DIM> bounding_box() const {
    AlignedBox<T, DIM> b = AlignedBox<T, DIM>::empty();
    for (const auto& p : pieces_) b.extend(p.bounding_box());
    return b;
  }

  /// Largest absolute value over the control points of the `order`-th derivative, per axis
  /// (a bound on that derivative along the whole curve, by the hull property).
  Vector max_abs_derivative_bound(unsigned order) const {
    Vector m = Vector::Zero();
    for (const auto& p : pieces_) {
      if (order > p.degree() || p.duration() <= T(0)) continue;
      const auto d = Piece::derivative_control_points(p.control_points(), p.duration(), order);
      m = m.cwiseMax(d.cwiseAbs().rowwise().maxCoeff());
    }
    return m;
  }

 private:
  void rebuild_times() {
    ends_.clear();
    T acc = T(0);
    for (const auto& p : pieces_) ends_.push_back(acc += p.duration());
  }

  std::vector<Piece> pieces_;
  std::vector<T> ends_;  ///< cumulative end time of each piece
};

/// A trajectory with an absolute start: the robot is at curve.eval(t - start) at time t, at the
/// first point before the start and at the last point after the end.
template <typename T, unsigned DIM>
struct TimedTrajectory {
  using Vector = VectorDIM<T, DIM>;
  PiecewiseCurve<T, DIM> curve;
  TimeNs start_ns = 0;  ///< absolute time of the curve's t = 0 [ns]

  bool empty() const { return curve.empty(); }
  /// Curve time of absolute time t [s] (computed from the integer difference, so both robots
  /// get the same value).
  T local_time(TimeNs t) const { return static_cast<T>(ns_to_seconds(t - start_ns)); }
  Vector position(TimeNs t) const { return curve.eval(local_time(t)); }
  /// A time from which the robot surely holds its last point: the curve's end rounded up, plus
  /// 1 µs against rounding in the conversion back to seconds [ns].
  TimeNs end_ns() const {
    return start_ns + static_cast<TimeNs>(std::ceil(static_cast<double>(curve.duration()) * 1e9)) + 1000;
  }
};

extern template class PiecewiseCurve<double, 3>;
extern template class PiecewiseCurve<double, 2>;

}  // namespace mrnav
