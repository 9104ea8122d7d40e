// World generators (DESIGN §5): forest pillars by spaced rejection sampling, a maze from a random
// spanning tree of grid cells with doors (dead-end cells are the U-traps); the dynamic obstacles
// are drawn in world_motions.cpp.
#include <algorithm>
#include <cmath>
#include <numeric>
#include <string>

#include "mrnav/core/error.hpp"
#include "mrnav/sim/world.hpp"
#include "mrnav/sim/world_files.hpp"

namespace mrnav::sim {

using fields::format_number;

const char* to_string(WorldKind k) {
  switch (k) {
    case WorldKind::Forest: return "forest";
    case WorldKind::Maze: return "maze";
    case WorldKind::Boxes: return "boxes";
    case WorldKind::Octomap: return "octomap";
  }
  return "unknown";
}

const char* to_string(RotationDirection d) {
  switch (d) {
    case RotationDirection::CounterClockwise: return "ccw";
    case RotationDirection::Clockwise: return "cw";
    case RotationDirection::Random: return "random";
  }
  return "unknown";
}

void ForestParams::validate() const {
  if (max_width_m < min_width_m) throw ConfigError("max_width_m < min_width_m", {}, 0, 0, "max_width_m");
}

void BoxSpec::validate() const {
  for (int k = 0; k < 3; ++k)
    if (!(max[k] > min[k]))
      throw ConfigError(std::string("max[") + std::to_string(k) + "] " + format_number(max[k]) +
                            " must be above min[" + std::to_string(k) + "] " + format_number(min[k]),
                        {}, 0, 0, "max");
}

void DynamicObstacleParams::validate() const {
  if (max_diagonal_m < min_diagonal_m)
    throw ConfigError("max_diagonal_m < min_diagonal_m", {}, 0, 0, "max_diagonal_m");
  if (max_speed_mps < min_speed_mps) throw ConfigError("max_speed_mps < min_speed_mps", {}, 0, 0, "max_speed_mps");
  check_motion_shares(motions);
}

namespace {

[[noreturn]] void refuse(const std::string& key, const std::string& message) {
  throw ConfigError(message, {}, 0, 0, key);
}

/// The octree keys of map::StaticMap reach 32767 voxels either side of the origin: the workspace
/// (and with it every static box) must lie inside that range.
void check_octree_range(const WorldParams& wp) {
  const double res = wp.static_resolution_m > 0.0 ? wp.static_resolution_m : kDefaultMapResolution_m;
  const double limit = kMaxMapCells * res;
  for (int k = 0; k < 3; ++k) {
    if (std::fabs(wp.workspace_min[k]) > limit)
      refuse(fields::index_key("workspace_min", static_cast<std::size_t>(k)),
             format_number(wp.workspace_min[k]) + " m is outside the static map's range: at static_resolution_m " + format_number(res) +
                 " m the workspace must lie within " + format_number(limit) + " m of the origin");
    if (std::fabs(wp.workspace_max[k]) > limit)
      refuse(fields::index_key("workspace_max", static_cast<std::size_t>(k)),
             format_number(wp.workspace_max[k]) + " m is outside the static map's range: at static_resolution_m " + format_number(res) +
                 " m the workspace must lie within " + format_number(limit) + " m of the origin");
  }
}

/// Pillars are spaced so that their footprints, each grown by min_gap_m / 2, do not overlap: no more
/// than the area inside the border margin (grown likewise) divided by one grown footprint fit.
void check_forest(const WorldParams& wp) {
  const ForestParams& fp = wp.forest;
  const double res = wp.static_resolution_m;
  const double w_min = snapped_pillar_width(fp, res, fp.min_width_m);
  const double w_max = snapped_pillar_width(fp, res, fp.max_width_m);
  const Eigen::Vector3d extent = wp.workspace_max - wp.workspace_min;
  const double free_x = extent.x() - 2.0 * fp.border_margin_m, free_y = extent.y() - 2.0 * fp.border_margin_m;
  if (fp.num_pillars == 0) return;
  if (w_max > free_x || w_max > free_y)
    refuse("forest.max_width_m", "a pillar of " + format_number(w_max) + " m (max_width_m on the static grid) does not fit inside " +
                                     "the workspace's " + format_number(extent.x()) + " x " + format_number(extent.y()) +
                                     " m less border_margin_m " + format_number(fp.border_margin_m) + " m on each side");
  const double cell = w_min + fp.min_gap_m;
  const double fit = (free_x + fp.min_gap_m) * (free_y + fp.min_gap_m) / (cell * cell);
  if (static_cast<double>(fp.num_pillars) > fit)
    refuse("forest.num_pillars", std::to_string(fp.num_pillars) + " pillars cannot be placed: at most " +
                                     format_number(std::floor(fit)) + " pillars of " + format_number(w_min) + " m with min_gap_m " +
                                     format_number(fp.min_gap_m) + " m fit inside the border margin");
}

/// Cells of the maze grid along one axis, as generate_maze makes them (computed in double: no
/// overflow for any extent and cell size).
double maze_cells(double extent, double cell_size) { return std::max(1.0, std::round(extent / cell_size)); }

void check_maze(const WorldParams& wp) {
  const MazeParams& mp = wp.maze;
  const Eigen::Vector3d extent = wp.workspace_max - wp.workspace_min;
  const double nx = maze_cells(extent.x(), mp.cell_size_m), ny = maze_cells(extent.y(), mp.cell_size_m);
  if (nx * ny > kMaxMazeCells)
    refuse("maze.cell_size_m", "cell_size_m " + format_number(mp.cell_size_m) + " m makes " + format_number(nx) + " x " + format_number(ny) +
                                   " cells; the maze generator takes at most " + format_number(kMaxMazeCells) +
                                   " (raise cell_size_m)");
  // A door sits between the walls that meet at each end of its wall: a cell edge must hold both.
  const double edge = std::min(extent.x() / nx, extent.y() / ny);
  const double need = mp.door_width_m + 2.0 * mp.wall_thickness_m;
  if (edge < need)
    refuse("maze.cell_size_m", "cells of " + format_number(edge) + " m cannot hold a door: a cell edge must be at least " +
                                   format_number(need) + " m (door_width_m " + format_number(mp.door_width_m) + " + 2 x wall_thickness_m " +
                                   format_number(mp.wall_thickness_m) + ")");
  // A spanning tree of k >= 2 cells has at most k - 1 leaves; one cell has none.
  const double most = nx * ny >= 2.0 ? nx * ny - 1.0 : 0.0;
  if (static_cast<double>(mp.min_u_traps) > most)
    refuse("maze.min_u_traps", std::to_string(mp.min_u_traps) + " dead ends cannot exist in a " + format_number(nx) + " x " +
                                   format_number(ny) + " maze: at most " + format_number(most));
}

/// The keys of the user-given worlds: each read by its kind only (a key another kind ignores would
/// hide a mistake), inline boxes inside the workspace.
void check_given(const WorldParams& wp) {
  if (wp.kind != WorldKind::Boxes && !wp.boxes.empty()) refuse("boxes", "world.boxes is read only with kind boxes");
  if (wp.kind != WorldKind::Boxes && !wp.boxes_file.empty())
    refuse("boxes_file", "world.boxes_file is read only with kind boxes");
  if (wp.kind != WorldKind::Octomap && !wp.octomap_file.empty())
    refuse("octomap_file", "world.octomap_file is read only with kind octomap");
  if (wp.kind == WorldKind::Boxes && wp.boxes.empty() && wp.boxes_file.empty())
    refuse("kind", "kind boxes needs world.boxes or world.boxes_file (or both)");
  if (wp.kind == WorldKind::Octomap && wp.octomap_file.empty())
    refuse("kind", "kind octomap needs world.octomap_file");
  const Box3 ws(wp.workspace_min, wp.workspace_max);
  for (std::size_t i = 0; i < wp.boxes.size(); ++i) {
    const BoxSpec& b = wp.boxes[i];
    if (!ws.contains(Box3(b.min, b.max)))
      refuse(fields::index_key("boxes", i), "box [" + format_number(b.min.x()) + ", " + format_number(b.min.y()) + ", " + format_number(b.min.z()) +
                                                "] .. [" + format_number(b.max.x()) + ", " + format_number(b.max.y()) + ", " +
                                                format_number(b.max.z()) + "] is not inside the workspace");
  }
}

void check_dynamic(const WorldParams& wp) {
  const DynamicObstacleParams& dp = wp.dynamic;
  check_dynamic_motions(wp);
  if (dp.count == 0) return;
  const Eigen::Vector3d extent = wp.workspace_max - wp.workspace_min;
  if (dp.max_diagonal_m > extent.minCoeff())
    refuse("dynamic.max_diagonal_m", "obstacles of diagonal " + format_number(dp.max_diagonal_m) +
                                         " m do not fit in the workspace, whose smallest extent is " +
                                         format_number(extent.minCoeff()) + " m");
  for (int k = 0; k < 2; ++k)
    if (!(dp.rotation_center_xy[k] >= wp.workspace_min[k] && dp.rotation_center_xy[k] <= wp.workspace_max[k]))
      refuse("dynamic.rotation_center_xy", "the rotation axis (" + format_number(dp.rotation_center_xy.x()) + ", " +
                                               format_number(dp.rotation_center_xy.y()) + ") must lie inside the workspace");
}

void check_prior(const WorldParams& wp) {
  const PriorMapParams& p = wp.prior;
  if (p.missing_share + p.moved_share > 1.0 + 1e-12)
    refuse("prior.moved_share", "missing_share " + format_number(p.missing_share) + " + moved_share " + format_number(p.moved_share) +
                                    " exceeds 1: a box is either missing from the prior map or moved in it");
}

}  // namespace

double footprint_gap(const Box3& a, const Box3& b) {
  const double dx = std::max({0.0, a.min.x() - b.max.x(), b.min.x() - a.max.x()});
  const double dy = std::max({0.0, a.min.y() - b.max.y(), b.min.y() - a.max.y()});
  return std::sqrt(dx * dx + dy * dy);
}

double snapped_pillar_width(const ForestParams& fp, double res, double w) {
  if (!(res > 0.0)) return w;
  // Snapped widths stay within [min, max] when the grid allows it.
  const double w_lo = std::ceil(fp.min_width_m / res - 1e-9);
  const double w_hi = std::floor(fp.max_width_m / res + 1e-9);
  double cells = std::round(w / res);
  if (w_lo <= w_hi) cells = std::clamp(cells, w_lo, w_hi);
  return std::max(1.0, cells) * res;
}

void WorldParams::validate() const {
  if (!(workspace_max.array() > workspace_min.array()).all())
    throw ConfigError("workspace_max must exceed workspace_min on every axis", {}, 0, 0, "workspace_max");
  check_octree_range(*this);
  if (kind == WorldKind::Forest) check_forest(*this);
  if (kind == WorldKind::Maze) check_maze(*this);
  check_given(*this);
  check_dynamic(*this);
  check_prior(*this);
}

namespace {

/// Rounds x to the nearest multiple of res (res = 0: unchanged).
double snap(double x, double res) { return res > 0.0 ? std::round(x / res) * res : x; }
double snap_down(double x, double res) { return res > 0.0 ? std::floor(x / res + 1e-9) * res : x; }
double snap_up(double x, double res) { return res > 0.0 ? std::ceil(x / res - 1e-9) * res : x; }

/// Snaps every face to the grid (keeping at least one cell per axis) and clips to the workspace.
/// Returns false when nothing is left.
bool snap_and_clip(Box3& b, const Box3& ws, double res) {
  for (int k = 0; k < 3; ++k) {
    double lo = snap(b.min[k], res), hi = snap(b.max[k], res);
    if (res > 0.0 && hi - lo < res * 0.5) hi = lo + res;
    b.min[k] = std::max(lo, ws.min[k]);
    b.max[k] = std::min(hi, ws.max[k]);
    if (!(b.max[k] > b.min[k])) return false;
  }
  return true;
}

/// The pillars placed so far, binned by centre on a grid of cells no smaller than the largest
/// pillar plus the gap: a pillar closer than the gap to a new one has its centre in one of the 3 x 3
/// cells around the new one's, so each attempt checks a few pillars, not all of them. The cells
/// grow until there are at most about four per pillar.
class PillarIndex {
 public:
  PillarIndex(const Box3& ws, double reach, std::size_t pillars) : origin_(ws.min.x(), ws.min.y()) {
    const double lx = ws.max.x() - ws.min.x(), ly = ws.max.y() - ws.min.y();
    cell_ = std::max(reach, 1e-9);
    const double max_cells = 4.0 * static_cast<double>(pillars) + 16.0;
    while ((std::floor(lx / cell_) + 1.0) * (std::floor(ly / cell_) + 1.0) > max_cells) cell_ *= 2.0;
    nx_ = static_cast<int>(std::floor(lx / cell_)) + 1;
    ny_ = static_cast<int>(std::floor(ly / cell_)) + 1;
    head_.assign(static_cast<std::size_t>(nx_) * static_cast<std::size_t>(ny_), -1);
  }
  /// True when no pillar in the index has an xy gap below `gap` to `b`.
  bool clear_of(const Box3& b, double gap, const std::vector<Box3>& pillars) const {
    const int ci = column(b.center().x(), 0), cj = column(b.center().y(), 1);
    for (int j = std::max(0, cj - 1); j <= std::min(ny_ - 1, cj + 1); ++j)
      for (int i = std::max(0, ci - 1); i <= std::min(nx_ - 1, ci + 1); ++i)
        for (int k = head_[cell(i, j)]; k >= 0; k = next_[static_cast<std::size_t>(k)])
          if (footprint_gap(b, pillars[static_cast<std::size_t>(k)]) < gap) return false;
    return true;
  }
  /// Adds pillars.back().
  void add_last(const std::vector<Box3>& pillars) {
    const Eigen::Vector3d c = pillars.back().center();
    const std::size_t h = cell(column(c.x(), 0), column(c.y(), 1));
    next_.push_back(head_[h]);
    head_[h] = static_cast<int>(pillars.size() - 1);
  }

