// Discretized separating hyperplane trajectories (DSHTs; Şenbaşlar & Sukhatme, IROS 2022, and
// DREAM's teammate constraints, DESIGN §6.2 item 6): for two robots following timed trajectories,
// one separating hyperplane per window [t_k, t_k + δ] of an absolute time grid, from the
// closed-form box separator between the two robots' boxes swept over the window (each bounded by
// the control-point hull of its sub-curve, so the separation holds in continuous time). Both
// robots compute the same sequence bit for bit: one holds (n, d), the other (-n, -d).
//
// This file holds the computation, the check that a trajectory stays on its side of a DSHT, the
// conversion into the optimiser's TimedPlanes and the search's violation count (DshtEvaluator).
// The protocol that decides which DSHTs a robot holds is in dsht_agent.hpp.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "mrnav/comm/plan_messages.hpp"
#include "mrnav/core/box.hpp"
#include "mrnav/core/fields.hpp"
#include "mrnav/core/hyperplane.hpp"
#include "mrnav/core/piecewise_curve.hpp"
#include "mrnav/core/time.hpp"
#include "mrnav/geometry/separator.hpp"
#include "mrnav/geometry/swept_box.hpp"
#include "mrnav/mh/search.hpp"
#include "mrnav/mh/timed_plane.hpp"

namespace mrnav::mh {

using comm::MhPlanId;

/// Parameters of the DSHTs and of their protocol. Every robot of a team must use the same values
/// (they decide the time grid and the hyperplanes both sides compute).
struct DshtParams {
  double rate_hz = 20.0;              ///< hyperplanes per second: window δ = 1 / rate [Hz], >= 20
  double plane_margin_m = 1e-3;       ///< TimedPlanes for the optimiser are moved this far into the own side [m], >= 0
  double min_gap_m = 1e-6;            ///< swept boxes closer than this get no hyperplane: the DSHT is not formed [m], > 0
  double check_tolerance_m = 1e-9;    ///< a control point passes a plane when n·c + d + |n|·h <= -this (covers rounding) [m], >= 0
  int max_windows = 600;              ///< longest DSHT (600 = 30 s at 20 Hz); longer horizons are not formed, >= 2
  int max_held_per_teammate = 8;      ///< DSHTs held per teammate (bounded memory and rows), >= 2
  int plan_history = 8;               ///< own and received plans kept per robot, to compute DSHTs named in messages, >= 1
  /// Plans whose boxes swept over the whole plans are more than this far apart get a one-plane
  /// DSHT (the separator of those two boxes, for all time) instead of one plane per window [m],
  /// 0 (off) or >= min_gap_m. Keep it above twice the distance from a robot to the farthest
  /// point its next few plans can reach (MH: the planning region's half diagonal plus the box),
  /// so that such a plane stays outside every plan region while it is in force.
  double far_gap_m = 15.0;

  /// The window δ in integer nanoseconds (the grid all robots share).
  TimeNs window_ns() const { return static_cast<TimeNs>(std::llround(1e9 / rate_hz)); }

  template <class V>
  void visit_fields(V& v) {
    v.field("rate_hz", rate_hz, "DSHT hyperplanes per second (window = 1 / rate) [Hz]", range::in(20.0, 1000.0));
    v.field("plane_margin_m", plane_margin_m, "DSHT rows moved this far into the own side [m]", range::in(0.0, 1e3));
    v.field("min_gap_m", min_gap_m, "swept boxes closer than this form no DSHT [m]", range::in_open_closed(0.0, 1e3));
    v.field("check_tolerance_m", check_tolerance_m, "tolerance of the DSHT satisfaction check [m]", range::in(0.0, 1.0));
    v.field("max_windows", max_windows, "longest DSHT in windows", range::in(2, 1e5));
    v.field("max_held_per_teammate", max_held_per_teammate, "DSHTs held per teammate", range::in(2, 1000));
    v.field("plan_history", plan_history, "own and received plans kept per robot", range::in(1, 1000));
    v.field("far_gap_m", far_gap_m, "plans whose whole swept boxes are this far apart get a one-plane DSHT (0: off) [m]",
            range::in(0.0, 1e6));
  }
};

/// floor(a / b) for b > 0, also for negative a.
constexpr TimeNs floor_div(TimeNs a, TimeNs b) { return a >= 0 ? a / b : -((-a + b - 1) / b); }

/// One DSHT as seen by one robot: planes[k] holds for [first_ns + kδ, first_ns + (k+1)δ], the
/// last one for ever after its start (both robots hold their last points by then). The robot
/// keeps its box on the own side n·x + d <= 0 of each.
template <typename T, unsigned DIM>
struct Dsht {
  MhPlanId own_plan = 0;    ///< this robot's plan it was computed from
  MhPlanId other_plan = 0;  ///< the teammate's plan it was computed from
  TimeNs first_ns = 0;      ///< start of window 0, on the grid [ns]
  TimeNs window_ns = 1;     ///< δ [ns], > 0
  bool far = false;         ///< formed from plans at least far_gap_m apart: one plane, for all time
  std::vector<Hyperplane<T, DIM>> planes;  ///< own side; non-empty when formed

