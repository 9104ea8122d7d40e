// User-given static worlds: CSV and inline boxes, OctoMap files merged into boxes, and the export of
// a world's boxes as an OctoMap file (see world_files.hpp).
#include "mrnav/sim/world_files.hpp"

#include <octomap/AbstractOcTree.h>
#include <octomap/OcTree.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <stdexcept>
#include <string_view>
#include <tuple>
#include <unordered_set>

#include "mrnav/core/error.hpp"
#include "mrnav/core/fields.hpp"
#include "mrnav/map/static_map.hpp"

namespace mrnav::sim {

namespace {

using fields::format_number;

namespace fs = std::filesystem;

/// Largest CSV file read [bytes]: far more boxes than any planner can use.
constexpr std::uintmax_t kMaxCsvBytes = std::uintmax_t{64} << 20;
/// OctoMap's key of the voxel whose lower corner is the origin (tree_max_val of its 16-level trees).
constexpr int kKeyOffset = 32768;
constexpr const char* kAxes[3] = {"x", "y", "z"};
constexpr const char* kColumns[6] = {"minx", "miny", "minz", "maxx", "maxy", "maxz"};


std::string point(const Eigen::Vector3d& p) {
  return "[" + format_number(p.x()) + ", " + format_number(p.y()) + ", " + format_number(p.z()) + "]";
}

/// A file the loaders may read: present, regular (a pipe or device could block), not huge.
void check_readable(const std::string& path, std::uintmax_t max_bytes, const std::string& key) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw ConfigError(path + ": file not found", {}, 0, 0, key);
  if (!fs::is_regular_file(path, ec)) throw ConfigError(path + ": not a regular file", {}, 0, 0, key);
  const std::uintmax_t size = fs::file_size(path, ec);
  if (ec || size > max_bytes)
    throw ConfigError(path + ": larger than " + std::to_string(max_bytes >> 20) + " MiB", {}, 0, 0, key);
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
  return s;
}

/// One comma-separated field and the 1-based column where its text starts.
struct CsvField {
  std::string_view text;
  int column = 1;
};

std::vector<CsvField> split_fields(std::string_view line) {
  std::vector<CsvField> out;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    const std::string_view raw = line.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start);
    const std::string_view text = trim(raw);
    const std::size_t lead = text.empty() ? 0 : static_cast<std::size_t>(text.data() - raw.data());
    out.push_back({text, static_cast<int>(start + lead + 1)});
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return out;
}

/// The field as a finite number; false when it is not one (from_chars also reads "nan" and "inf").
bool parse_number(std::string_view s, double& out) {
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  if (s.empty()) return false;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), out, std::chars_format::general);
  return r.ec == std::errc() && r.ptr == s.data() + s.size() && std::isfinite(out);
}

/// Parses one content line (comment and blanks removed) into a box, checking it.
Box3 parse_box_line(std::string_view line, int line_no, const std::string& path, const Box3& workspace,
                    const std::string& key) {
  const std::vector<CsvField> f = split_fields(line);
  auto fail = [&](int column, const std::string& message) -> void {
    throw ConfigError(message, path, line_no, column, key);
  };
  if (f.size() != 6)
    fail(1, "expected 6 comma-separated numbers minx,miny,minz,maxx,maxy,maxz [m], got " + std::to_string(f.size()) +
                (f.size() == 1 ? " field" : " fields"));
  double v[6];
  for (std::size_t i = 0; i < 6; ++i)
    if (!parse_number(f[i].text, v[i]))
      fail(f[i].column, std::string(kColumns[i]) + ": expected a finite number [m], got '" + std::string(f[i].text) + "'");
  const Box3 box(Eigen::Vector3d(v[0], v[1], v[2]), Eigen::Vector3d(v[3], v[4], v[5]));
  for (int k = 0; k < 3; ++k)
    if (!(box.max[k] > box.min[k]))
      fail(f[static_cast<std::size_t>(3 + k)].column, std::string("max") + kAxes[k] + " " + format_number(box.max[k]) +
                                                          " must be above min" + kAxes[k] + " " + format_number(box.min[k]));
  if (!workspace.contains(box))
    fail(1, "box " + point(box.min) + " .. " + point(box.max) + " is not inside the workspace " + point(workspace.min) +
                " .. " + point(workspace.max) + " (world.workspace_min, world.workspace_max)");
  return box;
}