 private:
  int column(double x, int axis) const {
    const int n = axis == 0 ? nx_ : ny_;
    const double i = std::floor((x - origin_[axis]) / cell_);
    return static_cast<int>(std::clamp(i, 0.0, static_cast<double>(n - 1)));
  }
  std::size_t cell(int i, int j) const {
    return static_cast<std::size_t>(j) * static_cast<std::size_t>(nx_) + static_cast<std::size_t>(i);
  }
  Eigen::Vector2d origin_;
  double cell_ = 1.0;
  int nx_ = 1, ny_ = 1;
  std::vector<int> head_;  ///< first pillar of each cell, -1: none
  std::vector<int> next_;  ///< next pillar in the same cell, -1: none
};

/// Fisher-Yates shuffle with the project's RNG.
template <class Vec>
void shuffle(Vec& v, Rng& rng) {
  for (std::size_t i = v.size(); i > 1; --i) {
    const auto j = static_cast<std::size_t>(rng.uniform_int(0, static_cast<std::int64_t>(i - 1)));
    std::swap(v[i - 1], v[j]);
  }
}

std::vector<Box3> generate_forest(const WorldParams& wp, const Box3& ws, const Rng& rng) {
  const ForestParams& fp = wp.forest;
  const double res = wp.static_resolution_m;
  Rng r = rng.stream("forest");
  std::vector<Box3> pillars;
  pillars.reserve(static_cast<std::size_t>(fp.num_pillars));
  const double eps = 1e-9;
  // Pillars closer than the gap have centres less than the largest pillar plus the gap apart.
  PillarIndex index(ws, snapped_pillar_width(fp, res, fp.max_width_m) + fp.min_gap_m + res + eps,
                    static_cast<std::size_t>(fp.num_pillars));
  int attempts = 0;
  while (static_cast<int>(pillars.size()) < fp.num_pillars && attempts < fp.max_attempts) {
    ++attempts;
    const double w = snapped_pillar_width(fp, res, r.uniform(fp.min_width_m, fp.max_width_m));
    const double lo_x = ws.min.x() + fp.border_margin_m + w / 2, hi_x = ws.max.x() - fp.border_margin_m - w / 2;
    const double lo_y = ws.min.y() + fp.border_margin_m + w / 2, hi_y = ws.max.y() - fp.border_margin_m - w / 2;
    if (hi_x < lo_x || hi_y < lo_y)
      throw ConfigError("a pillar of width " + format_number(w) + " m does not fit inside the border margin", {}, 0, 0,
                        "forest.max_width_m");
    const double cx = r.uniform(lo_x, hi_x), cy = r.uniform(lo_y, hi_y);
    const double x0 = snap(cx - w / 2, res), y0 = snap(cy - w / 2, res);
    Box3 b(Eigen::Vector3d(x0, y0, ws.min.z()), Eigen::Vector3d(x0 + w, y0 + w, ws.max.z()));
    // Snapping may have moved the pillar into the margin.
    if (b.min.x() < ws.min.x() + fp.border_margin_m - eps || b.max.x() > ws.max.x() - fp.border_margin_m + eps ||
        b.min.y() < ws.min.y() + fp.border_margin_m - eps || b.max.y() > ws.max.y() - fp.border_margin_m + eps)
      continue;
    if (index.clear_of(b, fp.min_gap_m - eps, pillars)) {
      pillars.push_back(b);
      index.add_last(pillars);
    }
  }
  if (static_cast<int>(pillars.size()) < fp.num_pillars)
    throw ConfigError("placed only " + std::to_string(pillars.size()) + " of " + std::to_string(fp.num_pillars) +
                          " pillars with min_gap_m " + format_number(fp.min_gap_m) + " m in max_attempts " +
                          std::to_string(fp.max_attempts) + " attempts; lower num_pillars or min_gap_m",
                      {}, 0, 0, "forest.num_pillars");
  return pillars;
}

// ---- maze ---------------------------------------------------------------------------------------

struct Edge {
  int a = 0, b = 0;      ///< cell ids (b is the +x or +y neighbour of a)
  bool vertical = true;  ///< wall parallel to y (between x-neighbours)
};

int find_root(std::vector<int>& parent, int x) {
  while (parent[static_cast<std::size_t>(x)] != x) {
    parent[static_cast<std::size_t>(x)] = parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(x)])];
    x = parent[static_cast<std::size_t>(x)];
  }
  return x;
}

