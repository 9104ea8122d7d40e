// The static obstacle map that LH, MH and SH query (DESIGN §5, "Static obstacles"): axis-aligned
// boxes voxelised into an OctoMap octree (the ground truth the simulator collides against) plus a
// uniform-grid index over the boxes for fast region, nearest-box and swept-box queries.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include <Eigen/Core>

#include "mrnav/core/box.hpp"

namespace octomap {
class OcTree;
}

namespace mrnav::map {

using Box3 = mrnav::AlignedBox<double, 3>;

/// Static obstacles as boxes and as an octree of occupied voxels.
///
/// Every inserted box is snapped outwards to the voxel grid (cell i of an axis covers
/// [i r, (i + 1) r), r the resolution) and its voxels are marked occupied. The snapped boxes are
/// what `known_boxes()` returns and what every box query uses, so the box queries agree exactly
/// with the octree: the union of the known boxes is the union of the occupied voxels. A box that
/// is already voxel aligned is kept unchanged. Free space is never inserted (it stays "unknown").
///
/// Conventions of the queries: boxes are closed sets; "free" means that no obstacle overlaps the
/// *interior* of the query (touching a face is free); output vectors are cleared first.
/// Queries are const, allocate nothing once the caller's output vectors have grown (nearest_boxes
/// keeps a thread-local scratch), and are safe to call from several threads at once.
class StaticMap {
 public:
  using Vector3 = Eigen::Vector3d;

  /// Empty map (a valid map with no obstacles: the LH ablation's prior map). `index_cell_m` is
  /// the cell size of the box index [m] (> 0; queries visit the cells a query region covers).
  explicit StaticMap(double resolution_m = 0.2, double index_cell_m = 2.0);
  /// Map of `boxes` (faster than inserting them one by one).
  static StaticMap from_boxes(const std::vector<Box3>& boxes, double resolution_m);

  StaticMap(const StaticMap& other);
  StaticMap& operator=(const StaticMap& other);
  StaticMap(StaticMap&&) noexcept;
  StaticMap& operator=(StaticMap&&) noexcept;
  ~StaticMap();

  /// Marks the voxels the box covers occupied and keeps the (snapped) box. Throws
  /// std::invalid_argument for a non-finite or inverted box or one outside the octree's range.
  void insert_box(const Box3& box);
  /// Inserts several boxes, updating the octree's inner nodes once.
  void insert_boxes(const std::vector<Box3>& boxes);

  double resolution() const { return resolution_; }
  /// The voxel-aligned box that `insert_box(box)` would keep.
  Box3 snapped(const Box3& box) const;

  /// The voxel at p is occupied.
  bool occupied(const Vector3& p) const;
  /// No obstacle overlaps the interior of `box`.
  bool box_free(const Box3& box) const;
  /// A box with these half extents, centred on the segment, sweeps from a to b without
  /// overlapping the interior of any obstacle.
  bool segment_free(const Vector3& a, const Vector3& b, const Vector3& half_extents) const;
  /// The known boxes that intersect `region` (closed), each once, in a deterministic order
  /// (index cells in z-y-x order, then insertion order).
  void boxes_in(const Box3& region, std::vector<Box3>& out) const;
  /// Up to k boxes whose signed point-box distance to p is <= radius, nearest first; ties by
  /// insertion order. radius may be +inf.
  void nearest_boxes(const Vector3& p, double radius, std::size_t k, std::vector<Box3>& out) const;
  /// A subset of the known boxes: entry id (the box's position in known_boxes()) non-zero means
  /// the box belongs to it; ids past the end do not.
  using BoxMask = std::vector<std::uint8_t>;
  /// boxes_in restricted to the boxes of `mask` (same order).
  void boxes_in(const Box3& region, const BoxMask& mask, std::vector<Box3>& out) const;
  /// nearest_boxes restricted to the boxes of `mask`: the k nearest of them (same order and ties).
  void nearest_boxes(const Vector3& p, double radius, std::size_t k, const BoxMask& mask,
                     std::vector<Box3>& out) const;
  /// The ids of the boxes whose signed point-box distance to p is <= radius, in boxes_in's order.
  void box_ids_near(const Vector3& p, double radius, std::vector<std::uint32_t>& out) const;
  /// Signed distance from p to the nearest box within `radius` (+inf when there is none).
  double distance(const Vector3& p, double radius) const;

  /// The ground-truth octree (occupied voxels at clamping-max log-odds; inner nodes up to date).
  const octomap::OcTree& octree() const { return *octree_; }
  /// The snapped boxes, in insertion order.
  const std::vector<Box3>& known_boxes() const { return boxes_; }
  /// Box around all known boxes (empty box when there are none).
  const Box3& bounds() const { return bounds_; }
  bool empty() const { return boxes_.empty(); }
  /// Incremented by every insertion (lets planners cache grids derived from the map).
  std::uint64_t revision() const { return revision_; }

 private:
  struct CellRange {
    Eigen::Vector3i lo = Eigen::Vector3i::Zero();
    Eigen::Vector3i hi = Eigen::Vector3i::Constant(-1);
    bool empty() const { return (hi.array() < lo.array()).any(); }
  };
  Box3 checked_snap(const Box3& box) const;
  void mark_voxels(const Box3& snapped_box, bool lazy);
  void add_to_index(const Box3& snapped_box);
  void rebuild_index(const CellRange& must_cover);
  CellRange cells_of(const Box3& b) const;  ///< index cells a closed box touches (unclamped)
  CellRange clamp_to_index(CellRange r) const;
  /// Index cells of the query box around p reaching `radius` (the bounds for radius +inf).
  CellRange query_cells(const Vector3& p, double radius) const;
  /// Calls visit(id) once for each box with a voxel in the cells of q.
  template <class Visit>
  void visit_boxes(const CellRange& q, Visit&& visit) const;
  template <class Keep>
  void collect_in(const Box3& region, Keep&& keep, std::vector<Box3>& out) const;
  template <class Keep>
  void collect_nearest(const Vector3& p, double radius, std::size_t k, Keep&& keep, std::vector<Box3>& out) const;
  std::size_t cell_index(int x, int y, int z) const {
    return (static_cast<std::size_t>(z - index_lo_.z()) * static_cast<std::size_t>(index_dims_.y()) +
            static_cast<std::size_t>(y - index_lo_.y())) *
               static_cast<std::size_t>(index_dims_.x()) +
           static_cast<std::size_t>(x - index_lo_.x());
  }

  double resolution_;
  double base_index_cell_m_;
  double index_cell_m_;
  std::unique_ptr<octomap::OcTree> octree_;
  std::vector<Box3> boxes_;
  std::vector<CellRange> box_cells_;  ///< index cells of each box
  Box3 bounds_ = Box3::empty();
  Eigen::Vector3i index_lo_ = Eigen::Vector3i::Zero();
  Eigen::Vector3i index_dims_ = Eigen::Vector3i::Zero();
  std::vector<std::vector<std::uint32_t>> cells_;  ///< box ids per index cell, ascending
  std::uint64_t revision_ = 0;
};

}  // namespace mrnav::map
