// Ground-truth collision checking for the metrics (DESIGN §5) with FCL: each robot's true
// oriented box against the static octree (identifying the static boxes it touches), the dynamic
// obstacles' boxes, the teammates' oriented boxes, the ground and the other faces of the
// workspace; contact episodes (begin and end of each contact with one object); clearance queries
// for min_clearance_m. FCL stays inside collision.cpp (this header does not include it).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <vector>

#include "mrnav/core/box.hpp"
#include "mrnav/core/fields.hpp"

namespace octomap {
class OcTree;
}

namespace mrnav::sim {

/// A robot's true body: an oriented box.
struct RobotBody {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();              ///< box centre [m]
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();          ///< body-to-world rotation
  Eigen::Vector3d size = Eigen::Vector3d(0.5, 0.5, 0.3);           ///< edge lengths in the body frame [m]

  /// The world-frame axis-aligned box around the oriented box.
  AlignedBox<double, 3> aabb() const {
    const Eigen::Vector3d h = rotation.cwiseAbs() * (size / 2);
    return AlignedBox<double, 3>(position - h, position + h);
  }
};

/// What a robot touches. Ground is the workspace's bottom face (z = workspace min z), a solid
/// surface; Boundary is any other face of the workspace, crossed by part of the robot's box.
enum class ContactKind : std::uint8_t { Static, Dynamic, Teammate, Ground, Boundary };
inline constexpr int kContactKinds = 5;
constexpr const char* to_string(ContactKind k) {
  switch (k) {
    case ContactKind::Static: return "static";
    case ContactKind::Dynamic: return "dynamic";
    case ContactKind::Teammate: return "teammate";
    case ContactKind::Ground: return "ground";
    case ContactKind::Boundary: return "boundary";
  }
  return "unknown";
}

/// The faces of the workspace, as `Contact::other` of a Boundary contact (kFaceMinZ is the ground,
/// never a Boundary contact).
enum WorkspaceFace : std::uint32_t { kFaceMinX = 0, kFaceMaxX, kFaceMinY, kFaceMaxY, kFaceMinZ, kFaceMaxZ };

/// Robot `robot` touches an object: static box `other` (its index in the static boxes given to
/// CollisionChecker::set_static_boxes; 0 when none were given), dynamic obstacle `other`, teammate
/// `other`, the ground (other = 0) or the workspace face `other` (a WorkspaceFace). Ordered by
/// (robot, kind, other).
struct Contact {
  std::uint32_t robot = 0;
  ContactKind kind = ContactKind::Static;
  std::uint32_t other = 0;

  bool operator==(const Contact& o) const { return robot == o.robot && kind == o.kind && other == o.other; }
  bool operator!=(const Contact& o) const { return !(*this == o); }
  bool operator<(const Contact& o) const {
    if (robot != o.robot) return robot < o.robot;
    if (kind != o.kind) return kind < o.kind;
    return other < o.other;
  }
};

struct CollisionParams {
  /// Skip the octree query for a robot while a certified collision-free ball around an earlier
  /// position still contains its whole box (exact: the skipped queries could not have hit).
  bool static_certificates = true;
  double certificate_cutoff_m = 1.0;  ///< distance cutoff of a certificate query [m], > 0
  double certificate_min_m = 0.05;    ///< smaller certified clearances are not used [m], > 0
  int recertify_every = 25;           ///< after a failed certificate, octree checks before trying again, >= 1

