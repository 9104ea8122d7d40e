// Seeded QP instances for tests and benchmarks (see generators.hpp); the spline cost uses the
// Bernstein Gram matrix ∫B_i B_j = C(M,i)C(M,j) / (C(2M,i+j)(2M+1)) · duration.
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include <Eigen/Geometry>
#include <Eigen/QR>

#include "mrnav/core/math.hpp"
#include "mrnav/qp/generators.hpp"

namespace mrnav::qp {

namespace {

Eigen::VectorXd normal_vector(Rng& rng, int n, double stddev = 1.0) {
  Eigen::VectorXd v(n);
  for (int i = 0; i < n; ++i) v[i] = rng.normal(0.0, stddev);
  return v;
}

Eigen::MatrixXd normal_matrix(Rng& rng, int rows, int cols) {
  Eigen::MatrixXd m(rows, cols);
  for (int j = 0; j < cols; ++j)
    for (int i = 0; i < rows; ++i) m(i, j) = rng.normal(0.0, 1.0);
  return m;
}

Eigen::Vector3d unit_vector(Rng& rng) {
  Eigen::Vector3d v;
  do {
    v = Eigen::Vector3d(rng.normal(0, 1), rng.normal(0, 1), rng.normal(0, 1));
  } while (v.norm() < 1e-3);
  return v.normalized();
}

// Control points of the k-th derivative of a degree-N Bézier with the given duration, as a
// (N-k+1) x (N+1) matrix acting on the control points of one coordinate.
Eigen::MatrixXd derivative_operator(int N, int k, double duration) {
  Eigen::MatrixXd D = Eigen::MatrixXd::Identity(N + 1, N + 1);
  for (int order = 0; order < k; ++order) {
    const int deg = N - order;  // current degree
    Eigen::MatrixXd step = Eigen::MatrixXd::Zero(deg, deg + 1);
    for (int i = 0; i < deg; ++i) {
      step(i, i) = -deg / duration;
      step(i, i + 1) = deg / duration;
    }
    D = step * D;
  }
  return D;
}

// Gram matrix of the degree-M Bernstein basis over [0, duration].
Eigen::MatrixXd bernstein_gram(int M, double duration) {
  Eigen::MatrixXd G(M + 1, M + 1);
  for (int i = 0; i <= M; ++i)
    for (int j = 0; j <= M; ++j)
      G(i, j) = binomial(M, i) * binomial(M, j) / (binomial(2 * M, i + j) * (2 * M + 1)) * duration;
  return G;
}

// Where coordinate `dim` of control point `cp` of `piece` is in the spline QP's variables.
struct SplineLayout {
  int C;  // control points per piece
  int var(int piece, int cp, int dim) const { return (piece * C + cp) * 3 + dim; }
};

// Cost: per piece and coordinate, w_j ∫ jerk² + w_a ∫ acc² = qᵀ M q; H = 2 M.
Eigen::MatrixXd spline_hessian(const SplineProblemSpec& spec, const SplineLayout& at, int n) {
  const int P = spec.pieces, C = spec.control_points, N = C - 1;
  const double dt = spec.piece_duration_s;
  const Eigen::MatrixXd D3 = derivative_operator(N, 3, dt), D2 = derivative_operator(N, 2, dt);
  const Eigen::MatrixXd M = spec.jerk_weight * D3.transpose() * bernstein_gram(N - 3, dt) * D3 +
                            spec.accel_weight * D2.transpose() * bernstein_gram(N - 2, dt) * D2;
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(n, n);
  for (int piece = 0; piece < P; ++piece)
    for (int d = 0; d < 3; ++d)
      for (int i = 0; i < C; ++i)
        for (int j = 0; j < C; ++j) H(at.var(piece, i, d), at.var(piece, j, d)) = 2.0 * M(i, j);
  return H;
}

// A random walk of P + 1 waypoints, mostly horizontal.
std::vector<Eigen::Vector3d> random_waypoints(Rng& rng, int P) {
  std::vector<Eigen::Vector3d> way(P + 1);
  way[0] = Eigen::Vector3d(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(0.5, 1.5));
  Eigen::Vector3d heading = unit_vector(rng);
  heading.z() *= 0.2;
  heading.normalize();
  for (int i = 1; i <= P; ++i) {
    Eigen::Vector3d turn = unit_vector(rng);
    turn.z() *= 0.2;
    heading = (heading + 0.8 * turn).normalized();
    way[i] = way[i - 1] + rng.uniform(1.0, 2.0) * heading;
  }
  return way;
}

// Equalities: start position and velocity, end position, C0 and C1 at the junctions.
void spline_equalities(Problem& p, const std::vector<Eigen::Vector3d>& way, const SplineProblemSpec& spec,
                       const SplineLayout& at, int n) {
  const int P = spec.pieces, N = spec.control_points - 1;
  const double dt = spec.piece_duration_s;
  const int m_eq = 3 * 3 + 2 * 3 * (P - 1);
  p.A_eq = Eigen::MatrixXd::Zero(m_eq, n);
  p.b_eq = Eigen::VectorXd::Zero(m_eq);
  const Eigen::Vector3d v0 = 0.5 * (way[1] - way[0]) / dt;
  int row = 0;
  for (int d = 0; d < 3; ++d) {
    p.A_eq(row, at.var(0, 0, d)) = 1;
    p.b_eq[row++] = way[0][d];
    p.A_eq(row, at.var(0, 1, d)) = N / dt;
    p.A_eq(row, at.var(0, 0, d)) = -N / dt;
    p.b_eq[row++] = v0[d];
    p.A_eq(row, at.var(P - 1, N, d)) = 1;
    p.b_eq[row++] = way[P][d];
  }
  for (int piece = 0; piece + 1 < P; ++piece)
    for (int d = 0; d < 3; ++d) {
      p.A_eq(row, at.var(piece, N, d)) = 1;
      p.A_eq(row++, at.var(piece + 1, 0, d)) = -1;
      p.A_eq(row, at.var(piece, N, d)) = 1;
      p.A_eq(row, at.var(piece, N - 1, d)) = -1;
      p.A_eq(row, at.var(piece + 1, 1, d)) = -1;
      p.A_eq(row++, at.var(piece + 1, 0, d)) = 1;
    }
}

// Corridor: a box aligned with the piece's segment, around its reference control points (x0),
// grown by a random margin; two rows per control point and box axis.
void corridor_rows(Problem& p, int& row, Rng& rng, const std::vector<Eigen::Vector3d>& way, const Eigen::VectorXd& x0,
                   const SplineLayout& at, int piece) {
  const int C = at.C;
  const Eigen::Vector3d axis = (way[piece + 1] - way[piece]).normalized();
  Eigen::Vector3d side = axis.cross(Eigen::Vector3d::UnitZ());
  if (side.norm() < 1e-6) side = axis.cross(Eigen::Vector3d::UnitX());
  side.normalize();
  Eigen::Matrix3d Rb;
  Rb.row(0) = axis.transpose();
  Rb.row(1) = side.transpose();
  Rb.row(2) = axis.cross(side).transpose();
  const Eigen::Vector3d center = 0.5 * (way[piece] + way[piece + 1]);
  Eigen::Vector3d half = Eigen::Vector3d::Zero();
  for (int k = 0; k < C; ++k)
    half = half.cwiseMax((Rb * (x0.segment<3>(at.var(piece, k, 0)) - center)).cwiseAbs());
  for (int a = 0; a < 3; ++a) half[a] += rng.uniform(0.05, a == 0 ? 0.6 : 0.3);
  for (int k = 0; k < C; ++k)
    for (int a = 0; a < 3; ++a)
      for (double sign : {1.0, -1.0}) {
        for (int d = 0; d < 3; ++d) p.A_in(row, at.var(piece, k, d)) = sign * Rb(a, d);
        p.b_in[row++] = half[a] + sign * Rb.row(a).dot(center);
      }
}

// Obstacle halfspaces on every control point of the piece: the reference's control points are
// on the feasible side.
void halfspace_rows(Problem& p, int& row, Rng& rng, const Eigen::VectorXd& x0, const SplineLayout& at, int piece,
                    int halfspaces) {
  const int C = at.C;
  for (int h = 0; h < halfspaces; ++h) {
    const Eigen::Vector3d a = unit_vector(rng);
    double offset = -std::numeric_limits<double>::infinity();
    for (int k = 0; k < C; ++k) offset = std::max(offset, a.dot(x0.segment<3>(at.var(piece, k, 0))));
    offset += rng.uniform(0.02, 0.3);
    for (int k = 0; k < C; ++k) {
      for (int d = 0; d < 3; ++d) p.A_in(row, at.var(piece, k, d)) = a[d];
      p.b_in[row++] = offset;
    }
  }
}

// Velocity control points: |N/dt (P_{k+1} - P_k)| <= vmax per coordinate.
void velocity_rows(Problem& p, int& row, const SplineLayout& at, int piece, double dt, double vmax) {
  const int N = at.C - 1;
  for (int k = 0; k < N; ++k)
    for (int d = 0; d < 3; ++d)
      for (double sign : {1.0, -1.0}) {
        p.A_in(row, at.var(piece, k + 1, d)) = sign * N / dt;
        p.A_in(row, at.var(piece, k, d)) = -sign * N / dt;
        p.b_in[row++] = vmax;
      }
}

}  // namespace

Problem halfspace_problem(Rng& rng, int halfspaces, double bound) {
  Problem p;
  p.H = 2.0 * Eigen::MatrixXd::Identity(3, 3);
  const Eigen::Vector3d inside(rng.uniform(-2, 2), rng.uniform(-2, 2), rng.uniform(-2, 2));
  Eigen::Vector3d u_des;
  for (int k = 0; k < 3; ++k) u_des[k] = rng.normal(0.0, 5.0);
  p.g = -2.0 * u_des;
  p.A_in.resize(halfspaces, 3);
  p.b_in.resize(halfspaces);
  for (int i = 0; i < halfspaces; ++i) {
    const Eigen::Vector3d a = unit_vector(rng);
    p.A_in.row(i) = a.transpose();
    p.b_in[i] = a.dot(inside) + rng.uniform(0.5, 6.0);
  }
  p.lb = Eigen::VectorXd::Constant(3, -bound);
  p.ub = Eigen::VectorXd::Constant(3, bound);
  return p;
}

Problem spline_problem(Rng& rng, const SplineProblemSpec& spec) {
  const int P = spec.pieces, C = spec.control_points, N = C - 1;
  const double dt = spec.piece_duration_s;
  const int n = 3 * C * P;
  const SplineLayout at{C};

  Problem p;
  p.H = spline_hessian(spec, at, n);
  p.g = Eigen::VectorXd::Zero(n);

  // A random walk of waypoints; control points evenly spaced on its segments.
  const std::vector<Eigen::Vector3d> way = random_waypoints(rng, P);
  Eigen::VectorXd x0(n);
  for (int piece = 0; piece < P; ++piece)
    for (int k = 0; k < C; ++k)
      x0.segment<3>(at.var(piece, k, 0)) =
          way[piece] + (static_cast<double>(k) / N) * (way[piece + 1] - way[piece]);
  spline_equalities(p, way, spec, at, n);
  // Move the polyline onto the equalities (least-norm correction): the feasible reference.
  const Eigen::VectorXd residual = p.A_eq * x0 - p.b_eq;
  x0 -= p.A_eq.transpose() * (p.A_eq * p.A_eq.transpose()).ldlt().solve(residual);

  const int per_piece = 6 * C + spec.halfspaces_per_piece * C + 2 * 3 * N;
  p.A_in = Eigen::MatrixXd::Zero(P * per_piece, n);
  p.b_in = Eigen::VectorXd::Zero(P * per_piece);
  double needed_speed = 0;
  for (int piece = 0; piece < P; ++piece)
    for (int k = 0; k < N; ++k)
      needed_speed = std::max(needed_speed, (N / dt) * (x0.segment<3>(at.var(piece, k + 1, 0)) -
                                                         x0.segment<3>(at.var(piece, k, 0)))
                                                            .lpNorm<Eigen::Infinity>());
  const double vmax = std::max(spec.max_speed_mps, 1.05 * needed_speed);
  int row = 0;
  for (int piece = 0; piece < P; ++piece) {
    corridor_rows(p, row, rng, way, x0, at, piece);
    halfspace_rows(p, row, rng, x0, at, piece, spec.halfspaces_per_piece);
    velocity_rows(p, row, at, piece, dt, vmax);
  }
  return p;
}

Problem random_feasible_problem(Rng& rng, int n, int m_eq, int m_in, bool with_bounds,
                                bool psd_hessian) {
  Problem p;
  const int rank = psd_hessian ? n - m_eq / 2 : n;
  const Eigen::MatrixXd F = normal_matrix(rng, rank, n);
  p.H = F.transpose() * F / n;
  if (!psd_hessian) p.H.diagonal().array() += 0.1;
  p.H = 0.5 * (p.H + p.H.transpose()).eval();
  p.g = normal_vector(rng, n, 3.0);
  const Eigen::VectorXd x0 = normal_vector(rng, n);
  p.A_eq = normal_matrix(rng, m_eq, n);
  p.b_eq = p.A_eq * x0;
  p.A_in = normal_matrix(rng, m_in, n);
  p.b_in = p.A_in * x0;
  for (int i = 0; i < m_in; ++i) p.b_in[i] += rng.uniform(0.0, 1.0);
  if (with_bounds) {
    p.lb.resize(n);
    p.ub.resize(n);
    for (int j = 0; j < n; ++j) {
      p.lb[j] = x0[j] - rng.uniform(0.05, 1.0);
      p.ub[j] = x0[j] + rng.uniform(0.05, 1.0);
    }
  }
  return p;
}

}  // namespace mrnav::qp
