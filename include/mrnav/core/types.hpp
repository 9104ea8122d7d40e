// Basic vocabulary of the templated core: fixed-size vectors and matrices over <T, DIM>.
#pragma once

#include <cstddef>
#include <vector>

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

/// Read-only view of a contiguous array (a std::span stand-in for C++17: the caller owns the
/// storage and keeps it alive while the view is used; nothing is copied).
template <typename E>
struct View {
  const E* data = nullptr;
  std::size_t size = 0;
  View() = default;
  View(const E* d, std::size_t n) : data(d), size(n) {}
  View(const std::vector<E>& v) : data(v.data()), size(v.size()) {}  // NOLINT: implicit on purpose
  const E& operator[](std::size_t i) const { return data[i]; }
  const E* begin() const { return data; }
  const E* end() const { return data + size; }
  bool empty() const { return size == 0; }
};

}  // namespace mrnav
