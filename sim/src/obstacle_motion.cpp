// Kinematics of the scripted obstacle motions (obstacle_motion.hpp): the trefoil formula, straight
// flights to a point, the reflecting constant-velocity step, and the xy grid of static boxes that
// keeps the reflection test to a few boxes per step.
#include "mrnav/sim/obstacle_motion.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "mrnav/core/error.hpp"

namespace mrnav::sim {

const char* to_string(MotionKind k) {
  switch (k) {
    case MotionKind::Rotation: return "rotation";
    case MotionKind::ConstantVelocity: return "constant_velocity";
    case MotionKind::Waypoints: return "waypoints";
    case MotionKind::Trefoil: return "trefoil";
    case MotionKind::GoalSeeking: return "goal_seeking";
    case MotionKind::Interactive: return "interactive";
  }
  return "unknown";
}

double MotionParams::strength() const {
  if (repulsive_strength) return *repulsive_strength;
  return kind == MotionKind::Interactive ? 1.0 : 0.0;
}

void MotionParams::validate() const {
  if (speed_mps && (*speed_mps)[1] < (*speed_mps)[0])
    throw ConfigError("speed_mps: the maximum is below the minimum", {}, 0, 0, "speed_mps");
  if (phase_range[1] < phase_range[0])
    throw ConfigError("phase_range: the upper end is below the lower end", {}, 0, 0, "phase_range");
  if (center_min.has_value() != center_max.has_value())
    throw ConfigError("center_min and center_max go together (give both or neither)", {}, 0, 0,
                      center_min ? "center_max" : "center_min");
  if (center_min && !(center_min->array() <= center_max->array()).all())
    throw ConfigError("center_max must not be below center_min on any axis", {}, 0, 0, "center_max");
  // The knot's speed peaks at sqrt(34) s / T (at tau = 0); the same bound as every speed range.
  if (kind == MotionKind::Trefoil && kTrefoilPeakSpeed * scale_m / time_scale_s > 100.0)
    throw ConfigError("the trefoil's peak speed " + fields::format_number(kTrefoilPeakSpeed * scale_m / time_scale_s) +
                          " m/s (5.83 scale_m / time_scale_s) exceeds 100 m/s",
                      {}, 0, 0, "time_scale_s");
  if (kind == MotionKind::Interactive && !(strength() > 0.0))
    throw ConfigError("an interactive obstacle needs repulsive_strength > 0", {}, 0, 0, "repulsive_strength");
  if (kind != MotionKind::Rotation && kind != MotionKind::Interactive && repulsive_strength && *repulsive_strength > 0.0)
    throw ConfigError(std::string("repulsive_strength applies to rotation and interactive, not ") + to_string(kind), {},
                      0, 0, "repulsive_strength");
}

void ScriptedTrefoil::validate() const {
  if (kTrefoilPeakSpeed * scale_m / time_scale_s > 100.0)
    throw ConfigError("the trefoil's peak speed " + fields::format_number(kTrefoilPeakSpeed * scale_m / time_scale_s) +
                          " m/s (5.83 scale_m / time_scale_s) exceeds 100 m/s",
                      {}, 0, 0, "time_scale_s");
}

std::vector<int> motion_counts(const std::vector<MotionParams>& motions, int count) {
  std::vector<int> out(motions.size(), 0);
  std::vector<double> frac(motions.size(), 0.0);
  int given = 0;
  for (std::size_t k = 0; k < motions.size(); ++k) {
    const double exact = motions[k].share * static_cast<double>(count);
    out[k] = static_cast<int>(std::floor(exact));
    frac[k] = exact - std::floor(exact);
    given += out[k];
  }
  while (given < count && !motions.empty()) {
    std::size_t best = 0;
    for (std::size_t k = 1; k < motions.size(); ++k)
      if (frac[k] > frac[best]) best = k;
    if (!(frac[best] > 0.0)) break;  // shares summing to less than 1 leave the rest undrawn
    ++out[best];
    frac[best] = -1.0;
    ++given;
  }
  return out;
}

Eigen::Vector3d Trefoil::position(double t) const {
  const double tau = t / time_scale_s + phase;
  return center + scale_m * Eigen::Vector3d(std::sin(tau) + 2.0 * std::sin(2.0 * tau),
                                            std::cos(tau) - 2.0 * std::cos(2.0 * tau), -std::sin(3.0 * tau));
}

Eigen::Vector3d Trefoil::velocity(double t) const {
  const double tau = t / time_scale_s + phase;
  const double k = scale_m / time_scale_s;
  return k * Eigen::Vector3d(std::cos(tau) + 4.0 * std::cos(2.0 * tau), -std::sin(tau) + 4.0 * std::sin(2.0 * tau),
                             -3.0 * std::cos(3.0 * tau));
}

bool interiors_overlap(const Box3& a, const Box3& b) {
  return (a.min.array() < b.max.array()).all() && (b.min.array() < a.max.array()).all();
}

StaticBoxGrid::StaticBoxGrid(const Box3& workspace, const std::vector<Box3>& boxes) : boxes_(boxes) {
  origin_ = workspace.min.head<2>();
  const double lx = workspace.max.x() - workspace.min.x(), ly = workspace.max.y() - workspace.min.y();
  // About one cell per box keeps both the cell lists and the empty cells short.
  const double target = std::max(1.0, static_cast<double>(boxes.size()));
  cell_ = std::max({std::sqrt(lx * ly / target), 0.5, std::max(lx, ly) / 4096.0});
  nx_ = static_cast<int>(std::floor(lx / cell_)) + 1;
  ny_ = static_cast<int>(std::floor(ly / cell_)) + 1;
  const std::size_t cells = static_cast<std::size_t>(nx_) * static_cast<std::size_t>(ny_);
  std::vector<std::size_t> fill(cells + 1, 0);
  auto cover = [&](const Box3& b, auto&& f) {
    for (int j = column(b.min.y(), 1); j <= column(b.max.y(), 1); ++j)
      for (int i = column(b.min.x(), 0); i <= column(b.max.x(), 0); ++i)
        f(static_cast<std::size_t>(j) * static_cast<std::size_t>(nx_) + static_cast<std::size_t>(i));
  };
  for (const Box3& b : boxes_) cover(b, [&](std::size_t c) { ++fill[c + 1]; });
  for (std::size_t c = 0; c < cells; ++c) fill[c + 1] += fill[c];
  start_ = fill;
  items_.assign(fill[cells], 0);
  for (std::size_t k = 0; k < boxes_.size(); ++k) cover(boxes_[k], [&](std::size_t c) { items_[fill[c]++] = k; });
}

int StaticBoxGrid::column(double x, int axis) const {
  const int n = axis == 0 ? nx_ : ny_;
  const double i = std::floor((x - origin_[axis]) / cell_);
  return static_cast<int>(std::clamp(i, 0.0, static_cast<double>(n - 1)));
}

bool StaticBoxGrid::overlaps(const Box3& b) const {
  bool hit = false;
  for_each_near(b, [&](const Box3& s) { hit = hit || interiors_overlap(b, s); });
  return hit;
}

Eigen::Vector3d draw_free_center(const Box3& region, const Eigen::Vector3d& h, const StaticBoxGrid& statics, Rng& rng,
                                 int attempts) {
  Eigen::Vector3d c = region.center();
  for (int a = 0; a < attempts; ++a) {
    for (int k = 0; k < 3; ++k)
      if (region.max[k] > region.min[k]) c[k] = rng.uniform(region.min[k], region.max[k]);
    if (!statics.overlaps(Box3(c - h, c + h))) break;
  }
  return c;
}

bool fly_towards(Eigen::Vector3d& p, const Eigen::Vector3d& target, double speed, double dt, Eigen::Vector3d& velocity) {
  const Eigen::Vector3d d = target - p;
  const double n = d.norm();
  const double travel = speed * dt;
  if (!(n > travel)) {
    velocity = n > 0.0 && dt > 0.0 ? Eigen::Vector3d(d / dt) : Eigen::Vector3d::Zero();
    p = target;
    return true;
  }
  velocity = (speed / n) * d;
  p += dt * velocity;
  return false;
}

void bounce_step(Eigen::Vector3d& p, Eigen::Vector3d& v, const Eigen::Vector3d& h, double dt, const Box3& workspace,
                 const StaticBoxGrid& statics) {
  const Eigen::Vector3d q = p + dt * v;
  const Box3 now(p - h, p + h), next(q - h, q + h);
  bool blocked = false;
  for (int k = 0; k < 3; ++k) {
    if (next.min[k] < workspace.min[k] && v[k] < 0.0) v[k] = -v[k], blocked = true;
    if (next.max[k] > workspace.max[k] && v[k] > 0.0) v[k] = -v[k], blocked = true;
  }
  statics.for_each_near(next, [&](const Box3& s) {
    // A box the obstacle already overlaps (it was placed there) is passed through, not bounced off.
    if (!interiors_overlap(next, s) || interiors_overlap(now, s)) return;
    blocked = true;
    for (int k = 0; k < 3; ++k) {
      if (now.max[k] <= s.min[k]) v[k] = -std::fabs(v[k]);
      if (now.min[k] >= s.max[k]) v[k] = std::fabs(v[k]);
    }
  });
  if (!blocked) p = q;
}

}  // namespace mrnav::sim
