// Per-plan scratch buffers and how long a run keeps them.
//
// The planners reuse their working vectors and matrices from one call to the next, so that a call
// allocates nothing once the buffers are large enough. A buffer then keeps the capacity of the
// largest call it ever served: over hours each robot holds the buffers of its worst plan, and the
// heap keeps growing, in ever smaller steps. A ScratchRelease pass, made between calls (the MH
// planner: its output's lists before a plan, its own buffers after it), frees every buffer whose
// capacity is above a cap; the next call that needs it allocates again. Memory then follows the
// current plans, not the largest one so far, at the price of an allocation in the calls that
// exceed the cap. Only buffers a call rebuilds from empty before reading them may be passed: releasing one
// never changes a result.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <type_traits>
#include <vector>

namespace mrnav {

/// Frees the buffers it is given whose capacity exceeds cap_bytes, and counts what it saw.
struct ScratchRelease {
  std::size_t cap_bytes = 0;       ///< buffers above this are freed
  std::size_t released = 0;        ///< buffers freed
  std::size_t released_bytes = 0;  ///< their capacity [bytes]
  std::size_t kept_bytes = 0;      ///< capacity of the buffers left as they were [bytes]

  explicit ScratchRelease(std::size_t cap = 0) : cap_bytes(cap) {}

  template <class E, class A>
  void operator()(std::vector<E, A>& v) {
    if constexpr (is_vector<E>::value)
      for (auto& inner : v) (*this)(inner);
    account(v.capacity() * sizeof(E), [&] { std::vector<E, A>().swap(v); });
  }

  template <class Derived>
  void operator()(Eigen::PlainObjectBase<Derived>& m) {
    static_assert(Derived::SizeAtCompileTime == Eigen::Dynamic, "only dynamic-size matrices hold heap memory");
    using Scalar = typename Derived::Scalar;
    account(static_cast<std::size_t>(m.size()) * sizeof(Scalar), [&] {
      Derived empty;
      m.derived().swap(empty);
    });
  }

  template <class... B>
  void all(B&... buffers) {
    ((*this)(buffers), ...);
  }

 private:
  template <class V>
  struct is_vector : std::false_type {};
  template <class E, class A>
  struct is_vector<std::vector<E, A>> : std::true_type {};

  template <class Free>
  void account(std::size_t bytes, Free&& free) {
    if (bytes > cap_bytes) {
      free();
      ++released;
      released_bytes += bytes;
    } else {
      kept_bytes += bytes;
    }
  }
};

}  // namespace mrnav