  std::size_t size() const { return planes.size(); }
  TimeNs window_begin(std::size_t k) const { return first_ns + static_cast<TimeNs>(k) * window_ns; }
  /// End of window k; the last window never ends.
  TimeNs window_end(std::size_t k) const {
    return k + 1 >= planes.size() ? std::numeric_limits<TimeNs>::max() : window_begin(k + 1);
  }
  /// The window holding time t (clamped: 0 before the first window, the last after its start).
  std::size_t window_index(TimeNs t) const {
    if (t <= first_ns || planes.empty()) return 0;
    const std::size_t k = static_cast<std::size_t>((t - first_ns) / window_ns);
    return std::min(k, planes.size() - 1);
  }
  const Hyperplane<T, DIM>& plane_at(TimeNs t) const { return planes[window_index(t)]; }
};

/// Why a DSHT was not formed.
enum class DshtBuild : std::uint8_t {
  Ok,
  TooClose,  ///< in some window the two swept boxes are closer than min_gap_m (no separator)
  TooLong,   ///< the horizon needs more than max_windows windows
  Invalid,   ///< empty trajectory or bad parameters
};

constexpr const char* to_string(DshtBuild b) {
  switch (b) {
    case DshtBuild::Ok: return "ok";
    case DshtBuild::TooClose: return "too_close";
    case DshtBuild::TooLong: return "too_long";
    case DshtBuild::Invalid: return "invalid";
  }
  return "unknown";
}

/// The box of a robot (its box in its own frame: `shape`) following `traj`, swept over the grid
/// window [w0, w1]: the box every DSHT computed from this trajectory uses for that window.
template <typename T, unsigned DIM>
AlignedBox<T, DIM> window_sweep(const TimedTrajectory<T, DIM>& traj, const AlignedBox<T, DIM>& shape, TimeNs w0,
                                TimeNs w1) {
  return swept_box<T, DIM>(shape, traj.curve, traj.local_time(w0), traj.local_time(w1));
}

/// The window sweeps of one trajectory, kept across DSHTs. The grid is absolute, so every DSHT
/// computed from a trajectory (one per teammate, for each own plan and each received plan) needs
/// the same box for a window whoever the other robot is: computed on first use, then reused
/// (the stored box is the value window_sweep returns, so the DSHTs are the same bit for bit).
/// The owner names the trajectory with bind(); one cache serves one robot's box.
template <typename T, unsigned DIM>
class WindowSweeps {
 public:
  using Box = AlignedBox<T, DIM>;

  /// Holds the sweeps of the trajectory named `key` (e.g. its plan id) from now on: those of any
  /// other key are forgotten. Returns *this.
  WindowSweeps& bind(std::uint64_t key) {
    if (!bound_ || key != key_) {
      boxes_.clear();
      key_ = key;
      bound_ = true;
    }
    return *this;
  }

  /// A DSHT from window `first` on (on the grid of `delta`) is about to be computed. The later
  /// DSHTs of a trajectory mostly start no earlier (the teammates' later plans start later), so
  /// the windows before `first` are dropped: the cache holds about one DSHT's windows, however
  /// long the trajectory is kept. (A DSHT starting earlier gets its windows before the cache's
  /// computed directly.)
  void start_at(TimeNs first, TimeNs delta) {
    if (boxes_.empty() || delta != delta_ || (first - origin_) % delta != 0) {
      boxes_.clear();
      origin_ = first;
      delta_ = delta;
    } else if (first > origin_) {
      const std::size_t n = std::min(boxes_.size(), static_cast<std::size_t>((first - origin_) / delta));
      boxes_.erase(boxes_.begin(), boxes_.begin() + static_cast<std::ptrdiff_t>(n));
      origin_ = first;
    }
  }

