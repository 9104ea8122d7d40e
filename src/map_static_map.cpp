// StaticMap: voxelisation of boxes into the OctoMap octree and the grid index behind the box
// queries (see mrnav/map/static_map.hpp).
#include "mrnav/map/static_map.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <utility>

#include <octomap/OcTree.h>

#include "mrnav/core/math.hpp"

namespace mrnav::map {
namespace {

using Vector3 = Eigen::Vector3d;

/// Snapping tolerance in voxel units: a face within this of a voxel boundary lies on it.
constexpr double kSnapEps = 1e-9;
/// Octree key offset (OctoMap's tree_max_val for its 16-level trees).
constexpr int kKeyOffset = 32768;
/// Largest number of index cells; beyond it the index cell grows.
constexpr std::size_t kMaxIndexCells = std::size_t{1} << 18;

bool finite(const Vector3& v) { return v.allFinite(); }

/// The segment a + t d, t in [0, 1], meets the open box (lo, hi).
bool segment_meets_open_box(const Vector3& a, const Vector3& d, const Vector3& lo, const Vector3& hi) {
  double l = -kInf, u = kInf;
  for (int k = 0; k < 3; ++k) {
    if (d[k] == 0.0) {
      if (!(a[k] > lo[k] && a[k] < hi[k])) return false;
      continue;
    }
    double ta = (lo[k] - a[k]) / d[k];
    double tb = (hi[k] - a[k]) / d[k];
    if (ta > tb) std::swap(ta, tb);
    l = std::max(l, ta);
    u = std::min(u, tb);
  }
  return l < u && l < 1.0 && u > 0.0;
}

/// The segment a + t d, t in [0, 1], meets the closed box [lo, hi].
bool segment_meets_closed_box(const Vector3& a, const Vector3& d, const Vector3& lo, const Vector3& hi) {
  double l = 0.0, u = 1.0;
  for (int k = 0; k < 3; ++k) {
    if (d[k] == 0.0) {
      if (a[k] < lo[k] || a[k] > hi[k]) return false;
      continue;
    }
    double ta = (lo[k] - a[k]) / d[k];
    double tb = (hi[k] - a[k]) / d[k];
    if (ta > tb) std::swap(ta, tb);
    l = std::max(l, ta);
    u = std::min(u, tb);
    if (l > u) return false;
  }
  return true;
}

/// floor(x / cell), clamped far outside any index so that huge or infinite inputs stay valid ints.
int floor_div(double x, double cell) {
  const double v = std::floor(x / cell);
  return static_cast<int>(std::clamp(v, -1.0e9, 1.0e9));
}

}  // namespace

StaticMap::StaticMap(double resolution_m, double index_cell_m)
    : resolution_(resolution_m), base_index_cell_m_(index_cell_m), index_cell_m_(index_cell_m) {
  if (!(resolution_m > 0.0) || !std::isfinite(resolution_m))
    throw std::invalid_argument("StaticMap: resolution must be > 0");
  if (!(index_cell_m > 0.0) || !std::isfinite(index_cell_m))
    throw std::invalid_argument("StaticMap: index cell size must be > 0");
  octree_ = std::make_unique<octomap::OcTree>(resolution_m);
}

StaticMap StaticMap::from_boxes(const std::vector<Box3>& boxes, double resolution_m) {
  StaticMap m(resolution_m);
  m.insert_boxes(boxes);
  return m;
}

StaticMap::StaticMap(const StaticMap& o)
    : resolution_(o.resolution_),
      base_index_cell_m_(o.base_index_cell_m_),
      index_cell_m_(o.index_cell_m_),
      octree_(std::make_unique<octomap::OcTree>(*o.octree_)),
      boxes_(o.boxes_),
      box_cells_(o.box_cells_),
      bounds_(o.bounds_),
      index_lo_(o.index_lo_),
      index_dims_(o.index_dims_),
      cells_(o.cells_),
      revision_(o.revision_) {}

StaticMap& StaticMap::operator=(const StaticMap& o) {
  if (this != &o) {
    StaticMap copy(o);
    *this = std::move(copy);
  }
  return *this;
}

StaticMap::StaticMap(StaticMap&&) noexcept = default;
StaticMap& StaticMap::operator=(StaticMap&&) noexcept = default;
StaticMap::~StaticMap() = default;

Box3 StaticMap::snapped(const Box3& box) const {
  Box3 s;
  for (int k = 0; k < 3; ++k) {
    const double lo = std::floor(box.min[k] / resolution_ + kSnapEps);
    double hi = std::ceil(box.max[k] / resolution_ - kSnapEps);
    if (hi <= lo) hi = lo + 1.0;  // thinner than a voxel: its one voxel
    s.min[k] = lo * resolution_;
    s.max[k] = hi * resolution_;
  }
  return s;
}

Box3 StaticMap::checked_snap(const Box3& box) const {
  if (!finite(box.min) || !finite(box.max))
    throw std::invalid_argument("StaticMap::insert_box: non-finite box");
  if ((box.max.array() < box.min.array()).any())
    throw std::invalid_argument("StaticMap::insert_box: box with max < min");
  const Box3 s = snapped(box);
  const double limit = (kKeyOffset - 1) * resolution_;
  if ((s.min.array() < -limit).any() || (s.max.array() > limit).any())
    throw std::invalid_argument("StaticMap::insert_box: box outside the octree's range");
  return s;
}

void StaticMap::mark_voxels(const Box3& s, bool lazy) {
  Eigen::Vector3i lo, hi;
  for (int k = 0; k < 3; ++k) {
    lo[k] = static_cast<int>(std::llround(s.min[k] / resolution_));
    hi[k] = static_cast<int>(std::llround(s.max[k] / resolution_)) - 1;
  }
  const float value = octree_->getClampingThresMaxLog();
  for (int z = lo.z(); z <= hi.z(); ++z)
    for (int y = lo.y(); y <= hi.y(); ++y)
      for (int x = lo.x(); x <= hi.x(); ++x) {
        const octomap::OcTreeKey key(static_cast<octomap::key_type>(x + kKeyOffset),
                                     static_cast<octomap::key_type>(y + kKeyOffset),
                                     static_cast<octomap::key_type>(z + kKeyOffset));
        octree_->setNodeValue(key, value, lazy);
      }
}

void StaticMap::insert_box(const Box3& box) {
  const Box3 s = checked_snap(box);
  mark_voxels(s, /*lazy=*/false);
  add_to_index(s);
  ++revision_;
}

void StaticMap::insert_boxes(const std::vector<Box3>& boxes) {
  std::vector<Box3> snapped_boxes;
  snapped_boxes.reserve(boxes.size());
  for (const Box3& b : boxes) snapped_boxes.push_back(checked_snap(b));
  for (const Box3& s : snapped_boxes) mark_voxels(s, /*lazy=*/true);
  octree_->updateInnerOccupancy();
  octree_->prune();
  // Grow the index once to cover all of them, then add.
  Box3 all = bounds_;
  for (const Box3& s : snapped_boxes) all.extend(s);
  if (!snapped_boxes.empty()) {
    const CellRange need = cells_of(all);
    const CellRange have{index_lo_, index_lo_ + index_dims_ - Eigen::Vector3i::Ones()};
    if (cells_.empty() || (need.lo.array() < have.lo.array()).any() ||
        (need.hi.array() > have.hi.array()).any())
      rebuild_index(need);
  }
  for (const Box3& s : snapped_boxes) add_to_index(s);
  ++revision_;
}

StaticMap::CellRange StaticMap::cells_of(const Box3& b) const {
  CellRange r;
  if (b.min.hasNaN() || b.max.hasNaN()) return r;  // empty
  for (int k = 0; k < 3; ++k) {
    r.lo[k] = floor_div(b.min[k], index_cell_m_);
    r.hi[k] = floor_div(b.max[k], index_cell_m_);
  }
  return r;
}

StaticMap::CellRange StaticMap::clamp_to_index(CellRange r) const {
  if (cells_.empty()) return CellRange{};
  const Eigen::Vector3i top = index_lo_ + index_dims_ - Eigen::Vector3i::Ones();
  r.lo = r.lo.cwiseMax(index_lo_);
  r.hi = r.hi.cwiseMin(top);
  return r;
}

void StaticMap::rebuild_index(const CellRange& must_cover) {
  // The union of what is indexed and what must be, grown by a margin so that a map built box by
  // box rebuilds only O(log) times.
  Box3 world = bounds_;
  world.extend(Box3(must_cover.lo.cast<double>() * index_cell_m_,
                    (must_cover.hi.cast<double>() + Vector3::Ones()) * index_cell_m_));
  const Vector3 margin = (0.25 * world.size()).cwiseMax(Vector3::Constant(2.0 * base_index_cell_m_));
  world = world.inflated(margin);
  index_cell_m_ = base_index_cell_m_;
  CellRange r;
  for (;;) {
    r = cells_of(world);
    const Eigen::Vector3i dims = r.hi - r.lo + Eigen::Vector3i::Ones();
    const double n = static_cast<double>(dims.x()) * dims.y() * dims.z();
    if (n <= static_cast<double>(kMaxIndexCells)) break;
    index_cell_m_ *= 2.0;
  }
  index_lo_ = r.lo;
  index_dims_ = r.hi - r.lo + Eigen::Vector3i::Ones();
  cells_.assign(static_cast<std::size_t>(index_dims_.prod()), {});
  for (std::size_t id = 0; id < boxes_.size(); ++id) {
    const CellRange c = cells_of(boxes_[id]);
    box_cells_[id] = c;
    for (int z = c.lo.z(); z <= c.hi.z(); ++z)
      for (int y = c.lo.y(); y <= c.hi.y(); ++y)
        for (int x = c.lo.x(); x <= c.hi.x(); ++x)
          cells_[cell_index(x, y, z)].push_back(static_cast<std::uint32_t>(id));
  }
}

void StaticMap::add_to_index(const Box3& s) {
  CellRange c = cells_of(s);
  const Eigen::Vector3i top = index_lo_ + index_dims_ - Eigen::Vector3i::Ones();
  if (cells_.empty() || (c.lo.array() < index_lo_.array()).any() || (c.hi.array() > top.array()).any()) {
    rebuild_index(c);
    c = cells_of(s);  // the cell size may have changed
  }
  const auto id = static_cast<std::uint32_t>(boxes_.size());
  boxes_.push_back(s);
  box_cells_.push_back(c);
  bounds_.extend(s);
  for (int z = c.lo.z(); z <= c.hi.z(); ++z)
    for (int y = c.lo.y(); y <= c.hi.y(); ++y)
      for (int x = c.lo.x(); x <= c.hi.x(); ++x) cells_[cell_index(x, y, z)].push_back(id);
}

bool StaticMap::occupied(const Vector3& p) const {
  if (boxes_.empty() || !finite(p)) return false;
  octomap::key_type key[3];
  for (int k = 0; k < 3; ++k) {
    const double i = std::floor(p[k] / resolution_);
    if (i < -kKeyOffset || i >= kKeyOffset) return false;
    key[k] = static_cast<octomap::key_type>(static_cast<int>(i) + kKeyOffset);
  }
  const octomap::OcTreeNode* node = octree_->search(octomap::OcTreeKey(key[0], key[1], key[2]));
  return node != nullptr && octree_->isNodeOccupied(node);
}

bool StaticMap::box_free(const Box3& box) const {
  const CellRange q = clamp_to_index(cells_of(box));
  if (q.empty()) return true;
  for (int z = q.lo.z(); z <= q.hi.z(); ++z)
    for (int y = q.lo.y(); y <= q.hi.y(); ++y)
      for (int x = q.lo.x(); x <= q.hi.x(); ++x)
        for (std::uint32_t id : cells_[cell_index(x, y, z)])
          if (boxes_[id].overlaps_interior(box)) return false;
  return true;
}

bool StaticMap::segment_free(const Vector3& a, const Vector3& b, const Vector3& half_extents) const {
  const Box3 sweep(a.cwiseMin(b) - half_extents, a.cwiseMax(b) + half_extents);
  const CellRange q = clamp_to_index(cells_of(sweep));
  if (q.empty()) return true;
  const Vector3 d = b - a;
  const bool single_cell = q.lo == q.hi;
  for (int z = q.lo.z(); z <= q.hi.z(); ++z)
    for (int y = q.lo.y(); y <= q.hi.y(); ++y)
      for (int x = q.lo.x(); x <= q.hi.x(); ++x) {
        const auto& ids = cells_[cell_index(x, y, z)];
        if (ids.empty()) continue;
        if (!single_cell) {
          // Skip the cells of the sweep's bounding box that the swept box does not reach.
          const Vector3 c(x, y, z);
          const Vector3 lo = c * index_cell_m_ - half_extents;
          const Vector3 hi = (c + Vector3::Ones()) * index_cell_m_ + half_extents;
          if (!segment_meets_closed_box(a, d, lo, hi)) continue;
        }
        for (std::uint32_t id : ids) {
          const Box3& o = boxes_[id];
          if (segment_meets_open_box(a, d, o.min - half_extents, o.max + half_extents)) return false;
        }
      }
  return true;
}

StaticMap::CellRange StaticMap::query_cells(const Vector3& p, double radius) const {
  const Box3 region = std::isfinite(radius) ? Box3(p, p).inflated(std::max(radius, 0.0)) : bounds_;
  return clamp_to_index(cells_of(region));
}

template <class Visit>
void StaticMap::visit_boxes(const CellRange& q, Visit&& visit) const {
  if (q.empty()) return;
  for (int z = q.lo.z(); z <= q.hi.z(); ++z)
    for (int y = q.lo.y(); y <= q.hi.y(); ++y)
      for (int x = q.lo.x(); x <= q.hi.x(); ++x) {
        const Eigen::Vector3i cell(x, y, z);
        for (std::uint32_t id : cells_[cell_index(x, y, z)]) {
          // Report each box only in the first query cell it occupies.
          if (box_cells_[id].lo.cwiseMax(q.lo) != cell) continue;
          visit(id);
        }
      }
}

template <class Keep>
void StaticMap::collect_in(const Box3& region, Keep&& keep, std::vector<Box3>& out) const {
  out.clear();
  visit_boxes(clamp_to_index(cells_of(region)), [&](std::uint32_t id) {
    if (keep(id) && boxes_[id].intersects(region)) out.push_back(boxes_[id]);
  });
}

template <class Keep>
void StaticMap::collect_nearest(const Vector3& p, double radius, std::size_t k, Keep&& keep,
                                std::vector<Box3>& out) const {
  out.clear();
  if (k == 0 || boxes_.empty() || !finite(p) || std::isnan(radius)) return;
  thread_local std::vector<std::pair<double, std::uint32_t>> found;
  found.clear();
  visit_boxes(query_cells(p, radius), [&](std::uint32_t id) {
    if (!keep(id)) return;
    const double dist = point_box_distance<double, 3>(p, boxes_[id]).distance;
    if (dist <= radius) found.emplace_back(dist, id);
  });
  const std::size_t n = std::min(k, found.size());
  std::partial_sort(found.begin(), found.begin() + static_cast<std::ptrdiff_t>(n), found.end());
  for (std::size_t i = 0; i < n; ++i) out.push_back(boxes_[found[i].second]);
}

namespace {

/// Membership test of a BoxMask.
struct InMask {
  const StaticMap::BoxMask& mask;
  bool operator()(std::uint32_t id) const { return id < mask.size() && mask[id] != 0; }
};

}  // namespace

void StaticMap::boxes_in(const Box3& region, std::vector<Box3>& out) const {
  collect_in(region, [](std::uint32_t) { return true; }, out);
}

void StaticMap::boxes_in(const Box3& region, const BoxMask& mask, std::vector<Box3>& out) const {
  collect_in(region, InMask{mask}, out);
}

void StaticMap::nearest_boxes(const Vector3& p, double radius, std::size_t k, std::vector<Box3>& out) const {
  collect_nearest(p, radius, k, [](std::uint32_t) { return true; }, out);
}

void StaticMap::nearest_boxes(const Vector3& p, double radius, std::size_t k, const BoxMask& mask,
                              std::vector<Box3>& out) const {
  collect_nearest(p, radius, k, InMask{mask}, out);
}

void StaticMap::box_ids_near(const Vector3& p, double radius, std::vector<std::uint32_t>& out) const {
  out.clear();
  if (boxes_.empty() || !finite(p) || std::isnan(radius)) return;
  visit_boxes(query_cells(p, radius), [&](std::uint32_t id) {
    if (point_box_distance<double, 3>(p, boxes_[id]).distance <= radius) out.push_back(id);
  });
}

double StaticMap::distance(const Vector3& p, double radius) const {
  if (boxes_.empty() || !finite(p) || std::isnan(radius)) return kInf;
  const Box3 region = std::isfinite(radius) ? Box3(p, p).inflated(std::max(radius, 0.0)) : bounds_;
  const CellRange q = clamp_to_index(cells_of(region));
  double best = kInf;
  if (q.empty()) return best;
  for (int z = q.lo.z(); z <= q.hi.z(); ++z)
    for (int y = q.lo.y(); y <= q.hi.y(); ++y)
      for (int x = q.lo.x(); x <= q.hi.x(); ++x)
        for (std::uint32_t id : cells_[cell_index(x, y, z)]) {
          const double dist = point_box_distance<double, 3>(p, boxes_[id]).distance;
          if (dist <= radius && dist < best) best = dist;
        }
  return best;
}

}  // namespace mrnav::map
