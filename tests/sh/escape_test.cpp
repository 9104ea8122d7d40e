// sh::EscapeSearch alone: the candidate directions, the workspace face limit of the roll-out,
// the rule (the first to get clear, else the clearest), the kept candidate and the vehicle's lag.
#include <gtest/gtest.h>

#include <set>
#include <vector>

#include "mrnav/sh/escape.hpp"

namespace {

using Vec = Eigen::Vector3d;
using Box = mrnav::AlignedBox<double, 3>;
using Search = mrnav::sh::EscapeSearch<double, 3>;
using MovingBox = mrnav::sh::MovingBox<double, 3>;

const Vec kEgoHalf(0.25, 0.25, 0.15);
const Search::Limits kLimits{3.0, 3.0, 0.13};

int candidate_index(const Vec& d) {
  for (int c = 0; c < Search::kCandidates; ++c)
    if (Search::direction(c) == d) return c;
  return -1;
}

TEST(EscapeSearch, CandidatesAreTheCubeDirections) {
  std::set<std::vector<double>> seen;
  for (int c = 0; c < Search::kCandidates; ++c) {
    const Vec d = Search::direction(c);
    EXPECT_GT(d.cwiseAbs().sum(), 0.0);
    for (int k = 0; k < 3; ++k) EXPECT_TRUE(d[k] == -1.0 || d[k] == 0.0 || d[k] == 1.0);
    seen.insert({d[0], d[1], d[2]});
  }
  EXPECT_EQ(Search::kCandidates, 26);
  EXPECT_EQ(seen.size(), 26u);
  EXPECT_EQ((mrnav::sh::EscapeSearch<double, 2>::kCandidates), 8);
}

TEST(EscapeSearch, RollOutDownStopsShortOfTheGround) {
  // At rest 1 m above the ground: 1 s at full α down would cover 1.5 m, but the face limit brakes
  // the roll-out D_s above the ground, so the way down gets clear like every other.
  Search s;
  s.begin({Vec(0, 0, 1), Vec::Zero(), kEgoHalf, Box(Vec(-10, -10, 0), Vec(10, 10, 4))}, kLimits);
  s.choose(-1);
  for (int c = 0; c < Search::kCandidates; ++c) EXPECT_TRUE(s.gets_clear(c)) << Search::direction(c).transpose();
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
  // At 4 m/s no way gets clear; the clearest still runs away from the box.
  const int d = closing(4.0);
  EXPECT_FALSE(s.gets_clear(d));
  EXPECT_EQ(Search::direction(d).x(), 1.0);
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
  // while and that way is caught, while going on along +x (and +y) passes ahead of the box.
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
  EXPECT_TRUE(lagged.gets_clear(go_on));
  EXPECT_EQ(Search::direction(go_on).x(), 1.0);
}

TEST(EscapeSearch, HoldingAnAxisCountersTheAccelerationUnderWay) {
  // At rest and accelerating at 3 m/s² along +y: a candidate with d_y = 0 brakes the lead speed
  // ṽ = v + τa = 0.43 m/s, so it commands full α along -y although the robot is not moving yet.
  // Answering at once, the robot at rest is held at rest.
  Search s;
  Search::Limits limits = kLimits;
  limits.response_s = Vec(0.1 / 0.7, 0.1 / 0.7, 0.025);
  const int along_x = candidate_index(Vec(1, 0, 0));
  s.begin({Vec(0, 0, 1), Vec::Zero(), kEgoHalf, Box::empty(), Vec(0, 3.0, 0)}, limits);
  EXPECT_NEAR(s.acceleration(along_x).y(), -3.0, 1e-9);
  EXPECT_NEAR(s.acceleration(along_x).x(), 3.0, 1e-9);
  s.begin({Vec(0, 0, 1), Vec::Zero(), kEgoHalf, Box::empty(), Vec(0, 3.0, 0)}, kLimits);
  EXPECT_NEAR(s.acceleration(along_x).y(), 0.0, 1e-12);
}

}  // namespace
