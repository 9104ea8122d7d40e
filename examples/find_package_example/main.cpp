// Uses the installed mrnav core and simulator: evaluates a desired trajectory, then runs a short
// simulated scene with two robots (LH + SH) and prints its summary.
#include <iostream>

#include <mrnav/mrnav.hpp>
#include <mrnav/sim/simulation.hpp>
#include <mrnav/sim/version.hpp>

int main() {
  using Curve = mrnav::PiecewiseCurve<double, 3>;
  const Curve desired = Curve::piecewise_linear_at_speed(
      {Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(4, 0, 1), Eigen::Vector3d(4, 3, 1)}, 1.0);
  const Eigen::Vector3d p = desired.eval(5.0);
  std::cout << "mrnav sim " << mrnav::sim::version() << ": desired trajectory lasts " << desired.duration()
            << " s, at t = 5 s it is at (" << p.transpose() << ")\n";
  if ((p - Eigen::Vector3d(4, 1, 1)).norm() > 1e-12) return 1;

  mrnav::sim::ScenarioParams scene;
  scene.name = "find_package_example";
  scene.robots = 2;
  scene.duration_s = 2.0;
  scene.modules = "lh,sh";
  scene.world.workspace_min = Eigen::Vector3d(-5, -5, 0);
  scene.world.workspace_max = Eigen::Vector3d(5, 5, 3);
  scene.world.forest.num_pillars = 4;
  scene.world.dynamic.count = 2;
  mrnav::sim::Simulation sim(scene);
  sim.run();
  std::cout << sim.summary().to_text();
  return 0;
}
