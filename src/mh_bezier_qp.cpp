// Closed-form Gram matrices of Bernstein polynomials and of Bézier derivatives for the MH spline
// QP's cost (∫|f^(d)|², DESIGN §6.2 step 3).
#include <cmath>

#include "mrnav/core/math.hpp"
#include "mrnav/mh/bezier_qp.hpp"

namespace mrnav::mh {

namespace {
}  // namespace

Eigen::MatrixXd bernstein_gram(int m) {
  Eigen::MatrixXd G(m + 1, m + 1);
  for (int i = 0; i <= m; ++i)
    for (int j = 0; j <= m; ++j) G(i, j) = binomial(m, i) * binomial(m, j) / ((2 * m + 1) * binomial(2 * m, i + j));
  return G;
}

Eigen::MatrixXd derivative_energy_matrix(int n, int d) {
  if (d > n) return Eigen::MatrixXd::Zero(n + 1, n + 1);
  // Δ_d: (n - d + 1) x (n + 1), row i holds (-1)^(d-t) C(d, t) at column i + t.
  Eigen::MatrixXd D = Eigen::MatrixXd::Zero(n - d + 1, n + 1);
  for (int i = 0; i <= n - d; ++i)
    for (int t = 0; t <= d; ++t) D(i, i + t) = (((d - t) % 2) ? -1.0 : 1.0) * binomial(d, t);
  double f = 1.0;  // n! / (n - d)!
  for (int t = 0; t < d; ++t) f *= n - t;
  return (f * f) * (D.transpose() * bernstein_gram(n - d) * D);
}

}  // namespace mrnav::mh
