// Text records of MH QP instances and plan inputs (mrnav/mh/recording.hpp): sparse, exact
// (shortest round-trip doubles via std::to_chars / std::from_chars).
#include "mrnav/mh/recording.hpp"

#include <charconv>
#include <cmath>
#include <fstream>
#include <istream>
#include <limits>
#include <ostream>
#include <stdexcept>
#include <system_error>

namespace mrnav::mh {

namespace {

void put(std::ostream& out, double v) {
  if (std::isinf(v)) {
    out << (v > 0 ? "inf" : "-inf");
    return;
  }
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof(buf), v);
  out.write(buf, r.ptr - buf);
}

[[noreturn]] void malformed(const std::string& what) { throw std::runtime_error("mh recording: malformed input: " + what); }

std::string word(std::istream& in) {
  std::string w;
  if (!(in >> w)) malformed("unexpected end of input");
  return w;
}
void expect(std::istream& in, const char* w) {
  const std::string got = word(in);
  if (got != w) malformed(std::string("expected '") + w + "', got '" + got + "'");
}
double number(std::istream& in) {
  const std::string w = word(in);
  if (w == "inf") return std::numeric_limits<double>::infinity();
  if (w == "-inf") return -std::numeric_limits<double>::infinity();
  double v = 0;
  const auto r = std::from_chars(w.data(), w.data() + w.size(), v);
  if (r.ec != std::errc() || r.ptr != w.data() + w.size()) malformed("bad number '" + w + "'");
  return v;
}
long integer(std::istream& in, long lo, long hi) {
  const std::string w = word(in);
  long v = 0;
  const auto r = std::from_chars(w.data(), w.data() + w.size(), v);
  if (r.ec != std::errc() || r.ptr != w.data() + w.size() || v < lo || v > hi) malformed("bad integer '" + w + "'");
  return v;
}

void write_sparse(std::ostream& out, const char* tag, const Eigen::MatrixXd& A, bool upper) {
  long k = 0;
  for (Eigen::Index j = 0; j < A.cols(); ++j)
    for (Eigen::Index i = 0; i < (upper ? std::min<Eigen::Index>(j + 1, A.rows()) : A.rows()); ++i) k += A(i, j) != 0.0;
  out << tag << ' ' << k << '\n';
  for (Eigen::Index i = 0; i < A.rows(); ++i)
    for (Eigen::Index j = upper ? i : 0; j < A.cols(); ++j)
      if (A(i, j) != 0.0) {
        out << i << ' ' << j << ' ';
        put(out, A(i, j));
        out << '\n';
      }
}
void read_sparse(std::istream& in, const char* tag, Eigen::MatrixXd& A, long rows, long cols, bool symmetric) {
  expect(in, tag);
  const long k = integer(in, 0, rows * cols);
  A.setZero(rows, cols);
  for (long t = 0; t < k; ++t) {
    const long i = integer(in, 0, rows - 1), j = integer(in, 0, cols - 1);
    const double v = number(in);
    A(i, j) = v;
    if (symmetric) A(j, i) = v;
  }
}
void write_dense(std::ostream& out, const char* tag, const Eigen::VectorXd& v) {
  out << tag << ' ' << v.size();
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    out << ' ';
    put(out, v[i]);
  }
  out << '\n';
}
void read_dense(std::istream& in, const char* tag, Eigen::VectorXd& v, long expected, bool may_be_empty) {
  expect(in, tag);
  const long k = integer(in, 0, expected);
  if (k != expected && !(may_be_empty && k == 0)) malformed(std::string(tag) + " has the wrong size");
  v.resize(k);
  for (long i = 0; i < k; ++i) v[i] = number(in);
}
void put_vec(std::ostream& out, const Eigen::Vector3d& v) {
  for (int k = 0; k < 3; ++k) {
    out << ' ';
    put(out, v[k]);
  }
}
Eigen::Vector3d get_vec(std::istream& in) {
  Eigen::Vector3d v;
  for (int k = 0; k < 3; ++k) v[k] = number(in);
  return v;
}

std::ofstream open_out(const std::string& path, bool append) {
  std::ofstream f(path, append ? std::ios::app : std::ios::trunc);
  if (!f) throw std::runtime_error("mh recording: cannot write " + path);
  return f;
}
std::ifstream open_in(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw std::runtime_error("mh recording: cannot read " + path);
  return f;
}

}  // namespace

