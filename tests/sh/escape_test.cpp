// sh::EscapeSearch alone: the candidate directions, the workspace face limit of the roll-out,
// the rule (the first to get clear, else the clearest) and the kept candidate.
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

}  // namespace