/// The maze as a graph: the grid's cells, the walls between neighbours (edges), which have a door
/// (open) and each cell's number of doors.
struct MazeGraph {
  int nx = 1, ny = 1;
  double cx = 0, cy = 0;  ///< cell edge lengths [m]
  std::vector<Edge> edges;
  std::vector<char> open;
  std::vector<int> degree;
};

MazeGraph maze_grid(const MazeParams& mp, const Box3& ws) {
  MazeGraph g;
  g.nx = std::max(1, static_cast<int>(std::lround((ws.max.x() - ws.min.x()) / mp.cell_size_m)));
  g.ny = std::max(1, static_cast<int>(std::lround((ws.max.y() - ws.min.y()) / mp.cell_size_m)));
  g.cx = (ws.max.x() - ws.min.x()) / g.nx;
  g.cy = (ws.max.y() - ws.min.y()) / g.ny;
  for (int j = 0; j < g.ny; ++j)
    for (int i = 0; i + 1 < g.nx; ++i) g.edges.push_back({j * g.nx + i, j * g.nx + i + 1, true});
  for (int j = 0; j + 1 < g.ny; ++j)
    for (int i = 0; i < g.nx; ++i) g.edges.push_back({j * g.nx + i, (j + 1) * g.nx + i, false});
  g.open.assign(g.edges.size(), 0);
  g.degree.assign(static_cast<std::size_t>(g.nx * g.ny), 0);
  return g;
}

