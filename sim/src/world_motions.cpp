// Generation of the dynamic obstacles (world.hpp, obstacle_motion.hpp): the `count` obstacles are
// split between the entries of world.dynamic.motions (all rotating when the list is empty), then
// the hand-placed trefoils follow. Rotating obstacles draw from the stream "dynamic" in order, as
// they always have, so a world without other kinds is unchanged; every other entry draws from its
// own stream "dynamic.<kind>" (indexed by the entry's rank among the non-empty entries of that
// kind), so an entry of share 0 draws nothing and moves no other obstacle.
#include <algorithm>
#include <cmath>
#include <string>

#include "mrnav/core/error.hpp"
#include "mrnav/core/math.hpp"
#include "mrnav/sim/world.hpp"

namespace mrnav::sim {

void check_motion_shares(const std::vector<MotionParams>& motions) {
  if (motions.empty()) return;
  double sum = 0.0;
  for (const MotionParams& m : motions) sum += m.share;
  if (std::fabs(sum - 1.0) > 1e-6)
    throw ConfigError("the shares of the motions sum to " + fields::format_number(sum) + "; they must sum to 1", {}, 0,
                      0, "motions");
}

/// Refuses motion entries and hand-placed trefoils that cannot live in the workspace: cubes larger
/// than it, knot centres outside it.
void check_dynamic_motions(const WorldParams& wp) {
  const Eigen::Vector3d extent = wp.workspace_max - wp.workspace_min;
  const Box3 ws(wp.workspace_min, wp.workspace_max);
  auto inside = [&](const Eigen::Vector3d& p) { return (p.array() >= ws.min.array()).all() && (p.array() <= ws.max.array()).all(); };
  const std::vector<MotionParams>& motions = wp.dynamic.motions;
  for (std::size_t k = 0; k < motions.size(); ++k) {
    const std::string key = fields::index_key("dynamic.motions", k);
    if (motions[k].size_m > extent.minCoeff())
      throw ConfigError("cubes of " + fields::format_number(motions[k].size_m) +
                            " m do not fit in the workspace, whose smallest extent is " +
                            fields::format_number(extent.minCoeff()) + " m",
                        {}, 0, 0, key + ".size_m");
    if (motions[k].kind == MotionKind::Trefoil && motions[k].center_min &&
        !(inside(*motions[k].center_min) && inside(*motions[k].center_max)))
      throw ConfigError("the trefoil centres' box must lie inside the workspace", {}, 0, 0, key + ".center_min");
  }
  for (std::size_t k = 0; k < wp.dynamic.trefoils.size(); ++k)
    if (!inside(wp.dynamic.trefoils[k].center))
      throw ConfigError("the trefoil's centre must lie inside the workspace", {}, 0, 0,
                        fields::index_key("dynamic.trefoils", k) + ".center");
}

namespace {


/// Box edges: a cube of the entry's size, else a diagonal (and aspect) from world.dynamic's ranges.
Eigen::Vector3d draw_size(const DynamicObstacleParams& dp, const MotionParams& m, Rng& r) {
  if (m.size_m > 0.0) return Eigen::Vector3d::Constant(m.size_m);
  const double diag = r.uniform(dp.min_diagonal_m, dp.max_diagonal_m);
  Eigen::Vector3d e = Eigen::Vector3d::Ones();
  if (dp.aspect_jitter > 0.0)
    for (int a = 0; a < 3; ++a) e[a] = r.uniform(1.0 - dp.aspect_jitter, 1.0 + dp.aspect_jitter);
  return diag * e / e.norm();
}

double draw_speed(const DynamicObstacleParams& dp, const MotionParams& m, Rng& r) {
  if (m.speed_mps) return r.uniform((*m.speed_mps)[0], (*m.speed_mps)[1]);
  return r.uniform(dp.min_speed_mps, dp.max_speed_mps);
}

mh::InteractionModel<double, 3> repulsion(const MotionParams& m) {
  if (!(m.strength() > 0.0)) return mh::InteractionModel<double, 3>::none();
  return mh::InteractionModel<double, 3>::repulsive(m.strength(), m.repulsive_exponent, m.repulsive_cutoff_m,
                                                    m.repulsive_max_speed_mps);
}

/// Where centres of boxes of half extents h can be: the workspace shrunk by h (its middle on an
/// axis the box does not fit).
Box3 centre_region(const Box3& ws, const Eigen::Vector3d& h) {
  Box3 b(ws.min + h, ws.max - h);
  for (int k = 0; k < 3; ++k)
    if (b.max[k] < b.min[k]) b.min[k] = b.max[k] = 0.5 * (ws.min[k] + ws.max[k]);
  return b;
}

/// The region flattened to height z (for motions that stay at their drawn height).
Box3 at_height(Box3 b, double z) {
  b.min.z() = b.max.z() = z;
  return b;
}

/// The paper's rotation, exactly as it has always been drawn.
DynamicObstacle make_rotation(const DynamicObstacleParams& dp, const MotionParams& m, const Box3& ws, Rng& r) {
  const Eigen::Vector3d axis(dp.rotation_center_xy.x(), dp.rotation_center_xy.y(), 0.0);
  const Eigen::Vector3d size = draw_size(dp, m, r);
  const Eigen::Vector3d h = size / 2;
  const double speed = draw_speed(dp, m, r);
  const bool cw = dp.direction == RotationDirection::Clockwise ||
                  (dp.direction == RotationDirection::Random && r.bernoulli(0.5));
  Eigen::Vector3d c;
  c.z() = ws.max.z() - ws.min.z() > size.z() ? r.uniform(ws.min.z() + h.z(), ws.max.z() - h.z())
                                             : 0.5 * (ws.min.z() + ws.max.z());
  if (dp.keep_inside_workspace) {
    // The box's footprint reaches at most |h_xy| from its centre, so orbits of radius up to
    // R stay inside the xy extent. Uniform by area in the disc of radius R.
    double R = std::min({axis.x() - ws.min.x(), ws.max.x() - axis.x(), axis.y() - ws.min.y(), ws.max.y() - axis.y()}) -
               std::hypot(h.x(), h.y());
    R = std::max(0.0, R);
    const double rad = R * std::sqrt(r.uniform01());
    const double th = r.uniform(0.0, 2.0 * kPi);
    c.x() = axis.x() + rad * std::cos(th);
    c.y() = axis.y() + rad * std::sin(th);
  } else {
    c.x() = r.uniform(ws.min.x() + h.x(), ws.max.x() - h.x());
    c.y() = r.uniform(ws.min.y() + h.y(), ws.max.y() - h.y());
  }
  DynamicObstacle o;
  o.box = Box3::from_center_size(c, size);
  o.behavior = BehaviorModel3(mh::MovementModel<double, 3>::rotation(axis, speed, cw), repulsion(m));
  return o;
}

/// A unit direction: uniform on the sphere (vertical) or on the horizontal circle.
Eigen::Vector3d draw_direction(bool vertical, Rng& r) {
  const double th = r.uniform(0.0, 2.0 * kPi);
  const double z = vertical ? r.uniform(-1.0, 1.0) : 0.0;
  const double rho = std::sqrt(std::max(0.0, 1.0 - z * z));
  return Eigen::Vector3d(rho * std::cos(th), rho * std::sin(th), z);
}

/// The obstacles of one non-rotation entry (`n` of them, drawn from `r`).
void make_scripted(const DynamicObstacleParams& dp, const MotionParams& m, int n, const World& w,
                   const StaticBoxGrid& statics, Rng& r, std::vector<DynamicObstacle>& out) {
  const Box3& ws = w.workspace;
  for (int k = 0; k < n; ++k) {
    const Eigen::Vector3d size = draw_size(dp, m, r);
    const Eigen::Vector3d h = size / 2;
    const double speed = m.kind == MotionKind::Trefoil ? 0.0 : draw_speed(dp, m, r);
    DynamicObstacle o;
    ScriptedMotion& s = o.motion;
    s.kind = m.kind;
    s.speed_mps = speed;
    const Box3 region = centre_region(ws, h);
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    switch (m.kind) {
      case MotionKind::Rotation: break;  // not scripted (make_rotation)
      case MotionKind::ConstantVelocity:
        c = draw_free_center(region, h, statics, r);
        s.velocity = speed * draw_direction(m.vertical, r);
        break;
      case MotionKind::Waypoints: {
        c = draw_free_center(region, h, statics, r);
        const Box3 rest = m.vertical ? region : at_height(region, c.z());
        s.waypoints.push_back(c);
        for (int p = 1; p < m.num_waypoints; ++p) s.waypoints.push_back(draw_free_center(rest, h, statics, r));
        s.next = 1;
        break;
      }
      case MotionKind::GoalSeeking:
        c = draw_free_center(region, h, statics, r);
        s.goal_region = m.vertical ? region : at_height(region, c.z());
        s.goal_rng = r.stream("goals", static_cast<std::uint64_t>(k));
        s.goal = draw_free_center(s.goal_region, h, statics, s.goal_rng);
        break;
      case MotionKind::Trefoil: {
        const Eigen::Vector3d reach(3.0 * m.scale_m, 3.0 * m.scale_m, m.scale_m);
        Box3 centres = m.center_min ? Box3(*m.center_min, *m.center_max) : centre_region(Box3(ws.min + reach, ws.max - reach), h);
        for (int a = 0; a < 3; ++a)
          if (centres.max[a] > centres.min[a]) s.trefoil.center[a] = r.uniform(centres.min[a], centres.max[a]);
          else s.trefoil.center[a] = centres.min[a];
        s.trefoil.phase = r.uniform(m.phase_range[0], m.phase_range[1]);
        s.trefoil.time_scale_s = m.time_scale_s;
        s.trefoil.scale_m = m.scale_m;
        c = s.trefoil.position(0.0);
        break;
      }
      case MotionKind::Interactive:
        c = draw_free_center(region, h, statics, r);
        o.behavior = BehaviorModel3(mh::MovementModel<double, 3>::goal_attractive(c, speed, m.home_slowdown_m), repulsion(m));
        break;
    }
    o.box = Box3::from_center_size(c, size);
    out.push_back(o);
  }
}

DynamicObstacle make_scripted_trefoil(const ScriptedTrefoil& t) {
  DynamicObstacle o;
  o.motion.kind = MotionKind::Trefoil;
  o.motion.trefoil.center = t.center;
  o.motion.trefoil.phase = t.phase;
  o.motion.trefoil.time_scale_s = t.time_scale_s;
  o.motion.trefoil.scale_m = t.scale_m;
  o.box = Box3::from_center_size(o.motion.trefoil.position(0.0), Eigen::Vector3d::Constant(t.size_m));
  return o;
}

}  // namespace

std::vector<DynamicObstacle> generate_dynamic_obstacles(const DynamicObstacleParams& dp, const World& world,
                                                        const Rng& rng) {
  const std::vector<MotionParams> motions = dp.motions.empty() ? std::vector<MotionParams>(1) : dp.motions;
  const std::vector<int> counts = motion_counts(motions, dp.count);
  const StaticBoxGrid statics(world.workspace, world.static_boxes);
  Rng rotation = rng.stream("dynamic");
  std::vector<int> rank(motion_kind_names().entries.size(), 0);
  std::vector<DynamicObstacle> out;
  out.reserve(static_cast<std::size_t>(dp.count) + dp.trefoils.size());
  for (std::size_t e = 0; e < motions.size(); ++e) {
    const MotionParams& m = motions[e];
    if (m.kind == MotionKind::Rotation) {
      for (int k = 0; k < counts[e]; ++k) out.push_back(make_rotation(dp, m, world.workspace, rotation));
      continue;
    }
    if (counts[e] == 0) continue;  // takes no rank: an empty entry shifts no other entry's stream
    const auto kind = static_cast<std::size_t>(m.kind);
    Rng r = rng.stream(std::string("dynamic.") + to_string(m.kind), static_cast<std::uint64_t>(rank[kind]++));
    make_scripted(dp, m, counts[e], world, statics, r, out);
  }
  for (const ScriptedTrefoil& t : dp.trefoils) out.push_back(make_scripted_trefoil(t));
  return out;
}

}  // namespace mrnav::sim
