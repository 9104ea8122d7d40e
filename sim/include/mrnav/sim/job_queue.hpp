// Jobs that run beside the simulation loop: the robots' MH plans when planning takes simulated
// time (timing.mh_latency_s).
//
// A plan begun in one control tick takes effect in a later one, so the plans of robots that began
// in different ticks can be computed at the same time, on worker threads, while the loop goes on.
// submit(i) queues job i; wait(i), called by the loop before the tick that needs job i's result,
// returns once it has run, running queued jobs itself meanwhile. A job touches only its own
// robot's plan state, and the loop reads that state only after wait(): so no result depends on
// which thread ran a job or when, and with one thread the jobs run inside wait(), in queue order.
#pragma once

#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace mrnav::sim {

class JobQueue {
 public:
  /// `threads` >= 1 counts the loop's thread: threads - 1 workers are started. `run(i)` computes
  /// job i, for i < jobs.
  JobQueue(int threads, std::size_t jobs, std::function<void(std::size_t)> run);
  /// Lets the running jobs finish, drops the queued ones.
  ~JobQueue();
  JobQueue(const JobQueue&) = delete;
  JobQueue& operator=(const JobQueue&) = delete;

  int threads() const { return static_cast<int>(workers_.size()) + 1; }

  /// Queues job i (not queued or running already).
  void submit(std::size_t i);
  /// Returns once job i has run (at once if it was never submitted); rethrows what it threw.
  void wait(std::size_t i);
  /// wait() for every job.
  void wait_all();

 private:
  enum class State : std::uint8_t { Idle, Queued, Running };
  void run_one(std::unique_lock<std::mutex>& lock);
  void worker_loop();

  std::function<void(std::size_t)> run_;
  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable queued_, finished_;
  std::deque<std::size_t> queue_;
  std::vector<State> state_;
  std::vector<std::exception_ptr> error_;
  bool stopping_ = false;
};

}  // namespace mrnav::sim