/// A CSV line is a header when its first field is not a number at all ("nan" and "inf" are numbers
/// here, so that a first box with them is reported rather than skipped).
bool looks_like_header(std::string_view line) {
  std::string_view s = split_fields(line).front().text;
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  double v = 0.0;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v, std::chars_format::general);
  return s.empty() || r.ptr != s.data() + s.size();
}

/// While alive, what OctoMap's readers print to std::cerr and std::cout (progress lines, and the
/// reason of a failure) is kept here instead: it would mix with the program's output, and a
/// failure's reason belongs in the located error.
class CapturedStderr {
 public:
  CapturedStderr() : old_err_(std::cerr.rdbuf(text_.rdbuf())), old_out_(std::cout.rdbuf(text_.rdbuf())) {}
  ~CapturedStderr() {
    std::cerr.rdbuf(old_err_);
    std::cout.rdbuf(old_out_);
  }
  CapturedStderr(const CapturedStderr&) = delete;
  CapturedStderr& operator=(const CapturedStderr&) = delete;
  /// The last line printed, as " (OctoMap: ...)", or "".
  std::string reason() const {
    std::string t = text_.str();
    while (!t.empty() && (t.back() == '\n' || t.back() == ' ')) t.pop_back();
    const std::size_t nl = t.rfind('\n');
    if (nl != std::string::npos) t = t.substr(nl + 1);
    return t.empty() ? std::string() : " (OctoMap: " + t + ")";
  }

 private:
  std::ostringstream text_;
  std::streambuf* old_err_;
  std::streambuf* old_out_;
};

/// Grows each face outwards to the grid of `res` (0: unchanged), then clips to the workspace (whose
/// faces need not lie on the grid).
Box3 snap_outwards(const Box3& b, double res, const Box3& ws) {
  if (!(res > 0.0)) return b;
  Box3 s;
  for (int k = 0; k < 3; ++k) {
    s.min[k] = std::max(ws.min[k], std::floor(b.min[k] / res + 1e-9) * res);
    s.max[k] = std::min(ws.max[k], std::ceil(b.max[k] / res - 1e-9) * res);
  }
  return s;
}

std::string extension(const std::string& path) {
  std::string e = fs::path(path).extension().string();
  for (char& c : e) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return e;
}

/// The octree's resolution must let map::StaticMap hold the workspace (its keys reach kMaxMapCells).
void check_tree_range(double res, const Box3& ws, const std::string& key) {
  const double limit = kMaxMapCells * res;
  if ((ws.min.array().abs() > limit).any() || (ws.max.array().abs() > limit).any())
    throw ConfigError("at the octree's resolution " + format_number(res) + " m the workspace must lie within " + format_number(limit) +
                          " m of the origin",
                      {}, 0, 0, key);
}

std::vector<Box3> load_octomap_boxes(const WorldParams& params, const Box3& ws, double& resolution_out) {
  const std::string key = "octomap_file";
  const std::unique_ptr<octomap::OcTree> tree = read_octomap(params.octomap_file, key);
  resolution_out = tree->getResolution();
  check_tree_range(resolution_out, ws, key);
  std::vector<Box3> boxes = merge_occupied_voxels(*tree, key);
  if (boxes.empty()) throw ConfigError(params.octomap_file + ": the octree has no occupied voxel", {}, 0, 0, key);
  Box3 all = Box3::empty();
  for (const Box3& b : boxes) all.extend(b);
  // Voxel faces are multiples of the resolution; allow their rounding against a workspace face.
  const double tol = 1e-9 * std::max(1.0, ws.max.cwiseAbs().maxCoeff() + ws.min.cwiseAbs().maxCoeff());
  if (!ws.inflated(tol).contains(all))
    throw ConfigError(params.octomap_file + ": the occupied voxels span " + point(all.min) + " .. " + point(all.max) +
                          ", not inside the workspace " + point(ws.min) + " .. " + point(ws.max) +
                          "; widen world.workspace_min and world.workspace_max",
                      {}, 0, 0, key);
  for (Box3& b : boxes) b = Box3(b.min.cwiseMax(ws.min), b.max.cwiseMin(ws.max));
  return boxes;
}

}  // namespace