void write_qp_instance(std::ostream& out, const qp::Problem& p, std::string_view name) {
  const long n = p.num_variables(), meq = p.A_eq.rows(), min = p.A_in.rows();
  out << "mrnav_qp 1 " << name << '\n';
  out << "n " << n << " eq " << meq << " in " << min << '\n';
  const bool symmetric = p.H.rows() == p.H.cols() && p.H == p.H.transpose();
  write_sparse(out, symmetric ? "H" : "H_full", p.H, symmetric);
  long k = 0;
  for (long i = 0; i < n; ++i) k += p.g[i] != 0.0;
  out << "g " << k << '\n';
  for (long i = 0; i < n; ++i)
    if (p.g[i] != 0.0) {
      out << i << ' ';
      put(out, p.g[i]);
      out << '\n';
    }
  write_sparse(out, "A_eq", meq > 0 ? p.A_eq : Eigen::MatrixXd(0, n), false);
  write_dense(out, "b_eq", p.b_eq);
  write_sparse(out, "A_in", min > 0 ? p.A_in : Eigen::MatrixXd(0, n), false);
  write_dense(out, "b_in", p.b_in);
  write_dense(out, "lb", p.lb);
  write_dense(out, "ub", p.ub);
  out << "end\n";
}

void write_qp_instance(const std::string& path, const qp::Problem& p, std::string_view name, bool append) {
  std::ofstream f = open_out(path, append);
  write_qp_instance(f, p, name);
}

std::vector<RecordedQp> read_qp_instances(std::istream& in) {
  std::vector<RecordedQp> out;
  std::string w;
  while (in >> w) {
    if (w != "mrnav_qp") malformed("expected 'mrnav_qp', got '" + w + "'");
    if (integer(in, 1, 1) != 1) malformed("version");
    RecordedQp r;
    r.name = word(in);
    expect(in, "n");
    const long n = integer(in, 0, 1'000'000);
    expect(in, "eq");
    const long meq = integer(in, 0, 1'000'000);
    expect(in, "in");
    const long min = integer(in, 0, 10'000'000);
    qp::Problem& p = r.problem;
    {
      const std::string tag = word(in);
      if (tag != "H" && tag != "H_full") malformed("expected 'H' or 'H_full', got '" + tag + "'");
      const long k = integer(in, 0, n * n);
      p.H.setZero(n, n);
      for (long t = 0; t < k; ++t) {
        const long i = integer(in, 0, n - 1), j = integer(in, 0, n - 1);
        const double v = number(in);
        p.H(i, j) = v;
        if (tag == "H") p.H(j, i) = v;
      }
    }
    expect(in, "g");
    const long k = integer(in, 0, n);
    p.g.setZero(n);
    for (long t = 0; t < k; ++t) {
      const long i = integer(in, 0, n - 1);
      p.g[i] = number(in);
    }
    read_sparse(in, "A_eq", p.A_eq, meq, n, false);
    read_dense(in, "b_eq", p.b_eq, meq, false);
    read_sparse(in, "A_in", p.A_in, min, n, false);
    read_dense(in, "b_in", p.b_in, min, false);
    read_dense(in, "lb", p.lb, n, true);
    read_dense(in, "ub", p.ub, n, true);
    expect(in, "end");
    out.push_back(std::move(r));
  }
  return out;
}

std::vector<RecordedQp> read_qp_instances(const std::string& path) {
  std::ifstream f = open_in(path);
  return read_qp_instances(f);
}

MediumHorizonInput<double, 3> RecordedPlanInput::input() const {
  MediumHorizonInput<double, 3> in;
  in.desired = &desired;
  in.desired_time = desired_time;
  in.position = position;
  in.velocity = velocity;
  in.acceleration = acceleration;
  in.half_extents = half_extents;
  in.workspace = workspace;
  in.static_boxes = static_boxes;
  in.static_probabilities = static_probabilities;
  in.teammates = teammates;
  return in;
}

