// Control allocation of a multirotor: [M; T] = A ω² with A's column i = k_f [l sin θ_i, −l cos θ_i,
// −σ_i k_m, 1]ᵀ (DESIGN §4, research/sbc-controller-motor.md §2.5); exact inverse for 4 rotors,
// Aᵀ(AAᵀ)⁻¹ for more.
#pragma once

#include <Eigen/Core>

#include "mrnav/model/vehicle.hpp"

namespace mrnav::control {

/// Maps body torque and collective thrust to rotor speeds. The (pseudo-)inverse is computed once
/// in the constructor; allocate() is allocation-free.
class Allocation {
 public:
  /// 4 × n (n ≤ kMaxRotors) with fixed capacity: no heap.
  using Matrix = Eigen::Matrix<double, 4, Eigen::Dynamic, 0, 4, model::kMaxRotors>;
  /// n × 4, the right inverse of Matrix.
  using InverseMatrix = Eigen::Matrix<double, Eigen::Dynamic, 4, 0, model::kMaxRotors, 4>;

  /// @throws std::invalid_argument if the parameters do not validate or A has rank < 4.
  explicit Allocation(const model::VehicleParams& params);

  /// Rotor speed commands for a body torque [N m] and collective thrust [N]: ω² = A⁺ [M; T],
  /// clamped to ω² ≥ 0, square root, clamped to ω_max. Returns true if any clamp was active.
  bool allocate(const Eigen::Vector3d& torque_Nm, double thrust_N,
                model::RotorArray& rotor_speeds_radps) const;

  /// [M_x, M_y, M_z, T] = A ω² for the given rotor speeds (the model allocate() inverts).
  Eigen::Vector4d wrench(const model::RotorArray& rotor_speeds_radps) const;

  const Matrix& matrix() const { return a_; }           ///< A [N m/(rad/s)², N/(rad/s)²]
  const InverseMatrix& inverse() const { return a_inv_; }  ///< A⁻¹ (n = 4) or Aᵀ(AAᵀ)⁻¹
  int rotor_count() const { return static_cast<int>(a_.cols()); }

 private:
  Matrix a_;
  InverseMatrix a_inv_;
  double omega_max_;
};

}  // namespace mrnav::control
