// Tests of LH's prior map (mrnav/sim/world_prior.hpp): the drawn counts, determinism, the moved
// boxes' shifts, extra boxes shaped like the world's and never on a start or scripted goal, and
// the refusals that name their keys.
#include "mrnav/sim/world_prior.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <string>

#include "mrnav/core/error.hpp"
#include "mrnav/sim/config.hpp"
#include "mrnav/sim/scenario_check.hpp"

namespace mrnav::sim {
namespace {

using V3 = Eigen::Vector3d;

WorldParams forest(int pillars, double missing, int extra, double moved) {
  WorldParams p;
  p.kind = WorldKind::Forest;
  p.forest.num_pillars = pillars;
  p.prior.missing_share = missing;
  p.prior.extra_count = extra;
  p.prior.moved_share = moved;
  return p;
}

bool contains(const std::vector<Box3>& boxes, const Box3& b) {
  return std::find(boxes.begin(), boxes.end(), b) != boxes.end();
}

TEST(WorldPrior, PerfectPriorIsTheTruth) {
  const WorldParams wp = forest(40, 0.0, 0, 0.0);
  const World w = generate_world(wp, Rng(3).stream("world"));
  const PriorWorld p = make_prior_world(wp, w, {}, Rng(3).stream("world"));
  EXPECT_TRUE(p.perfect());
  EXPECT_EQ(p.boxes, w.static_boxes);
}

TEST(WorldPrior, CountsMissingMovedAndExtraBoxes) {
  const WorldParams wp = forest(50, 0.2, 7, 0.1);
  const World w = generate_world(wp, Rng(5).stream("world"));
  const PriorWorld p = make_prior_world(wp, w, {}, Rng(5).stream("world"));
  ASSERT_EQ(p.missing.size(), 10u);
  ASSERT_EQ(p.moved.size(), 5u);
  EXPECT_EQ(p.extra, 7u);
  EXPECT_EQ(p.boxes.size(), 50u - 10u + 7u);
  for (std::uint32_t id : p.missing) EXPECT_FALSE(contains(p.boxes, w.static_boxes[id])) << id;
  for (std::uint32_t id : p.moved) {
    EXPECT_FALSE(std::binary_search(p.missing.begin(), p.missing.end(), id)) << id;
    EXPECT_FALSE(contains(p.boxes, w.static_boxes[id])) << id;
  }
  // Kept and moved boxes keep the world's order; a moved box is its true box shifted horizontally.
  std::size_t k = 0, m = 0;
  for (std::uint32_t id = 0; id < w.static_boxes.size(); ++id) {
    if (std::binary_search(p.missing.begin(), p.missing.end(), id)) continue;
    const Box3& truth = w.static_boxes[id];
    const Box3& prior = p.boxes[k++];
    if (m < p.moved.size() && p.moved[m] == id) {
      ++m;
      const V3 shift = prior.min - truth.min;
      EXPECT_EQ(prior.size(), truth.size());
      EXPECT_EQ(shift.z(), 0.0);
      EXPECT_GT(shift.norm(), 0.0);
      EXPECT_LE(shift.norm(), wp.prior.moved_distance_m + 1e-9);
    } else {
      EXPECT_EQ(prior, truth);
    }
  }
  // Extra boxes: forest pillars of the drawn widths, clear of every true pillar by the gap.
  for (std::size_t i = p.boxes.size() - p.extra; i < p.boxes.size(); ++i) {
    const Box3& b = p.boxes[i];
    EXPECT_GE(b.size().x(), wp.forest.min_width_m - 1e-9);
    EXPECT_LE(b.size().x(), wp.forest.max_width_m + 1e-9);
    EXPECT_EQ(b.min.z(), w.workspace.min.z());
    EXPECT_EQ(b.max.z(), w.workspace.max.z());
    for (const Box3& t : w.static_boxes) EXPECT_GE(footprint_gap(b, t), wp.forest.min_gap_m - 1e-6);
  }
}

TEST(WorldPrior, SameSeedSamePriorOtherSeedOtherPrior) {
  const WorldParams wp = forest(50, 0.2, 5, 0.2);
  const World w = generate_world(wp, Rng(9).stream("world"));
  const PriorWorld a = make_prior_world(wp, w, {}, Rng(9).stream("world"));
  const PriorWorld b = make_prior_world(wp, w, {}, Rng(9).stream("world"));
  const PriorWorld c = make_prior_world(wp, w, {}, Rng(10).stream("world"));
  EXPECT_EQ(a.boxes, b.boxes);
  EXPECT_EQ(a.missing, b.missing);
  EXPECT_EQ(a.moved, b.moved);
  EXPECT_NE(a.boxes, c.boxes);
}

TEST(WorldPrior, ExtraAndMovedBoxesNeverCoverAStartOrScriptedGoal) {
  ScenarioParams sc;
  sc.world = forest(60, 0.1, 40, 0.5);
  sc.robots = 12;
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    const World w = generate_world(sc.world, Rng(seed).stream("world"));
    PlacementParams placement = sc.placement;
    const std::vector<V3> starts = sample_starts(w, 12, placement, Rng(seed).stream("placement"));
    const std::vector<Box3> clear = prior_keep_clear(sc, placement.robot_size_m, starts);
    ASSERT_EQ(clear.size(), starts.size());
    const PriorWorld p = make_prior_world(sc.world, w, clear, Rng(seed).stream("world"));
    for (const Box3& b : p.boxes) {
      if (contains(w.static_boxes, b)) continue;  // a kept true box: the start's clearance holds already
      for (const Box3& c : clear) EXPECT_FALSE(b.overlaps_interior(c)) << seed;
    }
  }
  sc.robots = 1;
  ScriptedRobot r;
  r.start = V3(0, 0, 2);
  r.goals = {V3(3, 3, 2), V3(-4, 2, 1)};
  sc.script = {r};
  const std::vector<Box3> clear = prior_keep_clear(sc, sc.placement.robot_size_m, {r.start});
  ASSERT_EQ(clear.size(), 3u);
  EXPECT_TRUE(clear[2].contains(Box3::from_center_size(V3(-4, 2, 1), sc.placement.robot_size_m)));
}

TEST(WorldPrior, ExtraBoxesOfAGivenWorldCopyTheMedianBox) {
  WorldParams wp;
  wp.kind = WorldKind::Boxes;
  wp.workspace_min = V3(-10, -10, 0);
  wp.workspace_max = V3(10, 10, 4);
  for (double e : {0.4, 0.6, 1.0}) {
    BoxSpec b;
    b.min = V3(-8 + 5 * e, 0, 0);
    b.max = b.min + V3(e, e, 2.0);
    wp.boxes.push_back(b);
  }
  wp.prior.extra_count = 4;
  const World w = generate_world(wp, Rng(1).stream("world"));
  const PriorWorld p = make_prior_world(wp, w, {}, Rng(1).stream("world"));
  ASSERT_EQ(p.boxes.size(), 7u);
  for (std::size_t i = 3; i < 7; ++i) {
    EXPECT_TRUE(p.boxes[i].size().isApprox(V3(0.6, 0.6, 2.0), 1e-9)) << p.boxes[i].size().transpose();
    EXPECT_EQ(p.boxes[i].min.z(), 0.0);
    EXPECT_TRUE(w.workspace.contains(p.boxes[i]));
    for (const Box3& t : w.static_boxes) EXPECT_FALSE(p.boxes[i].overlaps_interior(t));
  }
}

std::string refused(const std::string& yaml) {
  try {
    const ScenarioParams sc = load_yaml_string<ScenarioParams>(yaml, "t.yaml");
    ResourceLimits limits;
    check_scenario(sc, limits);
  } catch (const ConfigError& e) {
    return e.key() + " | " + e.what();
  }
  return "";
}

TEST(WorldPrior, RefusalsNameTheirKeys) {
  std::string why = refused("world:\n  prior:\n    missing_share: 0.7\n    moved_share: 0.5\n");
  EXPECT_EQ(why.rfind("world.prior.moved_share |", 0), 0u) << why;
  EXPECT_NE(why.find("t.yaml:4:5:"), std::string::npos) << why;
  why = refused("world:\n  prior:\n    missing_share: 1.5\n");
  EXPECT_EQ(why.rfind("world.prior.missing_share |", 0), 0u) << why;
  why = refused("world:\n  prior:\n    extra_boxes: 3\n");
  EXPECT_NE(why.find("t.yaml:3:5:"), std::string::npos) << why;
  EXPECT_NE(why.find("extra_boxes"), std::string::npos) << why;
  // Too many extra boxes for the free space: refused by the check, before a run starts.
  why = refused("modules: lh,mh,sh\nworld:\n  workspace_min: [-4, -4, 0]\n  workspace_max: [4, 4, 3]\n"
                "  forest: {num_pillars: 4}\n  prior:\n    extra_count: 200\n    max_attempts: 2000\n");
  EXPECT_EQ(why.rfind("world.prior.extra_count |", 0), 0u) << why;
  EXPECT_NE(why.find("placed only"), std::string::npos) << why;
  // Without LH there is no prior map to draw.
  EXPECT_EQ(refused("modules: mh,sh\nworld:\n  workspace_min: [-4, -4, 0]\n  workspace_max: [4, 4, 3]\n"
                    "  forest: {num_pillars: 4}\n  prior:\n    extra_count: 200\n    max_attempts: 2000\n"),
            "");
}

}  // namespace
}  // namespace mrnav::sim
