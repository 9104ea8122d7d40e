// The robot's door per tick (OnboardStack::step): it gives the commands its stages give when the
// caller drives them by hand with the same perception, it asks its surroundings for what its own
// parameters say it needs (MH's planning region, SH's radius), and only for what the tick uses.
#include <gtest/gtest.h>

#include <algorithm>

#include "mrnav/robot/onboard_stack.hpp"
#include "mrnav/robot/tick.hpp"

namespace mrnav::robot {
namespace {

using V = Eigen::Vector3d;
using Box = AlignedBox<double, 3>;

/// Surroundings served from a fixed scene and static map, counting what the robot asks.
class FakeSurroundings final : public Surroundings {
 public:
  SensedScene seen;        ///< what a sweep senses
  std::vector<Box> known;  ///< the robot's static map
  int sweeps = 0, region_queries = 0, nearest_queries = 0;
  Box last_region = Box::empty();
  double last_radius = -1;
  std::size_t last_k = 0;

  void next_tick() { swept_ = false; }
  const SensedScene& scene() override {
    sweeps += swept_ ? 0 : 1;
    swept_ = true;
    return seen;
  }
  const std::vector<SensedObject>& obstacles() override { return seen.obstacles.empty() ? none_ : scene().obstacles; }
  void static_boxes_in(const Box& region, std::vector<Box>& out) override {
    ++region_queries;
    last_region = region;
    out.clear();
    for (const Box& b : known)
      if (b.intersects(region)) out.push_back(b);
  }
  void nearest_static_boxes(const V& p, double radius, std::size_t k, std::vector<Box>& out) override {
    ++nearest_queries;
    last_radius = radius;
    last_k = k;
    out.clear();
    for (const Box& b : known)
      if ((b.min - p).cwiseMax(p - b.max).cwiseMax(0.0).norm() <= radius && out.size() < k) out.push_back(b);
  }