void open_door(MazeGraph& g, std::size_t e) {
  g.open[e] = 1;
  ++g.degree[static_cast<std::size_t>(g.edges[e].a)];
  ++g.degree[static_cast<std::size_t>(g.edges[e].b)];
}

/// One attempt at the doors: a randomised Kruskal spanning tree (a uniform-looking tree with many
/// dead ends), min_u_traps of its dead ends kept closed, extra doors (loops) elsewhere. False when
/// the tree has too few dead ends.
bool try_maze_doors(const MazeParams& mp, MazeGraph& g, Rng& r) {
  const std::size_t ne = g.edges.size();
  const int ncells = g.nx * g.ny;
  std::vector<std::size_t> order(ne);
  std::iota(order.begin(), order.end(), std::size_t{0});
  shuffle(order, r);
  std::vector<int> parent(static_cast<std::size_t>(ncells));
  std::iota(parent.begin(), parent.end(), 0);
  std::fill(g.open.begin(), g.open.end(), 0);
  std::fill(g.degree.begin(), g.degree.end(), 0);
  std::vector<std::size_t> closed;
  for (std::size_t e : order) {
    const int ra = find_root(parent, g.edges[e].a), rb = find_root(parent, g.edges[e].b);
    if (ra != rb) {
      parent[static_cast<std::size_t>(ra)] = rb;
      open_door(g, e);
    } else {
      closed.push_back(e);
    }
  }
  std::vector<int> dead_ends;
  for (int c = 0; c < ncells; ++c)
    if (g.degree[static_cast<std::size_t>(c)] == 1) dead_ends.push_back(c);
  if (static_cast<int>(dead_ends.size()) < mp.min_u_traps) return false;
  shuffle(dead_ends, r);
  std::vector<char> is_protected(static_cast<std::size_t>(ncells), 0);
  for (int k = 0; k < mp.min_u_traps; ++k) is_protected[static_cast<std::size_t>(dead_ends[static_cast<std::size_t>(k)])] = 1;
  const auto extra = static_cast<std::size_t>(std::lround(mp.extra_door_fraction * static_cast<double>(closed.size())));
  std::size_t opened = 0;
  for (std::size_t e : closed) {
    if (opened >= extra) break;
    if (is_protected[static_cast<std::size_t>(g.edges[e].a)] || is_protected[static_cast<std::size_t>(g.edges[e].b)]) continue;
    open_door(g, e);
    ++opened;
  }
  return true;
}