void resolve_world_files(WorldParams& world, const std::string& scenario_file) {
  const fs::path dir = fs::absolute(fs::path(scenario_file)).parent_path();
  for (std::string* p : {&world.boxes_file, &world.octomap_file})
    if (!p->empty() && fs::path(*p).is_relative()) *p = (dir / *p).lexically_normal().string();
}

std::vector<Box3> read_boxes_csv(const std::string& path, const Box3& workspace, const std::string& key) {
  check_readable(path, kMaxCsvBytes, key);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError(path + ": cannot open the file for reading", {}, 0, 0, key);
  std::vector<Box3> boxes;
  std::string raw;
  int line_no = 0;
  bool first_content = true;
  while (std::getline(in, raw)) {
    ++line_no;
    std::string_view line(raw);
    line = trim(line.substr(0, line.find('#')));
    if (line.empty()) continue;
    const bool header = first_content && looks_like_header(line);
    first_content = false;
    if (header) continue;
    boxes.push_back(parse_box_line(line, line_no, path, workspace, key));
  }
  if (in.bad()) throw ConfigError("error while reading the file", path, 0, 0, key);
  if (boxes.empty())
    throw ConfigError("no box in the file: expected lines minx,miny,minz,maxx,maxy,maxz [m]", path, std::max(1, line_no),
                      0, key);
  return boxes;
}

std::unique_ptr<octomap::OcTree> read_octomap(const std::string& path, const std::string& key) {
  check_readable(path, std::uintmax_t{4} << 30, key);
  const std::string ext = extension(path);
  if (ext == ".bt") {
    auto tree = std::make_unique<octomap::OcTree>(0.1);  // readBinary takes the file's resolution
    const CapturedStderr log;
    if (!tree->readBinary(path))
      throw ConfigError(path + ": not an OctoMap binary (.bt) file that OcTree::readBinary can read" + log.reason(), {},
                        0, 0, key);
    return tree;
  }
  if (ext == ".ot") {
    const CapturedStderr log;
    std::unique_ptr<octomap::AbstractOcTree> any(octomap::AbstractOcTree::read(path));
    if (!any)
      throw ConfigError(path + ": not an OctoMap (.ot) file that AbstractOcTree::read can read" + log.reason(), {}, 0,
                        0, key);
    if (!dynamic_cast<octomap::OcTree*>(any.get()))
      throw ConfigError(path + ": holds a " + any->getTreeType() + ", expected an OcTree", {}, 0, 0, key);
    return std::unique_ptr<octomap::OcTree>(static_cast<octomap::OcTree*>(any.release()));
  }
  throw ConfigError(path + ": expected an OctoMap file ending in .bt (binary) or .ot (full)", {}, 0, 0, key);
}

std::vector<std::array<std::uint16_t, 3>> occupied_voxel_keys(const octomap::OcTree& tree) {
  const double res = tree.getResolution();
  const unsigned depth = tree.getTreeDepth();
  std::vector<std::array<std::uint16_t, 3>> keys;
  for (auto it = tree.begin_leafs(), end = tree.end_leafs(); it != end; ++it) {
    if (!tree.isNodeOccupied(*it)) continue;
    // A pruned leaf above the finest level stands for n^3 voxels around its centre.
    const int n = 1 << (depth - it.getDepth());
    const octomap::point3d c = it.getCoordinate();
    int lo[3];
    for (int k = 0; k < 3; ++k) lo[k] = static_cast<int>(std::llround(c(k) / res - 0.5 * n)) + kKeyOffset;
    for (int z = 0; z < n; ++z)
      for (int y = 0; y < n; ++y)
        for (int x = 0; x < n; ++x)
          keys.push_back({static_cast<std::uint16_t>(lo[0] + x), static_cast<std::uint16_t>(lo[1] + y),
                          static_cast<std::uint16_t>(lo[2] + z)});
  }
  std::sort(keys.begin(), keys.end(), [](const auto& a, const auto& b) {
    return std::tie(a[2], a[1], a[0]) < std::tie(b[2], b[1], b[0]);
  });
  return keys;
}