  /// window_sweep(traj, shape, w0, w0 + delta) for the bound trajectory, w0 = first + k delta
  /// (k >= 0) after start_at(first, delta).
  Box get(const TimedTrajectory<T, DIM>& traj, const Box& shape, TimeNs w0) {
    if (w0 < origin_ || (w0 - origin_) % delta_ != 0) return window_sweep(traj, shape, w0, w0 + delta_);
    const std::size_t i = static_cast<std::size_t>((w0 - origin_) / delta_);
    // Empty boxes mark windows not computed yet (a sweep is never empty; if one were, it would
    // only be computed again).
    if (i >= boxes_.size()) boxes_.resize(i + 1, Box::empty());
    if (boxes_[i].is_empty()) boxes_[i] = window_sweep(traj, shape, w0, w0 + delta_);
    return boxes_[i];
  }

 private:
  std::uint64_t key_ = 0;
  bool bound_ = false;
  TimeNs origin_ = 0, delta_ = 1;
  std::vector<Box> boxes_;  ///< window origin_ + i delta_
};

/// The box a robot (box half extents `half`) following `traj` occupies at some time: the box
/// around all control points grown by the robot's box (it holds its first point before the start
/// and its last after the end, both control points).
template <typename T, unsigned DIM>
AlignedBox<T, DIM> plan_sweep(const TimedTrajectory<T, DIM>& traj, const VectorDIM<T, DIM>& half) {
  const AlignedBox<T, DIM> hull = traj.curve.bounding_box();
  return AlignedBox<T, DIM>(hull.min - half, hull.max + half);
}

/// Computes the DSHT between `own` (box half extents own_half) and `other`, own side first.
/// - Far plans (params.far_gap_m > 0 and the two plan_sweeps more than far_gap_m apart): one
///   plane, the max-margin separator of the two plan_sweeps, in force from the later start
///   (rounded down to the grid) for ever; `out.far` is set.
/// - Otherwise, for every window of the grid from the later start (rounded down to the grid) to
///   the first grid time at which both hold their last points, the max-margin separator of the
///   two swept boxes.
/// compute_dsht(b, a) is compute_dsht(a, b) with every plane flipped, bit for bit (the separator
/// is antisymmetric, its verdict symmetric, and the swept boxes do not depend on the order).
/// `out.planes` keeps its storage; on failure it is left empty. `own_sweeps` / `other_sweeps`
/// (optional) are the trajectories' cached window sweeps (WindowSweeps, bound to them); the
/// result is the same with or without.
template <typename T, unsigned DIM>
DshtBuild compute_dsht(const TimedTrajectory<T, DIM>& own, const VectorDIM<T, DIM>& own_half,
                       const TimedTrajectory<T, DIM>& other, const VectorDIM<T, DIM>& other_half,
                       const DshtParams& params, Dsht<T, DIM>& out, WindowSweeps<T, DIM>* own_sweeps = nullptr,
                       WindowSweeps<T, DIM>* other_sweeps = nullptr) {
  out.planes.clear();
  out.far = false;
  const TimeNs delta = params.window_ns();
  if (own.curve.empty() || other.curve.empty() || delta <= 0 || params.max_windows < 2) return DshtBuild::Invalid;
  const TimeNs first = floor_div(std::max(own.start_ns, other.start_ns), delta) * delta;
  out.first_ns = first;
  out.window_ns = delta;
  if (params.far_gap_m > 0) {
    if (const auto plane = separating_hyperplane<T, DIM>(plan_sweep(own, own_half), plan_sweep(other, other_half),
                                                         T(params.far_gap_m))) {
      out.planes.push_back(*plane);
      out.far = true;
      return DshtBuild::Ok;
    }
  }
  const TimeNs end = std::max(own.end_ns(), other.end_ns());
  const TimeNs last = std::max(first, (floor_div(end - 1, delta) + 1) * delta);  // first grid time >= end
  const TimeNs windows = (last - first) / delta + 1;
  if (windows > params.max_windows) return DshtBuild::TooLong;
  const AlignedBox<T, DIM> own_shape(-own_half, own_half), other_shape(-other_half, other_half);
  if (own_sweeps) own_sweeps->start_at(first, delta);
  if (other_sweeps) other_sweeps->start_at(first, delta);
  for (TimeNs k = 0; k < windows; ++k) {
    const TimeNs w0 = first + k * delta, w1 = w0 + delta;
    const auto a = own_sweeps ? own_sweeps->get(own, own_shape, w0) : window_sweep(own, own_shape, w0, w1);
    const auto b = other_sweeps ? other_sweeps->get(other, other_shape, w0) : window_sweep(other, other_shape, w0, w1);
    const auto plane = separating_hyperplane<T, DIM>(a, b, T(params.min_gap_m));
    if (!plane) {
      out.planes.clear();
      return DshtBuild::TooClose;
    }
    out.planes.push_back(*plane);
  }
  return DshtBuild::Ok;
}

namespace detail {

/// True when every control point of `curve` over curve times [lo, hi] (hi may be +inf) passes
/// `plane` (already shifted for the robot's box): n·c + d <= -tolerance. The curve holds its
/// first / last point outside [0, duration]; those points are control points of the first /
/// last piece, so they are covered. `piece_boxes` are the pieces' control-point boxes (a quick
/// accept: sub-curve control points lie in the piece's hull).
template <typename T, unsigned DIM>
bool curve_passes(const PiecewiseCurve<T, DIM>& curve, const std::vector<AlignedBox<T, DIM>>& piece_boxes,
                  const Hyperplane<T, DIM>& plane, T lo, T hi, T tolerance) {
  const T duration = curve.duration();
  const std::size_t n = curve.num_pieces();
  if (lo >= duration) {
    const auto& p = curve.piece(n - 1);
    return plane.signed_distance(p.control_point(p.degree())) <= -tolerance;
  }
  const std::size_t first = lo <= T(0) ? 0 : curve.piece_index(lo);
  for (std::size_t i = first; i < n; ++i) {
    const T start = curve.piece_start(i);
    const auto& piece = curve.piece(i);
    const T stop = start + piece.duration();
    if (i > first && start > hi) break;
    if (plane.max_signed_distance(piece_boxes[i]) <= -tolerance) continue;
    const auto sub = piece.sub_curve(std::max(lo, start) - start, std::min(hi, stop) - start);
    const auto& cps = sub.control_points();
    for (int c = 0; c < cps.cols(); ++c)
      if (!(plane.signed_distance(cps.col(c)) <= -tolerance)) return false;
    if (stop > hi) break;
  }
  return true;
}

}  // namespace detail

/// Scratch for trajectory_satisfies (the pieces' control-point boxes).
template <typename T, unsigned DIM>
struct SatisfactionScratch {
  std::vector<AlignedBox<T, DIM>> piece_boxes;
};

/// True when a robot with box half extents `half` following `traj` keeps its box on the own
/// side of every plane of `dsht` at every time from `from_ns` on, with `tolerance` to spare
/// (a sufficient test: all control points of the sub-curve over each window, convex-hull
/// property). Windows that end before from_ns are not checked.
template <typename T, unsigned DIM>
bool trajectory_satisfies(const Dsht<T, DIM>& dsht, const TimedTrajectory<T, DIM>& traj, const VectorDIM<T, DIM>& half,
                          TimeNs from_ns, T tolerance, SatisfactionScratch<T, DIM>& scratch) {
  if (dsht.planes.empty() || traj.curve.empty()) return false;
  scratch.piece_boxes.clear();
  for (const auto& p : traj.curve.pieces()) scratch.piece_boxes.push_back(p.bounding_box());
  const std::size_t n = dsht.size();
  std::size_t k = dsht.window_index(from_ns);
  TimeNs lo_ns = from_ns;  // the first run starts at from_ns (also when that is before window 0)
  while (k < n) {
    // A run of bit-identical planes is checked once over its union.
    std::size_t m = k + 1;
    while (m < n && dsht.planes[m].normal == dsht.planes[k].normal && dsht.planes[m].offset == dsht.planes[k].offset) ++m;
    const T lo = traj.local_time(lo_ns);
    const T hi = m >= n ? std::numeric_limits<T>::infinity() : traj.local_time(dsht.window_begin(m));
    if (!detail::curve_passes(traj.curve, scratch.piece_boxes, dsht.planes[k].shifted_for_box(half), lo, hi, tolerance))
      return false;
    k = m;
    if (k < n) lo_ns = dsht.window_begin(k);
  }
  return true;
}

/// The plan-local end given to the last (persistent) window's TimedPlane: past any plan's end, so
/// the optimiser applies it to the plan's final point [s].
constexpr double kDshtPersistentWindowEnd_s = 1.0e6;

/// Optional redundancy filter for TimedPlanes: the new plan starts at `position` and moves at
/// most `max_speed_mps` per axis for at most `max_duration_s` (then holds). A plane that such a
/// plan cannot reach within its window is left out. If the plan breaks these bounds, the agent's
/// check at DshtAgent::on_plan_success rejects it (a plan failure, never a safety loss).
template <typename T, unsigned DIM>
struct RowFilter {
  VectorDIM<T, DIM> position = VectorDIM<T, DIM>::Zero();     ///< plan start position [m]
  VectorDIM<T, DIM> max_speed_mps = VectorDIM<T, DIM>::Zero(); ///< per-axis bound on |velocity| [m/s], >= 0
  T max_duration_s = T(10);                                    ///< longest plan [s], > 0
};

/// Appends the TimedPlanes of `dsht` for a new plan that starts at `plan_start_ns`: one per run
/// of bit-identical planes over windows that end after the start, with times in the plan's
/// local time (the window containing the start begins at 0, the last one ends at
/// kDshtPersistentWindowEnd_s), each plane moved `margin` into the own side, source Dsht.
/// Returns the number appended.
template <typename T, unsigned DIM>
std::size_t append_timed_planes(const Dsht<T, DIM>& dsht, TimeNs plan_start_ns, T margin, std::uint32_t group,
                                const VectorDIM<T, DIM>& half, const RowFilter<T, DIM>* filter,
                                std::vector<TimedPlane<T, DIM>>& out) {
  const std::size_t n = dsht.size();
  std::size_t added = 0;
  const std::size_t k_first = dsht.window_index(plan_start_ns);
  std::size_t k = k_first;
  while (k < n) {
    std::size_t m = k + 1;
    while (m < n && dsht.planes[m].normal == dsht.planes[k].normal && dsht.planes[m].offset == dsht.planes[k].offset) ++m;
    TimedPlane<T, DIM> tp;
    tp.plane = dsht.planes[k];
    tp.plane.offset += margin;
    tp.t0 = k == k_first ? T(0) : static_cast<T>(ns_to_seconds(dsht.window_begin(k) - plan_start_ns));
    tp.t1 = m >= n ? T(kDshtPersistentWindowEnd_s) : static_cast<T>(ns_to_seconds(dsht.window_begin(m) - plan_start_ns));
    tp.source = TimedPlaneSource::Dsht;
    tp.group = group;
    bool keep = true;
    if (filter != nullptr) {
      const T reach_t = std::min(tp.t1, filter->max_duration_s);
      const VectorDIM<T, DIM> r = filter->max_speed_mps * reach_t + half;
      keep = tp.plane.max_signed_distance(AlignedBox<T, DIM>(filter->position - r, filter->position + r)) > T(0);
    }
    if (keep) {
      out.push_back(tp);
      ++added;
    }
    k = m;
  }
  return added;
}

/// The search's DSHT term (SearchCost::dsht_violations): the number of held hyperplanes (DSHT,
/// window) that a candidate segment's swept box crosses during the window. Additive along a
/// path (each edge covers its own time interval), so the annotation is unused. Time dependent:
/// the count depends on when the segment is flown.
template <typename T, unsigned DIM>
class DshtEvaluator final : public EdgeEvaluator<T, DIM> {
 public:
  using Vector = VectorDIM<T, DIM>;
  using Box = AlignedBox<T, DIM>;

