// What a user would otherwise pick for LH (issue 4): OMPL's RRT*, PRM* and RRTConnect (+ path
// simplification) on the same maze map, robot box, clearance and exact swept-box motion checks as
// LH's grid A*, given fixed time budgets. Reports per planner and budget: solved share, mean
// path length relative to A*'s on the same start/goal pairs, and mean time used. A* itself runs in
// lh_astar_bench (median ~0.5 ms on this map).
#include <benchmark/benchmark.h>

#include <chrono>
#include <memory>
#include <string>
#include <vector>

#include <ompl/base/MotionValidator.h>
#include <ompl/base/SpaceInformation.h>
#include <ompl/base/objectives/PathLengthOptimizationObjective.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/geometric/SimpleSetup.h>
#include <ompl/geometric/planners/prm/PRMstar.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/geometric/planners/rrt/RRTstar.h>
#include <ompl/util/Console.h>
#include <ompl/util/RandomNumbers.h>

#include "mrnav/lh/desired_trajectory.hpp"
#include "mrnav/lh/goal_sampler.hpp"
#include "mrnav/map/test_worlds.hpp"

namespace {

namespace ob = ompl::base;
namespace og = ompl::geometric;
using mrnav::Rng;
using mrnav::map::Box3;
using mrnav::map::StaticMap;
using V = Eigen::Vector3d;

const Box3 kWorkspace(V(-15, -15, 0), V(15, 15, 6));
const Box3 kRobot(V(-0.25, -0.25, -0.15), V(0.25, 0.25, 0.15));
constexpr double kClearance = 0.1;  // LH's default clearance_m
constexpr int kPairs = 16;

const StaticMap& maze_map() {
  static const StaticMap m = [] {
    Rng rng(2024);  // the map of lh_astar_bench
    return StaticMap::from_boxes(mrnav::map::make_maze_world(rng), 0.2);
  }();
  return m;
}

/// The first kPairs pairs of lh_astar_bench, with A*'s path length for each.
struct Pair {
  V start, goal;
  double astar_length_m;
};
const std::vector<Pair>& pairs() {
  static const std::vector<Pair> p = [] {
    mrnav::lh::GoalSamplerParams gp;
    gp.min_separation_m = 0.0;
    gp.min_travel_m = 10.0;
    mrnav::lh::GoalSampler sampler(maze_map(), kWorkspace, gp);
    mrnav::lh::LongHorizonPlanner astar(maze_map(), kWorkspace, kRobot);
    Rng rng(7);
    std::vector<Pair> out;
    const std::vector<V> none;
    while (static_cast<int>(out.size()) < kPairs) {
      V s, g;
      if (sampler.sample(rng, kRobot, none, nullptr, s) != mrnav::Status::Ok) continue;
      if (sampler.sample(rng, kRobot, none, &s, g) != mrnav::Status::Ok) continue;
      const auto r = astar.plan(s, g);
      out.push_back({s, g, r.length_m});
    }
    return out;
  }();
  return p;
}

V to_v(const ob::State* s) {
  const auto* r = s->as<ob::RealVectorStateSpace::StateType>();
  return V(r->values[0], r->values[1], r->values[2]);
}

/// Exact swept-box motion check, as LH's shortcutting uses.
class SweepValidator : public ob::MotionValidator {
 public:
  SweepValidator(const ob::SpaceInformationPtr& si, const StaticMap& m) : ob::MotionValidator(si), map_(m) {}
  bool checkMotion(const ob::State* a, const ob::State* b) const override {
    const bool ok = map_.segment_free(to_v(a) + kRobot.center(), to_v(b) + kRobot.center(),
                                      kRobot.half_extents().array() + kClearance);
    if (ok) {
      ++valid_;
    } else {
      ++invalid_;
    }
    return ok;
  }
  bool checkMotion(const ob::State* a, const ob::State* b, std::pair<ob::State*, double>& last) const override {
    const bool ok = checkMotion(a, b);
    if (!ok) {
      si_->copyState(last.first, a);  // conservative: no partial progress reported
      last.second = 0.0;
    }
    return ok;
  }

 private:
  const StaticMap& map_;
};

enum Planner { kRrtStar = 0, kPrmStar = 1, kRrtConnect = 2 };

/// args: planner, budget [ms]
void BM_Ompl(benchmark::State& state) {
  ompl::msg::setLogLevel(ompl::msg::LOG_NONE);
  ompl::RNG::setSeed(1);
  const int which = static_cast<int>(state.range(0));
  const double budget_s = static_cast<double>(state.range(1)) / 1000.0;
  const StaticMap& m = maze_map();
  auto space = std::make_shared<ob::RealVectorStateSpace>(3);
  ob::RealVectorBounds bounds(3);
  for (int k = 0; k < 3; ++k) {
    bounds.setLow(k, kWorkspace.min[k] - kRobot.min[k]);
    bounds.setHigh(k, kWorkspace.max[k] - kRobot.max[k]);
  }
  space->setBounds(bounds);
  og::SimpleSetup ss(space);
  const ob::SpaceInformationPtr si = ss.getSpaceInformation();
  ss.setStateValidityChecker([&m](const ob::State* s) {
    return m.box_free(kRobot.translated(to_v(s)).inflated(kClearance));
  });
  si->setMotionValidator(std::make_shared<SweepValidator>(si, m));
  ss.getProblemDefinition()->setOptimizationObjective(std::make_shared<ob::PathLengthOptimizationObjective>(si));
  if (which == kRrtStar) ss.setPlanner(std::make_shared<og::RRTstar>(si));
  if (which == kPrmStar) ss.setPlanner(std::make_shared<og::PRMstar>(si));
  if (which == kRrtConnect) ss.setPlanner(std::make_shared<og::RRTConnect>(si));
  ss.setup();

  double solved = 0, ratio = 0, used_ms = 0;
  for (auto _ : state) {
    solved = ratio = used_ms = 0;
    for (const Pair& p : pairs()) {
      ss.clear();
      ob::ScopedState<> a(space), b(space);
      for (int k = 0; k < 3; ++k) {
        a[k] = p.start[k];
        b[k] = p.goal[k];
      }
      ss.setStartAndGoalStates(a, b);
      const auto t0 = std::chrono::steady_clock::now();
      ss.solve(budget_s);
      const bool exact = ss.haveExactSolutionPath();
      if (exact && which == kRrtConnect) ss.simplifySolution(budget_s);
      const auto t1 = std::chrono::steady_clock::now();
      used_ms += std::chrono::duration<double, std::milli>(t1 - t0).count();
      if (exact) {
        solved += 1;
        ratio += ss.getSolutionPath().length() / p.astar_length_m;
      }
    }
  }
  const double n = static_cast<double>(pairs().size());
  state.counters["solved"] = solved / n;
  state.counters["len_vs_astar"] = solved > 0 ? ratio / solved : 0.0;
  state.counters["mean_ms"] = used_ms / n;
  state.SetLabel(which == kRrtStar ? "RRT*" : which == kPrmStar ? "PRM*" : "RRTConnect+simplify");
}

BENCHMARK(BM_Ompl)
    ->ArgNames({"planner", "budget_ms"})
    ->ArgsProduct({{kRrtStar, kPrmStar, kRrtConnect}, {5, 50, 500}})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);

}  // namespace

BENCHMARK_MAIN();
