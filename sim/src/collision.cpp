// Ground-truth collision and clearance queries with FCL (the only translation unit that includes
// it): oriented robot boxes vs the static fcl::OcTree (then vs the static boxes, to name the ones
// touched), vs dynamic obstacle boxes (sweep-and-prune broad phase on x), vs each other and vs the
// workspace's faces; static checks skipped inside certified free balls; contact episodes.
#include "mrnav/sim/collision.hpp"

#include <fcl/geometry/octree/octree.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/distance.h>
#include <octomap/OcTree.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace mrnav::sim {

using Box3 = AlignedBox<double, 3>;

struct CollisionChecker::Impl {
  /// A ball known to contain no occupied voxel (valid while `valid`).
  struct Certificate {
    bool valid = false;
    Eigen::Vector3d center = Eigen::Vector3d::Zero();
    double radius = 0.0;
    int cooldown = 0;  ///< octree checks left before the next certificate attempt
  };

  CollisionParams params;
  std::shared_ptr<const octomap::OcTree> octomap_tree;  // non-owning (no-op deleter)
  std::unique_ptr<fcl::OcTreed> tree;
  fcl::Boxd box_a{1.0, 1.0, 1.0};
  fcl::Boxd box_b{1.0, 1.0, 1.0};
  fcl::Sphered sphere{1.0};
  fcl::CollisionRequestd creq;
  fcl::CollisionResultd cres;
  fcl::DistanceRequestd dreq;
  fcl::DistanceResultd dres;

  bool use_static_boxes = false;
  std::vector<Box3> static_boxes;  // the octree's voxel union as boxes, for clearances and box ids
  bool has_workspace = false;
  Box3 workspace;
  std::vector<Certificate> certs;
  std::vector<Box3> robot_aabbs;
  std::vector<fcl::Transform3d> robot_tfs;
  // Sweep and prune over the obstacles: ids sorted by min x, their keys, the widest extent in x.
  std::vector<std::uint32_t> order;
  std::vector<double> keys;
  double max_width_x = 0.0;
  std::vector<std::uint32_t> candidates;
  CollisionStats stats;

  Impl(const octomap::OcTree* octree, const CollisionParams& p) : params(p) {
    if (octree) {
      octomap_tree = std::shared_ptr<const octomap::OcTree>(octree, [](const octomap::OcTree*) {});
      tree = std::make_unique<fcl::OcTreed>(octomap_tree);
    }
    creq.num_max_contacts = 1;
    creq.enable_contact = false;
  }

