// The cost algebra of the MH discrete search (DREAM's cost-algebraic A*, DESIGN §6.2 step 2): an
// ordered tuple compared lexicographically, with collision probabilities combined over distinct
// obstacles as 1 - Π(1 - p). Parts 2 and 3 of the planner fill the dynamic-obstacle probability
// (first) and the DSHT violation count (behind the static probability); the search itself only
// adds distance, duration and rotations and never looks inside the other terms.
#pragma once

#include <cmath>
#include <cstdint>
#include <tuple>

#include "mrnav/core/rounding.hpp"

namespace mrnav::mh {

/// p ⊕ q = 1 - (1 - p)(1 - q): the probability of hitting at least one of two independent
/// obstacles. Associative, commutative, 0 is the identity, monotone in both arguments.
template <typename T>
constexpr T combine_probability(T p, T q) {
  return T(1) - (T(1) - p) * (T(1) - q);
}

/// Path cost, ordered lexicographically in field order. Distance and duration are integers
/// (nanometres, nanoseconds; every edge is rounded once) so that sums do not depend on the order
/// of additions and ties between equally long paths are exact (rotations then decide).
template <typename T>
struct SearchCost {
  T dynamic_probability = T(0);      ///< P(collision with moving obstacles) (DynamicObstacleEvaluator; 0 without)
  T static_probability = T(0);       ///< P(collision with static obstacles), 1 - Π(1 - p_o) over hit obstacles
  std::int64_t dsht_violations = 0;  ///< number of violated DSHT hyperplanes (DshtSearchEvaluator; 0 without)
  std::int64_t distance_nm = 0;      ///< path length [nm]
  std::int64_t duration_ns = 0;      ///< path duration [ns]
  std::int64_t rotations = 0;        ///< direction changes

  /// The probability of any collision the path's cost records (dynamic ⊕ static).
  T collision_probability() const { return combine_probability(dynamic_probability, static_probability); }
  double distance_m() const { return static_cast<double>(distance_nm) * 1e-9; }
  double duration_s() const { return static_cast<double>(duration_ns) * 1e-9; }

  auto tie() const {
    return std::tie(dynamic_probability, static_probability, dsht_violations, distance_nm, duration_ns, rotations);
  }
  friend bool operator<(const SearchCost& a, const SearchCost& b) { return a.tie() < b.tie(); }
  friend bool operator>(const SearchCost& a, const SearchCost& b) { return b < a; }
  friend bool operator<=(const SearchCost& a, const SearchCost& b) { return !(b < a); }
  friend bool operator==(const SearchCost& a, const SearchCost& b) { return a.tie() == b.tie(); }
  friend bool operator!=(const SearchCost& a, const SearchCost& b) { return !(a == b); }
};

/// Length [m] -> the integer units of SearchCost [nm], rounded to nearest.
inline std::int64_t to_nanometres(double metres) { return round_to_int64(metres * 1e9); }
/// Duration [s] -> [ns], rounded to nearest.
inline std::int64_t to_nanoseconds(double seconds) { return round_to_int64(seconds * 1e9); }

/// f = g + h where the heuristic only bounds the additive terms from below (distance, duration;
/// probabilities, violations and rotations get 0, which is admissible and, since every term is
/// monotone along a path, keeps the lexicographic f monotone: A* with a closed set is exact).
template <typename T>
SearchCost<T> with_heuristic(SearchCost<T> g, std::int64_t distance_nm, std::int64_t duration_ns) {
  g.distance_nm += distance_nm;
  g.duration_ns += duration_ns;
  return g;
}

}  // namespace mrnav::mh
