// Recorded MH problems for benchmarks and regression tests (issue 6 item 5): a small text format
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
// Plan record:
//   mrnav_plan 1 <name>
//   desired <pieces>, each "<duration> <control points> x y z ..."; desired_time <t>
//   position / velocity / acceleration / half_extents x y z; workspace min max
//   static_boxes <k> (min max each); probabilities <0|k> values; teammates <k> (p v h each)
//   end
#pragma once

#include <iosfwd>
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
std::vector<RecordedQp> read_qp_instances(std::istream& in);
std::vector<RecordedQp> read_qp_instances(const std::string& path);

/// A plan input with its own storage; input() views it.
struct RecordedPlanInput {
  std::string name;
  PiecewiseCurve<double, 3> desired;
  double desired_time = 0;
  Eigen::Vector3d position = Eigen::Vector3d::Zero(), velocity = Eigen::Vector3d::Zero(),
                  acceleration = Eigen::Vector3d::Zero(), half_extents = Eigen::Vector3d::Zero();
  AlignedBox<double, 3> workspace;
  std::vector<AlignedBox<double, 3>> static_boxes;
  std::vector<double> static_probabilities;
  std::vector<Teammate<double, 3>> teammates;

  /// The planner input viewing this record (valid while the record lives and is not modified).
  MediumHorizonInput<double, 3> input() const;
};

/// Appends one plan record (the input's views are copied; `previous` is not recorded).
void write_plan_input(std::ostream& out, const MediumHorizonInput<double, 3>& in, std::string_view name = "plan");
void write_plan_input(const std::string& path, const MediumHorizonInput<double, 3>& in, std::string_view name = "plan",
                      bool append = true);
std::vector<RecordedPlanInput> read_plan_inputs(std::istream& in);
std::vector<RecordedPlanInput> read_plan_inputs(const std::string& path);

}  // namespace mrnav::mh