  void prepare_robots(const std::vector<RobotBody>& robots) {
    const std::size_t n = robots.size();
    if (certs.size() != n) certs.assign(n, Certificate());
    robot_aabbs.resize(n);
    robot_tfs.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      robot_aabbs[i] = robots[i].aabb();
      fcl::Transform3d tf = fcl::Transform3d::Identity();
      tf.linear() = robots[i].rotation;
      tf.translation() = robots[i].position;
      robot_tfs[i] = tf;
    }
  }

  /// Re-sorts the obstacle ids by min x (insertion sort: obstacles move little between calls, so
  /// this is close to linear) and refreshes the keys.
  void prepare_obstacles(const std::vector<Box3>& obstacles) {
    const std::size_t n = obstacles.size();
    if (order.size() != n) {
      order.resize(n);
      for (std::size_t i = 0; i < n; ++i) order[i] = static_cast<std::uint32_t>(i);
    }
    keys.resize(n);
    max_width_x = 0.0;
    for (std::size_t k = 0; k < n; ++k) {
      keys[k] = obstacles[order[k]].min.x();
      max_width_x = std::max(max_width_x, obstacles[order[k]].max.x() - obstacles[order[k]].min.x());
    }
    for (std::size_t k = 1; k < n; ++k) {
      const double key = keys[k];
      const std::uint32_t id = order[k];
      std::size_t m = k;
      while (m > 0 && keys[m - 1] > key) {
        keys[m] = keys[m - 1];
        order[m] = order[m - 1];
        --m;
      }
      keys[m] = key;
      order[m] = id;
    }
  }

  /// Obstacle ids whose boxes intersect `query`, ascending, into `candidates`.
  void gather(const Box3& query, const std::vector<Box3>& obstacles) {
    candidates.clear();
    const auto lo = std::lower_bound(keys.begin(), keys.end(), query.min.x() - max_width_x);
    const auto hi = std::upper_bound(lo, keys.end(), query.max.x());
    for (auto it = lo; it != hi; ++it) {
      const std::uint32_t id = order[static_cast<std::size_t>(it - keys.begin())];
      if (query.intersects(obstacles[id])) candidates.push_back(id);
    }
    std::sort(candidates.begin(), candidates.end());
  }

  bool collide_box_box(const Eigen::Vector3d& size_a, const fcl::Transform3d& tf_a, const Eigen::Vector3d& size_b,
                       const fcl::Transform3d& tf_b) {
    box_a.side = size_a;
    box_b.side = size_b;
    cres.clear();
    return fcl::collide(&box_a, tf_a, &box_b, tf_b, creq, cres) > 0;
  }

  double distance_box_box(const Eigen::Vector3d& size_a, const fcl::Transform3d& tf_a,
                          const Eigen::Vector3d& size_b, const fcl::Transform3d& tf_b, double cutoff) {
    box_a.side = size_a;
    box_b.side = size_b;
    dres.clear();
    dres.min_distance = cutoff;
    fcl::distance(&box_a, tf_a, &box_b, tf_b, dreq, dres);
    return std::clamp(dres.min_distance, 0.0, cutoff);
  }

  /// Octree distance of a geometry, with `cutoff` preset as the pruning bound (distances at or
  /// beyond it come back as cutoff); 0 in contact.
  double distance_to_tree(const fcl::CollisionGeometryd* g, const fcl::Transform3d& tf, double cutoff) {
    dres.clear();
    dres.min_distance = cutoff;
    fcl::distance(g, tf, tree.get(), fcl::Transform3d::Identity(), dreq, dres);
    return std::clamp(dres.min_distance, 0.0, cutoff);
  }

  /// Distance from robot i's box to the octree, clipped at cutoff. The box lies inside its
  /// circumscribed ball, so the ball's distance is a lower bound: a valid certificate or a cheap
  /// ball query (analytic sphere-voxel distances) often shows the box is beyond the cutoff.
  double static_distance(std::size_t i, const RobotBody& body, double cutoff) {
    const double r_circ = 0.5 * body.size.norm();
    Certificate& c = certs[i];
    if (c.valid && c.radius - (body.position - c.center).norm() - r_circ >= cutoff) return cutoff;
    sphere.radius = r_circ;
    fcl::Transform3d tf = fcl::Transform3d::Identity();
    tf.translation() = body.position;
    const double d_ball = distance_to_tree(&sphere, tf, cutoff);
    if (params.static_certificates && d_ball >= params.certificate_min_m) {
      c.valid = true;
      c.center = body.position;
      c.radius = r_circ + d_ball - 1e-6;
    }
    if (d_ball >= cutoff) return cutoff;
    box_a.side = body.size;
    return distance_to_tree(&box_a, robot_tfs[i], cutoff);
  }

  bool static_hit(std::size_t i, const RobotBody& body) {
    if (!tree) return false;
    if (params.static_certificates) {
      Certificate& c = certs[i];
      const double r_circ = 0.5 * body.size.norm();  // the box lies in this ball around its centre
      if (c.valid && (body.position - c.center).norm() + r_circ < c.radius) {
        ++stats.static_skipped;
        return false;
      }
      c.valid = false;
      if (c.cooldown > 0) {
        --c.cooldown;
      } else {
        sphere.radius = r_circ;
        fcl::Transform3d tf = fcl::Transform3d::Identity();
        tf.translation() = body.position;
        ++stats.certificate_queries;
        const double d = distance_to_tree(&sphere, tf, params.certificate_cutoff_m);
        if (d >= params.certificate_min_m) {
          // The ball of radius r_circ + d is free; keep a hair of it for the solver's tolerance.
          c.valid = true;
          c.center = body.position;
          c.radius = r_circ + d - 1e-6;
          ++stats.static_skipped;
          return false;
        }
        c.cooldown = params.recertify_every;
      }
    }
    ++stats.static_queries;
    box_a.side = body.size;
    cres.clear();
    return fcl::collide(&box_a, robot_tfs[i], tree.get(), fcl::Transform3d::Identity(), creq, cres) > 0;
  }

  /// Robot i touches the octree: one contact per static box it touches. The boxes' union is the
  /// octree's voxels, so at least one box touches it unless FCL's tolerances differ between the
  /// two tests; then the nearest box whose AABB meets the robot's is named.
  void static_contacts(std::size_t i, const RobotBody& body, std::vector<Contact>& contacts) {
    const auto ri = static_cast<std::uint32_t>(i);
    if (static_boxes.empty()) {
      contacts.push_back({ri, ContactKind::Static, 0});
      return;
    }
    const Box3& aabb = robot_aabbs[i];
    std::uint32_t nearest = 0;
    double nearest_d = std::numeric_limits<double>::infinity();
    bool any = false;
    for (std::size_t k = 0; k < static_boxes.size(); ++k) {
      const Box3& b = static_boxes[k];
      if (!aabb.intersects(b)) continue;
      fcl::Transform3d tf = fcl::Transform3d::Identity();
      tf.translation() = b.center();
      if (collide_box_box(body.size, robot_tfs[i], b.size(), tf)) {
        contacts.push_back({ri, ContactKind::Static, static_cast<std::uint32_t>(k)});
        any = true;
      } else if (!any) {
        const double d = distance_box_box(body.size, robot_tfs[i], b.size(), tf, nearest_d);
        if (d < nearest_d) {
          nearest_d = d;
          nearest = static_cast<std::uint32_t>(k);
        }
      }
    }
    if (!any) contacts.push_back({ri, ContactKind::Static, nearest});
  }

  /// Robot i's box below the ground or across another face of the workspace (its AABB's extent
  /// along an axis is exactly the oriented box's).
  void workspace_contacts(std::size_t i, std::vector<Contact>& contacts) const {
    if (!has_workspace) return;
    const auto ri = static_cast<std::uint32_t>(i);
    const Box3& a = robot_aabbs[i];
    if (a.min.z() < workspace.min.z()) contacts.push_back({ri, ContactKind::Ground, 0});
    const std::uint32_t faces[3][2] = {{kFaceMinX, kFaceMaxX}, {kFaceMinY, kFaceMaxY}, {kFaceMinZ, kFaceMaxZ}};
    for (int k = 0; k < 3; ++k) {
      if (k < 2 && a.min[k] < workspace.min[k]) contacts.push_back({ri, ContactKind::Boundary, faces[k][0]});
      if (a.max[k] > workspace.max[k]) contacts.push_back({ri, ContactKind::Boundary, faces[k][1]});
    }
  }

  /// Distance from robot i's box to the nearest workspace face (0 when across one).
  double workspace_gap(std::size_t i) const {
    const Box3& a = robot_aabbs[i];
    const Eigen::Vector3d lo = a.min - workspace.min, hi = workspace.max - a.max;
    return std::max(0.0, std::min(lo.minCoeff(), hi.minCoeff()));
  }
};

