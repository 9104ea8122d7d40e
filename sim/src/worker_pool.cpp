#include "mrnav/sim/worker_pool.hpp"

#include <algorithm>
#include <utility>

namespace mrnav::sim {

WorkerPool::WorkerPool(int threads) {
  const int workers = std::max(1, threads) - 1;
  workers_.reserve(static_cast<std::size_t>(workers));
  for (int k = 0; k < workers; ++k) workers_.emplace_back([this] { worker_loop(); });
}

WorkerPool::~WorkerPool() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  wake_.notify_all();
  for (auto& w : workers_) w.join();
}

int WorkerPool::hardware_threads() {
  const unsigned n = std::thread::hardware_concurrency();
  return n == 0 ? 1 : static_cast<int>(n);
}

void WorkerPool::dispatch(std::size_t n, void* task, Trampoline call) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    task_ = task;
    call_ = call;
    size_ = n;
    next_ = 0;
    finished_ = 0;
    error_ = nullptr;
    ++generation_;
  }
  wake_.notify_all();
  work_through();
  std::unique_lock<std::mutex> lock(mutex_);
  done_.wait(lock, [this] { return finished_ == size_; });
  task_ = nullptr;
  if (error_) std::rethrow_exception(std::exchange(error_, nullptr));
}

// Claims indices of the current batch one at a time until none is left. Claiming one at a time
// balances tasks of very different lengths (one robot's MH plan against the others' filters).
void WorkerPool::work_through() {
  std::unique_lock<std::mutex> lock(mutex_);
  while (next_ < size_) {
    const std::size_t i = next_++;
    void* task = task_;
    const Trampoline call = call_;
    lock.unlock();
    std::exception_ptr e;
    try {
      call(task, i);
    } catch (...) {
      e = std::current_exception();
    }
    lock.lock();
    if (e && (!error_ || i < error_index_)) {
      error_ = e;
      error_index_ = i;
    }
    if (++finished_ == size_) done_.notify_one();
  }
}

void WorkerPool::worker_loop() {
  std::uint64_t seen = 0;
  for (;;) {
    {
      std::unique_lock<std::mutex> lock(mutex_);
      wake_.wait(lock, [&] { return stopping_ || generation_ != seen; });
      if (stopping_) return;
      seen = generation_;
    }
    work_through();
  }
}

}  // namespace mrnav::sim