  /// `held` (pointers must stay valid while the evaluator is used) are the DSHTs the new plan
  /// must respect, the plan starts at plan_start_ns, the robot's box has half extents `half`.
  /// DSHTs none of whose planes reach into `region` (grown by the box) are skipped: the search
  /// never leaves its region. Pass an empty region (AlignedBox::empty()) to keep all.
  void reset(const std::vector<const Dsht<T, DIM>*>& held, TimeNs plan_start_ns, const Vector& half, const Box& region) {
    held_.clear();
    start_ns_ = plan_start_ns;
    shape_ = Box(-half, half);
    local_valid_ = false;
    const bool filter = !region.is_empty();
    const Box reach = filter ? region.inflated(half) : region;
    for (const auto* d : held) {
      if (d == nullptr || d->planes.empty()) continue;
      bool relevant = !filter;
      for (std::size_t k = d->window_index(plan_start_ns); !relevant && k < d->size(); ++k)
        relevant = d->planes[k].max_signed_distance(reach) > T(0);
      if (relevant) held_.push_back(d);
    }
  }

  /// Edges that start at the point and time of the previous one, stay within `radius_m` of that
  /// point (per axis) and end at most `duration_s` later (the FORWARD and WAIT moves of one
  /// expanded node) are tested against only the planes that reach that neighbourhood over that
  /// time, found once per start. 0: off. extend() gives the same counts either way.
  void set_local_edges(T radius_m, T duration_s) {
    local_radius_ = radius_m;
    local_duration_ = duration_s;
    local_valid_ = false;
  }

