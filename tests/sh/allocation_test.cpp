// The SH filter allocates nothing after warm-up (conventions: hot paths): malloc is counted by
// interposing it in this executable (glibc; skipped under AddressSanitizer, which owns malloc).
#include <gtest/gtest.h>

#include <atomic>
#include <cstddef>
#include <vector>

#include "mrnav/core/rng.hpp"
#include "mrnav/sh/safety_filter.hpp"

#if defined(__SANITIZE_ADDRESS__)
#define MRNAV_SH_COUNT_MALLOC 0
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define MRNAV_SH_COUNT_MALLOC 0
#endif
#endif
#if !defined(MRNAV_SH_COUNT_MALLOC) && defined(__GLIBC__)
#define MRNAV_SH_COUNT_MALLOC 1
#endif
#if !defined(MRNAV_SH_COUNT_MALLOC)
#define MRNAV_SH_COUNT_MALLOC 0
#endif

namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_mallocs{0};
}  // namespace

#if MRNAV_SH_COUNT_MALLOC
extern "C" void* __libc_malloc(std::size_t);
extern "C" void* malloc(std::size_t n) {
  if (g_counting.load(std::memory_order_relaxed)) g_mallocs.fetch_add(1, std::memory_order_relaxed);
  return __libc_malloc(n);
}
#endif

namespace {

using Vec = Eigen::Vector3d;
using Box = mrnav::AlignedBox<double, 3>;
using Agent = mrnav::sh::Agent<double, 3>;

struct CrowdScene {
  std::vector<Agent> teammates, dynamics;
  std::vector<Box> statics;
  mrnav::sh::SafetyFilterInput<double, 3> in;
};

TEST(SafetyFilterAllocation, NoMallocAfterWarmUp) {
  if (!MRNAV_SH_COUNT_MALLOC) GTEST_SKIP() << "malloc cannot be counted in this build";
  mrnav::Rng rng = mrnav::Rng(9).stream("sh_alloc");
  auto rv = [&](double lo, double hi) { return Vec(rng.uniform(lo, hi), rng.uniform(lo, hi), rng.uniform(lo, hi)); };
  std::vector<CrowdScene> scenes(300);
  for (CrowdScene& s : scenes) {
    s.in.velocity = rv(-2, 2);
    s.in.half_extents = Vec(0.25, 0.25, 0.15);
    s.in.desired_acceleration = rv(-5, 5);
    const int nt = static_cast<int>(rng.uniform_int(0, 8)), nd = static_cast<int>(rng.uniform_int(0, 10)),
              ns = static_cast<int>(rng.uniform_int(0, 30));
    for (int j = 0; j < nt; ++j) s.teammates.push_back(Agent{rv(-3, 3), rv(-2, 2), Vec(0.25, 0.25, 0.15), 3.0});
    for (int j = 0; j < nd; ++j) s.dynamics.push_back(Agent{rv(-4, 4), rv(-0.5, 0.5), Vec::Constant(0.4), 0.0});
    for (int j = 0; j < ns; ++j) {
      const Vec c = rv(-2, 2);
      s.statics.push_back(Box(c - Vec::Constant(0.2), c + Vec::Constant(0.2)));
    }
    s.in.teammates = s.teammates;
    s.in.dynamic_obstacles = s.dynamics;
    s.in.static_boxes = s.statics;
  }
  // The counter sees allocations (std::vector and Eigen both end in malloc).
  g_counting = true;
  {
    std::vector<double> probe(16);
    Eigen::VectorXd probe2(16);
    probe[0] = probe2[0] = 1.0;
  }
  g_counting = false;
  ASSERT_GE(g_mallocs.load(), 2);

  mrnav::sh::SafetyFilter<double, 3> f;
  for (const CrowdScene& s : scenes) f.filter(s.in);  // warm-up: buffers reach their largest sizes
  const auto before = f.counters();
  g_mallocs = 0;
  g_counting = true;
  for (int pass = 0; pass < 3; ++pass)
    for (const CrowdScene& s : scenes) f.filter(s.in);
  g_counting = false;
  EXPECT_EQ(g_mallocs.load(), 0);
  // The passes went through every branch.
  const auto& after = f.counters();
  EXPECT_GT(after.interventions - before.interventions, 0u);
  EXPECT_GT(after.softened - before.softened, 0u);
  EXPECT_GT(after.braking + after.recovering - before.braking - before.recovering, 0u);
}

}  // namespace
