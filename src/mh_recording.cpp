// Text records of MH QP instances and plan inputs (mrnav/mh/recording.hpp): sparse, exact
// (shortest round-trip doubles via std::to_chars / std::from_chars).
#include "mrnav/mh/recording.hpp"

#include <cctype>
#include <charconv>
#include <cstring>
#include <cmath>
#include <fstream>
#include <istream>
#include <iterator>
#include <limits>
#include <ostream>
#include <sstream>
#include <stdexcept>
#include <system_error>
#include <type_traits>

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

// Whitespace-separated tokens with the line each starts on, and errors that say where.
class Reader {
 public:
  Reader(std::istream& in, std::string_view source) : buf_(in.rdbuf()), source_(source) {}

  /// The next token; false at the end of the input.
  bool next(std::string& w) {
    if (has_pending_) {
      has_pending_ = false;
      w.swap(pending_);
      token_line_ = pending_line_;
      return true;
    }
    w.clear();
    if (!buf_) return false;
    int c = buf_->sbumpc();
    while (c != std::char_traits<char>::eof() && std::isspace(c)) {
      if (c == '\n') ++line_;
      c = buf_->sbumpc();
    }
    if (c == std::char_traits<char>::eof()) return false;
    token_line_ = line_;
    while (c != std::char_traits<char>::eof() && !std::isspace(c)) {
      w.push_back(static_cast<char>(c));
      c = buf_->sbumpc();
    }
    if (c == '\n') ++line_;
    return true;
  }
  /// The next token without taking it (false at the end of the input).
  bool peek(std::string& w) {
    if (!has_pending_) {
      const long before = token_line_;
      if (!next(pending_)) return false;
      pending_line_ = token_line_;
      token_line_ = before;
      has_pending_ = true;
    }
    w = pending_;
    return true;
  }
  /// Starts record number `index` (1-based) of kind `kind`; `name` once known.
  void begin_record(std::size_t index) {
    record_ = index;
    name_.clear();
  }
  void set_name(const std::string& name) { name_ = name; }

  [[noreturn]] void fail(const std::string& what) const {
    std::string where = "mh recording: malformed input: " + source_ + ":" + std::to_string(token_line_);
    if (record_ > 0) where += " (record " + std::to_string(record_) + (name_.empty() ? "" : " '" + name_ + "'") + ")";
    throw std::runtime_error(where + ": " + what);
  }
  [[noreturn]] void expected(const std::string& what, const std::string& got) const {
    fail("expected " + what + ", got " + (eof_ ? std::string("end of input") : "'" + got + "'"));
  }

