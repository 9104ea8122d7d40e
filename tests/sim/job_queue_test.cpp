// The plan jobs' queue: wait() returns only after the job ran, with one thread the jobs run inside
// wait() in queue order, a job's exception comes back from its own wait(), and the queue can be
// destroyed with jobs still queued.
#include "mrnav/sim/job_queue.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <stdexcept>
#include <vector>

namespace mrnav::sim {
namespace {

TEST(JobQueue, WaitReturnsAfterTheJobRan) {
  for (int threads : {1, 2, 4}) {
    std::vector<std::atomic<int>> runs(16);
    std::vector<double> result(16, 0.0);
    JobQueue q(threads, runs.size(), [&](std::size_t i) {
      double x = 0;
      for (std::size_t k = 0; k < 2000 * (i % 5 + 1); ++k) x += 1e-3;
      result[i] = x;
      runs[i].fetch_add(1);
    });
    EXPECT_EQ(q.threads(), threads);
    for (int round = 1; round <= 50; ++round) {
      for (std::size_t i = 0; i < runs.size(); ++i) q.submit(i);
      for (std::size_t i = runs.size(); i-- > 0;) {
        q.wait(i);
        ASSERT_EQ(runs[i].load(), round) << threads << " threads, job " << i;
        ASSERT_GT(result[i], 1.0);
      }
    }
  }
}

TEST(JobQueue, OneThreadRunsTheJobsInQueueOrderInsideWait) {
  std::vector<std::size_t> order;
  JobQueue q(1, 4, [&](std::size_t i) { order.push_back(i); });
  q.submit(2);
  q.submit(0);
  q.submit(3);
  EXPECT_TRUE(order.empty());
  q.wait(0);  // runs 2, then 0
  EXPECT_EQ(order, (std::vector<std::size_t>{2, 0}));
  q.wait(1);  // never submitted
  q.wait_all();
  EXPECT_EQ(order, (std::vector<std::size_t>{2, 0, 3}));
}

TEST(JobQueue, AJobsErrorComesBackFromItsWait) {
  for (int threads : {1, 2}) {
    JobQueue q(threads, 3, [](std::size_t i) {
      if (i == 1) throw std::runtime_error("job 1");
    });
    for (std::size_t i = 0; i < 3; ++i) q.submit(i);
    q.wait(0);
    EXPECT_THROW(q.wait(1), std::runtime_error) << threads << " threads";
    q.wait(2);
    q.submit(1);  // usable again
    EXPECT_THROW(q.wait(1), std::runtime_error);
    EXPECT_THROW(q.submit(7), std::out_of_range);
  }
}

TEST(JobQueue, RefusesAJobSubmittedTwice) {
  JobQueue q(1, 2, [](std::size_t) {});
  q.submit(0);
  EXPECT_THROW(q.submit(0), std::logic_error);
  q.wait(0);
  q.submit(0);
}

TEST(JobQueue, DestroyedWithJobsQueued) {
  std::atomic<int> runs{0};
  {
    JobQueue q(2, 64, [&](std::size_t) { runs.fetch_add(1); });
    for (std::size_t i = 0; i < 64; ++i) q.submit(i);
  }
  EXPECT_LE(runs.load(), 64);
}

}  // namespace
}  // namespace mrnav::sim
