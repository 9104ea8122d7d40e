// Static worlds that come from the user rather than a generator (world.kind boxes and octomap,
// docs/own-world.md): boxes inline or from a CSV file, an OctoMap file whose occupied voxels are
// merged into few axis-aligned boxes, and the way back, any world's static boxes written as an
// OctoMap file (`mrnav export-map`).
//
// The loaded world is a list of boxes like a generated one, so LH, MH, SH, start sampling and the
// collision checker all see it the same way. For an OctoMap world the boxes are voxel-aligned at
// the tree's resolution and their union is exactly the tree's occupied voxels, so the octree the
// simulator rebuilds from them (map::StaticMap, same resolution, same key grid) has the same
// occupied cells as the file's tree.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "mrnav/sim/world.hpp"

namespace octomap {
class OcTree;
}

namespace mrnav::sim {

/// Most finest-level voxels an OctoMap world may have (merging visits each one).
inline constexpr double kMaxOctomapVoxels = 5.0e7;

/// Makes world.boxes_file and world.octomap_file absolute, relative paths taken from the directory
/// of `scenario_file` (so that a run's copy of the scenario finds them from anywhere).
void resolve_world_files(WorldParams& world, const std::string& scenario_file);

/// The boxes of a CSV file: one box a line, minx,miny,minz,maxx,maxy,maxz [m]; blank lines and
/// text after '#' are ignored; the first line may be a header (a line whose first field is not a
/// number). Throws ConfigError located at the file, line and column (key `key`) for a field that is
/// not a finite number, a line without six fields, a box whose max is not above its min, a box not
/// inside `workspace`, a file with no box, or a file that cannot be read.
std::vector<Box3> read_boxes_csv(const std::string& path, const Box3& workspace, const std::string& key);

/// Reads an OctoMap file: .bt (binary, OcTree::readBinary) or .ot (full, AbstractOcTree::read,
/// which must hold an OcTree). Throws ConfigError (key `key`) when it cannot.
std::unique_ptr<octomap::OcTree> read_octomap(const std::string& path, const std::string& key);

/// The occupied voxels (OcTree::isNodeOccupied leaves, expanded to the finest level) merged into
/// disjoint voxel-aligned boxes whose union is exactly those voxels: greedy, in z-y-x order of the
/// voxels, each box grown along x, then y, then z as far as the voxels it adds are all occupied and
/// not yet taken. Throws ConfigError (key `key`) above kMaxOctomapVoxels voxels.
std::vector<Box3> merge_occupied_voxels(const octomap::OcTree& tree, const std::string& key);

/// The occupied finest-level voxels of `tree` as key triples (x, y, z), sorted by z, y, x.
std::vector<std::array<std::uint16_t, 3>> occupied_voxel_keys(const octomap::OcTree& tree);

/// The static boxes of a boxes or octomap world (generate_world's part for these kinds).
/// Boxes are grown outwards to the static_resolution_m grid; an octomap world takes its tree's
/// resolution as its static resolution (`resolution_out`).
std::vector<Box3> load_world_boxes(const WorldParams& params, const Box3& workspace, double& resolution_out);

/// The octree of `boxes` at `resolution_m` (each box grown outwards to that grid, as map::StaticMap
/// does), written to `path`: OctoMap's binary format for .bt, its full format for .ot. Throws
/// ConfigError when the file cannot be written or the extension is neither.
void write_octomap(const std::vector<Box3>& boxes, double resolution_m, const std::string& path);

}  // namespace mrnav::sim
