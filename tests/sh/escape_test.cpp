// sh::EscapeSearch alone: the candidate directions and kinds, the workspace face limit of the
// roll-out, the steps, the rule (the first to get clear, else the clearest), the kept candidate,
// the vehicle's lag and its tilt.
#include <gtest/gtest.h>

#include <set>
#include <utility>
#include <vector>

#include "mrnav/sh/escape.hpp"

namespace {

using Vec = Eigen::Vector3d;
using Box = mrnav::AlignedBox<double, 3>;
using Search = mrnav::sh::EscapeSearch<double, 3>;
using MovingBox = mrnav::sh::MovingBox<double, 3>;

const Vec kEgoHalf(0.25, 0.25, 0.15);
const Search::Limits kLimits{3.0, 3.0, 0.13};

/// The candidate of direction `d` and kind `kind` (0: full; 1, 2: the steps of kSteps).
int candidate_index(const Vec& d, int kind = 0) {
  for (int c = 0; c < Search::kCandidates; ++c)
    if (Search::direction(c) == d && c / Search::kDirections == kind) return c;
  return -1;
}

TEST(EscapeSearch, CandidatesAreTheCubeDirectionsInEveryKind) {
  std::set<std::vector<double>> seen;
  for (int c = 0; c < Search::kCandidates; ++c) {
    const Vec d = Search::direction(c);
    EXPECT_GT(d.cwiseAbs().sum(), 0.0);
    for (int k = 0; k < 3; ++k) EXPECT_TRUE(d[k] == -1.0 || d[k] == 0.0 || d[k] == 1.0);
    const int kind = c / Search::kDirections;
    EXPECT_EQ(Search::step_length(c), kind == 0 ? 0.0 : Search::kSteps[kind - 1]);
    seen.insert({d[0], d[1], d[2], static_cast<double>(kind)});
  }
  EXPECT_EQ(Search::kDirections, 26);
  EXPECT_EQ(Search::kCandidates, 3 * 26);
  EXPECT_EQ(seen.size(), 78u);
  EXPECT_EQ((mrnav::sh::EscapeSearch<double, 2>::kDirections), 8);
  EXPECT_EQ((mrnav::sh::EscapeSearch<double, 2>::kCandidates), 24);
}

TEST(EscapeSearch, AStepStopsInThePocketThatAFullCandidateRunsThrough) {
  // A box closing from -x at 0.3 m/s, 0.15 m away, and a pillar 0.05 m away in +x: the way out is
  // over the box, whose top is 0.12 m above the ego's bottom, but a static slab hangs 0.3 m above
  // the ego's top. Full α up runs into the slab, 0.1 m up into the box, and sideways the boxes
  // are 2 m wide; the 0.25 m step up stops between them, touching neither (though within D_s of
  // the slab and the pillar).
  Search s;
  const Vec at(0, 0, 1);
  s.begin({at, Vec::Zero(), kEgoHalf, Box::empty()}, kLimits);
  const Vec slab_half(1.0, 1.0, 0.1), pillar_half(0.3, 1.0, 1.0), box_half(0.3, 1.0, 0.4);
  s.add_box(MovingBox{Vec(0, 0, 1 + 0.15 + 0.3 + 0.1), Vec::Zero(), slab_half + kEgoHalf});
  s.add_box(MovingBox{Vec(0.25 + 0.05 + 0.3, 0, 1), Vec::Zero(), pillar_half + kEgoHalf});
  s.add_box(MovingBox{Vec(-0.25 - 0.15 - 0.3, 0, 1 - 0.15 + 0.12 - 0.4), Vec(0.3, 0, 0), box_half + kEgoHalf});
  const int c = s.choose(-1);
  EXPECT_EQ(Search::direction(c).x(), 0.0);  // along y the pillar and the slab stay as near
  EXPECT_EQ(Search::direction(c).z(), 1.0);
  EXPECT_EQ(Search::step_length(c), 0.25);
  EXPECT_FALSE(s.gets_clear(c));
  EXPECT_TRUE(s.stays_out(c));
  EXPECT_FALSE(s.stays_out(candidate_index(Vec(0, 0, 1))));     // full α up: into the slab
  EXPECT_FALSE(s.stays_out(candidate_index(Vec(0, 0, 1), 2)));  // 0.1 m: still in the box's way
  // Its first command is full α up, like the full candidate's.
  EXPECT_NEAR(s.acceleration(c).z(), 3.0, 1e-9);
  // Measured from an anchor the ego has already risen 0.25 m above, the step brakes.
  s.begin({at, Vec(0, 0, 0.5), kEgoHalf, Box::empty(), Vec::Zero(), at - Vec(0, 0, 0.25)}, kLimits);
  EXPECT_NEAR(s.acceleration(c).z(), -3.0, 1e-9);
}

TEST(EscapeSearch, ALeaningEgoNeedsMoreRoomAboveTheGround) {
  // 0.2 m above the ground with D_s = 0.15: upright, every way keeps D_s. Accelerating at full α
  // along x the body leans by 3/9.81 rad, which lowers its box by 0.25·3/9.81 = 0.076 m: along x
  // the ego never keeps D_s from the ground, while up and braked ways still do.
  Search s;
  Search::Limits limits = kLimits;
  limits.safety_distance = 0.15;
  s.begin({Vec(0, 0, 0.15 + 0.2), Vec::Zero(), kEgoHalf, Box(Vec(-10, -10, 0), Vec(10, 10, 4))}, limits);
  s.choose(-1);
  EXPECT_FALSE(s.gets_clear(candidate_index(Vec(1, 0, 0))));
  EXPECT_FALSE(s.gets_clear(candidate_index(Vec(1, 1, 0))));
  EXPECT_TRUE(s.gets_clear(candidate_index(Vec(0, 0, 1))));
  // A step along x leans only while it accelerates and brakes: at rest it keeps D_s again, but
  // the dip on the way (to 0.124 m) is deeper than a way that gets clear may have.
  const int step = candidate_index(Vec(1, 0, 0), 1);
  EXPECT_FALSE(s.gets_clear(step));
  EXPECT_TRUE(s.stays_out(step));
  // A 2-D ego does not lean.
  mrnav::sh::EscapeSearch<double, 2> planar;
  using Vec2 = Eigen::Vector2d;
  mrnav::sh::EscapeSearch<double, 2>::Limits limits2{3.0, 3.0, 0.15};
  planar.begin({Vec2(0, 0.25 + 0.2), Vec2::Zero(), Vec2(0.25, 0.25), mrnav::AlignedBox<double, 2>(Vec2(-10, 0), Vec2(10, 4))}, limits2);
  planar.choose(-1);
  for (int c = 0; c < planar.kDirections; ++c) EXPECT_TRUE(planar.gets_clear(c)) << planar.direction(c).transpose();
}

TEST(EscapeSearch, RollOutDownStopsShortOfTheGround) {
  // At rest 1 m above the ground: 1 s at full α down would cover 1.5 m, but the face limit brakes
  // the roll-out D_s above the ground, so the way down gets clear like every other, but for the
  // full ones that also accelerate sideways: they end D_s above the ground still leaning, their
  // tilted box lower than that.
  Search s;
  s.begin({Vec(0, 0, 1), Vec::Zero(), kEgoHalf, Box(Vec(-10, -10, 0), Vec(10, 10, 4))}, kLimits);
  s.choose(-1);
  for (int c = 0; c < Search::kCandidates; ++c) {
    const Vec d = Search::direction(c);
    const bool leans_low = Search::step_length(c) == 0.0 && d.z() == -1.0 && (d.x() != 0.0 || d.y() != 0.0);
    EXPECT_EQ(s.gets_clear(c), !leans_low) << d.transpose() << " step " << Search::step_length(c);
  }
  // Its first step is full α down (far from the ground the limit does not act).
  EXPECT_NEAR(s.acceleration(candidate_index(Vec(0, 0, -1))).z(), -3.0, 1e-9);
  // Just above the ground and falling at 1 m/s it brakes at once.
  s.begin({Vec(0, 0, 0.35), Vec(0, 0, -1.0), kEgoHalf, Box(Vec(-10, -10, 0), Vec(10, 10, 4))}, kLimits);
  EXPECT_NEAR(s.acceleration(candidate_index(Vec(0, 0, -1))).z(), 3.0, 1e-9);
}

TEST(EscapeSearch, TakesTheFirstWayThatGetsClearElseTheClearest) {
  // A box closing at 1 m/s from -x, 0.4 m away: sideways the robot cannot leave its path in time,
  // away along +x it keeps D_s. The winner accelerates along +x.
  Search s;
  const Vec at(0, 0, 1);
  auto closing = [&](double speed) {
    s.begin({at, Vec::Zero(), kEgoHalf, Box::empty()}, kLimits);
    s.add_box(MovingBox{Vec(-0.85, 0, 1), Vec(speed, 0, 0), Vec(0.2, 0.2, 0.2) + kEgoHalf});
    return s.choose(-1);
  };
  const int c = closing(1.0);
  EXPECT_TRUE(s.gets_clear(c));
  EXPECT_EQ(Search::direction(c).x(), 1.0);
  EXPECT_FALSE(s.gets_clear(candidate_index(Vec(0, 1, 0))));
  // At 4 m/s every way is caught; the chosen one is the clearest (down, out of the box's height:
  // running away along +x, the body leans back towards it).
  const int d = closing(4.0);
  for (int c = 0; c < Search::kCandidates; ++c) {
    EXPECT_FALSE(s.stays_out(c));
    EXPECT_LE(s.min_clearance(c), s.min_clearance(d));
  }
  EXPECT_EQ(Search::direction(d), Vec(0, 0, -1));
  // A box far from everything the roll-outs reach changes nothing.
  s.begin({at, Vec::Zero(), kEgoHalf, Box::empty()}, kLimits);
  s.add_box(MovingBox{Vec(20, 0, 1), Vec::Zero(), Vec(0.5, 0.5, 0.5)});
  s.choose(-1);
  for (int k = 0; k < Search::kCandidates; ++k) EXPECT_TRUE(s.gets_clear(k));
}

TEST(EscapeSearch, KeepsThePreviousCandidateWhileItGetsClear) {
  Search s;
  s.begin({Vec(0, 0, 1), Vec::Zero(), kEgoHalf, Box::empty()}, kLimits);
  s.add_box(MovingBox{Vec(-0.85, 0, 1), Vec(1.0, 0, 0), Vec(0.2, 0.2, 0.2) + kEgoHalf});
  const int best = s.choose(-1);
  const int other = candidate_index(Vec(1, 1, 1));
  ASSERT_NE(best, other);
  EXPECT_EQ(s.choose(other), other);  // (1, 1, 1) gets clear too: kept
  const int sideways = candidate_index(Vec(0, 1, 0));
  EXPECT_EQ(s.choose(sideways), best);  // runs into the box's path: dropped
}

TEST(EscapeSearch, LaggedRollOutKeepsTheWayAlreadyTaken) {
  // At rest but accelerating at 3 m/s² along +x, with a box 0.6 m ahead and 1.2 m to -y coming at
  // it diagonally. Answering at once, turning back along -x (and off to +y) gets clear; with the
  // Hummingbird's attitude lag (τ = k_Ω/k_R = 0.143 s) the robot still runs on along +x for a
  // while and that way is caught, while going on along +x (and +y) passes ahead of the box,
  // touching nothing though leaning within D_s of it.
  const Vec accelerating(3.0, 0, 0);
  const MovingBox box{Vec(0.6, -1.2, 1), Vec(-1.5, 1.5, 0), Vec(0.3, 0.3, 1.0) + kEgoHalf};
  auto choose = [&](Search& s, double tau) {
    Search::Limits limits = kLimits;
    limits.response_s = Vec(tau, tau, 0.025);
    s.begin({Vec(0, 0, 1), Vec::Zero(), kEgoHalf, Box::empty(), accelerating}, limits);
    s.add_box(box);
    return s.choose(-1);
  };
  Search at_once, lagged;
  const int turn_back = choose(at_once, 0.0);
  ASSERT_TRUE(at_once.gets_clear(turn_back));
  EXPECT_EQ(Search::direction(turn_back).x(), -1.0);
  const int go_on = choose(lagged, 0.1 / 0.7);
  EXPECT_FALSE(lagged.gets_clear(turn_back));
  EXPECT_TRUE(lagged.stays_out(go_on));
  EXPECT_GT(lagged.min_clearance(go_on), lagged.min_clearance(turn_back));
  EXPECT_EQ(Search::direction(go_on).x(), 1.0);
}

TEST(EscapeSearch, AVerticalBrakeIsChargedTheThrustOnTheOldTilt) {
  // Accelerating at (−3, 0, −3) m/s² towards a tall pillar 0.3 m away along −x: turning back along
  // +x while also braking the descent (+z) raises the thrust at once on an axis that still leans
  // towards the pillar, and comes nearer it than turning back while still descending (−z).
  // Answering at once the order is the other way: the larger thrust leans the body less.
  const Vec accelerating(-3.0, 0, -3.0);
  const MovingBox pillar{Vec(-0.25 - 0.3 - 0.3, 0, 3), Vec::Zero(), Vec(0.3, 0.3, 3.0) + kEgoHalf};
  auto clearances = [&](const Search::Limits& limits) {
    Search s;
    s.begin({Vec(0, 0, 3), Vec::Zero(), kEgoHalf, Box::empty(), accelerating}, limits);
    s.add_box(pillar);
    s.choose(-1);
    return std::make_pair(s.min_clearance(candidate_index(Vec(1, 0, 1))), s.min_clearance(candidate_index(Vec(1, 0, -1))));
  };
  Search::Limits hummingbird = kLimits;
  hummingbird.response_s = Vec(0.1 / 0.7, 0.1 / 0.7, 0.025);
  hummingbird.response2_s2 = Vec::Constant(0.007 / 0.7);
  const auto [braking, descending] = clearances(hummingbird);
  EXPECT_LT(braking, descending - 0.01);
  const auto [braking_at_once, descending_at_once] = clearances(kLimits);
  EXPECT_GT(braking_at_once, descending_at_once);
}

TEST(EscapeSearch, AHeldAxisSettlesOnALaggingVehicleWithoutRinging) {
  // The escape's command re-solved every 5 ms tick on a vehicle whose acceleration follows it
  // through a first-order lag τ and a 10 ms delay (the attitude loop), from 0.1 m/s along y with
  // d_y = 0. The held axis settles: its command never reverses more than once, and the speed
  // falls below 1 cm/s within a second.
  const double tau = 0.1 / 0.7, dt = 0.005;
  Search::Limits limits = kLimits;
  limits.response_s = Vec(tau, tau, 0.025);
  const int along_x = candidate_index(Vec(1, 0, 0));
  double v = 0.1, a = 0.0;
  std::vector<double> sent(3, 0.0);  // commands in flight: the delay
  int reversals = 0;
  double last = 0.0, speed_at_1s = 0.0;
  for (int n = 0; n < 400; ++n) {
    Search s;
    s.begin({Vec(0, 0, 1), Vec(0, v, 0), kEgoHalf, Box::empty(), Vec(0, a, 0)}, limits);
    const double u = s.acceleration(along_x).y();
    if (u * last < 0.0) ++reversals;
    if (u != 0.0) last = u;
    sent.push_back(u);
    a += (sent[sent.size() - 3] - a) * dt / tau;
    v += a * dt;
    if (n == 199) speed_at_1s = std::abs(v);
  }
  EXPECT_LE(reversals, 1);
  EXPECT_LT(speed_at_1s, 0.01);
}

TEST(EscapeSearch, HoldingAnAxisCountersTheAccelerationUnderWay) {
  // At rest and accelerating at 3 m/s² along +y: a candidate with d_y = 0 brakes the lead speed
  // ṽ = v + τa = 0.43 m/s with time constant 2τ, so it commands ṽ/(2τ) = 1.5 m/s² along -y
  // although the robot is not moving yet; at 1 m/s the brake is the whole α. Answering at once,
  // the robot at rest is held at rest.
  Search s;
  Search::Limits limits = kLimits;
  const double tau = 0.1 / 0.7;
  limits.response_s = Vec(tau, tau, 0.025);
  const int along_x = candidate_index(Vec(1, 0, 0));
  s.begin({Vec(0, 0, 1), Vec::Zero(), kEgoHalf, Box::empty(), Vec(0, 3.0, 0)}, limits);
  EXPECT_NEAR(s.acceleration(along_x).y(), -3.0 * tau / (2.0 * tau), 1e-9);
  EXPECT_NEAR(s.acceleration(along_x).x(), 3.0, 1e-9);
  s.begin({Vec(0, 0, 1), Vec(0, 1.0, 0), kEgoHalf, Box::empty(), Vec::Zero()}, limits);
  EXPECT_NEAR(s.acceleration(along_x).y(), -3.0, 1e-9);
  s.begin({Vec(0, 0, 1), Vec::Zero(), kEgoHalf, Box::empty(), Vec(0, 3.0, 0)}, kLimits);
  EXPECT_NEAR(s.acceleration(along_x).y(), 0.0, 1e-12);
}

}  // namespace
