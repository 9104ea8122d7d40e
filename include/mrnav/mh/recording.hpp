// Recorded MH problems for benchmarks and regression tests: a small text format
// for QP instances (qp::Problem, sparse, exact round trip of every double) and for whole plan
// inputs (MediumHorizonInput<double, 3> with its own storage). Several records per file.
//
// QP record (whitespace separated; numbers in the shortest form that reads back exactly):
//   mrnav_qp 1 <name>
//   n <n> eq <m_eq> in <m_in>
//   H <k>      then k triplets "i j v" (upper triangle, i <= j; "H_full" and every entry when H
//              is not exactly symmetric)
//   g <k>      then k pairs "i v"
//   A_eq <k>   then k triplets "row col v";   b_eq then m_eq values
//   A_in <k>   then k triplets;               b_in then m_in values
//   lb <0|n> values;  ub <0|n> values        (inf / -inf allowed)
//   end
// Plan record (version 3). Older records are still read: version 2 has a velocity in each teammate
// line and may hold the retired param teammates_as_obstacles (false: its teammates are dropped, as
// the planner ignored them); version 1 is version 2 ending after "teammates".
//   mrnav_plan 3 <name>
//   desired <pieces>, each "<duration> <control points> x y z ..."; desired_time <t>
//   position / velocity / acceleration / half_extents x y z; workspace min max
//   static_boxes <k> (min max each); probabilities <0|k> values; teammates <k> (p h each)
//   dynamic_obstacles <k>, each "<id> p v h <m>" then m hypothesis lines
//       "<probability> <movement kind> <its parameters> [<field> <value(s)>]...
//        <interaction kind> <its parameters> [<field> <value(s)>]..."
//     movement kinds and their parameters: zero; constant_velocity velocity; goal_attractive goal
//     speed slowdown_radius; rotation center speed <clockwise 0|1>. Interaction kinds: none;
//     repulsive strength exponent cutoff max_speed. Then any other field of the model that is not
//     bit for bit at its default, by name (velocity, goal, center, speed, slowdown_radius,
//     clockwise; strength, exponent, cutoff, max_speed): the whole model reads back exactly.
//   timed_planes <k>, each "n d t0 t1 <dynamic_obstacle|dsht> <group>"
//   plan_start_ns <ns>
//   dshts <k>, each "<own_plan> <other_plan> <first_ns> <window_ns> <planes> <runs>" then `runs`
//       lines "<count> n d" (runs of bit-identical planes; the counts sum to `planes`)
//   params <0|k>: the planner's MediumHorizonParams as k lines "<key> <value>" (0: not recorded)
//   end
// Parse errors name the source (file or "<stream>"), the line, the record and what was expected.
#pragma once

#include <iosfwd>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "mrnav/mh/planner.hpp"
#include "mrnav/qp/problem.hpp"

namespace mrnav::mh {

struct RecordedQp {
  std::string name;
  qp::Problem problem;
};

/// Appends one QP record. `name` must be a single token (no whitespace).
void write_qp_instance(std::ostream& out, const qp::Problem& p, std::string_view name = "qp");
/// Appends (or, with append = false, writes a new file). @throws std::runtime_error if the file cannot be written.
void write_qp_instance(const std::string& path, const qp::Problem& p, std::string_view name = "qp", bool append = true);
/// Every QP record of the stream / file. @throws std::runtime_error on malformed input or a missing file.
std::vector<RecordedQp> read_qp_instances(std::istream& in, std::string_view source = "<stream>");
std::vector<RecordedQp> read_qp_instances(const std::string& path);

/// A plan input with its own storage; input() views it.
struct RecordedPlanInput {
  std::string name;
  int version = 3;  ///< format version it was read from (1: no moving obstacles, DSHTs or params)
  PiecewiseCurve<double, 3> desired;
  double desired_time = 0;
  Eigen::Vector3d position = Eigen::Vector3d::Zero(), velocity = Eigen::Vector3d::Zero(),
                  acceleration = Eigen::Vector3d::Zero(), half_extents = Eigen::Vector3d::Zero();
  AlignedBox<double, 3> workspace;
  std::vector<AlignedBox<double, 3>> static_boxes;
  std::vector<double> static_probabilities;
  std::vector<Teammate<double, 3>> teammates;
  std::vector<PredictedObstacle<double, 3>> dynamic_obstacles;
  std::vector<TimedPlane<double, 3>> timed_planes;
  std::vector<Dsht<double, 3>> dshts;
  TimeNs plan_start_ns = 0;
  /// The parameters of the planner that planned it (when recorded): construct the replaying
  /// MediumHorizonPlanner with them to reproduce the plan.
  std::optional<MediumHorizonParams> params;

  /// The planner input viewing this record (valid while the record lives and is not modified;
  /// the DSHT pointers live in the record and are rebuilt by every call).
  MediumHorizonInput<double, 3> input() const;

 private:
  mutable std::vector<const Dsht<double, 3>*> dsht_views_;
};

/// Appends one plan record (the input's views are copied), with the planner's parameters when
/// `params` is given.
void write_plan_input(std::ostream& out, const MediumHorizonInput<double, 3>& in, std::string_view name = "plan",
                      const MediumHorizonParams* params = nullptr);
void write_plan_input(const std::string& path, const MediumHorizonInput<double, 3>& in, std::string_view name = "plan",
                      bool append = true, const MediumHorizonParams* params = nullptr);
/// Writes `r` (with its params) as read: write -> read -> write gives the same text.
void write_plan_input(std::ostream& out, const RecordedPlanInput& r);
std::vector<RecordedPlanInput> read_plan_inputs(std::istream& in, std::string_view source = "<stream>");
std::vector<RecordedPlanInput> read_plan_inputs(const std::string& path);

/// The parameters as "key value" lines (the record's params section) and back. Unknown keys,
/// bad values and a failing validate() throw std::runtime_error naming the key.
std::string params_to_text(const MediumHorizonParams& p);

}  // namespace mrnav::mh
