// Long-horizon planner: inflated grid from the static map, A*, shortcutting, timing (see
// mrnav/lh/desired_trajectory.hpp), and the robot-side deadlock rule.
#include "mrnav/lh/desired_trajectory.hpp"

#include <algorithm>
#include <cmath>

namespace mrnav::lh {
namespace {

using Vector3 = Eigen::Vector3d;
using map::Box3;

/// Conservative rounding margin in cells when marking inflated obstacles.
constexpr double kCellEps = 1e-9;
/// Bounds tolerance for positions on the workspace boundary [m].
constexpr double kBoundsTol = 1e-9;
/// Most candidate cells tested with a sweep when snapping a start or goal.
constexpr std::size_t kMaxSnapChecks = 64;

bool inside(const Box3& b, const Vector3& p) { return b.inflated(kBoundsTol).contains(p); }

}  // namespace

LongHorizonPlanner::LongHorizonPlanner(const map::StaticMap& map, const Box3& workspace, const Box3& robot_box,
                                       const LongHorizonParams& params)
    : map_(&map), workspace_(workspace), robot_box_(robot_box), params_(params) {
  params_.validate();
  if (!workspace.min.allFinite() || !workspace.max.allFinite() || workspace.is_empty())
    throw std::invalid_argument("LongHorizonPlanner: the workspace must be a finite, non-empty box");
  if (!robot_box.min.allFinite() || !robot_box.max.allFinite() || robot_box.is_empty())
    throw std::invalid_argument("LongHorizonPlanner: the robot box must be a finite, non-empty box");
  position_bounds_ = Box3(workspace.min - robot_box.min, workspace.max - robot_box.max);
  if (position_bounds_.is_empty())
    throw std::invalid_argument("LongHorizonPlanner: the robot box does not fit in the workspace");
  res_ = params_.resolution_m;
  Cell n;
  for (int k = 0; k < 3; ++k) {
    const double size = position_bounds_.max[k] - position_bounds_.min[k];
    const double cells = std::floor(size / res_ + kCellEps);
    if (!(cells < 2147483647.0)) throw std::invalid_argument("LongHorizonPlanner: grid too large");
    n[k] = std::max(1, static_cast<int>(cells));
    // Centre the cells in the position bounds (cells then lie inside them).
    origin_[k] = position_bounds_.min[k] + 0.5 * (size - n[k] * res_);
  }
  grid_.reset(n.x(), n.y(), n.z());
  rebuild();
}

void LongHorizonPlanner::rebuild() {
  grid_.clear();
  const Vector3 lo_ext = robot_box_.min.array() - params_.clearance_m;
  const Vector3 hi_ext = robot_box_.max.array() + params_.clearance_m;
  for (const Box3& o : map_->known_boxes()) {
    // Positions whose grown robot box overlaps o's interior: the open box (o.min - hi, o.max - lo).
    const Vector3 l = ((o.min - hi_ext - origin_) / res_).array() - kCellEps;
    const Vector3 u = ((o.max - lo_ext - origin_) / res_).array() + kCellEps;
    Cell a, b;
    bool outside = false;
    for (int k = 0; k < 3; ++k) {
      const double fl = std::floor(l[k]);
      const double cu = std::ceil(u[k]) - 1.0;
      if (cu < 0.0 || fl > grid_.size()[k] - 1.0) outside = true;
      a[k] = static_cast<int>(std::max(fl, 0.0));
      b[k] = static_cast<int>(std::min(cu, grid_.size()[k] - 1.0));
    }
    if (!outside) grid_.block_range(a, b);
  }
  // Extruded: every column all free or all blocked; then one layer holds the whole problem.
  extruded_ = true;
  planar_grid_.reset(grid_.nx(), grid_.ny(), 1);
  for (int y = 0; y < grid_.ny(); ++y)
    for (int x = 0; x < grid_.nx(); ++x) {
      const bool b0 = grid_.blocked(Cell(x, y, 0));
      planar_grid_.set_blocked(Cell(x, y, 0), b0);
      for (int z = 1; z < grid_.nz() && extruded_; ++z)
        if (grid_.blocked(Cell(x, y, z)) != b0) extruded_ = false;
    }
  map_revision_ = map_->revision();
  built_ = true;
}

Cell LongHorizonPlanner::cell_of(const Vector3& p) const {
  Cell c;
  for (int k = 0; k < 3; ++k) {
    const double i = std::floor((p[k] - origin_[k]) / res_);
    c[k] = static_cast<int>(std::clamp(i, 0.0, grid_.size()[k] - 1.0));
  }
  return c;
}

bool LongHorizonPlanner::sweep_free(const Vector3& a, const Vector3& b, bool with_clearance) const {
  const Vector3 offset = robot_box_.center();
  Vector3 half = robot_box_.half_extents();
  if (with_clearance) half.array() += params_.clearance_m;
  return map_->segment_free(a + offset, b + offset, half);
}

bool LongHorizonPlanner::snap(const Vector3& p, const Cell& from, bool is_goal, Cell& out) {
  const int r = static_cast<int>(std::ceil(params_.snap_radius_m / res_));
  const Cell lo = (from.array() - r).matrix().cwiseMax(Cell::Zero());
  const Cell hi = (from.array() + r).matrix().cwiseMin(grid_.size() - Cell::Ones());
  const double max_dist = params_.snap_radius_m + res_;
  candidates_.clear();
  for (int z = lo.z(); z <= hi.z(); ++z)
    for (int y = lo.y(); y <= hi.y(); ++y)
      for (int x = lo.x(); x <= hi.x(); ++x) {
        const Cell c(x, y, z);
        if (grid_.blocked(c)) continue;
        const double d = (cell_center(c) - p).norm();
        if (d <= max_dist) candidates_.emplace_back(d, grid_.index(c));
      }
  if (candidates_.empty()) return false;
  std::sort(candidates_.begin(), candidates_.end());
  const std::size_t checks = std::min(candidates_.size(), kMaxSnapChecks);
  for (std::size_t i = 0; i < checks; ++i) {
    const Cell c = grid_.cell(candidates_[i].second);
    if (sweep_free(p, cell_center(c), false)) {
      out = c;
      return true;
    }
  }
  if (is_goal) return false;
  out = grid_.cell(candidates_.front().second);  // leave towards the nearest free cell anyway
  return true;
}

void LongHorizonPlanner::shortcut(std::vector<Vector3>& w) const {
  if (w.size() <= 2) return;
  std::size_t kept = 1;  // w[0] stays
  std::size_t i = 0;
  while (i + 1 < w.size()) {
    std::size_t j = i + 1;
    while (j + 1 < w.size() && sweep_free(w[i], w[j + 1], true)) ++j;
    w[kept++] = w[j];
    i = j;
  }
  w.resize(kept);
}

Status LongHorizonPlanner::plan(const Vector3& start, const Vector3& goal, LongHorizonResult& out) {
  out.desired_trajectory.clear();
  out.waypoints.clear();
  out.length_m = out.grid_cost_m = 0.0;
  out.expansions = 0;
  out.straight = out.planar = out.start_snapped = out.goal_snapped = false;
  auto fail = [&out](Status s) { return out.status = s; };
  if (!start.allFinite() || !goal.allFinite()) return fail(Status::InvalidInput);
  if (!inside(position_bounds_, goal)) return fail(Status::InvalidInput);
  if (!built_ || map_->revision() != map_revision_) rebuild();
  if (!map_->box_free(robot_box_.translated(goal))) return fail(Status::NoPath);

  std::vector<Vector3>& w = out.waypoints;
  if (params_.direct_if_free && inside(position_bounds_, start) && sweep_free(start, goal, true)) {
    out.straight = true;
    w.push_back(start);
    if (goal != start) w.push_back(goal);
  } else {
    Cell cs = cell_of(start), cg = cell_of(goal);
    if (grid_.blocked(cs)) {
      if (!snap(start, cs, false, cs)) return fail(Status::NoPath);
      out.start_snapped = true;
    }
    if (grid_.blocked(cg)) {
      if (!snap(goal, cg, true, cg)) return fail(Status::NoPath);
      out.goal_snapped = true;
    }
    out.planar = params_.planar_if_extruded && extruded_ && grid_.nz() > 1;
    const auto max_exp = static_cast<std::size_t>(params_.max_expansions);
    const Status s = out.planar
                         ? astar_.search(planar_grid_, Cell(cs.x(), cs.y(), 0), Cell(cg.x(), cg.y(), 0),
                                         params_.connectivity, max_exp, path_)
                         : astar_.search(grid_, cs, cg, params_.connectivity, max_exp, path_);
    out.expansions = path_.expansions;
    if (s != Status::Ok) return fail(s);
    out.grid_cost_m = path_.cost * res_;

    // Corners of the cell path (collinear runs merged), between the true start and goal.
    const std::vector<Cell>& cells = path_.cells;
    w.push_back(start);
    for (std::size_t i = 0; i < cells.size(); ++i) {
      const bool corner = i == 0 || i + 1 == cells.size() || (cells[i] - cells[i - 1]) != (cells[i + 1] - cells[i]);
      if (corner) w.push_back(cell_center(cells[i]));
    }
    w.push_back(goal);
    if (out.planar) {
      // Lift the layer path: z goes linearly from the start's to the goal's along the horizontal
      // length. Every column on the path is free at every height, so the lifted path is free.
      double total = 0.0;
      for (std::size_t i = 1; i < w.size(); ++i) total += (w[i] - w[i - 1]).head<2>().norm();
      double s_xy = 0.0;
      for (std::size_t i = 1; i + 1 < w.size(); ++i) {
        s_xy += (w[i] - w[i - 1]).head<2>().norm();
        const double z = total > 0.0 ? start.z() + (goal.z() - start.z()) * (s_xy / total) : start.z();
        w[i].z() = std::clamp(z, position_bounds_.min.z(), position_bounds_.max.z());
      }
    }
    if (params_.shortcut) shortcut(w);
  }

  // Drop repeated points, then time the segments at the desired speed.
  std::size_t kept = 1;
  for (std::size_t i = 1; i < w.size(); ++i)
    if (w[i] != w[kept - 1]) w[kept++] = w[i];
  w.resize(kept);
  for (std::size_t i = 1; i < w.size(); ++i) out.length_m += (w[i] - w[i - 1]).norm();
  out.desired_trajectory = DesiredTrajectory::piecewise_linear_at_speed(w, params_.desired_speed_mps);
  return out.status = Status::Ok;
}

namespace {

/// The nearest point q to p on the pieces piece, ..., piece + lookahead of `desired` (read as
/// straight segments): its piece, its parameter in [0, 1] on it and its distance to p. Ties keep
/// the earlier piece. `desired` must not be empty.
struct RoutePoint {
  std::size_t piece = 0;
  double u = 0.0;
  double distance = 0.0;
};

RoutePoint nearest_on_route(const DesiredTrajectory& desired, const Eigen::Vector3d& p, std::size_t piece,
                            std::size_t lookahead) {
  const std::size_t n = desired.num_pieces();
  piece = std::min(piece, n - 1);
  const std::size_t last = std::min(n - 1, piece + lookahead);
  RoutePoint best{piece, 0.0, std::numeric_limits<double>::infinity()};
  for (std::size_t k = piece; k <= last; ++k) {
    const auto& c = desired.piece(k);
    const Vector3 a = c.control_point(0);
    const Vector3 d = c.control_point(c.degree()) - a;
    const double len2 = d.squaredNorm();
    const double t = len2 > 0.0 ? std::clamp((p - a).dot(d) / len2, 0.0, 1.0) : 0.0;
    const double dist = (p - (a + t * d)).norm();
    if (dist < best.distance) best = RoutePoint{k, t, dist};
  }
  return best;
}

double chord(const DesiredTrajectory& desired, std::size_t k) {
  const auto& c = desired.piece(k);
  return (c.control_point(c.degree()) - c.control_point(0)).norm();
}

}  // namespace

double distance_to_go(const DesiredTrajectory& desired, const Eigen::Vector3d& p, std::size_t& piece,
                      std::size_t lookahead) {
  const std::size_t n = desired.num_pieces();
  if (n == 0) return 0.0;
  const RoutePoint q = nearest_on_route(desired, p, piece, lookahead);
  double rest = (1.0 - q.u) * chord(desired, q.piece);
  for (std::size_t k = q.piece + 1; k < n; ++k) rest += chord(desired, k);
  piece = q.piece;
  return q.distance + rest;
}

double schedule_time(const DesiredTrajectory& desired, const Eigen::Vector3d& p, std::size_t& piece,
                     std::size_t lookahead) {
  if (desired.num_pieces() == 0) return 0.0;
  const RoutePoint q = nearest_on_route(desired, p, piece, lookahead);
  piece = q.piece;
  return desired.piece_start(q.piece) + q.u * desired.piece(q.piece).duration();
}

bool DeadlockDetector::update(TimeNs now, double to_go) {
  if (!started_) reset(now);
  if (!std::isfinite(best_) || to_go < best_ - params_.progress_epsilon_m) {
    best_ = to_go;
    last_progress_ = now;
    reported_ = false;
    return false;
  }
  if (!deadlocked(now)) return false;
  if (!reported_ || now - last_report_ >= seconds_to_ns(params_.repeat_s)) {
    reported_ = true;
    last_report_ = now;
    return true;
  }
  return false;
}

}  // namespace mrnav::lh