  std::uint32_t begin_search() override { return 0; }

  std::uint32_t extend(std::uint32_t parent, const SearchSegment<T, DIM>& s, SearchCost<T>& cost) override {
    cost.dsht_violations += local_radius_ > T(0) ? local_violations(s) : violations(s);
    return parent;
  }

  bool time_dependent() const override { return !held_.empty(); }

  /// Held hyperplanes the robot's box crosses along segment s (times in the plan's local time).
  std::int64_t violations(const SearchSegment<T, DIM>& s) const {
    const Edge e = edge(s);
    std::int64_t count = 0;
    for (const auto* d : held_) {
      const std::size_t k_end = d->window_index(e.b);
      for (std::size_t k = d->window_index(e.a); k <= k_end; ++k)
        count += crosses(e, d->planes[k], d->window_begin(k), d->window_end(k));
    }
    return count;
  }

  std::size_t num_relevant() const { return held_.size(); }

 private:
  // A segment with its times on the DSHTs' clock and the box swept along all of it.
  struct Edge {
    SearchSegment<T, DIM> s;
    TimeNs a, b;  ///< [s.t0, s.t1] in absolute time (b >= a)
    T span;
    Box whole;
  };
  Edge edge(const SearchSegment<T, DIM>& s) const {
    Edge e;
    e.s = s;
    e.a = start_ns_ + seconds_to_ns(static_cast<double>(s.t0));
    e.b = std::max(e.a, start_ns_ + seconds_to_ns(static_cast<double>(s.t1)));
    e.span = s.t1 - s.t0;
    e.whole = swept_box<T, DIM>(shape_, s.from, s.to);
    return e;
  }