void write_plan_input(std::ostream& out, const MediumHorizonInput<double, 3>& in, std::string_view name) {
  out << "mrnav_plan 1 " << name << '\n';
  const auto& d = *in.desired;
  out << "desired " << d.num_pieces() << '\n';
  for (std::size_t i = 0; i < d.num_pieces(); ++i) {
    const auto& pc = d.piece(i);
    put(out, pc.duration());
    out << ' ' << pc.control_points().cols();
    for (Eigen::Index j = 0; j < pc.control_points().cols(); ++j) put_vec(out, pc.control_points().col(j));
    out << '\n';
  }
  out << "desired_time ";
  put(out, in.desired_time);
  out << "\nposition";
  put_vec(out, in.position);
  out << "\nvelocity";
  put_vec(out, in.velocity);
  out << "\nacceleration";
  put_vec(out, in.acceleration);
  out << "\nhalf_extents";
  put_vec(out, in.half_extents);
  out << "\nworkspace";
  put_vec(out, in.workspace.min);
  put_vec(out, in.workspace.max);
  out << "\nstatic_boxes " << in.static_boxes.size << '\n';
  for (const auto& b : in.static_boxes) {
    put_vec(out, b.min);
    put_vec(out, b.max);
    out << '\n';
  }
  out << "probabilities " << in.static_probabilities.size;
  for (double p : in.static_probabilities) {
    out << ' ';
    put(out, p);
  }
  out << "\nteammates " << in.teammates.size << '\n';
  for (const auto& t : in.teammates) {
    put_vec(out, t.position);
    put_vec(out, t.velocity);
    put_vec(out, t.half_extents);
    out << '\n';
  }
  out << "end\n";
}

void write_plan_input(const std::string& path, const MediumHorizonInput<double, 3>& in, std::string_view name,
                      bool append) {
  std::ofstream f = open_out(path, append);
  write_plan_input(f, in, name);
}

std::vector<RecordedPlanInput> read_plan_inputs(std::istream& in) {
  std::vector<RecordedPlanInput> out;
  std::string w;
  while (in >> w) {
    if (w != "mrnav_plan") malformed("expected 'mrnav_plan', got '" + w + "'");
    if (integer(in, 1, 1) != 1) malformed("version");
    RecordedPlanInput r;
    r.name = word(in);
    expect(in, "desired");
    const long pieces = integer(in, 1, 1'000'000);
    for (long i = 0; i < pieces; ++i) {
      const double dur = number(in);
      const long cps = integer(in, 1, kMaxBezierControlPoints);
      BezierCurve<double, 3>::ControlPoints P(3, cps);
      for (long j = 0; j < cps; ++j) P.col(j) = get_vec(in);
      if (!(dur >= 0)) malformed("negative duration");
      r.desired.append(BezierCurve<double, 3>(dur, P));
    }
    expect(in, "desired_time");
    r.desired_time = number(in);
    expect(in, "position");
    r.position = get_vec(in);
    expect(in, "velocity");
    r.velocity = get_vec(in);
    expect(in, "acceleration");
    r.acceleration = get_vec(in);
    expect(in, "half_extents");
    r.half_extents = get_vec(in);
    expect(in, "workspace");
    r.workspace.min = get_vec(in);
    r.workspace.max = get_vec(in);
    expect(in, "static_boxes");
    const long nb = integer(in, 0, 10'000'000);
    r.static_boxes.resize(static_cast<std::size_t>(nb));
    for (auto& b : r.static_boxes) {
      b.min = get_vec(in);
      b.max = get_vec(in);
    }
    expect(in, "probabilities");
    const long np = integer(in, 0, nb);
    r.static_probabilities.resize(static_cast<std::size_t>(np));
    for (auto& p : r.static_probabilities) p = number(in);
    expect(in, "teammates");
    const long nt = integer(in, 0, 1'000'000);
    r.teammates.resize(static_cast<std::size_t>(nt));
    for (auto& t : r.teammates) {
      t.position = get_vec(in);
      t.velocity = get_vec(in);
      t.half_extents = get_vec(in);
    }
    expect(in, "end");
    out.push_back(std::move(r));
  }
  return out;
}

std::vector<RecordedPlanInput> read_plan_inputs(const std::string& path) {
  std::ifstream f = open_in(path);
  return read_plan_inputs(f);
}

}  // namespace mrnav::mh
