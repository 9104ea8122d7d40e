// Basic vocabulary of the templated core: fixed-size vectors and matrices over <T, DIM>.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace mrnav {

/// Column vector of DIM scalars (positions, velocities, accelerations, normals).
template <typename T, unsigned DIM>
using VectorDIM = Eigen::Matrix<T, static_cast<int>(DIM), 1>;

/// DIM x DIM matrix.
template <typename T, unsigned DIM>
using MatrixDIM = Eigen::Matrix<T, static_cast<int>(DIM), static_cast<int>(DIM)>;

/// Run-time sized vector and matrix (QP data, control-point stacks).
template <typename T>
using VectorX = Eigen::Matrix<T, Eigen::Dynamic, 1>;
template <typename T>
using MatrixX = Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic>;

}  // namespace mrnav