  // Does the robot's box cross `plane` during its window [w0, w1] (which overlaps the edge's)?
  bool crosses(const Edge& e, const Hyperplane<T, DIM>& plane, TimeNs w0, TimeNs w1) const {
    // The box swept over the whole segment contains the box swept over any part of it, so a
    // plane it stays clear of (by more than rounding) is not crossed in any window: the exact
    // per-window test below runs only for planes the whole segment's box reaches (most do not).
    if (plane.max_signed_distance(e.whole) < -kClearOfRounding) return false;
    // Part of the segment inside the window (linear in time between its end points).
    const TimeNs lo = std::max(e.a, w0);
    const TimeNs hi = std::min(e.b, w1);
    const auto& s = e.s;
    const T u0 = e.span > T(0) ? std::clamp(static_cast<T>(ns_to_seconds(lo - e.a)) / e.span, T(0), T(1)) : T(0);
    const T u1 = e.span > T(0) ? std::clamp(static_cast<T>(ns_to_seconds(hi - e.a)) / e.span, T(0), T(1)) : T(0);
    const Vector p0 = s.from + u0 * (s.to - s.from), p1 = s.from + u1 * (s.to - s.from);
    return plane.max_signed_distance(swept_box<T, DIM>(shape_, p0, p1)) > T(0);
  }

