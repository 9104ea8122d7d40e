// DualActiveSetSolver::solve_into allocates nothing after warm-up: counts heap allocations by
// interposing malloc & co. in this test program (glibc only; skipped under AddressSanitizer,
// which owns malloc).
#include <atomic>
#include <cerrno>
#include <cstddef>

#include <gtest/gtest.h>

#include "mrnav/core/rng.hpp"
#include "mrnav/qp/dual_active_set.hpp"
#include "mrnav/qp/generators.hpp"

#if defined(__GLIBC__) && !defined(__SANITIZE_ADDRESS__)
#define MRNAV_QP_COUNT_MALLOC 1
namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_allocations{0};
inline void count() {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1);
}
}  // namespace
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);
void __libc_free(void*);
void* malloc(std::size_t size) {
  count();
  return __libc_malloc(size);
}
void* calloc(std::size_t n, std::size_t size) {
  count();
  return __libc_calloc(n, size);
}
void* realloc(void* ptr, std::size_t size) {
  count();
  return __libc_realloc(ptr, size);
}
void free(void* ptr) { __libc_free(ptr); }
void* memalign(std::size_t alignment, std::size_t size) {
  count();
  return __libc_memalign(alignment, size);
}
void* aligned_alloc(std::size_t alignment, std::size_t size) {
  count();
  return __libc_memalign(alignment, size);
}
int posix_memalign(void** out, std::size_t alignment, std::size_t size) {
  count();
  *out = __libc_memalign(alignment, size);
  return *out ? 0 : ENOMEM;
}
}
#endif

namespace mrnav::qp {
namespace {

#ifdef MRNAV_QP_COUNT_MALLOC
template <typename F>
long allocations_during(F&& f) {
  g_allocations = 0;
  g_counting = true;
  f();
  g_counting = false;
  return g_allocations.load();
}

TEST(QpAllocation, CounterSeesAllocations) {
  const long n = allocations_during([] {
    Eigen::VectorXd v(1000);
    v.setZero();
    EXPECT_EQ(v.sum(), 0.0);
  });
  EXPECT_GE(n, 1);
}

TEST(QpAllocation, SafetyFilterShapeAllocatesNothingAfterWarmUp) {
  Rng rng = Rng(41).stream("qp_alloc_sh");
  std::vector<Problem> problems;
  for (int i = 0; i < 50; ++i) problems.push_back(halfspace_problem(rng, 10 + i % 51));
  DualActiveSetSolver das;
  Result out;
  das.solve_into(halfspace_problem(rng, 60), Options{}, out);  // warm-up at the largest size
  int optimal = 0;
  const long n = allocations_during([&] {
    for (const Problem& p : problems) {
      das.solve_into(p, Options{}, out);
      optimal += out.status == Status::Optimal;
    }
  });
  EXPECT_EQ(n, 0);
  EXPECT_EQ(optimal, 50);
}

TEST(QpAllocation, SafetyFilterWithChangingHessianAllocatesNothing) {
  // A new H every solve (per-axis weights): the n = 3 refactorisation is allocation-free too.
  Rng rng = Rng(43).stream("qp_alloc_sh_h");
  std::vector<Problem> problems;
  for (int i = 0; i < 20; ++i) {
    Problem p = halfspace_problem(rng, 40);
    for (int k = 0; k < 3; ++k) p.H(k, k) = rng.uniform(0.5, 4.0);
    problems.push_back(p);
  }
  DualActiveSetSolver das;
  Result out;
  das.solve_into(problems.back(), Options{}, out);
  int optimal = 0;
  const long n = allocations_during([&] {
    for (const Problem& p : problems) {
      das.solve_into(p, Options{}, out);
      optimal += out.status == Status::Optimal;
    }
  });
  EXPECT_EQ(n, 0);
  EXPECT_EQ(optimal, 20);
}

TEST(QpAllocation, SplineShapeAllocatesNothingAfterWarmUp) {
  Rng rng = Rng(42).stream("qp_alloc_spline");
  const Problem a = spline_problem(rng), b = spline_problem(rng);
  DualActiveSetSolver das;
  Result out;
  das.solve_into(a, Options{}, out);
  const long n = allocations_during([&] { das.solve_into(b, Options{}, out); });
  EXPECT_EQ(n, 0);
  EXPECT_EQ(out.status, Status::Optimal);
}
#else
TEST(QpAllocation, SkippedWithoutGlibcMallocInterposition) { GTEST_SKIP(); }
#endif

}  // namespace
}  // namespace mrnav::qp
