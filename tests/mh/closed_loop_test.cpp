// MH in a receding horizon with ideal tracking (the robot jumps along its reference for one
// re-planning period, then re-plans from the reference's state): in seeded forest worlds with a
// straight desired line through the pillars, and in maze worlds with LH's desired trajectories,
// the robot reaches its goal and its swept box never overlaps a static box. With
// MRNAV_MH_RECORD_DIR set, the runs also write the QP instances and plan inputs that
// benchmarks/mh_plan_bench.cpp and qp_instances_test.cpp read (benchmarks/data/).
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "mrnav/core/rng.hpp"
#include "mrnav/lh/desired_trajectory.hpp"
#include "mrnav/map/static_map.hpp"
#include "mrnav/map/test_worlds.hpp"
#include "mrnav/mh/planner.hpp"
#include "mrnav/mh/recording.hpp"

namespace mrnav::mh {
namespace {

using V3 = Eigen::Vector3d;
using Box3 = AlignedBox<double, 3>;

struct Recorder : PlanObserver {
  std::string qp_path;
  int every = 1, seen = 0, written = 0, max_written = 0;
  std::string prefix;
  void on_qp(const qp::Problem& p, const qp::Result&, bool soft) override {
    if (qp_path.empty() || written >= max_written) return;
    if (seen++ % every != 0) return;
    write_qp_instance(qp_path, p, prefix + (soft ? "_soft_" : "_") + std::to_string(written));
    ++written;
  }
};

struct RunResult {
  bool reached = false;
  int plans = 0, failures = 0, soft = 0, collisions = 0;
  double time_s = 0;
};

const char* record_dir() { return std::getenv("MRNAV_MH_RECORD_DIR"); }

// One start -> goal run with ideal tracking.
RunResult run(const map::StaticMap& map, const Box3& workspace, const PiecewiseCurve<double, 3>& desired, const V3& goal,
              const MediumHorizonParams& params, Recorder* rec, const std::string& plan_path, int plan_every,
              int& plans_written, int max_plans_written) {
  RunResult r;
  MediumHorizonPlanner<double, 3> planner(params);
  if (rec) planner.set_observer(rec);
  MediumHorizonOutput<double, 3> out;
  const V3 h(0.25, 0.25, 0.15);
  std::vector<Box3> boxes;
  PiecewiseCurve<double, 3> reference = PiecewiseCurve<double, 3>::piecewise_linear({desired.eval(0.0)}, {});
  double ref_start = 0, t = 0;
  V3 p = desired.eval(0.0), v = V3::Zero(), a = V3::Zero();
  const double dt = params.replan_period_s, t_max = desired.duration() * 3 + 30;
  const Box3 shape(-h, h);
  while (t < t_max) {
    if ((p - goal).norm() < 0.3) {
      r.reached = true;
      break;
    }
    MediumHorizonInput<double, 3> in;
    in.desired = &desired;
    in.desired_time = t;
    in.position = p;
    in.velocity = v;
    in.acceleration = a;
    in.half_extents = h;
    in.workspace = workspace;
    map.boxes_in(planner.planning_region(p, workspace), boxes);
    in.static_boxes = boxes;
    if (!plan_path.empty() && plans_written < max_plans_written && r.plans % plan_every == 0) {
      write_plan_input(plan_path, in, "plan_" + std::to_string(plans_written));
      ++plans_written;
    }
    ++r.plans;
    const Status st = planner.plan(in, out);
    if (std::getenv("MH_DEBUG") && (st != Status::Ok || out.optimization.soft_used)) {
      std::printf("t=%.2f status %s stage %s soft %d fixed %d p=(%.3f %.3f %.3f) v=(%.3f %.3f %.3f) a=(%.3f %.3f %.3f) goal (%.3f %.3f %.3f) exp %zu\n",
                  t, to_string(st), to_string(out.failed_stage), out.optimization.soft_used, out.optimization.fixed_row_violations,
                  p.x(), p.y(), p.z(), v.x(), v.y(), v.z(), a.x(), a.y(), a.z(), out.goal.x(), out.goal.y(), out.goal.z(), out.search.expansions);
      for (const auto& sg : out.path)
        std::printf("  seg (%.3f %.3f %.3f)->(%.3f %.3f %.3f) dur %.3f hits %zu\n", sg.from.x(), sg.from.y(), sg.from.z(), sg.to.x(), sg.to.y(), sg.to.z(), sg.duration, sg.hits.size());
      for (const auto& o : out.obstacles)
        std::printf("  obs [%.2f %.2f]x[%.2f %.2f]\n", o.box.min.x(), o.box.max.x(), o.box.min.y(), o.box.max.y());
    }
    if (st == Status::Ok) {
      reference = out.reference;
      ref_start = t;
      r.soft += out.optimization.soft_used;
    } else {
      ++r.failures;
    }
    // Fly one period along the reference; check the swept box densely.
    for (int s = 1; s <= 20; ++s) {
      const double ts = t + dt * s / 20.0 - ref_start;
      const Box3 robot = shape.translated(reference.eval(ts));
      for (const auto& b : map.known_boxes())
        if (robot.overlaps_interior(b)) {
          ++r.collisions;
          break;
        }
    }
    t += dt;
    p = reference.eval(t - ref_start, 0);
    v = reference.eval(t - ref_start, 1);
    a = reference.eval(t - ref_start, 2);
  }
  r.time_s = t;
  return r;
}

bool free_at(const map::StaticMap& map, const V3& p, const V3& h, const Box3& ws, double clearance) {
  const Box3 b(p - h, p + h);
  return ws.contains(b.inflated(clearance)) && map.box_free(b.inflated(clearance));
}

TEST(MediumHorizonClosedLoop, ForestStraightDesiredLine) {
  const char* dir = record_dir();
  Recorder rec;
  rec.every = 53;
  rec.max_written = 12;
  rec.prefix = "forest";
  std::string plan_path;
  if (dir) {
    rec.qp_path = std::string(dir) + "/mh_qp_forest.txt";
    plan_path = std::string(dir) + "/mh_plan_forest.txt";
    std::remove(rec.qp_path.c_str());
    std::remove(plan_path.c_str());
  }
  int plans_written = 0;
  int reached = 0, runs = 0;
  for (std::uint64_t seed = 1; seed <= 6; ++seed) {
    Rng rng = Rng(seed).stream("forest");
    const auto boxes = map::make_forest_world(rng);
    const map::StaticMap map = map::StaticMap::from_boxes(boxes, 0.2);
    const Box3 ws(V3(-15, -15, 0), V3(15, 15, 6));
    const V3 h(0.25, 0.25, 0.15);
    V3 start, goal;
    do {
      start = V3(rng.uniform(-13, 13), rng.uniform(-13, 13), rng.uniform(1, 3));
    } while (!free_at(map, start, h, ws, 0.3));
    do {
      goal = V3(rng.uniform(-13, 13), rng.uniform(-13, 13), rng.uniform(1, 3));
    } while (!free_at(map, goal, h, ws, 0.3) || (goal - start).norm() < 15);
    const auto desired = PiecewiseCurve<double, 3>::piecewise_linear_at_speed({start, goal}, 1.0);
    const RunResult r = run(map, ws, desired, goal, MediumHorizonParams{}, dir ? &rec : nullptr, plan_path, 13,
                            plans_written, 45);
    std::printf("forest seed %d: reached %d in %.1f s, %d plans, %d failures, %d soft, %d collisions\n",
                static_cast<int>(seed), r.reached, r.time_s, r.plans, r.failures, r.soft, r.collisions);
    ++runs;
    reached += r.reached;
    EXPECT_EQ(r.collisions, 0) << "seed " << seed;
    EXPECT_TRUE(r.reached) << "seed " << seed;
  }
  EXPECT_EQ(reached, runs);
}

TEST(MediumHorizonClosedLoop, MazeWithLongHorizonDesiredTrajectory) {
  const char* dir = record_dir();
  Recorder rec;
  rec.every = 67;
  rec.max_written = 10;
  rec.prefix = "maze";
  std::string plan_path;
  if (dir) {
    rec.qp_path = std::string(dir) + "/mh_qp_maze.txt";
    plan_path = std::string(dir) + "/mh_plan_maze.txt";
    std::remove(rec.qp_path.c_str());
    std::remove(plan_path.c_str());
  }
  int plans_written = 0;
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    Rng rng = Rng(seed).stream("maze");
    const auto boxes = map::make_maze_world(rng);
    const map::StaticMap map = map::StaticMap::from_boxes(boxes, 0.2);
    const Box3 ws(V3(-15, -15, 0), V3(15, 15, 6));
    const V3 h(0.25, 0.25, 0.15);
    lh::LongHorizonPlanner lhp(map, ws, Box3(-h, h));
    V3 start, goal;
    lh::LongHorizonResult lr;
    for (int attempt = 0; attempt < 50; ++attempt) {
      do {
        start = V3(rng.uniform(-13, 13), rng.uniform(-13, 13), 1.5);
      } while (!free_at(map, start, h, ws, 0.3));
      do {
        goal = V3(rng.uniform(-13, 13), rng.uniform(-13, 13), 1.5);
      } while (!free_at(map, goal, h, ws, 0.3) || (goal - start).norm() < 10);
      if (lhp.plan(start, goal, lr) == Status::Ok) break;
    }
    ASSERT_EQ(lr.status, Status::Ok);
    const RunResult r = run(map, ws, lr.desired_trajectory, goal, MediumHorizonParams{}, dir ? &rec : nullptr,
                            plan_path, 29, plans_written, 25);
    std::printf("maze seed %d: reached %d in %.1f s (desired %.1f s), %d plans, %d failures, %d soft, %d collisions\n",
                static_cast<int>(seed), r.reached, r.time_s, lr.desired_trajectory.duration(), r.plans, r.failures,
                r.soft, r.collisions);
    EXPECT_EQ(r.collisions, 0) << "seed " << seed;
    EXPECT_TRUE(r.reached) << "seed " << seed;
  }
}

// The `--modules mh` ablation in a maze: straight desired lines through the walls. Robots may
// stall in concave traps (the paper's failure mode, so no arrival is required) but never
// collide; the recorder keeps these plans too (the search then often spends its whole budget).
TEST(MediumHorizonClosedLoop, MazeStraightDesiredLineNeverCollides) {
  const char* dir = record_dir();
  std::string plan_path;
  Recorder rec;
  rec.every = 13;
  rec.max_written = 4;
  rec.prefix = "maze_straight";
  if (dir) {
    rec.qp_path = std::string(dir) + "/mh_qp_maze.txt";  // appended after the LH runs' instances
    plan_path = std::string(dir) + "/mh_plan_maze.txt";
  }
  int plans_written = 0, reached = 0;
  for (std::uint64_t seed = 11; seed <= 13; ++seed) {
    Rng rng = Rng(seed).stream("maze");
    const auto boxes = map::make_maze_world(rng);
    const map::StaticMap map = map::StaticMap::from_boxes(boxes, 0.2);
    const Box3 ws(V3(-15, -15, 0), V3(15, 15, 6));
    const V3 h(0.25, 0.25, 0.15);
    V3 start, goal;
    do {
      start = V3(rng.uniform(-13, 13), rng.uniform(-13, 13), 1.5);
    } while (!free_at(map, start, h, ws, 0.3));
    do {
      goal = V3(rng.uniform(-13, 13), rng.uniform(-13, 13), 1.5);
    } while (!free_at(map, goal, h, ws, 0.3) || (goal - start).norm() < 10);
    const auto desired = PiecewiseCurve<double, 3>::piecewise_linear_at_speed({start, goal}, 1.0);
    const RunResult r = run(map, ws, desired, goal, MediumHorizonParams{}, dir ? &rec : nullptr, plan_path, 17,
                            plans_written, 10);
    std::printf("maze straight seed %d: reached %d in %.1f s, %d plans, %d failures, %d soft, %d collisions\n",
                static_cast<int>(seed), r.reached, r.time_s, r.plans, r.failures, r.soft, r.collisions);
    reached += r.reached;
    EXPECT_EQ(r.collisions, 0) << "seed " << seed;
  }
  std::printf("maze straight: %d of 3 reached\n", reached);
}

}  // namespace
}  // namespace mrnav::mh