namespace {

std::uint64_t pack(int x, int y, int z) {
  return (static_cast<std::uint64_t>(z) << 32) | (static_cast<std::uint64_t>(y) << 16) | static_cast<std::uint64_t>(x);
}

/// Counts the finest voxels of the occupied leaves without expanding them.
double occupied_voxel_count(const octomap::OcTree& tree) {
  double count = 0.0;
  for (auto it = tree.begin_leafs(), end = tree.end_leafs(); it != end; ++it)
    if (tree.isNodeOccupied(*it)) count += std::pow(8.0, static_cast<double>(tree.getTreeDepth() - it.getDepth()));
  return count;
}

}  // namespace

std::vector<Box3> merge_occupied_voxels(const octomap::OcTree& tree, const std::string& key) {
  const double count = occupied_voxel_count(tree);
  if (count > kMaxOctomapVoxels)
    throw ConfigError("the octree has " + format_number(count) + " occupied voxels at its resolution " + format_number(tree.getResolution()) +
                          " m; at most " + format_number(kMaxOctomapVoxels) + " are merged (write the map at a coarser resolution)",
                      {}, 0, 0, key);
  const std::vector<std::array<std::uint16_t, 3>> keys = occupied_voxel_keys(tree);
  // Membership only: the boxes come out in the sorted order of `keys`, whatever the set's order.
  std::unordered_set<std::uint64_t> left;
  left.reserve(keys.size());
  for (const auto& k : keys) left.insert(pack(k[0], k[1], k[2]));
  auto free_run = [&](int x0, int x1, int y, int z) {
    for (int x = x0; x < x1; ++x)
      if (!left.count(pack(x, y, z))) return false;
    return true;
  };
  const double res = tree.getResolution();
  std::vector<Box3> boxes;
  for (const auto& k : keys) {
    const int x0 = k[0], y0 = k[1], z0 = k[2];
    if (!left.count(pack(x0, y0, z0))) continue;
    int x1 = x0 + 1, y1 = y0 + 1, z1 = z0 + 1;
    while (x1 < 65536 && left.count(pack(x1, y0, z0))) ++x1;
    while (y1 < 65536 && free_run(x0, x1, y1, z0)) ++y1;
    auto free_layer = [&](int z) {
      for (int y = y0; y < y1; ++y)
        if (!free_run(x0, x1, y, z)) return false;
      return true;
    };
    while (z1 < 65536 && free_layer(z1)) ++z1;
    for (int z = z0; z < z1; ++z)
      for (int y = y0; y < y1; ++y)
        for (int x = x0; x < x1; ++x) left.erase(pack(x, y, z));
    boxes.emplace_back(Eigen::Vector3d((x0 - kKeyOffset) * res, (y0 - kKeyOffset) * res, (z0 - kKeyOffset) * res),
                       Eigen::Vector3d((x1 - kKeyOffset) * res, (y1 - kKeyOffset) * res, (z1 - kKeyOffset) * res));
  }
  return boxes;
}

std::vector<Box3> load_world_boxes(const WorldParams& params, const Box3& ws, double& resolution_out) {
  if (params.kind == WorldKind::Octomap) return load_octomap_boxes(params, ws, resolution_out);
  resolution_out = params.static_resolution_m;
  std::vector<Box3> boxes;
  for (const BoxSpec& b : params.boxes) boxes.emplace_back(b.min, b.max);
  if (!params.boxes_file.empty()) {
    const std::vector<Box3> from_file = read_boxes_csv(params.boxes_file, ws, "boxes_file");
    boxes.insert(boxes.end(), from_file.begin(), from_file.end());
  }
  for (Box3& b : boxes) b = snap_outwards(b, params.static_resolution_m, ws);
  return boxes;
}

void write_octomap(const std::vector<Box3>& boxes, double resolution_m, const std::string& path) {
  const std::string ext = extension(path);
  if (ext != ".bt" && ext != ".ot")
    throw ConfigError(path + ": expected a file name ending in .bt (OctoMap binary) or .ot (OctoMap full)");
  std::unique_ptr<octomap::OcTree> tree;
  try {
    tree = std::make_unique<octomap::OcTree>(map::StaticMap::from_boxes(boxes, resolution_m).octree());
  } catch (const std::invalid_argument& e) {
    throw ConfigError(std::string("cannot voxelise the world: ") + e.what());
  }
  const bool ok = ext == ".bt" ? tree->writeBinary(path) : tree->write(path);
  if (!ok) throw ConfigError(path + ": cannot write the OctoMap file");
}

}  // namespace mrnav::sim