  std::string word(const std::string& what) {
    std::string w;
    if (!next(w)) {
      eof_ = true;
      token_line_ = line_;
      expected(what, w);
    }
    return w;
  }
  void expect(const char* w) {
    const std::string got = word(std::string("'") + w + "'");
    if (got != w) expected(std::string("'") + w + "'", got);
  }
  double number(const char* what) {
    const std::string w = word(std::string(what) + " (a number)");
    if (w == "inf") return std::numeric_limits<double>::infinity();
    if (w == "-inf") return -std::numeric_limits<double>::infinity();
    double v = 0;
    const auto r = std::from_chars(w.data(), w.data() + w.size(), v);
    if (r.ec != std::errc() || r.ptr != w.data() + w.size()) expected(std::string(what) + " (a number)", w);
    return v;
  }
  long long integer(const char* what, long long lo, long long hi) {
    const std::string range = " (an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "])";
    const std::string w = word(what + range);
    long long v = 0;
    const auto r = std::from_chars(w.data(), w.data() + w.size(), v);
    if (r.ec != std::errc() || r.ptr != w.data() + w.size() || v < lo || v > hi) expected(what + range, w);
    return v;
  }
  std::uint64_t unsigned_integer(const char* what) {
    const std::string w = word(std::string(what) + " (a non-negative integer)");
    std::uint64_t v = 0;
    const auto r = std::from_chars(w.data(), w.data() + w.size(), v);
    if (r.ec != std::errc() || r.ptr != w.data() + w.size()) expected(std::string(what) + " (a non-negative integer)", w);
    return v;
  }
  Eigen::Vector3d vec(const char* what) {
    Eigen::Vector3d v;
    for (int k = 0; k < 3; ++k) v[k] = number(what);
    return v;
  }

 private:
  std::streambuf* buf_;
  std::string source_;
  long line_ = 1, token_line_ = 1;
  std::size_t record_ = 0;
  std::string name_;
  bool eof_ = false;
  bool has_pending_ = false;
  std::string pending_;
  long pending_line_ = 1;
};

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
void read_sparse(Reader& in, const char* tag, Eigen::MatrixXd& A, long rows, long cols, bool symmetric) {
  in.expect(tag);
  const long k = static_cast<long>(in.integer("an entry count", 0, static_cast<long long>(rows) * cols));
  A.setZero(rows, cols);
  for (long t = 0; t < k; ++t) {
    const long i = static_cast<long>(in.integer("a row index", 0, rows - 1));
    const long j = static_cast<long>(in.integer("a column index", 0, cols - 1));
    const double v = in.number("an entry");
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
void read_dense(Reader& in, const char* tag, Eigen::VectorXd& v, long expected, bool may_be_empty) {
  in.expect(tag);
  const std::string what = std::string("the size of ") + tag + " (" + std::to_string(expected) + (may_be_empty ? " or 0)" : ")");
  const long k = static_cast<long>(in.integer(what.c_str(), 0, expected));
  if (k != expected && !(may_be_empty && k == 0)) in.expected(what, std::to_string(k));
  v.resize(k);
  for (long i = 0; i < k; ++i) v[i] = in.number(tag);
}
void put_vec(std::ostream& out, const Eigen::Vector3d& v) {
  for (int k = 0; k < 3; ++k) {
    out << ' ';
    put(out, v[k]);
  }
}

// Bit-identical doubles (runs of DSHT planes; keeps -0 apart from 0).
bool same_bits(double a, double b) {
  std::uint64_t x, y;
  std::memcpy(&x, &a, sizeof x);
  std::memcpy(&y, &b, sizeof y);
  return x == y;
}
bool same_plane(const Hyperplane<double, 3>& a, const Hyperplane<double, 3>& b) {
  for (int k = 0; k < 3; ++k)
    if (!same_bits(a.normal[k], b.normal[k])) return false;
  return same_bits(a.offset, b.offset);
}

constexpr MovementKind kMovementKinds[] = {MovementKind::Zero, MovementKind::ConstantVelocity, MovementKind::GoalAttractive,
                                           MovementKind::Rotation};
constexpr InteractionKind kInteractionKinds[] = {InteractionKind::None, InteractionKind::Repulsive};
const char* source_name(TimedPlaneSource s) { return s == TimedPlaneSource::Dsht ? "dsht" : "dynamic_obstacle"; }

// MediumHorizonParams as "key value" lines (visit_fields), and back.
struct ParamsWriter {
  std::ostream* out;
  template <class T, class Spec = NoSpec>
  void field(std::string_view name, T& value, std::string_view /*doc*/, const Spec& spec = Spec{}) {
    *out << name << ' ';
    if constexpr (std::is_same_v<T, bool>) {
      *out << (value ? "true" : "false");
    } else if constexpr (std::is_enum_v<T>) {
      *out << enum_to_string(spec, value);
    } else if constexpr (std::is_integral_v<T>) {
      *out << value;
    } else if constexpr (std::is_floating_point_v<T>) {
      put(*out, static_cast<double>(value));
    } else {
      static_assert(sizeof(T) == 0, "MediumHorizonParams: unsupported field type for the plan record");
    }
    *out << '\n';
    (void)spec;
  }
};
struct ParamsReader {
  Reader* in;
  std::string key, value;
  bool found = false;
  template <class T, class Spec = NoSpec>
  void field(std::string_view name, T& v, std::string_view /*doc*/, const Spec& spec = Spec{}) {
    if (found || name != key) return;
    found = true;
    const std::string what = "a value of params." + key;
    if constexpr (std::is_same_v<T, bool>) {
      if (value != "true" && value != "false") in->expected(what + " (true or false)", value);
      v = value == "true";
    } else if constexpr (std::is_enum_v<T>) {
      const T* e = spec.value_of(value);
      if (!e) in->expected(what + " (one of: " + spec.list() + ")", value);
      v = *e;
    } else if constexpr (std::is_integral_v<T>) {
      long long x = 0;
      const auto r = std::from_chars(value.data(), value.data() + value.size(), x);
      if (r.ec != std::errc() || r.ptr != value.data() + value.size() || x < std::numeric_limits<T>::min() ||
          x > static_cast<long long>(std::numeric_limits<T>::max()))
        in->expected(what + " (an integer)", value);
      v = static_cast<T>(x);
    } else if constexpr (std::is_floating_point_v<T>) {
      double x = 0;
      if (value == "inf") x = std::numeric_limits<double>::infinity();
      else if (value == "-inf") x = -std::numeric_limits<double>::infinity();
      else {
        const auto r = std::from_chars(value.data(), value.data() + value.size(), x);
        if (r.ec != std::errc() || r.ptr != value.data() + value.size()) in->expected(what + " (a number)", value);
      }
      v = static_cast<T>(x);
    }
    (void)spec;
  }
};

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

std::vector<RecordedQp> read_qp_instances(std::istream& stream, std::string_view source) {
  Reader in(stream, source);
  std::vector<RecordedQp> out;
  std::string w;
  while (in.next(w)) {
    in.begin_record(out.size() + 1);
    if (w != "mrnav_qp") in.expected("'mrnav_qp' (a record)", w);
    in.integer("the QP record version", 1, 1);
    RecordedQp r;
    r.name = in.word("a record name");
    in.set_name(r.name);
    in.expect("n");
    const long n = static_cast<long>(in.integer("the variable count", 0, 1'000'000));
    in.expect("eq");
    const long meq = static_cast<long>(in.integer("the equality count", 0, 1'000'000));
    in.expect("in");
    const long min = static_cast<long>(in.integer("the inequality count", 0, 10'000'000));
    qp::Problem& p = r.problem;
    {
      const std::string tag = in.word("'H' or 'H_full'");
      if (tag != "H" && tag != "H_full") in.expected("'H' or 'H_full'", tag);
      const long k = static_cast<long>(in.integer("an entry count", 0, static_cast<long long>(n) * n));
      p.H.setZero(n, n);
      for (long t = 0; t < k; ++t) {
        const long i = static_cast<long>(in.integer("a row index", 0, n - 1));
        const long j = static_cast<long>(in.integer("a column index", 0, n - 1));
        const double v = in.number("an entry");
        p.H(i, j) = v;
        if (tag == "H") p.H(j, i) = v;
      }
    }
    in.expect("g");
    const long k = static_cast<long>(in.integer("an entry count", 0, n));
    p.g.setZero(n);
    for (long t = 0; t < k; ++t) {
      const long i = static_cast<long>(in.integer("an index", 0, n - 1));
      p.g[i] = in.number("an entry");
    }
    read_sparse(in, "A_eq", p.A_eq, meq, n, false);
    read_dense(in, "b_eq", p.b_eq, meq, false);
    read_sparse(in, "A_in", p.A_in, min, n, false);
    read_dense(in, "b_in", p.b_in, min, false);
    read_dense(in, "lb", p.lb, n, true);
    read_dense(in, "ub", p.ub, n, true);
    in.expect("end");
    out.push_back(std::move(r));
  }
  return out;
}

std::vector<RecordedQp> read_qp_instances(const std::string& path) {
  std::ifstream f = open_in(path);
  return read_qp_instances(f, path);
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
  in.dynamic_obstacles = dynamic_obstacles;
  in.timed_planes = timed_planes;
  dsht_views_.clear();
  for (const auto& d : dshts) dsht_views_.push_back(&d);
  in.dshts = dsht_views_;
  in.plan_start_ns = plan_start_ns;
  return in;
}

std::string params_to_text(const MediumHorizonParams& p) {
  std::ostringstream out;
  ParamsWriter w{&out};
  const_cast<MediumHorizonParams&>(p).visit_fields(w);  // (the writer only reads)
  return out.str();
}

namespace {

struct FieldCounter {
  std::size_t n = 0;
  template <class... A>
  void field(A&&...) {
    ++n;
  }
};

std::size_t params_count(const MediumHorizonParams& p) {
  FieldCounter c;
  const_cast<MediumHorizonParams&>(p).visit_fields(c);
  return c.n;
}

bool same_vec(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return same_bits(a[0], b[0]) && same_bits(a[1], b[1]) && same_bits(a[2], b[2]);
}

// "<probability> <movement kind> <its parameters> [<key> <value(s)>]... <interaction kind> <its
// parameters> [<key> <value(s)>]...": the parameters of each kind, then any other field that is
// not (bit for bit) at its default, by name (exact: the whole model reads back).
void write_hypothesis(std::ostream& out, const BehaviorHypothesis<double, 3>& hy) {
  const MovementModel<double, 3>& m = hy.model.movement;
  const InteractionModel<double, 3>& it = hy.model.interaction;
  const MovementModel<double, 3> m0;
  const InteractionModel<double, 3> i0;
  auto num = [&](double v) {
    out << ' ';
    put(out, v);
  };
  out << ' ';
  put(out, hy.probability);
  out << ' ' << to_string(m.kind);
  bool own_velocity = false, own_goal = false, own_center = false, own_speed = false, own_slowdown = false,
       own_clockwise = false;
  switch (m.kind) {
    case MovementKind::Zero: break;
    case MovementKind::ConstantVelocity:
      put_vec(out, m.velocity);
      own_velocity = true;
      break;
    case MovementKind::GoalAttractive:
      put_vec(out, m.goal);
      num(m.speed);
      num(m.slowdown_radius_m);
      own_goal = own_speed = own_slowdown = true;
      break;
    case MovementKind::Rotation:
      put_vec(out, m.center);
      num(m.speed);
      out << ' ' << (m.clockwise ? 1 : 0);
      own_center = own_speed = own_clockwise = true;
      break;
  }
  if (!own_velocity && !same_vec(m.velocity, m0.velocity)) {
    out << " velocity";
    put_vec(out, m.velocity);
  }
  if (!own_goal && !same_vec(m.goal, m0.goal)) {
    out << " goal";
    put_vec(out, m.goal);
  }
  if (!own_center && !same_vec(m.center, m0.center)) {
    out << " center";
    put_vec(out, m.center);
  }
  if (!own_speed && !same_bits(m.speed, m0.speed)) {
    out << " speed";
    num(m.speed);
  }
  if (!own_slowdown && !same_bits(m.slowdown_radius_m, m0.slowdown_radius_m)) {
    out << " slowdown_radius";
    num(m.slowdown_radius_m);
  }
  if (!own_clockwise && m.clockwise != m0.clockwise) out << " clockwise " << (m.clockwise ? 1 : 0);
  out << ' ' << to_string(it.kind);
  if (it.kind == InteractionKind::Repulsive) {
    num(it.strength);
    num(it.exponent);
    num(it.cutoff_m);
    num(it.max_speed);
  } else {
    if (!same_bits(it.strength, i0.strength)) {
      out << " strength";
      num(it.strength);
    }
    if (!same_bits(it.exponent, i0.exponent)) {
      out << " exponent";
      num(it.exponent);
    }
    if (!same_bits(it.cutoff_m, i0.cutoff_m)) {
      out << " cutoff";
      num(it.cutoff_m);
    }
    if (!same_bits(it.max_speed, i0.max_speed)) {
      out << " max_speed";
      num(it.max_speed);
    }
  }
  out << '\n';
}

const char* const kMovementKeys[] = {"velocity", "goal", "center", "speed", "slowdown_radius", "clockwise"};
const char* const kInteractionKeys[] = {"strength", "exponent", "cutoff", "max_speed"};

bool is_one_of(const std::string& w, const char* const* keys, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i)
    if (w == keys[i]) return true;
  return false;
}

void read_hypothesis(Reader& in, BehaviorHypothesis<double, 3>& hy) {
  hy = BehaviorHypothesis<double, 3>{};
  hy.probability = in.number("a hypothesis probability");
  MovementModel<double, 3>& m = hy.model.movement;
  {
    const std::string k = in.word("a movement kind");
    bool ok = false;
    for (MovementKind mk : kMovementKinds)
      if (k == to_string(mk)) {
        m.kind = mk;
        ok = true;
      }
    if (!ok) in.expected("a movement kind (zero, constant_velocity, goal_attractive, rotation)", k);
  }
  switch (m.kind) {
    case MovementKind::Zero: break;
    case MovementKind::ConstantVelocity: m.velocity = in.vec("a constant_velocity velocity coordinate"); break;
    case MovementKind::GoalAttractive:
      m.goal = in.vec("a goal_attractive goal coordinate");
      m.speed = in.number("a goal_attractive speed");
      m.slowdown_radius_m = in.number("a goal_attractive slowdown radius");
      break;
    case MovementKind::Rotation:
      m.center = in.vec("a rotation center coordinate");
      m.speed = in.number("a rotation speed");
      m.clockwise = in.integer("the rotation's clockwise flag", 0, 1) != 0;
      break;
  }
  std::string w;
  while (true) {
    w = in.word("a movement parameter name or an interaction kind (none, repulsive)");
    if (!is_one_of(w, kMovementKeys, std::size(kMovementKeys))) break;
    if (w == "velocity") m.velocity = in.vec("a velocity coordinate");
    else if (w == "goal") m.goal = in.vec("a goal coordinate");
    else if (w == "center") m.center = in.vec("a center coordinate");
    else if (w == "speed") m.speed = in.number("a speed");
    else if (w == "slowdown_radius") m.slowdown_radius_m = in.number("a slowdown radius");
    else m.clockwise = in.integer("the clockwise flag", 0, 1) != 0;
  }
  InteractionModel<double, 3>& it = hy.model.interaction;
  {
    bool ok = false;
    for (InteractionKind ik : kInteractionKinds)
      if (w == to_string(ik)) {
        it.kind = ik;
        ok = true;
      }
    if (!ok) in.expected("a movement parameter name or an interaction kind (none, repulsive)", w);
  }
  if (it.kind == InteractionKind::Repulsive) {
    it.strength = in.number("a repulsive strength");
    it.exponent = in.number("a repulsive exponent");
    it.cutoff_m = in.number("a repulsive cutoff");
    it.max_speed = in.number("a repulsive max speed");
  }
  while (in.peek(w) && is_one_of(w, kInteractionKeys, std::size(kInteractionKeys))) {
    in.word("an interaction parameter name");
    if (w == "strength") it.strength = in.number("a strength");
    else if (w == "exponent") it.exponent = in.number("an exponent");
    else if (w == "cutoff") it.cutoff_m = in.number("a cutoff");
    else it.max_speed = in.number("a max speed");
  }
}

void write_plan(std::ostream& out, const MediumHorizonInput<double, 3>& in, std::string_view name,
                const MediumHorizonParams* params) {
  out << "mrnav_plan 3 " << name << '\n';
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
    put_vec(out, t.half_extents);
    out << '\n';
  }
  out << "dynamic_obstacles " << in.dynamic_obstacles.size << '\n';
  for (const auto& o : in.dynamic_obstacles) {
    out << o.id;
    put_vec(out, o.position);
    put_vec(out, o.velocity);
    put_vec(out, o.half_extents);
    out << ' ' << o.num_hypotheses << '\n';
    for (int h = 0; h < o.num_hypotheses && h < kMaxHypotheses; ++h) {
      write_hypothesis(out, o.hypotheses[static_cast<std::size_t>(h)]);
    }
  }
  out << "timed_planes " << in.timed_planes.size << '\n';
  for (const auto& tp : in.timed_planes) {
    put_vec(out, tp.plane.normal);
    out << ' ';
    put(out, tp.plane.offset);
    out << ' ';
    put(out, tp.t0);
    out << ' ';
    put(out, tp.t1);
    out << ' ' << source_name(tp.source) << ' ' << tp.group << '\n';
  }
  out << "plan_start_ns " << in.plan_start_ns << '\n';
  out << "dshts " << in.dshts.size << '\n';
  for (const Dsht<double, 3>* ds : in.dshts) {
    if (ds == nullptr) throw std::invalid_argument("mh recording: a null DSHT in the plan input");
    std::vector<std::size_t> runs;  // run lengths of bit-identical planes
    for (std::size_t k = 0; k < ds->planes.size(); ++k)
      if (k > 0 && same_plane(ds->planes[k], ds->planes[k - 1])) ++runs.back();
      else runs.push_back(1);
    out << ds->own_plan << ' ' << ds->other_plan << ' ' << ds->first_ns << ' ' << ds->window_ns << ' ' << ds->planes.size()
        << ' ' << runs.size() << '\n';
    std::size_t k = 0;
    for (std::size_t r : runs) {
      out << ' ' << r;
      put_vec(out, ds->planes[k].normal);
      out << ' ';
      put(out, ds->planes[k].offset);
      out << '\n';
      k += r;
    }
  }
  if (params) {
    out << "params " << params_count(*params) << '\n';
    ParamsWriter w{&out};
    const_cast<MediumHorizonParams*>(params)->visit_fields(w);
  } else {
    out << "params 0\n";
  }
  out << "end\n";
}

// ---- the sections of a plan record, in their order ----

void read_desired(Reader& in, RecordedPlanInput& r) {
  in.expect("desired");
  const long pieces = static_cast<long>(in.integer("the number of desired pieces", 1, 1'000'000));
  for (long i = 0; i < pieces; ++i) {
    const double dur = in.number("a piece duration");
    if (!(dur >= 0)) in.expected("a piece duration >= 0", std::to_string(dur));
    const long cps = static_cast<long>(in.integer("the number of control points", 1, kMaxBezierControlPoints));
    BezierCurve<double, 3>::ControlPoints P(3, cps);
    for (long j = 0; j < cps; ++j) P.col(j) = in.vec("a control point coordinate");
    r.desired.append(BezierCurve<double, 3>(dur, P));
  }
  in.expect("desired_time");
  r.desired_time = in.number("desired_time");
}

void read_state(Reader& in, RecordedPlanInput& r) {
  in.expect("position");
  r.position = in.vec("a position coordinate");
  in.expect("velocity");
  r.velocity = in.vec("a velocity coordinate");
  in.expect("acceleration");
  r.acceleration = in.vec("an acceleration coordinate");
  in.expect("half_extents");
  r.half_extents = in.vec("a half extent");
  in.expect("workspace");
  r.workspace.min = in.vec("a workspace coordinate");
  r.workspace.max = in.vec("a workspace coordinate");
}

void read_static_boxes(Reader& in, RecordedPlanInput& r) {
  in.expect("static_boxes");
  const long nb = static_cast<long>(in.integer("the number of static boxes", 0, 10'000'000));
  r.static_boxes.resize(static_cast<std::size_t>(nb));
  for (auto& b : r.static_boxes) {
    b.min = in.vec("a box coordinate");
    b.max = in.vec("a box coordinate");
  }
  in.expect("probabilities");
  const long np = static_cast<long>(in.integer("the number of probabilities (0 or the box count)", 0, nb));
  if (np != 0 && np != nb) in.expected("0 or " + std::to_string(nb) + " probabilities", std::to_string(np));
  r.static_probabilities.resize(static_cast<std::size_t>(np));
  for (auto& p : r.static_probabilities) p = in.number("a probability");
}

void read_teammates(Reader& in, RecordedPlanInput& r) {
  in.expect("teammates");
  const long nt = static_cast<long>(in.integer("the number of teammates", 0, 1'000'000));
  r.teammates.resize(static_cast<std::size_t>(nt));
  for (auto& t : r.teammates) {
    t.position = in.vec("a teammate position coordinate");
    if (r.version < 3) in.vec("a teammate velocity coordinate");  // not read by the planner
    t.half_extents = in.vec("a teammate half extent");
  }
}

void read_dynamic_obstacles(Reader& in, RecordedPlanInput& r) {
  in.expect("dynamic_obstacles");
  const long no = static_cast<long>(in.integer("the number of dynamic obstacles", 0, 1'000'000));
  r.dynamic_obstacles.resize(static_cast<std::size_t>(no));
  for (auto& o : r.dynamic_obstacles) {
    o.id = static_cast<std::uint32_t>(in.integer("an obstacle id", 0, std::numeric_limits<std::uint32_t>::max()));
    o.position = in.vec("an obstacle position coordinate");
    o.velocity = in.vec("an obstacle velocity coordinate");
    o.half_extents = in.vec("an obstacle half extent");
    o.num_hypotheses = static_cast<int>(in.integer("the number of hypotheses", 0, kMaxHypotheses));
    for (int h = 0; h < o.num_hypotheses; ++h) read_hypothesis(in, o.hypotheses[static_cast<std::size_t>(h)]);
  }
}

void read_timed_planes(Reader& in, RecordedPlanInput& r) {
  in.expect("timed_planes");
  const long ntp = static_cast<long>(in.integer("the number of timed planes", 0, 100'000'000));
  r.timed_planes.resize(static_cast<std::size_t>(ntp));
  for (auto& tp : r.timed_planes) {
    tp.plane.normal = in.vec("a plane normal coordinate");
    tp.plane.offset = in.number("a plane offset");
    tp.t0 = in.number("a window start t0");
    tp.t1 = in.number("a window end t1");
    const std::string src = in.word("a timed plane source (dynamic_obstacle or dsht)");
    if (src == "dsht") tp.source = TimedPlaneSource::Dsht;
    else if (src == "dynamic_obstacle") tp.source = TimedPlaneSource::DynamicObstacle;
    else in.expected("a timed plane source (dynamic_obstacle or dsht)", src);
    tp.group = static_cast<std::uint32_t>(in.integer("a timed plane group", 0, std::numeric_limits<std::uint32_t>::max()));
  }
}

// A DSHT's planes are stored as runs of bit-identical planes.
void read_dshts(Reader& in, RecordedPlanInput& r) {
  in.expect("dshts");
  const long nd = static_cast<long>(in.integer("the number of DSHTs", 0, 1'000'000));
  r.dshts.resize(static_cast<std::size_t>(nd));
  for (auto& ds : r.dshts) {
    ds.own_plan = in.unsigned_integer("a DSHT's own plan id");
    ds.other_plan = in.unsigned_integer("a DSHT's other plan id");
    ds.first_ns = in.integer("a DSHT's first_ns", std::numeric_limits<TimeNs>::min(), std::numeric_limits<TimeNs>::max());
    ds.window_ns = in.integer("a DSHT's window_ns (> 0)", 1, std::numeric_limits<TimeNs>::max());
    const long planes = static_cast<long>(in.integer("a DSHT's plane count", 0, 10'000'000));
    const long runs = static_cast<long>(in.integer("a DSHT's run count", planes > 0 ? 1 : 0, planes));
    ds.planes.reserve(static_cast<std::size_t>(planes));
    for (long q = 0; q < runs; ++q) {
      const long count = static_cast<long>(in.integer("a run length", 1, planes - static_cast<long>(ds.planes.size())));
      Hyperplane<double, 3> pl;
      pl.normal = in.vec("a DSHT plane normal coordinate");
      pl.offset = in.number("a DSHT plane offset");
      ds.planes.insert(ds.planes.end(), static_cast<std::size_t>(count), pl);
    }
    if (static_cast<long>(ds.planes.size()) != planes)
      in.expected("run lengths summing to " + std::to_string(planes), std::to_string(ds.planes.size()));
  }
}

// The planner's parameters, "key value" lines, checked as a scenario's are.
void read_params(Reader& in, RecordedPlanInput& r) {
  in.expect("params");
  const MediumHorizonParams defaults;
  const bool retired_key = r.version < 3;  // teammates_as_obstacles
  const long npar = static_cast<long>(
      in.integer("the number of params lines", 0, static_cast<long long>(params_count(defaults) + retired_key)));
  if (npar == 0) return;
  MediumHorizonParams p;
  for (long q = 0; q < npar; ++q) {
    ParamsReader pr{&in, in.word("a params key"), {}, false};
    pr.value = in.word("a value of params." + pr.key);
    if (retired_key && pr.key == "teammates_as_obstacles") {
      if (pr.value == "false") r.teammates.clear();
      continue;
    }
    p.visit_fields(pr);
    if (!pr.found) in.expected("a MediumHorizonParams key", pr.key);
  }
  try {
    check_fields(p, "mh");
    p.validate();
  } catch (const std::exception& e) {
    in.fail(std::string("invalid params: ") + e.what());
  }
  r.params = p;
}

}  // namespace

