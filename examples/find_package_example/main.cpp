// Uses the installed mrnav core and simulator: evaluates a desired trajectory and separates two
// boxes, then prints the simulator's version.
#include <iostream>

#include <mrnav/mrnav.hpp>
#include <mrnav/sim/version.hpp>

int main() {
  using Curve = mrnav::PiecewiseCurve<double, 3>;
  const Curve desired = Curve::piecewise_linear_at_speed(
      {Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(4, 0, 1), Eigen::Vector3d(4, 3, 1)}, 1.0);
  const Eigen::Vector3d p = desired.eval(5.0);
  std::cout << "mrnav sim " << mrnav::sim::version() << ": desired trajectory lasts " << desired.duration()
            << " s, at t = 5 s it is at (" << p.transpose() << ")\n";
  return (p - Eigen::Vector3d(4, 1, 1)).norm() < 1e-12 ? 0 : 1;
}