/// The walls with their door gaps (door positions drawn from `r`); returns each open edge's door.
std::vector<Box3> add_maze_walls(const WorldParams& wp, const Box3& ws, const MazeGraph& g, Rng& r, World& world) {
  const MazeParams& mp = wp.maze;
  const double res = wp.static_resolution_m, t = mp.wall_thickness_m;
  const double z0 = ws.min.z(), z1 = ws.max.z();
  auto add_box = [&](Box3 b) {
    if (snap_and_clip(b, ws, res)) world.static_boxes.push_back(b);
  };
  // A wall runs along its edge, extended by t/2 at both ends to close the corners.
  std::vector<Box3> doors(g.edges.size());
  for (std::size_t e = 0; e < g.edges.size(); ++e) {
    const Edge& ed = g.edges[e];
    const int ia = ed.a % g.nx, ja = ed.a / g.nx;
    // Wall line (across) and its extent (along).
    const double across = ed.vertical ? ws.min.x() + (ia + 1) * g.cx : ws.min.y() + (ja + 1) * g.cy;
    const double along0 = ed.vertical ? ws.min.y() + ja * g.cy : ws.min.x() + ia * g.cx;
    const double along1 = along0 + (ed.vertical ? g.cy : g.cx);
    auto make = [&](double s0, double s1) {
      return ed.vertical ? Box3(Eigen::Vector3d(across - t / 2, s0, z0), Eigen::Vector3d(across + t / 2, s1, z1))
                         : Box3(Eigen::Vector3d(s0, across - t / 2, z0), Eigen::Vector3d(s1, across + t / 2, z1));
    };
    if (!g.open[e]) {
      add_box(make(along0 - t / 2, along1 + t / 2));
      continue;
    }
    const double g_lo = along0 + t, g_hi = along1 - t - mp.door_width_m;
    double d0, d1;
    if (g_hi < g_lo) {  // the door does not fit between the junctions: the wall is removed
      d0 = along0 + t / 2;
      d1 = along1 - t / 2;
    } else {
      const double at = r.uniform(g_lo, g_hi);
      d0 = snap_down(at, res);
      d1 = snap_up(at + mp.door_width_m, res);
      add_box(make(along0 - t / 2, d0));
      add_box(make(d1, along1 + t / 2));
    }
    doors[e] = make(d0, d1);
  }
  if (mp.outer_walls) {
    add_box(Box3(Eigen::Vector3d(ws.min.x(), ws.min.y(), z0), Eigen::Vector3d(ws.min.x() + t, ws.max.y(), z1)));
    add_box(Box3(Eigen::Vector3d(ws.max.x() - t, ws.min.y(), z0), Eigen::Vector3d(ws.max.x(), ws.max.y(), z1)));
    add_box(Box3(Eigen::Vector3d(ws.min.x(), ws.min.y(), z0), Eigen::Vector3d(ws.max.x(), ws.min.y() + t, z1)));
    add_box(Box3(Eigen::Vector3d(ws.min.x(), ws.max.y() - t, z0), Eigen::Vector3d(ws.max.x(), ws.max.y(), z1)));
  }
  return doors;
}