  template <class V>
  void visit_fields(V& v) {
    v.field("static_certificates", static_certificates, "skip octree checks inside certified free balls");
    v.field("certificate_cutoff_m", certificate_cutoff_m, "distance cutoff of a certificate query [m]",
            range::positive());
    v.field("certificate_min_m", certificate_min_m, "smallest certified clearance used [m]", range::positive());
    v.field("recertify_every", recertify_every, "octree checks between certificate attempts near obstacles",
            range::at_least(1));
  }
};

/// Counters of the work done (for benchmarks and the run summary).
struct CollisionStats {
  std::uint64_t checks = 0;               ///< check() calls
  std::uint64_t static_queries = 0;       ///< FCL box-vs-octree collide calls
  std::uint64_t static_skipped = 0;       ///< robot checks skipped by a certificate
  std::uint64_t certificate_queries = 0;  ///< FCL sphere-vs-octree distance calls
  std::uint64_t dynamic_narrow = 0;       ///< FCL box-box calls against dynamic obstacles
  std::uint64_t teammate_narrow = 0;      ///< FCL box-box calls between robots
};

/// Collision and clearance queries. The octree (may be null: no static obstacles) must outlive the
/// checker. Broad phase: sweep and prune on x over the obstacles' boxes, AABB tests for teammates;
/// FCL narrow phase (box-box, box-octree) for the candidates only. Not thread-safe (scratch state).
/// Allocation: none in a contact-free check after warm-up; FCL's box-box narrow phase allocates
/// (3 small blocks) for each pair that does touch, and its GJK distance (clearances) 2 per pair.
class CollisionChecker {
 public:
  explicit CollisionChecker(const octomap::OcTree* octree, const CollisionParams& params = {});
  ~CollisionChecker();
  CollisionChecker(CollisionChecker&&) noexcept;
  CollisionChecker& operator=(CollisionChecker&&) noexcept;
  CollisionChecker(const CollisionChecker&) = delete;
  CollisionChecker& operator=(const CollisionChecker&) = delete;

  /// All current contacts of `robots` with the static map (one per static box touched), the
  /// dynamic obstacles `obstacles` (index = id), each other (both directions) and, once
  /// set_workspace() was called, the ground and the workspace's other faces; sorted, into
  /// `contacts` (cleared first). Exactly touching boxes are decided by FCL's tolerances (measure
  /// zero in practice); a box exactly on a face does not cross it.
  void check(const std::vector<RobotBody>& robots, const std::vector<AlignedBox<double, 3>>& obstacles,
             std::vector<Contact>& contacts);
  std::vector<Contact> check(const std::vector<RobotBody>& robots, const std::vector<AlignedBox<double, 3>>& obstacles);

  /// Per robot, the distance from its oriented box to the nearest static voxel, dynamic obstacle,
  /// teammate or (once set_workspace() was called) workspace face, the ground included, clipped at
  /// cutoff_m (0 when in contact), into `per_robot` (resized).
  void clearances(const std::vector<RobotBody>& robots, const std::vector<AlignedBox<double, 3>>& obstacles,
                  double cutoff_m, std::vector<double>& per_robot);
  /// The smallest of clearances() (cutoff_m when there are no robots).
  double min_clearance(const std::vector<RobotBody>& robots, const std::vector<AlignedBox<double, 3>>& obstacles,
                       double cutoff_m);

  /// Static obstacles as boxes whose union is exactly the octree's occupied voxels (e.g.
  /// map::StaticMap::known_boxes()). clearances() then measures static distances against these
  /// boxes (FCL box-box on the boxes near each robot, ~10x faster than FCL's octree distance);
  /// check() keeps using the octree to detect a static contact and names the boxes touched.
  void set_static_boxes(std::vector<AlignedBox<double, 3>> boxes);
  /// The workspace: its bottom face is the ground, its other faces bound where robots may be.
  void set_workspace(const AlignedBox<double, 3>& workspace);

  /// Forgets the static certificates (call after teleporting robots or changing the map).
  void reset_certificates();
  const CollisionStats& stats() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// A contact episode that ended: the contact and when it began and ended [ns].
struct EndedContact {
  Contact contact;
  std::int64_t begin_ns = 0;
  std::int64_t end_ns = 0;
};

/// Turns per-step contacts into contact episodes: an episode begins when a contact appears (it
/// was not present at the previous update) and ends at the first update without it.
class ContactTracker {
 public:
  /// `current` sorted as CollisionChecker::check returns it, at time `now_ns`. The contacts that
  /// begin now go to `entered`, the episodes that end now to `ended` (both cleared first).
  /// Allocates nothing once the buffers have grown.
  void update(std::int64_t now_ns, const std::vector<Contact>& current, std::vector<Contact>& entered,
              std::vector<EndedContact>& ended);
  /// Contacts present at the last update.
  const std::vector<Contact>& active() const { return active_; }
  /// When each active contact's episode began [ns] (parallel to active()).
  const std::vector<std::int64_t>& active_since() const { return since_; }
  /// Episodes begun since construction or reset().
  std::uint64_t episodes() const { return episodes_; }
  void reset() {
    active_.clear();
    since_.clear();
    episodes_ = 0;
  }

 private:
  std::vector<Contact> active_, next_active_;
  std::vector<std::int64_t> since_, next_since_;
  std::uint64_t episodes_ = 0;
};

}  // namespace mrnav::sim
