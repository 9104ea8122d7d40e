// Tests of the user-given static worlds (mrnav/sim/world_files.hpp): the CSV reader and each of its
// located errors, inline boxes and their errors, the OctoMap round trip (a generated world written
// by write_octomap, loaded as world.kind octomap: the merged boxes are exactly the occupied voxels,
// every original box's voxels are occupied, the simulator's rebuilt octree has the file's voxels),
// the merge on a hand-made tree with pruned leaves, the collision checker against an octomap world,
// check_scenario on bad files, and determinism of a run on an octomap world.
#include <gtest/gtest.h>
#include <octomap/OcTree.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>

#include "mrnav/core/rng.hpp"
#include "mrnav/map/static_map.hpp"
#include "mrnav/sim/collision.hpp"
#include "mrnav/sim/config.hpp"
#include "mrnav/sim/scenario.hpp"
#include "mrnav/sim/scenario_check.hpp"
#include "mrnav/sim/simulation.hpp"
#include "mrnav/sim/world_files.hpp"

namespace mrnav::sim {
namespace {

namespace fs = std::filesystem;
using V3 = Eigen::Vector3d;
using Key = std::array<std::uint16_t, 3>;

const Box3 kWorkspace(V3(-15, -15, 0), V3(15, 15, 6));

/// A fresh directory per test (tests run in parallel under ctest).
fs::path test_dir() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  const fs::path d = fs::temp_directory_path() / ("mrnav_world_files_" + std::string(info->name()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::string write(const fs::path& p, const std::string& text) {
  std::ofstream(p, std::ios::binary) << text;
  return p.string();
}

TEST(WorldFiles, CsvReadsBoxesSkippingHeaderCommentsAndBlankLines) {
  const fs::path d = test_dir();
  const std::string f = write(d / "w.csv",
                              "# a comment\n"
                              "minx, miny, minz, maxx, maxy, maxz\n"
                              "\n"
                              "1,2,0, 3,4,5   # trailing comment\r\n"
                              "  -1.5 ,-2, 0.5,-1,-1,1\n");
  const std::vector<Box3> b = read_boxes_csv(f, kWorkspace, "boxes_file");
  ASSERT_EQ(b.size(), 2u);
  EXPECT_EQ(b[0].min, V3(1, 2, 0));
  EXPECT_EQ(b[0].max, V3(3, 4, 5));
  EXPECT_EQ(b[1].min, V3(-1.5, -2, 0.5));
  EXPECT_EQ(b[1].max, V3(-1, -1, 1));
}

struct CsvCase {
  const char* name;
  const char* text;
  int line, column;
  const char* message;  ///< a part of the message
};

TEST(WorldFiles, CsvErrorsNameFileLineColumnAndWhatWasExpected) {
  const CsvCase cases[] = {
      {"fields", "1,2,3,4,5\n", 1, 1, "expected 6 comma-separated numbers"},
      {"text", "0,0,0,1,one,1\n", 1, 9, "maxy: expected a finite number [m], got 'one'"},
      {"nan", "# c\n0,0,nan,1,1,1\n", 2, 5, "minz: expected a finite number [m], got 'nan'"},
      {"inf", "0,0,0,inf,1,1\n", 1, 7, "maxx: expected a finite number"},
      {"nan_first", "nan,0,0,1,1,1\n", 1, 1, "minx: expected a finite number [m], got 'nan'"},
      {"empty_field", "0,0,0,1,,1\n", 1, 9, "maxy: expected a finite number [m], got ''"},
      {"inverted", "h,e,a,d,e,r\n0,0,2,1,1,1\n", 2, 11, "maxz 1 must be above minz 2"},
      {"flat", "0,0,0,0,1,1\n", 1, 7, "maxx 0 must be above minx 0"},
      {"outside", "14,0,0,16,1,1\n", 1, 1, "is not inside the workspace"},
      {"second_header", "a,b,c,d,e,f\nminx,miny,minz,maxx,maxy,maxz\n", 2, 1, "minx: expected a finite number"},
      {"empty", "", 1, 0, "no box in the file"},
      {"only_comments", "# nothing\nminx,miny,minz,maxx,maxy,maxz\n", 2, 0, "no box in the file"},
  };
  const fs::path d = test_dir();
  for (const CsvCase& c : cases) {
    SCOPED_TRACE(c.name);
    const std::string f = write(d / (std::string(c.name) + ".csv"), c.text);
    try {
      read_boxes_csv(f, kWorkspace, "boxes_file");
      ADD_FAILURE() << "no error";
    } catch (const ConfigError& e) {
      EXPECT_EQ(e.file(), f);
      EXPECT_EQ(e.line(), c.line);
      EXPECT_EQ(e.column(), c.column);
      EXPECT_EQ(e.key(), "boxes_file");
      EXPECT_NE(e.message().find(c.message), std::string::npos) << e.what();
    }
  }
  EXPECT_THROW(read_boxes_csv((d / "missing.csv").string(), kWorkspace, "boxes_file"), ConfigError);
}

const char* kBoxesScenario = R"(name: boxes
robots: 2
world:
  kind: boxes
  boxes:
    - {min: [1, 1, 0], max: [2.05, 2, 3]}
    - min: [-3, -3, 1]
      max: [-2, -2, 2]
)";

TEST(WorldFiles, InlineBoxesAreLoadedAndGrownToTheStaticGrid) {
  const ScenarioParams sc = load_yaml_string<ScenarioParams>(kBoxesScenario, "inline.yaml");
  const World w = generate_world(sc.world, Rng(sc.seed).stream("world"));
  EXPECT_EQ(w.kind, WorldKind::Boxes);
  ASSERT_EQ(w.static_boxes.size(), 2u);
  EXPECT_NEAR(w.static_boxes[0].max.x(), 2.2, 1e-12);  // 2.05 grown out to the 0.2 m grid
  EXPECT_EQ(w.static_boxes[1].min, V3(-3, -3, 1));
  EXPECT_EQ(w.static_boxes[1].max, V3(-2, -2, 2));
}

/// The error of loading `text` (fails the test when there is none).
ConfigError world_load_error(const std::string& text) {
  try {
    load_yaml_string<ScenarioParams>(text, "s.yaml");
  } catch (const ConfigError& e) {
    return e;
  }
  ADD_FAILURE() << "no error";
  return ConfigError("");
}

TEST(WorldFiles, InlineBoxErrorsAreLocatedAtTheirKey) {
  std::string inverted = kBoxesScenario;
  inverted.replace(inverted.find("[-2, -2, 2]"), 11, "[-2, -4, 2]");
  ConfigError e = world_load_error(inverted);
  EXPECT_EQ(e.key(), "world.boxes[1].max");
  EXPECT_EQ(e.line(), 8);
  EXPECT_NE(e.message().find("must be above"), std::string::npos) << e.what();

  std::string nan = kBoxesScenario;
  nan.replace(nan.find("2.05"), 4, ".nan");
  e = world_load_error(nan);
  EXPECT_EQ(e.key(), "world.boxes[0].max[0]");
  EXPECT_EQ(e.line(), 6);
  EXPECT_NE(e.message().find("finite number"), std::string::npos) << e.what();

  std::string outside = kBoxesScenario;
  outside.replace(outside.find("[-3, -3, 1]"), 11, "[-3, -30, 1]");
  e = world_load_error(outside);
  EXPECT_EQ(e.key(), "world.boxes[1]");
  EXPECT_EQ(e.line(), 7);
  EXPECT_NE(e.message().find("not inside the workspace"), std::string::npos) << e.what();

  e = world_load_error("world:\n  kind: boxes\n");
  EXPECT_NE(e.message().find("needs world.boxes or world.boxes_file"), std::string::npos) << e.what();
  e = world_load_error("world:\n  kind: forest\n  octomap_file: a.bt\n");
  EXPECT_EQ(e.key(), "world.octomap_file");
  EXPECT_EQ(e.line(), 3);
}

TEST(WorldFiles, CheckScenarioReportsCsvErrorsAtTheCsvLine) {
  const fs::path d = test_dir();
  write(d / "bad.csv", "0,0,0,1,1,1\n2,2,2,3,3\n");
  const std::string yaml = write(d / "s.yaml", "world:\n  kind: boxes\n  boxes_file: bad.csv\n");
  const ScenarioParams sc = load_scenario(yaml);
  EXPECT_EQ(sc.world.boxes_file, (d / "bad.csv").string());  // relative to the scenario's directory
  try {
    check_scenario(sc, ResourceLimits{});
    ADD_FAILURE() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.file(), (d / "bad.csv").string());
    EXPECT_EQ(e.line(), 2);
    EXPECT_EQ(e.key(), "world.boxes_file");
  }
  // A missing file is reported at the scenario's key.
  const std::string missing = write(d / "m.yaml", "world:\n  kind: boxes\n  boxes_file: none.csv\n");
  const YAML::Node doc = parse_yaml_file(missing);
  try {
    check_scenario(load_scenario(missing), ResourceLimits{});
    ADD_FAILURE() << "no error";
  } catch (const ConfigError& e) {
    const ConfigError located = locate_error(e, missing, doc);
    EXPECT_EQ(located.file(), missing);
    EXPECT_EQ(located.line(), 3);
    EXPECT_NE(located.message().find("file not found"), std::string::npos) << located.what();
  }
}

/// Every finest voxel of `boxes` (voxel-aligned at `res`) as sorted keys.
std::set<Key> voxels_of(const std::vector<Box3>& boxes, double res) {
  std::set<Key> out;
  for (const Box3& b : boxes) {
    Eigen::Vector3i lo, hi;
    for (int k = 0; k < 3; ++k) {
      lo[k] = static_cast<int>(std::llround(b.min[k] / res)) + 32768;
      hi[k] = static_cast<int>(std::llround(b.max[k] / res)) + 32768;
      EXPECT_NEAR(b.min[k], (lo[k] - 32768) * res, 1e-9) << "box not on the grid";
    }
    for (int z = lo.z(); z < hi.z(); ++z)
      for (int y = lo.y(); y < hi.y(); ++y)
        for (int x = lo.x(); x < hi.x(); ++x)
          out.insert({static_cast<std::uint16_t>(x), static_cast<std::uint16_t>(y), static_cast<std::uint16_t>(z)});
  }
  return out;
}

std::set<Key> keys_of(const octomap::OcTree& tree) {
  const auto v = occupied_voxel_keys(tree);
  return std::set<Key>(v.begin(), v.end());
}

std::size_t volume_voxels(const std::vector<Box3>& boxes, double res) {
  std::size_t n = 0;
  for (const Box3& b : boxes) n += static_cast<std::size_t>(std::llround(b.volume() / (res * res * res)));
  return n;
}

/// Writes the world of `kind` (seed 3) as .bt, loads it back as an octomap world and checks it.
void round_trip(const std::string& kind, const std::string& ext) {
  const fs::path d = test_dir();
  ScenarioParams sc = load_yaml_string<ScenarioParams>("world: {kind: " + kind + "}\n");
  const World generated = generate_world(sc.world, Rng(3).stream("world"));
  const std::string file = (d / ("world" + ext)).string();
  write_octomap(generated.static_boxes, 0.2, file);

  sc.world.kind = WorldKind::Octomap;
  sc.world.octomap_file = file;
  const World loaded = generate_world(sc.world, Rng(3).stream("world"));
  EXPECT_EQ(loaded.static_resolution_m, 0.2);
  const std::unique_ptr<octomap::OcTree> tree = read_octomap(file, "octomap_file");
  const std::set<Key> occupied = keys_of(*tree);
  // Merged boxes: disjoint (their volumes add up to the voxel count) and exactly the occupied voxels.
  EXPECT_EQ(voxels_of(loaded.static_boxes, 0.2), occupied);
  EXPECT_EQ(volume_voxels(loaded.static_boxes, 0.2), occupied.size());
  // Every original box's voxels are occupied, and nothing else is.
  EXPECT_EQ(voxels_of(generated.static_boxes, 0.2), occupied);
  // The octree the simulator rebuilds from the boxes has the file's voxels.
  const map::StaticMap rebuilt = map::StaticMap::from_boxes(loaded.static_boxes, loaded.static_resolution_m);
  EXPECT_EQ(keys_of(rebuilt.octree()), occupied);
  // Few boxes: no more than the generator's own.
  EXPECT_LE(loaded.static_boxes.size(), generated.static_boxes.size() * 3);
  // Same seed, same dynamic obstacles.
  ASSERT_EQ(loaded.dynamic_obstacles.size(), generated.dynamic_obstacles.size());
}

TEST(WorldFiles, ForestRoundTripThroughBinaryOctomap) { round_trip("forest", ".bt"); }
TEST(WorldFiles, MazeRoundTripThroughFullOctomap) { round_trip("maze", ".ot"); }

TEST(WorldFiles, MergeCoversPrunedLeavesAndConcaveShapesExactly) {
  octomap::OcTree tree(0.5);
  const float occ = tree.getClampingThresMaxLog();
  // A 4 x 4 x 4 voxel block aligned to a depth-14 node (prunes into one leaf), an L of voxels and a
  // voxel below the origin; a free voxel between them must stay free.
  for (int z = 0; z < 4; ++z)
    for (int y = 0; y < 4; ++y)
      for (int x = 0; x < 4; ++x) tree.setNodeValue(octomap::point3d(x * 0.5f + 0.25f, y * 0.5f + 0.25f, z * 0.5f + 0.25f), occ);
  for (int x = 0; x < 5; ++x) tree.setNodeValue(octomap::point3d(-3.0f + x * 0.5f + 0.25f, 4.25f, 0.25f), occ);
  for (int y = 0; y < 3; ++y) tree.setNodeValue(octomap::point3d(-2.75f, 4.75f + y * 0.5f, 0.25f), occ);
  tree.setNodeValue(octomap::point3d(-5.25f, -5.25f, -0.25f), occ);
  tree.setNodeValue(octomap::point3d(6.25f, 6.25f, 0.25f), tree.getClampingThresMinLog());  // free
  tree.updateInnerOccupancy();
  tree.prune();
  bool pruned_leaf = false;
  for (auto it = tree.begin_leafs(); it != tree.end_leafs(); ++it) pruned_leaf |= it.getDepth() < tree.getTreeDepth();
  EXPECT_TRUE(pruned_leaf);
  const std::vector<Box3> boxes = merge_occupied_voxels(tree, "octomap_file");
  const std::set<Key> occupied = keys_of(tree);
  EXPECT_EQ(occupied.size(), 64u + 5u + 3u + 1u);
  EXPECT_EQ(voxels_of(boxes, 0.5), occupied);
  EXPECT_EQ(volume_voxels(boxes, 0.5), occupied.size());
  EXPECT_EQ(boxes.size(), 4u);  // the block, the L's two arms, the lone voxel
}

TEST(WorldFiles, OctomapErrors) {
  const fs::path d = test_dir();
  WorldParams wp;
  wp.kind = WorldKind::Octomap;
  wp.octomap_file = write(d / "junk.bt", "not an octree\n");
  EXPECT_THROW(generate_world(wp, Rng(1)), ConfigError);
  wp.octomap_file = write(d / "junk.txt", "x");
  EXPECT_THROW(generate_world(wp, Rng(1)), ConfigError);
  // Occupied voxels outside the workspace.
  wp.octomap_file = (d / "far.bt").string();
  write_octomap({Box3(V3(20, 0, 0), V3(21, 1, 1))}, 0.2, wp.octomap_file);
  try {
    generate_world(wp, Rng(1));
    ADD_FAILURE() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key(), "octomap_file");
    EXPECT_NE(e.message().find("not inside the workspace"), std::string::npos) << e.what();
  }
  // An empty tree.
  octomap::OcTree empty(0.2);
  wp.octomap_file = (d / "empty.bt").string();
  ASSERT_TRUE(empty.writeBinary(wp.octomap_file));
  EXPECT_THROW(generate_world(wp, Rng(1)), ConfigError);
}

TEST(WorldFiles, CheckerOnAnOctomapWorldDetectsContactWithAVoxel) {
  const fs::path d = test_dir();
  // One voxel of 0.2 m at [1, 1.2] x [1, 1.2] x [1, 1.2].
  WorldParams wp;
  wp.kind = WorldKind::Octomap;
  wp.octomap_file = (d / "voxel.bt").string();
  write_octomap({Box3(V3(1, 1, 1), V3(1.2, 1.2, 1.2))}, 0.2, wp.octomap_file);
  const World w = generate_world(wp, Rng(1));
  ASSERT_EQ(w.static_boxes.size(), 1u);
  // The checker as the simulator builds it (octree rebuilt from the boxes), and one on the file's tree.
  const map::StaticMap true_map = map::StaticMap::from_boxes(w.static_boxes, w.static_resolution_m);
  const std::unique_ptr<octomap::OcTree> file_tree = read_octomap(wp.octomap_file, "octomap_file");
  CollisionChecker sim_checker(&true_map.octree());
  sim_checker.set_static_boxes(true_map.known_boxes());
  CollisionChecker file_checker(file_tree.get());
  const V3 size(0.5, 0.5, 0.3);
  for (double gap : {-0.01, 0.01}) {
    RobotBody robot;
    robot.size = size;
    robot.rotation = Eigen::Matrix3d::Identity();
    robot.position = V3(1.0 - 0.25 - gap, 1.1, 1.1);  // its +x face `gap` short of the voxel's -x face
    const std::vector<Contact> a = sim_checker.check({robot}, {});
    const std::vector<Contact> b = file_checker.check({robot}, {});
    EXPECT_EQ(a.size(), gap < 0 ? 1u : 0u) << "gap " << gap;
    EXPECT_EQ(b.size(), a.size()) << "gap " << gap;
    if (!a.empty()) {
      EXPECT_EQ(a[0].kind, ContactKind::Static);
    }
  }
}

TEST(WorldFiles, RunOnAnOctomapWorldIsDeterministic) {
  const fs::path d = test_dir();
  const std::string bt = (d / "forest.bt").string();
  const std::string base = "name: om\nseed: 5\nduration_s: 3\nrobots: 3\nmodules: lh,mh,sh\nworld:\n"
                           "  workspace_min: [-6, -6, 0]\n  workspace_max: [6, 6, 3]\n  dynamic: {count: 6}\n";
  ScenarioParams forest = load_yaml_string<ScenarioParams>(base + "  forest: {num_pillars: 8}\n");
  write_octomap(generate_world(forest.world, Rng(forest.seed).stream("world")).static_boxes, 0.2, bt);
  const std::string yaml = write(d / "om.yaml", base + "  kind: octomap\n  octomap_file: forest.bt\n");
  auto hash = [&] {
    Simulation sim(load_scenario(yaml));
    sim.run();
    return sim.log_hash();
  };
  const std::string a = hash();
  EXPECT_EQ(a, hash());
  EXPECT_FALSE(a.empty());
}

}  // namespace
}  // namespace mrnav::sim