/// U-traps: every cell with a single door (only with outer walls is a border cell closed).
void add_u_traps(const MazeParams& mp, const Box3& ws, const MazeGraph& g, const std::vector<Box3>& doors, World& world) {
  const double t = mp.wall_thickness_m, z0 = ws.min.z(), z1 = ws.max.z();
  for (int c = 0; c < g.nx * g.ny; ++c) {
    if (g.degree[static_cast<std::size_t>(c)] != 1) continue;
    const int i = c % g.nx, j = c / g.nx;
    if (!mp.outer_walls && (i == 0 || j == 0 || i == g.nx - 1 || j == g.ny - 1)) continue;
    UTrap trap;
    const double lx = i == 0 ? t : t / 2, hx = i == g.nx - 1 ? t : t / 2;
    const double ly = j == 0 ? t : t / 2, hy = j == g.ny - 1 ? t : t / 2;
    trap.region = Box3(Eigen::Vector3d(ws.min.x() + i * g.cx + lx, ws.min.y() + j * g.cy + ly, z0),
                       Eigen::Vector3d(ws.min.x() + (i + 1) * g.cx - hx, ws.min.y() + (j + 1) * g.cy - hy, z1));
    for (std::size_t e = 0; e < g.edges.size(); ++e) {
      if (!g.open[e] || (g.edges[e].a != c && g.edges[e].b != c)) continue;
      trap.door = doors[e];
      const double sgn = g.edges[e].a == c ? 1.0 : -1.0;
      trap.opening = g.edges[e].vertical ? Eigen::Vector3d(sgn, 0, 0) : Eigen::Vector3d(0, sgn, 0);
    }
    world.u_traps.push_back(trap);
  }
}

