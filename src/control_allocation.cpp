// Control allocation (DESIGN §4): build A from the rotor layout, invert it once.
#include "mrnav/control/allocation.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/LU>

namespace mrnav::control {

Allocation::Allocation(const model::VehicleParams& p) : omega_max_(p.max_rotor_speed_radps) {
  model::validate(p);
  const int n = p.rotor_count;
  a_.resize(4, n);
  for (int i = 0; i < n; ++i) {
    const model::RotorParams& r = p.rotors[static_cast<std::size_t>(i)];
    const double sigma = static_cast<double>(static_cast<int>(r.spin));
    a_(0, i) = p.thrust_constant * r.arm_length_m * std::sin(r.arm_angle_rad);
    a_(1, i) = -p.thrust_constant * r.arm_length_m * std::cos(r.arm_angle_rad);
    a_(2, i) = -p.thrust_constant * sigma * p.moment_constant_m;
    a_(3, i) = p.thrust_constant;
  }
  // Rank test on the scaled matrix (rows normalised), so k_f's magnitude does not matter.
  Eigen::Matrix<double, 4, Eigen::Dynamic, 0, 4, model::kMaxRotors> scaled = a_;
  for (int r = 0; r < 4; ++r) {
    const double norm = scaled.row(r).norm();
    if (norm > 0.0) scaled.row(r) /= norm;
  }
  const Eigen::MatrixXd scaled_dynamic = scaled;
  Eigen::FullPivLU<Eigen::MatrixXd> lu(scaled_dynamic);
  lu.setThreshold(1e-9);
  if (lu.rank() < 4) {
    throw std::invalid_argument(
        "Allocation: the rotor layout cannot produce arbitrary torques and thrust (rank of A = " +
        std::to_string(lu.rank()) + " < 4); check rotors[].arm_angle_rad and spin");
  }
  if (n == 4) {
    const Eigen::Matrix4d a4 = a_;
    a_inv_ = a4.inverse();
  } else {
    const Eigen::Matrix4d aat = a_ * a_.transpose();
    a_inv_ = a_.transpose() * aat.inverse();
  }
}

bool Allocation::allocate(const Eigen::Vector3d& torque_Nm, double thrust_N,
                          model::RotorArray& speeds) const {
  Eigen::Vector4d wrench;
  wrench << torque_Nm, thrust_N;
  const Eigen::Matrix<double, Eigen::Dynamic, 1, 0, model::kMaxRotors, 1> omega_sq = a_inv_ * wrench;
  const double omega_max_sq = omega_max_ * omega_max_;
  bool clamped = false;
  const int n = rotor_count();
  for (int i = 0; i < n; ++i) {
    double w2 = omega_sq[i];
    if (!(w2 >= 0.0)) {  // also NaN
      w2 = 0.0;
      clamped = true;
    } else if (w2 > omega_max_sq) {
      w2 = omega_max_sq;
      clamped = true;
    }
    speeds[static_cast<std::size_t>(i)] = std::sqrt(w2);
  }
  for (int i = n; i < model::kMaxRotors; ++i) speeds[static_cast<std::size_t>(i)] = 0.0;
  return clamped;
}

Eigen::Vector4d Allocation::wrench(const model::RotorArray& speeds) const {
  Eigen::Vector4d w = Eigen::Vector4d::Zero();
  for (int i = 0; i < rotor_count(); ++i) {
    const double s = speeds[static_cast<std::size_t>(i)];
    w += a_.col(i) * (s * s);
  }
  return w;
}

}  // namespace mrnav::control
