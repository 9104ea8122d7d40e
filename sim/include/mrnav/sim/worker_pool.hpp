// A fixed pool of worker threads for the simulator's per-robot work in one control tick.
//
// run(n, task) calls task(i) once for every i in [0, n) and returns when all calls are done. The
// calls are spread over the calling thread and the workers in no fixed order, so a task may only
// write state that belongs to its own index; everything with an order (the event log, the
// channels, the metrics) is done by the caller afterwards, index by index. That is what makes a
// run's log the same for every thread count. With one thread, run() is a plain loop.
#pragma once

#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace mrnav::sim {

class WorkerPool {
 public:
  /// `threads` >= 1 counts the calling thread: threads - 1 workers are started.
  explicit WorkerPool(int threads);
  ~WorkerPool();
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  int threads() const { return static_cast<int>(workers_.size()) + 1; }

  /// Calls task(i) for i in [0, n), returns when every call has returned. If calls throw, the
  /// exception of the lowest index is rethrown here (the others are dropped), so that which
  /// error a run reports does not depend on the scheduling.
  template <class Task>
  void run(std::size_t n, Task& task) {
    if (workers_.empty() || n <= 1) {
      for (std::size_t i = 0; i < n; ++i) task(i);
      return;
    }
    dispatch(n, &task, [](void* t, std::size_t i) { (*static_cast<Task*>(t))(i); });
  }

  /// The default thread count: the machine's cores (1 if unknown).
  static int hardware_threads();

 private:
  using Trampoline = void (*)(void*, std::size_t);
  void dispatch(std::size_t n, void* task, Trampoline call);
  void work_through();
  void worker_loop();

  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable wake_, done_;
  // The current batch (guarded by mutex_ except next_, which the threads share through claim()).
  std::uint64_t generation_ = 0;
  bool stopping_ = false;
  void* task_ = nullptr;
  Trampoline call_ = nullptr;
  std::size_t size_ = 0, next_ = 0, finished_ = 0;
  std::size_t error_index_ = 0;
  std::exception_ptr error_;
};

}  // namespace mrnav::sim