void generate_maze(const WorldParams& wp, const Box3& ws, const Rng& rng, World& world) {
  const MazeParams& mp = wp.maze;
  MazeGraph g = maze_grid(mp, ws);
  Rng r = rng.stream("maze");
  bool found = false;
  for (int attempt = 0; attempt < mp.max_attempts && !found; ++attempt) {
    r = rng.stream("maze", static_cast<std::uint64_t>(attempt));
    found = try_maze_doors(mp, g, r);
  }
  if (!found)
    throw ConfigError("no spanning tree with min_u_traps " + std::to_string(mp.min_u_traps) + " dead ends in " +
                          "max_attempts " + std::to_string(mp.max_attempts) + " attempts on a " + std::to_string(g.nx) +
                          " x " + std::to_string(g.ny) + " grid; lower min_u_traps or cell_size_m",
                      {}, 0, 0, "maze.min_u_traps");
  const std::vector<Box3> doors = add_maze_walls(wp, ws, g, r, world);
  add_u_traps(mp, ws, g, doors, world);
}

}  // namespace

World generate_world(const WorldParams& params, const Rng& rng) {
  check_fields(params);
  World w;
  w.kind = params.kind;
  w.workspace = Box3(params.workspace_min, params.workspace_max);
  w.static_resolution_m = params.static_resolution_m;
  switch (params.kind) {
    case WorldKind::Forest: w.static_boxes = generate_forest(params, w.workspace, rng); break;
    case WorldKind::Maze: generate_maze(params, w.workspace, rng, w); break;
    case WorldKind::Boxes:
    case WorldKind::Octomap: w.static_boxes = load_world_boxes(params, w.workspace, w.static_resolution_m); break;
  }
  w.dynamic_obstacles = generate_dynamic_obstacles(params.dynamic, w, rng);
  return w;
}

}  // namespace mrnav::sim