CollisionChecker::CollisionChecker(const octomap::OcTree* octree, const CollisionParams& params)
    : impl_(std::make_unique<Impl>(octree, params)) {}
CollisionChecker::~CollisionChecker() = default;
CollisionChecker::CollisionChecker(CollisionChecker&&) noexcept = default;
CollisionChecker& CollisionChecker::operator=(CollisionChecker&&) noexcept = default;

const CollisionStats& CollisionChecker::stats() const { return impl_->stats; }

void CollisionChecker::set_static_boxes(std::vector<Box3> boxes) {
  impl_->static_boxes = std::move(boxes);
  impl_->use_static_boxes = true;
}

void CollisionChecker::set_workspace(const Box3& workspace) {
  impl_->workspace = workspace;
  impl_->has_workspace = true;
}

void CollisionChecker::reset_certificates() {
  for (auto& c : impl_->certs) c = Impl::Certificate();
}

void CollisionChecker::check(const std::vector<RobotBody>& robots, const std::vector<Box3>& obstacles,
                             std::vector<Contact>& contacts) {
  Impl& m = *impl_;
  contacts.clear();
  ++m.stats.checks;
  m.prepare_robots(robots);
  m.prepare_obstacles(obstacles);
  const std::size_t n = robots.size();
  for (std::size_t i = 0; i < n; ++i) {
    const auto ri = static_cast<std::uint32_t>(i);
    if (m.static_hit(i, robots[i])) m.static_contacts(i, robots[i], contacts);
    m.workspace_contacts(i, contacts);
    if (!obstacles.empty()) {
      m.gather(m.robot_aabbs[i], obstacles);
      for (std::uint32_t id : m.candidates) {
        const Box3& b = obstacles[id];
        fcl::Transform3d tf = fcl::Transform3d::Identity();
        tf.translation() = b.center();
        ++m.stats.dynamic_narrow;
        if (m.collide_box_box(robots[i].size, m.robot_tfs[i], b.size(), tf))
          contacts.push_back({ri, ContactKind::Dynamic, id});
      }
    }
  }
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j) {
      if (!m.robot_aabbs[i].intersects(m.robot_aabbs[j])) continue;
      ++m.stats.teammate_narrow;
      if (m.collide_box_box(robots[i].size, m.robot_tfs[i], robots[j].size, m.robot_tfs[j])) {
        contacts.push_back({static_cast<std::uint32_t>(i), ContactKind::Teammate, static_cast<std::uint32_t>(j)});
        contacts.push_back({static_cast<std::uint32_t>(j), ContactKind::Teammate, static_cast<std::uint32_t>(i)});
      }
    }
  std::sort(contacts.begin(), contacts.end());
}