  // violations(s) through the planes near s's start (set_local_edges). The planes of the edge's
  // windows left out of the list are clear of the neighbourhood's box by more than rounding; the
  // edge's swept box lies in that box, and so does each window's part of it (up to rounding), so
  // those planes are not crossed: the count is violations(s)'s. Edges that leave the
  // neighbourhood or its time fall back to violations(s).
  std::int64_t local_violations(const SearchSegment<T, DIM>& s) {
    if (!local_valid_ || !(s.from == local_from_) || s.t0 != local_t0_) find_local_planes(s.from, s.t0);
    const Edge e = edge(s);
    if (e.b > local_b_ || !local_area_.contains(e.whole)) return violations(s);
    std::int64_t count = 0;
    for (const LocalPlane& lp : local_planes_)
      if (lp.first_end <= e.b) count += crosses(e, *lp.plane, lp.w0, lp.w1);
    return count;
  }

  // The planes of the windows from t0 over local_duration_ that reach the box around `from`.
  void find_local_planes(const Vector& from, T t0) {
    local_valid_ = true;
    local_from_ = from;
    local_t0_ = t0;
    local_area_ = swept_box<T, DIM>(shape_, from, from).inflated(local_radius_);
    // (A little more time than the moves take, so that rounding keeps them inside.)
    const TimeNs a = start_ns_ + seconds_to_ns(static_cast<double>(t0));
    local_b_ = std::max(a, start_ns_ + seconds_to_ns(static_cast<double>(t0 + local_duration_ * (T(1) + T(1e-9)))));
    local_planes_.clear();
    for (const auto* d : held_) {
      const std::size_t k_end = d->window_index(local_b_);
      for (std::size_t k = d->window_index(a); k <= k_end; ++k) {
        if (d->planes[k].max_signed_distance(local_area_) < -kClearOfRounding) continue;
        // Window k is among an edge's (from window_index(a) to window_index(b)) iff k == 0 or it
        // begins by b (integer arithmetic of window_index).
        const TimeNs first_end = k == 0 ? std::numeric_limits<TimeNs>::min() : d->window_begin(k);
        local_planes_.push_back({&d->planes[k], first_end, d->window_begin(k), d->window_end(k)});
      }
    }
  }

  // Far above the rounding of a signed distance in a workspace of tens of metres (~1e-14 m),
  // far below any clearance that matters.
  static constexpr T kClearOfRounding = T(1e-9);
  struct LocalPlane {
    const Hyperplane<T, DIM>* plane;
    TimeNs first_end;  ///< the window is an edge's when the edge ends (b) at or after this
    TimeNs w0, w1;     ///< the window
  };
  std::vector<const Dsht<T, DIM>*> held_;
  TimeNs start_ns_ = 0;
  Box shape_;
  T local_radius_ = T(0), local_duration_ = T(0);
  bool local_valid_ = false;
  Vector local_from_ = Vector::Zero();
  T local_t0_ = T(0);
  TimeNs local_b_ = 0;
  Box local_area_;
  std::vector<LocalPlane> local_planes_;
};

extern template struct Dsht<double, 3>;
extern template struct Dsht<double, 2>;
extern template DshtBuild compute_dsht<double, 3>(const TimedTrajectory<double, 3>&, const VectorDIM<double, 3>&,
                                                  const TimedTrajectory<double, 3>&, const VectorDIM<double, 3>&,
                                                  const DshtParams&, Dsht<double, 3>&, WindowSweeps<double, 3>*,
                                                  WindowSweeps<double, 3>*);
extern template DshtBuild compute_dsht<double, 2>(const TimedTrajectory<double, 2>&, const VectorDIM<double, 2>&,
                                                  const TimedTrajectory<double, 2>&, const VectorDIM<double, 2>&,
                                                  const DshtParams&, Dsht<double, 2>&, WindowSweeps<double, 2>*,
                                                  WindowSweeps<double, 2>*);
extern template bool trajectory_satisfies<double, 3>(const Dsht<double, 3>&, const TimedTrajectory<double, 3>&,
                                                     const VectorDIM<double, 3>&, TimeNs, double,
                                                     SatisfactionScratch<double, 3>&);
extern template bool trajectory_satisfies<double, 2>(const Dsht<double, 2>&, const TimedTrajectory<double, 2>&,
                                                     const VectorDIM<double, 2>&, TimeNs, double,
                                                     SatisfactionScratch<double, 2>&);
extern template class DshtEvaluator<double, 3>;
extern template class DshtEvaluator<double, 2>;

}  // namespace mrnav::mh