void write_plan_input(std::ostream& out, const MediumHorizonInput<double, 3>& in, std::string_view name,
                      const MediumHorizonParams* params) {
  write_plan(out, in, name, params);
}

void write_plan_input(const std::string& path, const MediumHorizonInput<double, 3>& in, std::string_view name,
                      bool append, const MediumHorizonParams* params) {
  std::ofstream f = open_out(path, append);
  write_plan(f, in, name, params);
  if (!f) throw std::runtime_error("mh recording: cannot write " + path);
}

void write_plan_input(std::ostream& out, const RecordedPlanInput& r) {
  write_plan(out, r.input(), r.name, r.params ? &*r.params : nullptr);
}

std::vector<RecordedPlanInput> read_plan_inputs(std::istream& stream, std::string_view source) {
  Reader in(stream, source);
  std::vector<RecordedPlanInput> out;
  std::string w;
  while (in.next(w)) {
    in.begin_record(out.size() + 1);
    if (w != "mrnav_plan") in.expected("'mrnav_plan' (a record)", w);
    RecordedPlanInput r;
    r.version = static_cast<int>(in.integer("the plan record version", 1, 3));
    r.name = in.word("a record name");
    in.set_name(r.name);
    read_desired(in, r);
    read_state(in, r);
    read_static_boxes(in, r);
    read_teammates(in, r);
    if (r.version >= 2) {
      read_dynamic_obstacles(in, r);
      read_timed_planes(in, r);
      in.expect("plan_start_ns");
      r.plan_start_ns = in.integer("plan_start_ns", std::numeric_limits<TimeNs>::min(), std::numeric_limits<TimeNs>::max());
      read_dshts(in, r);
      read_params(in, r);
    }
    in.expect("end");
    out.push_back(std::move(r));
  }
  return out;
}

std::vector<RecordedPlanInput> read_plan_inputs(const std::string& path) {
  std::ifstream f = open_in(path);
  return read_plan_inputs(f, path);
}

}  // namespace mrnav::mh
