// The worker pool: every index runs exactly once per batch, batches do not overlap, and the
// error reported is the lowest index's whatever the scheduling.
#include <gtest/gtest.h>

#include <atomic>
#include <stdexcept>
#include <string>
#include <vector>

#include "mrnav/sim/worker_pool.hpp"

namespace mrnav::sim {
namespace {

TEST(WorkerPool, EveryIndexRunsOncePerBatch) {
  for (int threads : {1, 2, 4}) {
    WorkerPool pool(threads);
    EXPECT_EQ(pool.threads(), threads);
    std::vector<std::atomic<int>> calls(37);
    for (int batch = 0; batch < 200; ++batch) {
      auto task = [&](std::size_t i) { calls[i].fetch_add(1); };
      pool.run(calls.size(), task);
      for (std::size_t i = 0; i < calls.size(); ++i) ASSERT_EQ(calls[i].load(), batch + 1) << "index " << i;
    }
  }
}

TEST(WorkerPool, ABatchEndsBeforeRunReturns) {
  WorkerPool pool(3);
  std::vector<double> out(64, 0.0);
  for (int batch = 1; batch <= 50; ++batch) {
    auto task = [&](std::size_t i) {
      double x = 0;
      for (std::size_t k = 0; k < 200 * (i % 7 + 1); ++k) x += 1e-3;
      out[i] = x + batch;
    };
    pool.run(out.size(), task);
    for (std::size_t i = 0; i < out.size(); ++i) ASSERT_GT(out[i], batch) << "index " << i << " batch " << batch;
  }
}

TEST(WorkerPool, RethrowsTheLowestFailingIndex) {
  for (int threads : {1, 2, 4}) {
    WorkerPool pool(threads);
    auto task = [](std::size_t i) {
      if (i == 5 || i == 11 || i == 30) throw std::runtime_error("index " + std::to_string(i));
    };
    try {
      pool.run(40, task);
      ADD_FAILURE() << "no exception with " << threads << " threads";
    } catch (const std::runtime_error& e) {
      EXPECT_STREQ(e.what(), "index 5") << threads << " threads";
    }
    // The pool stays usable after a failed batch.
    std::atomic<int> n{0};
    auto count = [&](std::size_t) { n.fetch_add(1); };
    pool.run(10, count);
    EXPECT_EQ(n.load(), 10);
  }
}

}  // namespace
}  // namespace mrnav::sim