 private:
  bool swept_ = false;
  std::vector<SensedObject> none_;
};

comm::TaskAssignment assignment(const V& from, const V& to) {
  comm::TaskAssignment a;
  a.task_id = 1;
  a.plan_id = 1;
  a.goal = to;
  a.desired_trajectory = PiecewiseCurve<double, 3>::piecewise_linear_at_speed({from, to}, 1.0);
  return a;
}

SensedObject body(std::uint32_t id, const V& p, const V& v, const V& size) {
  return SensedObject{id, p, v, Box::from_center_size(p, size)};
}

const Box kWorkspace(V(-10, -10, 0), V(10, 10, 4));

// The tick at `now` of a robot hovering at (0, 0, 1) among `world` (a new tick of it).
TickInput hover_tick(TimeNs now, FakeSurroundings& world) {
  world.next_tick();
  TickInput in;
  in.now = now;
  in.state.p = V(0, 0, 1);
  in.surroundings = &world;
  in.workspace = kWorkspace;
  return in;
}

OnboardParams boxes_params() {
  OnboardParams params;
  params.teammates = TeammateMode::Boxes;  // sensed teammates are MH obstacles
  return params;
}

// Robot 0 flies at a wall 0.5 m ahead with a teammate beside it. step() and the stages driven by
// hand (MH on the planning region's boxes, SH on the boxes within its radius, as a caller that
// knows the robot's parameters would build them) give the same commands, bit for bit, over a few
// ticks, one of them a planning tick; and the wall makes SH act, so the equality is not vacuous.
TEST(OnboardStackStep, GivesTheCommandsOfItsStagesDrivenByHand) {
  const model::VehicleParams vehicle = model::hummingbird();
  OnboardStack door(0, vehicle, boxes_params(), Modules::parse("lh,mh,sh"), 0.005);
  OnboardStack by_hand(0, vehicle, boxes_params(), Modules::parse("lh,mh,sh"), 0.005);
  FakeSurroundings world;
  world.known = {Box(V(0.5, -2, 0), V(0.8, 2, 3)), Box(V(-6, 5, 0), V(-5, 6, 3))};
  world.seen.teammates.push_back(body(1, V(-1, 1.5, 1), V(0.2, 0, 0), vehicle.box_size_m));
  for (OnboardStack* s : {&door, &by_hand}) {
    s->hold(V(0, 0, 1), 0);
    s->set_replan_phase(0);
    ASSERT_TRUE(s->accept(assignment(V(0, 0, 1), V(6, 0, 1)), 0));
  }
  model::QuadState state;
  state.p = V(0, 0, 1);
  state.v = V(1.5, 0, 0);
  bool planned = false, filtered = false;
  for (TimeNs now = 0; now <= 20'000'000; now += 5'000'000) {
    world.next_tick();
    TickInput in;
    in.now = now;
    in.state = state;
    in.surroundings = &world;
    in.workspace = kWorkspace;
    const bool due = by_hand.replan_due(now);
    const TickOutput& out = door.step(in);
    ASSERT_EQ(out.planned, due);
    if (due) {
      std::vector<Box> region_boxes;
      const Box region = mh::MediumHorizonPlanner<double, 3>::planning_region(OnboardParams{}.mh, state.p, kWorkspace);
      EXPECT_EQ(world.last_region, region);
      for (const Box& b : world.known)
        if (b.intersects(region)) region_boxes.push_back(b);
      std::vector<mh::Teammate<double, 3>> mates;
      for (const auto& t : world.seen.teammates) mates.push_back({t.position, t.box.half_extents()});
      MhPerception mp;
      mp.static_boxes = View<Box>(region_boxes);
      mp.teammates = View<mh::Teammate<double, 3>>(mates);
      mp.workspace = kWorkspace;
      EXPECT_EQ(out.plan_status, by_hand.replan(now, state, mp));
      planned = true;
    }
    const double radius = sh::static_query_radius<double, 3>(by_hand.sh_params(), state.v.norm(), by_hand.half_extents());
    EXPECT_EQ(world.last_radius, radius);
    EXPECT_EQ(world.last_k, static_cast<std::size_t>(by_hand.sh_params().max_static_boxes));
    Perception p;
    for (const auto& t : world.seen.teammates)
      p.teammates.push_back({t.position, t.velocity, t.box.half_extents(), vehicle.max_accel_mps2});
    world.nearest_static_boxes(state.p, radius, world.last_k, p.static_boxes);
    p.workspace = kWorkspace;
    const ControlTick& hand = by_hand.control(now, state, p);
    EXPECT_EQ(out.control.output.rotor_speed_cmd, hand.output.rotor_speed_cmd) << "t = " << now;
    EXPECT_EQ(out.control.safe_acceleration, hand.safe_acceleration);
    filtered = filtered || out.control.sh_outcome != sh::Outcome::Unchanged;
    EXPECT_EQ(world.sweeps, 1) << "one sweep per tick";
    world.sweeps = 0;
  }
  EXPECT_TRUE(planned);
  EXPECT_TRUE(filtered);
  EXPECT_EQ(door.reference().start_ns, by_hand.reference().start_ns);
  EXPECT_EQ(door.reference().curve.eval(0.5, 0), by_hand.reference().curve.eval(0.5, 0));
}

// A robot without MH and SH only tracks its desired trajectory: a step asks its surroundings for
// nothing (a sweep would draw sensor noise for no use). With SH alone it asks every tick for the
// bodies and the boxes within SH's radius, never for a planning region.
TEST(OnboardStackStep, AsksItsSurroundingsOnlyForWhatTheTickUses) {
  for (const char* modules : {"lh", "lh,sh"}) {
    OnboardStack stack(0, model::hummingbird(), OnboardParams{}, Modules::parse(modules), 0.005);
    stack.hold(V(0, 0, 1), 0);
    ASSERT_TRUE(stack.accept(assignment(V(0, 0, 1), V(4, 0, 1)), 0));
    FakeSurroundings world;
    world.seen.obstacles.push_back(body(0, V(2, 0, 1), V(-1, 0, 0), V(0.5, 0.5, 0.5)));
    const bool sh = Modules::parse(modules).sh;
    for (int k = 0; k < 4; ++k) {
      world.next_tick();
      TickInput in;
      in.now = k * 5'000'000;
      in.state.p = V(0, 0, 1);
      in.surroundings = &world;
      in.workspace = kWorkspace;
      EXPECT_FALSE(stack.step(in).planned);
    }
    EXPECT_EQ(world.sweeps, sh ? 4 : 0) << modules;
    EXPECT_EQ(world.nearest_queries, sh ? 4 : 0) << modules;
    EXPECT_EQ(world.region_queries, 0) << modules;
  }
}

// A plan with a planning time (set_plan_latency): the step at t takes its input and begins it, a
// caller computes it, and it takes effect in the step at t + latency, with t = 0 of its reference
// at t. It is the plan the robot without a planning time made at t from the same input; meanwhile
// the robot flies its previous reference and begins no other plan.
TEST(OnboardStackStep, APlanWithAPlanningTimeTakesEffectLater) {
  const Modules modules = Modules::parse("lh,mh,sh");
  OnboardStack at_once(0, model::hummingbird(), boxes_params(), modules, 0.005);
  OnboardStack later(0, model::hummingbird(), boxes_params(), modules, 0.005);
  const TimeNs tick = 5'000'000, latency = 4 * tick;
  later.set_plan_latency(latency);
  for (OnboardStack* s : {&at_once, &later}) {
    s->hold(V(0, 0, 1), 0);
    ASSERT_TRUE(s->accept(assignment(V(0, 0, 1), V(4, 0, 1)), 0));
  }
  FakeSurroundings world;
  const auto step = [&](OnboardStack& s, TimeNs now) -> const TickOutput& { return s.step(hover_tick(now, world)); };
  ASSERT_TRUE(step(at_once, 0).planned);
  const PiecewiseCurve<double, 3> planned_at_0 = at_once.reference().curve;
  const PiecewiseCurve<double, 3> held = later.reference().curve;
  const TickOutput& first = step(later, 0);
  EXPECT_TRUE(first.plan_begun);
  EXPECT_FALSE(first.planned);
  later.compute_plan();
  for (TimeNs now = tick; now < latency; now += tick) {
    EXPECT_TRUE(later.plan_in_flight());
    EXPECT_FALSE(later.replan_due(now));
    const TickOutput& out = step(later, now);
    EXPECT_FALSE(out.planned || out.plan_begun) << now;
    EXPECT_EQ(later.reference().curve.eval(0.01, 0), held.eval(0.01, 0)) << now;
  }
  EXPECT_TRUE(later.plan_finishes_at(latency));
  const TickOutput& done = step(later, latency);
  EXPECT_TRUE(done.planned);
  EXPECT_EQ(done.plan_time, 0);
  EXPECT_EQ(done.plan_status, Status::Ok);
  EXPECT_FALSE(later.plan_in_flight());
  EXPECT_EQ(later.reference().start_ns, 0);
  for (double t : {0.0, 0.1, 0.5, 1.0}) EXPECT_EQ(later.reference().curve.eval(t, 0), planned_at_0.eval(t, 0)) << t;
  EXPECT_NE(planned_at_0.eval(1.0, 0), held.eval(1.0, 0));  // the plan moved the robot
}

// A plan that finishes in a step which begins the next one (a new assignment arrived while it
// was in flight) reports the moving obstacles as predicted for it, not for the plan just begun.
TEST(OnboardStackStep, AFinishedPlanReportsItsOwnPredictions) {
  OnboardStack stack(0, model::hummingbird(), boxes_params(), Modules::parse("lh,mh,sh"), 0.005);
  const TimeNs tick = 5'000'000, latency = 4 * tick;
  stack.set_plan_latency(latency);
  stack.hold(V(0, 0, 1), 0);
  ASSERT_TRUE(stack.accept(assignment(V(0, 0, 1), V(4, 0, 1)), 0));
  FakeSurroundings world;
  const auto step = [&](TimeNs now, const V& obstacle) -> const TickOutput& {
    world.seen.obstacles = {body(7, obstacle, V(0, 0.5, 0), V(0.4, 0.4, 0.4))};
    return stack.step(hover_tick(now, world));
  };
  ASSERT_TRUE(step(0, V(3, -2, 1)).plan_begun);
  stack.compute_plan();
  ASSERT_EQ(stack.predicted_obstacles().size(), 1u);
  const V predicted_at_0 = stack.predicted_obstacles()[0].position;
  for (TimeNs now = tick; now < latency; now += tick) step(now, V(3, -2, 1) + V(0, 0.5, 0) * ns_to_seconds(now));
  comm::TaskAssignment next = assignment(V(0, 0, 1), V(-4, 0, 1));
  next.task_id = 2;
  next.plan_id = 2;
  ASSERT_TRUE(stack.accept(next, latency));
  const TickOutput& out = step(latency, V(3, -1, 1));
  ASSERT_TRUE(out.planned);
  ASSERT_TRUE(out.plan_begun);
  ASSERT_EQ(out.predictions.size, 1u);
  EXPECT_EQ(out.predictions[0].position, predicted_at_0);
  stack.compute_plan();
  EXPECT_EQ(out.predictions[0].position, predicted_at_0);  // still: the output keeps its own
  ASSERT_EQ(stack.predicted_obstacles().size(), 1u);
  EXPECT_NE(stack.predicted_obstacles()[0].position, predicted_at_0);  // the new plan's
}

}  // namespace
}  // namespace mrnav::robot