std::vector<Contact> CollisionChecker::check(const std::vector<RobotBody>& robots, const std::vector<Box3>& obstacles) {
  std::vector<Contact> out;
  check(robots, obstacles, out);
  return out;
}

void CollisionChecker::clearances(const std::vector<RobotBody>& robots, const std::vector<Box3>& obstacles,
                                  double cutoff_m, std::vector<double>& per_robot) {
  Impl& m = *impl_;
  m.prepare_robots(robots);
  m.prepare_obstacles(obstacles);
  const std::size_t n = robots.size();
  per_robot.assign(n, cutoff_m);
  auto aabb_gap = [](const Box3& a, const Box3& b) {
    return (a.min - b.max).cwiseMax(b.min - a.max).cwiseMax(0.0).norm();
  };
  for (std::size_t i = 0; i < n; ++i) {
    double& best = per_robot[i];
    if (m.has_workspace) best = std::min(best, m.workspace_gap(i));
    if (m.use_static_boxes) {
      for (const Box3& b : m.static_boxes) {
        if (best <= 0.0) break;
        if (aabb_gap(m.robot_aabbs[i], b) >= best) continue;
        fcl::Transform3d tf = fcl::Transform3d::Identity();
        tf.translation() = b.center();
        best = std::min(best, m.distance_box_box(robots[i].size, m.robot_tfs[i], b.size(), tf, best));
      }
    } else if (m.tree) {
      best = std::min(best, m.static_distance(i, robots[i], best));
    }
    if (!obstacles.empty() && best > 0.0) {
      m.gather(m.robot_aabbs[i].inflated(best), obstacles);
      for (std::uint32_t id : m.candidates) {
        const Box3& b = obstacles[id];
        if (aabb_gap(m.robot_aabbs[i], b) >= best) continue;  // a lower bound of the true distance
        fcl::Transform3d tf = fcl::Transform3d::Identity();
        tf.translation() = b.center();
        best = std::min(best, m.distance_box_box(robots[i].size, m.robot_tfs[i], b.size(), tf, best));
        if (best <= 0.0) break;
      }
    }
  }
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j) {
      const double bound = std::max(per_robot[i], per_robot[j]);
      if (aabb_gap(m.robot_aabbs[i], m.robot_aabbs[j]) >= bound) continue;
      const double d = m.distance_box_box(robots[i].size, m.robot_tfs[i], robots[j].size, m.robot_tfs[j], bound);
      per_robot[i] = std::min(per_robot[i], d);
      per_robot[j] = std::min(per_robot[j], d);
    }
}

double CollisionChecker::min_clearance(const std::vector<RobotBody>& robots, const std::vector<Box3>& obstacles,
                                       double cutoff_m) {
  std::vector<double> per;
  clearances(robots, obstacles, cutoff_m, per);
  double best = cutoff_m;
  for (double d : per) best = std::min(best, d);
  return best;
}

void ContactTracker::update(std::int64_t now_ns, const std::vector<Contact>& current, std::vector<Contact>& entered,
                            std::vector<EndedContact>& ended) {
  entered.clear();
  ended.clear();
  next_active_.clear();
  next_since_.clear();
  // Merge of two sorted lists: what only `current` has begins now, what only `active_` has ends.
  std::size_t a = 0;
  for (const Contact& c : current) {
    while (a < active_.size() && active_[a] < c) {
      ended.push_back({active_[a], since_[a], now_ns});
      ++a;
    }
    if (a < active_.size() && active_[a] == c) {
      next_since_.push_back(since_[a]);
      ++a;
    } else {
      entered.push_back(c);
      next_since_.push_back(now_ns);
    }
    next_active_.push_back(c);
  }
  for (; a < active_.size(); ++a) ended.push_back({active_[a], since_[a], now_ns});
  episodes_ += entered.size();
  active_.swap(next_active_);
  since_.swap(next_since_);
}

}  // namespace mrnav::sim
